//! The coupled model with its grains decomposed into slabs (`CoupledModel::decompose`), on
//! ranks that are threads of this process: every rank holds the whole fluid, the coupling's
//! sums over grains are summed over the ranks, and the grains' DEM sub-steps exchange ghosts.
//! - The small steady sheet-flow case follows the undivided run's trajectory on 1, 2 and 4
//!   ranks: grains within 1e-10 D (`tests/decomposition.rs` says why that bound), the fluid
//!   velocity within 1e-10 of its largest value, and every rank's fluid the same bit for bit.
//!   The two runs part at round-off (the grains are summed in another order) and the gap grows
//!   e-fold about every 2 ms of this bed (measured: 4e-12 D after 20 fluid steps, 5e-11 D
//!   after 30, 1.5e-8 D after 60), so the test compares after 20.
//! - Between free-slip lids under a body force, the momentum of fluid plus grains on 2 ranks
//!   changes only by the driving force, to the 1e-10 of `tests/coupling_conservation.rs`.

mod common;

use std::path::Path;

use common::{COLLIDING_BOX, colliding_grains_case, fluid_momentum};
use sheetflow::case;
use sheetflow::communicator::Communicator;
use sheetflow::communicator::threads::ThreadRanks;
use sheetflow::particles::migration::GrainState;
use sheetflow::simulation::Simulation;

/// The small steady case, settled (each rank builds and settles it alike), with the case-key
/// `overrides`.
fn settled_small_case(overrides: &[String]) -> Simulation {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/small/steady_sheetflow.toml");
    let loaded = case::load(&path, overrides).expect("the small steady case loads");
    let mut simulation = Simulation::from_case(&loaded, None).expect("it builds");
    simulation.settle().unwrap();
    simulation
}

/// Every grain of a decomposed simulation, sorted by id, on every rank.
fn gathered(simulation: &Simulation, comm: &dyn Communicator) -> Vec<GrainState> {
    let model = &simulation.model;
    let (slabs, dem) = (model.slabs.as_ref().unwrap(), model.dem.as_ref().unwrap());
    slabs.gather(dem, comm)
}

/// The x velocity field of the whole fluid (on rank 0 when the fluid is on slabs, where the
/// other ranks return an empty field).
fn fluid_velocity(simulation: &Simulation, comm: &dyn Communicator) -> Vec<f64> {
    let fluid = &simulation.model.fluid;
    match &fluid.slabs {
        None => fluid.velocity[0].clone(),
        Some(_) => fluid
            .gather_on(comm)
            .map_or_else(Vec::new, |whole| whole.velocity[0].clone()),
    }
}

#[test]
fn the_small_steady_case_follows_the_same_trajectory_on_1_2_and_4_ranks() {
    // 3 cells along x: the fluid stays whole on every rank.
    check_trajectory(&[], 0, false);
}

/// The same with the grains cut into slabs along y (`run --slabs y`); the fluid stays whole.
#[test]
fn the_small_steady_case_on_slabs_along_y_follows_the_same_trajectory() {
    check_trajectory(&[String::from("domain.cells=[4, 2, 6]")], 1, false);
}

/// The same on 4 cells along x, where the fluid is cut into the grains' slabs too: the
/// grains spread onto their own slab and its ghost layer, whose share goes to the neighbour.
#[test]
fn the_small_steady_case_on_a_fluid_cut_into_slabs_follows_the_same_trajectory() {
    check_trajectory(&[String::from("domain.cells=[4, 2, 6]")], 0, true);
}

/// The same on a fluid cut into slabs, with the grains taking the fluid at their centres
/// (`coupling.seen_fluid = "local"`) under a kernel two cells wide vertically: the one-cell
/// hats are built on each slab as the kernel's are.
#[test]
fn grains_that_see_the_fluid_at_their_centres_follow_the_same_trajectory_on_slabs() {
    let overrides = [
        "domain.cells=[4, 2, 24]",
        "coupling.kernel_width=2.0",
        "coupling.seen_fluid=\"local\"",
    ]
    .map(String::from);
    check_trajectory(&overrides, 0, true);
}

