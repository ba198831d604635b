//! DEM contact benchmarks: Chung & Ooi (2011) tests 1–4, momentum conservation, periodic
//! contacts, and the tangential history on a slope (docs/theory.md §2, §6).

use sheetflow::particles::contact::{
    ContactLaw, ContactModel, HertzMindlin, LinearRolling, LinearSpringDashpot, WetRestitution,
};
use sheetflow::particles::{DemModel, ParticleBox, Particles, Wall};

const DIAMETER: f64 = 2e-3;
const DENSITY: f64 = 2500.0;

fn linear(restitution: f64, friction: f64) -> ContactModel {
    ContactModel::Linear(LinearSpringDashpot::new(
        1e4,
        1e4 * 2.0 / 7.0,
        restitution,
        1.0,
        friction,
    ))
}

fn open_box(bottom_wall: bool) -> ParticleBox {
    ParticleBox {
        size: [0.05, 0.05, 0.05],
        periodic: [true, true],
        bottom: bottom_wall.then_some(Wall {
            height: 0.0,
            velocity: [0.0; 3],
        }),
        top: None,
    }
}

fn mass() -> f64 {
    DENSITY * std::f64::consts::PI / 6.0 * DIAMETER.powi(3)
}

/// One grain `gap` (m) above the floor, moving with `velocity` (m/s), without gravity.
fn grain_above_floor(velocity: [f64; 3], gap: f64, law: ContactModel) -> DemModel {
    let mut particles = Particles::default();
    particles.push(
        0,
        [0.01, 0.01, 0.5 * DIAMETER + gap],
        DIAMETER,
        DENSITY,
        false,
    );
    particles.velocity[0] = velocity;
    let mut model = DemModel::new(particles, open_box(true), law, 0.1 * DIAMETER);
    model.gravity = [0.0; 3];
    model
}

/// Overlap of grain 0 with the floor (m).
fn floor_overlap(model: &DemModel) -> f64 {
    0.5 * DIAMETER - model.particles.position[0][2]
}

/// Run until the particles separate again; returns the model and the contact duration measured
/// from the linearly interpolated zero crossings of the overlap.
fn collide(mut model: DemModel, dt: f64, overlap: impl Fn(&DemModel) -> f64) -> (DemModel, f64) {
    let mut previous = overlap(&model);
    let (mut start, mut end) = (None, None);
    for _ in 0..1_000_000 {
        model.step(dt);
        let current = overlap(&model);
        let t = model.time;
        if previous <= 0.0 && current > 0.0 && start.is_none() {
            start = Some(t - dt * current / (current - previous));
        }
        if previous > 0.0 && current <= 0.0 && start.is_some() {
            end = Some(t - dt * current / (current - previous));
            break;
        }
        previous = current;
    }
    (
        model,
        end.expect("contact ended") - start.expect("contact started"),
    )
}

/// Duration of a linear spring-dashpot impact, from the damped oscillator: half a period of
/// m x'' + eta x' + k x = 0 with the damping that gives restitution e,
/// t_c = sqrt(m/k) sqrt(pi^2 + ln^2 e) (Schäfer, Dippel & Wolf 1996, eq. 12).
fn linear_contact_time(effective_mass: f64, stiffness: f64, restitution: f64) -> f64 {
    (effective_mass / stiffness).sqrt()
        * (std::f64::consts::PI.powi(2) + restitution.ln().powi(2)).sqrt()
}

/// Hertz's elastic impact of a sphere (effective mass m, radius R) on a half-space, worked out
/// by hand from energy conservation (Johnson 1985, §11.4): the overlap peaks at
/// delta_max = (15 m v^2 / (16 E* sqrt(R)))^(2/5) and the contact lasts
/// t_c = 2 (delta_max / v) I, I = int_0^1 dx / sqrt(1 - x^(5/2)) = 1.4716 (evaluated here by
/// x = 1 - u^2, which removes the end-point singularity). Returns (delta_max, t_c).
fn hertz_impact(mass: f64, radius: f64, effective_young: f64, speed: f64) -> (f64, f64) {
    let max_overlap =
        (15.0 * mass * speed * speed / (16.0 * effective_young * radius.sqrt())).powf(0.4);
    let steps = 2000;
    let integrand = |u: f64| {
        if u == 0.0 {
            2.0 / 2.5_f64.sqrt()
        } else {
            2.0 * u / (1.0 - (1.0 - u * u).powf(2.5)).sqrt()
        }
    };
    let h = 1.0 / steps as f64;
    let simpson: f64 = (0..=steps)
        .map(|n| {
            let weight = if n == 0 || n == steps {
                1.0
            } else if n % 2 == 1 {
                4.0
            } else {
                2.0
            };
            weight * integrand(n as f64 * h)
        })
        .sum::<f64>()
        * h
        / 3.0;
    assert!((simpson - 1.4716).abs() < 1e-4, "I = {simpson}");
    (max_overlap, 2.0 * max_overlap / speed * simpson)
}

