//! Contact laws of the soft-sphere DEM (docs/theory.md §2; thesis 4.2), as small sub-models behind
//! the [`ContactLaw`] trait, one file each, and chosen by name (`linear`, `hertz_mindlin`,
//! `linear_rolling`) through the one line each has in the [`registry`].
//!
//! Conventions: `n` is the unit normal from particle a to particle b (or to the wall),
//! `delta_n > 0` the overlap, `v` the velocity of a's contact point relative to b's,
//! `v = (v_a - v_b) + (R_a w_a + R_b w_b) x n`, split into `v_n = (v . n) n` and `v_t`. The law
//! returns the force on a; b receives its negative. The tangential spring stretch `delta_t` is the
//! contact history: it is rotated into the current tangent plane (keeping its length) and
//! integrated from `v_t`; when the Coulomb limit is reached the force is capped at
//! `mu |F_n|` and the stretch rescaled to match it (Cundall & Strack 1979; LAMMPS `hooke/history`).

use serde::{Deserialize, Serialize};

mod hertz_mindlin;
mod linear;
mod linear_rolling;
pub mod registry;
pub mod wet;

pub use hertz_mindlin::HertzMindlin;
pub use linear::LinearSpringDashpot;
pub use linear_rolling::LinearRolling;
pub use registry::{
    ContactLawVisitor, ContactModel, ContactParameters, LAW_KEYS, RegisteredContactLaw,
};
pub use wet::{WetCollisions, WetRestitution};

/// What a contact carries from one step to the next; all zero while the two do not touch.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ContactHistory {
    /// The tangential spring's stretch delta_t (m), in the current tangent plane.
    pub stretch: [f64; 3],
    /// The factor on the law's normal dashpot, fixed at first touch: 1 for a dry contact,
    /// [`WetRestitution::damping_scale`] for a wet one; 0 before the first touch.
    pub damping_scale: f64,
}

impl ContactHistory {
    /// No contact.
    pub const NONE: ContactHistory = ContactHistory {
        stretch: [0.0; 3],
        damping_scale: 0.0,
    };
    /// The number of values of [`ContactHistory::values`].
    pub const VALUES: usize = 4;

    /// The history as plain values (the stretch, then the dashpot's factor), for messages.
    pub fn values(&self) -> [f64; 4] {
        let [x, y, z] = self.stretch;
        [x, y, z, self.damping_scale]
    }

    /// The history of [`ContactHistory::values`] (the first four of `values`).
    pub fn from_values(values: &[f64]) -> ContactHistory {
        ContactHistory {
            stretch: [values[0], values[1], values[2]],
            damping_scale: values[3],
        }
    }
}

/// The dashpot's factor of `contact` in its step: `stored`, the contact's
/// [`ContactHistory::damping_scale`], once it has touched; at first touch (`stored` zero) the
/// wet law's for its approach speed v . n, or 1 when dry. Both are evaluated and one selected,
/// so that it runs over vector lanes without branches.
#[inline(always)]
pub fn dashpot_factor(stored: f64, wet: Option<&WetRestitution>, contact: &ContactGeometry) -> f64 {
    let fresh = match wet {
        Some(wet) => wet.damping_scale(
            contact.effective_mass,
            contact.effective_radius,
            dot(contact.relative_velocity, contact.normal),
        ),
        None => 1.0,
    };
    if stored > 0.0 { stored } else { fresh }
}

/// What a contact law sees of one contact.
#[derive(Clone, Copy, Debug)]
pub struct ContactGeometry {
    /// Unit normal from a to b.
    pub normal: [f64; 3],
    /// Overlap delta_n (m), positive.
    pub overlap: f64,
    /// Velocity of a's contact point relative to b's (m/s).
    pub relative_velocity: [f64; 3],
    /// Effective mass m_a m_b / (m_a + m_b) (kg); m_a against a wall or a fixed grain.
    pub effective_mass: f64,
    /// Effective radius R_a R_b / (R_a + R_b) (m); R_a against a wall.
    pub effective_radius: f64,
    /// The factor on the law's normal dashpot (-): 1 for a dry contact, the contact's
    /// [`ContactHistory::damping_scale`] for a wet one.
    pub damping_scale: f64,
}

/// Force of one contact on particle a.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ContactForce {
    /// Total contact force on a (N).
    pub total: [f64; 3],
    /// Its tangential part (N), which makes the torque R_a n x F_t.
    pub tangential: [f64; 3],
}