fn check_trajectory(overrides: &[String], axis: usize, fluid_on_slabs: bool) {
    let steps = 20;
    let mut undivided = settled_small_case(overrides);
    let target = undivided.model.fluid.time + 1.0;
    for _ in 0..steps {
        undivided.step_towards(target).unwrap();
    }
    let dem = undivided.model.dem.as_ref().unwrap();
    let mut expected: Vec<GrainState> = (0..dem.particles.len())
        .map(|i| dem.grain_state(i))
        .collect();
    expected.sort_by_key(|grain| grain.id);
    let expected_fluid = fluid_velocity(&undivided, &sheetflow::communicator::SingleProcess);
    let largest_speed = expected_fluid.iter().fold(0.0f64, |m, u| m.max(u.abs()));
    let moved = expected
        .iter()
        .map(|grain| grain.velocity.iter().map(|v| v * v).sum::<f64>().sqrt())
        .fold(0.0, f64::max);
    println!("fastest grain {moved:.3e} m/s, fastest fluid {largest_speed:.3e} m/s");
    assert!(
        moved > 1e-3 && largest_speed > 5e-3,
        "grains and fluid move"
    );
    for ranks in [1, 2, 4] {
        let results = ThreadRanks::run(ranks, |comm| {
            let mut simulation = settled_small_case(overrides);
            simulation
                .model
                .decompose_along(comm, axis)
                .expect("the model decomposes");
            let cut = simulation.model.fluid.slabs.is_some();
            assert_eq!(cut, fluid_on_slabs && comm.size() > 1);
            for _ in 0..steps {
                simulation.step_towards_on(target, comm).unwrap();
            }
            (
                gathered(&simulation, comm),
                fluid_velocity(&simulation, comm),
            )
        });
        let (grains, fluid) = &results[0];
        assert_eq!(
            grains.len(),
            expected.len(),
            "{ranks} ranks keep every grain"
        );
        let separation = grains
            .iter()
            .zip(&expected)
            .map(|(a, b)| {
                assert_eq!(a.id, b.id);
                let d: f64 = (0..3)
                    .map(|k| (a.position[k] - b.position[k]).powi(2))
                    .sum();
                d.sqrt() / (2.0 * b.radius)
            })
            .fold(0.0, f64::max);
        let fluid_difference = fluid
            .iter()
            .zip(&expected_fluid)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max)
            / largest_speed;
        println!(
            "{ranks} rank(s): grains within {separation:.2e} D, fluid within {fluid_difference:.2e}"
        );
        assert!(separation < 1e-10, "{ranks} ranks: {separation:e} D");
        assert!(
            fluid_difference < 1e-10,
            "{ranks} ranks: fluid {fluid_difference:e}"
        );
        for (other, _) in results.iter().enumerate().skip(1) {
            assert!(
                results[other].1 == *fluid || fluid_on_slabs,
                "rank {other} holds another fluid"
            );
        }
    }
}

#[test]
fn momentum_of_fluid_and_grains_is_kept_on_2_ranks() {
    // 4 cells along x: the fluid is cut into the grains' two slabs.
    check_momentum(4, true);
}

#[test]
fn momentum_of_fluid_and_grains_is_kept_on_2_ranks_around_a_whole_fluid() {
    // 3 cells along x: the fluid stays whole on both ranks.
    check_momentum(3, false);
}

