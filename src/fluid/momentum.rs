//! Momentum tendencies of the volume-averaged equations (physics.md §1), per unit density:
//!
//! ```text
//! H_q = -div(eps u u_q) + div(eps nu_e (grad u_q + d u / d x_q))      (m/s^2 times eps)
//! ```
//!
//! so that `d(eps u_q)/dt = H_q - eps/rho dp/dx_q + eps a_q`. Second-order central finite volumes
//! on the MAC grid: the advective flux through each face of a velocity cell is the interpolated
//! mass flux `eps u` times the interpolated velocity (energy conserving when `div(eps u) = 0`); the
//! viscous flux uses the full stress `nu_e (du_q/dx_d + du_d/dx_q)` with `eps nu_e` averaged to
//! the cell edges from the four neighbouring centres. `nu_e = nu + nu_t` is the kinematic
//! viscosity plus the sub-grid eddy viscosity.

use rayon::prelude::*;

use crate::grid::Grid;

/// Tendency `H_q` of velocity component `Q` on its face unknowns. All inputs are padded arrays
/// with ghosts filled: velocity, mass flux `eps_face * velocity`, and `diffusivity = eps * nu_e`
/// at the cell centres. Entries of `out` outside the unknown faces are left untouched.
pub fn tendency<const Q: usize>(
    grid: &Grid,
    velocity: &[Vec<f64>; 3],
    mass_flux: &[Vec<f64>; 3],
    diffusivity: &[f64],
    out: &mut [f64],
) {
    let stride = grid.stride;
    let inv_h = grid.h.map(|h| 1.0 / h);
    let ranges = grid.unknown_ranges(Q);
    let (k_lo, k_hi) = ranges[2];
    let q = &velocity[Q];
    let mass_q = &mass_flux[Q];
    out.par_chunks_mut(grid.plane_len())
        .with_min_len(grid.min_len(1))
        .enumerate()
        .filter(|(k, _)| *k >= k_lo && *k <= k_hi)
        .for_each(|(k, plane)| {
            for j in ranges[1].0..=ranges[1].1 {
                for i in ranges[0].0..=ranges[0].1 {
                    let n = grid.idx(i, j, k);
                    let mut sum = 0.0;
                    for d in 0..3 {
                        let sd = stride[d];
                        let (advective_plus, advective_minus, viscous_plus, viscous_minus);
                        if d == Q {
                            advective_plus =
                                0.25 * (mass_q[n] + mass_q[n + sd]) * (q[n] + q[n + sd]);
                            advective_minus =
                                0.25 * (mass_q[n - sd] + mass_q[n]) * (q[n - sd] + q[n]);
                            viscous_plus =
                                2.0 * diffusivity[n + sd] * (q[n + sd] - q[n]) * inv_h[d];
                            viscous_minus = 2.0 * diffusivity[n] * (q[n] - q[n - sd]) * inv_h[d];
                        } else {
                            let sq = stride[Q];
                            let mass_d = &mass_flux[d];
                            let velocity_d = &velocity[d];
                            advective_plus =
                                0.25 * (mass_d[n] + mass_d[n + sq]) * (q[n] + q[n + sd]);
                            advective_minus =
                                0.25 * (mass_d[n - sd] + mass_d[n - sd + sq]) * (q[n - sd] + q[n]);
                            let edge_plus = 0.25
                                * (diffusivity[n]
                                    + diffusivity[n + sq]
                                    + diffusivity[n + sd]
                                    + diffusivity[n + sq + sd]);
                            let edge_minus = 0.25
                                * (diffusivity[n - sd]
                                    + diffusivity[n - sd + sq]
                                    + diffusivity[n]
                                    + diffusivity[n + sq]);
                            viscous_plus = edge_plus
                                * ((q[n + sd] - q[n]) * inv_h[d]
                                    + (velocity_d[n + sq] - velocity_d[n]) * inv_h[Q]);
                            viscous_minus = edge_minus
                                * ((q[n] - q[n - sd]) * inv_h[d]
                                    + (velocity_d[n - sd + sq] - velocity_d[n - sd]) * inv_h[Q]);
                        }
                        sum += (viscous_plus - viscous_minus - advective_plus + advective_minus)
                            * inv_h[d];
                    }
                    plane[n - k * grid.plane_len()] = sum;
                }
            }
        });
}
