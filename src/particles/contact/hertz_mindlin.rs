//! The Hertz–Mindlin contact law (no micro-slip) with a Coulomb slider.

use serde::{Deserialize, Serialize};

use super::{
    ContactForce, ContactGeometry, ContactLaw, ContactParameters, RegisteredContactLaw,
    contact_force, damping_ratio, dot,
};

/// Hertz–Mindlin without micro-slip (Tsuji et al. 1992; Di Renzo & Di Maio 2004):
/// `F_n = (4/3) E* sqrt(R* delta_n) delta_n + 2 sqrt(5/6) beta(e) sqrt(S_n m*) v_n`,
/// `S_n = 2 E* sqrt(R* delta_n)`, tangential stiffness `S_t = 8 G* sqrt(R* delta_n)` with the
/// same damping form, Coulomb cap `mu |F_n|`. `E* = E / (2 (1 - nu^2))`, `G* = E / (4 (2 - nu) (1 + nu))`
/// for identical materials.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct HertzMindlin {
    /// Young's modulus E (Pa).
    pub young_modulus: f64,
    /// Poisson's ratio nu.
    pub poisson_ratio: f64,
    /// Normal restitution coefficient e in (0, 1].
    pub restitution: f64,
    /// Coulomb friction coefficient mu.
    pub friction: f64,
}

impl HertzMindlin {
    fn effective_young(&self) -> f64 {
        self.young_modulus / (2.0 * (1.0 - self.poisson_ratio.powi(2)))
    }
    fn effective_shear(&self) -> f64 {
        self.young_modulus / (4.0 * (2.0 - self.poisson_ratio) * (1.0 + self.poisson_ratio))
    }
}

impl RegisteredContactLaw for HertzMindlin {
    const NAME: &'static str = "hertz_mindlin";
    const KEYS: &'static [&'static str] = &["contact.young_modulus", "contact.poisson_ratio"];
    const REQUIRED: &'static [&'static str] = &["contact.young_modulus", "contact.poisson_ratio"];

    fn from_parameters(parameters: &ContactParameters) -> HertzMindlin {
        HertzMindlin {
            young_modulus: parameters.young_modulus.unwrap_or(f64::NAN),
            poisson_ratio: parameters.poisson_ratio.unwrap_or(f64::NAN),
            restitution: parameters.restitution,
            friction: parameters.friction,
        }
    }
}

impl ContactLaw for HertzMindlin {
    #[inline(always)]
    fn force(&self, contact: &ContactGeometry, history: &mut [f64; 3], dt: f64) -> ContactForce {
        let n = contact.normal;
        let v = contact.relative_velocity;
        let m = contact.effective_mass;
        let contact_radius = (contact.effective_radius * contact.overlap).sqrt();
        let normal_stiffness = 2.0 * self.effective_young() * contact_radius;
        let tangential_stiffness = 8.0 * self.effective_shear() * contact_radius;
        let beta = damping_ratio(self.restitution);
        let factor = 2.0 * (5.0_f64 / 6.0).sqrt() * beta;
        let normal_damping = factor * (normal_stiffness * m).sqrt() * contact.damping_scale;
        let tangential_damping = factor * (tangential_stiffness * m).sqrt();
        let normal_speed = dot(v, n);
        let normal_force =
            2.0 / 3.0 * normal_stiffness * contact.overlap + normal_damping * normal_speed;
        contact_force(
            contact,
            history,
            dt,
            tangential_stiffness,
            tangential_damping,
            normal_speed,
            normal_force,
            self.friction,
        )
    }

    fn contact_time(&self, effective_mass: f64, effective_radius: f64, impact_speed: f64) -> f64 {
        // Elastic Hertz impact: t_c = 2.868 (m*^2 / (R* E*^2 v))^(1/5).
        2.868
            * (effective_mass.powi(2)
                / (effective_radius * self.effective_young().powi(2) * impact_speed.max(1e-6)))
            .powf(0.2)
    }
}
