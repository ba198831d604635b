//! Turbulent dispersion of the grains: a Langevin model of the fluid velocity each grain
//! sees, with the statistics of the flow's eddy-viscosity closure, built to be well mixed
//! (Thomson 1987, J. Fluid Mech. 180:529). The fluid-DEM bedload model of Maurin et al. 2015
//! (Phys. Fluids 27:113302) gives its grains a discrete eddy-lifetime walk instead, the one this
//! module held before.
//!
//! A closure such as the mixing length carries the Reynolds stress, not the velocity
//! fluctuations, so grains would feel no turbulence: nothing is suspended. Here each grain `a`
//! adds a fluctuation `u'_a` to the mean fluid velocity in its drag, three components of
//! variance `sigma^2(z)` and correlation time `T(z)`:
//!
//! ```text
//! R(z)       = nu_t(z) |dU/dz|             Reynolds shear stress of the closure (plane averages)
//! sigma^2(z) = R(z)                        velocity variance (m^2/s^2)
//! T(z)       = nu_t / sigma^2 = 1/|dU/dz|  correlation time (s), at most MAX_CORRELATION_TIME
//! u'_a       = sigma(z_a) a_a              a: the grain's normalised fluctuation
//! da_z = -a_z / T dt + C (d sigma / dz) dt + sqrt(2 / T) dW_z
//! da_i = -a_i / T dt + sqrt(2 / T) dW_i    (i = x, y)
//! ```
//!
//! In homogeneous turbulence this walk spreads tracers with the diffusivity `sigma^2 T = nu_t`,
//! the closure's own. The drift `d sigma / dz` is Thomson's well-mixed condition for Gaussian
//! turbulence whose variance varies with height, written for the normalised fluctuation (the
//! dimensional form `dw = -w/T dt + (1/2) d(sigma^2)/dz (1 + w^2/sigma^2) dt + ...` in the
//! variable a = w / sigma; Wilson, Legg & Thomson 1983). Without it (the discrete eddy-lifetime
//! walk this module held before) tracers drift down the gradient of `nu_t` and pile up where
//! it is small, at the bed, as if they settled faster: a uniform cloud in an open channel
//! gathered two to five times the mean concentration at the bed and the lid. With it a uniform
//! cloud stays uniform (tested). The drift is for grains that follow their fluctuation; each
//! grain scales it by its own measured coupling `C` ([`Following`]: 1 for a tracer, 0 for a
//! grain held by its contacts, which then sees zero mean fluctuation; tested). Each fluid step of `dt` advances `a` by the exact
//! Ornstein–Uhlenbeck update over `dt` with the drift held, so the step may exceed `T`; `|a|`
//! is capped at `MAX_NORMALISED` (where sigma falls steeply into a packed bed of long
//! correlation times the held drift would otherwise build up an unphysical `a`), and the drift
//! is dropped where `sigma` is below `SMALLEST_SIGMA`.
//!
//! Under the k–ε column closure the walk takes the turbulence itself: `sigma^2 = 2k/3` and
//! `T = (3/2) C_mu k / ε` ([`EddyProfile::from_turbulence`]), again `sigma^2 T = nu_t`; where
//! the grains damp k (a sheet, a packed bed) the kicks fall with it. A grain slipping through
//! the eddies sees them shortened ([`crossing_factors`], Csanady 1963).
//!
//! With the mixing-length closure, nu_t is that of the plane-averaged flow,
//! `nu_t = l^2 |dU/dz|` with the closure's `l(z)` of the plane-averaged porosity (and its
//! stratification damping, where `fluid.stratification_damping` is on): the cells'
//! own eddy viscosities also carry the grains' wakes (gradients across a cell), which are no
//! Reynolds stress of the mean flow. The draws are a hash of the particle seed, the grain's id
//! and its count of draws, so runs are reproducible and independent of the thread count and
//! the grain order. The drag's reaction, fluctuation included, goes to the fluid, so momentum
//! stays conserved.

use rayon::prelude::*;

use crate::communicator::{Communicator, SingleProcess};
use crate::fluid::FluidModel;
use crate::fluid::turbulence::k_epsilon::{KEpsilonColumn, KEpsilonConstants};
use crate::fluid::turbulence::{Turbulence, column_eddy_viscosities, column_gradient};
use crate::particles::{FluidLoad, Following, Particles};

