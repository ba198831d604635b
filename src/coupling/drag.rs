//! Drag laws (docs/theory.md §3), behind the [`DragLaw`] trait and chosen by name.
//!
//! Every law returns the drag coefficient `K_a` (kg/s) of one grain, so that the drag on it is
//!
//! ```text
//! F_d,a = K_a (u - v_a),      K_a = V_a beta / (1 - eps)
//! ```
//!
//! with `u` the (interstitial) fluid velocity at the grain, `v_a` its velocity, `eps` the local
//! porosity and `beta` the interphase momentum-exchange coefficient (kg m^-3 s^-1) of the
//! two-fluid literature. Laws written with a drag coefficient use `K_a = (pi/8) mu D (C_d Re)`,
//! i.e. `F = (1/2) rho C_d (pi D^2/4) |u - v| (u - v)` for `Re = rho |u - v| D / mu`.
//! Each law says which Reynolds number it uses. In the dilute limit (eps -> 1, Re -> 0) every
//! law but Di Felice's tends to Stokes drag `3 pi mu D`.

use std::f64::consts::PI;

use serde::{Deserialize, Serialize};

/// What a drag law sees of one grain.
#[derive(Clone, Copy, Debug)]
pub struct DragInput {
    /// Local porosity eps (-), (0, 1].
    pub porosity: f64,
    /// Slip speed |u - v| (m/s).
    pub slip: f64,
    /// Grain diameter D (m).
    pub diameter: f64,
    /// Fluid density rho (kg/m^3).
    pub density: f64,
    /// Fluid dynamic viscosity mu (Pa s).
    pub viscosity: f64,
}

impl DragInput {
    /// Particle Reynolds number with the interstitial slip, `rho |u - v| D / mu`.
    pub fn reynolds(&self) -> f64 {
        self.density * self.slip * self.diameter / self.viscosity
    }

    /// Stokes drag coefficient `3 pi mu D` (kg/s).
    pub fn stokes(&self) -> f64 {
        3.0 * PI * self.viscosity * self.diameter
    }

    /// `(pi/8) mu D`: turns `C_d Re` into `K_a`.
    fn per_cd_re(&self) -> f64 {
        PI / 8.0 * self.viscosity * self.diameter
    }
}

/// A drag law: the coefficient `K_a` (kg/s) of `F_d = K_a (u - v)`.
pub trait DragLaw: Sync + Send {
    fn coefficient(&self, input: &DragInput) -> f64;
}

/// `C_d Re` of a single sphere after Schiller & Naumann (1933): `24 (1 + 0.15 Re^0.687)` below
/// Re = 1000, Newton's `0.44 Re` above.
pub fn schiller_naumann_cd_re(reynolds: f64) -> f64 {
    if reynolds < 1000.0 {
        24.0 * (1.0 + 0.15 * reynolds.powf(0.687))
    } else {
        0.44 * reynolds
    }
}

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

/// A single sphere in an unbounded fluid, Schiller & Naumann (1933), `Re = rho |u - v| D / mu`;
/// the porosity is ignored (for settling tests and dilute suspensions).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SchillerNaumann;

impl DragLaw for SchillerNaumann {
    fn coefficient(&self, input: &DragInput) -> f64 {
        input.per_cd_re() * schiller_naumann_cd_re(input.reynolds())
    }
}

/// The drag laws, read from a case file's `[coupling] drag` by their snake_case names
/// ("koch_hill", "ergun_wen_yu", "di_felice", "beetstra", "schiller_naumann"). A new law is
/// its [`DragLaw`] type, a variant here, its arm in [`DragModel::coefficient`] and its entry
/// in [`DragModel::ALL`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DragModel {
    KochHill,
    ErgunWenYu,
    DiFelice,
    Beetstra,
    SchillerNaumann,
}

impl DragModel {
    /// Every law, for listings and tests.
    pub const ALL: [DragModel; 5] = [
        DragModel::KochHill,
        DragModel::ErgunWenYu,
        DragModel::DiFelice,
        DragModel::Beetstra,
        DragModel::SchillerNaumann,
    ];

