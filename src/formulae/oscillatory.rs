//! Transport formulae for oscillatory flow (thesis A.1.2–A.1.3; docs/theory.md §5), driven by the
//! near-bed free-stream velocity over one wave period, [`WaveCycle`]. Net rates are averages over
//! the period, positive along +x (onshore for a crest along +x).

use std::f64::consts::PI;

use super::{Sediment, excess_shields_power};

/// The near-bed free-stream velocity over one period, sampled uniformly.
#[derive(Clone, Debug, PartialEq)]
pub struct WaveCycle {
    /// Period T (s).
    pub period: f64,
    /// u(t_i), t_i = i T / N (m/s).
    pub velocity: Vec<f64>,
}

impl WaveCycle {
    /// Second-order Stokes: `u = U0 + U1 cos(w t) + U2 cos(2 w t)` in `samples` points.
    pub fn stokes2(mean: f64, u1: f64, u2: f64, period: f64, samples: usize) -> WaveCycle {
        let velocity = (0..samples)
            .map(|i| {
                let phase = 2.0 * PI * i as f64 / samples as f64;
                mean + u1 * phase.cos() + u2 * (2.0 * phase).cos()
            })
            .collect();
        WaveCycle { period, velocity }
    }

    /// Mean of f(u) over the period.
    fn mean(&self, f: impl Fn(f64) -> f64) -> f64 {
        self.velocity.iter().map(|&u| f(u)).sum::<f64>() / self.velocity.len() as f64
    }

    /// Velocity amplitude of the same energy, `sqrt(2 <u^2>)` (m/s); U1 for a sinusoid.
    pub fn amplitude(&self) -> f64 {
        (2.0 * self.mean(|u| u * u)).sqrt()
    }

    /// Orbital excursion amplitude `a = U T / (2 pi)` (m).
    pub fn excursion(&self) -> f64 {
        self.amplitude() * self.period / (2.0 * PI)
    }
}

/// Wave friction factor of Swart (1974), after Jonsson (1966):
/// `f_w = exp(5.2 (k_s / a)^0.194 - 5.98)` for k_s/a < 0.63, 0.3 above; rough turbulent flow.
pub fn swart_friction_factor(roughness: f64, excursion: f64) -> f64 {
    let relative = roughness / excursion;
    if relative < 0.63 {
        (5.2 * relative.powf(0.194) - 5.98).exp()
    } else {
        0.3
    }
}

/// Ribberink's (1998) roughness of a sheet-flow bed: `k_s = max(3 D90, D50 (1 + 6 (<|theta|> - 1)))` (m).
pub fn ribberink_roughness(sediment: &Sediment, mean_abs_shields: f64) -> f64 {
    (3.0 * sediment.d90).max(sediment.d50 * (1.0 + 6.0 * (mean_abs_shields - 1.0)))
}

/// Skin-friction Shields number of a velocity for a friction factor:
/// `theta' = (1/2) f |u| u / ((s - 1) g D50)`.
pub fn wave_shields(sediment: &Sediment, friction_factor: f64, velocity: f64) -> f64 {
    0.5 * friction_factor * velocity.abs() * velocity / (sediment.reduced_gravity() * sediment.d50)
}

/// Friction factor and roughness of a cycle, iterating Swart and the roughness rule to a fixed
/// point: `<|theta|> = (1/2) f_w <u^2> / ((s - 1) g D50)`.
pub fn friction(sediment: &Sediment, cycle: &WaveCycle) -> (f64, f64) {
    let mean_square = cycle.mean(|u| u * u);
    let mut roughness = 3.0 * sediment.d90;
    let mut friction_factor = swart_friction_factor(roughness, cycle.excursion());
    for _ in 0..100 {
        let mean_abs =
            0.5 * friction_factor * mean_square / (sediment.reduced_gravity() * sediment.d50);
        let next = ribberink_roughness(sediment, mean_abs);
        let converged = (next - roughness).abs() <= 1e-12 * next;
        roughness = next;
        friction_factor = swart_friction_factor(roughness, cycle.excursion());
        if converged {
            break;
        }
    }
    (friction_factor, roughness)
}

/// Ribberink's (1998) quasi-steady formula for waves, net Einstein number
/// `<Phi> = < 11 (|theta'(t)| - theta_cr)^1.65 sign(theta'(t)) >` with theta' from Swart's f_w
/// and the roughness rule ([`friction`]); fitted to oscillatory-tunnel sheet flow (theta' up to
/// about 3, periods 4–12 s).
pub fn ribberink_wave(sediment: &Sediment, cycle: &WaveCycle, critical: f64) -> f64 {
    let (friction_factor, _) = friction(sediment, cycle);
    cycle.mean(|u| ribberink_wave_rate(wave_shields(sediment, friction_factor, u), critical))
}

