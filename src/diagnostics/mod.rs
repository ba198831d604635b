//! Flow diagnostics: plane averages, bulk velocity, kinetic energy, bed shear stress, the
//! column's current and the thesis's convergence rate (4.6.2). Sums are taken per z-plane and then in plane order, which
//! keeps them independent of the thread count and ready to become an all-reduce.

pub mod column_balance;
pub mod phase;
pub mod sediment;
pub mod summary;

use rayon::prelude::*;

use crate::communicator::{Communicator, SingleProcess};
use crate::fluid::FluidModel;
use crate::forcing::BodyForce;

pub use crate::fluid::column::{plane_average, profile};

/// Plane-averaged superficial-weighted fluid velocity u(z) (m/s) at the cell-centre heights.
pub fn velocity_profile(model: &FluidModel) -> Vec<f64> {
    profile(model, &model.velocity[0])
}

/// Plane-averaged solid fraction c = 1 - eps at the cell-centre heights.
pub fn solid_fraction_profile(model: &FluidModel) -> Vec<f64> {
    profile(model, &model.porosity)
        .into_iter()
        .map(|eps| 1.0 - eps)
        .collect()
}

/// x momentum of the fluid, `sum rho eps u V_cell` over the x-face unknowns (kg m/s).
pub fn fluid_momentum(model: &FluidModel) -> f64 {
    let grid = &model.grid;
    let ranges = grid.unknown_ranges(0);
    let mut sum = 0.0;
    for k in ranges[2].0..=ranges[2].1 {
        for j in ranges[1].0..=ranges[1].1 {
            for i in ranges[0].0..=ranges[0].1 {
                let n = grid.idx(i, j, k);
                sum += model.porosity_face[0][n] * model.velocity[0][n];
            }
        }
    }
    sum * model.parameters.density * grid.cell_volume()
}

/// x momentum of the fluid above the height `z` (m), `sum rho eps u V_cell` over the x-faces
/// weighted by the fraction of their cell above `z` (kg m/s).
pub fn fluid_momentum_above(model: &FluidModel, z: f64) -> f64 {
    let grid = &model.grid;
    let ranges = grid.unknown_ranges(0);
    let mut sum = 0.0;
    for k in ranges[2].0..=ranges[2].1 {
        let weight = grid.fraction_above(k, z);
        for j in ranges[1].0..=ranges[1].1 {
            for i in ranges[0].0..=ranges[0].1 {
                let n = grid.idx(i, j, k);
                sum += weight * model.porosity_face[0][n] * model.velocity[0][n];
            }
        }
    }
    sum * model.parameters.density * grid.cell_volume()
}

/// Fluid-volume-weighted mean x-velocity sum(eps u) / sum(eps) over the x-faces (m/s).
pub fn mean_velocity(model: &FluidModel) -> f64 {
    let grid = &model.grid;
    let sums: Vec<(f64, f64)> = (1..grid.n[2] + 1)
        .into_par_iter()
        .with_min_len(model.grid.min_len(1))
        .map(|k| {
            let mut weighted = 0.0;
            let mut volume = 0.0;
            for j in 1..=grid.n[1] {
                for i in 1..=grid.n[0] {
                    let n = grid.idx(i, j, k);
                    weighted += model.porosity_face[0][n] * model.velocity[0][n];
                    volume += model.porosity_face[0][n];
                }
            }
            (weighted, volume)
        })
        .collect();
    let (weighted, volume) = sums
        .iter()
        .fold((0.0, 0.0), |acc, s| (acc.0 + s.0, acc.1 + s.1));
    weighted / volume
}

/// Kinetic energy of the fluid, (rho/2) sum eps u_d^2 V over all faces (J).
pub fn kinetic_energy(model: &FluidModel) -> f64 {
    let grid = &model.grid;
    let density = model.parameters.density;
    let volume = grid.cell_volume();
    let per_plane: Vec<f64> = (1..grid.n[2] + 1)
        .into_par_iter()
        .with_min_len(model.grid.min_len(1))
        .map(|k| {
            let mut sum = 0.0;
            for j in 1..=grid.n[1] {
                for i in 1..=grid.n[0] {
                    let n = grid.idx(i, j, k);
                    for d in 0..3 {
                        let u = model.velocity[d][n];
                        sum += model.porosity_face[d][n] * u * u;
                    }
                }
            }
            sum
        })
        .collect();
    0.5 * density * volume * per_plane.iter().sum::<f64>()
}

