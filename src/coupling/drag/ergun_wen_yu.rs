//! The drag law of Ergun (1952) and Wen & Yu (1966).

use std::f64::consts::PI;

use super::{DragInput, DragLaw, schiller_naumann_cd_re};

/// Ergun (1952) in the dense range and Wen & Yu (1966) in the dilute range, switched at
/// eps = 0.8 (Gidaspow 1994): with `phi = 1 - eps`,
/// `beta = 150 phi^2 mu / (eps D^2) + 1.75 phi rho |u - v| / D` for eps < 0.8 (Ergun), and
/// `beta = (3/4) C_d phi eps rho |u - v| eps^-2.65 / D` above, `C_d` Schiller–Naumann at
/// `Re = eps rho |u - v| D / mu`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ErgunWenYu;

impl DragLaw for ErgunWenYu {
    fn coefficient(&self, input: &DragInput) -> f64 {
        let eps = input.porosity;
        let phi = 1.0 - eps;
        let volume = PI / 6.0 * input.diameter.powi(3);
        if eps < 0.8 {
            let d = input.diameter;
            let beta = 150.0 * phi * phi * input.viscosity / (eps * d * d)
                + 1.75 * phi * input.density * input.slip / d;
            volume * beta / phi
        } else {
            let reynolds = eps * input.reynolds();
            // (3/4) C_d rho |u - v| eps^-1.65 / D = (3/4) (C_d Re) mu eps^-2.65 / D^2
            0.75 * schiller_naumann_cd_re(reynolds) * input.viscosity * eps.powf(-2.65)
                / input.diameter.powi(2)
                * volume
        }
    }
}
