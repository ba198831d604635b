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
//! Under `time.vertical_diffusion = "implicit"` the tendency leaves out the z-derivative part of
//! the z-fluxes, `eps nu_e d u_q / dz` (twice that for w), which [`diffuse_vertically`] then
//! steps by backward Euler, one tridiagonal system per column: the discrete operator is the
//! same, so the two forms have one steady state.
//!
//! The kernel works on whole x-rows through slices shifted by the stencil offsets, so the inner
//! loops carry no bounds checks and vectorise.

use rayon::prelude::*;

use crate::grid::{BoundaryKind, Grid};

/// `len` values of `field` starting at `start + offset`.
#[inline(always)]
fn shifted(field: &[f64], start: usize, offset: isize, len: usize) -> &[f64] {
    let begin = start.wrapping_add_signed(offset);
    &field[begin..begin + len]
}

/// Tendency `H_q` of velocity component `Q` on its face unknowns. Inputs are padded arrays with
/// ghosts filled: the velocity, the porosity on the faces, and `diffusivity = eps * nu_e` at the
/// cell centres. `vertical_stress` is 1 where the z-derivative part of the z-fluxes' stress is
/// explicit and 0 where [`diffuse_vertically`] takes it. Entries of `out` outside the unknown
/// faces are left untouched.
pub fn tendency<const Q: usize>(
    grid: &Grid,
    velocity: &[Vec<f64>; 3],
    porosity_face: &[Vec<f64>; 3],
    diffusivity: &[f64],
    vertical_stress: f64,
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
                    let stress = if d == 2 { vertical_stress } else { 1.0 };
                    if d == Q {
                        along_component::<Q>(
                            grid,
                            velocity,
                            porosity_face,
                            (diffusivity, stress),
                            start,
                            row,
                        );
                    } else {
                        across_component::<Q>(
                            grid,
                            d,
                            velocity,
                            porosity_face,
                            (diffusivity, stress),
                            start,
                            row,
                        );
                    }
                }
            }
        });
}

/// Fluxes along the component's own axis, through the cell centres on both sides of the face;
/// the viscous ones weighted by `stress` (1, or 0 where they are stepped implicitly).
#[inline(always)]
fn along_component<const Q: usize>(
    grid: &Grid,
    velocity: &[Vec<f64>; 3],
    porosity_face: &[Vec<f64>; 3],
    (diffusivity, stress): (&[f64], f64),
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
        let viscous_plus = 2.0 * stress * d_plus[i] * (qp[i] - q0[i]) * inv_h;
        let viscous_minus = 2.0 * stress * d_minus[i] * (q0[i] - qm[i]) * inv_h;
        row[i] += (viscous_plus - viscous_minus - advective_plus + advective_minus) * inv_h;
    }
}

/// Fluxes along another axis `d`, through the cell edges on both sides of the face; the
/// stress's `d u_Q / d x_d` part weighted by `stress` (1, or 0 where it is stepped implicitly),
/// its cross part `d u_d / d x_Q` always explicit.
#[inline(always)]
fn across_component<const Q: usize>(
    grid: &Grid,
    d: usize,
    velocity: &[Vec<f64>; 3],
    porosity_face: &[Vec<f64>; 3],
    (diffusivity, stress): (&[f64], f64),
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
        let viscous_plus =
            edge_plus * (stress * (qp[i] - q0[i]) * inv_hd + (vq[i] - v0[i]) * inv_hq);
        let viscous_minus =
            edge_minus * (stress * (q0[i] - qm[i]) * inv_hd + (vmq[i] - vm[i]) * inv_hq);
        row[i] += (viscous_plus - viscous_minus - advective_plus + advective_minus) * inv_hd;
    }
}

/// Work arrays of [`diffuse_vertically`]: the Thomas algorithm's modified upper diagonal and
/// right-hand side, padded like the velocity.
#[derive(Clone, Debug, Default)]
pub struct VerticalScratch {
    upper: Vec<f64>,
    right: Vec<f64>,
}

