//! Threshold of motion and settling velocity.

use super::Sediment;

/// Critical Shields number of Soulsby & Whitehouse (1997), "Threshold of sediment motion in
/// coastal environments", Pacific Coasts and Ports '97, p. 149:
/// `theta_cr = 0.30 / (1 + 1.2 D*) + 0.055 (1 - exp(-0.020 D*))`, fitted to data for
/// 0.1 < D* < 10^4 (fine sand to gravel, D* = 5 for 0.2 mm sand).
pub fn critical_shields(sediment: &Sediment) -> f64 {
    let d = sediment.dimensionless_diameter();
    0.30 / (1.0 + 1.2 * d) + 0.055 * (1.0 - (-0.020 * d).exp())
}

/// Settling velocity of natural sand, Soulsby (1997), "Dynamics of marine sands", eq. 102:
/// `w_s = (nu / D) (sqrt(10.36^2 + 1.049 D*^3) - 10.36)` (m/s), for all D* of natural grains.
pub fn settling_velocity_soulsby(sediment: &Sediment) -> f64 {
    let d = sediment.dimensionless_diameter();
    sediment.kinematic_viscosity / sediment.d50
        * ((10.36f64.powi(2) + 1.049 * d.powi(3)).sqrt() - 10.36)
}

/// Settling velocity after Ferguson & Church (2004), J. Sediment. Res. 74(6), 933:
/// `w_s = R g D^2 / (C1 nu + sqrt(0.75 C2 R g D^3))` with R = s - 1, C1 = 18 and C2 = 1.0 for
/// natural sieved grains (C2 = 0.4 for smooth spheres), valid from silt to gravel.
pub fn settling_velocity_ferguson_church(sediment: &Sediment) -> f64 {
    let (c1, c2) = (18.0, 1.0);
    let rg = sediment.reduced_gravity();
    let d = sediment.d50;
    rg * d * d / (c1 * sediment.kinematic_viscosity + (0.75 * c2 * rg * d.powi(3)).sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// 0.2 mm quartz: D* = 2e-4 (1.6533 * 9.81 / 1.0040e-12)^(1/3).
    fn fine_sand() -> Sediment {
        Sediment::quartz_in_water(2e-4)
    }

    #[test]
    fn dimensionless_diameter_and_critical_shields_by_hand() {
        let sand = fine_sand();
        let s: f64 = 2650.0 / 998.0;
        let nu: f64 = 1.0e-3 / 998.0;
        let d_star = 2e-4 * ((s - 1.0) * 9.81 / (nu * nu)).cbrt();
        assert!((sand.dimensionless_diameter() - d_star).abs() < 1e-12);
        assert!((d_star - 5.058).abs() < 1e-3, "{d_star}");
        // 0.30 / (1 + 6.0696) + 0.055 (1 - e^-0.10116) = 0.042436 + 0.005292
        let expected = 0.30 / (1.0 + 1.2 * d_star) + 0.055 * (1.0 - (-0.02 * d_star).exp());
        assert!((critical_shields(&sand) - expected).abs() < 1e-15);
        assert!((expected - 0.04773).abs() < 1e-4, "{expected}");
    }

    #[test]
    fn settling_velocities_agree_with_each_other_and_with_hand_values() {
        let sand = fine_sand();
        let soulsby = settling_velocity_soulsby(&sand);
        let ferguson = settling_velocity_ferguson_church(&sand);
        // Hand: nu/D (sqrt(107.33 + 1.049 * 129.39) - 10.36) = 5.01e-3 (15.59 - 10.36) = 0.02620;
        // 1.6533 g D^2 / (18 nu + sqrt(0.75 * 1.6533 g D^3)) = 6.488e-7 / 2.787e-5 = 0.02328.
        assert!((soulsby - 0.02620).abs() < 1e-5, "{soulsby}");
        assert!((ferguson - 0.02328).abs() < 1e-5, "{ferguson}");
        // Two fits to natural sand: 13 % apart at D* = 5.
        assert!((soulsby / ferguson - 1.0).abs() < 0.15);
        // Stokes regime: both tend to R g D^2 / (18 nu) for fine silt.
        let silt = Sediment::quartz_in_water(1e-5);
        let stokes = silt.reduced_gravity() * 1e-10 / (18.0 * silt.kinematic_viscosity);
        assert!((settling_velocity_ferguson_church(&silt) / stokes - 1.0).abs() < 0.01);
        assert!((settling_velocity_soulsby(&silt) / stokes - 1.0).abs() < 0.12);
    }
}
