//! The drag law of Di Felice (1994).

use std::f64::consts::PI;

use super::{DragInput, DragLaw};

/// Di Felice (1994): `F = (1/2) C_d rho (pi D^2/4) eps^2 |u - v| (u - v) eps^-chi`, with
/// `C_d = (0.63 + 4.8 / sqrt(Re))^2`, `chi = 3.7 - 0.65 exp(-(1.5 - log10 Re)^2 / 2)` and
/// `Re = eps rho |u - v| D / mu`. Its low-Re limit is `C_d Re = 23.04`, 4 % below Stokes.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DiFelice;

impl DragLaw for DiFelice {
    fn coefficient(&self, input: &DragInput) -> f64 {
        let eps = input.porosity;
        let reynolds = eps * input.reynolds();
        // C_d |u - v| written without dividing by Re: (0.63 sqrt(s) + 4.8 sqrt(mu / (eps rho D)))^2
        let cd_slip = (0.63 * input.slip.sqrt()
            + 4.8 * (input.viscosity / (eps * input.density * input.diameter)).sqrt())
        .powi(2);
        let exponent = if reynolds > 0.0 {
            3.7 - 0.65 * (-(1.5 - reynolds.log10()).powi(2) / 2.0).exp()
        } else {
            3.7
        };
        PI / 8.0 * input.density * input.diameter.powi(2) * cd_slip * eps.powf(2.0 - exponent)
    }
}
