//! Turbulent dispersion (`coupling.turbulent_dispersion`) in a clear open channel with the
//! mixing-length closure, spun up without grains to its steady state (30 s), into which 800
//! neutrally buoyant 1 mm tracers are released at mid-depth (one-way coupling):
//!
//! - after 0.3 s, about a correlation time at the release height, the tracers' vertical
//!   velocity has the variance of the walk, the closure's Reynolds stress R = nu_t |dU/dz| at
//!   the release height, within 15 % (the tracers' response time, 55 ms, damps it by a few per
//!   cent; sampling error 5 %; measured 0.95);
//! - after 2 s, several correlation times, the variance of their heights lies within 0.8-1.2
//!   of that of the 1-D diffusion equation `dc/dt = d/dz (nu_t(z) dc/dz)` (zero flux at bed
//!   and lid, solved here by finite differences from the run's own nu_t(z)): the walk's
//!   well-mixed drift makes it diffusion with nu_t, where the eddy-lifetime walk it replaced
//!   spread 1.48 times faster (sampling error of the variance 5 %; measured 0.93);
//! - without dispersion the tracers stay at their height.

mod common;

use common::TestCase;

const DEPTH: f64 = 0.05;
const FRICTION_VELOCITY: f64 = 0.02;
const RELEASE: f64 = 0.025;
const END: f64 = 2.0;
const SPIN_UP: f64 = 30.0;

fn tracer_case(dispersion: bool, directory: &std::path::Path) -> TestCase {
    let file = directory.join("tracers.csv");
    let mut rows = String::from("id,x,y,z,diameter,density,fixed,vx,vy,vz,wx,wy,wz\n");
    let (nx, ny) = (40, 20);
    for i in 0..nx {
        for j in 0..ny {
            let id = i * ny + j;
            let x = (i as f64 + 0.5) * 0.1 / nx as f64;
            let y = (j as f64 + 0.5) * 0.05 / ny as f64;
            rows.push_str(&format!(
                "{id},{x},{y},{RELEASE},1e-3,998.0,0,0,0,0,0,0,0\n"
            ));
        }
    }
    std::fs::write(&file, rows).unwrap();
    clear_case()
        .set("particles.diameter", 1e-3)
        .set("particles.density", 998.0)
        .set("particles.file", file.display().to_string())
        .set("contact.normal_stiffness", 20.0)
        .set("coupling.drag", "schiller_naumann")
        .set("coupling.mode", "one_way")
        .set("coupling.kernel_width", 0.0)
        .set("coupling.turbulent_dispersion", dispersion)
}

/// The case without tracers (the spin-up): a log law of u* over the rough bed, held by the
/// body force u*^2 / H.
fn clear_case() -> TestCase {
    let roughness = 1e-6 / (9.0 * FRICTION_VELOCITY);
    TestCase::periodic_box([0.1, 0.05, DEPTH], [4, 2, 50], "no_slip", "free_slip")
        .set("fluid.density", 998.0)
        .set("fluid.turbulence", "mixing_length")
        .set_toml(
            "fluid.initial_velocity",
            &format!(
                "{{ log_law = {{ friction_velocity = {FRICTION_VELOCITY}, bed = 0.0, roughness = {roughness} }} }}"
            ),
        )
        .constant_forcing(FRICTION_VELOCITY * FRICTION_VELOCITY / DEPTH)
        .time(SPIN_UP + END, 1e-3)
}

/// What the tracers did: the variance of their vertical velocity (m^2/s^2) 0.3 s after the
/// release and the closure's R there, the variance of their heights (m^2) after `END`, and the
/// nu_t profile at the end.
struct Spread {
    velocity_variance: f64,
    reynolds_stress: f64,
    variance: f64,
    nu_t: Vec<f64>,
}

fn variance(values: impl Iterator<Item = f64> + Clone) -> f64 {
    let n = values.clone().count() as f64;
    let mean = values.clone().sum::<f64>() / n;
    values.map(|v| (v - mean).powi(2)).sum::<f64>() / n
}

