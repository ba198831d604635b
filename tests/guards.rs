//! Stability guards: deliberately broken runs stop with a diagnosis that names the
//! cause, where and when, write a checkpoint of the last good state, and exit non-zero.

mod common;

use std::path::Path;

use common::{TestCase, scratch, sheetflow};
use sheetflow::case;
use sheetflow::output::checkpoint;
use sheetflow::simulation::{RunError, Simulation, SimulationState};

/// The small steady sheet-flow case, built with outputs into `directory`, settled.
fn settled_small_case(directory: &Path, overrides: &[&str]) -> Simulation {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/small/steady_sheetflow.toml");
    let overrides: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    let loaded = case::load(&path, &overrides).expect("the small steady case loads");
    let mut simulation = Simulation::from_case(&loaded, Some(directory)).expect("it builds");
    simulation.settle().unwrap();
    simulation
}

/// Run to the end; expect an instability; return its message and check the checkpoint of the
/// last good state (a time before the failure).
fn run_expecting_instability(simulation: &mut Simulation, directory: &Path) -> String {
    let error = simulation.run(&mut |_| {}).expect_err("the run must stop");
    let RunError::Unstable(message) = error else {
        panic!("not an instability: {error}");
    };
    assert!(message.contains("the last good state"), "{message}");
    let bytes = checkpoint::read(directory).expect("a checkpoint was written");
    let state: SimulationState = checkpoint::decode(&bytes, "state.bin").unwrap();
    assert!(
        state.time() <= simulation.model.fluid.time,
        "{}",
        state.time()
    );
    message
}

