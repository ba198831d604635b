//! Shear lift on a sphere: Saffman (1965, 1968) with the finite-Reynolds-number correction of
//! Mei (1992), as in Crowe et al., "Multiphase flows with droplets and particles" (2011, §4.5):
//!
//! ```text
//! F_L = 1.615 D^2 sqrt(rho mu) |w|^(-1/2) f(Re_p, Re_s) [(u - v) x w]
//! f   = (1 - 0.3314 sqrt(beta)) exp(-Re_p / 10) + 0.3314 sqrt(beta)    Re_p <= 40
//! f   = 0.0524 sqrt(beta Re_p)                                         Re_p > 40
//! ```
//!
//! with `w = curl u` the fluid vorticity at the grain, `Re_p = rho |u - v| D / mu`,
//! `Re_s = rho |w| D^2 / mu`, `beta = Re_s / (2 Re_p)`. Saffman's theory holds for
//! `Re_p << sqrt(Re_s) << 1`; Mei's fit extends it to Re_p of about 100.

use crate::particles::contact::{cross, dot, scale};

/// Saffman–Mei lift force (N) on a sphere of diameter `diameter` (m) with slip `slip = u - v`
/// (m/s) in a fluid of density `density` (kg/m^3), viscosity `viscosity` (Pa s) and vorticity
/// `vorticity` (1/s).
pub fn saffman_mei(
    diameter: f64,
    slip: [f64; 3],
    vorticity: [f64; 3],
    density: f64,
    viscosity: f64,
) -> [f64; 3] {
    let vorticity_norm = norm(vorticity);
    let slip_speed = norm(slip);
    if vorticity_norm == 0.0 || slip_speed == 0.0 {
        return [0.0; 3];
    }
    let particle_reynolds = density * slip_speed * diameter / viscosity;
    let shear_reynolds = density * vorticity_norm * diameter * diameter / viscosity;
    let beta = 0.5 * shear_reynolds / particle_reynolds;
    let correction = if particle_reynolds <= 40.0 {
        (1.0 - 0.3314 * beta.sqrt()) * (-particle_reynolds / 10.0).exp() + 0.3314 * beta.sqrt()
    } else {
        0.0524 * (beta * particle_reynolds).sqrt()
    };
    let magnitude = 1.615 * diameter * diameter * (density * viscosity).sqrt()
        / vorticity_norm.sqrt()
        * correction;
    scale(cross(slip, vorticity), magnitude)
}

fn norm(a: [f64; 3]) -> f64 {
    dot(a, a).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Saffman's small-Re limit: F = 1.615 mu D^2 |u - v| sqrt(G / nu) for a shear rate G.
    #[test]
    fn small_reynolds_number_limit_is_saffman() {
        let (d, rho, mu) = (1e-4, 1000.0, 1e-3);
        let shear = 100.0; // du/dz = 100 1/s: w = (0, 100, 0)
        let slip = [1e-5, 0.0, 0.0]; // Re_p = 1e-3
        let force = saffman_mei(d, slip, [0.0, shear, 0.0], rho, mu);
        // (u - v) x w = (1e-5, 0, 0) x (0, 100, 0) = (0, 0, 1e-3): a grain lagging a flow that
        // grows upward (u - v > 0, du/dz > 0) is lifted.
        let saffman = 1.615 * mu * d * d * 1e-5 * (shear / (mu / rho)).sqrt();
        // Mei's correction at Re_p = 1e-3, beta = 0.5 * 1 / 1e-3 = 500 is
        // (1 - 0.3314 sqrt 500) e^-1e-4 + 0.3314 sqrt 500 = 1 + 1e-4 (0.3314 sqrt 500 - 1).
        let beta: f64 = 500.0;
        let correction = (1.0 - 0.3314 * beta.sqrt()) * (-1e-4f64).exp() + 0.3314 * beta.sqrt();
        assert!((correction - 1.0).abs() < 1e-3);
        assert!(force[0] == 0.0 && force[1] == 0.0);
        assert!(
            (force[2] / (saffman * correction) - 1.0).abs() < 1e-12,
            "{force:?}"
        );
    }

    #[test]
    fn no_shear_or_no_slip_gives_no_lift() {
        assert_eq!(
            saffman_mei(2e-4, [0.1, 0.0, 0.0], [0.0; 3], 1000.0, 1e-3),
            [0.0; 3]
        );
        assert_eq!(
            saffman_mei(2e-4, [0.0; 3], [0.0, 5.0, 0.0], 1000.0, 1e-3),
            [0.0; 3]
        );
    }

    /// Above Re_p = 40: f = 0.0524 sqrt(beta Re_p).
    #[test]
    fn high_reynolds_number_branch() {
        let (d, rho, mu) = (1e-3, 1000.0, 1e-3);
        let force = saffman_mei(d, [0.05, 0.0, 0.0], [0.0, 10.0, 0.0], rho, mu);
        let (re_p, re_s) = (50.0, 10.0);
        let beta: f64 = re_s / (2.0 * re_p);
        let expected =
            1.615 * d * d * (rho * mu).sqrt() / 10f64.sqrt() * 0.0524 * (beta * re_p).sqrt() * 0.5;
        assert!(
            (force[2] / expected - 1.0).abs() < 1e-12,
            "{force:?} {expected}"
        );
    }
}
