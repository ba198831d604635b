//! Wet collisions: the restitution of a collision in a liquid falls with its Stokes number.
//!
//! Grains that meet in water lose most of their approach energy to the film they squeeze out
//! (Davis, Serayssol & Hinch 1986). Measured rebounds of spheres on a wall in liquids
//! (Joseph et al. 2001, JFM 433; Gondret, Lance & Petit 2002, Phys. Fluids 14) collapse onto
//! one curve of e / e_dry against the impact Stokes number: no rebound below St ≈ 10, the dry
//! value above St ≈ 500. Legendre, Zenit, Daniel & Guiraud (2006, Chem. Eng. Sci. 61) fitted
//!
//! ```text
//! e = e_dry exp(-35 / St),   St = m* v_n / (6 pi mu R*^2)
//! ```
//!
//! with v_n the normal approach speed at first touch, m* and R* the effective mass and radius
//! of the pair and mu the liquid's dynamic viscosity. At a wall (m* = m, R* = R) this is the
//! St = rho_s v_n D / (9 mu) of the measurements; for two equal grains it is twice that, the
//! binary Stokes number of the lubrication analysis. The law is applied to the normal dashpot
//! of the contact law, fixed for the whole contact at its first touch (a dashpot that followed
//! the decaying approach speed would not rebound at the law's e); the tangential dashpot and
//! the friction stay dry.
//!
//! The floor. The most damped contacts are those that barely approach: the grains resting in a
//! packed bed, St near zero. Velocity Verlet takes the dashpot explicitly, and a grain held by
//! several such contacts in a packing is stable only while each contact's eta dt / m* stays
//! below about 0.3 (measured: B8's bed of 1193 grains settles at t_c/10 with restitutions down
//! to 0.2, creeps at 0.1 and never settles at 0.05; at t_c/20 it settles down to 0.001). The
//! restitution is therefore held above [`smallest_restitution`] of the DEM step: 0.195 at the
//! default t_c/10, the law's own 0.001 ([`SMALLEST_RESTITUTION`]) from t_c/20 down. A rebound
//! at 0.2 keeps 4 % of the approach energy, where the law would keep less than that.

use serde::{Deserialize, Serialize};

use super::damping_ratio;

/// How collisions rebound (`contact.wet_collisions`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum WetCollisions {
    /// "dry": at the contact law's restitution, whatever the impact (0.2.0 and before).
    #[default]
    Dry,
    /// "legendre": at e_dry exp(-35 / St), St fixed at first touch ([`WetRestitution`]).
    Legendre,
}

/// The Stokes number at which the restitution is e_dry / e (Legendre et al. 2006, eq. 8).
pub const LEGENDRE_STOKES: f64 = 35.0;

/// The smallest restitution a wet contact takes at any step (-): "no rebound" to any
/// measurement.
pub const SMALLEST_RESTITUTION: f64 = 1e-3;

/// The largest eta_n dt / m* of one contact that the DEM step integrates stably in a packed
/// bed (-): the largest measured stable, at t_c/10 and at t_c/20 alike; the bed creeps at 0.37
/// and never settles at 0.43 (module doc).
pub const STABLE_DASHPOT_STEP: f64 = 0.29;

/// The smallest restitution the DEM step `step_fraction` (dt / t_c of the dry pair) integrates
/// stably in a packed bed: the damping ratio beta = 0.29 / (2 pi dt / t_c) (eta dt / m* =
/// 2 beta omega dt, omega dt = pi dt / t_c), and e = exp(-pi beta / sqrt(1 - beta^2)); at least
/// [`SMALLEST_RESTITUTION`].
pub fn smallest_restitution(step_fraction: f64) -> f64 {
    let ratio = STABLE_DASHPOT_STEP / (2.0 * std::f64::consts::PI * step_fraction);
    if ratio >= 1.0 {
        return SMALLEST_RESTITUTION;
    }
    let restitution = (-std::f64::consts::PI * ratio / (1.0 - ratio * ratio).sqrt()).exp();
    restitution.max(SMALLEST_RESTITUTION)
}

