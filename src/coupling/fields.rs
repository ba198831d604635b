//! The fields the coupling moves between the grid and the grains: the deposits summed over the
//! ranks, the kernels' stencils at the grains, the fluid velocity at a stencil, the pressure
//! gradient and the vorticity on the grid.

use rayon::prelude::*;

use crate::communicator::Communicator;
use crate::fluid::FluidModel;
use crate::fluid::slab::FluidSlabs;
use crate::grid::Grid;

use crate::particles::contact::dot;

use super::SeenFluid;
use super::kernel::{Kernel, Stencil};

/// Complete fields that every rank spread its own grains onto: summed over the ranks when
/// every rank holds the whole grid, or with the ghost layers' shares added to the neighbours'
/// cells on slabs (`FluidSlabs::fold_halos`).
pub(super) fn sum_deposits(
    grid: &Grid,
    fields: &mut [Vec<f64>],
    slabs: Option<&FluidSlabs>,
    comm: &dyn Communicator,
) {
    match slabs {
        Some(slabs) => {
            let mut fields: Vec<&mut [f64]> = fields.iter_mut().map(|f| f.as_mut_slice()).collect();
            slabs.fold_halos(grid, &mut fields, comm);
        }
        None => fields.iter_mut().for_each(|field| comm.sum(field)),
    }
}

/// The one-cell hat `one_cell` where the grains see the fluid at their centres and the
/// porosity `kernel` is wider than a cell along some axis; None otherwise (the kernel's own
/// weights are then those of the one-cell hat, and a second set would repeat them).
pub(super) fn local_kernel(
    kernel: &Kernel,
    one_cell: Kernel,
    seen_fluid: SeenFluid,
) -> Option<Kernel> {
    (seen_fluid == SeenFluid::Local && one_cell.half_width != kernel.half_width).then_some(one_cell)
}

/// Every stencil of `kernel` at `positions`, given `stencils` made at `anchor`: where there
/// are as many, only the stencils of the grains that moved are written again (a grain at its
/// anchor bit for bit, as a held grain is, keeps the same weights), else all of them afresh.
pub(super) fn renew(
    kernel: &Kernel,
    anchor: &[[f64; 3]],
    positions: &[[f64; 3]],
    stencils: &mut Vec<Stencil>,
) {
    if stencils.len() == positions.len() && anchor.len() == positions.len() {
        stencils
            .par_iter_mut()
            .zip(anchor)
            .zip(positions)
            .for_each(|((stencil, anchor), x)| {
                if anchor != x {
                    kernel.write_stencil(*x, stencil);
                }
            });
    } else {
        *stencils = stencils_at(kernel, positions);
    }
}

/// The stencils of `kernel` at `positions`.
pub(super) fn stencils_at(kernel: &Kernel, positions: &[[f64; 3]]) -> Vec<Stencil> {
    positions.par_iter().map(|x| kernel.stencil(*x)).collect()
}

/// The fluid velocity at a grain: every component from its own faces.
pub(super) fn fluid_velocity_at(stencil: &Stencil, grid: &Grid, fluid: &FluidModel) -> [f64; 3] {
    std::array::from_fn(|axis| stencil.interpolate(grid, &fluid.velocity[axis], Some(axis)))
}

/// grad p' on the faces (padded, one array per component): the face difference of the
/// pressure, as the fluid's predictor and projection use it.
pub(super) fn pressure_gradients(grid: &Grid, pressure: &[f64]) -> [Vec<f64>; 3] {
    std::array::from_fn(|axis| {
        let stride = grid.stride[axis];
        let inv_h = 1.0 / grid.h[axis];
        (0..grid.len())
            .map(|n| {
                if n + stride < pressure.len() {
                    (pressure[n + stride] - pressure[n]) * inv_h
                } else {
                    0.0
                }
            })
            .collect()
    })
}

/// curl u at the cell centres (padded; interior filled), from central differences of the
/// cell-centred velocities.
pub fn vorticity(grid: &Grid, velocity: &[Vec<f64>; 3]) -> [Vec<f64>; 3] {
    let centred: [Vec<f64>; 3] = std::array::from_fn(|axis| {
        let s = grid.stride[axis];
        (0..grid.len())
            .map(|n| {
                if n >= s {
                    0.5 * (velocity[axis][n] + velocity[axis][n - s])
                } else {
                    0.0
                }
            })
            .collect()
    });
    let mut out: [Vec<f64>; 3] = std::array::from_fn(|_| vec![0.0; grid.len()]);
    let derivative = |component: usize, along: usize, n: usize| {
        let s = grid.stride[along];
        (centred[component][n + s] - centred[component][n - s]) / (2.0 * grid.h[along])
    };
    for k in 1..=grid.n[2] {
        for j in 1..=grid.n[1] {
            for i in 1..=grid.n[0] {
                let n = grid.idx(i, j, k);
                out[0][n] = derivative(2, 1, n) - derivative(1, 2, n);
                out[1][n] = derivative(0, 2, n) - derivative(2, 0, n);
                out[2][n] = derivative(1, 0, n) - derivative(0, 1, n);
            }
        }
    }
    out
}

pub(super) fn norm(a: [f64; 3]) -> f64 {
    dot(a, a).sqrt()
}
