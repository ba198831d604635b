//! Vreman (2004), Phys. Fluids 16:3670: `nu_t = c sqrt(B / (alpha_ij alpha_ij))` with
//! `alpha_ij = du_j/dx_i`, `beta_ij = sum_m Delta_m^2 alpha_mi alpha_mj` and
//! `B = b11 b22 - b12^2 + b11 b33 - b13^2 + b22 b33 - b23^2`; `c ~ 2.5 C_s^2` (0.07 for
//! C_s = 0.17, `fluid.vreman_constant`). It vanishes in pure shear and near walls without
//! damping functions.

use super::{CellClosure, TurbulenceConstants};

/// The Vreman closure (`fluid.turbulence = "vreman"`).
pub struct Vreman;

impl CellClosure for Vreman {
    fn cell_viscosity(constants: &TurbulenceConstants, g: &[[f64; 3]; 3], h: [f64; 3]) -> f64 {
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
