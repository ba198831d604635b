//! The direct spectral Poisson solve of `div(eps grad phi) = f` for a porosity that varies with
//! z only (docs/design.md §2): real FFTs along periodic horizontal axes and DCT-II along walled
//! ones diagonalise the horizontal part of the operator ([`super::pressure`]); what is left is
//! one tridiagonal system in z per horizontal wavenumber, pre-factorised (Thomas algorithm). On
//! slabs the transforms along x run on the whole lines, gathered per y mode.

use std::sync::Arc;

use rayon::prelude::*;
use realfft::num_complex::Complex;
use realfft::{ComplexToReal, RealFftPlanner, RealToComplex};
use rustdct::{DctPlanner, TransformType2And3};

use super::pressure::remove_mean;
use super::slab::Ranks;
use crate::grid::{BoundaryKind, Grid};

/// A 1-D real transform that diagonalises the second-difference operator along one horizontal
/// axis: packed real FFT for a periodic axis, DCT-II for an axis closed by walls.
enum LineTransform {
    Identity,
    Periodic {
        forward: Arc<dyn RealToComplex<f64>>,
        inverse: Arc<dyn ComplexToReal<f64>>,
    },
    Cosine(Arc<dyn TransformType2And3<f64>>),
}

struct AxisTransform {
    transform: LineTransform,
    n: usize,
    /// Eigenvalue of -d²/dh² for each (packed) slot (1/m^2).
    eigenvalues: Vec<f64>,
    /// inverse(forward(x)) = scale * x.
    scale: f64,
}

/// Per-thread scratch space of the line transforms.
struct LineScratch {
    line: Vec<f64>,
    spectrum: Vec<Complex<f64>>,
    work: Vec<Complex<f64>>,
    real_work: Vec<f64>,
}

impl AxisTransform {
    fn new(n: usize, h: f64, periodic: bool) -> AxisTransform {
        let inv_h2 = 1.0 / (h * h);
        if n == 1 {
            return AxisTransform {
                transform: LineTransform::Identity,
                n,
                eigenvalues: vec![0.0],
                scale: 1.0,
            };
        }
        if periodic {
            let mut planner = RealFftPlanner::<f64>::new();
            let eigenvalues = (0..n)
                .map(|slot| {
                    let mode = slot.div_ceil(2) as f64;
                    2.0 * inv_h2 * (1.0 - (2.0 * std::f64::consts::PI * mode / n as f64).cos())
                })
                .collect();
            AxisTransform {
                transform: LineTransform::Periodic {
                    forward: planner.plan_fft_forward(n),
                    inverse: planner.plan_fft_inverse(n),
                },
                n,
                eigenvalues,
                scale: n as f64,
            }
        } else {
            let eigenvalues = (0..n)
                .map(|mode| {
                    2.0 * inv_h2 * (1.0 - (std::f64::consts::PI * mode as f64 / n as f64).cos())
                })
                .collect();
            AxisTransform {
                transform: LineTransform::Cosine(DctPlanner::new().plan_dct2(n)),
                n,
                eigenvalues,
                scale: n as f64 / 2.0,
            }
        }
    }

    fn scratch(&self) -> LineScratch {
        let (work, real_work) = match &self.transform {
            LineTransform::Identity => (0, 0),
            LineTransform::Periodic { forward, inverse } => {
                (forward.get_scratch_len().max(inverse.get_scratch_len()), 0)
            }
            LineTransform::Cosine(dct) => (0, dct.get_scratch_len()),
        };
        LineScratch {
            line: vec![0.0; self.n],
            spectrum: vec![Complex::new(0.0, 0.0); self.n / 2 + 1],
            work: vec![Complex::new(0.0, 0.0); work],
            real_work: vec![0.0; real_work],
        }
    }

    /// Transform `scratch.line` in place.
    fn forward(&self, scratch: &mut LineScratch) {
        match &self.transform {
            LineTransform::Identity => {}
            LineTransform::Periodic { forward, .. } => {
                forward
                    .process_with_scratch(
                        &mut scratch.line,
                        &mut scratch.spectrum,
                        &mut scratch.work,
                    )
                    .expect("real FFT buffers are sized by their plan");
                // Packed order: [re 0, re 1, im 1, re 2, im 2, ..., (re n/2 for even n)].
                for (slot, value) in scratch.line.iter_mut().enumerate() {
                    let mode = slot.div_ceil(2);
                    *value = if slot % 2 == 1 || slot == 0 {
                        scratch.spectrum[mode].re
                    } else {
                        scratch.spectrum[mode].im
                    };
                }
            }
            LineTransform::Cosine(dct) => {
                dct.process_dct2_with_scratch(&mut scratch.line, &mut scratch.real_work)
            }
        }
    }