#[test]
fn normal_impacts_recover_restitution_and_contact_time() {
    for restitution in [0.3, 0.7, 0.97, 1.0] {
        let law = linear(restitution, 0.3);
        // Sphere on a wall (Chung & Ooi test 1) and two equal spheres head on (tests 2-3).
        for pair in [false, true] {
            let mut particles = Particles::default();
            let v0 = 0.2;
            particles.push(
                0,
                [0.01, 0.01, 0.5 * DIAMETER + 1e-5],
                DIAMETER,
                DENSITY,
                false,
            );
            particles.velocity[0] = [0.0, 0.0, -v0];
            if pair {
                particles.position[0][2] = 0.02;
                particles.push(
                    1,
                    [0.01, 0.01, 0.02 - DIAMETER - 2e-5],
                    DIAMETER,
                    DENSITY,
                    false,
                );
                particles.velocity[1] = [0.0, 0.0, v0];
            }
            let mut model = DemModel::new(particles, open_box(!pair), law, 0.1 * DIAMETER);
            model.gravity = [0.0; 3];
            let effective_mass = if pair { 0.5 * mass() } else { mass() };
            let contact_time = linear_contact_time(effective_mass, 1e4, restitution);
            let overlap = move |m: &DemModel| {
                let p = &m.particles;
                if pair {
                    DIAMETER - (p.position[0][2] - p.position[1][2])
                } else {
                    0.5 * DIAMETER - p.position[0][2]
                }
            };
            let energy_before = model.particles.kinetic_energy();
            let (model, duration) = collide(model, contact_time / 200.0, overlap);
            let rebound = model.particles.velocity[0][2] / v0;
            println!(
                "e = {restitution}, pair = {pair}: rebound {rebound:.6}, duration {duration:.6e} (t_c {contact_time:.6e})"
            );
            // Measured within 1.3e-4 (rebound) and 4e-5 (duration) at 200 steps per contact.
            assert!(
                (rebound / restitution - 1.0).abs() < 1e-3,
                "rebound {rebound}"
            );
            assert!(
                (duration / contact_time - 1.0).abs() < 1e-3,
                "duration {duration}"
            );
            if restitution == 1.0 {
                let energy_after = model.particles.kinetic_energy();
                assert!(
                    (energy_after / energy_before - 1.0).abs() < 1e-6,
                    "{energy_after} vs {energy_before}"
                );
            }
        }
    }
}

