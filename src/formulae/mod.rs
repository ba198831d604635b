//! Conventional sediment-transport formulae (docs/theory.md §5; thesis appendix A), to set beside
//! the DPM's results. Pure functions of SI inputs; each states its source, parameters and range
//! of validity. Transport rates are volumes per unit width and time (m^2/s); Einstein numbers
//! are `Phi = q_s / sqrt((s - 1) g D50^3)`.
//!
//! - [`threshold`]: critical Shields number (Soulsby & Whitehouse 1997), settling velocity
//!   (Soulsby 1997; Ferguson & Church 2004);
//! - [`steady`]: Meyer-Peter & Müller (1948), Wong & Parker (2006), Wilson (1987), Ribberink (1998);
//! - [`oscillatory`]: Swart's wave friction factor, Ribberink's roughness rule and quasi-steady
//!   formula for waves, Madsen & Grant (1976), Bailard (1981), Dibajnia & Watanabe (1992) and the
//!   Dohmen-Janssen (1999) phase-lag correction.

pub mod oscillatory;
pub mod steady;
pub mod threshold;

/// A sediment in a fluid.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sediment {
    /// Median grain diameter D50 (m).
    pub d50: f64,
    /// D90 (m), for the roughness rule; often about 1.5 D50 for well-sorted sand.
    pub d90: f64,
    /// Grain density rho_s (kg/m^3); quartz 2650.
    pub grain_density: f64,
    /// Fluid density rho (kg/m^3); fresh water 998.
    pub fluid_density: f64,
    /// Kinematic viscosity nu (m^2/s); water at 20 C 1.0e-6.
    pub kinematic_viscosity: f64,
    /// Gravity g (m/s^2).
    pub gravity: f64,
}

impl Sediment {
    /// Quartz sand of median diameter `d50` (m) in fresh water at 20 C, D90 = 1.5 D50.
    pub fn quartz_in_water(d50: f64) -> Sediment {
        Sediment {
            d50,
            d90: 1.5 * d50,
            grain_density: 2650.0,
            fluid_density: 998.0,
            kinematic_viscosity: 1.0e-3 / 998.0,
            gravity: 9.81,
        }
    }

    /// Relative density s = rho_s / rho (-).
    pub fn relative_density(&self) -> f64 {
        self.grain_density / self.fluid_density
    }

    /// Reduced gravity (s - 1) g (m/s^2).
    pub fn reduced_gravity(&self) -> f64 {
        (self.relative_density() - 1.0) * self.gravity
    }

    /// Dimensionless grain size D* = D50 ((s - 1) g / nu^2)^(1/3) (-).
    pub fn dimensionless_diameter(&self) -> f64 {
        self.d50 * (self.reduced_gravity() / self.kinematic_viscosity.powi(2)).cbrt()
    }

    /// Shields number of a bed shear stress: theta = tau / ((rho_s - rho) g D50) (-).
    pub fn shields(&self, shear_stress: f64) -> f64 {
        shear_stress / ((self.grain_density - self.fluid_density) * self.gravity * self.d50)
    }

    /// The transport-rate scale sqrt((s - 1) g D50^3) (m^2/s): q_s = Phi times this.
    pub fn transport_scale(&self) -> f64 {
        (self.reduced_gravity() * self.d50.powi(3)).sqrt()
    }
}

/// `m (|theta| - theta_cr)^n` with the sign of theta, zero below the threshold: the form of the
/// Meyer-Peter & Müller family.
pub fn excess_shields_power(theta: f64, critical: f64, coefficient: f64, exponent: f64) -> f64 {
    let excess = theta.abs() - critical;
    if excess <= 0.0 {
        0.0
    } else {
        coefficient * excess.powf(exponent) * theta.signum()
    }
}