    /// Inverse-transform `scratch.line` in place (times `scale`).
    fn inverse(&self, scratch: &mut LineScratch) {
        match &self.transform {
            LineTransform::Identity => {}
            LineTransform::Periodic { inverse, .. } => {
                let spectrum = &mut scratch.spectrum;
                for value in spectrum.iter_mut() {
                    *value = Complex::new(0.0, 0.0);
                }
                spectrum[0].re = scratch.line[0];
                for slot in 1..self.n {
                    let mode = slot.div_ceil(2);
                    if slot % 2 == 1 {
                        spectrum[mode].re = scratch.line[slot];
                    } else {
                        spectrum[mode].im = scratch.line[slot];
                    }
                }
                inverse
                    .process_with_scratch(spectrum, &mut scratch.line, &mut scratch.work)
                    .expect("inverse real FFT buffers are sized by their plan");
            }
            LineTransform::Cosine(dct) => {
                dct.process_dct3_with_scratch(&mut scratch.line, &mut scratch.real_work)
            }
        }
    }
}

/// Direct solver of `L phi = f` for a porosity that depends on z only.
pub struct SpectralSolver {
    /// Cells of the whole grid.
    n: [usize; 3],
    x: AxisTransform,
    y: AxisTransform,
    /// The y modes whose tridiagonal systems this solver holds: all of them in one process,
    /// this rank's share on slabs (`fluid::slab`).
    y_modes: std::ops::Range<usize>,
    /// Thomas factors per horizontal slot (x mode fastest, then this solver's y modes), plane-major
    /// (`k * slots + slot`).
    upper: Vec<f64>,
    inverse_pivot: Vec<f64>,
    /// Sub-diagonal coefficient of row k (slot independent).
    lower: Vec<f64>,
    /// True when slot 0 is singular (no Dirichlet face): its first unknown is pinned.
    singular: bool,
    /// Smallest number of planes (or columns) per parallel task.
    min_len: usize,
}

impl SpectralSolver {
    /// Build for the plane-averaged porosity of the whole grid `grid`: `horizontal[k]` at the
    /// centres of layer k and `vertical[k]` on the face above layer k (k = 0..nz-1, compact),
    /// holding the tridiagonal systems of the y modes `y_modes`.
    pub fn new(
        grid: &Grid,
        horizontal: &[f64],
        vertical: &[f64],
        y_modes: std::ops::Range<usize>,
    ) -> SpectralSolver {
        let [nx, ny, nz] = grid.n;
        let x = AxisTransform::new(nx, grid.h[0], grid.is_periodic(0));
        let y = AxisTransform::new(ny, grid.h[1], grid.is_periodic(1));
        let inv_dz2 = 1.0 / (grid.h[2] * grid.h[2]);
        let top = grid.faces[5];
        // A prescribed pressure is only offered on the top face (see `case`).
        let dirichlet_top = top == BoundaryKind::Pressure;
        let singular = !dirichlet_top;
        // Coefficients of (phi_{k-1} - phi_k) and (phi_{k+1} - phi_k).
        let mut lower = vec![0.0; nz];
        let mut above = vec![0.0; nz];
        let mut boundary_diagonal = vec![0.0; nz];
        for k in 0..nz {
            if k > 0 {
                lower[k] = vertical[k - 1] * inv_dz2;
            }
            if k + 1 < nz {
                above[k] = vertical[k] * inv_dz2;
            }
        }
        if dirichlet_top {
            boundary_diagonal[nz - 1] -= 2.0 * vertical[nz - 1] * inv_dz2;
        }
        // Thomas factors, plane-major (k * slots + slot) so that the sweeps run over contiguous
        // planes: pivot_k = diagonal_k - lower_k upper_(k-1), upper_k = above_k / pivot_k.
        let slots = nx * y_modes.len();
        let eigenvalues: Vec<f64> = (0..slots)
            .map(|slot| x.eigenvalues[slot % nx] + y.eigenvalues[y_modes.start + slot / nx])
            .collect();
        let mut upper = vec![0.0; slots * nz];
        let mut inverse_pivot = vec![0.0; slots * nz];
        let holds_mean = y_modes.start == 0;
        for k in 0..nz {
            for slot in 0..slots {
                let previous_upper = if k > 0 {
                    upper[(k - 1) * slots + slot]
                } else {
                    0.0
                };
                let mut diagonal =
                    -lower[k] - above[k] - eigenvalues[slot] * horizontal[k] + boundary_diagonal[k];
                let mut off = above[k];
                if singular && holds_mean && slot == 0 && k == 0 {
                    // Pin the first unknown of the singular mode: phi = 0 there.
                    diagonal = 1.0;
                    off = 0.0;
                }
                let pivot = diagonal - lower[k] * previous_upper;
                inverse_pivot[k * slots + slot] = 1.0 / pivot;
                upper[k * slots + slot] = off / pivot;
            }
        }
        debug_assert!(ny >= y_modes.end);
        SpectralSolver {
            n: grid.n,
            x,
            y,
            y_modes,
            upper,
            inverse_pivot,
            lower,
            singular,
            min_len: grid.min_len(1),
        }
    }