/// Ribberink's (1998) law at one instant, the integrand of [`ribberink_wave`]:
/// `Phi(t) = 11 (|theta'(t)| - theta_cr)^1.65 sign(theta'(t))`.
pub fn ribberink_wave_rate(theta: f64, critical: f64) -> f64 {
    excess_shields_power(theta, critical, 11.0, 1.65)
}

/// Madsen & Grant (1976) net transport rate (m^2/s): `q_s(t) = 40 w_s D50 theta'(t)^3`, with
/// `theta' = (1/2) f_w |U| U / ((s - 1) g D50)`; no threshold.
pub fn madsen_grant(
    sediment: &Sediment,
    cycle: &WaveCycle,
    friction_factor: f64,
    settling_velocity: f64,
) -> f64 {
    40.0 * settling_velocity
        * sediment.d50
        * cycle.mean(|u| wave_shields(sediment, friction_factor, u).powi(3))
}

/// Bailard (1981) energetics model, net transport rate (m^2/s):
/// `q_s = (1/2) f_w eps_b / ((s - 1) g tan phi) <U^3> + (1/2) f_w eps_s / ((s - 1) g w_s) <|U|^3 U>`,
/// with Bailard's efficiencies eps_b = 0.1, eps_s = 0.02 and tan phi = 0.63.
pub fn bailard(
    sediment: &Sediment,
    cycle: &WaveCycle,
    friction_factor: f64,
    settling_velocity: f64,
) -> f64 {
    let (bed_efficiency, suspended_efficiency, friction_angle_tangent) = (0.1, 0.02, 0.63);
    let reduced_gravity = sediment.reduced_gravity();
    0.5 * friction_factor * bed_efficiency / (reduced_gravity * friction_angle_tangent)
        * cycle.mean(|u| u.powi(3))
        + 0.5 * friction_factor * suspended_efficiency / (reduced_gravity * settling_velocity)
            * cycle.mean(|u| u.abs().powi(3) * u)
}

/// Dibajnia & Watanabe (1992) net transport rate (m^2/s), semi-unsteady:
/// `<q_s> = 0.001 w_s D50 |Gamma|^0.55 sign(Gamma)`,
/// `Gamma = [u_c T_c (W_c^3 + W_t'^3) - u_t T_t (W_t^3 + W_c'^3)] / ((u_c + u_t) T)`,
/// `u_j^2 = (2/T_j) int_{T_j} u^2 dt` over the crest (u > 0) and trough half-cycles; with
/// `w_j = u_j^2 / (2 (s - 1) g w_s T_j)` and the critical `w_cr = 1`: sand entrained and carried in
/// the same half-cycle `W_j = min(w_j, 1) 2 w_s T_j / D50`, and the part still in suspension
/// that the next half-cycle carries `W_j' = max(w_j - 1, 0) 2 w_s T_j / D50`.
pub fn dibajnia_watanabe(sediment: &Sediment, cycle: &WaveCycle, settling_velocity: f64) -> f64 {
    let samples = cycle.velocity.len() as f64;
    let dt = cycle.period / samples;
    let half = |crest: bool| {
        let values: Vec<f64> = cycle
            .velocity
            .iter()
            .copied()
            .filter(|&u| if crest { u > 0.0 } else { u < 0.0 })
            .collect();
        let duration = values.len() as f64 * dt;
        if duration == 0.0 {
            return (0.0, 0.0, 0.0, 0.0);
        }
        let speed = (2.0 * values.iter().map(|u| u * u).sum::<f64>() * dt / duration).sqrt();
        let omega =
            speed * speed / (2.0 * sediment.reduced_gravity() * settling_velocity * duration);
        let scale = 2.0 * settling_velocity * duration / sediment.d50;
        (
            speed,
            duration,
            omega.min(1.0) * scale,
            (omega - 1.0).max(0.0) * scale,
        )
    };
    let (u_c, t_c, w_c, w_c_left) = half(true);
    let (u_t, t_t, w_t, w_t_left) = half(false);
    if u_c + u_t == 0.0 {
        return 0.0;
    }
    let gamma = (u_c * t_c * (w_c.powi(3) + w_t_left.powi(3))
        - u_t * t_t * (w_t.powi(3) + w_c_left.powi(3)))
        / ((u_c + u_t) * cycle.period);
    0.001 * settling_velocity * sediment.d50 * gamma.abs().powf(0.55) * gamma.signum()
}