/// Longest correlation time (s), where the mean shear vanishes (at a free-slip lid).
pub const MAX_CORRELATION_TIME: f64 = 2.5;

/// Largest normalised fluctuation |a| (standard deviations).
pub const MAX_NORMALISED: f64 = 10.0;

/// Below this velocity scale (m/s) the drift is dropped.
pub const SMALLEST_SIGMA: f64 = 1e-5;

/// The walk's velocity variance and correlation time over height.
#[derive(Clone, Debug, PartialEq)]
pub struct EddyProfile {
    /// Cell-centre heights (m).
    pub z: Vec<f64>,
    /// sigma^2 (m^2/s^2).
    pub variance: Vec<f64>,
    /// T (s).
    pub correlation_time: Vec<f64>,
    /// Whether a grain that slips through the eddies sees them shortened (Csanady 1963,
    /// [`crossing_factors`]): the k–ε walk's T is the fluid's Lagrangian time; the mixing
    /// length's 1/|dU/dz| keeps its present form.
    pub crossing_trajectories: bool,
}

/// The walk's statistics at one height: sigma^2 (m^2/s^2), d(sigma^2)/dz (m/s^2), T (s).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EddyStatistics {
    pub variance: f64,
    pub variance_gradient: f64,
    pub correlation_time: f64,
}

impl EddyStatistics {
    /// The rms fluctuation per component, sigma (m/s).
    pub fn spread(&self) -> f64 {
        self.variance.max(0.0).sqrt()
    }
}

impl EddyProfile {
    /// The profile from plane averages of the eddy viscosity `nu_t` (m^2/s) and the velocity `u`
    /// (m/s) on layers `dz` (m) apart at heights `z`.
    pub fn from_profiles(z: Vec<f64>, nu_t: &[f64], u: &[f64], dz: f64) -> EddyProfile {
        let shear = column_gradient(u, dz);
        let (variance, correlation_time) = (0..z.len())
            .map(|k| {
                let rate = shear[k].abs();
                let time = if rate > 0.0 {
                    (1.0 / rate).min(MAX_CORRELATION_TIME)
                } else {
                    MAX_CORRELATION_TIME
                };
                (nu_t[k] * rate, time)
            })
            .unzip();
        EddyProfile {
            z,
            variance,
            correlation_time,
            crossing_trajectories: false,
        }
    }

    /// The profile of the k–ε column closure at heights `z`: `sigma^2 = 2k/3` per component
    /// (isotropic), and the Lagrangian time `T = (3/2) C_mu k / ε` (0.135 k/ε), at which the
    /// walk spreads tracers with `sigma^2 T = C_mu k^2 / ε = nu_t`, the closure's eddy
    /// viscosity (a turbulent Schmidt number of 1, as the buoyancy term's sigma_c), at most
    /// [`MAX_CORRELATION_TIME`]. Fluent's random walk on k–ε takes 0.15 k/ε, the same match
    /// for a Schmidt number of 0.9.
    pub fn from_turbulence(z: Vec<f64>, column: &KEpsilonColumn) -> EddyProfile {
        let c_mu = KEpsilonConstants::STANDARD.c_mu;
        EddyProfile {
            z,
            variance: column.k.iter().map(|k| 2.0 * k / 3.0).collect(),
            correlation_time: column
                .k
                .iter()
                .zip(&column.dissipation)
                .map(|(k, e)| (1.5 * c_mu * k / e).min(MAX_CORRELATION_TIME))
                .collect(),
            crossing_trajectories: true,
        }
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
            let mut averages = crate::fluid::column::profile(fluid, field);
            fluid.whole_plane_averages(&mut averages, comm);
            averages
        };
        if let Some(column) = &fluid.turbulence_column {
            return EddyProfile::from_turbulence(z, column);
        }
        let u = whole_profile(&fluid.velocity[0]);
        let nu_t = match fluid.parameters.turbulence {
            Turbulence::MixingLength => {
                let porosity = whole_profile(&fluid.porosity);
                let shear: Vec<f64> = column_gradient(&u, grid.h[2])
                    .iter()
                    .map(|s| s.abs())
                    .collect();
                let constants = &fluid.parameters.turbulence_constants;
                column_eddy_viscosities(&porosity, &shear, grid.h[2], constants)
            }
            _ => whole_profile(&fluid.eddy_viscosity),
        };
        EddyProfile::from_profiles(z, &nu_t, &u, grid.h[2])
    }

    /// The rms fluctuation per component at height `z`, sigma (m/s).
    pub fn spread_at(&self, z: f64) -> f64 {
        self.at(z).spread()
    }

    /// The statistics at height `z`: sigma^2 and T linear between layers (so d(sigma^2)/dz is
    /// the slope of the layer pair around `z`), constant beyond the end layers.
    pub fn at(&self, z: f64) -> EddyStatistics {
        let last = self.z.len() - 1;
        let end = |k: usize| EddyStatistics {
            variance: self.variance[k],
            variance_gradient: 0.0,
            correlation_time: self.correlation_time[k],
        };
        if last == 0 || z <= self.z[0] {
            return end(0);
        }
        if z >= self.z[last] {
            return end(last);
        }
        let upper = self.z.partition_point(|&layer| layer < z).max(1);
        let spacing = self.z[upper] - self.z[upper - 1];
        let weight = (z - self.z[upper - 1]) / spacing;
        let blend =
            |values: &[f64]| values[upper - 1] + weight * (values[upper] - values[upper - 1]);
        EddyStatistics {
            variance: blend(&self.variance),
            variance_gradient: (self.variance[upper] - self.variance[upper - 1]) / spacing,
            correlation_time: blend(&self.correlation_time),
        }
    }
}

