//! Settled beds (docs/theory.md §2): packing, the weight on the floor, a rough bed that does not
//! slide as a block, and results independent of threads and of neighbour-list rebuilds.

use sheetflow::particles::bed::{self, Random, SizeDistribution};
use sheetflow::particles::contact::{ContactModel, LinearSpringDashpot};
use sheetflow::particles::{DemModel, ParticleBox, Particles, Sleep, SleepParameters};

const DIAMETER: f64 = 2e-4;
const DENSITY: f64 = 2650.0;

fn law(friction: f64) -> ContactModel {
    // The peer benchmark's parameters (shared/peers/lammps/params.lmp).
    ContactModel::Linear(LinearSpringDashpot::new(
        10.0,
        10.0 * 2.0 / 7.0,
        0.9,
        0.9,
        friction,
    ))
}

fn domain(width: f64) -> ParticleBox {
    ParticleBox::periodic_over_floor([width, width, 0.01])
}

/// `count` grains poured into a periodic box of `width`, on a rough layer when asked.
fn poured_bed(count: usize, width: f64, friction: f64, rough: bool, skin: f64) -> DemModel {
    let domain = domain(width);
    let mut particles = Particles::default();
    let mut random = Random::new(20261213);
    if rough {
        bed::rough_layer(
            &mut particles,
            &domain,
            DIAMETER,
            DENSITY,
            true,
            &mut random,
        );
    }
    let height = count as f64 * DIAMETER.powi(3) / (width * width) * 2.5 + 4.0 * DIAMETER;
    bed::random_insertion(
        &mut particles,
        &domain,
        &SizeDistribution::Uniform(DIAMETER),
        DENSITY,
        count,
        [1.5 * DIAMETER, 1.5 * DIAMETER + height],
        &mut random,
    )
    .unwrap();
    DemModel::new(particles, domain, law(friction), skin)
}

fn settle(model: &mut DemModel) -> bed::SettleReport {
    let dt = model.contact_time(0.0) / 20.0;
    bed::settle(model, dt, 200.0, 1e-8, 0.02, 0.5)
}

/// Solid fraction in the bulk of a bed, away from the floor and the free surface.
fn bulk_solid_fraction(model: &DemModel) -> f64 {
    bed::packing(&model.particles, &model.domain).bulk_solid_fraction
}

#[test]
fn a_settled_frictional_bed_packs_loosely_and_the_floor_carries_its_weight() {
    let mut model = poured_bed(1000, 10.0 * DIAMETER, 0.4, false, 0.1 * DIAMETER);
    let report = settle(&mut model);
    assert!(report.converged, "{report:?}");
    let fraction = bulk_solid_fraction(&model);
    let weight: f64 = model.particles.mass.iter().sum::<f64>() * 9.81;
    let carried = model.statistics.wall_force[2];
    println!(
        "mu = 0.4: solid fraction {fraction:.4}, floor carries {:.5} of the weight ({} steps, {:.3} s)",
        carried / weight,
        report.steps,
        report.time
    );
    assert!(
        (0.57..0.62).contains(&fraction),
        "solid fraction {fraction}"
    );
    assert!(
        (carried / weight - 1.0).abs() < 0.005,
        "floor carries {carried} of {weight}"
    );
}

#[test]
fn a_frictionless_bed_packs_near_random_close_packing() {
    // Frictionless grains keep rearranging slowly at the free surface, so the kinetic energy
    // criterion is not waited for: the bulk is compact after 0.15 s.
    let mut model = poured_bed(1000, 10.0 * DIAMETER, 0.0, false, 0.1 * DIAMETER);
    let dt = model.contact_time(0.0) / 20.0;
    model.settling_damping = 200.0;
    while model.time < 0.15 {
        model.step(dt);
    }
    let fraction = bulk_solid_fraction(&model);
    println!("mu = 0: solid fraction {fraction:.4}");
    assert!(
        (0.62..0.65).contains(&fraction),
        "solid fraction {fraction}"
    );
}