/// Wet collisions (`contact.wet_collisions = "legendre"`): a grain on the floor and two equal
/// grains head on, in liquids of five viscosities, rebound at the law's e_dry exp(-35 / St)
/// with St taken from the first touch: m v / (6 pi mu R^2) = rho v D / (9 mu) at the floor, and
/// twice that for the pair (m* = m / 2, R* = R / 2).
/// - At 1000 steps per contact the rebound follows the law to 1e-3 of e_dry (the entry error
///   falls with the step: 1.5e-3 at 200 steps).
/// - At the program's default step (`time.dem_fraction` of the dry pair's contact time), whose
///   floor is 0.195 (`contact::wet::smallest_restitution`), over 32 entry times within a step,
///   the mean error stays within 0.02 of e_dry and each single impact within 0.05: the heavily
///   damped impacts' entry error that docs/theory.md §2 reports for a dry e = 0.3 (0.025 in
///   e). Measured at t_c/10 (2026-12-24): means from -0.012 to +0.017 e_dry, single impacts
///   within 0.036 e_dry, and within 0.046 e_dry at the floor.
#[test]
fn wet_impacts_rebound_at_the_restitution_of_their_stokes_number() {
    let dry = 0.9;
    let law = linear(dry, 0.3);
    let fraction = sheetflow::case::keys::default_number("time.dem_fraction");
    let pair_time = law.contact_time(0.5 * mass(), 0.5 * DIAMETER, 0.0);
    let speed = 0.5;
    let wall_stokes = |viscosity: f64| DENSITY * speed * DIAMETER / (9.0 * viscosity);
    for target in [5.0, 20.0, 50.0, 200.0, 1000.0] {
        let viscosity = DENSITY * speed * DIAMETER / (9.0 * target);
        // The fine step takes the law down to its own floor, the default step down to the
        // floor of its stability (0.195 at t_c/10).
        let wet = WetRestitution::new(dry, viscosity, 0.001);
        let wet_at_default = WetRestitution::new(dry, viscosity, fraction);
        for pair in [false, true] {
            let stokes = wall_stokes(viscosity) * if pair { 2.0 } else { 1.0 };
            let expected = wet.restitution(stokes);
            let (fine, _) = impact_at(law, Some(wet), pair, speed, 0.5, pair_time / 1000.0);
            assert!(
                (fine - expected).abs() < 1e-3 * dry,
                "St {stokes}, pair {pair}: rebound {fine} vs {expected} at t_c / 1000"
            );
            let entries = 32;
            let (mut mean, mut largest) = (0.0_f64, 0.0_f64);
            for entry in 0..entries {
                let at = entry as f64 / entries as f64;
                let (rebound, _) = impact_at(
                    law,
                    Some(wet_at_default),
                    pair,
                    speed,
                    at,
                    fraction * pair_time,
                );
                let error = (rebound - wet_at_default.restitution(stokes)) / dry;
                mean += error / entries as f64;
                largest = largest.max(error.abs());
            }
            println!(
                "St {stokes:.1}, pair {pair}: law {expected:.5}, at t_c/1000 {fine:.5}; at the \
                 default step error {mean:+.4} e_dry on average, {largest:.4} at most"
            );
            assert!(
                mean.abs() < 0.02 && largest < 0.05,
                "St {stokes}, pair {pair}: mean error {mean:+.4}, largest {largest:.4} (e_dry)"
            );
        }
    }
}

#[test]
fn hertz_mindlin_elastic_impact_conserves_energy_and_matches_hertz_theory() {
    let (young_modulus, poisson_ratio) = (1e8, 0.3);
    let law = ContactModel::HertzMindlin(HertzMindlin {
        young_modulus,
        poisson_ratio,
        restitution: 1.0,
        friction: 0.3,
    });
    let v0 = 0.2;
    // Wall and grain of the same material: 1/E* = 2 (1 - nu^2) / E.
    let effective_young = young_modulus / (2.0 * (1.0 - poisson_ratio * poisson_ratio));
    let (max_overlap, contact_time) = hertz_impact(mass(), 0.5 * DIAMETER, effective_young, v0);
    let model = grain_above_floor([0.0, 0.0, -v0], 1e-5, law);
    let dt = contact_time / 400.0;
    let mut probe = model.clone();
    let mut deepest: f64 = 0.0;
    while probe.particles.velocity[0][2] < 0.0 {
        probe.step(dt);
        deepest = deepest.max(floor_overlap(&probe));
    }
    let (model, duration) = collide(model, dt, floor_overlap);
    let rebound = model.particles.velocity[0][2] / v0;
    println!(
        "Hertz: rebound {rebound}, duration {duration:e} vs {contact_time:e}, \
         deepest overlap {deepest:e} vs {max_overlap:e}"
    );
    // Measured within 4e-6 of both, at 400 steps per contact.
    assert!((rebound - 1.0).abs() < 1e-6);
    assert!((duration / contact_time - 1.0).abs() < 1e-3);
    assert!((deepest / max_overlap - 1.0).abs() < 1e-3);
}