/// `sheetflow run CASE --out OUT`: the exit code and the standard error.
fn run_cli(case: &Path, out: &Path) -> (Option<i32>, String) {
    let output = sheetflow(&[
        "run",
        case.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    let stderr = String::from_utf8_lossy(&output.stderr).into_owned();
    assert_ne!(
        output.status.code(),
        Some(101),
        "sheetflow panicked: {stderr}"
    );
    (output.status.code(), stderr)
}

#[test]
fn a_dem_step_far_beyond_the_contact_time_is_diagnosed() {
    let directory = scratch("guards", "dem-step");
    let mut simulation = settled_small_case(&directory, &["time.end=0.05"]);
    // Bypass the case check (dem_dt <= t_c / 5): sub-steps of two contact times.
    simulation.model.dem_dt = 2.0 * simulation.contact_time;
    let message = run_expecting_instability(&mut simulation, &directory);
    println!("{message}");
    assert!(
        message.contains("overlap by") || message.contains("left the domain"),
        "{message}"
    );
    assert!(message.contains("contact time"), "{message}");
    assert!(message.contains("grain"), "{message}");
    std::fs::remove_dir_all(&directory).unwrap();
}

#[test]
fn contacts_too_soft_for_the_bed_are_diagnosed_with_the_pair() {
    let directory = scratch("guards", "soft");
    // k_n = 0.02 N/m: the weight of the bed presses grains into each other by far more than 5 %.
    let mut simulation = settled_small_case(
        &directory,
        &["time.end=0.05", "contact.normal_stiffness=0.02"],
    );
    let message = run_expecting_instability(&mut simulation, &directory);
    println!("{message}");
    assert!(message.contains("overlap by"), "{message}");
    assert!(
        message.contains("raise contact.normal_stiffness"),
        "{message}"
    );
    assert!(
        message.contains("and grain ") || message.contains("and a wall"),
        "{message}"
    );
    // The pair is described: heights, speeds and how fast it still closes; and the fastest
    // water in the packed bed, which in a crushed packing is the grains' slow squeeze.
    assert!(message.contains("z = "), "{message}");
    assert!(message.contains("closing at"), "{message}");
    let water = message
        .split("the fastest water in a packed cell (porosity below 0.5) moves at ")
        .nth(1)
        .unwrap_or_else(|| panic!("no account of the pore water: {message}"));
    let speed: f64 = water.split(' ').next().unwrap().parse().unwrap();
    assert!((0.0..0.5).contains(&speed), "{speed} m/s: {message}");
    std::fs::remove_dir_all(&directory).unwrap();
}

#[test]
fn a_nan_in_the_fluid_is_located_and_the_last_good_state_kept() {
    let directory = scratch("guards", "nan");
    let mut simulation = settled_small_case(&directory, &["time.end=0.05"]);
    let grid = simulation.model.fluid.grid.clone();
    let cell = grid.idx(2, 1, 4);
    simulation.model.fluid.velocity[2][cell] = f64::NAN;
    let message = run_expecting_instability(&mut simulation, &directory);
    println!("{message}");
    assert!(message.contains("NaN or infinite"), "{message}");
    assert!(message.contains("cell ["), "{message}");
    std::fs::remove_dir_all(&directory).unwrap();
}

#[test]
fn a_nan_grain_is_named() {
    let directory = scratch("guards", "nan-grain");
    let mut simulation = settled_small_case(&directory, &["time.end=0.05"]);
    let dem = simulation.model.dem.as_mut().unwrap();
    let mobile = (0..dem.particles.len())
        .find(|&i| !dem.particles.fixed[i])
        .unwrap();
    dem.particles.velocity[mobile] = [f64::NAN, 0.0, 0.0];
    let id = dem.particles.id[mobile];
    let error = simulation.run(&mut |_| {}).expect_err("the run must stop");
    let message = error.to_string();
    println!("{message}");
    assert!(
        message.contains(&format!("grain {id} got a NaN"))
            || message.contains("NaN or infinite")
            || message.contains("overlap by NaN"),
        "{message}"
    );
    std::fs::remove_dir_all(&directory).unwrap();
}

#[test]
fn a_fluid_step_beyond_the_courant_limit_stops_the_cli_run() {
    let directory = scratch("guards", "cfl");
    // 1 mm cells, a uniform 1 m/s stream and dt = 2 ms: Courant number 2.
    let path = TestCase::periodic_box([0.008, 0.002, 0.008], [8, 2, 8], "free_slip", "free_slip")
        .set_toml("fluid.initial_velocity", "{ uniform = 1.0 }")
        .time(0.1, 2.0e-3)
        .set("output.every", 0.01)
        .set("output.writers", vec!["series", "checkpoint"])
        .write(&directory);
    let out = directory.join("out");
    let (code, stderr) = run_cli(path.as_path(), &out);
    println!("{stderr}");
    assert_eq!(code, Some(1), "{stderr}");
    assert!(
        stderr.contains("advective Courant number 2.00 > 1"),
        "{stderr}"
    );
    assert!(stderr.contains("the last good state"), "{stderr}");
    assert!(out.join("checkpoint/state.bin").exists());
    std::fs::remove_dir_all(&directory).unwrap();
}

#[test]
fn an_unwritable_output_directory_fails_before_the_run() {
    let directory = scratch("guards", "unwritable");
    let blocker = directory.join("file");
    std::fs::write(&blocker, b"not a directory").unwrap();
    let case = Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/small/steady_sheetflow.toml");
    let out = blocker.join("out");
    let (code, stderr) = run_cli(case.as_path(), &out);
    assert!(code != Some(0), "{stderr}");
    assert!(
        stderr.contains("cannot create the output directory"),
        "{stderr}"
    );
    assert!(!stderr.contains("settle:"), "it settled first: {stderr}");
    std::fs::remove_dir_all(&directory).unwrap();
}

#[test]
fn a_failed_write_stops_the_run_with_a_checkpoint() {
    let directory = scratch("guards", "write");
    let out = directory.join("out");
    // A directory where profiles.nc should go: the first profile write fails.
    std::fs::create_dir_all(out.join("profiles.nc")).unwrap();
    let case = Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/small/steady_sheetflow.toml");
    let (code, stderr) = run_cli(case.as_path(), &out);
    println!("{stderr}");
    assert_eq!(code, Some(1), "{stderr}");
    assert!(stderr.contains("cannot write profiles.nc"), "{stderr}");
    assert!(stderr.contains("the last good state"), "{stderr}");
    let bytes = checkpoint::read(&out).expect("a checkpoint was written");
    assert!(checkpoint::decode::<SimulationState>(&bytes, "state.bin").is_ok());
    std::fs::remove_dir_all(&directory).unwrap();
}

#[test]
fn a_pressure_solve_that_cannot_converge_is_diagnosed() {
    use sheetflow::fluid::FluidModel;
    use sheetflow::fluid::pressure::SolverChoice;
    let directory = scratch("guards", "pressure");
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fuzz_corpus/minimal_fluid.toml");
    let loaded = case::load(&path, &[]).unwrap();
    let mut simulation = Simulation::from_case(&loaded, Some(&directory)).unwrap();
    // A tolerance of zero (the case file allows 1e-15 and up) on a rough porosity field, which
    // the conjugate-gradient solver must iterate on: it cannot converge.
    let mut parameters = case::fluid_parameters(&loaded.case);
    parameters.pressure_tolerance = 0.0;
    parameters.solver = SolverChoice::CgJacobi;
    let mut model = FluidModel::new(simulation.model.fluid.grid.clone(), parameters);
    model.set_porosity(|x, y, z| 0.6 + 0.3 * (3e3 * x).sin() * (2e3 * y).cos() * (1e3 * z).sin());
    simulation.model.fluid = model;
    let message = run_expecting_instability(&mut simulation, &directory);
    println!("{message}");
    assert!(
        message.contains("pressure solver did not converge"),
        "{message}"
    );
    assert!(message.contains("fluid.pressure_tolerance"), "{message}");
    std::fs::remove_dir_all(&directory).unwrap();
}

/// On 2 ranks (threads of this process) a guard stops every rank together, and rank 0 writes
/// the last good state, which each rank kept of its own grains and put back, as one whole
/// checkpoint: every grain, at a time before the stop, restorable in one process.
#[test]
fn a_run_on_ranks_that_a_guard_stops_checkpoints_its_last_good_state() {
    use sheetflow::communicator::Communicator;
    use sheetflow::communicator::threads::ThreadRanks;
    let directory = scratch("guards", "soft-ranks");
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/small/steady_sheetflow.toml");
    let overrides = [
        String::from("time.end=0.05"),
        String::from("contact.normal_stiffness=0.02"),
    ];
    let loaded = case::load(&path, &overrides).expect("the small steady case loads");
    let outcomes = ThreadRanks::run(2, |comm| {
        let output = (comm.rank() == 0).then_some(directory.as_path());
        let mut simulation = Simulation::from_case(&loaded, output).unwrap();
        simulation.settle().unwrap();
        simulation.model.decompose(comm).unwrap();
        let error = simulation
            .run_on(comm, &mut |_| {})
            .expect_err("the run must stop");
        error.to_string()
    });
    for message in &outcomes {
        assert!(message.contains("the last good state"), "{message}");
    }
    // The diagnosis "... overlap by ... at t = T1 s ..." and "the last good state (t = T0 s)".
    let time_after = |message: &str, marker: &str| -> f64 {
        let rest = &message[message.find(marker).expect("a time in the message") + marker.len()..];
        rest.split(' ').next().unwrap().parse().unwrap()
    };
    let diagnosis = outcomes
        .iter()
        .find(|message| message.contains("overlap by"))
        .expect("one rank names the overlapping pair");
    let stopped = time_after(diagnosis, "at t = ");
    let kept = time_after(diagnosis, "state (t = ");
    assert!(kept <= stopped, "kept {kept} s, stopped at {stopped} s");
    let bytes = checkpoint::read(&directory).expect("a checkpoint was written");
    let state: SimulationState = checkpoint::decode(&bytes, "state.bin").unwrap();
    let mut restored = Simulation::from_case(&loaded, None).unwrap();
    let grains = restored.model.dem.as_ref().unwrap().particles.len();
    restored
        .restore(state)
        .expect("the checkpoint restores in one process");
    assert_eq!(restored.model.dem.as_ref().unwrap().particles.len(), grains);
    assert!((restored.model.fluid.time - kept).abs() < 1e-6);
    std::fs::remove_dir_all(&directory).unwrap();
}

/// A bed of equal 0.13 mm grains in the densest packing (face-centred cubic, porosity 0.26),
/// 16 cubic cells high on a smooth floor in a periodic box of 6 x 3 cells (1.1 x 0.55 mm), as
/// `bed.csv` in `directory`: the state that the FA5010 column's bed compacted into
/// (validation/cases/fa5010.md, "The pore water of the packed fine sand oscillates").
fn fine_sand_crystal(directory: &Path) -> ([f64; 2], f64) {
    let diameter = 1.3e-4;
    let cell = std::f64::consts::SQRT_2 * diameter * 1.0005;
    let counts = [6, 3, 16];
    let basis = [
        [0.0, 0.0, 0.0],
        [0.5, 0.5, 0.0],
        [0.5, 0.0, 0.5],
        [0.0, 0.5, 0.5],
    ];
    let mut text = String::from("id,x,y,z,diameter,density,fixed,vx,vy,vz,wx,wy,wz\n");
    let mut id = 0;
    for k in 0..counts[2] {
        for j in 0..counts[1] {
            for i in 0..counts[0] {
                for [bx, by, bz] in basis {
                    let x = (i as f64 + bx + 0.25) * cell;
                    let y = (j as f64 + by + 0.25) * cell;
                    let z = (k as f64 + bz) * cell + 0.5 * diameter * 1.0005;
                    text.push_str(&format!("{id},{x},{y},{z},{diameter},2650,0,0,0,0,0,0,0\n"));
                    id += 1;
                }
            }
        }
    }
    std::fs::write(directory.join("bed.csv"), text).unwrap();
    ([counts[0] as f64 * cell, counts[1] as f64 * cell], diameter)
}

/// The case of the fine-sand crystal bed in `directory` (`fine_sand_crystal`): 1 m/s^2 along x,
/// fluid steps up to 20 us (3.9 drag relaxation times of its pore water), added mass on.
fn fine_sand_case(directory: &Path) -> std::path::PathBuf {
    let ([width, depth], diameter) = fine_sand_crystal(directory);
    let text = format!(
        "[domain]\nsize = [{width}, {depth}, 0.0125]\ncells = [2, 1, 24]\n\
         [boundaries]\nx = \"periodic\"\ny = \"periodic\"\nbottom = \"no_slip\"\ntop = \"free_slip\"\n\
         [fluid]\ndensity = 1000.0\nviscosity = 0.001\nturbulence = \"mixing_length\"\n\
         [forcing]\nkind = \"constant\"\nacceleration = 1.0\n\
         [particles]\ndiameter = {diameter}\ndensity = 2650.0\nfile = \"bed.csv\"\n\
         rough_bed = \"none\"\nskin = 0.25\n\
         [contact]\ntarget_overlap = 0.02\nimpact_speed = 0.705\nrestitution = 0.9\n\
         tangential_restitution = 0.9\nfriction = 0.4\n\
         [settle]\ntolerance = 1e-4\nmin_time = 0.01\nmax_time = 0.1\n\
         [coupling]\ndrag = \"di_felice\"\nkernel_width = 2.0\nmin_porosity = 0.25\n\
         [time]\nend = 0.03\nmax_dt = 2e-5\n\
         [output]\nevery = 0.005\nwriters = [\"series\", \"checkpoint\"]\n"
    );
    common::write_case(directory, &text)
}

/// The pore water of a densely packed fine sand oscillates from one fluid step to the next
/// when the fluid step is long against its drag relaxation time rho eps / K (the fluid takes
/// d(eps)/dt one step late, docs/theory.md §7), and the overlap guard that stops the run says
/// so: the fast pore water, the step, the relaxation time, a `time.max_dt` of 0.4 of it and,
/// for this bed, no added mass; under that advice the bed's pore water stays slow. In this
/// crystal bed the pore water grows from 5 mm/s to about 1.6 m/s within 0.004 s under
/// steps of 20 us (3 relaxation times). When the coupling is made stable for any step, this
/// test is to become the check that the pore water stays at the seepage speed.
#[test]
fn pore_water_oscillating_in_a_packed_fine_sand_is_diagnosed_with_advice_that_holds() {
    let directory = scratch("guards", "fine-sand");
    let path = fine_sand_case(&directory);
    let loaded = case::load(&path, &[]).expect("the fine-sand case loads");
    let mut simulation = Simulation::from_case(&loaded, Some(&directory)).expect("it builds");
    simulation.settle().unwrap();
    let message = run_expecting_instability(&mut simulation, &directory);
    println!("{message}");
    let water = message
        .split("the fastest water in a packed cell (porosity below 0.5) moves at ")
        .nth(1)
        .unwrap_or_else(|| panic!("no account of the pore water: {message}"));
    let speed: f64 = water.split(' ').next().unwrap().parse().unwrap();
    assert!(speed > 0.5, "{speed} m/s: {message}");
    assert!(
        message.contains("times the drag relaxation time rho eps / K"),
        "{message}"
    );
    let suggested: f64 = message
        .split("(time.max_dt = ")
        .nth(1)
        .and_then(|rest| rest.split(')').next())
        .unwrap_or_else(|| panic!("no time.max_dt named: {message}"))
        .parse()
        .unwrap();
    // 0.4 of a relaxation time of a few microseconds: below the step taken, above zero.
    assert!(
        suggested > 1e-7 && suggested < 2e-5,
        "{suggested}: {message}"
    );
    assert!(message.contains("coupling.added_mass = 0"), "{message}");
    // The advice holds: the same bed under that step and without added mass keeps its pore
    // water slow, a few mm/s where the bed's top cells meet the flow over it, against the
    // oscillation's 0.5-2 m/s (with the added mass left on, this step blew up within 120 fluid
    // steps).
    let advised = [
        format!("time.max_dt={suggested}"),
        String::from("coupling.added_mass=0"),
        String::from("time.end=0.005"),
    ];
    let loaded = case::load(&path, &advised).expect("the advised case loads");
    let out = directory.join("advised");
    let mut simulation = Simulation::from_case(&loaded, Some(&out)).expect("it builds");
    simulation.settle().unwrap();
    simulation
        .run(&mut |_| {})
        .expect("the advised run finishes");
    let fastest = fastest_packed_water(&simulation);
    println!("advised: the fastest water in a packed cell moves at {fastest:.2e} m/s");
    assert!(fastest < 0.01, "{fastest} m/s");
    std::fs::remove_dir_all(&directory).unwrap();
}

/// With the porosity rate taken in the same step (`coupling.porosity_rate = "same_step"`,
/// docs/theory.md §7) the crystal bed that oscillates above keeps its pore water slow under the
/// same fixed 20 us steps (2.3 drag relaxation times of the shortest over the faces, 8.5 us;
/// twice the automatic step's bound) with the added mass on: the fastest water next to a
/// packed cell, where the bed's top cells meet the forced flow, stays at 5.3 mm/s over 0.015 s
/// (2026-12-24), where the previous step's rate lets it reach 0.5-2 m/s. The bound, 1 cm/s, is
/// below the forced flow's mean speed at that time (1.4 cm/s) and fifty times below the
/// oscillation.
#[test]
fn a_packed_crystal_keeps_its_pore_water_slow_when_the_rate_is_taken_in_the_same_step() {
    crystal_pore_water_stays_slow("same_step", 2e-5);
}

/// The centred rate (`coupling.porosity_rate = "centred"`, the mean of the previous step's and
/// the coming step's) keeps the same crystal's pore water slow under fixed steps of 50 us (5.9
/// relaxation times, twice the automatic step's bound `CENTRED_STABLE_RELAXATION_TIMES`),
/// where the same step's rate alone blew up from 30 us (3.5); under 70 us (8.3) the centred
/// rate blows up too (2026-12-25).
#[test]
fn a_packed_crystal_keeps_its_pore_water_slow_under_the_centred_rate_at_long_steps() {
    crystal_pore_water_stays_slow("centred", 5e-5);
}

/// The crystal bed under the porosity rate `rate` and fixed fluid steps of `dt` (s) for
/// 0.015 s: the fastest water next to a packed cell stays under 1 cm/s.
fn crystal_pore_water_stays_slow(rate: &str, dt: f64) {
    let directory = scratch("guards", &format!("fine-sand-{rate}"));
    let path = fine_sand_case(&directory);
    let overrides = [
        format!("coupling.porosity_rate=\"{rate}\""),
        format!("time.dt={dt}"),
        String::from("time.end=0.015"),
    ];
    let loaded = case::load(&path, &overrides).expect("the crystal case loads");
    let mut simulation = Simulation::from_case(&loaded, Some(&directory)).expect("it builds");
    simulation.settle().unwrap();
    let end = 0.015;
    let mut fastest: f64 = 0.0;
    while simulation.model.fluid.time < end * (1.0 - 1e-9) {
        let taken = simulation
            .step_towards(end)
            .unwrap_or_else(|error| panic!("the {rate} run is unstable: {error}"));
        assert!((taken - dt).abs() < 1e-12 || simulation.model.fluid.time >= end * (1.0 - 1e-9));
        fastest = fastest.max(fastest_packed_water(&simulation));
    }
    println!("{rate}: the fastest water in a packed cell moved at {fastest:.2e} m/s");
    assert!(fastest < 0.01, "{fastest} m/s");
    std::fs::remove_dir_all(&directory).unwrap();
}

/// Under the same step's and the centred porosity rate the automatic fluid step keeps below
/// the rate's `PorosityRate::stable_relaxation_times` drag relaxation times of the
/// fastest-relaxing pore water: with `time.max_dt` at 100 us the crystal's steps, from the
/// second on, rise to that bound and no further, and the run's account of its steps names the
/// pore water's bound for most of them.
#[test]
fn the_automatic_step_keeps_below_the_porosity_rate_bound_of_the_pore_water() {
    use sheetflow::coupling::PorosityRate;
    use sheetflow::simulation::StepBound;
    for (name, rate) in [
        ("same_step", PorosityRate::SameStep),
        ("centred", PorosityRate::Centred),
    ] {
        let bound = rate.stable_relaxation_times();
        let directory = scratch("guards", &format!("fine-sand-step-bound-{name}"));
        let path = fine_sand_case(&directory);
        let end = 0.003;
        let overrides = [
            format!("coupling.porosity_rate=\"{name}\""),
            String::from("time.max_dt=1e-4"),
            format!("time.end={end}"),
        ];
        let loaded = case::load(&path, &overrides).expect("the case loads");
        let mut simulation = Simulation::from_case(&loaded, None).expect("it builds");
        simulation.settle().unwrap();
        // The first step knows no drag yet (the coupling hands the fluid its drag in the step).
        simulation.step_towards(end).expect("the first step");
        let counted = simulation.step_bounds;
        let (mut largest, mut worst_ratio, mut steps): (f64, f64, u64) = (0.0, 0.0, 0);
        while simulation.model.fluid.time < end * (1.0 - 1e-9) {
            let drag_rate = simulation.model.fluid.max_drag_rate();
            let dt = simulation.step_towards(end).expect("the run is stable");
            steps += 1;
            if simulation.model.fluid.time < end * (1.0 - 1e-9) {
                largest = largest.max(dt);
                worst_ratio = worst_ratio.max(dt * drag_rate);
            }
        }
        println!("{name}: largest step {largest:.3e} s, {worst_ratio:.3} relaxation times");
        assert!(worst_ratio <= bound * (1.0 + 1e-9), "{name}: {worst_ratio}");
        assert!(worst_ratio > 0.9 * bound, "{name}: {worst_ratio}");
        assert!(largest < 5e-5, "{name}: {largest}");
        // Past the first steps' growth every step but the last, which lands on the end, is
        // set by the pore water.
        let bounds = simulation.step_bounds.since(&counted);
        let by = |wanted: StepBound| {
            bounds
                .iter()
                .find(|(bound, _)| *bound == wanted.name())
                .map_or(0, |(_, steps)| *steps)
        };
        assert_eq!(
            bounds.iter().map(|(_, n)| n).sum::<u64>(),
            steps,
            "{bounds:?}"
        );
        assert!(by(StepBound::PoreWater) + 10 >= steps, "{name}: {bounds:?}");
        assert_eq!(by(StepBound::MaxDt), 0, "{name}: {bounds:?}");
        std::fs::remove_dir_all(&directory).unwrap();
    }
}

/// The largest face speed next to a cell of porosity below 0.5 (m/s).
fn fastest_packed_water(simulation: &Simulation) -> f64 {
    let fluid = &simulation.model.fluid;
    let grid = &fluid.grid;
    let mut fastest: f64 = 0.0;
    for k in 1..=grid.n[2] {
        for j in 1..=grid.n[1] {
            for i in 1..=grid.n[0] {
                let n = grid.idx(i, j, k);
                if fluid.porosity[n] < 0.5 {
                    for axis in 0..3 {
                        for face in [n, n - grid.stride[axis]] {
                            fastest = fastest.max(fluid.velocity[axis][face].abs());
                        }
                    }
                }
            }
        }
    }
    fastest
}