fn spread(dispersion: bool) -> Spread {
    let directory = common::scratch("dispersion", if dispersion { "on" } else { "off" });
    let mut clear = clear_case().simulation();
    common::advance_to(&mut clear, SPIN_UP);
    let mut simulation = tracer_case(dispersion, &directory).simulation();
    simulation
        .model
        .fluid
        .restore(clear.model.fluid.state())
        .unwrap();
    common::advance_to(&mut simulation, SPIN_UP + 0.3);
    let particles = &simulation.model.dem.as_ref().unwrap().particles;
    let velocity_variance = variance(particles.velocity.iter().map(|v| v[2]));
    let profile = sheetflow::coupling::dispersion::EddyProfile::of(&simulation.model.fluid);
    let reynolds_stress = profile.at(RELEASE).variance;
    common::advance_to(&mut simulation, SPIN_UP + END);
    let particles = &simulation.model.dem.as_ref().unwrap().particles;
    let model = &simulation.model.fluid;
    Spread {
        velocity_variance,
        reynolds_stress,
        variance: variance(particles.position.iter().map(|p| p[2])),
        nu_t: sheetflow::diagnostics::profile(model, &model.eddy_viscosity),
    }
}

/// Variance (m^2) at `END` of a unit pulse at `RELEASE` diffusing with `nu_t` on the cells.
fn diffusion_variance(nu_t: &[f64]) -> f64 {
    let layers = nu_t.len();
    let dz = DEPTH / layers as f64;
    let mut c = vec![0.0; layers];
    c[(RELEASE / dz) as usize] = 1.0;
    let largest = nu_t.iter().copied().fold(0.0, f64::max);
    let dt = 0.2 * dz * dz / largest;
    let steps = (END / dt).ceil() as usize;
    let dt = END / steps as f64;
    for _ in 0..steps {
        let flux: Vec<f64> = (0..=layers)
            .map(|face| {
                if face == 0 || face == layers {
                    0.0
                } else {
                    let d = 0.5 * (nu_t[face - 1] + nu_t[face]);
                    -d * (c[face] - c[face - 1]) / dz
                }
            })
            .collect();
        for k in 0..layers {
            c[k] -= dt * (flux[k + 1] - flux[k]) / dz;
        }
    }
    let z = |k: usize| (k as f64 + 0.5) * dz;
    let mass: f64 = c.iter().sum();
    let mean = (0..layers).map(|k| c[k] * z(k)).sum::<f64>() / mass;
    (0..layers)
        .map(|k| c[k] * (z(k) - mean).powi(2))
        .sum::<f64>()
        / mass
}

#[test]
fn tracers_spread_as_the_closure_eddy_diffusivity_says() {
    let walk = spread(true);
    let expected = diffusion_variance(&walk.nu_t);
    println!(
        "tracer w variance {:.3e} against R = {:.3e} m^2/s^2; spread {:.3} mm against {:.3} mm by diffusion with nu_t (max {:.2e} m^2/s)",
        walk.velocity_variance,
        walk.reynolds_stress,
        1e3 * walk.variance.sqrt(),
        1e3 * expected.sqrt(),
        walk.nu_t.iter().copied().fold(0.0, f64::max)
    );
    let ratio = walk.velocity_variance / walk.reynolds_stress;
    assert!(
        (ratio - 1.0).abs() < 0.15,
        "velocity variance / R = {ratio}"
    );
    let ratio = walk.variance / expected;
    assert!(
        (0.8..1.2).contains(&ratio),
        "spread variance / diffusion = {ratio}"
    );
    let still = spread(false);
    assert!(
        still.variance < 1e-3 * expected,
        "without dispersion: {}",
        still.variance
    );
    assert!(still.velocity_variance < 1e-3 * walk.reynolds_stress);
}