/// Hertz–Mindlin with damping: the damping 2 sqrt(5/6) beta(e) sqrt(S_n m*) of Tsuji et al.
/// (1992) makes the restitution independent of the impact speed (the damped Hertz oscillator
/// is self-similar in the impact speed), and with the linear law's beta(e) the rebound is e.
#[test]
fn hertz_mindlin_restitution_follows_e_at_every_speed() {
    for restitution in [0.5, 0.8, 0.95] {
        let law = ContactModel::HertzMindlin(HertzMindlin {
            young_modulus: 1e8,
            poisson_ratio: 0.3,
            restitution,
            friction: 0.3,
        });
        let mut rebounds = Vec::new();
        for v0 in [0.05, 0.2, 1.0] {
            let model = grain_above_floor([0.0, 0.0, -v0], 1e-6, law);
            let contact_time = law.contact_time(mass(), 0.5 * DIAMETER, v0);
            let (model, _) = collide(model, contact_time / 400.0, floor_overlap);
            rebounds.push(model.particles.velocity[0][2] / v0);
        }
        println!("Hertz e = {restitution}: rebounds {rebounds:?}");
        for rebound in &rebounds {
            assert!(
                (rebound / rebounds[0] - 1.0).abs() < 1e-3,
                "e = {restitution}: rebound depends on the speed: {rebounds:?}"
            );
            // Measured within 2e-4 of e.
            assert!(
                (rebound / restitution - 1.0).abs() < 2e-3,
                "e = {restitution}: rebound {rebound}"
            );
        }
    }
}

/// A rough-sphere impact (Walton 1993; Schäfer et al. 1996): with friction too large to slide
/// and k_t = 2/7 k_n and e_t = e_n, the tangential spring of the contact point completes its half
/// period exactly as the normal contact ends, so the contact point's tangential velocity
/// reverses with the tangential restitution, v_c' = -e_t v_c. For a grain without spin the
/// tangential impulse then leaves its centre with v_x' = v_x (1 - (2/7)(1 + e_t)).
#[test]
fn tangential_restitution_reverses_the_contact_point_velocity() {
    for restitution in [0.5, 0.8] {
        let law = ContactModel::Linear(LinearSpringDashpot::new(
            1e4,
            1e4 * 2.0 / 7.0,
            restitution,
            restitution,
            10.0,
        ));
        let (tangential, normal) = (0.1, 0.2);
        let model = grain_above_floor([tangential, 0.0, -normal], 1e-6, law);
        let dt = linear_contact_time(mass(), 1e4, restitution) / 400.0;
        let (model, _) = collide(model, dt, floor_overlap);
        let v = model.particles.velocity[0];
        let w = model.particles.angular_velocity[0];
        // The contact point is at -R z: its velocity along x is v_x - R w_y.
        let contact_point = v[0] - 0.5 * DIAMETER * w[1];
        let (ratio, centre) = (
            contact_point / tangential,
            v[0] / (tangential * (1.0 - 2.0 / 7.0 * (1.0 + restitution))),
        );
        println!("e_t = {restitution}: v_c'/v_c = {ratio:.5}, v_x'/theory = {centre:.5}");
        assert!((ratio + restitution).abs() < 0.01 * restitution, "{ratio}");
        assert!((centre - 1.0).abs() < 0.01, "{centre}");
        assert!((v[2] / normal - restitution).abs() < 0.005 * restitution);
    }
}

/// Oblique impact on a wall at `angle` (degrees from the normal): (tangential restitution of the
/// centre velocity, rebound spin R w).
fn oblique_impact_with(angle: f64, law: ContactModel) -> (f64, f64, f64) {
    let speed = 3.9;
    let theta = angle.to_radians();
    let model = grain_above_floor([speed * theta.sin(), 0.0, -speed * theta.cos()], 1e-6, law);
    let contact_time = law.contact_time(mass(), 0.5 * DIAMETER, speed);
    let (model, _) = collide(model, contact_time / 200.0, floor_overlap);
    let v = model.particles.velocity[0];
    let spin = model.particles.angular_velocity[0][1] * 0.5 * DIAMETER;
    let normal_speed = speed * theta.cos();
    (v[0] / (speed * theta.sin()), spin, normal_speed)
}

/// Chung & Ooi's test 4 material (alumina, E = 380 GPa, nu = 0.23) with e = 0.98, mu = 0.092.
fn alumina() -> ContactModel {
    ContactModel::HertzMindlin(HertzMindlin {
        young_modulus: 3.8e11,
        poisson_ratio: 0.23,
        restitution: 0.98,
        friction: 0.092,
    })
}