fn check_momentum(cells_along_x: u32, fluid_on_slabs: bool) {
    let acceleration = 0.5;
    let size = COLLIDING_BOX;
    // Its own grain file: the two tests run side by side, and each writes the file afresh.
    let name = format!("decomposed{cells_along_x}");
    let text = colliding_grains_case(&name, acceleration)
        .set("domain.cells", vec![cells_along_x, 4, 8])
        .text();
    let errors = ThreadRanks::run(2, |comm| {
        let mut simulation = common::simulation(&text);
        simulation
            .model
            .decompose(comm)
            .expect("the model decomposes");
        assert_eq!(simulation.model.fluid.slabs.is_some(), fluid_on_slabs);
        let driving =
            simulation.model.fluid.parameters.density * acceleration * size.iter().product::<f64>();
        let total = |simulation: &Simulation| {
            let dem = simulation.model.dem.as_ref().unwrap();
            let mut grains = dem.particles.momentum();
            comm.sum(&mut grains);
            let mut owed = simulation.model.coupling.as_ref().unwrap().owed_momentum();
            let mut fluid = [0, 1].map(|axis| fluid_momentum(simulation, axis));
            if simulation.model.fluid.slabs.is_some() {
                comm.sum(&mut owed);
                comm.sum(&mut fluid);
            }
            (
                [0, 1].map(|axis| fluid[axis] + grains[axis] + owed[axis]),
                grains,
            )
        };
        let (start, _) = total(&simulation);
        let mut worst: f64 = 0.0;
        let mut exchanged: f64 = 0.0;
        for _ in 0..40 {
            simulation.step_towards_on(0.02, comm).unwrap();
            let (measured, grains) = total(&simulation);
            let time = simulation.model.fluid.time;
            exchanged = exchanged.max(grains[0].abs());
            for axis in 0..2 {
                let expected = start[axis] + if axis == 0 { driving * time } else { 0.0 };
                let scale = driving * time;
                worst = worst.max((measured[axis] - expected).abs() / scale);
            }
        }
        (worst, exchanged)
    });
    for (rank, (worst, exchanged)) in errors.iter().enumerate() {
        println!("rank {rank}: momentum off by at most {worst:.2e} of the driving impulse");
        assert!(*worst < 1e-10, "rank {rank}: {worst:e}");
        assert!(*exchanged > 0.0, "the grains gained momentum");
    }
}

/// The small steady case for 20 fluid steps, written by `Simulation::run_on` on 2 ranks (rank 0
/// holds the outputs and gathers the grains for each; the other follows its decisions): the
/// same `particles_final.csv` as one process within 1e-10 D, and the same `series.csv` within
/// 1e-7 relative in every column but the wall time and the largest divergence (round-off,
/// 1e-12 s^-1, of either run).
#[test]
fn a_run_on_2_ranks_writes_the_outputs_of_one_process() {
    check_outputs("3", false);
}

/// The same with the fluid cut into the grains' slabs (rank 0 gathers the fluid and the
/// coupling's debt for each output), and its checkpoint restores in one process to the
/// one-process run's fluid and debt.
#[test]
fn a_run_on_2_ranks_with_the_fluid_on_slabs_writes_the_outputs_of_one_process() {
    check_outputs("4", true);
}

/// Settle and run `loaded` in one process, writing into `one`, and on 2 thread ranks, rank 0
/// writing into `two`; the decomposed model's fluid must be cut into slabs as `fluid_on_slabs`
/// says.
fn run_alone_and_on_two_ranks(
    loaded: &case::LoadedCase,
    one: &Path,
    two: &Path,
    fluid_on_slabs: bool,
) {
    let mut simulation = Simulation::from_case(loaded, Some(one)).unwrap();
    simulation.settle().unwrap();
    simulation.run(&mut |_| {}).unwrap();
    ThreadRanks::run(2, |comm| {
        let directory = (comm.rank() == 0).then_some(two);
        let mut simulation = Simulation::from_case(loaded, directory).unwrap();
        simulation.settle().unwrap();
        simulation
            .model
            .decompose(comm)
            .expect("the model decomposes");
        assert_eq!(simulation.model.fluid.slabs.is_some(), fluid_on_slabs);
        simulation.run_on(comm, &mut |_| {}).unwrap();
    });
}