/// A contact law: forces from the geometry, updating the tangential history.
pub trait ContactLaw: Sync + Send {
    /// The force on a; `history` is the tangential stretch delta_t (m), already turned into the
    /// current tangent plane by the caller ([`rotate_into_plane`]; a wall's plane never turns),
    /// integrated and capped in place.
    fn force(&self, contact: &ContactGeometry, history: &mut [f64; 3], dt: f64) -> ContactForce;
    /// Duration of a binary collision (s) for these effective properties, at an impact speed
    /// `impact_speed` (m/s) where the law is nonlinear.
    fn contact_time(&self, effective_mass: f64, effective_radius: f64, impact_speed: f64) -> f64;
    /// Whether the law resists rolling ([`ContactLaw::rolling_torque`] is not zero). The force
    /// loop asks once per batch and skips the rolling terms of laws without it.
    fn resists_rolling(&self) -> bool {
        false
    }
    /// The rolling-resistance torque on a (N m) of a contact with unit normal `normal`,
    /// effective radius `effective_radius` (m), pressed together by `normal_force` (N), while a
    /// turns at `relative_spin` = w_a - w_b (rad/s) against b; b receives its negative.
    fn rolling_torque(
        &self,
        _normal: [f64; 3],
        _normal_force: f64,
        _effective_radius: f64,
        _relative_spin: [f64; 3],
    ) -> [f64; 3] {
        [0.0; 3]
    }
}

#[inline(always)]
pub(crate) fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

#[inline(always)]
pub(crate) fn scale(a: [f64; 3], s: f64) -> [f64; 3] {
    [a[0] * s, a[1] * s, a[2] * s]
}

#[inline(always)]
pub(crate) fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

#[inline(always)]
pub(crate) fn add(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

#[inline(always)]
pub(crate) fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// `|ln e| / sqrt(pi^2 + ln^2 e)`: the damping ratio of a linear spring-dashpot that rebounds
/// with restitution e.
pub fn damping_ratio(restitution: f64) -> f64 {
    if restitution >= 1.0 {
        return 0.0;
    }
    let log = restitution.ln();
    -log / (std::f64::consts::PI.powi(2) + log * log).sqrt()
}

/// Shared by both laws: integrate the (rotated) history, apply the
/// tangential spring-dashpot (`stiffness` k_t, `damping` eta_t) and the Coulomb slider, and add
/// the normal force `normal_force` (signed, positive repulsive) along -n. `normal_speed` is
/// v . n.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn contact_force(
    contact: &ContactGeometry,
    history: &mut [f64; 3],
    dt: f64,
    stiffness: f64,
    damping: f64,
    normal_speed: f64,
    normal_force: f64,
    friction: f64,
) -> ContactForce {
    let n = contact.normal;
    let tangential_velocity = sub(contact.relative_velocity, scale(n, normal_speed));
    *history = add(*history, scale(tangential_velocity, dt));
    let force = sub(
        scale(*history, -stiffness),
        scale(tangential_velocity, damping),
    );
    // Sliding: the force is capped at the slider's limit and the spring carries what the
    // slider allows (minus the dashpot's share). Both branches are evaluated and one is
    // selected, so that the law runs over vector lanes without branches (see `pairs`).
    let limit = friction * normal_force.abs();
    let magnitude_squared = dot(force, force);
    let sliding = magnitude_squared > limit * limit;
    let capped = scale(force, limit / magnitude_squared.sqrt());
    let slipped_history = scale(
        add(capped, scale(tangential_velocity, damping)),
        -1.0 / stiffness,
    );
    *history = select(sliding && stiffness > 0.0, slipped_history, *history);
    let force = select(sliding, capped, force);
    ContactForce {
        total: add(scale(n, -normal_force), force),
        tangential: force,
    }
}

/// The stretch delta_t turned into the plane normal to the unit vector n, keeping its length:
/// the projection p = delta_t - (delta_t . n) n scaled by |delta_t| / |p| = (1 - x)^(-1/2),
/// x = (delta_t . n)^2 / |delta_t|^2. The normal turns little in one step, so x is tiny: below
/// 1e-4 the series 1 + x/2 + 3x^2/8 + 5x^3/16 is exact to round-off (the next term,
/// 35/128 x^4, is below 3e-17) and saves a square root and a division.
pub fn rotate_into_plane(stretch: [f64; 3], n: [f64; 3]) -> [f64; 3] {
    let (by_series, series_holds) = rotate_by_series(stretch, n);
    if series_holds {
        return by_series;
    }
    let projected = sub(stretch, scale(n, dot(stretch, n)));
    let projected_squared = dot(projected, projected);
    if projected_squared > 0.0 {
        scale(
            projected,
            (dot(stretch, stretch) / projected_squared).sqrt(),
        )
    } else {
        [0.0; 3]
    }
}

/// [`rotate_into_plane`] by the series alone, without branches (so that it runs over vector
/// lanes), and whether the series holds there (x <= 1e-4; a stretch with nothing along n is
/// returned as it is).
#[inline(always)]
pub(crate) fn rotate_by_series(stretch: [f64; 3], n: [f64; 3]) -> ([f64; 3], bool) {
    let along = dot(stretch, n);
    let along_squared = along * along;
    let length_squared = dot(stretch, stretch);
    let projected = sub(stretch, scale(n, along));
    let x = along_squared / length_squared;
    let series = scale(projected, 1.0 + x * (0.5 + x * (0.375 + x * 0.3125)));
    let rotated = select(along_squared == 0.0, stretch, series);
    (rotated, along_squared <= 1e-4 * length_squared)
}