    /// Solve `L phi = f` in place on the compact array (x fastest) of the whole grid, or of
    /// this rank's slab on slabs. For a singular problem the mean of `f` is removed first and
    /// the mean of `phi` is zero on return.
    pub fn solve(&self, data: &mut [f64], ranks: Ranks) {
        let [nx, ny, nz] = self.n;
        let cells = nx * ny * nz;
        let min_len = self.min_len;
        let plane = data.len() / nz;
        if self.singular {
            remove_mean(plane, min_len, data, cells, ranks);
        }
        match ranks {
            Ranks::One => {
                self.transform_rows(data, true);
                self.transform_columns(data, nx, true);
                self.solve_modes(data);
                self.transform_rows(data, false);
                self.transform_columns(data, nx, false);
            }
            Ranks::Slabs { slabs, comm } => {
                self.transform_columns(data, slabs.count(), true);
                let mut modes = slabs.to_modes(data, comm);
                self.transform_rows(&mut modes, true);
                self.solve_modes(&mut modes);
                self.transform_rows(&mut modes, false);
                slabs.from_modes(&modes, data, comm);
                self.transform_columns(data, slabs.count(), false);
            }
        }
        if self.singular {
            remove_mean(plane, min_len, data, cells, ranks);
        }
    }

    /// The tridiagonal solves in z of this solver's slots, on the transformed field (x modes
    /// fastest, then the y modes of `y_modes`, then z).
    fn solve_modes(&self, data: &mut [f64]) {
        let [nx, _, nz] = self.n;
        let plane = nx * self.y_modes.len();
        if plane == 0 {
            return;
        }
        let slot_min_len = self.min_len.saturating_mul(nx);
        if self.singular && self.y_modes.start == 0 {
            data[0] = 0.0;
        }
        // Forward sweep, plane by plane, with the transforms' scale folded in.
        let scale = 1.0 / (self.x.scale * self.y.scale);
        for k in 0..nz {
            let (below, rest) = data.split_at_mut(k * plane);
            let current = &mut rest[..plane];
            let previous = if k > 0 {
                &below[(k - 1) * plane..]
            } else {
                &below[..0]
            };
            let lower = self.lower[k];
            let inverse_pivot = &self.inverse_pivot[k * plane..(k + 1) * plane];
            current
                .par_chunks_mut(nx)
                .zip(inverse_pivot.par_chunks(nx))
                .enumerate()
                .with_min_len(slot_min_len)
                .for_each(|(row, (values, inverse))| {
                    for (i, (value, inverse)) in values.iter_mut().zip(inverse).enumerate() {
                        let previous_value = if k > 0 { previous[row * nx + i] } else { 0.0 };
                        *value = (scale * *value - lower * previous_value) * inverse;
                    }
                });
        }
        // Backward sweep.
        for k in (0..nz.saturating_sub(1)).rev() {
            let (head, tail) = data.split_at_mut((k + 1) * plane);
            let current = &mut head[k * plane..];
            let next = &tail[..plane];
            let upper = &self.upper[k * plane..(k + 1) * plane];
            current
                .par_chunks_mut(nx)
                .zip(upper.par_chunks(nx).zip(next.par_chunks(nx)))
                .with_min_len(slot_min_len)
                .for_each(|(values, (upper, next))| {
                    for ((value, upper), next) in values.iter_mut().zip(upper).zip(next) {
                        *value -= upper * next;
                    }
                });
        }
    }

    /// Transform every whole x-row of `data` (rows of the whole grid's nx).
    fn transform_rows(&self, data: &mut [f64], forward: bool) {
        let nx = self.n[0];
        if nx == 1 || data.is_empty() {
            return;
        }
        let rows_per_plane = data.len() / (nx * self.n[2]);
        data.par_chunks_mut(nx * rows_per_plane)
            .with_min_len(self.min_len)
            .for_each_init(
                || self.x.scratch(),
                |scratch, plane| {
                    for row in plane.chunks_mut(nx) {
                        scratch.line.copy_from_slice(row);
                        if forward {
                            self.x.forward(scratch);
                        } else {
                            self.x.inverse(scratch);
                        }
                        row.copy_from_slice(&scratch.line);
                    }
                },
            );
    }

    /// Transform every y-column of `data`, planes of `width` x ny (x fastest).
    fn transform_columns(&self, data: &mut [f64], width: usize, forward: bool) {
        let ny = self.n[1];
        if ny == 1 {
            return;
        }
        data.par_chunks_mut(width * ny)
            .with_min_len(self.min_len)
            .for_each_init(
                || self.y.scratch(),
                |scratch, plane| {
                    for i in 0..width {
                        for j in 0..ny {
                            scratch.line[j] = plane[i + width * j];
                        }
                        if forward {
                            self.y.forward(scratch);
                        } else {
                            self.y.inverse(scratch);
                        }
                        for j in 0..ny {
                            plane[i + width * j] = scratch.line[j];
                        }
                    }
                },
            );
    }
}