    /// `K_a` (kg/s) of this law.
    pub fn coefficient(self, input: &DragInput) -> f64 {
        match self {
            DragModel::KochHill => KochHill.coefficient(input),
            DragModel::ErgunWenYu => ErgunWenYu.coefficient(input),
            DragModel::DiFelice => DiFelice.coefficient(input),
            DragModel::Beetstra => Beetstra.coefficient(input),
            DragModel::SchillerNaumann => SchillerNaumann.coefficient(input),
        }
    }

    /// The factor on this law that makes one grain of `diameter` (m) and `grain_density`
    /// (kg/m^3) settle at the measured `settling_velocity` (m/s) in clear water of `density`
    /// (kg/m^3) and dynamic `viscosity` (Pa s): its buoyant weight over the law's drag at that
    /// velocity, `(rho_s - rho) g pi D^3 / 6 / (K_a w_s)` (a shape factor for non-spherical
    /// grains, as SedFoam's; `coupling.drag_factor`).
    pub fn factor_for_settling_velocity(
        self,
        diameter: f64,
        grain_density: f64,
        settling_velocity: f64,
        density: f64,
        viscosity: f64,
    ) -> f64 {
        let volume = std::f64::consts::PI / 6.0 * diameter.powi(3);
        let weight = (grain_density - density) * crate::forcing::GRAVITY * volume;
        let drag = self.coefficient(&DragInput {
            porosity: 1.0,
            slip: settling_velocity,
            diameter,
            density,
            viscosity,
        }) * settling_velocity;
        weight / drag
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// 0.2 mm quartz in water.
    fn input(porosity: f64, slip: f64) -> DragInput {
        DragInput {
            porosity,
            slip,
            diameter: 2e-4,
            density: 1000.0,
            viscosity: 1e-3,
        }
    }

    fn relative(a: f64, b: f64) -> f64 {
        ((a - b) / b).abs()
    }

    #[test]
    fn every_law_but_di_felice_tends_to_stokes_drag() {
        let dilute = input(1.0 - 1e-12, 1e-12);
        for law in DragModel::ALL {
            let ratio = law.coefficient(&dilute) / dilute.stokes();
            let expected = if law == DragModel::DiFelice {
                23.04 / 24.0
            } else {
                1.0
            };
            assert!(
                relative(ratio, expected) < 1e-4,
                "{law:?}: K/K_Stokes = {ratio}"
            );
        }
    }

    /// Koch–Hill by hand at eps = 0.55 and 0.9, slip 0.01 m/s (Re = 2, Re_p = eps Re):
    /// eps = 0.55: phi = 0.45 (dense branch) F0 = 4.5/0.55^3 = 27.0473, F3 = 0.0673 + 0.0954 +
    /// 0.0232/0.55^5 = 0.62367, K/K_St = 0.3025 (F0 + 0.5 F3 1.1).
    /// eps = 0.9: phi = 0.1, F0 = (1 + 3 sqrt(0.05) + (135/64)(0.1 ln 0.1) + 1.614) /
    /// (1 + 0.0681 - 0.0848 + 0.00816), F3 = 0.0673 + 0.0212 + 0.0232/0.59049.
    #[test]
    fn koch_hill_matches_hand_values() {
        let dense = input(0.55, 0.01);
        let f3 = 0.0673 + 0.212 * 0.45 + 0.0232 / 0.55f64.powi(5);
        let expected = 0.3025 * (4.5 / 0.55f64.powi(3) + 0.5 * f3 * 1.1);
        let ratio = KochHill.coefficient(&dense) / dense.stokes();
        assert!(relative(ratio, expected) < 1e-12, "{ratio} vs {expected}");
        assert!(relative(expected, 8.28558) < 1e-5, "hand value {expected}");
        // The two branches of F0 meet at phi = 0.4 (within 2 %).
        let (below, above) = (KochHill::f0(0.4 - 1e-12), KochHill::f0(0.4 + 1e-12));
        assert!(relative(below, above) < 0.02, "{below} vs {above}");

        let loose = input(0.9, 0.01);
        let f0 = (1.0 + 3.0 * 0.05f64.sqrt() + 135.0 / 64.0 * (0.1 * 0.1f64.ln()) + 1.614)
            / (1.0 + 0.0681 - 0.0848 + 0.00816);
        let f3 = 0.0673 + 0.0212 + 0.0232 / 0.9f64.powi(5);
        let expected = 0.81 * (f0 + 0.5 * f3 * 1.8);
        let ratio = KochHill.coefficient(&loose) / loose.stokes();
        assert!(relative(ratio, expected) < 1e-12, "{ratio} vs {expected}");
        assert!(relative(expected, 2.37997) < 1e-5, "hand value {expected}");
    }

    /// Ergun at eps = 0.4: beta = 150 phi^2 mu/(eps D^2) + 1.75 phi rho s / D.
    #[test]
    fn ergun_matches_its_formula_and_wen_yu_is_continuous_enough() {
        let dense = input(0.4, 0.01);
        let beta = 150.0 * 0.36 * 1e-3 / (0.4 * 4e-8) + 1.75 * 0.6 * 1000.0 * 0.01 / 2e-4;
        assert!(relative(beta, 3.4275e6) < 1e-12);
        let volume = PI / 6.0 * 8e-12;
        assert!(relative(ErgunWenYu.coefficient(&dense), volume * beta / 0.6) < 1e-12);
        // The Gidaspow switch at eps = 0.8 is a known jump of tens of percent, not more.
        let below = ErgunWenYu.coefficient(&input(0.8 - 1e-9, 0.01));
        let above = ErgunWenYu.coefficient(&input(0.8, 0.01));
        assert!(relative(above, below) < 0.5, "{below} vs {above}");
    }

    /// Schiller–Naumann at Re = 2: C_d Re = 24 (1 + 0.15 * 2^0.687).
    #[test]
    fn schiller_naumann_matches_its_formula() {
        let at = input(0.5, 0.01);
        let expected = at.stokes() * (1.0 + 0.15 * 2f64.powf(0.687));
        assert!(relative(SchillerNaumann.coefficient(&at), expected) < 1e-12);
        assert!(relative(schiller_naumann_cd_re(2000.0), 880.0) < 1e-12);
    }

    /// Di Felice at Re_p = 10 (slip 0.05 m/s, eps = 1): C_d = (0.63 + 4.8/sqrt(10))^2 = 4.6134...
    /// so K = (pi/8) rho D^2 C_d s; at eps = 0.5 the factor eps^(2 - chi) with
    /// chi = 3.7 - 0.65 exp(-(1.5 - log10 5)^2 / 2).
    #[test]
    fn di_felice_matches_hand_values() {
        let clear = input(1.0, 0.05);
        let cd = (0.63 + 4.8 / 10f64.sqrt()).powi(2);
        assert!(relative(cd, 4.61345) < 1e-5);
        let expected = PI / 8.0 * 1000.0 * 4e-8 * cd * 0.05;
        assert!(relative(DiFelice.coefficient(&clear), expected) < 1e-12);
        let hindered = input(0.5, 0.05);
        let cd = (0.63 + 4.8 / 5f64.sqrt()).powi(2);
        let chi = 3.7 - 0.65 * (-(1.5 - 5f64.log10()).powi(2) / 2.0).exp();
        let expected = PI / 8.0 * 1000.0 * 4e-8 * cd * 0.05 * 0.5f64.powf(2.0 - chi);
        assert!(relative(DiFelice.coefficient(&hindered), expected) < 1e-12);
    }

    /// Beetstra at eps = 0.6, Re_s = 1.2, term by term.
    #[test]
    fn beetstra_matches_hand_values() {
        let at = input(0.6, 0.01);
        let (eps, phi, re) = (0.6f64, 0.4f64, 1.2f64);
        let f0 = 10.0 * phi / 0.36 + 0.36 * (1.0 + 1.5 * phi.sqrt());
        let f1 = 0.413 * re / (24.0 * 0.36) * (1.0 / eps + 3.0 * phi * eps + 8.4 * re.powf(-0.343))
            / (1.0 + 10f64.powf(1.2) * re.powf(-1.3));
        assert!(relative(f0, 11.8126) < 1e-5, "{f0}");
        let expected = at.stokes() / 24.0 * 24.0 * eps * (f0 + f1);
        assert!(relative(Beetstra.coefficient(&at), expected) < 1e-12);
        // Dense beds: Beetstra and Koch-Hill agree within 25 % (both fit the same lattice-Boltzmann data).
        let ratio = Beetstra.coefficient(&at) / KochHill.coefficient(&at);
        assert!((0.75..1.25).contains(&ratio), "{ratio}");
    }
}
