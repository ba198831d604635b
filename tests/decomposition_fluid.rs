//! The fluid cut into slabs along x (`FluidModel::slab_on`, `fluid::slab`), on ranks that are
//! threads of this process, against the whole fluid stepped in one process.
//!
//! A three-dimensional flow (a shear flow with a swirl of every component, projected to be
//! divergence free), driven along x, with a Smagorinsky eddy viscosity: after 12 steps every
//! face velocity and the pressure agree with the whole run within 1e-12 of the largest value,
//! on 2, 3 and 4 ranks, for
//! - a periodic x with walls in y and a porosity that varies in z only (the direct spectral
//!   solve through the transposes),
//! - the same with a porosity that varies in x and y too (conjugate gradients preconditioned
//!   by the transposed spectral solve, with dot products and means summed over the ranks),
//! - walls in x and a prescribed pressure on top (the end slabs keep the walls).
//!
//! The two runs part only at round-off: the sums over cells are added in another order and
//! the transforms along x and y are taken in the other order on slabs (y first), each exact to
//! a few ulps. 1e-12 is about 10^4 ulps of the largest value, and a halo that were not
//! exchanged, or a transpose that put a row in the wrong place, moves the flow at 1e-3.
//! The grids have 7 cells along x, so slabs of unequal width (2 and 3 cells) are covered.

mod common;

use sheetflow::communicator::Communicator;
use sheetflow::communicator::threads::ThreadRanks;
use sheetflow::fluid::pressure::SolverChoice;
use sheetflow::fluid::turbulence::{Turbulence, TurbulenceConstants};
use sheetflow::fluid::{FluidModel, FluidParameters, VerticalDiffusion};
use sheetflow::grid::{BoundaryKind, Grid};

const STEPS: usize = 12;
const DT: f64 = 2e-3;
const DRIVE: f64 = 0.05;

const WALL: BoundaryKind = BoundaryKind::NoSlip {
    wall_velocity: [0.0; 3],
};

/// A whole fluid of `cells` on `faces` with a swirling shear flow and the porosity
/// `porosity(x, y, z)`.
fn whole_fluid(
    cells: [usize; 3],
    faces: [BoundaryKind; 6],
    porosity: fn(f64, f64, f64) -> f64,
) -> FluidModel {
    let grid = Grid::new([0.07, 0.04, 0.05], cells, faces);
    let parameters = FluidParameters {
        density: 1000.0,
        viscosity: 1e-3,
        turbulence: Turbulence::Smagorinsky,
        turbulence_constants: TurbulenceConstants::STANDARD,
        solver: SolverChoice::Auto,
        pressure_tolerance: 1e-12,
        vertical_diffusion: VerticalDiffusion::Explicit,
    };
    let mut fluid = FluidModel::new(grid, parameters);
    fluid.set_porosity(porosity);
    let size = fluid.grid.size;
    fluid
        .set_velocity(|component, [x, y, z]| {
            let (a, b, c) = (
                2.0 * std::f64::consts::PI * x / size[0],
                std::f64::consts::PI * y / size[1],
                std::f64::consts::PI * z / size[2],
            );
            match component {
                0 => 0.2 * z / size[2] + 0.03 * a.sin() * b.cos() * c.sin(),
                1 => 0.02 * a.cos() * b.sin() * c.cos(),
                _ => 0.025 * (a + 0.3).sin() * (2.0 * b).cos() * c.sin(),
            }
        })
        .expect("the initial projection converges");
    fluid
}

/// Step a model `STEPS` times on its ranks.
fn run(fluid: &mut FluidModel, comm: &dyn Communicator) {
    for _ in 0..STEPS {
        fluid
            .step_on(DT, DRIVE, comm)
            .expect("the pressure solve converges");
    }
}

/// The largest difference between two whole fluids' velocity and pressure, over the largest
/// value of each field.
fn relative_gap(a: &FluidModel, b: &FluidModel) -> f64 {
    let fields = |f: &FluidModel| {
        let mut fields: Vec<Vec<f64>> = f.velocity.to_vec();
        fields.push(f.pressure.clone());
        fields
    };
    fields(a)
        .iter()
        .zip(fields(b))
        .map(|(x, y)| {
            let largest = x.iter().fold(0.0f64, |m, v| m.max(v.abs())).max(1e-30);
            x.iter()
                .zip(&y)
                .fold(0.0f64, |m, (p, q)| m.max((p - q).abs()))
                / largest
        })
        .fold(0.0, f64::max)
}

fn check(faces: [BoundaryKind; 6], porosity: fn(f64, f64, f64) -> f64, expect_iterations: bool) {
    check_on([7, 4, 6], faces, porosity, expect_iterations);
}

fn check_on(
    cells: [usize; 3],
    faces: [BoundaryKind; 6],
    porosity: fn(f64, f64, f64) -> f64,
    expect_iterations: bool,
) {
    let mut whole = whole_fluid(cells, faces, porosity);
    run(&mut whole, &sheetflow::communicator::SingleProcess);
    assert_eq!(whole.last_solve.iterations > 0, expect_iterations);
    for ranks in [2, 3, 4] {
        let gathered = ThreadRanks::run(ranks, |comm| {
            let mut slab = whole_fluid(cells, faces, porosity)
                .slab_on(comm)
                .expect("7 cells cut into at most 4 slabs");
            run(&mut slab, comm);
            assert_eq!(slab.last_solve.iterations, whole.last_solve.iterations);
            slab.gather_on(comm)
        });
        let on_ranks = gathered[0].as_ref().expect("rank 0 holds the whole fluid");
        assert!(gathered[1..].iter().all(Option::is_none));
        let gap = relative_gap(&whole, on_ranks);
        assert!(
            gap < 1e-12,
            "{ranks} ranks: the fluid is {gap:.2e} away from the whole run"
        );
        assert_eq!(on_ranks.time, whole.time);
    }
}

