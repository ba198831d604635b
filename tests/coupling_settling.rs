//! A single quartz grain released in still water reaches its terminal velocity (docs/theory.md §6):
//! `w^2 = 4 (s - 1) g D / (3 C_d(Re))`, Schiller–Naumann `C_d = 24/Re (1 + 0.15 Re^0.687)`,
//! solved here by fixed-point iteration. One-way coupling must match within 0.5 %; four-way
//! coupling on cells of 3.5 D within 3 % (the fluid velocity at the grain then contains part of
//! its own wake: the self-induced velocity error of docs/theory.md §7).

mod common;

use common::TestCase;

const RHO: f64 = 998.0;
const MU: f64 = 1.0e-3;
const RHO_S: f64 = 2650.0;

/// Terminal settling velocity (m/s) by Schiller–Naumann.
fn terminal_velocity(diameter: f64) -> f64 {
    common::schiller_naumann_terminal_velocity(diameter, RHO_S, RHO, MU)
}

/// Settle one quartz grain of `diameter` (m) under Schiller–Naumann drag and return its vertical
/// velocity at the end (m/s).
fn settle(diameter: f64, mode: &str, name: &str, end: f64, dt: f64) -> f64 {
    settle_with(
        diameter,
        RHO_S,
        ("schiller_naumann", 1.0),
        mode,
        name,
        end,
        dt,
    )
}

/// Settle one grain of `diameter` (m) and `density` under the drag law `drag` (its case-file
/// name and `coupling.drag_factor`).
fn settle_with(
    diameter: f64,
    density: f64,
    drag: (&str, f64),
    mode: &str,
    name: &str,
    end: f64,
    dt: f64,
) -> f64 {
    let cell = 4.0 * diameter;
    let size = [16.0 * cell, 16.0 * cell, 48.0 * cell];
    let directory = common::scratch("settling", name);
    let file = directory.join("grain.csv");
    std::fs::write(
        &file,
        format!(
            "id,x,y,z,diameter,density,fixed,vx,vy,vz,wx,wy,wz\n0,{},{},{},{diameter},{density},0,0,0,0,0,0,0\n",
            0.5 * size[0] + 0.3 * cell,
            0.5 * size[1] + 0.2 * cell,
            0.85 * size[2]
        ),
    )
    .unwrap();
    let (drag, drag_factor) = drag;
    let mut simulation = TestCase::periodic_box(size, [16, 16, 48], "no_slip", "no_slip")
        .fluid(RHO, MU)
        .grains_from(&file, diameter)
        .set("coupling.drag", drag)
        .set("coupling.drag_factor", drag_factor)
        .set("coupling.mode", mode)
        .set("coupling.kernel_width", 0.0)
        .time(end, dt)
        .simulation();
    common::advance_to(&mut simulation, end);
    let dem = simulation.model.dem.as_ref().unwrap();
    -dem.particles.velocity[0][2]
}

fn check(diameter: f64, mode: &str, tolerance: f64, end: f64, dt: f64) {
    let expected = terminal_velocity(diameter);
    let name = format!("{mode}-{diameter}");
    let measured = settle(diameter, mode, &name, end, dt);
    let error = (measured - expected) / expected;
    println!(
        "D = {diameter} m, {mode}: w = {measured:.6} m/s, Schiller–Naumann {expected:.6} m/s, error {:.3} %",
        100.0 * error
    );
    assert!(error.abs() < tolerance, "error {:.3} %", 100.0 * error);
}

#[test]
fn fine_sand_grain_one_way() {
    check(2e-4, "one_way", 0.005, 0.08, 2e-4);
}

#[test]
fn fine_sand_grain_four_way() {
    check(2e-4, "four_way", 0.03, 0.08, 2e-4);
}

#[test]
fn medium_sand_grain_one_way() {
    check(5e-4, "one_way", 0.005, 0.25, 5e-4);
}

#[test]
fn medium_sand_grain_four_way() {
    check(5e-4, "four_way", 0.03, 0.25, 5e-4);
}

/// Non-spherical grains: with the drag factor that `sheetflow validate` derives from a measured
/// settling velocity (3 mm PMMA of Revil-Baudard et al. 2015, 0.056-0.059 m/s, the recipe's
/// 0.0575), one grain in still water settles at that velocity (four-way, cells of 4 D: within
/// 3 %, as above), while the sphere alone settles at about 0.1 m/s.
#[test]
fn a_pmma_grain_with_its_drag_factor_settles_at_the_measured_velocity() {
    let measured = 0.0575;
    let factor = sheetflow::coupling::drag::DragModel::DiFelice
        .factor_for_settling_velocity(3e-3, 1190.0, measured, 1000.0, 1e-3);
    let drag = ("di_felice", factor);
    let settled = settle_with(3e-3, 1190.0, drag, "four_way", "pmma", 0.6, 1e-3);
    let sphere = settle_with(
        3e-3,
        1190.0,
        ("di_felice", 1.0),
        "four_way",
        "sphere",
        0.6,
        1e-3,
    );
    println!(
        "PMMA: factor {factor:.3}, w = {settled:.5} m/s (measured {measured}); sphere {sphere:.5}"
    );
    assert!((settled / measured - 1.0).abs() < 0.03, "w = {settled}");
    assert!(sphere > 1.4 * measured, "sphere w = {sphere}");
}
