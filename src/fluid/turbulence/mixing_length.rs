//! Mixing length (Prandtl 1925), a closure for grids too coarse to resolve the eddies (the
//! sheet-flow columns, a few cells wide): `nu_t = l^2 |S|` with
//! `l = kappa zeta sqrt(1 - zeta / h)`, where `zeta = int_0^z (1 - c / c_max) dz'` is the height
//! above the bottom wall counted only through the fluid-filled part of the column (c = 1 - eps,
//! c_max = 0.6: the length does not grow inside a packed bed, Li & Sawamoto 1995, Coast. Eng.
//! Japan 38:157; Dong & Zhang 1999, Coast. Eng. 36:87) and `h` is `zeta` at the top. In a clear
//! open channel (no-slip bottom, free-slip top) driven by a body force the stress is
//! `rho u*^2 (1 - z/h)` and this length gives the log law `du/dz = u* / (kappa z)` over the whole
//! depth (Nezu & Rodi 1986's parabolic `nu_t = kappa u* z (1 - z/h)`); in the 1DV sheet-flow
//! models of docs/theory.md 5 it is `nu_e = (kappa z)^2 |du/dz|`. It needs a wall at the bottom
//! and an open (free-slip or pressure) top; each column (i, j) has its own `zeta`. With
//! `fluid.stratification_damping` a stable suspension damps it ([`Stratification`]).

use super::{CellClosure, TurbulenceConstants, column_gradient, strain_rate};
use crate::grid::Grid;

/// The mixing-length closure (`fluid.turbulence = "mixing_length"`): the cell pass gives
/// `|S|`, which the column pass turns into `l^2 |S|` (`apply_mixing_length`).
pub struct MixingLength;

impl CellClosure for MixingLength {
    fn cell_viscosity(_: &TurbulenceConstants, g: &[[f64; 3]; 3], _: [f64; 3]) -> f64 {
        strain_rate(g)
    }
}

/// Stable stratification by suspended grains, which damps the mixing (Munk & Anderson 1948,
/// J. Mar. Res. 7:276, the damping function of the 1DV sediment-transport models):
///
/// ```text
/// N^2 = -(s - 1) g (dc/dz) / (1 + (s - 1) c)      buoyancy frequency of the mixture (1/s^2)
/// Ri  = N^2 / (dU/dz)^2                            gradient Richardson number
/// nu_t -> nu_t (1 + 10 Ri)^(-1/2)                  for Ri > 0; unchanged where Ri <= 0
/// ```
///
/// with c = 1 - eps the solid fraction and s the grain-to-fluid density ratio. In a sheet the
/// shear is large and Ri small (0.01-0.03 at an E2 crest, a factor of about 0.9); over
/// suspended grains it reaches 1-3 and the factor 0.2-0.3.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Stratification {
    /// s - 1 (-): grain density over fluid density, minus one.
    pub density_excess: f64,
    /// Gravity g (m/s^2).
    pub gravity: f64,
}

impl Stratification {
    /// Ri at solid fraction `c` (-) with gradient `dc_dz` (1/m) and shear rate `shear` (1/s):
    /// 0 without a gradient, infinite for a stable gradient without shear.
    pub fn richardson(&self, c: f64, dc_dz: f64, shear: f64) -> f64 {
        let excess = self.density_excess;
        let buoyancy = -excess * self.gravity * dc_dz / (1.0 + excess * c);
        if buoyancy == 0.0 {
            0.0
        } else {
            buoyancy / (shear * shear)
        }
    }

    /// The factor (1 + 10 Ri)^(-1/2) on the eddy viscosity, 1 where Ri <= 0.
    pub fn damping(&self, c: f64, dc_dz: f64, shear: f64) -> f64 {
        let richardson = self.richardson(c, dc_dz, shear);
        if richardson > 0.0 {
            (1.0 + 10.0 * richardson).powf(-0.5)
        } else {
            1.0
        }
    }

