//! A dilute suspension of fine sand in a steady open channel under the k–ε column closure
//! reaches the Rouse profile (docs/theory.md §3, turbulent dispersion).
//!
//! The channel (50 mm deep, no-slip floor, free-slip lid, 50 layers) is spun up without
//! grains to the closure's steady state under a body force u*^2 / h (u* = 0.05 m/s). Grains of
//! 0.13 mm quartz (Schiller–Naumann settling velocity w_s = 12.6 mm/s; Rouse number
//! P = w_s / (kappa u*) = 0.61) are released uniformly over the depth, one-way coupled (so
//! dilute that they neither touch nor load the flow), and kicked by the walk of the closure's k
//! and ε (sigma^2 = 2k/3, T = 0.135 k/ε, crossing trajectories). Where settling and turbulent
//! diffusion balance, zero net flux at every height gives the generalised Rouse profile of the
//! closure's own eddy viscosity:
//!
//! `ln c(z) = ln c(z_ref) - (1 / beta) int_{z_ref}^z w_s / nu_t(z') dz'`,
//!
//! with beta the ratio of the grains' diffusivity to nu_t. The walk's diffusivity is
//! sigma^2 T = nu_t for a tracer; a settling grain that slips through the eddies at w_s sees
//! them decorrelate sooner, T_z = T / sqrt(1 + w_s^2 / sigma^2), a reduction of 1-3 % over the
//! fitted range here (sigma = 30-50 mm/s). So beta must be 1 within the sampling error of the
//! fit: the test fits beta by least squares over 0.1 h to 0.8 h, from snapshots of the grains'
//! heights every 0.05 s over the last half of the run, and accepts 0.85-1.15 (measured 0.980
//! on 2026-12-24; the profile follows the fitted curve within 6 % in every bin).
//!
//! The CI version takes 800 grains over 10 s after the release (the settling time h / w_s is
//! 4 s; 100 s on the 2-core AMD EPYC Zen 3), with contacts soft enough for the walk's
//! impacts on the floor (4 % overlap at 0.15 m/s). The long one, `#[ignore]`d, takes 4000
//! grains over 30 s (`cargo test --release --test rouse -- --ignored --nocapture`): with five
//! times the grains two of them met near the floor at 0.35 m/s and stopped it on the overlap
//! guard at 19 s (2026-12-24), so it takes contacts for 0.4 m/s, a DEM step 2.7 times shorter
//! (estimated at 20 minutes; not yet run to its end with them).

mod common;

use common::TestCase;
use sheetflow::simulation::Simulation;

const DEPTH: f64 = 0.05;
const FRICTION_VELOCITY: f64 = 0.05;
const DIAMETER: f64 = 1.3e-4;
const GRAIN_DENSITY: f64 = 2650.0;
const SPIN_UP: f64 = 30.0;
const KAPPA: f64 = 0.41;

/// The channel without grains.
fn channel() -> TestCase {
    TestCase::periodic_box([0.02, 0.01, DEPTH], [2, 1, 50], "no_slip", "free_slip")
        .set("fluid.density", 1000.0)
        .set("fluid.viscosity", 1e-3)
        .set("fluid.turbulence", "k_epsilon")
        .constant_forcing(FRICTION_VELOCITY * FRICTION_VELOCITY / DEPTH)
}

/// `count` grains spread evenly over the plan and uniformly (by a fixed sequence) over the
/// depth, in a file.
fn grains(count: usize, directory: &std::path::Path) -> std::path::PathBuf {
    let file = directory.join("grains.csv");
    let mut rows = String::from("id,x,y,z,diameter,density,fixed,vx,vy,vz,wx,wy,wz\n");
    let golden = 0.618_033_988_749_895;
    for id in 0..count {
        let fraction = |k: f64| (id as f64 * k).fract();
        let x = 0.02 * fraction(golden);
        let y = 0.01 * fraction(0.754_877_666_246_693);
        let z = DIAMETER + (DEPTH - 2.0 * DIAMETER) * (id as f64 + 0.5) / count as f64;
        rows.push_str(&format!(
            "{id},{x},{y},{z},{DIAMETER},{GRAIN_DENSITY},0,0,0,0,0,0,0\n"
        ));
    }
    std::fs::write(&file, rows).unwrap();
    file
}

/// What the run gave: beta fitted, the profile it was fitted to, and the Rouse number.
struct Fit {
    beta: f64,
    rouse_number: f64,
    /// (height / h, concentration over its mean over the fitted range, generalised Rouse
    /// with the fitted beta over the same mean)
    profile: Vec<(f64, f64, f64)>,
}