/// `a` where `condition` holds, else `b` (both already evaluated: the compiler emits a blend).
#[inline(always)]
pub(crate) fn select(condition: bool, a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    if condition { a } else { b }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn linear() -> LinearSpringDashpot {
        LinearSpringDashpot::new(10.0, 10.0 * 2.0 / 7.0, 0.9, 0.9, 0.4)
    }

    #[test]
    fn damping_matches_the_lammps_peer_parameters() {
        // shared/peers/lammps/params.lmp: beta = 0.033518 for e = 0.9, t_c = 7.4054e-5 s.
        assert!((damping_ratio(0.9) - 0.033518).abs() < 1e-6);
        let mass = 2650.0 * std::f64::consts::PI * 2e-4_f64.powi(3) / 6.0;
        let t_c = linear().contact_time(mass / 2.0, 5e-5, 0.0);
        assert!((t_c - 7.4054e-5).abs() < 1e-8, "t_c = {t_c}");
    }

    #[test]
    fn golden_values_of_one_contact() {
        // Regression values worked out by hand from the formulas above.
        let contact = ContactGeometry {
            normal: [0.0, 0.0, 1.0],
            overlap: 1e-6,
            relative_velocity: [0.01, 0.0, 0.02],
            effective_mass: 5.55e-9,
            effective_radius: 5e-5,
            damping_scale: 1.0,
        };
        let mut history = [0.0; 3];
        let force = linear().force(&contact, &mut history, 1e-6);
        let eta_n = 2.0 * (5.55e-9_f64 * 10.0).sqrt() * damping_ratio(0.9);
        let expected_normal = -(10.0 * 1e-6 + eta_n * 0.02);
        assert!((force.total[2] - expected_normal).abs() < 1e-18);
        let kt: f64 = 20.0 / 7.0;
        let eta_t = 2.0 * (2.0 / 7.0 * 5.55e-9 * kt).sqrt() * damping_ratio(0.9);
        let expected_tangential = -(kt * 1e-8 + eta_t * 0.01);
        assert!((force.tangential[0] - expected_tangential).abs() < 1e-18);
        assert_eq!(history, [1e-8, 0.0, 0.0]);
    }

    #[test]
    fn coulomb_cap_and_rescaled_history() {
        let contact = ContactGeometry {
            normal: [0.0, 0.0, 1.0],
            overlap: 1e-6,
            relative_velocity: [0.0; 3],
            effective_mass: 5.55e-9,
            effective_radius: 5e-5,
            damping_scale: 1.0,
        };
        let mut history = [1e-5, 0.0, 0.0];
        let force = linear().force(&contact, &mut history, 1e-6);
        let limit = 0.4 * 10.0 * 1e-6;
        assert!((force.tangential[0] + limit).abs() < 1e-18);
        assert!((history[0] - limit / (20.0 / 7.0)).abs() < 1e-18);
    }

    /// Both branches of the rotation, by the series (small turns, x <= 1e-4) and by
    /// the exact (1 - x)^(-1/2): the result lies in the tangent plane and keeps the stretch's
    /// length to round-off, and at the threshold the two agree to round-off.
    #[test]
    fn rotation_by_series_and_exactly_agree_and_keep_the_length() {
        // In the plane z = 0, so x = 0.9 sin^2(tilt): the series up to a tilt of 0.0105 rad.
        let stretch = [3e-9, -1e-9, 0.0];
        let length = dot(stretch, stretch).sqrt();
        for tilt in [1e-7_f64, 1e-4, 3e-3, 1.05e-2, 1.06e-2, 0.1, 1.0] {
            let n = [tilt.sin(), 0.0, tilt.cos()];
            let rotated = rotate_into_plane(stretch, n);
            assert!(
                dot(rotated, n).abs() < 1e-15 * length,
                "tilt {tilt}: out of plane"
            );
            let new_length = dot(rotated, rotated).sqrt();
            assert!(
                (new_length - length).abs() < 4e-16 * length,
                "tilt {tilt}: length {new_length:e} vs {length:e}"
            );
            let along = dot(stretch, n);
            let projected = sub(stretch, scale(n, along));
            let exact = scale(projected, length / dot(projected, projected).sqrt());
            for d in 0..3 {
                assert!(
                    (rotated[d] - exact[d]).abs() < 4e-16 * length,
                    "tilt {tilt}"
                );
            }
        }
    }

    #[test]
    fn history_is_rotated_into_the_tangent_plane_keeping_its_length() {
        let tilt = 0.1_f64;
        let contact = ContactGeometry {
            normal: [tilt.sin(), 0.0, tilt.cos()],
            overlap: 1e-6,
            relative_velocity: [0.0; 3],
            effective_mass: 5.55e-9,
            effective_radius: 5e-5,
            damping_scale: 1.0,
        };
        let mut history = rotate_into_plane([1e-9, 0.0, 0.0], contact.normal);
        linear().force(&contact, &mut history, 1e-6);
        assert!(dot(history, contact.normal).abs() < 1e-24);
        assert!((dot(history, history).sqrt() - 1e-9).abs() < 1e-22);
    }
}