    /// The factors of a column of cells `dz` (m) high with porosities `porosity` and shear
    /// rates `shear` (1/s), bottom first: dc/dz by central differences, one-sided at the ends.
    pub fn column_damping(&self, porosity: &[f64], shear: &[f64], dz: f64) -> Vec<f64> {
        let porosity_gradient = column_gradient(porosity, dz);
        (0..porosity.len())
            .map(|k| self.damping(1.0 - porosity[k], -porosity_gradient[k], shear[k]))
            .collect()
    }
}

/// Solid fraction `c_max` of a packed bed, at which the mixing length stops growing (random
/// loose packing of sand, 0.6; Li & Sawamoto 1995).
pub const PACKED_SOLID_FRACTION: f64 = 0.6;

/// Weight of a cell of porosity `eps` in the mixing-length height `zeta`: `1 - c / c_max`, in [0, 1].
fn fluid_weight(porosity: f64) -> f64 {
    (1.0 - (1.0 - porosity) / PACKED_SOLID_FRACTION).clamp(0.0, 1.0)
}

/// Mixing lengths `l = kappa zeta sqrt(1 - zeta / h)` (m) of a column of cells `dz` (m) high
/// with the porosities `porosity` (bottom first): `zeta` is counted through the fluid part of
/// the column (cells weighted by `1 - c / c_max`), `h` is the column's fluid depth.
pub fn column_mixing_lengths(porosity: &[f64], dz: f64, kappa: f64) -> Vec<f64> {
    let depth: f64 = porosity.iter().map(|&eps| fluid_weight(eps) * dz).sum();
    column_fluid_heights(porosity, dz)
        .into_iter()
        .map(|zeta| {
            if depth > 0.0 {
                kappa * zeta * (1.0 - zeta / depth).max(0.0).sqrt()
            } else {
                0.0
            }
        })
        .collect()
}

/// The height `zeta` (m) of each layer's centre above the bottom of a column of layers `dz`
/// (m) high with the porosities `porosity` (bottom first), counted through the fluid part of
/// the column (each layer weighted by `1 - c / c_max`): zero through a packed bed, the height
/// above its top over it.
pub fn column_fluid_heights(porosity: &[f64], dz: f64) -> Vec<f64> {
    let mut below = 0.0;
    porosity
        .iter()
        .map(|&eps| {
            let weight = fluid_weight(eps);
            let zeta = below + 0.5 * weight * dz;
            below += weight * dz;
            zeta
        })
        .collect()
}

/// Eddy viscosities `l^2 |S|` (m^2/s) of a column of cells `dz` (m) high with porosities
/// `porosity` and shear rates `shear` = |S| (1/s), bottom first, times the stratification
/// damping where `constants` has it on.
pub fn column_eddy_viscosities(
    porosity: &[f64],
    shear: &[f64],
    dz: f64,
    constants: &TurbulenceConstants,
) -> Vec<f64> {
    let lengths = column_mixing_lengths(porosity, dz, constants.von_karman);
    let damping = constants
        .stratification
        .map(|stratification| stratification.column_damping(porosity, shear, dz));
    lengths
        .iter()
        .zip(shear)
        .enumerate()
        .map(|(k, (l, s))| l * l * s * damping.as_ref().map_or(1.0, |factors| factors[k]))
        .collect()
}

/// Turn `|S|` in `nu_t` into the mixing length's eddy viscosity, column by column.
pub(super) fn apply_mixing_length(
    grid: &Grid,
    constants: &TurbulenceConstants,
    porosity: &[f64],
    nu_t: &mut [f64],
) {
    for j in 1..=grid.n[1] {
        for i in 1..=grid.n[0] {
            let column: Vec<usize> = (1..=grid.n[2]).map(|k| grid.idx(i, j, k)).collect();
            let eps: Vec<f64> = column.iter().map(|&n| porosity[n]).collect();
            let shear: Vec<f64> = column.iter().map(|&n| nu_t[n]).collect();
            let values = column_eddy_viscosities(&eps, &shear, grid.h[2], constants);
            for (n, value) in column.into_iter().zip(values) {
                nu_t[n] = value;
            }
        }
    }
}
