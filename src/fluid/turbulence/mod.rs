//! Turbulence closures: the eddy viscosity `nu_t` (m^2/s) at cell centres, one file per
//! closure, each registered by one line of `turbulence_closures!` (its variant of
//! [`Turbulence`], which in snake_case is its name in `fluid.turbulence`, and its type):
//!
//! - `none`: no eddy viscosity ([`Laminar`], here);
//! - `smagorinsky`: Smagorinsky (1963), `nu_t = (C_s Delta)^2 |S|` (`smagorinsky`);
//! - `vreman`: Vreman (2004), which vanishes in pure shear and near walls (`vreman`);
//! - `mixing_length`: Prandtl's mixing length through the fluid part of a column, with the
//!   optional damping by a stable suspension (`mixing_length`);
//! - `k_epsilon`: the two-phase k–ε of the horizontally averaged column (`k_epsilon`).
//!
//! Each closure gives the cell pass its value from the velocity gradient ([`CellClosure`]); the
//! column closures then finish column by column (the mixing length here, in
//! [`update_eddy_viscosity`]; k–ε in `FluidModel`, layer by layer).
//!
//! Gradients at the centre: normal derivatives from the two faces of the cell, cross derivatives
//! by central differences of the cell-centred velocities; `|S| = sqrt(2 S_ij S_ij)`,
//! `S_ij = (du_i/dx_j + du_j/dx_i)/2`.

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::grid::Grid;
use k_epsilon::GrainProperties;

pub mod k_epsilon;
mod mixing_length;
mod smagorinsky;
mod vreman;

pub use mixing_length::{
    MixingLength, PACKED_SOLID_FRACTION, Stratification, column_eddy_viscosities,
    column_fluid_heights, column_mixing_lengths,
};
pub use smagorinsky::Smagorinsky;
pub use vreman::Vreman;

/// A closure's part in the cell pass: `nu_t` (m^2/s) at one cell centre from the velocity
/// gradient `g[i][j] = du_j/dx_i` on cells of size `h` (m). A column closure gives what its
/// column pass starts from: `|S|` for the mixing length, 0 for k–ε.
pub trait CellClosure {
    fn cell_viscosity(constants: &TurbulenceConstants, g: &[[f64; 3]; 3], h: [f64; 3]) -> f64;
}

/// No eddy viscosity (`fluid.turbulence = "none"`).
pub struct Laminar;

impl CellClosure for Laminar {
    fn cell_viscosity(_: &TurbulenceConstants, _: &[[f64; 3]; 3], _: [f64; 3]) -> f64 {
        0.0
    }
}

/// The registry of closures: one line per closure, `Variant: Type`, the variant of
/// [`Turbulence`] (in snake_case its name in `fluid.turbulence`) and the type that gives its
/// cell value ([`CellClosure`]). It makes the enum, [`Turbulence::ALL`] and the dispatch of
/// [`Turbulence::cell_viscosity`]. A new closure: its file with its type, its `mod` line
/// above, its line here, and its name in the key table's meaning of `fluid.turbulence` (a test
/// checks that every registered name is there).
macro_rules! turbulence_closures {
    ($($(#[doc = $doc:literal])* $variant:ident: $closure:ty),+ $(,)?) => {
        /// The turbulence closure, as `fluid.turbulence` names it, one per line of the registry
        /// (`turbulence_closures!` in this module); its constants are [`TurbulenceConstants`].
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
        #[serde(rename_all = "snake_case")]
        pub enum Turbulence {
            $($(#[doc = $doc])* $variant),+
        }

        /// How many closures are registered.
        const CLOSURE_COUNT: usize = [$(stringify!($variant)),+].len();

        impl Turbulence {
            /// Every closure, in the registry's order, for listings and tests.
            pub const ALL: [Turbulence; CLOSURE_COUNT] = [$(Turbulence::$variant),+];

            /// This closure's value at one cell centre ([`CellClosure`]).
            pub fn cell_viscosity(
                self,
                constants: &TurbulenceConstants,
                g: &[[f64; 3]; 3],
                h: [f64; 3],
            ) -> f64 {
                match self {
                    $(Turbulence::$variant => {
                        <$closure as CellClosure>::cell_viscosity(constants, g, h)
                    }),+
                }
            }
        }
    };
}

turbulence_closures! {
    /// No eddy viscosity.
    None: Laminar,
    /// Smagorinsky, constant `C_s`.
    Smagorinsky: Smagorinsky,
    /// Vreman, constant `c`.
    Vreman: Vreman,
    /// Mixing length, von Karman constant `kappa`.
    MixingLength: MixingLength,
    /// Two-phase k–ε of the horizontally averaged column (`k_epsilon`).
    KEpsilon: k_epsilon::KEpsilon,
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
    /// The bed's roughness k_s (m) for van Driest's damping of that limit near the bed's top
    /// (`fluid.bed_wall_damping`, `k_epsilon::bed_wall_length`); None: off (the default).
    pub bed_wall_roughness: Option<f64>,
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
        bed_wall_roughness: None,
    };
}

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
pub(super) fn strain_rate(g: &[[f64; 3]; 3]) -> f64 {
    let mut strain_squared = 0.0;
    for (i, row) in g.iter().enumerate() {
        for (j, value) in row.iter().enumerate() {
            let strain = 0.5 * (value + g[j][i]);
            strain_squared += strain * strain;
        }
    }
    (2.0 * strain_squared).sqrt()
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
                    values[n - k * plane] = model.cell_viscosity(constants, &g, grid.h);
                }
            }
        });
    if model == Turbulence::MixingLength {
        mixing_length::apply_mixing_length(grid, constants, porosity, nu_t);
    }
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
        let nu = Turbulence::Vreman.cell_viscosity(&constants, &g, [1e-3; 3]);
        assert!(nu > 0.0);
        // Vreman's bound: nu_t <= c * Delta^2 * |alpha| (B <= beta-trace^2 / 3 ... loosely).
        let norm: f64 = g.iter().flatten().map(|x| x * x).sum::<f64>().sqrt();
        assert!(nu <= 0.07 * 1e-6 * norm);
    }
}
