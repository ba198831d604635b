//! The grains' volume on the grid: the porosity of cells and faces that the kernel builds from
//! the grains (docs/theory.md §3), and its rate d(eps)/dt for the fluid's continuity
//! ([`PorosityRate`]).
//!
//! ```text
//! phi_n = sum_a w_n(x_a) V_a / V_cell,   eps_n = max(1 - phi_n, min_porosity)
//! d(eps)/dt = (eps^n - eps^(n-1)) / dt^(n-1)             "previous_step"
//! d(eps)/dt = (eps(x^n + dt v^n) - eps(x^n)) / dt        "same_step"
//! d(eps)/dt = the mean of the two                        "centred"
//! ```
//!
//! The first face inside a wall also takes the share of the wall's own face, so its porosity is
//! per its 1.5 cells ([`face_cells`]); faces on a wall carry clear water.

use rayon::prelude::*;

use super::kernel::Stencil;
use super::{Coupling, PorosityRate, sphere_volume, sum_deposits};
use crate::communicator::Communicator;
use crate::fluid::FluidModel;
use crate::fluid::boundary::FieldKind;
use crate::fluid::slab::{FluidSlabs, Ranks};
use crate::grid::Grid;
use crate::particles::DemModel;
use crate::particles::contact::{add, scale};

impl Coupling {
    /// The solid volume fraction of the cells and of the faces normal to x, y, z (padded), from
    /// the grains at the anchor positions, before clamping.
    fn solid_fractions(
        &self,
        grid: &Grid,
        dem: &DemModel,
        slabs: Option<&FluidSlabs>,
        comm: &dyn Communicator,
    ) -> [Vec<f64>; 4] {
        let mut solid: [Vec<f64>; 4] = std::array::from_fn(|_| vec![0.0; grid.len()]);
        let radius = &dem.particles.radius;
        // One field per task, each summed over the grains in their order: the same sums on
        // any number of threads.
        solid.par_iter_mut().enumerate().for_each(|(set, field)| {
            deposit_volumes(grid, &self.stencils, radius, set.checked_sub(1), field);
        });
        sum_deposits(grid, &mut solid, slabs, comm);
        solid
    }

    /// The porosity of the cells (padded, clamped at `min_porosity`) that the grains would
    /// build after moving on for `dt` (s) at their present velocities, from the kernel's
    /// stencils at `x + dt v`.
    fn porosity_ahead(
        &self,
        grid: &Grid,
        dem: &DemModel,
        dt: f64,
        slabs: Option<&FluidSlabs>,
        comm: &dyn Communicator,
    ) -> Vec<f64> {
        let particles = &dem.particles;
        let moving = particles.position.par_iter().zip(&particles.velocity);
        let ahead = |(x, v): (&[f64; 3], &[f64; 3])| add(*x, scale(*v, dt));
        let stencils: Vec<Stencil> = if self.stencils.len() == particles.len() {
            // A grain that stays at its anchor (a held one) keeps its stencil there.
            moving
                .zip(&self.anchor)
                .zip(&self.stencils)
                .map(|((grain, anchor), now)| {
                    let ahead = ahead(grain);
                    if ahead == *anchor {
                        *now
                    } else {
                        self.kernel.stencil(ahead)
                    }
                })
                .collect()
        } else {
            moving
                .map(|grain| self.kernel.stencil(ahead(grain)))
                .collect()
        };
        let mut solid = [vec![0.0; grid.len()]];
        deposit_volumes(grid, &stencils, &particles.radius, None, &mut solid[0]);
        sum_deposits(grid, &mut solid, slabs, comm);
        let min = self.parameters.min_porosity;
        let [solid] = solid;
        solid.into_iter().map(|phi| (1.0 - phi).max(min)).collect()
    }

    /// d(eps)/dt of the cells (compact) for the fluid's continuity in the coming step of `dt`
    /// (s), the grains at the anchor building `cell` (padded) now ([`PorosityRate`]).
    pub(super) fn porosity_rate(
        &self,
        fluid: &FluidModel,
        dem: &DemModel,
        cell: &[f64],
        dt: f64,
        previous_dt: Option<f64>,
        comm: &dyn Communicator,
    ) -> Vec<f64> {
        let grid = &fluid.grid;
        match self.parameters.porosity_rate {
            PorosityRate::PreviousStep => match (&self.previous_porosity, previous_dt) {
                (Some(previous), Some(interval)) => {
                    compact(grid, |n| (cell[n] - previous[n]) / interval)
                }
                _ => vec![0.0; grid.cell_count()],
            },
            PorosityRate::SameStep => {
                let ahead = self.porosity_ahead(grid, dem, dt, fluid.slabs.as_ref(), comm);
                compact(grid, |n| (ahead[n] - cell[n]) / dt)
            }
            PorosityRate::Centred => {
                let ahead = self.porosity_ahead(grid, dem, dt, fluid.slabs.as_ref(), comm);
                compact(grid, |n| {
                    let coming = (ahead[n] - cell[n]) / dt;
                    match (&self.previous_porosity, previous_dt) {
                        (Some(previous), Some(interval)) => {
                            0.5 * (coming + (cell[n] - previous[n]) / interval)
                        }
                        _ => coming,
                    }
                })
            }
        }
    }