#[test]
fn a_bed_on_fixed_grains_does_not_slide_as_a_block() {
    // Settle a bed on a rough layer, then push it with a horizontal body force of 0.2 g (below
    // the friction limit) and compare with the same bed on a smooth, frictionless floor.
    let mut rough = poured_bed(700, 10.0 * DIAMETER, 0.4, true, 0.1 * DIAMETER);
    settle(&mut rough);
    let mut smooth = poured_bed(700, 10.0 * DIAMETER, 0.4, false, 0.1 * DIAMETER);
    settle(&mut smooth);
    smooth.wall_law = law(0.0);
    let push = 0.2 * 9.81;
    let duration = 0.02;
    for model in [&mut rough, &mut smooth] {
        model.body_acceleration = [push, 0.0, 0.0];
        let start = model.time;
        let dt = model.contact_time(0.0) / 20.0;
        while model.time - start < duration {
            model.step(dt);
        }
    }
    let (rough_velocity, smooth_velocity) = (mean_velocity(&rough), mean_velocity(&smooth));
    println!(
        "after the push: rough bed {rough_velocity:.3e} m/s, smooth floor {smooth_velocity:.3e} m/s"
    );
    assert!(
        smooth_velocity > 0.5 * push * duration,
        "the block should slide on the smooth floor"
    );
    assert!(
        rough_velocity.abs() < 0.01 * smooth_velocity,
        "the rough bed slid: {rough_velocity}"
    );
}

/// The contact stress on a plane is what the grains above it weigh and what they are pushed
/// with: a bed on fixed grains at rest under its weight and a horizontal body force of 0.2 g
/// (below the friction limit, so it holds) has sigma_c(h) = sum_{above h} m g / A and
/// tau_c(h) = sum_{above h} 0.2 m g / A on every plane through it, where the balance of the
/// grains above h leaves the contacts across h to carry both (no fluid, so no buoyancy). The
/// settling stage's drag damps the elastic waves the push starts (without it the bed rings and
/// the planes carry 1-2 % more or less than the grains above weigh at a given instant); the
/// bed then creeps at 2e-6 m/s and every plane carries its load to within 0.06 % of the bed's
/// whole weight per unit area (2026-12-25): 0.2 % is allowed. The same holds with most of the
/// bed asleep, where the pairs of two sleeping grains are not in the neighbour list.
#[test]
fn the_contact_stress_on_a_plane_carries_the_grains_above_it() {
    let mut model = poured_bed(700, 10.0 * DIAMETER, 0.4, true, 0.1 * DIAMETER);
    settle(&mut model);
    let push = 0.2 * 9.81;
    model.body_acceleration = [push, 0.0, 0.0];
    // The settling stage's drag damps the elastic waves the push starts; at rest it is zero.
    model.settling_damping = 200.0;
    let dt = model.contact_time(0.0) / 20.0;
    let start = model.time;
    while model.time - start < 0.05 {
        model.step(dt);
    }
    let speed = mean_velocity(&model);
    println!("mean velocity after the push: {speed:.3e} m/s");
    let p = &model.particles;
    let mobile: Vec<usize> = (0..p.len()).filter(|&i| !p.fixed[i]).collect();
    let top = mobile.iter().map(|&i| p.position[i][2]).fold(0.0, f64::max);
    let area = model.domain.size[0] * model.domain.size[1];
    // Planes from the top of the rough layer (its centres at about D / 2) up through the bed,
    // and one above every grain.
    let planes: Vec<f64> = (0..12)
        .map(|k| 1.2 * DIAMETER + k as f64 * (top - 1.2 * DIAMETER) / 11.0)
        .chain([top + DIAMETER])
        .collect();
    // The same bed asleep: the list leaves out the pairs of two sleeping grains, whose
    // histories the sleep keeps aside; the planes must carry the same loads through them.
    let mut asleep = model.clone();
    asleep.sleep = Some(Sleep::new(SleepParameters {
        speed: 1e-3,
        time: 0.002,
        wake_load: 0.1,
    }));
    for _ in 0..2000 {
        asleep.step(dt);
        asleep.update_sleep(dt, |_| 0.0);
    }
    let sleeping = (0..p.len())
        .filter(|&i| asleep.particles.is_asleep(i))
        .count();
    println!("{sleeping} of {} mobile grains asleep", mobile.len());
    assert!(sleeping > mobile.len() / 2, "{sleeping} asleep");
    let stress = model.contact_stress(&planes);
    let stress_asleep = asleep.contact_stress(&planes);
    for (k, &plane) in planes.iter().enumerate() {
        let above: f64 = mobile
            .iter()
            .filter(|&&i| p.position[i][2] >= plane)
            .map(|&i| p.mass[i])
            .sum();
        let (weight, load) = (above * 9.81 / area, above * push / area);
        println!(
            "h = {:.2} D: sigma_c {:.5} Pa (weight {weight:.5}), tau_c {:.5} Pa (load {load:.5})",
            plane / DIAMETER,
            stress.normal[k],
            stress.shear[k]
        );
        let scale = 9.81 * p.mass.iter().sum::<f64>() / area;
        assert!(
            (stress.normal[k] - weight).abs() < 2e-3 * scale,
            "plane {k}: sigma_c {} against {weight}",
            stress.normal[k]
        );
        assert!(
            (stress.shear[k] - load).abs() < 2e-3 * scale,
            "plane {k}: tau_c {} against {load}",
            stress.shear[k]
        );
        assert!(
            (stress_asleep.normal[k] - weight).abs() < 2e-3 * scale
                && (stress_asleep.shear[k] - load).abs() < 2e-3 * scale,
            "plane {k} asleep: sigma_c {} against {weight}, tau_c {} against {load}",
            stress_asleep.normal[k],
            stress_asleep.shear[k]
        );
    }
    assert_eq!(stress.normal[planes.len() - 1], 0.0);
}