/// The phase-lag parameter of Dohmen-Janssen (1999): `p = 5 f_w u_a^2 w / ((s - 1) g w_s)`, the
/// sheet-layer thickness over the distance a grain settles in a wave period / 2 pi.
pub fn phase_lag_parameter(
    sediment: &Sediment,
    friction_factor: f64,
    amplitude: f64,
    period: f64,
    settling_velocity: f64,
) -> f64 {
    5.0 * friction_factor * amplitude.powi(2) * (2.0 * PI / period)
        / (sediment.reduced_gravity() * settling_velocity)
}

/// Dohmen-Janssen's (1999) phase-lag reduction of the quasi-steady (Ribberink) net transport
/// for a current u0 plus a sinusoidal wave of amplitude u1:
/// `r = ((u0/u1)^2 + 1/2 + G(p)) / ((u0/u1)^2 + 3/2)`, `G = (P cos f + Q sin f) / (P^2 + Q^2)^(3/2)`,
/// `P = 1/2 + (1/16 + p^2)^(1/4) cos(a/2)`, `Q = (1/16 + p^2)^(1/4) sin(a/2)`, `a = arctan(4 p)`,
/// `f = arctan(-Q/P)`. r = 1 without phase lag (p = 0), 1/3 for pure waves as p grows.
pub fn phase_lag_factor(current: f64, amplitude: f64, p: f64) -> f64 {
    let alpha = (4.0 * p).atan();
    let root = (1.0 / 16.0 + p * p).powf(0.25);
    let big_p = 0.5 + root * (0.5 * alpha).cos();
    let big_q = root * (0.5 * alpha).sin();
    let phi = (-big_q / big_p).atan();
    let g = (big_p * phi.cos() + big_q * phi.sin()) / (big_p * big_p + big_q * big_q).powf(1.5);
    let ratio = (current / amplitude).powi(2);
    (ratio + 0.5 + g) / (ratio + 1.5)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sand() -> Sediment {
        Sediment::quartz_in_water(2e-4)
    }

    #[test]
    fn swart_by_hand() {
        // k_s / a = 0.01: exp(5.2 * 0.01^0.194 - 5.98)
        let expected = (5.2 * 0.01f64.powf(0.194) - 5.98).exp();
        assert!((swart_friction_factor(0.01, 1.0) - expected).abs() < 1e-15);
        assert!((expected - 0.021241).abs() < 1e-6, "{expected}");
        assert_eq!(swart_friction_factor(0.7, 1.0), 0.3);
    }

    #[test]
    fn sinusoid_statistics_and_friction_fixed_point() {
        let cycle = WaveCycle::stokes2(0.0, 1.5, 0.0, 5.0, 2000);
        assert!((cycle.amplitude() - 1.5).abs() < 1e-12);
        assert!((cycle.excursion() - 1.5 * 5.0 / (2.0 * PI)).abs() < 1e-12);
        let sediment = sand();
        let (f_w, k_s) = friction(&sediment, &cycle);
        // Fixed point: k_s from <|theta|> = f_w U^2 / (4 (s-1) g D50), f_w from Swart.
        let mean_abs = 0.25 * f_w * 1.5 * 1.5 / (sediment.reduced_gravity() * 2e-4);
        assert!((ribberink_roughness(&sediment, mean_abs) - k_s).abs() < 1e-12 * k_s);
        assert!((swart_friction_factor(k_s, cycle.excursion()) - f_w).abs() < 1e-15);
        assert!(
            mean_abs > 1.0 && k_s > 3.0 * sediment.d90,
            "sheet flow regime: {mean_abs}"
        );
    }

    #[test]
    fn symmetric_waves_carry_no_net_sand_and_skewed_waves_carry_it_onshore() {
        let sediment = sand();
        let w_s = crate::formulae::threshold::settling_velocity_soulsby(&sediment);
        let symmetric = WaveCycle::stokes2(0.0, 1.5, 0.0, 5.0, 4000);
        let skewed = WaveCycle::stokes2(0.0, 1.2, 0.3, 5.0, 4000);
        let (f_w, _) = friction(&sediment, &symmetric);
        for (name, value) in [
            ("ribberink", ribberink_wave(&sediment, &symmetric, 0.05)),
            (
                "madsen_grant",
                madsen_grant(&sediment, &symmetric, f_w, w_s),
            ),
            ("bailard", bailard(&sediment, &symmetric, f_w, w_s)),
            (
                "dibajnia_watanabe",
                dibajnia_watanabe(&sediment, &symmetric, w_s),
            ),
        ] {
            assert!(value.abs() < 1e-12, "{name}: {value}");
        }
        let (f_w, _) = friction(&sediment, &skewed);
        assert!(ribberink_wave(&sediment, &skewed, 0.05) > 0.0);
        assert!(madsen_grant(&sediment, &skewed, f_w, w_s) > 0.0);
        assert!(bailard(&sediment, &skewed, f_w, w_s) > 0.0);
        assert!(dibajnia_watanabe(&sediment, &skewed, w_s) > 0.0);
        // Reversing the flow reverses the transport.
        let reversed = WaveCycle::stokes2(0.0, -1.2, 0.3, 5.0, 4000);
        let shifted = WaveCycle {
            velocity: skewed.velocity.iter().map(|u| -u).collect(),
            ..skewed.clone()
        };
        let forward = ribberink_wave(&sediment, &skewed, 0.05);
        assert!((ribberink_wave(&sediment, &shifted, 0.05) + forward).abs() < 1e-12 * forward);
        assert!(reversed.velocity.len() == 4000);
    }

    #[test]
    fn ribberink_wave_against_a_direct_quadrature() {
        let sediment = sand();
        let cycle = WaveCycle::stokes2(0.0, 1.2, 0.3, 5.0, 1000);
        let (f_w, _) = friction(&sediment, &cycle);
        // Independent quadrature of 11 (|theta| - 0.05)^1.65 sign(theta) on a finer grid.
        let n = 100_000;
        let mut sum = 0.0;
        for i in 0..n {
            let phase = 2.0 * PI * i as f64 / n as f64;
            let u = 1.2 * phase.cos() + 0.3 * (2.0 * phase).cos();
            let theta = 0.5 * f_w * u.abs() * u / (sediment.reduced_gravity() * 2e-4);
            if theta.abs() > 0.05 {
                sum += 11.0 * (theta.abs() - 0.05).powf(1.65) * theta.signum();
            }
        }
        let expected = sum / n as f64;
        let value = ribberink_wave(&sediment, &cycle, 0.05);
        assert!(
            (value / expected - 1.0).abs() < 1e-3,
            "{value} vs {expected}"
        );
    }

    #[test]
    fn dibajnia_watanabe_by_hand_for_a_square_wave() {
        // Square wave: +1 m/s for 3 s, -0.3 m/s for 2 s (T = 5 s); u_j^2 = (2/T_j) int u^2 dt
        // gives u_c^2 = 2, u_t^2 = 0.18. With w_s = 5 mm/s the crest entrains more than settles
        // (w_c > 1), the trough does not.
        let sediment = sand();
        let w_s = 0.005;
        let mut velocity = vec![1.0; 300];
        velocity.extend(vec![-0.3; 200]);
        let cycle = WaveCycle {
            period: 5.0,
            velocity,
        };
        let reduced = sediment.reduced_gravity();
        let (u_c, u_t) = (2f64.sqrt(), 0.18f64.sqrt());
        let omega_c: f64 = 2.0 / (2.0 * reduced * w_s * 3.0);
        let omega_t: f64 = 0.18 / (2.0 * reduced * w_s * 2.0);
        assert!(omega_c > 1.0 && omega_t < 1.0, "{omega_c} {omega_t}");
        let w_c = 2.0 * w_s * 3.0 / 2e-4;
        let w_c_left = (omega_c - 1.0) * 2.0 * w_s * 3.0 / 2e-4;
        let w_t = omega_t * 2.0 * w_s * 2.0 / 2e-4;
        let gamma = (u_c * 3.0 * w_c.powi(3) - u_t * 2.0 * (w_t.powi(3) + w_c_left.powi(3)))
            / ((u_c + u_t) * 5.0);
        let expected = 0.001 * w_s * 2e-4 * gamma.abs().powf(0.55) * gamma.signum();
        let value = dibajnia_watanabe(&sediment, &cycle, w_s);
        assert!(
            (value / expected - 1.0).abs() < 1e-12,
            "{value} vs {expected}"
        );
    }

    #[test]
    fn phase_lag_factor_limits() {
        assert!((phase_lag_factor(0.0, 1.0, 0.0) - 1.0).abs() < 1e-15);
        assert!((phase_lag_factor(0.5, 1.0, 0.0) - 1.0).abs() < 1e-15);
        assert!((phase_lag_factor(0.0, 1.0, 1e6) - 1.0 / 3.0).abs() < 1e-3);
        let r = phase_lag_factor(0.0, 1.0, 0.3);
        assert!(r < 1.0 && r > 1.0 / 3.0, "{r}");
    }
}