#[test]
fn oblique_impact_matches_rigid_body_sliding_theory() {
    let restitution: f64 = 0.98;
    let friction: f64 = 0.092;
    let threshold = 3.5 * friction * (1.0 + restitution);
    let sliding_spin = |normal_speed: f64| 2.5 * friction * (1.0 + restitution) * normal_speed;
    for (name, law) in [
        ("linear", linear(restitution, friction)),
        ("hertz_mindlin", alumina()),
    ] {
        for angle in [45.0_f64, 60.0, 75.0] {
            let tan = angle.to_radians().tan();
            assert!(tan > 1.2 * threshold);
            let (tangential_restitution, spin, normal_speed) = oblique_impact_with(angle, law);
            let expected_restitution = 1.0 - friction * (1.0 + restitution) / tan;
            println!(
                "{name} {angle} deg: e_t {tangential_restitution:.5} vs {expected_restitution:.5}, \
                 spin {spin:.5} vs {:.5}",
                sliding_spin(normal_speed)
            );
            assert!((tangential_restitution / expected_restitution - 1.0).abs() < 0.01);
            assert!((spin / sliding_spin(normal_speed) - 1.0).abs() < 0.01);
        }
    }
    // The transition (Hertz–Mindlin, as in Chung & Ooi): just above tan = 3.5 mu (1 + e) the grain
    // still slides throughout; at 0.7 of it the slip stops during the contact and the spin falls
    // short of the sliding value. It stays above the rigid body's rolling spin R w = 5/7 v_t
    // (0.7 of the sliding spin here): the tangential spring's recoil reverses the contact point's
    // velocity at rebound (Maw, Barber & Fawcett 1976), so the grain leaves spinning faster than
    // rolling. (The linear law with k_t = 2/7 k_n, whose tangential and normal periods are
    // equal, keeps sliding down to about 0.6 of the threshold: tangential compliance.)
    let above = threshold * 1.05;
    let (_, spin, normal_speed) = oblique_impact_with(above.atan().to_degrees(), alumina());
    assert!(
        (spin / sliding_spin(normal_speed) - 1.0).abs() < 0.01,
        "above: {spin}"
    );
    let below = threshold * 0.7;
    let (_, spin, normal_speed) = oblique_impact_with(below.atan().to_degrees(), alumina());
    println!(
        "below the transition: spin / sliding spin = {:.4}",
        spin / sliding_spin(normal_speed)
    );
    let rolling_spin = 5.0 / 7.0 * normal_speed * below;
    assert!(
        spin > rolling_spin && spin < 0.95 * sliding_spin(normal_speed),
        "below: {spin}, rolling {rolling_spin}, sliding {}",
        sliding_spin(normal_speed)
    );
}

#[test]
fn momentum_is_conserved_in_a_periodic_cluster() {
    let mut particles = Particles::default();
    let mut random = sheetflow::particles::bed::Random::new(7);
    let domain = ParticleBox {
        size: [0.012, 0.012, 0.05],
        periodic: [true, true],
        bottom: None,
        top: None,
    };
    sheetflow::particles::bed::random_insertion(
        &mut particles,
        &domain,
        &sheetflow::particles::bed::SizeDistribution::LogNormal {
            d50: DIAMETER,
            sigma_g: 1.2,
        },
        DENSITY,
        150,
        [0.002, 0.01],
        &mut random,
    )
    .unwrap();
    for v in particles.velocity.iter_mut() {
        *v = [
            random.uniform() - 0.5,
            random.uniform() - 0.5,
            random.uniform() - 0.5,
        ];
    }
    let mut model = DemModel::new(particles, domain, linear(0.7, 0.4), 0.1 * DIAMETER);
    model.gravity = [0.0; 3];
    let before = model.particles.momentum();
    let scale: f64 = model.particles.mass.iter().sum::<f64>() * 0.5;
    let dt = model.contact_time(0.0) / 30.0;
    let mut contacts = 0;
    for _ in 0..4000 {
        model.step(dt);
        contacts += model.statistics.pair_contacts;
    }
    let after = model.particles.momentum();
    assert!(
        contacts > 1000,
        "the cluster must collide ({contacts} contacts)"
    );
    for d in 0..3 {
        assert!(
            (after[d] - before[d]).abs() < 1e-13 * scale,
            "momentum {d}: {} -> {}",
            before[d],
            after[d]
        );
    }
}