/// Mean x-velocity of the mobile grains (m/s).
fn mean_velocity(model: &DemModel) -> f64 {
    let p = &model.particles;
    let mobile: Vec<usize> = (0..p.len()).filter(|&i| !p.fixed[i]).collect();
    mobile.iter().map(|&i| p.velocity[i][0]).sum::<f64>() / mobile.len() as f64
}

fn settled_positions(threads: usize, skin: f64) -> Vec<[f64; 3]> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| {
        // More grains than SERIAL_PARTICLES, so that 2 threads take the parallel paths.
        let mut model = poured_bed(2500, 12.0 * DIAMETER, 0.4, true, skin);
        assert!(model.particles.len() > sheetflow::particles::SERIAL_PARTICLES);
        let dt = model.contact_time(0.0) / 20.0;
        model.settling_damping = 100.0;
        for _ in 0..3000 {
            model.step(dt);
        }
        println!(
            "threads {threads}, skin {skin:e}: {} list builds",
            model.neighbours.builds
        );
        model.particles.position
    })
}

#[test]
fn results_do_not_depend_on_threads_or_list_rebuilds() {
    let reference = settled_positions(1, 0.1 * DIAMETER);
    assert_eq!(
        reference,
        settled_positions(2, 0.1 * DIAMETER),
        "1 vs 2 threads"
    );
    assert_eq!(
        reference,
        settled_positions(2, 0.02 * DIAMETER),
        "skin 0.1 D vs 0.02 D"
    );
}

/// The contact histories of all listed pairs, keyed by the pair's ids (owner first).
fn histories_by_id(
    model: &DemModel,
) -> std::collections::BTreeMap<(u64, u64), sheetflow::particles::contact::ContactHistory> {
    let p = &model.particles;
    let mut out = std::collections::BTreeMap::new();
    for (index, chunk) in model.neighbours.chunks.iter().enumerate() {
        for local in 0..chunk.offsets.len() - 1 {
            let owner = p.id[index * sheetflow::particles::neighbours::CHUNK + local];
            for k in chunk.offsets[local]..chunk.offsets[local + 1] {
                let partner = p.id[chunk.neighbours[k] as usize];
                out.insert((owner, partner), chunk.history[k]);
            }
        }
    }
    out
}

/// Positions by id.
fn positions_by_id(model: &DemModel) -> std::collections::BTreeMap<u64, [f64; 3]> {
    let p = &model.particles;
    (0..p.len()).map(|i| (p.id[i], p.position[i])).collect()
}

/// Sorting the grains in memory in the middle of a run (as long runs do every
/// `SORT_INTERVAL` steps) is a relabelling only: every listed pair keeps its owner and its
/// contact history exactly, and the run goes on along the same trajectory — 500 steps later
/// every grain is where the unsorted run puts it to within 1e-9 D (the sums over a grain's
/// contacts are taken in another order, so the last bits differ).
#[test]
fn a_spatial_sort_keeps_every_history_and_the_trajectory() {
    let mut model = poured_bed(3000, 12.0 * DIAMETER, 0.4, true, 0.1 * DIAMETER);
    let dt = model.contact_time(0.0) / 20.0;
    model.settling_damping = 50.0;
    for _ in 0..8000 {
        model.step(dt);
    }
    let mut sorted = model.clone();
    sorted.sort_spatially();
    let moved = (0..model.particles.len())
        .filter(|&i| model.particles.id[i] != sorted.particles.id[i])
        .count();
    assert!(moved > 2000, "the sort moved only {moved} grains");
    let histories = histories_by_id(&model);
    let in_contact = histories.values().filter(|h| h.stretch != [0.0; 3]).count();
    println!("{in_contact} pairs with a history");
    assert!(in_contact > 1000, "{in_contact} pairs with a history");
    assert_eq!(histories, histories_by_id(&sorted));
    for _ in 0..500 {
        model.step(dt);
        sorted.step(dt);
    }
    let (a, b) = (positions_by_id(&model), positions_by_id(&sorted));
    let largest = a
        .iter()
        .map(|(id, p)| {
            let q = b[id];
            (0..3).map(|d| (p[d] - q[d]).abs()).fold(0.0, f64::max)
        })
        .fold(0.0, f64::max);
    println!(
        "largest difference after 500 steps: {:.3e} D",
        largest / DIAMETER
    );
    assert!(largest < 1e-9 * DIAMETER, "{:.3e} D", largest / DIAMETER);
}

