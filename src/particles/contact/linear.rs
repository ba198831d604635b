//! The linear spring-dashpot contact law with a Coulomb slider.

use serde::{Deserialize, Serialize};

use super::{
    ContactForce, ContactGeometry, ContactLaw, ContactParameters, RegisteredContactLaw,
    contact_force, damping_ratio, dot,
};

/// Linear spring-dashpot with a Coulomb slider (Hoomans 1999, Van der Hoef 2006):
/// `F_n = -k_n delta_n n - eta_n v_n`, `F_t = -k_t delta_t - eta_t v_t` capped at `mu |F_n|`,
/// `eta_n = 2 sqrt(m_eff k_n) beta(e) s` (s the contact's dashpot factor, 1 when dry), `eta_t = 2 sqrt(2/7 m_eff k_t) beta(e_t)`,
/// contact time `t_c = pi / sqrt(k_n/m_eff - (eta_n / 2 m_eff)^2)`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct LinearSpringDashpot {
    normal_stiffness: f64,
    tangential_stiffness: f64,
    friction: f64,
    /// 2 beta(e) sqrt(k_n) and 2 beta(e_t) sqrt(2/7 k_t): the dashpots per sqrt(m_eff).
    normal_damping: f64,
    tangential_damping: f64,
}

impl LinearSpringDashpot {
    /// A law with normal stiffness k_n (N/m), tangential stiffness k_t (N/m; 2/7 k_n gives equal
    /// normal and tangential periods), restitution e and tangential restitution e_t in (0, 1],
    /// and friction coefficient mu.
    pub fn new(
        normal_stiffness: f64,
        tangential_stiffness: f64,
        restitution: f64,
        tangential_restitution: f64,
        friction: f64,
    ) -> LinearSpringDashpot {
        LinearSpringDashpot {
            normal_stiffness,
            tangential_stiffness,
            friction,
            normal_damping: 2.0 * damping_ratio(restitution) * normal_stiffness.sqrt(),
            tangential_damping: 2.0
                * (2.0 / 7.0 * tangential_stiffness).sqrt()
                * damping_ratio(tangential_restitution),
        }
    }
}

impl RegisteredContactLaw for LinearSpringDashpot {
    const NAME: &'static str = "linear";
    const KEYS: &'static [&'static str] = &[
        "contact.normal_stiffness",
        "contact.target_overlap",
        "contact.tangential_stiffness",
    ];
    const REQUIRED: &'static [&'static str] = &[];

    /// k_t defaults to 2/7 k_n (equal normal and tangential periods).
    fn from_parameters(parameters: &ContactParameters) -> LinearSpringDashpot {
        let normal_stiffness = parameters.normal_stiffness;
        LinearSpringDashpot::new(
            normal_stiffness,
            parameters
                .tangential_stiffness
                .unwrap_or(2.0 / 7.0 * normal_stiffness),
            parameters.restitution,
            parameters.tangential_restitution,
            parameters.friction,
        )
    }
}

impl ContactLaw for LinearSpringDashpot {
    #[inline(always)]
    fn force(&self, contact: &ContactGeometry, history: &mut [f64; 3], dt: f64) -> ContactForce {
        let n = contact.normal;
        let v = contact.relative_velocity;
        let root_mass = contact.effective_mass.sqrt();
        let normal_damping = self.normal_damping * root_mass * contact.damping_scale;
        let tangential_damping = self.tangential_damping * root_mass;
        let normal_speed = dot(v, n);
        // Signed magnitude along -n (positive = repulsive).
        let normal_force = self.normal_stiffness * contact.overlap + normal_damping * normal_speed;
        contact_force(
            contact,
            history,
            dt,
            self.tangential_stiffness,
            tangential_damping,
            normal_speed,
            normal_force,
            self.friction,
        )
    }

    fn contact_time(&self, effective_mass: f64, _effective_radius: f64, _impact_speed: f64) -> f64 {
        let damping = self.normal_damping * effective_mass.sqrt();
        std::f64::consts::PI
            / (self.normal_stiffness / effective_mass - (damping / (2.0 * effective_mass)).powi(2))
                .sqrt()
    }
}
