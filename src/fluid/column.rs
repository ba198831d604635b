//! Plane averages of the column: a padded field averaged over each horizontal layer of the
//! grid, the profile that the column closures, the grains' walk and the diagnostics read.
//! Each layer is summed in its own order, so the profile does not depend on the thread count.

use rayon::prelude::*;

use super::FluidModel;

/// Plane average over the interior of layer k of a padded field (its own staggered positions).
pub fn plane_average(model: &FluidModel, field: &[f64], k: usize) -> f64 {
    let grid = &model.grid;
    let mut sum = 0.0;
    for j in 1..=grid.n[1] {
        for i in 1..=grid.n[0] {
            sum += field[grid.idx(i, j, k)];
        }
    }
    sum / (grid.n[0] * grid.n[1]) as f64
}

/// Plane-averaged profile of a padded field over the interior layers 1..=nz.
pub fn profile(model: &FluidModel, field: &[f64]) -> Vec<f64> {
    (1..model.grid.n[2] + 1)
        .into_par_iter()
        .with_min_len(model.grid.min_len(1))
        .map(|k| plane_average(model, field, k))
        .collect()
}
