//! Hindered settling: a homogeneous suspension of 0.2 mm quartz at solid fraction phi
//! in a box periodic in x and y settles, away from its top and bottom fronts, at
//! Richardson & Zaki's (1954) velocity `w = w0 eps^n` relative to the box (zero net volume
//! flux), with w0 the Schiller–Naumann terminal velocity and their
//! `n = 4.45 Re_t^-0.1` (1 < Re_t < 500, no wall correction; Re_t = w0 D / nu = 5 here, n = 3.79).
//! Required: within 10 %, the scatter of the correlation itself, which Di Felice's law (fitted
//! to fluidisation and sedimentation data) meets. Koch–Hill and Beetstra, fits to lattice-Boltzmann drag on *fixed* random arrays, predict
//! 17–44 % slower settling than Richardson–Zaki at phi = 0.05–0.3 (mobile grains feel less drag
//! than fixed arrays); for Koch–Hill the test checks instead that the simulated suspension settles
//! at the law's own homogeneous prediction: `K(eps, s) s = eps (rho_s - rho) g V` (the dynamic
//! pressure gradient carries the suspension's excess weight) with `w = eps s` (zero volume flux).
//! Soft contacts (k_n = 0.5 N/m) keep the DEM step at 1.6e-5 s; grains
//! collide at a few cm/s at most, so overlaps stay near 1 % of D.

mod common;

use common::TestCase;

use sheetflow::coupling::drag::DragInput;

const D: f64 = 2e-4;
const RHO: f64 = 998.0;
const MU: f64 = 1e-3;
const RHO_S: f64 = 2650.0;

fn terminal_velocity() -> f64 {
    common::schiller_naumann_terminal_velocity(D, RHO_S, RHO, MU)
}

/// Mean settling velocity (m/s, positive down) of the grains in the middle of the box.
fn hindered_velocity(solid_fraction: f64, drag: &str) -> f64 {
    let size = [3.2e-3, 3.2e-3, 1.28e-2];
    let volume = size[0] * size[1] * size[2];
    let count = (solid_fraction * volume / (std::f64::consts::PI / 6.0 * D.powi(3))).round();
    let mut simulation = TestCase::periodic_box(size, [4, 4, 16], "no_slip", "no_slip")
        .fluid(RHO, MU)
        .set("particles.diameter", D)
        .set("particles.density", RHO_S)
        .set("particles.count", count as i64)
        .set("particles.insert_between", vec![1.1e-4, size[2] - 1.1e-4])
        .set("particles.seed", 7)
        .set("contact.normal_stiffness", 0.5)
        .set("contact.restitution", 0.9)
        .set("contact.tangential_restitution", 0.9)
        .set("contact.friction", 0.3)
        .set("coupling.drag", drag)
        .set("coupling.kernel_width", 0.0)
        .time(0.05, 2.5e-4)
        .simulation();
    let (mut sum, mut samples) = (0.0, 0.0);
    for step in 0..10 {
        common::advance_to(&mut simulation, 0.03 + 0.002 * step as f64);
        let p = &simulation.model.dem.as_ref().unwrap().particles;
        let middle: Vec<usize> = (0..p.len())
            .filter(|&i| (0.35 * size[2]..0.65 * size[2]).contains(&p.position[i][2]))
            .collect();
        sum += -middle.iter().map(|&i| p.velocity[i][2]).sum::<f64>() / middle.len() as f64;
        samples += 1.0;
    }
    sum / samples
}

/// How far measured hindered settling scatters about Richardson & Zaki's correlation: about
/// 10 % (Garside & Al-Dibouni 1977); the runs here fall 4-9 % below it.
const RICHARDSON_ZAKI_SCATTER: f64 = 0.10;

fn richardson_zaki(solid_fraction: f64) -> f64 {
    let w0 = terminal_velocity();
    let exponent = 4.45 * (RHO * w0 * D / MU).powf(-0.1);
    w0 * (1.0 - solid_fraction).powf(exponent)
}

/// The homogeneous settling velocity a drag law predicts (m/s), by bisection on the slip.
fn law_prediction(drag: &str, solid_fraction: f64) -> f64 {
    let law = common::drag_model(drag);
    let eps = 1.0 - solid_fraction;
    let volume = std::f64::consts::PI / 6.0 * D.powi(3);
    let weight = eps * (RHO_S - RHO) * 9.81 * volume;
    let (mut low, mut high) = (0.0, 1.0);
    for _ in 0..100 {
        let slip = 0.5 * (low + high);
        let input = DragInput {
            porosity: eps,
            slip,
            diameter: D,
            density: RHO,
            viscosity: MU,
        };
        if law.coefficient(&input) * slip > weight {
            high = slip;
        } else {
            low = slip;
        }
    }
    eps * 0.5 * (low + high)
}

fn compare(solid_fraction: f64, drag: &str, expected: f64, what: &str, tolerance: f64) {
    let measured = hindered_velocity(solid_fraction, drag);
    let error = (measured - expected) / expected;
    println!(
        "{drag}, phi = {solid_fraction}: w = {measured:.5} m/s, {what} {expected:.5} m/s, {:+.1} %",
        100.0 * error
    );
    assert!(
        error.abs() < tolerance,
        "{drag}, phi = {solid_fraction}: {:+.1} %",
        100.0 * error
    );
}

#[test]
fn dilute_suspensions_settle_at_the_richardson_zaki_velocity() {
    for solid_fraction in [0.05, 0.1] {
        compare(
            solid_fraction,
            "di_felice",
            richardson_zaki(solid_fraction),
            "Richardson-Zaki",
            RICHARDSON_ZAKI_SCATTER,
        );
    }
}

#[test]
fn dense_suspensions_settle_at_the_richardson_zaki_velocity() {
    for solid_fraction in [0.2, 0.3] {
        compare(
            solid_fraction,
            "di_felice",
            richardson_zaki(solid_fraction),
            "Richardson-Zaki",
            RICHARDSON_ZAKI_SCATTER,
        );
    }
}

#[test]
fn a_koch_hill_suspension_settles_at_the_laws_own_velocity() {
    for solid_fraction in [0.05, 0.2] {
        let expected = law_prediction("koch_hill", solid_fraction);
        compare(
            solid_fraction,
            "koch_hill",
            expected,
            "Koch-Hill homogeneous",
            0.05,
        );
        let below = (expected - richardson_zaki(solid_fraction)) / richardson_zaki(solid_fraction);
        println!(
            "  Koch-Hill's prediction is {:+.1} % from Richardson-Zaki",
            100.0 * below
        );
    }
}
