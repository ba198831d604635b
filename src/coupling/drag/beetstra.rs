//! The drag law of Beetstra, Van der Hoef & Kuipers (2007).

use super::{DragInput, DragLaw};

/// Beetstra, Van der Hoef & Kuipers (2007), in the form of OpenFOAM's `Beetstra` drag model:
/// with `phi = 1 - eps` and `Re_s = eps rho |u - v| D / mu`,
/// `C_d Re = 24 eps (F0 + F1)`, `F0 = 10 phi / eps^2 + eps^2 (1 + 1.5 sqrt(phi))`,
/// `F1 = 0.413 Re_s / (24 eps^2) (1/eps + 3 phi eps + 8.4 Re_s^-0.343) / (1 + 10^(3 phi) Re_s^-(1 + 4 phi)/2)`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Beetstra;

impl DragLaw for Beetstra {
    fn coefficient(&self, input: &DragInput) -> f64 {
        let eps = input.porosity;
        let phi = 1.0 - eps;
        let reynolds = (eps * input.reynolds()).max(1e-12);
        let f0 = 10.0 * phi / (eps * eps) + eps * eps * (1.0 + 1.5 * phi.sqrt());
        let f1 = 0.413 * reynolds / (24.0 * eps * eps)
            * (1.0 / eps + 3.0 * phi * eps + 8.4 * reynolds.powf(-0.343))
            / (1.0 + 10f64.powf(3.0 * phi) * reynolds.powf(-(1.0 + 4.0 * phi) / 2.0));
        input.per_cd_re() * 24.0 * eps * (f0 + f1)
    }
}