fn check_outputs(cells_along_x: &str, fluid_on_slabs: bool) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/small/steady_sheetflow.toml");
    let overrides = [
        String::from("time.end=0.01"),
        format!("domain.cells=[{cells_along_x}, 2, 6]"),
    ];
    let loaded = case::load(&path, &overrides).expect("the small steady case loads");
    let one = common::scratch("decomposed_run", &format!("one{cells_along_x}"));
    let two = common::scratch("decomposed_run", &format!("two{cells_along_x}"));
    run_alone_and_on_two_ranks(&loaded, &one, &two, fluid_on_slabs);
    let grains = |directory: &Path| {
        let table = common::SeriesTable::read(&directory.join("particles_final.csv"));
        let ids = table.column("id");
        let mut rows: Vec<(u64, [f64; 3])> = (0..ids.len())
            .map(|k| {
                let at = |name: &str| table.column(name)[k];
                (ids[k] as u64, [at("x"), at("y"), at("z")])
            })
            .collect();
        rows.sort_by_key(|row| row.0);
        rows
    };
    let (a, b) = (grains(&one), grains(&two));
    assert_eq!(a.len(), b.len());
    let separation = a
        .iter()
        .zip(&b)
        .map(|((_, p), (_, q))| (0..3).map(|k| (p[k] - q[k]).powi(2)).sum::<f64>().sqrt() / 5e-4)
        .fold(0.0, f64::max);
    assert!(separation < 1e-10, "{separation:e} D");
    let (a, b) = (
        common::SeriesTable::read(&one.join("series.csv")),
        common::SeriesTable::read(&two.join("series.csv")),
    );
    for name in a.names() {
        if name == "wall_time" || name == "max_divergence" {
            continue;
        }
        for (x, y) in a.column(name).iter().zip(b.column(name)) {
            if x.is_nan() && y.is_nan() {
                continue; // a diagnostic undefined at the start in both runs
            }
            let scale = x.abs().max(y.abs()).max(1e-30);
            assert!((x - y).abs() <= 1e-7 * scale, "{name}: {x} against {y}");
        }
    }
    let restored = |directory: &Path| {
        let bytes = sheetflow::output::checkpoint::read(directory).unwrap();
        let state = sheetflow::output::checkpoint::decode(&bytes, "checkpoint").unwrap();
        let mut simulation = Simulation::from_case(&loaded, None).unwrap();
        simulation.restore(state).unwrap();
        let owed = simulation.model.coupling.as_ref().unwrap().owed_momentum();
        (simulation.model.fluid.velocity[0].clone(), owed[0])
    };
    let ((u_one, owed_one), (u_two, owed_two)) = (restored(&one), restored(&two));
    let largest = u_one.iter().fold(0.0f64, |m, u| m.max(u.abs()));
    let gap = u_one
        .iter()
        .zip(&u_two)
        .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
    assert!(gap <= 1e-9 * largest, "checkpointed fluid {gap:e} apart");
    assert!(
        (owed_one - owed_two).abs() <= 1e-7 * owed_one.abs().max(1e-30),
        "checkpointed debt {owed_one:e} against {owed_two:e}"
    );
}

/// The small oscillatory case with a 10 ms period for two periods, on 4 cells along x so that
/// the fluid is cut into the grains' slabs: the per-period transport that every rank
/// integrates from its own grains over the whole bed area (`periods.csv`) is the one
/// process's, within 1e-4 relative (measured: 1e-9 in the first period, 2e-6 in the second,
/// 2e-2 in a third, so the test stops after two: the runs part at round-off and the gap grows
/// as above). Transport counted over one slab's area instead is off by the number of ranks.
#[test]
fn the_period_transport_on_a_fluid_cut_into_slabs_is_that_of_one_process() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/small/oscillatory_sheetflow.toml");
    let overrides = [
        String::from("forcing.period=0.01"),
        String::from("time.end=0.02"),
        String::from("output.every=0.0025"),
        String::from("domain.cells=[4, 2, 6]"),
    ];
    let loaded = case::load(&path, &overrides).expect("the small oscillatory case loads");
    let one = common::scratch("decomposed_periods", "one");
    let two = common::scratch("decomposed_periods", "two");
    run_alone_and_on_two_ranks(&loaded, &one, &two, true);
    let (a, b) = (
        common::SeriesTable::read(&one.join("periods.csv")),
        common::SeriesTable::read(&two.join("periods.csv")),
    );
    let (expected, measured) = (a.column("net_q_s"), b.column("net_q_s"));
    assert!(!expected.is_empty(), "the run completes a period");
    assert_eq!(expected.len(), measured.len());
    for (x, y) in expected.iter().zip(&measured) {
        println!("net q_s: one process {x:.6e}, 2 ranks {y:.6e}");
        assert!(x.abs() > 0.0, "grains move");
        assert!((x - y).abs() <= 1e-4 * x.abs(), "{x} against {y}");
    }
}
