//! Pressure projection: Poisson solvers for `div(eps grad phi) = f` on cell centres.
//!
//! Discretisation (second order, finite volume on the MAC grid):
//!
//! ```text
//! (L phi)_c = sum_d [ eps_d+ (phi_c+d - phi_c) - eps_d- (phi_c - phi_c-d) ] / h_d^2
//! ```
//!
//! with `eps_d±` the porosity on the two faces of the cell along axis d. Walls carry no flux
//! (Neumann), a prescribed-pressure face has `phi = 0` on the face (Dirichlet), periodic faces wrap.
//!
//! Three solvers share this operator (docs/design.md §2):
//! - [`SpectralSolver`] (`fluid::spectral`): exact for a porosity that varies with z only. Real FFTs along periodic
//!   axes and DCT-II along walled horizontal axes diagonalise the horizontal part; what is left is
//!   one tridiagonal system in z per horizontal wavenumber (Thomas algorithm, pre-factorised).
//! - PCG preconditioned by the spectral solver built on the plane-averaged porosity: for a
//!   porosity that varies in x and y (particles), it converges in a few iterations and takes one
//!   when eps = eps(z).
//! - PCG with a Jacobi preconditioner: the fallback that needs nothing but the operator.
//!
//! Dot products are summed per z-plane and then in plane order, so results do not depend on the
//! number of threads.

use serde::{Deserialize, Serialize};

use rayon::prelude::*;

use super::boundary::FieldKind;
use super::slab::Ranks;
pub use super::spectral::SpectralSolver;
use crate::grid::{BoundaryKind, Grid};

/// Which Poisson solver the projection uses (`fluid.pressure_solver` in a case file).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SolverChoice {
    /// "auto": direct spectral solve when eps is horizontally uniform, spectral-preconditioned
    /// CG otherwise.
    Auto,
    /// "cg_jacobi": Jacobi-preconditioned CG, for any layout (the fallback).
    CgJacobi,
}

/// Result of one pressure solve.
#[derive(Clone, Copy, Debug, Default, Serialize, Deserialize)]
pub struct SolveReport {
    /// CG iterations used (0 for a direct spectral solve).
    pub iterations: usize,
    /// Final relative residual ||f - L phi|| / ||f||.
    pub relative_residual: f64,
}

/// A pressure solve that did not reach its tolerance.
#[derive(Clone, Debug)]
pub struct SolveFailure {
    pub iterations: usize,
    pub relative_residual: f64,
    pub tolerance: f64,
}

impl std::fmt::Display for SolveFailure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "pressure solver did not converge: relative residual {:.3e} after {} iterations \
             (tolerance {:.1e}); the porosity field may be too rough or the time step too large",
            self.relative_residual, self.iterations, self.tolerance
        )
    }
}

/// Apply `L phi` (with the coefficients `eps_face`) to the padded `phi`, whose ghosts are filled
/// here; the result goes to the compact interior array `out` (x fastest).
pub fn apply_operator(
    grid: &Grid,
    eps_face: &[Vec<f64>; 3],
    phi: &mut [f64],
    out: &mut [f64],
    ranks: Ranks,
) {
    ranks.fill(grid, phi, FieldKind::Pressure);
    let [nx, ny, _] = grid.n;
    let inv_h2 = grid.h.map(|h| 1.0 / (h * h));
    let stride = grid.stride;
    let phi = &*phi;
    out.par_chunks_mut(nx * ny)
        .with_min_len(grid.min_len(1))
        .enumerate()
        .for_each(|(k0, plane)| {
            for j in 1..=ny {
                for i in 1..=nx {
                    let n = grid.idx(i, j, k0 + 1);
                    let centre = phi[n];
                    let mut sum = 0.0;
                    for d in 0..3 {
                        let s = stride[d];
                        let coefficient = &eps_face[d];
                        sum += (coefficient[n] * (phi[n + s] - centre)
                            - coefficient[n - s] * (centre - phi[n - s]))
                            * inv_h2[d];
                    }
                    plane[(i - 1) + nx * (j - 1)] = sum;
                }
            }
        });
}

/// Deterministic dot product of two compact arrays: per-plane sums added in plane order, then
/// over the ranks in rank order.
fn dot(plane_len: usize, min_len: usize, a: &[f64], b: &[f64], ranks: Ranks) -> f64 {
    let partial: Vec<f64> = a
        .par_chunks(plane_len)
        .zip(b.par_chunks(plane_len))
        .with_min_len(min_len)
        .map(|(a, b)| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>())
        .collect();
    ranks.sum(partial.iter().sum())
}

