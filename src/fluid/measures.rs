//! Measures of the fluid's state for the time-step policy, the guards and the outputs: the
//! first non-finite value, the largest divergence, advective rate, drag rate and viscosity.

use rayon::prelude::*;

use super::{FluidModel, divergence_at, max_or_nan};

impl FluidModel {
    /// The first interior cell (x fastest, then y, z) whose velocity faces or pressure hold a
    /// NaN or infinity: the field's name and the cell's 1-based indices.
    pub fn first_non_finite(&self) -> Option<(&'static str, [usize; 3])> {
        let grid = &self.grid;
        let fields = [
            ("velocity u", &self.velocity[0]),
            ("velocity v", &self.velocity[1]),
            ("velocity w", &self.velocity[2]),
            ("pressure", &self.pressure),
        ];
        if fields
            .iter()
            .all(|(_, field)| field.iter().all(|value| value.is_finite()))
        {
            return None;
        }
        for k in 1..=grid.n[2] {
            for j in 1..=grid.n[1] {
                for i in 1..=grid.n[0] {
                    let n = grid.idx(i, j, k);
                    if let Some((name, _)) = fields.iter().find(|(_, field)| !field[n].is_finite())
                    {
                        return Some((name, [i, j, k]));
                    }
                }
            }
        }
        Some(("ghost values", [0, 0, 0]))
    }

    /// Largest |div(eps u) + d(eps)/dt| over the cells (1/s).
    pub fn max_divergence(&self) -> f64 {
        self.max_over_cells(|n, compact| {
            (divergence_at(&self.grid, &self.velocity, &self.porosity_face, n)
                + self.porosity_rate[compact])
                .abs()
        })
    }

    /// Largest advective Courant number rate sum_d |u_d|/h_d over the cells (1/s).
    pub fn max_advective_rate(&self) -> f64 {
        let grid = &self.grid;
        self.max_over_cells(|n, _| {
            (0..3)
                .map(|d| {
                    let face_speed = self.velocity[d][n].abs();
                    face_speed.max(self.velocity[d][n - grid.stride[d]].abs()) / grid.h[d]
                })
                .sum()
        })
    }

    /// Maximum of `value(padded index, compact index)` over the interior cells.
    /// Largest `value(padded index, compact index)` over the interior cells; NaN if any value
    /// is NaN (so that the stability guard sees it).
    fn max_over_cells(&self, value: impl Fn(usize, usize) -> f64 + Sync) -> f64 {
        let grid = &self.grid;
        let [nx, ny, nz] = grid.n;
        let per_plane: Vec<f64> = (1..nz + 1)
            .into_par_iter()
            .with_min_len(grid.min_len(1))
            .map(|k| {
                let mut worst: f64 = 0.0;
                for j in 1..=ny {
                    for i in 1..=nx {
                        let compact = (i - 1) + nx * (j - 1) + nx * ny * (k - 1);
                        worst = max_or_nan(worst, value(grid.idx(i, j, k), compact));
                    }
                }
                worst
            })
            .collect();
        per_plane.into_iter().fold(0.0, max_or_nan)
    }

    /// The drag relaxation time `rho eps / K` (s) of the pore water in the cell at padded index
    /// `n`: the shortest over its six faces, where the grains' drag coefficient K (per unit
    /// volume, [`Exchange`](super::Exchange)) pulls the water towards their velocity; None without an exchange or
    /// grains there.
    pub fn drag_relaxation_time(&self, n: usize) -> Option<f64> {
        let exchange = self.exchange.as_ref()?;
        let density = self.parameters.density;
        (0..3)
            .flat_map(|axis| [(axis, n), (axis, n - self.grid.stride[axis])])
            .filter(|&(axis, face)| exchange.coefficient[axis][face] > 0.0)
            .map(|(axis, face)| {
                density * self.porosity_face[axis][face] / exchange.coefficient[axis][face]
            })
            .reduce(f64::min)
    }

    /// The largest drag rate `K / (rho eps)` (1/s) over the faces, the inverse of the shortest
    /// drag relaxation time of the pore water ([`FluidModel::drag_relaxation_time`]); 0 without
    /// an exchange.
    pub fn max_drag_rate(&self) -> f64 {
        let Some(exchange) = &self.exchange else {
            return 0.0;
        };
        let density = self.parameters.density;
        let grid = &self.grid;
        let mut largest: f64 = 0.0;
        for axis in 0..3 {
            let (coefficient, eps) = (&exchange.coefficient[axis], &self.porosity_face[axis]);
            let ranges = grid.unknown_ranges(axis);
            for k in ranges[2].0..=ranges[2].1 {
                for j in ranges[1].0..=ranges[1].1 {
                    for i in ranges[0].0..=ranges[0].1 {
                        let n = grid.idx(i, j, k);
                        largest = max_or_nan(largest, coefficient[n] / (density * eps[n]));
                    }
                }
            }
        }
        largest
    }

    /// Largest kinematic viscosity nu + nu_t (m^2/s) over the cells.
    pub fn max_total_viscosity(&self) -> f64 {
        let nu = self.parameters.kinematic_viscosity();
        nu + self.eddy_viscosity.iter().copied().fold(0.0, f64::max)
    }
}
