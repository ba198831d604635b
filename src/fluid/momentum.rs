//! Momentum tendencies of the volume-averaged equations (docs/theory.md §1), per unit density:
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
//!
//! The kernel works on whole x-rows through slices shifted by the stencil offsets, so the inner
//! loops carry no bounds checks and vectorise.

use rayon::prelude::*;

use crate::grid::Grid;

/// `len` values of `field` starting at `start + offset`.
#[inline(always)]
fn shifted(field: &[f64], start: usize, offset: isize, len: usize) -> &[f64] {
    let begin = start.wrapping_add_signed(offset);
    &field[begin..begin + len]
}

/// Tendency `H_q` of velocity component `Q` on its face unknowns. Inputs are padded arrays with
/// ghosts filled: the velocity, the porosity on the faces, and `diffusivity = eps * nu_e` at the
/// cell centres. Entries of `out` outside the unknown faces are left untouched.
pub fn tendency<const Q: usize>(
    grid: &Grid,
    velocity: &[Vec<f64>; 3],
    porosity_face: &[Vec<f64>; 3],
    diffusivity: &[f64],
    out: &mut [f64],
) {
    let ranges = grid.unknown_ranges(Q);
    let (k_lo, k_hi) = ranges[2];
    let (i_lo, i_hi) = ranges[0];
    let len = i_hi + 1 - i_lo;
    let plane = grid.plane_len();
    out.par_chunks_mut(plane)
        .with_min_len(grid.min_len(1))
        .enumerate()
        .filter(|(k, _)| *k >= k_lo && *k <= k_hi)
        .for_each(|(k, out_plane)| {
            for j in ranges[1].0..=ranges[1].1 {
                let start = grid.idx(i_lo, j, k);
                let row = &mut out_plane[start - k * plane..start - k * plane + len];
                row.fill(0.0);
                for d in 0..3 {
                    if d == Q {
                        along_component::<Q>(
                            grid,
                            velocity,
                            porosity_face,
                            diffusivity,
                            start,
                            row,
                        );
                    } else {
                        across_component::<Q>(
                            grid,
                            d,
                            velocity,
                            porosity_face,
                            diffusivity,
                            start,
                            row,
                        );
                    }
                }
            }
        });
}

/// Fluxes along the component's own axis, through the cell centres on both sides of the face.
#[inline(always)]
fn along_component<const Q: usize>(
    grid: &Grid,
    velocity: &[Vec<f64>; 3],
    porosity_face: &[Vec<f64>; 3],
    diffusivity: &[f64],
    start: usize,
    row: &mut [f64],
) {
    let len = row.len();
    let s = grid.stride[Q] as isize;
    let inv_h = 1.0 / grid.h[Q];
    let q = &velocity[Q];
    let eps = &porosity_face[Q];
    let (q0, qp, qm) = (
        shifted(q, start, 0, len),
        shifted(q, start, s, len),
        shifted(q, start, -s, len),
    );
    let (e0, ep, em) = (
        shifted(eps, start, 0, len),
        shifted(eps, start, s, len),
        shifted(eps, start, -s, len),
    );
    let (d_plus, d_minus) = (
        shifted(diffusivity, start, s, len),
        shifted(diffusivity, start, 0, len),
    );
    for i in 0..len {
        let (m0, mp, mm) = (e0[i] * q0[i], ep[i] * qp[i], em[i] * qm[i]);
        let advective_plus = 0.25 * (m0 + mp) * (q0[i] + qp[i]);
        let advective_minus = 0.25 * (mm + m0) * (qm[i] + q0[i]);
        let viscous_plus = 2.0 * d_plus[i] * (qp[i] - q0[i]) * inv_h;
        let viscous_minus = 2.0 * d_minus[i] * (q0[i] - qm[i]) * inv_h;
        row[i] += (viscous_plus - viscous_minus - advective_plus + advective_minus) * inv_h;
    }
}

/// Fluxes along another axis `d`, through the cell edges on both sides of the face.
#[inline(always)]
fn across_component<const Q: usize>(
    grid: &Grid,
    d: usize,
    velocity: &[Vec<f64>; 3],
    porosity_face: &[Vec<f64>; 3],
    diffusivity: &[f64],
    start: usize,
    row: &mut [f64],
) {
    let len = row.len();
    let sd = grid.stride[d] as isize;
    let sq = grid.stride[Q] as isize;
    let inv_hd = 1.0 / grid.h[d];
    let inv_hq = 1.0 / grid.h[Q];
    let q = &velocity[Q];
    let (q0, qp, qm) = (
        shifted(q, start, 0, len),
        shifted(q, start, sd, len),
        shifted(q, start, -sd, len),
    );
    // The d-velocity on the faces of the two cells beside the Q-face, above and below.
    let vd = &velocity[d];
    let ed = &porosity_face[d];
    let (v0, vq, vm, vmq) = (
        shifted(vd, start, 0, len),
        shifted(vd, start, sq, len),
        shifted(vd, start, -sd, len),
        shifted(vd, start, sq - sd, len),
    );
    let (e0, eq, em, emq) = (
        shifted(ed, start, 0, len),
        shifted(ed, start, sq, len),
        shifted(ed, start, -sd, len),
        shifted(ed, start, sq - sd, len),
    );
    let (c0, cq, cd, cqd, cm, cmq) = (
        shifted(diffusivity, start, 0, len),
        shifted(diffusivity, start, sq, len),
        shifted(diffusivity, start, sd, len),
        shifted(diffusivity, start, sq + sd, len),
        shifted(diffusivity, start, -sd, len),
        shifted(diffusivity, start, sq - sd, len),
    );
    for i in 0..len {
        let advective_plus = 0.25 * (e0[i] * v0[i] + eq[i] * vq[i]) * (q0[i] + qp[i]);
        let advective_minus = 0.25 * (em[i] * vm[i] + emq[i] * vmq[i]) * (qm[i] + q0[i]);
        let edge_plus = 0.25 * (c0[i] + cq[i] + cd[i] + cqd[i]);
        let edge_minus = 0.25 * (cm[i] + cmq[i] + c0[i] + cq[i]);
        let viscous_plus = edge_plus * ((qp[i] - q0[i]) * inv_hd + (vq[i] - v0[i]) * inv_hq);
        let viscous_minus = edge_minus * ((q0[i] - qm[i]) * inv_hd + (vmq[i] - vm[i]) * inv_hq);
        row[i] += (viscous_plus - viscous_minus - advective_plus + advective_minus) * inv_hd;
    }
}