    /// Porosity of cells and faces from the grains at the anchor positions, clamped at
    /// `min_porosity`, and the number of cells clamped.
    pub(super) fn porosity(
        &self,
        grid: &Grid,
        dem: &DemModel,
        slabs: &Option<FluidSlabs>,
        comm: &dyn Communicator,
    ) -> (Vec<f64>, [Vec<f64>; 3], usize) {
        let min = self.parameters.min_porosity;
        let ranks = Ranks::of(slabs, comm);
        let to_porosity = |solid: Vec<f64>| -> Vec<f64> {
            let mut eps: Vec<f64> = solid.into_iter().map(|phi| (1.0 - phi).max(min)).collect();
            ranks.fill(grid, &mut eps, FieldKind::Scalar);
            eps
        };
        let [cells, mut x, mut y, mut z] = self.solid_fractions(grid, dem, slabs.as_ref(), comm);
        for (axis, face) in [&mut x, &mut y, &mut z].into_iter().enumerate() {
            per_face_volume(grid, axis, face);
        }
        let clamped = compact(grid, |n| cells[n])
            .iter()
            .filter(|phi| 1.0 - **phi < min)
            .count();
        let clamped = ranks.sum(clamped as f64) as usize;
        let cell = to_porosity(cells);
        let mut face = [x, y, z].map(to_porosity);
        for (axis, face) in face.iter_mut().enumerate() {
            clear_wall_faces(grid, face, axis);
        }
        (cell, face, clamped)
    }
}

/// Add the volume of each grain (radius in m), in cell volumes, to `field` through its stencil:
/// on the cell centres (`face_axis` None) or on the faces normal to an axis.
fn deposit_volumes(
    grid: &Grid,
    stencils: &[Stencil],
    radius: &[f64],
    face_axis: Option<usize>,
    field: &mut [f64],
) {
    let cell_volume = grid.cell_volume();
    for (stencil, radius) in stencils.iter().zip(radius) {
        let volume = sphere_volume(*radius) / cell_volume;
        stencil.for_each_node(grid, face_axis, |n, weight| field[n] += volume * weight);
    }
}

/// The control volume, in cells, of the face `n` (padded index) normal to `axis`: 1, and half a
/// cell more for each wall whose face's share it takes (the first face inside a wall; both
/// walls' shares when the axis has two cells between walls).
pub fn face_cells(grid: &Grid, axis: usize, n: usize) -> f64 {
    let cells = grid.n[axis];
    let layer = (n / grid.stride[axis]) % (cells + 2);
    let mut volume = 1.0;
    if cells >= 2 && layer == 1 && grid.faces[2 * axis].is_wall() {
        volume += 0.5;
    }
    if cells >= 2 && layer == cells - 1 && grid.faces[2 * axis + 1].is_wall() {
        volume += 0.5;
    }
    volume
}

/// Turn what the grains deposited on the faces normal to `axis` (per cell volume) into a
/// density over each face's control volume ([`face_cells`]).
pub(super) fn per_face_volume(grid: &Grid, axis: usize, face: &mut [f64]) {
    if !(grid.faces[2 * axis].is_wall() || grid.faces[2 * axis + 1].is_wall()) {
        return;
    }
    for (n, value) in face.iter_mut().enumerate() {
        *value /= face_cells(grid, axis, n);
    }
}

/// Faces on a wall carry clear water (eps = 1): the flux through a distributor plate is the
/// superficial inflow velocity, and no grain volume sits in a wall.
fn clear_wall_faces(grid: &Grid, face: &mut [f64], axis: usize) {
    let stride = grid.stride[axis];
    for (high, layer) in [(false, 0), (true, grid.n[axis])] {
        if !grid.faces[2 * axis + high as usize].is_wall() {
            continue;
        }
        for (n, value) in face.iter_mut().enumerate() {
            if (n / stride) % (grid.n[axis] + 2) == layer {
                *value = 1.0;
            }
        }
    }
}

/// Apply `value(padded index)` over the interior cells, x fastest, into a compact array.
fn compact(grid: &Grid, value: impl Fn(usize) -> f64) -> Vec<f64> {
    let mut out = Vec::with_capacity(grid.cell_count());
    for k in 1..=grid.n[2] {
        for j in 1..=grid.n[1] {
            for i in 1..=grid.n[0] {
                out.push(value(grid.idx(i, j, k)));
            }
        }
    }
    out
}
