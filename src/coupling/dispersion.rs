//! Turbulent dispersion of the grains: a discrete random walk (DRW) of the fluid velocity each
//! grain sees, with the statistics of the flow's eddy-viscosity closure (Gosman & Ioannides
//! 1983; the fluid-DEM bedload model of Maurin et al. 2015, Phys. Fluids 27, 113302).
//!
//! A closure such as the mixing length carries the Reynolds stress, not the velocity
//! fluctuations, so grains would feel no turbulence: nothing is suspended. Here each grain `a`
//! adds a fluctuation `u'_a` to the mean fluid velocity in its drag. `u'_a` is held over one
//! eddy lifetime and then drawn anew, three independent Gaussian components of standard
//! deviation `sigma`:
//!
//! ```text
//! R(z)     = nu_t(z) |dU/dz|           Reynolds shear stress of the closure (plane averages)
//! sigma(z) = sqrt(R(z))                velocity scale (m/s)
//! T_e(z)   = 2 nu_t(z) / R(z)          eddy lifetime (s), at most MAX_LIFETIME
//! ```
//!
//! With the mixing-length closure, nu_t is that of the plane-averaged flow,
//! `nu_t = l^2 |dU/dz|` with the closure's `l(z)` of the plane-averaged porosity: the cells'
//! own eddy viscosities also carry the grains' wakes (gradients across a cell), which are no
//! Reynolds stress of the mean flow.
//!
//! A walk that holds a velocity of variance `sigma^2` for `T_e` spreads tracers with the
//! diffusivity `sigma^2 T_e / 2 = nu_t`: the closure's own eddy diffusivity (tested). The draws
//! are a hash of the particle seed, the grain's id and its eddy count, so runs are reproducible
//! and independent of the thread count and the grain order. The drag's reaction, fluctuation
//! included, goes to the fluid, so momentum stays conserved.

use rayon::prelude::*;

use crate::fluid::FluidModel;
use crate::fluid::turbulence::{Turbulence, column_mixing_lengths};
use crate::parallel::{Communicator, SingleProcess};
use crate::particles::{FluidLoad, Particles};

/// Longest eddy lifetime (s), where the mean shear vanishes (at a free-slip lid).
pub const MAX_LIFETIME: f64 = 5.0;

/// The walk's velocity scale and eddy lifetime over height.
#[derive(Clone, Debug, PartialEq)]
pub struct EddyProfile {
    /// Cell-centre heights (m).
    pub z: Vec<f64>,
    /// sigma (m/s).
    pub sigma: Vec<f64>,
    /// T_e (s).
    pub lifetime: Vec<f64>,
}

impl EddyProfile {
    /// The profile from plane averages of the eddy viscosity `nu_t` (m^2/s) and the velocity `u`
    /// (m/s) on layers `dz` (m) apart at heights `z`.
    pub fn from_profiles(z: Vec<f64>, nu_t: &[f64], u: &[f64], dz: f64) -> EddyProfile {
        let shear = shear_profile(u, dz);
        let (sigma, lifetime) = (0..z.len())
            .map(|k| {
                let stress = nu_t[k] * shear[k].abs();
                let lifetime = if stress > 0.0 {
                    (2.0 * nu_t[k] / stress).min(MAX_LIFETIME)
                } else {
                    MAX_LIFETIME
                };
                (stress.sqrt(), lifetime)
            })
            .unzip();
        EddyProfile { z, sigma, lifetime }
    }

    /// The profile of a fluid model.
    pub fn of(fluid: &FluidModel) -> EddyProfile {
        EddyProfile::of_on(fluid, &SingleProcess)
    }

    /// [`EddyProfile::of`] of a fluid on slabs, every rank together (the plane averages are
    /// the whole grid's).
    pub fn of_on(fluid: &FluidModel, comm: &dyn Communicator) -> EddyProfile {
        let grid = &fluid.grid;
        let z = (1..=grid.n[2]).map(|k| grid.z_centre(k)).collect();
        let whole_profile = |field: &[f64]| {
            let mut averages = crate::diagnostics::profile(fluid, field);
            fluid.whole_plane_averages(&mut averages, comm);
            averages
        };
        let u = whole_profile(&fluid.velocity[0]);
        let nu_t = match fluid.parameters.turbulence {
            Turbulence::MixingLength => {
                let kappa = fluid.parameters.turbulence_constants.von_karman;
                let porosity = whole_profile(&fluid.porosity);
                let lengths = column_mixing_lengths(&porosity, grid.h[2], kappa);
                let shear = shear_profile(&u, grid.h[2]);
                lengths
                    .iter()
                    .zip(&shear)
                    .map(|(l, s)| l * l * s.abs())
                    .collect()
            }
            _ => whole_profile(&fluid.eddy_viscosity),
        };
        EddyProfile::from_profiles(z, &nu_t, &u, grid.h[2])
    }

    /// (sigma, T_e) at height `z`, linear between layers, constant beyond the end layers.
    pub fn at(&self, z: f64) -> (f64, f64) {
        let last = self.z.len() - 1;
        if z <= self.z[0] {
            return (self.sigma[0], self.lifetime[0]);
        }
        if z >= self.z[last] {
            return (self.sigma[last], self.lifetime[last]);
        }
        let upper = self.z.partition_point(|&layer| layer < z);
        let weight = (z - self.z[upper - 1]) / (self.z[upper] - self.z[upper - 1]);
        let blend =
            |values: &[f64]| values[upper - 1] + weight * (values[upper] - values[upper - 1]);
        (blend(&self.sigma), blend(&self.lifetime))
    }
}

