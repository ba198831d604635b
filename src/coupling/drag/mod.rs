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

mod beetstra;
mod di_felice;
mod ergun_wen_yu;
mod koch_hill;
mod schiller_naumann;

pub use beetstra::Beetstra;
pub use di_felice::DiFelice;
pub use ergun_wen_yu::ErgunWenYu;
pub use koch_hill::KochHill;
pub use schiller_naumann::SchillerNaumann;

/// The registry of drag laws: one line per law, its [`DragLaw`] type, which is also its variant
/// of [`DragModel`] and, in snake_case, its name in `coupling.drag`. It makes the enum,
/// [`DragModel::ALL`] and the dispatch of [`DragModel::coefficient`]. A new law: its file with
/// its type and [`DragLaw`] impl, its `mod` and `pub use` lines above, its line here, and its
/// name in the key table's meaning of `coupling.drag` (a test checks that every registered
/// name is there).
macro_rules! drag_laws {
    ($($law:ident),+ $(,)?) => {
        /// The drag laws by name (`coupling.drag`), one per line of the registry (`drag_laws!`
        /// in this module).
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
        #[serde(rename_all = "snake_case")]
        pub enum DragModel {
            $($law),+
        }

        /// How many laws are registered.
        const DRAG_LAW_COUNT: usize = [$(stringify!($law)),+].len();

        impl DragModel {
            /// Every law, in the registry's order, for listings and tests.
            pub const ALL: [DragModel; DRAG_LAW_COUNT] = [$(DragModel::$law),+];

            /// `K_a` (kg/s) of this law.
            pub fn coefficient(self, input: &DragInput) -> f64 {
                match self {
                    $(DragModel::$law => $law.coefficient(input)),+
                }
            }
        }
    };
}

drag_laws! {
    KochHill,
    ErgunWenYu,
    DiFelice,
    Beetstra,
    SchillerNaumann,
}

impl DragModel {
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