/// Speed |u| at each interior cell centre (compact), for the convergence rate.
pub fn cell_speeds(model: &FluidModel) -> Vec<f64> {
    let grid = &model.grid;
    let mut speeds = Vec::with_capacity(grid.cell_count());
    for k in 1..=grid.n[2] {
        for j in 1..=grid.n[1] {
            for i in 1..=grid.n[0] {
                let n = grid.idx(i, j, k);
                let mut squared = 0.0;
                for d in 0..3 {
                    let centred =
                        0.5 * (model.velocity[d][n] + model.velocity[d][n - grid.stride[d]]);
                    squared += centred * centred;
                }
                speeds.push(squared.sqrt());
            }
        }
    }
    speeds
}

/// Thesis eq. of 4.6.2: sum_i | |u_i^n| - |u_i^(n-1)| | / number of cells (m/s per step).
pub fn convergence_rate(previous_speeds: &[f64], speeds: &[f64]) -> f64 {
    let sum: f64 = previous_speeds
        .iter()
        .zip(speeds)
        .map(|(a, b)| (a - b).abs())
        .sum();
    sum / speeds.len() as f64
}

/// Plane-averaged fluid shear stress on the bottom wall (Pa): the viscous flux the solver applies
/// there, tau_b = mu (u_1 - u_ghost) / dz = 2 mu (u_1 - U_w) / dz. It is the stress of the
/// discrete momentum balance of the column, and like the column's momentum it is second-order
/// accurate (a one-sided fit of u near the wall converges only at first order, because the
/// near-wall velocities carry an O(dz^2) error that the fit divides by dz).
pub fn bottom_shear_stress(model: &FluidModel) -> f64 {
    let grid = &model.grid;
    let wall_velocity = match grid.faces[4] {
        crate::grid::BoundaryKind::NoSlip { wall_velocity } => wall_velocity[0],
        _ => return 0.0,
    };
    let first = plane_average(model, &model.velocity[0], 1) - wall_velocity;
    let viscosity = model.parameters.viscosity
        + model.parameters.density * plane_average(model, &model.eddy_viscosity, 1);
    2.0 * viscosity * first / grid.h[2]
}

/// The current in the column (m/s): the plane-averaged velocity of the top fluid layer less
/// the free stream U0(t).
pub fn measured_current(model: &FluidModel, body_force: &BodyForce) -> f64 {
    measured_current_on(model, body_force, &SingleProcess)
}

/// [`measured_current`] of a fluid on slabs, every rank together.
pub fn measured_current_on(
    model: &FluidModel,
    body_force: &BodyForce,
    comm: &dyn Communicator,
) -> f64 {
    let own = plane_average(model, &model.velocity[0], model.grid.n[2]);
    let lid = fluid_mean_on(model, comm, own);
    lid - body_force.free_stream(model.time).unwrap_or(0.0)
}

/// The whole fluid's mean of a quantity whose mean over this rank's slab is `value`: the
/// slabs' means weighted by their cells and summed in rank order (`value` for a whole fluid).
pub fn fluid_mean_on(fluid: &FluidModel, comm: &dyn Communicator, value: f64) -> f64 {
    let Some(slabs) = &fluid.slabs else {
        return value;
    };
    let mut sum = [value * fluid.grid.cell_count() as f64];
    comm.sum(&mut sum);
    sum[0] / slabs.whole.cell_count() as f64
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fluid::pressure::SolverChoice;
    use crate::fluid::turbulence::{Turbulence, TurbulenceConstants};
    use crate::fluid::{FluidParameters, VerticalDiffusion};
    use crate::grid::{BoundaryKind, Grid};

    #[test]
    fn momentum_above_a_level_is_the_share_of_the_column_above_it() {
        let wall = BoundaryKind::NoSlip {
            wall_velocity: [0.0; 3],
        };
        let faces = [
            BoundaryKind::Periodic,
            BoundaryKind::Periodic,
            BoundaryKind::Periodic,
            BoundaryKind::Periodic,
            wall,
            BoundaryKind::FreeSlip,
        ];
        let grid = Grid::new([4e-3, 2e-3, 8e-3], [4, 2, 8], faces);
        let parameters = FluidParameters {
            density: 998.0,
            viscosity: 1e-3,
            turbulence: Turbulence::None,
            turbulence_constants: TurbulenceConstants::STANDARD,
            solver: SolverChoice::Auto,
            pressure_tolerance: 1e-10,
            vertical_diffusion: VerticalDiffusion::Explicit,
        };
        let mut model = FluidModel::new(grid, parameters);
        model
            .set_velocity(|c, _| if c == 0 { 0.1 } else { 0.0 })
            .unwrap();
        let total = fluid_momentum(&model);
        // 2.25 of the 8 cell layers lie above z = 5.75 mm.
        let above = fluid_momentum_above(&model, 5.75e-3);
        assert!(
            (above - 2.25 / 8.0 * total).abs() < 1e-12 * total,
            "{above} of {total}"
        );
        assert_eq!(fluid_momentum_above(&model, 0.0), total);
    }
}