/// Subtract the mean over all `cells` of the whole grid (this rank holds `a` of them).
pub(super) fn remove_mean(
    plane_len: usize,
    min_len: usize,
    a: &mut [f64],
    cells: usize,
    ranks: Ranks,
) {
    let partial: Vec<f64> = a
        .par_chunks(plane_len)
        .with_min_len(min_len)
        .map(|plane| plane.iter().sum::<f64>())
        .collect();
    let mean = ranks.sum(partial.iter().sum::<f64>()) / cells as f64;
    a.par_iter_mut()
        .with_min_len(min_len.saturating_mul(plane_len))
        .for_each(|value| *value -= mean);
}

/// The projection's Poisson solver with its work arrays.
pub struct PressureSolver {
    choice: SolverChoice,
    tolerance: f64,
    max_iterations: usize,
    spectral: Option<SpectralSolver>,
    /// True when eps is horizontally uniform, so the spectral solve is exact.
    exact_spectral: bool,
    jacobi: Vec<f64>,
    singular: bool,
    /// Cells of the whole grid (of all ranks' slabs together).
    whole_cells: usize,
    residual: Vec<f64>,
    preconditioned: Vec<f64>,
    direction: Vec<f64>,
    direction_padded: Vec<f64>,
    product: Vec<f64>,
    /// Smallest number of planes, and of cells, per parallel task.
    min_len: usize,
    element_min_len: usize,
}

impl PressureSolver {
    /// A solver for the grid; call [`PressureSolver::update_porosity`] before the first solve.
    pub fn new(grid: &Grid, choice: SolverChoice, tolerance: f64) -> PressureSolver {
        let cells = grid.cell_count();
        let singular = !grid.faces.contains(&BoundaryKind::Pressure);
        PressureSolver {
            choice,
            tolerance,
            max_iterations: 2000,
            spectral: None,
            exact_spectral: false,
            jacobi: vec![0.0; cells],
            singular,
            whole_cells: cells,
            residual: vec![0.0; cells],
            preconditioned: vec![0.0; cells],
            direction: vec![0.0; cells],
            direction_padded: vec![0.0; grid.len()],
            product: vec![0.0; cells],
            min_len: grid.min_len(1),
            element_min_len: grid.min_len(grid.n[0] * grid.n[1]),
        }
    }

    /// Rebuild the preconditioners after the porosity changed. `eps` is at cell centres (padded,
    /// ghosts filled) and `eps_face` on the faces.
    pub fn update_porosity(
        &mut self,
        grid: &Grid,
        eps: &[f64],
        eps_face: &[Vec<f64>; 3],
        ranks: Ranks,
    ) {
        let [nx, ny, nz] = grid.n;
        // Per layer: the sums of eps at the centres and on the faces above, and the range of
        // eps (uniform when the smallest equals the largest).
        let mut sums = vec![0.0; 2 * nz];
        let mut range = vec![0.0; 2 * nz];
        for k in 1..=nz {
            let (mut sum_centre, mut sum_face) = (0.0, 0.0);
            let (mut least, mut most) = (f64::INFINITY, f64::NEG_INFINITY);
            for j in 1..=ny {
                for i in 1..=nx {
                    let n = grid.idx(i, j, k);
                    sum_centre += eps[n];
                    sum_face += eps_face[2][n];
                    least = least.min(eps[n]);
                    most = most.max(eps[n]);
                }
            }
            sums[k - 1] = sum_centre;
            sums[nz + k - 1] = sum_face;
            range[k - 1] = least;
            range[nz + k - 1] = -most;
        }
        ranks.sum_all(&mut sums);
        ranks.min_all(&mut range);
        let whole = ranks.whole_grid(grid);
        let plane_count = (whole.n[0] * whole.n[1]) as f64;
        let horizontal: Vec<f64> = sums[..nz].iter().map(|sum| sum / plane_count).collect();
        let vertical: Vec<f64> = sums[nz..].iter().map(|sum| sum / plane_count).collect();
        self.exact_spectral = (0..nz).all(|k| range[k] == -range[nz + k]);
        let y_modes = match ranks {
            Ranks::One => 0..ny,
            Ranks::Slabs { slabs, .. } => slabs.own_y_modes(),
        };
        self.spectral = match self.choice {
            SolverChoice::Auto => Some(SpectralSolver::new(whole, &horizontal, &vertical, y_modes)),
            SolverChoice::CgJacobi => None,
        };
        self.whole_cells = whole.cell_count();
        self.jacobi = jacobi_diagonal(grid, eps_face);
    }

