//! The small steady sheet-flow case (cases/small/steady_sheetflow.toml: 0.5 mm grains on a rough
//! layer) below and above the threshold of motion (thesis 5.2): at a tenth of the
//! critical Shields number the bed stays put; at a driving force for theta = 1 the grains are
//! transported, and the rough layer holds the bottom of the bed, which is sheared rather than
//! slid as a block (the thesis's failure on a smooth floor).

mod common;

use std::path::Path;

use sheetflow::case;
use sheetflow::diagnostics::sediment;
use sheetflow::simulation::Simulation;

use common::SeriesTable;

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
    while simulation.model.fluid.time < 0.3 - 1e-12 {
        simulation.step_towards(0.3).unwrap();
    }
    simulation
}

fn transport(simulation: &Simulation) -> f64 {
    let grid = &simulation.model.fluid.grid;
    sediment::transport_rate(
        &simulation.model.dem.as_ref().unwrap().particles,
        grid.size[0] * grid.size[1],
    )
}

#[test]
fn below_the_threshold_nothing_moves_above_it_the_bed_is_sheared_not_slid() {
    // theta_cr = 0.031 for 0.5 mm quartz; a = 0.8 m/s^2 stands for theta = 1 (rho a H / ((rho_s - rho) g D)).
    let calm = run(0.008);
    let driven = run(0.8);
    let (q_calm, q_driven) = (transport(&calm), transport(&driven));
    println!("q_s below threshold {q_calm:.3e} m^2/s, above {q_driven:.3e} m^2/s");
    assert!(q_driven > 1e-6, "no transport at theta = 1: {q_driven:e}");
    assert!(
        q_calm.abs() < 1e-4 * q_driven,
        "the bed moved below the threshold: {q_calm:e}"
    );
    let fastest_calm = calm
        .model
        .dem
        .as_ref()
        .unwrap()
        .particles
        .velocity
        .iter()
        .map(|v| v[0].abs())
        .fold(0.0, f64::max);
    assert!(
        fastest_calm < 1e-4,
        "a grain moves at {fastest_calm:e} m/s below the threshold"
    );
    // The sheared bed: grains in the lowest mobile layers much slower than at the bed top.
    let dem = driven.model.dem.as_ref().unwrap();
    let p = &dem.particles;
    let mut mobile: Vec<(f64, f64)> = (0..p.len())
        .filter(|&i| !p.fixed[i])
        .map(|i| (p.position[i][2], p.velocity[i][0]))
        .collect();
    mobile.sort_by(|a, b| a.0.total_cmp(&b.0));
    let fifth = mobile.len() / 5;
    let mean = |slice: &[(f64, f64)]| slice.iter().map(|g| g.1).sum::<f64>() / slice.len() as f64;
    let (bottom, top) = (
        mean(&mobile[..fifth]),
        mean(&mobile[mobile.len() - fifth..]),
    );
    println!("mean grain velocity: lowest fifth {bottom:.4} m/s, highest fifth {top:.4} m/s");
    assert!(
        top > 0.0 && bottom < 0.25 * top,
        "the bed slides as a block: {bottom} vs {top}"
    );
}

/// The threshold of motion located: the small steady case under a driving force that grows
/// slowly from zero (a = 0.1 t m/s^2, so the flow and the bed stress follow it), with the
/// bed Shields number theta(t) from the run's own bed shear stress. Motion begins where the
/// transport reaches the reference rate of Parker, Klingeman & McLean (1982) and Wilcock
/// (1988), W* = Phi / theta^1.5 = 0.002 (means over 0.02 s), searched from a quarter of the
/// Shields curve on (below it the only motion is the settled bed's last creep, W* large at a
/// vanishing theta, in the first 0.1 s). That theta must lie on the
/// Shields curve, Soulsby & Whitehouse (1997), theta_cr = 0.031 for 0.5 mm quartz, within a
/// factor of two: the scatter of the measured thresholds at this grain size (Buffington &
/// Montgomery 1997). A bed without friction would move at once, a glued one never.
#[test]
fn the_threshold_of_motion_lies_on_the_shields_curve() {
    use sheetflow::formulae::{Sediment, threshold};
    let directory = std::env::temp_dir().join(format!("sheetflow-onset-{}", std::process::id()));
    std::fs::create_dir_all(&directory).unwrap();
    let ramp = directory.join("ramp.csv");
    std::fs::write(&ramp, "time,acceleration\n0.0,0.0\n2.0,0.2\n").unwrap();
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/small/steady_sheetflow.toml");
    let overrides = [
        "forcing={ kind = \"table\" }".to_string(),
        format!("forcing.file=\"{}\"", ramp.display()),
        "time.end=2.0".to_string(),
        "output.writers=[\"series\", \"vtk\"]".to_string(),
        "output.vtk_every=2.0".to_string(),
    ];
    let loaded = case::load(&path, &overrides).expect("the ramped case loads");
    let mut simulation = Simulation::from_case(&loaded, Some(&directory)).unwrap();
    simulation.settle().unwrap();
    simulation.run(&mut |_| {}).unwrap();
    let series = SeriesTable::read(&directory.join("series.csv"));
    let rows: Vec<(f64, f64, f64)> = (series.column("time").into_iter())
        .zip(series.column("theta"))
        .zip(series.column("phi"))
        .map(|((time, theta), phi)| (time, theta, phi))
        // The first row has no output interval to take the momentum balance over.
        .skip(1)
        .collect();
    assert!(
        rows.iter()
            .all(|(_, theta, phi)| theta.is_finite() && phi.is_finite()),
        "a non-finite Shields number or transport after the first row"
    );
    let critical = threshold::critical_shields(&Sediment::quartz_in_water(5e-4));
    let window = 4;
    let onset = rows.windows(window).find_map(|rows| {
        let mean = |f: fn(&(f64, f64, f64)) -> f64| rows.iter().map(f).sum::<f64>() / window as f64;
        let (theta, phi) = (mean(|r| r.1), mean(|r| r.2));
        let searched = theta > 0.25 * critical;
        (searched && phi / theta.powf(1.5) > 0.002).then_some((rows[0].0, theta, phi))
    });
    std::fs::remove_dir_all(&directory).unwrap();
    let (time, theta, phi) = onset.expect("the bed never moved under theta up to 0.1");
    println!(
        "motion begins at t = {time:.3} s: theta = {theta:.4} (Shields curve {critical:.4}), Phi = {phi:.2e}"
    );
    assert!(
        (0.5 * critical..2.0 * critical).contains(&theta),
        "threshold of motion at theta = {theta}, Shields curve {critical}"
    );
}