/// Correlation times over which a grain's coupling to its fluctuation is averaged.
pub const COUPLING_AVERAGING: f64 = 20.0;

/// Largest |coupling| the drift is scaled by.
pub const MAX_COUPLING: f64 = 2.0;

/// Csanady's (1963, J. Atmos. Sci. 20:201) crossing trajectories: a grain that slips through the
/// eddies at `slip` (m/s, its mean velocity relative to the fluid) leaves each eddy before the
/// eddy decays, so it sees the fluctuation along component i decorrelate after
/// `T_i = T / sqrt(1 + beta_i^2 |slip|^2 / sigma^2)`, with beta = 1 along the slip and 2 across
/// it (the continuity effect), `beta_i^2 = 4 - 3 (slip_i / |slip|)^2` between. Returns the
/// factors T_i / T (1 without slip or without turbulence).
pub fn crossing_factors(slip: [f64; 3], sigma: f64) -> [f64; 3] {
    let speed_squared: f64 = slip.iter().map(|s| s * s).sum();
    if sigma < SMALLEST_SIGMA || speed_squared == 0.0 {
        return [1.0; 3];
    }
    let ratio_squared = speed_squared / (sigma * sigma);
    slip.map(|s| {
        let beta_squared = 4.0 - 3.0 * s * s / speed_squared;
        1.0 / (1.0 + beta_squared * ratio_squared).sqrt()
    })
}