    /// Solve `L phi = rhs` (rhs compact, phi padded). `phi` is the initial guess on entry.
    pub fn solve(
        &mut self,
        grid: &Grid,
        eps_face: &[Vec<f64>; 3],
        rhs: &[f64],
        phi: &mut [f64],
        ranks: Ranks,
    ) -> Result<SolveReport, SolveFailure> {
        let plane = grid.n[0] * grid.n[1];
        let min_len = self.min_len;
        if self.exact_spectral
            && let Some(spectral) = &self.spectral
        {
            self.residual.copy_from_slice(rhs);
            spectral.solve(&mut self.residual, ranks);
            scatter_interior(grid, &self.residual, phi);
            return Ok(SolveReport::default());
        }
        // Preconditioned conjugate gradients on A = -L (positive semi-definite) with b = -f:
        // residual r = b - A phi = L phi - f, search direction updates with q = A p = -L p.
        let rhs_norm = dot(plane, min_len, rhs, rhs, ranks).sqrt();
        if rhs_norm == 0.0 {
            phi.iter_mut().for_each(|value| *value = 0.0);
            return Ok(SolveReport::default());
        }
        let rhs_norm = self.start_residual(grid, eps_face, rhs, phi, rhs_norm, ranks);
        self.precondition(ranks);
        self.direction.copy_from_slice(&self.preconditioned);
        let mut rho = dot(plane, min_len, &self.residual, &self.preconditioned, ranks);
        let mut relative_residual =
            dot(plane, min_len, &self.residual, &self.residual, ranks).sqrt() / rhs_norm;
        let mut iterations = 0;
        while relative_residual > self.tolerance {
            if rho == 0.0 {
                break; // the residual vanished exactly
            }
            if iterations == self.max_iterations || !relative_residual.is_finite() {
                return Err(SolveFailure {
                    iterations,
                    relative_residual,
                    tolerance: self.tolerance,
                });
            }
            iterations += 1;
            let Some((rho_next, residual)) =
                self.iterate(grid, eps_face, phi, rho, rhs_norm, ranks)
            else {
                return Err(SolveFailure {
                    iterations,
                    relative_residual,
                    tolerance: self.tolerance,
                });
            };
            rho = rho_next;
            relative_residual = residual;
        }
        Ok(SolveReport {
            iterations,
            relative_residual,
        })
    }

    /// The starting residual r = L phi - f (mean-free for a singular operator) into
    /// `self.residual`; returns the norm of f the convergence is measured against (of its
    /// consistent, mean-free part for a singular operator).
    fn start_residual(
        &mut self,
        grid: &Grid,
        eps_face: &[Vec<f64>; 3],
        rhs: &[f64],
        phi: &mut [f64],
        rhs_norm: f64,
        ranks: Ranks,
    ) -> f64 {
        let plane = grid.n[0] * grid.n[1];
        let (cells, min_len, elements) = (self.whole_cells, self.min_len, self.element_min_len);
        let mut rhs_norm = rhs_norm;
        apply_operator(grid, eps_face, phi, &mut self.product, ranks);
        self.residual
            .par_iter_mut()
            .zip(rhs.par_iter().zip(self.product.par_iter()))
            .with_min_len(elements)
            .for_each(|(r, (f, lphi))| *r = lphi - f);
        if self.singular {
            remove_mean(plane, min_len, &mut self.residual, cells, ranks);
            let mut consistent = rhs.to_vec();
            remove_mean(plane, min_len, &mut consistent, cells, ranks);
            rhs_norm = dot(plane, min_len, &consistent, &consistent, ranks)
                .sqrt()
                .max(f64::MIN_POSITIVE);
        }
        rhs_norm
    }

    /// One conjugate-gradient iteration from the search direction in `self.direction` and
    /// rho = r . M^-1 r: phi and the residual step along it, the preconditioned residual and the
    /// next direction are formed. Returns the next rho and the relative residual, or None where
    /// the step length is not finite (a breakdown).
    fn iterate(
        &mut self,
        grid: &Grid,
        eps_face: &[Vec<f64>; 3],
        phi: &mut [f64],
        rho: f64,
        rhs_norm: f64,
        ranks: Ranks,
    ) -> Option<(f64, f64)> {
        let plane = grid.n[0] * grid.n[1];
        let (cells, min_len, elements) = (self.whole_cells, self.min_len, self.element_min_len);
        scatter_interior(grid, &self.direction, &mut self.direction_padded);
        apply_operator(
            grid,
            eps_face,
            &mut self.direction_padded,
            &mut self.product,
            ranks,
        );
        // product = L p, so (-L p) . p = -product . p.
        let curvature = -dot(plane, min_len, &self.product, &self.direction, ranks);
        let alpha = rho / curvature;
        if !alpha.is_finite() {
            return None;
        }
        let direction = &self.direction;
        let product = &self.product;
        phi_update(grid, phi, direction, alpha);
        self.residual
            .par_iter_mut()
            .zip(product.par_iter())
            .with_min_len(elements)
            .for_each(|(r, lp)| *r += alpha * lp);
        if self.singular {
            remove_mean(plane, min_len, &mut self.residual, cells, ranks);
        }
        let relative_residual =
            dot(plane, min_len, &self.residual, &self.residual, ranks).sqrt() / rhs_norm;
        self.precondition(ranks);
        let rho_next = dot(plane, min_len, &self.residual, &self.preconditioned, ranks);
        let beta = rho_next / rho;
        self.direction
            .par_iter_mut()
            .zip(self.preconditioned.par_iter())
            .with_min_len(elements)
            .for_each(|(p, z)| *p = z + beta * *p);
        Some((rho_next, relative_residual))
    }