/// Shields sweep of the steady case at the small case's grain size: the small steady
/// case with a bed ten grains deep (1200 grains of 0.5 mm, 20 mm column, 14 mm of water above the
/// bed), for driving forces standing for theta = 0.1 to 1.5, run for 3 s from rest to a steady
/// flow. Prints the measured column-balance theta and the Einstein number (means over the last
/// second), the bulk velocity and the sheet-layer thickness, beside Meyer-Peter & Mueller,
/// Wong & Parker, Wilson and Ribberink. Run with
/// `cargo test --release --test sheet_flow_threshold -- --ignored --nocapture` (about half an
/// hour on 2 cores); `SHEETFLOW_SWEEP_TARGETS=0.8,1.5` runs only those points.
#[test]
#[ignore]
fn shields_sweep_of_the_steady_case() {
    use sheetflow::formulae::{Sediment, steady, threshold};
    let sediment = Sediment::quartz_in_water(5e-4);
    let critical = threshold::critical_shields(&sediment);
    println!("target  theta   Phi      u_mean  delta_s/D MPM      W&P      Wilson   Ribberink");
    let targets: Vec<f64> = match std::env::var("SHEETFLOW_SWEEP_TARGETS") {
        Ok(list) => list
            .split(',')
            .map(|value| value.trim().parse().expect("targets are numbers"))
            .collect(),
        Err(_) => vec![0.1, 0.2, 0.4, 0.6, 0.8, 1.0, 1.5],
    };
    for target in targets {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/small/steady_sheetflow.toml");
        let overrides = [
            format!("forcing.acceleration={}", 0.58 * target),
            "domain.size=[0.006, 0.004, 0.02]".to_string(),
            "domain.cells=[3, 2, 10]".to_string(),
            "particles.count=1200".to_string(),
            "particles.insert_between=[8.0e-4, 1.9e-2]".to_string(),
            "settle.max_time=0.5".to_string(),
            "time.end=3.0".to_string(),
        ];
        let loaded = case::load(&path, &overrides).unwrap();
        let directory =
            std::env::temp_dir().join(format!("sheetflow-sweep-{}-{target}", std::process::id()));
        let mut simulation = Simulation::from_case(&loaded, Some(&directory)).unwrap();
        simulation.settle().unwrap();
        simulation.run(&mut |_| {}).unwrap();
        let series = SeriesTable::read(&directory.join("series.csv"));
        let time = series.column("time");
        let mean = |name: &str| {
            let values: Vec<f64> = series
                .column(name)
                .into_iter()
                .zip(&time)
                .filter(|(_, t)| **t >= 2.0)
                .map(|(v, _)| v)
                .collect();
            assert!(values.iter().all(|v| v.is_finite()), "{name}: {values:?}");
            values.iter().sum::<f64>() / values.len() as f64
        };
        let (theta, phi) = (mean("theta"), mean("phi"));
        println!(
            "{target:<7} {theta:<7.3} {phi:<8.4} {:<7.3} {:<9.2} {:<8.4} {:<8.4} {:<8.4} {:<8.4}",
            mean("u_mean"),
            mean("delta_s") / sediment.d50,
            steady::meyer_peter_muller(theta),
            steady::wong_parker(theta),
            steady::wilson(theta),
            steady::ribberink_steady(theta, critical)
        );
        // Above the threshold the column carries between a fifth of Meyer-Peter & Mueller's
        // bedload and twice Wilson's sheet flow (the validation's steady rows lie within).
        if theta > 2.0 * critical {
            let (low, high) = (
                0.2 * steady::meyer_peter_muller(theta),
                2.0 * steady::wilson(theta).max(steady::meyer_peter_muller(theta)),
            );
            assert!(
                (low..high).contains(&phi),
                "theta = {theta}: Phi = {phi} outside [{low}, {high}]"
            );
        }
        let _ = std::fs::remove_dir_all(&directory);
    }
}
