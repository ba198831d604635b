//! Smagorinsky (1963): `nu_t = (C_s Delta)^2 |S|` with `Delta = (dx dy dz)^(1/3)` and
//! `C_s` = `fluid.smagorinsky_constant` (0.17, Lilly 1967).

use super::{CellClosure, TurbulenceConstants, strain_rate};

/// The Smagorinsky closure (`fluid.turbulence = "smagorinsky"`).
pub struct Smagorinsky;

impl CellClosure for Smagorinsky {
    fn cell_viscosity(constants: &TurbulenceConstants, g: &[[f64; 3]; 3], h: [f64; 3]) -> f64 {
        let delta = (h[0] * h[1] * h[2]).cbrt();
        (constants.smagorinsky * delta).powi(2) * strain_rate(g)
    }
}