    /// preconditioned = M^-1 residual, with M an approximation of -L.
    fn precondition(&mut self, ranks: Ranks) {
        let elements = self.element_min_len;
        match &self.spectral {
            Some(spectral) => {
                self.preconditioned.copy_from_slice(&self.residual);
                spectral.solve(&mut self.preconditioned, ranks);
                self.preconditioned
                    .par_iter_mut()
                    .with_min_len(elements)
                    .for_each(|value| *value = -*value);
            }
            None => {
                self.preconditioned
                    .par_iter_mut()
                    .zip(self.residual.par_iter().zip(self.jacobi.par_iter()))
                    .with_min_len(elements)
                    .for_each(|(z, (r, d))| *z = r / d);
            }
        }
    }
}

/// Copy a compact interior array into the interior of a padded one.
pub fn scatter_interior(grid: &Grid, compact: &[f64], padded: &mut [f64]) {
    for_each_interior_row(grid, compact, padded, |source, target| {
        target.copy_from_slice(source)
    });
}

/// phi += alpha * direction over the interior (phi padded, direction compact).
fn phi_update(grid: &Grid, phi: &mut [f64], direction: &[f64], alpha: f64) {
    for_each_interior_row(grid, direction, phi, |source, target| {
        for (target, source) in target.iter_mut().zip(source) {
            *target += alpha * source;
        }
    });
}

/// Apply `operation(compact row, padded row)` to every interior x-row.
fn for_each_interior_row(
    grid: &Grid,
    compact: &[f64],
    padded: &mut [f64],
    operation: impl Fn(&[f64], &mut [f64]) + Sync,
) {
    let [nx, ny, nz] = grid.n;
    padded
        .par_chunks_mut(grid.plane_len())
        .with_min_len(grid.min_len(1))
        .enumerate()
        .filter(|(k, _)| *k >= 1 && *k <= nz)
        .for_each(|(k, padded_plane)| {
            for j in 1..=ny {
                let start = (k - 1) * nx * ny + (j - 1) * nx;
                let row = grid.idx(1, j, 0);
                operation(
                    &compact[start..start + nx],
                    &mut padded_plane[row..row + nx],
                );
            }
        });
}