/// The normalised fluctuation `state` advanced by `dt` (s) under `statistics`, with the
/// standard normal numbers `normal` (a grain's first step draws from the stationary
/// distribution when `first`, and starts its `following` afresh), the drift scaled by the
/// grain's measured coupling; then `following` updated with the grain's vertical velocity
/// `grain_velocity` (m/s). Returns the new state and the fluctuation `sigma a` (m/s).
pub fn advance_fluctuation(
    state: [f64; 3],
    statistics: EddyStatistics,
    (dt, crossing): (f64, [f64; 3]),
    normal: [f64; 3],
    (first, grain_velocity): (bool, f64),
    following: &mut Following,
) -> ([f64; 3], [f64; 3]) {
    let sigma = statistics.spread();
    let times = crossing.map(|factor| statistics.correlation_time * factor);
    let decays = times.map(|time| (-dt / time).exp());
    let (time, decay) = (times[2], decays[2]);
    let state = if first {
        *following = Following::default();
        normal
    } else {
        // d sigma / dz = d(sigma^2)/dz / (2 sigma); over dt with the drift held:
        // a(dt) = a e^(-dt/T) + drift T (1 - e^(-dt/T)) + noise.
        let drift = if sigma >= SMALLEST_SIGMA {
            statistics.variance_gradient / (2.0 * sigma)
                * following.coupling.clamp(-MAX_COUPLING, MAX_COUPLING)
        } else {
            0.0
        };
        std::array::from_fn(|d| {
            let held = if d == 2 {
                drift * time * (1.0 - decay)
            } else {
                0.0
            };
            let noise = (1.0 - decays[d] * decays[d]).max(0.0).sqrt();
            (state[d] * decays[d] + held + noise * normal[d]).clamp(-MAX_NORMALISED, MAX_NORMALISED)
        })
    };
    if sigma >= SMALLEST_SIGMA {
        let normalised = (grain_velocity / sigma).clamp(-MAX_NORMALISED, MAX_NORMALISED);
        following.velocity = following.velocity * decay + (1.0 - decay) * normalised;
        let weight = (dt / (COUPLING_AVERAGING * time)).min(1.0);
        following.coupling += weight * (2.0 * state[2] * following.velocity - following.coupling);
    }
    (state, state.map(|a| sigma * a))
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

/// Advance every mobile grain's fluctuation by one fluid step of `dt` (s) (fixed grains see
/// none).
pub fn advance(
    load: &mut FluidLoad,
    particles: &Particles,
    profile: &EddyProfile,
    dt: f64,
    seed: u64,
) {
    let fluid_velocity = &load.fluid_velocity;
    load.turbulent_velocity
        .par_iter_mut()
        .zip(load.walk_state.par_iter_mut())
        .zip(load.walk_draws.par_iter_mut())
        .zip(load.walk_following.par_iter_mut())
        .enumerate()
        .for_each(|(i, (((velocity, state), draws), following))| {
            if particles.fixed[i] {
                *velocity = [0.0; 3];
                return;
            }
            let statistics = profile.at(particles.position[i][2]);
            let normal = gaussian_triple(seed, particles.id[i], *draws);
            let grain = (*draws == 0, particles.velocity[i][2]);
            let crossing = if profile.crossing_trajectories {
                let slip: [f64; 3] =
                    std::array::from_fn(|d| particles.velocity[i][d] - fluid_velocity[i][d]);
                crossing_factors(slip, statistics.spread())
            } else {
                [1.0; 3]
            };
            (*state, *velocity) =
                advance_fluctuation(*state, statistics, (dt, crossing), normal, grain, following);
            *draws += 1;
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

    /// Heights of `count` tracers moved by the walk alone through `profile` for `duration` (s)
    /// in steps of `dt`, starting evenly spread over [0, depth] (reflected at 0 and `depth`),
    /// or all at `start`, and their couplings at the end. `coupling` is the tracers' coupling
    /// at the start (then measured as the walk goes), `None` drops the well-mixed drift.
    fn walk(
        profile: &EddyProfile,
        (count, depth, start): (usize, f64, Option<f64>),
        (duration, dt): (f64, f64),
        coupling: Option<f64>,
    ) -> (Vec<f64>, Vec<f64>) {
        let mut height: Vec<f64> = (0..count)
            .map(|i| start.unwrap_or((i as f64 + 0.5) / count as f64 * depth))
            .collect();
        let mut state = vec![[0.0; 3]; count];
        let mut tracer_velocity = vec![0.0; count];
        let mut following = vec![Following::default(); count];
        let steps = (duration / dt).round() as u64;
        for step in 0..steps {
            for i in 0..count {
                let mut statistics = profile.at(height[i]);
                if coupling.is_none() {
                    statistics.variance_gradient = 0.0;
                }
                let normal = gaussian_triple(3, i as u64, step);
                let velocity;
                let tracer = (step == 0, tracer_velocity[i]);
                (state[i], velocity) = advance_fluctuation(
                    state[i],
                    statistics,
                    (dt, [1.0; 3]),
                    normal,
                    tracer,
                    &mut following[i],
                );
                if step == 0 {
                    following[i].coupling = coupling.unwrap_or(0.0);
                }
                let mut z = height[i] + velocity[2] * dt;
                tracer_velocity[i] = velocity[2];
                if z < 0.0 || z > depth {
                    z = if z < 0.0 { -z } else { 2.0 * depth - z };
                    state[i][2] = -state[i][2];
                    tracer_velocity[i] = -tracer_velocity[i];
                }
                height[i] = z;
            }
        }
        (height, following.iter().map(|f| f.coupling).collect())
    }

    /// Homogeneous turbulence: a uniform `nu_t` (m^2/s) and a uniform shear `shear` (1/s) on
    /// ten layers 0.01 m apart.
    fn homogeneous(nu_t: f64, shear: f64) -> EddyProfile {
        let z: Vec<f64> = (0..10).map(|k| 0.01 * k as f64).collect();
        let u: Vec<f64> = z.iter().map(|z| shear * z).collect();
        EddyProfile::from_profiles(z, &[nu_t; 10], &u, 0.01)
    }

    /// In homogeneous turbulence the walk is an Ornstein–Uhlenbeck velocity: from the
    /// stationary start, <dz^2> = 2 sigma^2 T^2 (t / T - 1 + exp(-t / T)), which grows as
    /// 2 nu_t t with nu_t = sigma^2 T, the closure's eddy diffusivity.
    #[test]
    fn in_homogeneous_turbulence_tracers_spread_with_the_closure_eddy_diffusivity() {
        let (nu_t, shear) = (2e-4, 4.0);
        let profile = homogeneous(nu_t, shear);
        let statistics = profile.at(0.05);
        assert!((statistics.variance - nu_t * shear).abs() < 1e-15);
        assert!(statistics.variance_gradient.abs() < 1e-12);
        let time = statistics.correlation_time;
        assert!((time - 0.25).abs() < 1e-12);
        assert!((statistics.variance * time - nu_t).abs() < 1e-15);
        let (tracers, duration) = (20_000, 10.0 * time);
        // Far from the reflecting ends (1 km), so the cloud spreads freely.
        let (heights, _) = walk(
            &profile,
            (tracers, 2e3, Some(1e3)),
            (duration, 1e-2),
            Some(1.0),
        );
        let spread = heights.iter().map(|z| (z - 1e3).powi(2)).sum::<f64>() / tracers as f64;
        let ratio = duration / time;
        let expected = 2.0 * statistics.variance * time * time * (ratio - 1.0 + (-ratio).exp());
        // Sampling error of a variance over 20000 tracers: sqrt(2 / 20000) = 1 %; the steps of
        // T / 25 shift it by about 1 % more; bound 5 %.
        assert!(
            (spread / expected - 1.0).abs() < 0.05,
            "{spread} against {expected}"
        );
    }

    /// Under the k–ε closure the walk's variance is 2k/3 and its time 0.135 k/ε, so tracers in
    /// homogeneous turbulence spread with the closure's nu_t = C_mu k^2 / ε (bounds as above).
    #[test]
    fn under_k_epsilon_tracers_spread_with_its_eddy_viscosity() {
        let (k, dissipation) = (2e-3, 1e-3);
        let column = KEpsilonColumn {
            k: vec![k; 10],
            dissipation: vec![dissipation; 10],
        };
        let z: Vec<f64> = (0..10).map(|n| 0.01 * n as f64).collect();
        let profile = EddyProfile::from_turbulence(z, &column);
        let statistics = profile.at(0.05);
        let nu_t = 0.09 * k * k / dissipation;
        assert!((statistics.variance - 2.0 * k / 3.0).abs() < 1e-15);
        assert!((statistics.variance * statistics.correlation_time / nu_t - 1.0).abs() < 1e-12);
        let time = statistics.correlation_time;
        let (tracers, duration) = (20_000, 10.0 * time);
        let (heights, _) = walk(
            &profile,
            (tracers, 2e3, Some(1e3)),
            (duration, time / 25.0),
            Some(1.0),
        );
        let spread = heights.iter().map(|z| (z - 1e3).powi(2)).sum::<f64>() / tracers as f64;
        let ratio = duration / time;
        let expected = 2.0 * nu_t * time * (ratio - 1.0 + (-ratio).exp());
        assert!(
            (spread / expected - 1.0).abs() < 0.05,
            "{spread} against {expected}"
        );
    }

    /// Csanady's factors: a slip of one sigma along z shortens the vertical time by sqrt(2)
    /// and the horizontal ones by sqrt(5); no slip, or no turbulence, shortens nothing. A grain
    /// under the shortened vertical time spreads with sigma^2 T / sqrt(2) (the Ornstein-Uhlenbeck
    /// spread of the homogeneous test, same bounds).
    #[test]
    fn grains_that_slip_through_the_eddies_see_them_shortened() {
        let sigma = 0.02;
        let factors = crossing_factors([0.0, 0.0, -sigma], sigma);
        assert!((factors[2] - 0.5_f64.sqrt()).abs() < 1e-15);
        assert!((factors[0] - 0.2_f64.sqrt()).abs() < 1e-15 && factors[0] == factors[1]);
        assert_eq!(crossing_factors([0.0; 3], sigma), [1.0; 3]);
        assert_eq!(crossing_factors([0.0, 0.0, 1.0], 0.0), [1.0; 3]);
        let statistics = EddyStatistics {
            variance: sigma * sigma,
            variance_gradient: 0.0,
            correlation_time: 0.1,
        };
        let (tracers, dt, steps) = (20_000, 0.004, 250);
        let mut spread = 0.0;
        for i in 0..tracers {
            let (mut state, mut z, mut following) = ([0.0; 3], 0.0, Following::default());
            for step in 0..steps {
                let normal = gaussian_triple(5, i as u64, step);
                let velocity;
                (state, velocity) = advance_fluctuation(
                    state,
                    statistics,
                    (dt, factors),
                    normal,
                    (step == 0, 0.0),
                    &mut following,
                );
                z += velocity[2] * dt;
            }
            spread += z * z / tracers as f64;
        }
        let time = 0.1 * factors[2];
        let ratio = dt * steps as f64 / time;
        let expected = 2.0 * sigma * sigma * time * time * (ratio - 1.0 + (-ratio).exp());
        assert!(
            (spread / expected - 1.0).abs() < 0.05,
            "{spread} against {expected}"
        );
    }

    /// The open channel of the tests: the closure's nu_t = kappa u* z (1 - z / h) from a
    /// log-law profile, sigma^2 = u*^2 (1 - z / h), T = kappa z / u*; depth 0.05 m, u* 0.02 m/s.
    fn open_channel() -> (EddyProfile, f64) {
        let (depth, friction_velocity, kappa, layers) = (0.05, 0.02, 0.41, 100);
        let dz = depth / layers as f64;
        let z: Vec<f64> = (0..layers).map(|k| (k as f64 + 0.5) * dz).collect();
        let u: Vec<f64> = z
            .iter()
            .map(|z| friction_velocity / kappa * (z / 1e-5).ln())
            .collect();
        let nu_t: Vec<f64> = z
            .iter()
            .map(|z| kappa * friction_velocity * z * (1.0 - z / depth))
            .collect();
        (EddyProfile::from_profiles(z, &nu_t, &u, dz), depth)
    }

    /// Thomson's well-mixed condition in the open channel: a cloud of tracers spread evenly
    /// over the depth stays even after 8 s (a few correlation times at mid-depth, hundreds near
    /// the walls), every tenth of the depth within 12 % of the mean (sampling error 3 % for
    /// 1000 tracers a bin; measured within 6 %), and the tracers measure a coupling of 1 to
    /// their fluctuation (each one's running mean scatters by about 0.3; the mean of 10^4 by
    /// 0.01; bound 0.1); without the drift they gather under the lid.
    #[test]
    fn a_cloud_spread_evenly_over_an_open_channel_stays_even() {
        let (profile, depth) = open_channel();
        let bins = |heights: &[f64]| -> Vec<f64> {
            let mut counts = [0.0; 10];
            for z in heights {
                counts[((z / depth * 10.0) as usize).min(9)] += 1.0;
            }
            counts
                .iter()
                .map(|c| c * 10.0 / heights.len() as f64)
                .collect()
        };
        let tracers = (10_000, depth, None);
        let (heights, couplings) = walk(&profile, tracers, (8.0, 2e-3), Some(1.0));
        let mixed = bins(&heights);
        for (k, share) in mixed.iter().enumerate() {
            assert!((share - 1.0).abs() < 0.12, "bin {k}: {mixed:?}");
        }
        let mean_coupling = couplings.iter().sum::<f64>() / couplings.len() as f64;
        println!("tenths {mixed:?}, mean coupling {mean_coupling}");
        assert!((mean_coupling - 1.0).abs() < 0.1, "{mean_coupling}");
        // Without the drift the tracers slow down where sigma is small and gather under the
        // lid.
        let (heights, _) = walk(&profile, tracers, (8.0, 2e-3), None);
        let drifting = bins(&heights);
        assert!(drifting[9] > 1.5, "{drifting:?}");
    }

    /// Mean fluctuation (m/s) over `steps` steps of `dt` of `count` grains kept at one height
    /// of `statistics`, and their mean coupling at the end. A grain's vertical velocity
    /// follows its fluctuation with the response time `response_time` (s; 0 for a tracer),
    /// or stays 0 when `None` (a grain the walk does not move); `coupling` forces the coupling
    /// at every step, or lets it be measured when `None`.
    fn grains_at_one_height(
        statistics: EddyStatistics,
        (count, steps, dt): (usize, u64, f64),
        response_time: Option<f64>,
        coupling: Option<f64>,
    ) -> (f64, f64) {
        let (mut sum, mut couplings) = (0.0, 0.0);
        for i in 0..count {
            let (mut state, mut following, mut w) = ([0.0; 3], Following::default(), 0.0);
            for step in 0..steps {
                if let Some(forced) = coupling {
                    following.coupling = forced;
                }
                let normal = gaussian_triple(5, i as u64, step);
                let velocity;
                let grain = (step == 0, w);
                (state, velocity) = advance_fluctuation(
                    state,
                    statistics,
                    (dt, [1.0; 3]),
                    normal,
                    grain,
                    &mut following,
                );
                sum += velocity[2];
                w = match response_time {
                    None => 0.0,
                    Some(time) if time > 0.0 => {
                        velocity[2] + (w - velocity[2]) * (-dt / time).exp()
                    }
                    Some(_) => velocity[2],
                };
            }
            couplings += following.coupling;
        }
        (
            sum / (count as u64 * steps) as f64,
            couplings / count as f64,
        )
    }

    /// A grain that the walk does not move (held by its contacts) sees the Eulerian statistics
    /// at its place: zero mean, and it measures a coupling of about 0, so it gets no drift.
    /// With the full drift it would see the mean upward velocity sigma sigma' T, which the test
    /// also checks, so that it can fail. At z = 0.04 m of the open channel: sigma = 0.0089 m/s,
    /// T = 0.82 s, sigma sigma' T = -0.0033 m/s. Over 500 grains x 20 s (12 000 correlation
    /// times) the mean's standard error is sigma sqrt(2 T / t_total) = 1.0e-4 m/s; bound 5e-4.
    #[test]
    fn a_grain_the_walk_does_not_move_sees_no_mean_fluctuation() {
        let (profile, _) = open_channel();
        let z = 0.04;
        let statistics = profile.at(z);
        let sigma = statistics.variance.sqrt();
        let bias = 0.5 * statistics.variance_gradient * statistics.correlation_time;
        assert!((sigma - 0.02 * 0.2f64.sqrt()).abs() < 1e-4, "{sigma}");
        let grains = (500, 2000, 1e-2);
        let (mean, coupling) = grains_at_one_height(statistics, grains, None, None);
        assert!(mean.abs() < 5e-4, "mean {mean}, full drift {bias}");
        assert!(coupling.abs() < 0.1, "coupling {coupling}");
        let (full, _) = grains_at_one_height(statistics, grains, None, Some(1.0));
        println!("held: mean {mean}, coupling {coupling}; full drift: {full} against {bias}");
        assert!(
            (full / bias - 1.0).abs() < 0.1,
            "full drift: {full} against {bias}"
        );
    }

    /// A free grain of drag response time tau_p in homogeneous turbulence,
    /// dw/dt = (sigma a - w) / tau_p, measures the coupling T / (T + tau_p) (the running
    /// means of 2000 grains over 120 T, from 0 at the start, so within e^-6 of their limit; the
    /// scatter of the mean about 0.01, the lag of one step in w 1 %; bound 0.05).
    #[test]
    fn a_heavy_grain_measures_a_coupling_below_one() {
        let (nu_t, shear) = (2e-4, 4.0);
        let statistics = homogeneous(nu_t, shear).at(0.05);
        let time = statistics.correlation_time;
        for response_time in [0.0, 0.25 * time, time] {
            let grains = (2000, 6000, time / 50.0);
            let (_, measured) = grains_at_one_height(statistics, grains, Some(response_time), None);
            let expected = time / (time + response_time);
            println!("tau_p {response_time}: coupling {measured} against {expected}");
            assert!(
                (measured - expected).abs() < 0.05,
                "tau_p {response_time}: {measured} against {expected}"
            );
        }
    }
}
