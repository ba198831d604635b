//! A fluidised bed: water enters through the porous floor (`bottom = { inflow = U }`)
//! above the minimum fluidisation velocity and leaves through the pressure top. At steady state
//! the bed floats: the floor carries (almost) none of its weight, and the dynamic-pressure drop
//! across the bed carries its buoyant weight, `dp = (rho_s - rho) g (1 - eps) H = W' / A`.
//!
//! The lower pressure tap is the floor, its pressure extrapolated from the first two cell
//! centres (`1.5 p_1 - 0.5 p_2`): the first vertical-velocity face above the floor stands for
//! the mixture from the floor up (its own control volume and the floor face's half-cell,
//! `coupling::face_cells`) with one pressure gradient. The upper tap is the top face (p' = 0).
//! The floor's contact load (a few per cent: grains touching the plate) is subtracted.

mod common;

use common::TestCase;

use sheetflow::simulation::Simulation;

const D: f64 = 5e-4;
const RHO: f64 = 998.0;
const RHO_S: f64 = 2650.0;

fn case(inflow: f64) -> TestCase {
    TestCase::periodic_box(
        [4e-3, 4e-3, 2.4e-2],
        [2, 2, 12],
        &format!("{{ inflow = {inflow} }}"),
        "pressure",
    )
    .fluid(RHO, 1e-3)
    .set("particles.diameter", D)
    .set("particles.density", RHO_S)
    .set("particles.count", 600)
    .set("particles.insert_between", vec![3e-4, 9e-3])
    .set("contact.normal_stiffness", 50.0)
    .set("contact.restitution", 0.9)
    .set("contact.tangential_restitution", 0.9)
    .set("contact.friction", 0.3)
    .set("settle.damping", 100.0)
    .set("settle.tolerance", 1e-4)
    .set("settle.min_time", 0.02)
    .set("settle.max_time", 0.3)
    .set("coupling.drag", "koch_hill")
    .set("coupling.kernel_width", 0.0)
    .time(0.6, 5e-4)
}

/// Plane average of the dynamic pressure in layer k.
fn plane_pressure(simulation: &Simulation, k: usize) -> f64 {
    sheetflow::diagnostics::plane_average(
        &simulation.model.fluid,
        &simulation.model.fluid.pressure,
        k,
    )
}

#[test]
fn clear_water_enters_and_leaves_uniformly() {
    let mut simulation = TestCase::periodic_box(
        [4e-3, 4e-3, 2.4e-2],
        [2, 2, 12],
        "{ inflow = 0.01 }",
        "pressure",
    )
    .time(0.05, 1e-3)
    .simulation();
    common::advance_to(&mut simulation, 0.05);
    let model = &simulation.model.fluid;
    let grid = &model.grid;
    for k in 1..=grid.n[2] {
        let w = model.velocity[2][grid.idx(1, 1, k)];
        assert!((w - 0.01).abs() < 1e-12, "w = {w} at face {k}");
    }
    assert!(model.max_divergence() < 1e-10);
}

#[test]
fn a_fluidised_bed_carries_its_buoyant_weight() {
    let inflow = 0.015;
    let mut simulation = case(inflow).simulation();
    simulation.settle().unwrap();
    let (samples, start) = (20, 0.4);
    let mut drop = 0.0;
    let mut floor_load = 0.0;
    for sample in 0..samples {
        let time = start + (0.6 - start) * (sample + 1) as f64 / samples as f64;
        common::advance_to(&mut simulation, time);
        let nz = simulation.model.fluid.grid.n[2];
        let floor = 1.5 * plane_pressure(&simulation, 1) - 0.5 * plane_pressure(&simulation, 2);
        drop += (floor + plane_pressure(&simulation, nz)) / samples as f64;
        floor_load +=
            simulation.model.dem.as_ref().unwrap().statistics.wall_force[2] / samples as f64;
    }
    let dem = simulation.model.dem.as_ref().unwrap();
    let grid = &simulation.model.fluid.grid;
    let area = grid.size[0] * grid.size[1];
    let p = &dem.particles;
    let weight: f64 = (0..p.len())
        .map(|i| {
            let volume = 4.0 / 3.0 * std::f64::consts::PI * p.radius[i].powi(3);
            (p.mass[i] - RHO * volume) * 9.81
        })
        .sum();
    let top = p.position.iter().map(|x| x[2]).fold(0.0, f64::max);
    let carried = weight - floor_load;
    println!(
        "inflow {inflow} m/s: dp = {drop:.3} Pa, (W' - floor load)/A = {:.3} Pa (ratio {:.4}); \
         floor carries {:.2} % of W'; bed top {top:.4} m",
        carried / area,
        drop * area / carried,
        100.0 * floor_load / weight
    );
    assert!(floor_load.abs() < 0.05 * weight, "the bed is not fluidised");
    let error = drop * area / carried - 1.0;
    assert!(
        error.abs() < 0.02,
        "pressure drop off by {:.2} %",
        100.0 * error
    );
}