fn channel_faces() -> [BoundaryKind; 6] {
    [
        BoundaryKind::Periodic,
        BoundaryKind::Periodic,
        WALL,
        BoundaryKind::FreeSlip,
        WALL,
        BoundaryKind::FreeSlip,
    ]
}

#[test]
fn a_periodic_channel_with_layered_porosity_matches_the_whole_fluid() {
    check(channel_faces(), |_, _, z| 0.6 + 5.0 * z, false);
}

#[test]
fn a_periodic_channel_with_porosity_varying_in_x_and_y_matches_the_whole_fluid() {
    check(
        channel_faces(),
        |x, y, z| 0.6 + 5.0 * z + 0.1 * (90.0 * x).sin() * (70.0 * y).cos(),
        true,
    );
}

/// Fewer cells along y than ranks (2, and the 1 of a tunnel column): the ranks without y modes
/// take part in the transposes and idle in the tridiagonal solves.
#[test]
fn ranks_without_y_modes_take_part_in_the_pressure_solve() {
    for ny in [1, 2] {
        check_on(
            [7, ny, 6],
            channel_faces(),
            |x, y, z| 0.6 + 5.0 * z + 0.1 * (90.0 * x).sin() * (70.0 * y).cos(),
            true,
        );
        check_on([7, ny, 6], channel_faces(), |_, _, z| 0.6 + 5.0 * z, false);
    }
}

#[test]
fn a_box_walled_in_x_under_a_prescribed_pressure_matches_the_whole_fluid() {
    let faces = [
        WALL,
        BoundaryKind::FreeSlip,
        BoundaryKind::Periodic,
        BoundaryKind::Periodic,
        WALL,
        BoundaryKind::Pressure,
    ];
    check(faces, |x, _, z| 0.7 + 4.0 * z + 2.0 * x, true);
}

/// `sheetflow run` of a fluid alone on ranks (`Simulation::run_on`, the fluid cut into slabs
/// by `CoupledModel::decompose`, rank 0 gathering it for every output): Stokes' oscillating
/// boundary layer on 6 x 4 x 64 cells for 0.3 s writes the `series.csv` and the checkpoint of
/// one process on 2 and on 3 ranks, every column within 1e-9 relative (the largest divergence
/// and the wall time excepted: round-off and the clock); the checkpoint rank 0 wrote restores
/// in one process to the fluid of the one-process run within 1e-9 of each field's largest
/// value.
#[test]
fn a_fluid_run_on_ranks_writes_the_outputs_of_one_process() {
    use sheetflow::case;
    use sheetflow::simulation::Simulation;
    use std::path::Path;
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/stokes_layer.toml");
    let overrides = [
        String::from("time.end=0.3"),
        String::from("domain.cells=[6, 4, 64]"),
        String::from("output.every=0.05"),
    ];
    let loaded = case::load(&path, &overrides).expect("the Stokes-layer case loads");
    let one = common::scratch("decomposed_fluid_run", "one");
    let mut simulation = Simulation::from_case(&loaded, Some(&one)).unwrap();
    simulation.run(&mut |_| {}).unwrap();
    for ranks in [2, 3] {
        let on_ranks = common::scratch("decomposed_fluid_run", &format!("ranks{ranks}"));
        ThreadRanks::run(ranks, |comm| {
            let directory = (comm.rank() == 0).then_some(on_ranks.as_path());
            let mut simulation = Simulation::from_case(&loaded, directory).unwrap();
            simulation.model.decompose(comm).expect("6 cells along x");
            assert_eq!(simulation.model.fluid.grid.n[0], 6 / ranks);
            simulation.run_on(comm, &mut |_| {}).unwrap();
        });
        let (a, b) = (
            common::SeriesTable::read(&one.join("series.csv")),
            common::SeriesTable::read(&on_ranks.join("series.csv")),
        );
        assert_eq!(a.column("time").len(), b.column("time").len());
        for name in a.names() {
            if name == "wall_time" || name == "max_divergence" {
                continue;
            }
            for (x, y) in a.column(name).iter().zip(b.column(name)) {
                if x.is_nan() && y.is_nan() {
                    continue;
                }
                let scale = x.abs().max(y.abs()).max(1e-30);
                assert!(
                    (x - y).abs() <= 1e-9 * scale,
                    "{ranks} ranks, {name}: {x} against {y}"
                );
            }
        }
        let bytes = sheetflow::output::checkpoint::read(&on_ranks).unwrap();
        let state = sheetflow::output::checkpoint::decode(&bytes, "checkpoint").unwrap();
        let mut restarted = Simulation::from_case(&loaded, None).unwrap();
        restarted.restore(state).unwrap();
        let gap = relative_gap(&simulation.model.fluid, &restarted.model.fluid);
        assert!(
            gap < 1e-9,
            "{ranks} ranks: the checkpoint is {gap:.2e} away"
        );
    }
}