/// The wet restitution of one contact law: its dry restitution and the liquid's viscosity.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct WetRestitution {
    /// Dynamic viscosity mu of the liquid (Pa s).
    pub viscosity: f64,
    /// ln e_dry of the contact law's normal restitution (< 0).
    dry_log: f64,
    /// The dry law's damping ratio beta(e_dry) (> 0).
    dry_damping_ratio: f64,
    /// ln of the smallest restitution ([`smallest_restitution`] of the DEM step).
    floor_log: f64,
}

impl WetRestitution {
    /// The law for a contact law of dry normal restitution `dry_restitution` in (0, 1) in a
    /// liquid of dynamic viscosity `viscosity` (Pa s), under DEM steps of `step_fraction` of
    /// the dry pair's contact time (which sets the floor, [`smallest_restitution`]).
    pub fn new(dry_restitution: f64, viscosity: f64, step_fraction: f64) -> WetRestitution {
        let floor = smallest_restitution(step_fraction).min(dry_restitution);
        WetRestitution {
            viscosity,
            dry_log: dry_restitution.ln(),
            dry_damping_ratio: damping_ratio(dry_restitution),
            floor_log: floor.ln(),
        }
    }

    /// The smallest restitution this law gives (-).
    pub fn floor(&self) -> f64 {
        self.floor_log.exp()
    }

    /// The Stokes number m* v_n / (6 pi mu R*^2) of an impact at normal speed `normal_speed`
    /// (m/s) of a pair of effective mass `effective_mass` (kg) and radius `effective_radius` (m).
    pub fn stokes_number(
        &self,
        effective_mass: f64,
        effective_radius: f64,
        normal_speed: f64,
    ) -> f64 {
        effective_mass * normal_speed
            / (6.0 * std::f64::consts::PI * self.viscosity * effective_radius * effective_radius)
    }

    /// The restitution e_dry exp(-35 / St) at Stokes number `stokes` (at least
    /// [`WetRestitution::floor`]).
    pub fn restitution(&self, stokes: f64) -> f64 {
        self.log_restitution(stokes).exp()
    }

    /// ln e of [`WetRestitution::restitution`] (no exponential: ln e_dry - 35 / St).
    #[inline(always)]
    fn log_restitution(&self, stokes: f64) -> f64 {
        // A non-positive or tiny St (a pair that touches while it separates) takes the floor.
        let floor = self.floor_log;
        let log = self.dry_log - LEGENDRE_STOKES / stokes;
        if stokes > 0.0 && log > floor {
            log
        } else {
            floor
        }
    }