#[test]
fn a_pair_across_the_periodic_boundary_feels_the_interior_force() {
    let domain = ParticleBox {
        size: [0.01, 0.01, 0.05],
        periodic: [true, true],
        bottom: None,
        top: None,
    };
    let make = |x0: f64| {
        let mut particles = Particles::default();
        particles.push(0, [x0, 0.005, 0.01], DIAMETER, DENSITY, false);
        let x1 = (x0 + 0.99 * DIAMETER).rem_euclid(0.01);
        particles.push(1, [x1, 0.0052, 0.0101], DIAMETER, DENSITY, false);
        particles.velocity[0] = [0.1, 0.02, 0.0];
        particles.angular_velocity[1] = [3.0, -1.0, 2.0];
        let mut model = DemModel::new(particles, domain.clone(), linear(0.7, 0.4), 0.1 * DIAMETER);
        model.gravity = [0.0; 3];
        for _ in 0..20 {
            model.step(1e-6);
        }
        model.particles.force.clone()
    };
    let interior = make(0.004);
    let across = make(0.0095);
    for i in 0..2 {
        for d in 0..3 {
            let scale = interior[i].iter().map(|f| f.abs()).fold(0.0, f64::max);
            assert!(scale > 0.0);
            assert!(
                (interior[i][d] - across[i][d]).abs() < 1e-6 * scale,
                "{interior:?} vs {across:?}"
            );
        }
    }
    // Newton's third law to the last bit.
    assert_eq!(across[0], across[1].map(|f| -f));
}

/// A grain that cannot roll (its inertia is made enormous) resting on a flat wall, with gravity
/// tilted by `slope` degrees: returns its displacement along the slope after `duration` seconds of
/// resting, and its acceleration.
fn grain_on_slope(slope: f64, duration: f64) -> (f64, f64) {
    let friction = 0.4;
    let law = linear(0.5, friction);
    let mut particles = Particles::default();
    particles.push(0, [0.01, 0.01, 0.5 * DIAMETER], DIAMETER, DENSITY, false);
    particles.inertia[0] = 1e30;
    let mut model = DemModel::new(particles, open_box(true), law, 0.1 * DIAMETER);
    let dt = model.contact_time(0.0) / 40.0;
    // Settle without tilt, then tilt gravity.
    for _ in 0..4000 {
        model.step(dt);
    }
    let alpha = slope.to_radians();
    model.gravity = [9.81 * alpha.sin(), 0.0, -9.81 * alpha.cos()];
    let x0 = model.particles.position[0][0];
    let steps = (duration / dt) as usize;
    for _ in 0..steps / 2 {
        model.step(dt);
    }
    let v_half = model.particles.velocity[0][0];
    let t_half = model.time;
    for _ in steps / 2..steps {
        model.step(dt);
    }
    let acceleration = (model.particles.velocity[0][0] - v_half) / (model.time - t_half);
    let distance = model.particles.position[0][0] - x0;
    let wrapped = distance - 0.05 * (distance / 0.05).round();
    (wrapped, acceleration)
}

#[test]
fn tangential_history_holds_a_grain_below_the_friction_angle_and_lets_it_slide_above() {
    let friction_angle = 0.4_f64.atan().to_degrees();
    let (creep, _) = grain_on_slope(0.8 * friction_angle, 0.05);
    println!("below the friction angle: moved {creep:e} m");
    assert!(creep.abs() < 1e-3 * DIAMETER, "creep {creep}");
    for slope in [30.0_f64, 40.0] {
        assert!(slope > friction_angle);
        let (_, acceleration) = grain_on_slope(slope, 0.05);
        let alpha = slope.to_radians();
        let expected = 9.81 * (alpha.sin() - 0.4 * alpha.cos());
        println!("{slope} deg: acceleration {acceleration:.5} vs {expected:.5}");
        assert!((acceleration / expected - 1.0).abs() < 0.01);
    }
}

