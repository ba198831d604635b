//! Sub-grid turbulence: eddy viscosity `nu_t` (m^2/s) at cell centres.
//!
//! - Smagorinsky (1963): `nu_t = (C_s Delta)^2 |S|`, `|S| = sqrt(2 S_ij S_ij)`,
//!   `S_ij = (du_i/dx_j + du_j/dx_i)/2`, `Delta = (dx dy dz)^(1/3)`.
//! - Vreman (2004), Phys. Fluids 16:3670: `nu_t = c sqrt(B / (alpha_ij alpha_ij))` with
//!   `alpha_ij = du_j/dx_i`, `beta_ij = sum_m Delta_m^2 alpha_mi alpha_mj` and
//!   `B = b11 b22 - b12^2 + b11 b33 - b13^2 + b22 b33 - b23^2`; `c ~ 2.5 C_s^2` (0.07 for C_s = 0.17).
//!   It vanishes in pure shear and near walls without damping functions.
//! - Mixing length (Prandtl 1925), a closure for grids too coarse to resolve the eddies (the
//!   sheet-flow columns, a few cells wide): `nu_t = l^2 |S|` with
//!   `l = kappa zeta sqrt(1 - zeta / h)`, where `zeta = int_0^z (1 - c / c_max) dz'` is the height
//!   above the bottom wall counted only through the fluid-filled part of the column (c = 1 - eps,
//!   c_max = 0.6: the length does not grow inside a packed bed, Li & Sawamoto 1995, Coast. Eng.
//!   Japan 38:157; Dong & Zhang 1999, Coast. Eng. 36:87) and `h` is `zeta` at the top. In a clear
//!   open channel (no-slip bottom, free-slip top) driven by a body force the stress is
//!   `rho u*^2 (1 - z/h)` and this length gives the log law `du/dz = u* / (kappa z)` over the whole
//!   depth (Nezu & Rodi 1986's parabolic `nu_t = kappa u* z (1 - z/h)`); in the 1DV sheet-flow
//!   models of docs/theory.md 5 it is `nu_e = (kappa z)^2 |du/dz|`. It needs a wall at the bottom and an
//!   open (free-slip or pressure) top; each column (i, j) has its own `zeta`.
//!
//! Gradients at the centre: normal derivatives from the two faces of the cell, cross derivatives
//! by central differences of the cell-centred velocities.

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::k_epsilon::GrainProperties;
use crate::grid::Grid;

/// The sub-grid model, as `fluid.turbulence` names it; its constants are
/// [`TurbulenceConstants`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Turbulence {
    /// No eddy viscosity.
    None,
    /// Smagorinsky, constant `C_s`.
    Smagorinsky,
    /// Vreman, constant `c`.
    Vreman,
    /// Mixing length, von Karman constant `kappa`.
    MixingLength,
    /// Two-phase k–ε of the horizontally averaged column (`fluid::k_epsilon`).
    KEpsilon,
}

/// The constants of the sub-grid models (each used by its own model only).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TurbulenceConstants {
    /// Smagorinsky constant C_s (-); 0.17 (Lilly 1967).
    pub smagorinsky: f64,
    /// Vreman constant c (-), about 2.5 C_s^2; 0.07 (Vreman 2004).
    pub vreman: f64,
    /// Von Karman constant kappa (-) of the mixing length; 0.41.
    pub von_karman: f64,
    /// Damping of the mixing length by the stratification of suspended grains
    /// (`fluid.stratification_damping`); `None`: off (the default).
    pub stratification: Option<Stratification>,
    /// The coupled grains' density ratio and gravity, for the k–ε closure's drag damping and
    /// buoyancy; `None` without coupled grains.
    pub grains: Option<GrainProperties>,
    /// Hold the k–ε closure's length scale to kappa times the height above the bed
    /// (`fluid.bed_length_limit`, `KEpsilonColumn::limit_length`); false: off (the default).
    pub bed_length_limit: bool,
}