/// `count` grains over `run` seconds after the release, with contacts that overlap by 4 % at
/// `impact_speed` (m/s).
fn suspension(count: usize, run: f64, impact_speed: f64) -> Fit {
    let directory = common::scratch("rouse", &format!("{count}"));
    let mut clear = channel().time(SPIN_UP, 5e-4).simulation();
    common::advance_to(&mut clear, SPIN_UP);
    let file = grains(count, &directory);
    let mut simulation = channel()
        .time(SPIN_UP + run, 5e-4)
        .set("particles.diameter", DIAMETER)
        .set("particles.density", GRAIN_DENSITY)
        .set("particles.file", file.display().to_string())
        // Soft contacts: a grain that the walk throws at the floor at `impact_speed` overlaps
        // it by 4 % of D (the guard stops at 10 %).
        .set("contact.target_overlap", 0.04)
        .set("contact.impact_speed", impact_speed)
        .set("time.dem_fraction", 0.2)
        // A wide skin: the grains cross it at the walk's speeds, and each rebuild of the
        // list bins them into cells of D + skin over the whole channel.
        .set("particles.skin", 2.0)
        .set("coupling.drag", "schiller_naumann")
        .set("coupling.mode", "one_way")
        .set("coupling.kernel_width", 0.0)
        .set("coupling.turbulent_dispersion", true)
        .simulation();
    simulation
        .model
        .fluid
        .restore(clear.model.fluid.state())
        .unwrap();
    let settling =
        common::schiller_naumann_terminal_velocity(DIAMETER, GRAIN_DENSITY, 1000.0, 1e-3);
    let bins = 14;
    let (low, high) = (0.1 * DEPTH, 0.8 * DEPTH);
    let width = (high - low) / bins as f64;
    let mut counts = vec![0.0; bins];
    let start = SPIN_UP + 0.5 * run;
    let mut time = SPIN_UP;
    while time < SPIN_UP + run - 1e-9 {
        time += 0.05;
        common::advance_to(&mut simulation, time);
        if time > start {
            tally(&simulation, low, width, &mut counts);
        }
    }
    let model = &simulation.model.fluid;
    let nu_t = sheetflow::diagnostics::profile(model, &model.eddy_viscosity);
    let dz = DEPTH / nu_t.len() as f64;
    // int_{low}^{z} w_s / nu_t dz' at each bin's centre, by the midpoint rule on the layers.
    let exponent = |z: f64| {
        let steps = 400;
        let step = (z - low) / steps as f64;
        (0..steps)
            .map(|n| {
                let height = low + (n as f64 + 0.5) * step;
                let layer = ((height / dz) as usize).min(nu_t.len() - 1);
                settling / (nu_t[layer] + model.parameters.kinematic_viscosity()) * step
            })
            .sum::<f64>()
    };
    let centres: Vec<f64> = (0..bins).map(|b| low + (b as f64 + 0.5) * width).collect();
    let x: Vec<f64> = centres.iter().map(|&z| exponent(z)).collect();
    let y: Vec<f64> = counts.iter().map(|c| c.max(1.0).ln()).collect();
    let slope = least_squares_slope(&x, &y);
    let beta = -1.0 / slope;
    let mean = counts.iter().sum::<f64>() / bins as f64;
    let intercept =
        y.iter().sum::<f64>() / bins as f64 - slope * x.iter().sum::<f64>() / bins as f64;
    let profile = (0..bins)
        .map(|b| {
            (
                centres[b] / DEPTH,
                counts[b] / mean,
                (intercept + slope * x[b]).exp() / mean,
            )
        })
        .collect();
    Fit {
        beta,
        rouse_number: settling / (KAPPA * FRICTION_VELOCITY),
        profile,
    }
}

/// Add the grains in each height bin of `width` from `low` to `counts`.
fn tally(simulation: &Simulation, low: f64, width: f64, counts: &mut [f64]) {
    let particles = &simulation.model.dem.as_ref().unwrap().particles;
    for position in &particles.position {
        let bin = (position[2] - low) / width;
        if bin >= 0.0 && (bin as usize) < counts.len() {
            counts[bin as usize] += 1.0;
        }
    }
}

fn least_squares_slope(x: &[f64], y: &[f64]) -> f64 {
    let n = x.len() as f64;
    let (mean_x, mean_y) = (x.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
    let covariance: f64 = x
        .iter()
        .zip(y)
        .map(|(x, y)| (x - mean_x) * (y - mean_y))
        .sum();
    let variance: f64 = x.iter().map(|x| (x - mean_x).powi(2)).sum();
    covariance / variance
}

fn check(fit: &Fit) {
    println!(
        "Rouse number P = {:.3}; fitted beta = {:.3}",
        fit.rouse_number, fit.beta
    );
    println!("z/h     c/mean  generalised Rouse");
    for (z, c, rouse) in &fit.profile {
        println!("{z:<7.3} {c:<7.3} {rouse:.3}");
    }
    assert!(
        (0.85..1.15).contains(&fit.beta),
        "the suspension's diffusivity is {:.3} of the closure's nu_t",
        fit.beta
    );
}

#[test]
fn a_dilute_suspension_reaches_the_rouse_profile_of_the_closure() {
    check(&suspension(800, 10.0, 0.15));
}

#[test]
#[ignore]
fn a_dilute_suspension_reaches_the_rouse_profile_of_the_closure_long() {
    check(&suspension(4000, 30.0, 0.4));
}