/// Diagonal of -L, cell by cell (compact).
fn jacobi_diagonal(grid: &Grid, eps_face: &[Vec<f64>; 3]) -> Vec<f64> {
    let [nx, ny, nz] = grid.n;
    let mut diagonal = Vec::with_capacity(grid.cell_count());
    for k in 1..=nz {
        for j in 1..=ny {
            for i in 1..=nx {
                let n = grid.idx(i, j, k);
                let index = [i, j, k];
                let mut sum = 0.0;
                for d in 0..3 {
                    let weight = 1.0 / (grid.h[d] * grid.h[d]);
                    for high in [false, true] {
                        let face_index = if high { n } else { n - grid.stride[d] };
                        let on_boundary = if high {
                            index[d] == grid.n[d]
                        } else {
                            index[d] == 1
                        };
                        let kind = grid.faces[2 * d + high as usize];
                        let factor = match (on_boundary, kind) {
                            (false, _) | (true, BoundaryKind::Periodic) => 1.0,
                            (true, BoundaryKind::Pressure) => 2.0,
                            (true, _) => 0.0,
                        };
                        sum += factor * eps_face[d][face_index] * weight;
                    }
                }
                diagonal.push(sum);
            }
        }
    }
    diagonal
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fluid::boundary::fill_ghosts;

    fn grid_with(faces: [BoundaryKind; 6], cells: [usize; 3]) -> Grid {
        Grid::new([0.3, 0.2, 0.25], cells, faces)
    }

    const WALL: BoundaryKind = BoundaryKind::NoSlip {
        wall_velocity: [0.0; 3],
    };

    fn porosity(grid: &Grid, variable_xy: bool) -> (Vec<f64>, [Vec<f64>; 3]) {
        let mut eps = vec![1.0; grid.len()];
        for k in 1..=grid.n[2] {
            for j in 1..=grid.n[1] {
                for i in 1..=grid.n[0] {
                    let z = grid.z_centre(k) / grid.size[2];
                    let lateral = if variable_xy {
                        0.1 * ((i * 7 + j * 3) % 5) as f64 / 5.0
                    } else {
                        0.0
                    };
                    eps[grid.idx(i, j, k)] = 0.5 + 0.4 * z + lateral;
                }
            }
        }
        fill_ghosts(grid, &mut eps, FieldKind::Scalar);
        let faces = crate::fluid::face_porosity(grid, &eps);
        (eps, faces)
    }

    fn check_solution(
        faces: [BoundaryKind; 6],
        cells: [usize; 3],
        variable: bool,
        choice: SolverChoice,
    ) {
        let grid = grid_with(faces, cells);
        let (eps, eps_face) = porosity(&grid, variable);
        // A manufactured phi, its L phi as right-hand side, then solve and compare.
        let mut exact = vec![0.0; grid.len()];
        for (n, value) in exact.iter_mut().enumerate() {
            *value = ((n * 37 % 101) as f64 / 101.0 - 0.5).sin();
        }
        let mut rhs = vec![0.0; grid.cell_count()];
        apply_operator(&grid, &eps_face, &mut exact, &mut rhs, Ranks::One);
        let mut solver = PressureSolver::new(&grid, choice, 1e-12);
        solver.update_porosity(&grid, &eps, &eps_face, Ranks::One);
        let mut phi = vec![0.0; grid.len()];
        solver
            .solve(&grid, &eps_face, &rhs, &mut phi, Ranks::One)
            .unwrap();
        let mut check = vec![0.0; grid.cell_count()];
        apply_operator(&grid, &eps_face, &mut phi, &mut check, Ranks::One);
        let scale = rhs.iter().map(|v| v.abs()).fold(0.0, f64::max);
        let worst = check
            .iter()
            .zip(&rhs)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        // Singular problems keep only the mean-free part of the right-hand side.
        let mean = rhs.iter().sum::<f64>() / rhs.len() as f64;
        let bound = if solver.singular {
            mean.abs() + 1e-9 * scale
        } else {
            1e-9 * scale
        };
        assert!(
            worst <= bound,
            "{faces:?} {cells:?}: residual {worst:e} vs {bound:e}"
        );
    }

    #[test]
    fn spectral_solver_is_exact_for_every_layout() {
        let layouts = [
            [
                BoundaryKind::Periodic,
                BoundaryKind::Periodic,
                BoundaryKind::Periodic,
                BoundaryKind::Periodic,
                WALL,
                BoundaryKind::Pressure,
            ],
            [
                BoundaryKind::Periodic,
                BoundaryKind::Periodic,
                BoundaryKind::FreeSlip,
                BoundaryKind::FreeSlip,
                WALL,
                WALL,
            ],
            [
                BoundaryKind::FreeSlip,
                BoundaryKind::FreeSlip,
                BoundaryKind::Periodic,
                BoundaryKind::Periodic,
                WALL,
                BoundaryKind::FreeSlip,
            ],
            [WALL, WALL, WALL, WALL, WALL, BoundaryKind::Pressure],
        ];
        for faces in layouts {
            for cells in [[8, 6, 5], [7, 1, 9], [1, 1, 12], [5, 4, 1]] {
                check_solution(faces, cells, false, SolverChoice::Auto);
            }
        }
    }

    #[test]
    fn preconditioned_and_jacobi_cg_solve_variable_porosity() {
        let faces = [
            BoundaryKind::Periodic,
            BoundaryKind::Periodic,
            BoundaryKind::FreeSlip,
            BoundaryKind::FreeSlip,
            WALL,
            BoundaryKind::Pressure,
        ];
        check_solution(faces, [8, 6, 10], true, SolverChoice::Auto);
        check_solution(faces, [8, 6, 10], true, SolverChoice::CgJacobi);
        let closed = [
            BoundaryKind::Periodic,
            BoundaryKind::Periodic,
            BoundaryKind::Periodic,
            BoundaryKind::Periodic,
            WALL,
            WALL,
        ];
        check_solution(closed, [8, 6, 10], true, SolverChoice::Auto);
        check_solution(closed, [8, 6, 10], true, SolverChoice::CgJacobi);
    }
}