/// dU/dz (1/s) of a profile on layers `dz` (m) apart: central differences, one-sided at the ends.
fn shear_profile(u: &[f64], dz: f64) -> Vec<f64> {
    let layers = u.len();
    (0..layers)
        .map(|k| {
            let (below, above) = (k.saturating_sub(1), (k + 1).min(layers - 1));
            (u[above] - u[below]) / ((above - below).max(1) as f64 * dz)
        })
        .collect()
}

/// SplitMix64 (Steele, Lea & Flood 2014): a 64-bit mix of a counter.
fn split_mix(mut state: u64) -> u64 {
    state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    state = (state ^ (state >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    state = (state ^ (state >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    state ^ (state >> 31)
}

/// Three independent standard normal numbers for draw `count` of grain `id` (Box–Muller on
/// four uniforms in (0, 1]).
pub fn gaussian_triple(seed: u64, id: u64, count: u64) -> [f64; 3] {
    let base = split_mix(seed ^ split_mix(id ^ split_mix(count)));
    let uniform =
        |k: u64| ((split_mix(base.wrapping_add(k)) >> 11) as f64 + 1.0) / (1u64 << 53) as f64;
    let (u1, u2, u3, u4) = (uniform(0), uniform(1), uniform(2), uniform(3));
    let radius_a = (-2.0 * u1.ln()).sqrt();
    let radius_b = (-2.0 * u3.ln()).sqrt();
    let tau = std::f64::consts::TAU;
    [
        radius_a * (tau * u2).cos(),
        radius_a * (tau * u2).sin(),
        radius_b * (tau * u4).cos(),
    ]
}

/// Draw a new fluctuation for every mobile grain whose eddy has ended by `time` (s).
pub fn renew(
    load: &mut FluidLoad,
    particles: &Particles,
    profile: &EddyProfile,
    time: f64,
    seed: u64,
) {
    load.turbulent_velocity
        .par_iter_mut()
        .zip(load.eddy_end.par_iter_mut())
        .zip(load.eddy_count.par_iter_mut())
        .enumerate()
        .for_each(|(i, ((velocity, end), count))| {
            if particles.fixed[i] || time < *end {
                return;
            }
            let (sigma, lifetime) = profile.at(particles.position[i][2]);
            let normal = gaussian_triple(seed, particles.id[i], *count);
            *velocity = normal.map(|n| sigma * n);
            *end = time + lifetime;
            *count += 1;
        });
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_draws_are_standard_normal_and_reproducible() {
        let samples: Vec<f64> = (0..20_000u64)
            .flat_map(|id| gaussian_triple(7, id, 3))
            .collect();
        let n = samples.len() as f64;
        let mean = samples.iter().sum::<f64>() / n;
        let variance = samples.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n;
        // Standard errors: 1 / sqrt(n) = 0.004 for the mean, sqrt(2 / n) = 0.006 for the
        // variance; the bounds are four of them.
        assert!(mean.abs() < 0.016, "mean {mean}");
        assert!((variance - 1.0).abs() < 0.024, "variance {variance}");
        assert_eq!(gaussian_triple(7, 5, 3), gaussian_triple(7, 5, 3));
        assert_ne!(gaussian_triple(7, 5, 3), gaussian_triple(7, 5, 4));
        assert_ne!(gaussian_triple(7, 5, 3), gaussian_triple(8, 5, 3));
    }

    /// Tracers moved by the walk alone in a uniform profile spread with the diffusivity
    /// sigma^2 T_e / 2, which is nu_t by the choice of T_e: <dz^2> = 2 nu_t t at whole lifetimes.
    #[test]
    fn tracers_spread_with_the_closure_eddy_diffusivity() {
        let (nu_t, shear) = (2e-4, 4.0);
        let z: Vec<f64> = (0..10).map(|k| 0.01 * k as f64).collect();
        let u: Vec<f64> = z.iter().map(|z| shear * z).collect();
        let profile = EddyProfile::from_profiles(z, &[nu_t; 10], &u, 0.01);
        let (sigma, lifetime) = profile.at(0.05);
        assert!((sigma * sigma - nu_t * shear).abs() < 1e-15);
        assert!((lifetime - 0.5).abs() < 1e-12);
        let tracers = 20_000u64;
        let dt = 1e-3;
        let steps = (20.0 * lifetime / dt).round() as usize;
        let mut displacement = vec![0.0; tracers as usize];
        let mut velocity = vec![0.0; tracers as usize];
        let mut end = vec![0.0; tracers as usize];
        let mut count = vec![0u64; tracers as usize];
        for step in 0..steps {
            let time = step as f64 * dt;
            for id in 0..tracers as usize {
                if time >= end[id] - 1e-12 {
                    velocity[id] = sigma * gaussian_triple(1, id as u64, count[id])[2];
                    end[id] = time + lifetime;
                    count[id] += 1;
                }
                displacement[id] += velocity[id] * dt;
            }
        }
        let elapsed = steps as f64 * dt;
        let spread = displacement.iter().map(|d| d * d).sum::<f64>() / tracers as f64;
        let diffusivity = spread / (2.0 * elapsed);
        // Sampling error of a variance over 20000 tracers: sqrt(2 / 20000) = 1 %; bound 4 %.
        assert!((diffusivity / nu_t - 1.0).abs() < 0.04, "D = {diffusivity}");
    }
}