/// Two 0.2 mm grains approach head-on in water with the lubrication force only: with
/// `u` the approach speed and `h` the gap, `(m/2) du/dt = -6 pi mu R*^2 u / h` and `dh/dt = -u`
/// give `u(h) = u0 - 6 pi mu R*^2 / (m/2) ln(h0 / h)`. The grains must follow it within 1 %
/// down to a fifth of the cut-off gap, with their total momentum unchanged.
#[test]
fn lubrication_slows_an_approach_as_the_thin_film_theory_says() {
    use sheetflow::particles::Lubrication;
    let diameter = 2e-4;
    let mut particles = Particles::default();
    let max_gap = 0.05 * diameter;
    let centre = [0.01, 0.01, 0.01];
    particles.push(0, centre, diameter, 2650.0, false);
    particles.push(
        1,
        [centre[0] + diameter + max_gap, centre[1], centre[2]],
        diameter,
        2650.0,
        false,
    );
    let approach = 0.05;
    particles.velocity[0] = [0.5 * approach, 0.0, 0.0];
    particles.velocity[1] = [-0.5 * approach, 0.0, 0.0];
    let mass = particles.mass[0];
    let mut model = DemModel::new(particles, open_box(false), linear(0.9, 0.0), 0.1 * diameter);
    model.gravity = [0.0; 3];
    let viscosity = 1e-3;
    model.lubrication = Some(Lubrication {
        viscosity,
        min_gap: 1e-3 * diameter,
        max_gap,
    });
    let rate = 6.0 * std::f64::consts::PI * viscosity * (0.25 * diameter).powi(2) / (0.5 * mass);
    let gap = |model: &DemModel| {
        let p = &model.particles.position;
        p[1][0] - p[0][0] - diameter
    };
    let mut checked = 0;
    for _ in 0..20_000 {
        model.step(1e-8);
        let h = gap(&model);
        let v = &model.particles.velocity;
        let speed = v[0][0] - v[1][0];
        let theory = approach - rate * (max_gap / h).ln();
        let momentum = mass * (v[0][0] + v[1][0]);
        assert!(
            momentum.abs() < 1e-15 * mass * approach,
            "momentum {momentum:e}"
        );
        assert!(
            ((speed - theory) / theory).abs() < 0.01,
            "gap {h:.3e} m: approach {speed:.5} m/s, theory {theory:.5} m/s"
        );
        checked += 1;
        if h < 0.2 * max_gap {
            break;
        }
    }
    assert!(
        gap(&model) < 0.2 * max_gap,
        "the grains never got close: {checked} steps"
    );
    println!("checked {checked} steps down to gap {:.3e} m", gap(&model));
}

/// Rolling resistance (`linear_rolling`): a grain rolling without slip on the floor under its
/// weight feels the torque M_r = mu_r R m g against its spin. With m dv/dt = F_t,
/// I dw/dt = -R F_t - M_r, v = R w and I = (2/5) m R^2, it decelerates at (5/7) mu_r g; without
/// rolling friction it keeps rolling. An oblique impact with mu_r = 0 is the linear law's to
/// the bit.
#[test]
fn rolling_friction_decelerates_a_rolling_grain_at_five_sevenths_mu_r_g() {
    let linear = LinearSpringDashpot::new(1e4, 1e4 * 2.0 / 7.0, 0.5, 0.5, 0.5);
    let (speed, duration, gravity) = (0.1, 0.02, 9.81);
    for rolling_friction in [0.0, 0.05, 0.2] {
        let law = ContactModel::LinearRolling(LinearRolling {
            linear,
            rolling_friction,
        });
        let mut particles = Particles::default();
        // Resting on the floor at its static overlap m g / k_n, rolling along x.
        let radius = 0.5 * DIAMETER;
        let height = radius - mass() * gravity / 1e4;
        particles.push(0, [0.01, 0.01, height], DIAMETER, DENSITY, false);
        particles.velocity[0] = [speed, 0.0, 0.0];
        particles.angular_velocity[0] = [0.0, speed / radius, 0.0];
        let mut model = DemModel::new(particles, open_box(true), law, 0.1 * DIAMETER);
        model.gravity = [0.0, 0.0, -gravity];
        let dt = linear_contact_time(mass(), 1e4, 0.5) / 50.0;
        while model.time < duration {
            model.step(dt);
        }
        let v = model.particles.velocity[0][0];
        let deceleration = (speed - v) / model.time;
        let expected = 5.0 / 7.0 * rolling_friction * gravity;
        let slip = v - radius * model.particles.angular_velocity[0][1];
        println!(
            "mu_r = {rolling_friction}: deceleration {deceleration:.5} m/s^2, (5/7) mu_r g = {expected:.5}, slip {slip:.2e} m/s"
        );
        // Measured to the fifth digit.
        assert!(
            (deceleration - expected).abs() < 1e-3 * expected + 1e-9,
            "mu_r = {rolling_friction}: deceleration {deceleration}"
        );
        assert!(slip.abs() < 1e-4 * speed, "the grain slid: {slip}");
    }
    let rolling = ContactModel::LinearRolling(LinearRolling {
        linear,
        rolling_friction: 0.0,
    });
    assert_eq!(
        oblique_impact_with(60.0, rolling),
        oblique_impact_with(60.0, ContactModel::Linear(linear))
    );
}