/// A settled bed whose top 5 D are sheared: the grains there move along x at up to 1 m/s
/// (linearly from rest), as the sheet layer of a wave crest does.
fn sheared_bed() -> DemModel {
    let mut model = poured_bed(3000, 12.0 * DIAMETER, 0.4, true, 0.2 * DIAMETER);
    let dt = model.contact_time(0.0) / 20.0;
    bed::settle(&mut model, dt, 200.0, 1e-6, 0.02, 0.2);
    let shear_bottom = bed::packing(&model.particles, &model.domain).top - 5.0 * DIAMETER;
    let p = &mut model.particles;
    for i in 0..p.len() {
        let height = p.position[i][2] - shear_bottom;
        if !p.fixed[i] && height > 0.0 {
            p.velocity[i][0] = (height / (5.0 * DIAMETER)).min(1.0);
        }
    }
    model
}

/// `steps` DEM steps of `model` with a fresh Verlet list of `skin` (m) on `threads` threads:
/// the final positions, the list builds, and how many builds the classic test (one grain
/// moved half the skin) would have made on the same trajectory.
fn shear(model: &DemModel, skin: f64, threads: usize, steps: usize) -> (Vec<[f64; 3]>, u64, u64) {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| {
        let mut model = model.clone();
        model.neighbours = sheetflow::particles::neighbours::NeighbourList::new(skin);
        let dt = model.contact_time(0.0) / 20.0;
        let mut classic_reference = model.particles.position.clone();
        let mut classic_builds = 1;
        for _ in 0..steps {
            model.step(dt);
            let moved = model
                .particles
                .position
                .iter()
                .zip(&classic_reference)
                .map(|(p, q)| {
                    let d = sheetflow::particles::skin::displacement(&model.domain, *p, *q);
                    d.iter().map(|x| x * x).sum::<f64>()
                })
                .fold(0.0, f64::max);
            if moved > 0.25 * skin * skin {
                classic_reference.clone_from(&model.particles.position);
                classic_builds += 1;
            }
        }
        (
            model.particles.position,
            model.neighbours.builds,
            classic_builds,
        )
    })
}

/// The rebuild test by slabs (`particles::skin`) never misses a contact: a sheared bed follows,
/// bit for bit, the trajectory it follows with a list five times as wide, on one thread and on
/// two (3000 grains: the force loop runs in parallel). In the shear it rebuilds at most half as
/// often as the classic test would. (The bound is rigorous, so it leaves a margin: loosened
/// threefold it lets contacts be missed here and this test fails; the unit tests of
/// `particles::skin` check the bound itself pair by pair.)
#[test]
fn a_sheared_bed_misses_no_contact_and_rebuilds_less_than_the_classic_test() {
    let model = sheared_bed();
    let steps = 400;
    let (narrow, builds, classic_builds) = shear(&model, 0.2 * DIAMETER, 1, steps);
    println!("skin 0.2 D: {builds} list builds; the classic test: {classic_builds}");
    assert!(
        builds >= 5,
        "{builds} builds: the test does not exercise the rebuilds"
    );
    assert!(2 * builds <= classic_builds, "{builds} vs {classic_builds}");
    let (wide, wide_builds, _) = shear(&model, 1.0 * DIAMETER, 1, steps);
    println!("skin 1 D: {wide_builds} list builds");
    let differing = |other: &[[f64; 3]]| narrow.iter().zip(other).filter(|(a, b)| a != b).count();
    assert_eq!(
        differing(&wide),
        0,
        "grains off the trajectory: skin 0.2 D vs 1 D"
    );
    let (two_threads, _, _) = shear(&model, 0.2 * DIAMETER, 2, steps);
    assert_eq!(
        differing(&two_threads),
        0,
        "grains off the trajectory: 1 vs 2 threads"
    );
}
