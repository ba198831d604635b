//! The drag law of Koch & Hill (2001), Van der Hoef et al. (2005).

use super::{DragInput, DragLaw};

/// Koch & Hill (2001) with the coefficients of Van der Hoef et al. (2005), as the thesis uses
/// it (docs/theory.md §3): with `phi = 1 - eps` and `Re_p = eps rho |u - v| D / mu`,
/// `beta = 18 mu eps^2 phi / D^2 (F0(phi) + 0.5 F3(phi) Re_p)`,
/// `F0 = (1 + 3 sqrt(phi/2) + (135/64) phi ln phi + 16.14 phi) / (1 + 0.681 phi - 8.48 phi^2 + 8.16 phi^3)`
/// for phi < 0.4, `F0 = 10 phi / eps^3` above, `F3 = 0.0673 + 0.212 phi + 0.0232 / eps^5`.
/// The thesis prints the denominator's 8.48 term as 8.48 (1 - eps^2); the published form is
/// 8.48 phi^2. 16.14 is Van der Hoef's (and CFDEMcoupling's) coefficient; MFiX uses 17.14.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct KochHill;

impl KochHill {
    /// `F0(phi)` (-).
    pub fn f0(solid_fraction: f64) -> f64 {
        let phi = solid_fraction;
        if phi < 0.4 {
            let log_term = if phi > 0.0 { phi * phi.ln() } else { 0.0 };
            (1.0 + 3.0 * (phi / 2.0).sqrt() + 135.0 / 64.0 * log_term + 16.14 * phi)
                / (1.0 + 0.681 * phi - 8.48 * phi * phi + 8.16 * phi.powi(3))
        } else {
            10.0 * phi / (1.0 - phi).powi(3)
        }
    }

    /// `F3(phi)` (-).
    pub fn f3(solid_fraction: f64) -> f64 {
        let eps = 1.0 - solid_fraction;
        0.0673 + 0.212 * solid_fraction + 0.0232 / eps.powi(5)
    }
}

impl DragLaw for KochHill {
    fn coefficient(&self, input: &DragInput) -> f64 {
        let eps = input.porosity;
        let phi = 1.0 - eps;
        let reynolds = eps * input.reynolds();
        // K = V beta / phi = (pi D^3 / 6) 18 mu eps^2 / D^2 (F0 + F3 Re / 2)
        input.stokes() * eps * eps * (Self::f0(phi) + 0.5 * Self::f3(phi) * reynolds)
    }
}
