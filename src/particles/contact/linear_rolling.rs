//! The linear spring-dashpot law with rolling resistance: the constant directional torque
//! model (Zhou et al. 1999; model A of Ai, Chen, Rotter & Ooi 2011, LIGGGHTS `rolling_friction
//! cdt`), for grains whose angularity resists rolling, as sand grains do:
//!
//! ```text
//! M_r = -mu_r R* |F_n| w_r / |w_r|,    w_r = (w_a - w_b) - ((w_a - w_b) . n) n
//! ```
//!
//! with `mu_r` the coefficient of rolling friction (-), `R*` the effective radius (m) and `w_r`
//! the rolling part of the relative spin (rad/s; the twist about n is not resisted). The forces
//! are those of [`LinearSpringDashpot`]. A sphere rolling on a plane under its weight then
//! decelerates at (5/7) mu_r g. Where `w_r` is zero there is no torque; about rest the torque
//! flips with `w_r` from step to step (the model's known chatter, of amplitude
//! mu_r R |F_n| dt / I per step).

use serde::{Deserialize, Serialize};

use super::{
    ContactForce, ContactGeometry, ContactLaw, ContactParameters, LinearSpringDashpot,
    RegisteredContactLaw, dot, scale, sub,
};

/// [`LinearSpringDashpot`] with a rolling-resistance torque.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct LinearRolling {
    /// The forces.
    pub linear: LinearSpringDashpot,
    /// Coefficient of rolling friction mu_r (-), [0, 1].
    pub rolling_friction: f64,
}

impl RegisteredContactLaw for LinearRolling {
    const NAME: &'static str = "linear_rolling";
    const KEYS: &'static [&'static str] = &[
        "contact.normal_stiffness",
        "contact.target_overlap",
        "contact.tangential_stiffness",
        "contact.rolling_friction",
    ];
    const REQUIRED: &'static [&'static str] = &["contact.rolling_friction"];

    fn from_parameters(parameters: &ContactParameters) -> LinearRolling {
        LinearRolling {
            linear: LinearSpringDashpot::from_parameters(parameters),
            rolling_friction: parameters.rolling_friction.unwrap_or(0.0),
        }
    }
}

impl ContactLaw for LinearRolling {
    #[inline(always)]
    fn force(&self, contact: &ContactGeometry, history: &mut [f64; 3], dt: f64) -> ContactForce {
        self.linear.force(contact, history, dt)
    }

    fn contact_time(&self, effective_mass: f64, effective_radius: f64, impact_speed: f64) -> f64 {
        self.linear
            .contact_time(effective_mass, effective_radius, impact_speed)
    }

    fn resists_rolling(&self) -> bool {
        true
    }

    #[inline(always)]
    fn rolling_torque(
        &self,
        normal: [f64; 3],
        normal_force: f64,
        effective_radius: f64,
        relative_spin: [f64; 3],
    ) -> [f64; 3] {
        let rolling = sub(relative_spin, scale(normal, dot(relative_spin, normal)));
        let speed = dot(rolling, rolling).sqrt();
        // No direction to resist where the grains do not roll against each other.
        let per_spin = if speed > 0.0 {
            -self.rolling_friction * effective_radius * normal_force.abs() / speed
        } else {
            0.0
        };
        scale(rolling, per_spin)
    }
}