/// Backward-Euler step of the vertical stresses of velocity component `axis` over `dt` (s), in
/// place on `velocity`, which holds the explicit predictor u* (ghosts and wall faces as
/// filled for it) on entry:
///
/// ```text
/// (eps + dt K / rho) u - dt d/dz (eps nu_e d u / dz) = (eps + dt K / rho) u*
/// ```
///
/// with `eps nu_e` on the cell edges as in [`tendency`] (twice it at the centres for w), `drag`
/// the drag's implicit coefficient K (kg m^-3 s^-1) per face and the fluid's density rho
/// (kg/m^3) where grains exchange momentum, and
/// the walls of the z-faces as the ghosts set them: a tangential velocity mirrored about the
/// wall's (no slip) or copied (free slip), the normal one known on the wall face. The bottom
/// and top must be walls (no slip or free slip); the case's checks refuse others.
pub fn diffuse_vertically(
    grid: &Grid,
    (axis, velocity): (usize, &mut [f64]),
    porosity_face: &[f64],
    diffusivity: &[f64],
    drag: Option<(&[f64], f64)>,
    dt: f64,
    scratch: &mut VerticalScratch,
) {
    let len = grid.len();
    scratch.upper.resize(len, 0.0);
    scratch.right.resize(len, 0.0);
    let ranges = grid.unknown_ranges(axis);
    let (k_lo, k_hi) = ranges[2];
    let sz = grid.stride[2];
    let sq = grid.stride[axis];
    let ratio = dt / (grid.h[2] * grid.h[2]);
    // eps nu_e where the flux leaves the face's cell upwards (edge k + 1/2, or centre k + 1 for w).
    let upper_diffusivity = |n: usize| {
        if axis == 2 {
            2.0 * diffusivity[n + sz]
        } else {
            0.25 * (diffusivity[n]
                + diffusivity[n + sq]
                + diffusivity[n + sz]
                + diffusivity[n + sq + sz])
        }
    };
    // The wall's share of a tangential component's flux through the bottom or top: the mirror
    // ghost of no slip doubles the coupling to the first value and adds the wall's velocity.
    let wall = |face: BoundaryKind| match face {
        BoundaryKind::NoSlip { wall_velocity } => (2.0, 2.0 * wall_velocity[axis]),
        BoundaryKind::FreeSlip => (0.0, 0.0),
        other => panic!(
            "time.vertical_diffusion = \"implicit\" needs walls at the bottom and top, not {other:?}"
        ),
    };
    let (bottom, top) = (wall(grid.faces[4]), wall(grid.faces[5]));
    for k in k_lo..=k_hi {
        for j in ranges[1].0..=ranges[1].1 {
            for i in ranges[0].0..=ranges[0].1 {
                let n = grid.idx(i, j, k);
                let inertia = porosity_face[n]
                    + drag.map_or(0.0, |(coefficient, density)| dt * coefficient[n] / density);
                let below = ratio * upper_diffusivity(n - sz);
                let above = ratio * upper_diffusivity(n);
                let mut diagonal = inertia;
                let mut right = inertia * velocity[n];
                let mut lower = 0.0;
                if k > k_lo {
                    diagonal += below;
                    lower = -below;
                } else if axis == 2 {
                    diagonal += below;
                    right += below * velocity[n - sz];
                } else {
                    diagonal += bottom.0 * below;
                    right += bottom.1 * below;
                }
                let mut upper = 0.0;
                if k < k_hi {
                    diagonal += above;
                    upper = -above;
                } else if axis == 2 {
                    diagonal += above;
                    right += above * velocity[n + sz];
                } else {
                    diagonal += top.0 * above;
                    right += top.1 * above;
                }
                let (previous_upper, previous_right) = if k > k_lo {
                    (scratch.upper[n - sz], scratch.right[n - sz])
                } else {
                    (0.0, 0.0)
                };
                let pivot = diagonal - lower * previous_upper;
                scratch.upper[n] = upper / pivot;
                scratch.right[n] = (right - lower * previous_right) / pivot;
            }
        }
    }
    for k in (k_lo..=k_hi).rev() {
        for j in ranges[1].0..=ranges[1].1 {
            for i in ranges[0].0..=ranges[0].1 {
                let n = grid.idx(i, j, k);
                let next = if k < k_hi { velocity[n + sz] } else { 0.0 };
                velocity[n] = scratch.right[n] - scratch.upper[n] * next;
            }
        }
    }
}
