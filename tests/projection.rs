//! After each projection, div(eps u) + d(eps)/dt vanishes: to round-off with the direct spectral
//! solver (eps uniform or eps(z)), to the solver tolerance with PCG (eps varying in 3-D).

use sheetflow::fluid::pressure::SolverChoice;
use sheetflow::fluid::turbulence::{Turbulence, TurbulenceConstants};
use sheetflow::fluid::{FluidModel, FluidParameters, VerticalDiffusion};
use sheetflow::grid::{BoundaryKind, Grid};

fn model(top: BoundaryKind, solver: SolverChoice, tolerance: f64) -> FluidModel {
    let faces = [
        BoundaryKind::Periodic,
        BoundaryKind::Periodic,
        BoundaryKind::FreeSlip,
        BoundaryKind::FreeSlip,
        BoundaryKind::NoSlip {
            wall_velocity: [0.0; 3],
        },
        top,
    ];
    let grid = Grid::new([0.02, 0.01, 0.01], [16, 8, 12], faces);
    let parameters = FluidParameters {
        density: 998.0,
        viscosity: 1e-3,
        turbulence: Turbulence::Vreman,
        turbulence_constants: TurbulenceConstants::STANDARD,
        solver,
        pressure_tolerance: tolerance,
        vertical_diffusion: VerticalDiffusion::Explicit,
    };
    FluidModel::new(grid, parameters)
}

/// A rough, deterministic velocity field of order 0.1 m/s.
fn rough(component: usize, [x, y, z]: [f64; 3]) -> f64 {
    let seed = (x * 1.3e4 + y * 2.9e4 + z * 4.1e4 + component as f64 * 7.7).sin();
    0.1 * (seed * 43758.5453).fract()
}

/// Velocity scale / cell size: the size of a divergence that is not round-off.
const DIVERGENCE_SCALE: f64 = 0.1 / 1.25e-3;

#[test]
fn projection_is_exact_with_a_porosity_profile() {
    for top in [BoundaryKind::Pressure, BoundaryKind::FreeSlip] {
        let mut model = model(top, SolverChoice::Auto, 1e-10);
        model.set_porosity(|_, _, z| 0.4 + 0.6 * (z / 0.01));
        model.set_velocity(rough).unwrap();
        assert!(
            model.max_divergence() < 1e-13 * DIVERGENCE_SCALE * 1e3,
            "{}",
            model.max_divergence()
        );
        for _ in 0..5 {
            model.step(1e-3, 0.01).unwrap();
            let divergence = model.max_divergence();
            assert!(
                divergence < 1e-12 * DIVERGENCE_SCALE,
                "{top:?}: divergence {divergence:e}"
            );
            assert_eq!(model.last_solve.iterations, 0, "direct solve expected");
        }
    }
}

#[test]
fn projection_with_three_dimensional_porosity_reaches_the_tolerance() {
    for solver in [SolverChoice::Auto, SolverChoice::CgJacobi] {
        let mut model = model(BoundaryKind::Pressure, solver, 1e-12);
        model.set_porosity(|x, y, z| {
            0.5 + 0.4 * (z / 0.01) + 0.08 * (600.0 * x).sin() * (900.0 * y).cos()
        });
        model.set_velocity(rough).unwrap();
        for _ in 0..3 {
            model.step(1e-3, 0.01).unwrap();
            let divergence = model.max_divergence();
            assert!(
                divergence < 1e-9 * DIVERGENCE_SCALE,
                "{solver:?}: divergence {divergence:e}"
            );
        }
        println!("{solver:?}: {} iterations", model.last_solve.iterations);
        if solver == SolverChoice::Auto {
            assert!(
                model.last_solve.iterations <= 20,
                "spectral PCG took {}",
                model.last_solve.iterations
            );
        }
    }
}

#[test]
fn porosity_rate_enters_the_continuity_equation() {
    // A uniformly compacting column: d(eps)/dt = -r must be balanced by div(eps u) = r.
    let mut model = model(BoundaryKind::Pressure, SolverChoice::Auto, 1e-10);
    model
        .porosity_rate
        .iter_mut()
        .for_each(|rate| *rate = -0.01);
    model.step(1e-3, 0.0).unwrap();
    assert!(model.max_divergence() < 1e-12, "{}", model.max_divergence());
    // The water leaves through the open top at rate r times the depth.
    let grid = &model.grid;
    let top = model.velocity[2][grid.idx(3, 3, grid.n[2])];
    assert!((top - 0.01 * grid.size[2]).abs() < 1e-12, "outflow {top}");
}
