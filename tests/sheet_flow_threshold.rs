//! The small steady sheet-flow case (cases/small/steady_sheetflow.toml: 0.5 mm grains on a rough
//! layer) below and above the threshold of motion (issue 5; thesis 5.2): at a tenth of the
//! critical Shields number the bed stays put; at a driving force for theta = 1 the grains are
//! transported, and the rough layer holds the bottom of the bed, which is sheared rather than
//! slid as a block (the thesis's failure on a smooth floor).

use std::path::Path;

use sheetflow::case;
use sheetflow::diagnostics::sediment;
use sheetflow::simulation::Simulation;

/// Run the small steady case at `acceleration` (m/s^2) for 0.3 s; return it.
fn run(acceleration: f64) -> Simulation {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/small/steady_sheetflow.toml");
    let overrides = [
        format!("forcing.acceleration={acceleration}"),
        "time.end=0.3".to_string(),
    ];
    let loaded = case::load(&path, &overrides).expect("the small steady case loads");
    let mut simulation = Simulation::from_case(&loaded, None).expect("it builds");
    simulation.settle().unwrap();
    while simulation.model.time < 0.3 - 1e-12 {
        simulation.step_towards(0.3).unwrap();
    }
    simulation
}

fn transport(simulation: &Simulation) -> f64 {
    let grid = &simulation.model.grid;
    sediment::transport_rate(&simulation.dem.as_ref().unwrap().particles, grid.size[0] * grid.size[1])
}

#[test]
fn below_the_threshold_nothing_moves_above_it_the_bed_is_sheared_not_slid() {
    // theta_cr = 0.031 for 0.5 mm quartz; a = 0.8 m/s^2 stands for theta = 1 (rho a H / ((rho_s - rho) g D)).
    let calm = run(0.008);
    let driven = run(0.8);
    let (q_calm, q_driven) = (transport(&calm), transport(&driven));
    println!("q_s below threshold {q_calm:.3e} m^2/s, above {q_driven:.3e} m^2/s");
    assert!(q_driven > 1e-6, "no transport at theta = 1: {q_driven:e}");
    assert!(q_calm.abs() < 1e-4 * q_driven, "the bed moved below the threshold: {q_calm:e}");
    let fastest_calm = calm
        .dem
        .as_ref()
        .unwrap()
        .particles
        .velocity
        .iter()
        .map(|v| v[0].abs())
        .fold(0.0, f64::max);
    assert!(fastest_calm < 1e-4, "a grain moves at {fastest_calm:e} m/s below the threshold");
    // The sheared bed: grains in the lowest mobile layers much slower than at the bed top.
    let dem = driven.dem.as_ref().unwrap();
    let p = &dem.particles;
    let mut mobile: Vec<(f64, f64)> = (0..p.len())
        .filter(|&i| !p.fixed[i])
        .map(|i| (p.position[i][2], p.velocity[i][0]))
        .collect();
    mobile.sort_by(|a, b| a.0.total_cmp(&b.0));
    let fifth = mobile.len() / 5;
    let mean = |slice: &[(f64, f64)]| slice.iter().map(|g| g.1).sum::<f64>() / slice.len() as f64;
    let (bottom, top) = (mean(&mobile[..fifth]), mean(&mobile[mobile.len() - fifth..]));
    println!("mean grain velocity: lowest fifth {bottom:.4} m/s, highest fifth {top:.4} m/s");
    assert!(top > 0.0 && bottom < 0.25 * top, "the bed slides as a block: {bottom} vs {top}");
}