impl TurbulenceConstants {
    /// The standard values, the defaults of the case keys.
    pub const STANDARD: TurbulenceConstants = TurbulenceConstants {
        smagorinsky: 0.17,
        vreman: 0.07,
        von_karman: 0.41,
        stratification: None,
        grains: None,
        bed_length_limit: false,
    };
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

/// Velocity gradient `g[i][j] = du_j/dx_i` at the centre of padded cell `n`.
fn gradient_at(grid: &Grid, velocity: &[Vec<f64>; 3], n: usize) -> [[f64; 3]; 3] {
    let s = grid.stride;
    let h = grid.h;
    let centred = |component: usize, m: usize| {
        0.5 * (velocity[component][m] + velocity[component][m - s[component]])
    };
    let mut g = [[0.0; 3]; 3];
    for (axis, row) in g.iter_mut().enumerate() {
        for (component, entry) in row.iter_mut().enumerate() {
            *entry = if axis == component {
                (velocity[component][n] - velocity[component][n - s[axis]]) / h[axis]
            } else {
                (centred(component, n + s[axis]) - centred(component, n - s[axis]))
                    / (2.0 * h[axis])
            };
        }
    }
    g
}

/// Strain-rate magnitude `|S| = sqrt(2 S_ij S_ij)` (1/s) of a velocity gradient `g[i][j] = du_j/dx_i`.
fn strain_rate(g: &[[f64; 3]; 3]) -> f64 {
    let mut strain_squared = 0.0;
    for (i, row) in g.iter().enumerate() {
        for (j, value) in row.iter().enumerate() {
            let strain = 0.5 * (value + g[j][i]);
            strain_squared += strain * strain;
        }
    }
    (2.0 * strain_squared).sqrt()
}

/// Eddy viscosity from a velocity gradient `g[i][j] = du_j/dx_i` on cells of size `h`; for the
/// mixing length this is `|S|`, to be multiplied by `l^2` (see `apply_mixing_length`).
pub fn eddy_viscosity(
    model: Turbulence,
    constants: &TurbulenceConstants,
    g: &[[f64; 3]; 3],
    h: [f64; 3],
) -> f64 {
    match model {
        Turbulence::None => 0.0,
        Turbulence::Smagorinsky => {
            let delta = (h[0] * h[1] * h[2]).cbrt();
            (constants.smagorinsky * delta).powi(2) * strain_rate(g)
        }
        Turbulence::MixingLength => strain_rate(g),
        // The column closure sets nu_t layer by layer (`FluidModel`), not cell by cell.
        Turbulence::KEpsilon => 0.0,
        Turbulence::Vreman => {
            let mut alpha_squared = 0.0;
            let mut beta = [[0.0; 3]; 3];
            for i in 0..3 {
                for j in 0..3 {
                    alpha_squared += g[i][j] * g[i][j];
                    for (m, row) in g.iter().enumerate() {
                        beta[i][j] += h[m] * h[m] * row[i] * row[j];
                    }
                }
            }
            if alpha_squared == 0.0 {
                return 0.0;
            }
            let b = beta[0][0] * beta[1][1] - beta[0][1].powi(2) + beta[0][0] * beta[2][2]
                - beta[0][2].powi(2)
                + beta[1][1] * beta[2][2]
                - beta[1][2].powi(2);
            constants.vreman * (b.max(0.0) / alpha_squared).sqrt()
        }
    }
}

/// Fill `nu_t` at the interior cell centres from the (ghost-filled) velocity field and the cell
/// porosity (used by the mixing length only).
pub fn update_eddy_viscosity(
    grid: &Grid,
    (model, constants): (Turbulence, &TurbulenceConstants),
    velocity: &[Vec<f64>; 3],
    porosity: &[f64],
    nu_t: &mut [f64],
) {
    let plane = grid.plane_len();
    nu_t.par_chunks_mut(plane)
        .with_min_len(grid.min_len(1))
        .enumerate()
        .filter(|(k, _)| *k >= 1 && *k <= grid.n[2])
        .for_each(|(k, values)| {
            for j in 1..=grid.n[1] {
                for i in 1..=grid.n[0] {
                    let n = grid.idx(i, j, k);
                    let g = gradient_at(grid, velocity, n);
                    values[n - k * plane] = eddy_viscosity(model, constants, &g, grid.h);
                }
            }
        });
    if model == Turbulence::MixingLength {
        apply_mixing_length(grid, constants, porosity, nu_t);
    }
}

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

/// d/dz of a column profile `u` (dU/dz in 1/s for a velocity) on layers `dz` (m) apart:
/// central differences, one-sided at the ends.
pub fn column_gradient(u: &[f64], dz: f64) -> Vec<f64> {
    let layers = u.len();
    (0..layers)
        .map(|k| {
            let (below, above) = (k.saturating_sub(1), (k + 1).min(layers - 1));
            (u[above] - u[below]) / ((above - below).max(1) as f64 * dz)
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
fn apply_mixing_length(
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fluid::boundary::{FieldKind, fill_ghosts};
    use crate::grid::BoundaryKind;

    /// u = shear * z on a periodic-x, periodic-y grid with free-slip walls.
    fn pure_shear(shear: f64) -> (Grid, [Vec<f64>; 3]) {
        let faces = [
            BoundaryKind::Periodic,
            BoundaryKind::Periodic,
            BoundaryKind::Periodic,
            BoundaryKind::Periodic,
            BoundaryKind::FreeSlip,
            BoundaryKind::FreeSlip,
        ];
        let grid = Grid::new([0.01, 0.01, 0.02], [4, 4, 8], faces);
        let mut velocity = [
            vec![0.0; grid.len()],
            vec![0.0; grid.len()],
            vec![0.0; grid.len()],
        ];
        for k in 0..grid.n[2] + 2 {
            for j in 0..grid.n[1] + 2 {
                for i in 0..grid.n[0] + 2 {
                    velocity[0][grid.idx(i, j, k)] = shear * grid.z_centre(k);
                }
            }
        }
        for (component, field) in velocity.iter_mut().enumerate().skip(1) {
            fill_ghosts(&grid, field, FieldKind::Velocity(component));
        }
        (grid, velocity)
    }

    #[test]
    fn vreman_vanishes_and_smagorinsky_is_exact_in_pure_shear() {
        let shear = 3.7;
        let (grid, velocity) = pure_shear(shear);
        let constants = TurbulenceConstants::STANDARD;
        let cs = constants.smagorinsky;
        let mut nu_t = vec![0.0; grid.len()];
        let eps = vec![1.0; grid.len()];
        update_eddy_viscosity(
            &grid,
            (Turbulence::Vreman, &constants),
            &velocity,
            &eps,
            &mut nu_t,
        );
        let interior = grid.idx(2, 2, 4);
        assert_eq!(nu_t[interior], 0.0);
        update_eddy_viscosity(
            &grid,
            (Turbulence::Smagorinsky, &constants),
            &velocity,
            &eps,
            &mut nu_t,
        );
        let delta = (grid.h[0] * grid.h[1] * grid.h[2]).cbrt();
        let expected = (cs * delta).powi(2) * shear;
        assert!((nu_t[interior] - expected).abs() < 1e-12 * expected);
    }

    #[test]
    fn mixing_length_starts_at_the_top_of_a_packed_bed() {
        // Pure shear over a packed bed (c = 0.6) filling the lower half of the 8 cells: no eddy
        // viscosity in the bed, and above it zeta counts from the bed top only.
        let shear = 2.0;
        let (grid, velocity) = pure_shear(shear);
        let mut eps = vec![1.0; grid.len()];
        for (n, value) in eps.iter_mut().enumerate() {
            if grid.z_centre(n / grid.plane_len()) < 0.5 * grid.size[2] {
                *value = 1.0 - PACKED_SOLID_FRACTION;
            }
        }
        let mut nu_t = vec![0.0; grid.len()];
        let constants = TurbulenceConstants::STANDARD;
        let kappa = constants.von_karman;
        let model = (Turbulence::MixingLength, &constants);
        update_eddy_viscosity(&grid, model, &velocity, &eps, &mut nu_t);
        let dz = grid.h[2];
        let depth = 0.5 * grid.size[2];
        for k in 1..=grid.n[2] {
            let value = nu_t[grid.idx(2, 3, k)];
            let zeta = grid.z_centre(k) - depth;
            let expected = if zeta < 0.0 {
                0.0
            } else {
                (kappa * zeta).powi(2) * (1.0 - zeta / depth) * shear
            };
            assert!(
                (value - expected).abs() < 1e-12 * shear * dz * dz,
                "layer {k}: {value} vs {expected}"
            );
        }
    }

    /// Quartz in water, s - 1 = 1.65: at c = 0.1, dc/dz = -100 1/m and dU/dz = 20 1/s,
    /// N^2 = 1.65 * 9.81 * 100 / 1.165 = 1389.4 1/s^2, Ri = 3.4735, factor (1 + 34.735)^-1/2 =
    /// 0.16728.
    #[test]
    fn stratification_damping_follows_munk_and_anderson() {
        let quartz = Stratification {
            density_excess: 1.65,
            gravity: 9.81,
        };
        let richardson = quartz.richardson(0.1, -100.0, 20.0);
        assert!((richardson - 1.65 * 9.81 * 100.0 / 1.165 / 400.0).abs() < 1e-12);
        assert!((richardson - 3.4735).abs() < 1e-4, "{richardson}");
        let factor = quartz.damping(0.1, -100.0, 20.0);
        assert!((factor - (1.0 + 10.0 * richardson).powf(-0.5)).abs() < 1e-15);
        assert!((factor - 0.16728).abs() < 1e-5, "{factor}");
        // Dense over light (c growing upward) and a uniform suspension are not damped.
        assert_eq!(quartz.damping(0.1, 100.0, 20.0), 1.0);
        assert_eq!(quartz.damping(0.1, 0.0, 0.0), 1.0);
        assert_eq!(quartz.richardson(0.1, 0.0, 0.0), 0.0);
        // A stable gradient without shear kills the mixing.
        assert_eq!(quartz.damping(0.1, -100.0, 0.0), 0.0);
    }

    /// Pure shear over a suspension whose solid fraction falls linearly from 0.3 to 0 over
    /// the lower half of the column: with the damping on, each cell's eddy viscosity is the
    /// undamped one times (1 + 10 Ri)^-1/2 of its own c and dc/dz (central differences), and
    /// above the suspension it is unchanged.
    #[test]
    fn a_suspension_damps_the_mixing_length_cell_by_cell() {
        let shear = 2.0;
        let (grid, velocity) = pure_shear(shear);
        let half = 0.5 * grid.size[2];
        let solid = |z: f64| 0.3 * (1.0 - z / half).max(0.0);
        let mut eps = vec![1.0; grid.len()];
        for (n, value) in eps.iter_mut().enumerate() {
            *value = 1.0 - solid(grid.z_centre(n / grid.plane_len()));
        }
        let plain = TurbulenceConstants::STANDARD;
        let stratification = Stratification {
            density_excess: 1.65,
            gravity: 9.81,
        };
        let damped = TurbulenceConstants {
            stratification: Some(stratification),
            ..plain
        };
        let mut nu_plain = vec![0.0; grid.len()];
        let mut nu_damped = vec![0.0; grid.len()];
        update_eddy_viscosity(
            &grid,
            (Turbulence::MixingLength, &plain),
            &velocity,
            &eps,
            &mut nu_plain,
        );
        update_eddy_viscosity(
            &grid,
            (Turbulence::MixingLength, &damped),
            &velocity,
            &eps,
            &mut nu_damped,
        );
        let dz = grid.h[2];
        for k in 1..=grid.n[2] {
            let n = grid.idx(2, 3, k);
            let (below, above) = ((k - 1).max(1), (k + 1).min(grid.n[2]));
            let c = |k: usize| solid(grid.z_centre(k));
            let dc_dz = (c(above) - c(below)) / ((above - below) as f64 * dz);
            let richardson = 1.65 * 9.81 * (-dc_dz) / (1.0 + 1.65 * c(k)) / (shear * shear);
            let expected = if richardson > 0.0 {
                nu_plain[n] / (1.0 + 10.0 * richardson).sqrt()
            } else {
                nu_plain[n]
            };
            assert!(
                (nu_damped[n] - expected).abs() <= 1e-12 * nu_plain[n].abs().max(1e-30),
                "layer {k}: {} vs {expected}",
                nu_damped[n]
            );
            if grid.z_centre(k) > half + dz {
                assert_eq!(nu_damped[n], nu_plain[n], "layer {k} above the suspension");
            } else if k < grid.n[2] / 2 {
                assert!(
                    nu_damped[n] < 0.5 * nu_plain[n],
                    "layer {k} in the suspension"
                );
            }
        }
    }

    #[test]
    fn vreman_is_positive_in_three_dimensional_flow() {
        let g = [[0.1, 0.5, -0.3], [0.2, -0.4, 0.7], [0.6, 0.1, 0.3]];
        let constants = TurbulenceConstants::STANDARD;
        let nu = eddy_viscosity(Turbulence::Vreman, &constants, &g, [1e-3; 3]);
        assert!(nu > 0.0);
        // Vreman's bound: nu_t <= c * Delta^2 * |alpha| (B <= beta-trace^2 / 3 ... loosely).
        let norm: f64 = g.iter().flatten().map(|x| x * x).sum::<f64>().sqrt();
        assert!(nu <= 0.07 * 1e-6 * norm);
    }
}