    /// The factor beta(e) / beta(e_dry) on the dry law's normal dashpot of a contact that first
    /// touches at normal approach speed `normal_speed` (m/s), so that it rebounds at the wet
    /// restitution e (a square root and two divisions: no logarithm or exponential, since
    /// ln e = ln e_dry - 35 / St).
    #[inline(always)]
    pub fn damping_scale(
        &self,
        effective_mass: f64,
        effective_radius: f64,
        normal_speed: f64,
    ) -> f64 {
        let log = self.log_restitution(self.stokes_number(
            effective_mass,
            effective_radius,
            normal_speed,
        ));
        let ratio = -log / (std::f64::consts::PI * std::f64::consts::PI + log * log).sqrt();
        ratio / self.dry_damping_ratio
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Water, under a step fine enough for the law's own floor.
    fn water() -> WetRestitution {
        WetRestitution::new(0.9, 1e-3, 0.01)
    }

    /// The floor of the default step (t_c/10) is 0.195; from t_c/20 down it is the law's own.
    #[test]
    fn the_floor_follows_the_dem_step() {
        assert!((smallest_restitution(0.1) - 0.195).abs() < 5e-4);
        assert_eq!(smallest_restitution(0.05), SMALLEST_RESTITUTION);
        assert!(smallest_restitution(1.0 / 19.0) > SMALLEST_RESTITUTION);
        assert!((water().floor() - SMALLEST_RESTITUTION).abs() < 1e-15);
        let coarse = WetRestitution::new(0.9, 1e-3, 0.1);
        assert!((coarse.restitution(1.0) - smallest_restitution(0.1)).abs() < 1e-12);
        assert!((coarse.restitution(1e4) - water().restitution(1e4)).abs() < 1e-15);
        // Its dashpot is the floor's: eta dt / m* = 2 beta omega dt = 0.29.
        let beta = coarse.damping_scale(1e-8, 1e-4, 0.0) * damping_ratio(0.9);
        let step = 2.0 * beta * std::f64::consts::PI * 0.1;
        assert!((step - STABLE_DASHPOT_STEP).abs() < 1e-9, "{step}");
    }

    /// The law against the measurements' own statements (Joseph et al. 2001, Gondret et al.
    /// 2002): no rebound below St ≈ 10 (e / e_dry < 0.05 at St = 10), the dry value above
    /// St ≈ 500 (within 7 %), and half the dry value at St = 35 / ln 2 = 50.5.
    #[test]
    fn restitution_follows_the_measured_master_curve() {
        let law = water();
        assert!(law.restitution(10.0) / 0.9 < 0.05);
        // Below St = 5.4 the law falls under the floor.
        assert!((law.restitution(5.0) - SMALLEST_RESTITUTION).abs() < 1e-15);
        assert!(law.restitution(500.0) / 0.9 > 0.93);
        assert!(law.restitution(1e5) / 0.9 > 0.9996);
        let half = LEGENDRE_STOKES / std::f64::consts::LN_2;
        assert!((law.restitution(half) / 0.9 - 0.5).abs() < 1e-12);
        // Monotonic between.
        let mut previous = 0.0;
        for k in 0..200 {
            let e = law.restitution(10f64.powf(0.02 * k as f64));
            assert!(e >= previous);
            previous = e;
        }
    }

    /// At a wall the Stokes number is rho_s v D / (9 mu).
    #[test]
    fn the_stokes_number_at_a_wall_is_that_of_the_measurements() {
        let (density, diameter, speed): (f64, f64, f64) = (2650.0, 2.1e-4, 0.3);
        let mass = density * std::f64::consts::PI / 6.0 * diameter.powi(3);
        let stokes = water().stokes_number(mass, 0.5 * diameter, speed);
        let expected = density * speed * diameter / (9.0 * 1e-3);
        assert!((stokes / expected - 1.0).abs() < 1e-12);
    }

    /// The dashpot's factor gives the law's restitution through the linear spring-dashpot's
    /// e = exp(-pi beta / sqrt(1 - beta^2)); a dry collision (St -> infinity) keeps factor 1.
    #[test]
    fn the_damping_scale_gives_the_wet_restitution() {
        let law = water();
        let (mass, radius) = (1e-8, 1e-4);
        for speed in [0.01, 0.1, 0.5, 2.0, 10.0] {
            let beta = law.damping_scale(mass, radius, speed) * damping_ratio(0.9);
            let rebound = (-std::f64::consts::PI * beta / (1.0 - beta * beta).sqrt()).exp();
            let stokes = law.stokes_number(mass, radius, speed);
            let expected = law.restitution(stokes);
            assert!((rebound / expected - 1.0).abs() < 1e-12, "v = {speed}");
        }
        assert!((law.damping_scale(mass, radius, 1e12) - 1.0).abs() < 1e-9);
        let floor = law.damping_scale(mass, radius, 0.0) * damping_ratio(0.9);
        assert!((floor - damping_ratio(SMALLEST_RESTITUTION)).abs() < 1e-12);
        assert!(law.damping_scale(mass, radius, -1.0).is_finite());
    }
}
