//! Tilted gravity (`forcing.slope`): over a bed of slope S = sin(alpha) the weight of each phase
//! drives it, not a pressure gradient. In a box far from its walls the water accelerates as
//! `g S t`, and a grain released in it is pulled along the slope by its own weight `m g S`, so
//! it keeps pace with the water (in the water's frame the along-slope pull vanishes) while it
//! settles under `g cos(alpha)` at its Schiller–Naumann terminal velocity. The same push given as
//! a driving pressure gradient `a = g S` acts on the grain with `rho V a` only, and the grain
//! lags the water by the x part of its terminal slip under the effective gravity
//! `sqrt(a^2 + g^2)`: the test tells the two apart.

mod common;

use common::TestCase;

const RHO: f64 = 998.0;
const MU: f64 = 1.0e-3;
const RHO_S: f64 = 2650.0;
const DIAMETER: f64 = 5e-4;
const SLOPE: f64 = 0.05;
const END: f64 = 0.25;

/// Release one grain in a tall periodic box driven by `forcing`; return the grain's velocity
/// (m/s) at the end.
fn release(forcing: fn(TestCase) -> TestCase, name: &str) -> [f64; 3] {
    let cell = 4.0 * DIAMETER;
    let size = [16.0 * cell, 16.0 * cell, 48.0 * cell];
    let directory = common::scratch("slope", name);
    let file = directory.join("grain.csv");
    std::fs::write(
        &file,
        format!(
            "id,x,y,z,diameter,density,fixed,vx,vy,vz,wx,wy,wz\n0,{},{},{},{DIAMETER},{RHO_S},0,0,0,0,0,0,0\n",
            0.5 * size[0] + 0.3 * cell,
            0.5 * size[1] + 0.2 * cell,
            0.85 * size[2]
        ),
    )
    .unwrap();
    let case = TestCase::periodic_box(size, [16, 16, 48], "no_slip", "no_slip")
        .fluid(RHO, MU)
        .grains_from(&file, DIAMETER)
        .set("coupling.drag", "schiller_naumann")
        .set("coupling.mode", "one_way")
        .set("coupling.kernel_width", 0.0)
        .time(END, 5e-4);
    let mut simulation = forcing(case).simulation();
    common::advance_to(&mut simulation, END);
    simulation.model.dem.as_ref().unwrap().particles.velocity[0]
}

#[test]
fn a_grain_on_a_slope_keeps_pace_with_the_water_and_settles_under_the_normal_gravity() {
    let velocity = release(|case| case.set("forcing.slope", SLOPE), "tilted");
    let water = 9.81 * SLOPE * END;
    let cosine = (1.0 - SLOPE * SLOPE).sqrt();
    let terminal =
        common::schiller_naumann_terminal_velocity_under(9.81 * cosine, DIAMETER, RHO_S, RHO, MU);
    println!(
        "slope: v_x = {:.6} m/s against g S t = {water:.6}; w = {:.6} against {terminal:.6}",
        velocity[0], -velocity[2]
    );
    assert!(
        (velocity[0] / water - 1.0).abs() < 5e-3,
        "v_x = {}",
        velocity[0]
    );
    assert!(
        (-velocity[2] / terminal - 1.0).abs() < 5e-3,
        "w = {}",
        -velocity[2]
    );
}

/// The same push given as a pressure gradient: in the water's frame the grain now feels
/// `-(rho_s - rho) V a` along x besides `-(rho_s - rho) V g` down, so its slip is the
/// terminal velocity under the effective gravity `sqrt(a^2 + g^2)`, pointing along it, and the
/// grain trails the water by that slip's x part (about 4 mm/s here, 3 % of the water's speed).
/// The bound is the tilted test's: the same grid, step and interpolation give the same error in
/// the water's speed at the grain, 5e-3 of it, here about 15 % of the lag.
#[test]
fn the_same_push_as_a_pressure_gradient_leaves_the_grain_behind() {
    let velocity = release(|case| case.constant_forcing(9.81 * SLOPE), "pressure");
    let push = 9.81 * SLOPE;
    let water = push * END;
    let effective_gravity = push.hypot(9.81);
    let slip = common::schiller_naumann_terminal_velocity_under(
        effective_gravity,
        DIAMETER,
        RHO_S,
        RHO,
        MU,
    );
    let expected = water - slip * push / effective_gravity;
    println!(
        "pressure gradient: v_x = {:.6} m/s against {expected:.6} (the water's {water:.6})",
        velocity[0]
    );
    assert!(
        (velocity[0] - expected).abs() < 5e-3 * water,
        "v_x = {}, expected {expected}",
        velocity[0]
    );
}