/// Head-on impact of one grain on the floor (`pair = false`) or of two equal grains at the
/// relative speed `speed` (m/s), entering contact `entry` (0..1) of a step after a step
/// boundary, under the steps `dt` (s): the rebound as a fraction of the approach speed and the
/// contact's duration (s).
fn impact_at(
    law: ContactModel,
    wet: Option<WetRestitution>,
    pair: bool,
    speed: f64,
    entry: f64,
    dt: f64,
) -> (f64, f64) {
    let gap = 0.5 * speed * dt * entry + 1e-12;
    let mut particles = Particles::default();
    particles.push(0, [0.01, 0.01, 0.02], DIAMETER, DENSITY, false);
    let model = if pair {
        particles.velocity[0] = [0.0, 0.0, -0.5 * speed];
        particles.push(
            1,
            [0.01, 0.01, 0.02 - DIAMETER - gap],
            DIAMETER,
            DENSITY,
            false,
        );
        particles.velocity[1] = [0.0, 0.0, 0.5 * speed];
        let mut model = DemModel::new(particles, open_box(false), law, 0.1 * DIAMETER);
        model.gravity = [0.0; 3];
        model
    } else {
        particles.position[0][2] = 0.5 * DIAMETER + 2.0 * gap;
        particles.velocity[0] = [0.0, 0.0, -speed];
        let mut model = DemModel::new(particles, open_box(true), law, 0.1 * DIAMETER);
        model.gravity = [0.0; 3];
        model
    };
    let overlap = move |m: &DemModel| {
        let p = &m.particles;
        if pair {
            DIAMETER - (p.position[0][2] - p.position[1][2])
        } else {
            0.5 * DIAMETER - p.position[0][2]
        }
    };
    let mut model = model;
    model.wet_restitution = wet;
    let (model, duration) = collide(model, dt, overlap);
    let v = &model.particles.velocity;
    let rebound = if pair { v[0][2] - v[1][2] } else { v[0][2] };
    (rebound / speed, duration)
}

/// The default automatic DEM step, `time.dem_fraction` of the contact time of two median
/// grains (docs/theory.md §2, "The DEM step"), against the linear law's exact impact: over
/// impact speeds from 0.01 to 1 m/s (a bed's creep to a sheet's strongest impacts) and 32
/// entry times within a step, a grain on the floor and two grains head on at the dry
/// restitutions of sand and glass (0.9, 0.97) keep their restitution and contact time within
/// 1 % on average over the entry times (the bias a sheet of many impacts sees), and each single
/// impact within 2.5 %. Measured at t_c/10 (2026-12-23): mean -0.45 % and -0.44 %, single
/// impacts within 1.85 %; at t_c/8 the mean is -0.68 %, at t_c/6 -1.2 %.
#[test]
fn the_default_dem_step_keeps_restitution_and_contact_time_within_one_percent() {
    let fraction = sheetflow::case::keys::default_number("time.dem_fraction");
    for restitution in [0.9, 0.97] {
        let law = linear(restitution, 0.4);
        let pair_time = law.contact_time(0.5 * mass(), 0.5 * DIAMETER, 0.0);
        let dt = fraction * pair_time;
        for pair in [false, true] {
            let effective_mass = if pair { 0.5 * mass() } else { mass() };
            let contact_time = law.contact_time(effective_mass, 0.5 * DIAMETER, 0.0);
            for speed in [0.01, 0.1, 0.3, 1.0] {
                let entries = 32;
                let (mut rebound_bias, mut time_bias) = (0.0, 0.0);
                for entry in 0..entries {
                    let (rebound, duration) =
                        impact_at(law, None, pair, speed, entry as f64 / entries as f64, dt);
                    let rebound_error = rebound / restitution - 1.0;
                    let time_error = duration / contact_time - 1.0;
                    assert!(
                        rebound_error.abs() < 0.025 && time_error.abs() < 0.025,
                        "e = {restitution}, pair = {pair}, {speed} m/s, entry {entry}: \
                         restitution {rebound_error:+.4}, contact time {time_error:+.4}"
                    );
                    rebound_bias += rebound_error / entries as f64;
                    time_bias += time_error / entries as f64;
                }
                assert!(
                    rebound_bias.abs() < 0.01 && time_bias.abs() < 0.01,
                    "e = {restitution}, pair = {pair}, {speed} m/s: mean restitution error \
                     {rebound_bias:+.4}, contact time {time_bias:+.4}"
                );
            }
        }
    }
}
