//! The numbers a validation compares, computed the same way from a measured profile and from a
//! model profile, and the tolerances they are judged by.
//!
//! - levels: the highest height where a profile falls through a value (`phi = 0.08`: the top of
//!   the sheet layer, Dohmen-Janssen 1999), linear between samples;
//! - the still-bed level: going up, where the grain velocity first reaches 5 % of its largest
//!   value (the criterion of the run's own diagnostics), the origin of heights in the sheet;
//! - RMS difference of two profiles at the measured heights inside a range;
//! - time means over a window, and the erosion depth per wave period (Dohmen-Janssen et al.
//!   2001: bed level at flow reversal minus bed level at maximum velocity, filmed through the
//!   tunnel's glass wall). The bed level of a wave is where the grains stop moving faster than
//!   one fixed speed, `VISIBLE_MOTION_SPEED`, at every phase alike, as the observer at the wall
//!   judges both instants by one eye.
//!
//! Every function takes plain samples, so the tests feed them profiles with known answers.

/// The largest finite value (NEG_INFINITY for none).
pub fn largest(values: &[f64]) -> f64 {
    values
        .iter()
        .copied()
        .filter(|v| v.is_finite())
        .fold(f64::NEG_INFINITY, f64::max)
}

/// Linear interpolation of the samples `(x, y)` (x increasing) at `at`; NaN outside their range.
pub fn interpolate(x: &[f64], y: &[f64], at: f64) -> f64 {
    if x.is_empty() || at < x[0] || at > x[x.len() - 1] {
        return f64::NAN;
    }
    let upper = x.partition_point(|&value| value < at).min(x.len() - 1);
    if upper == 0 || x[upper] == at {
        return y[upper];
    }
    let (x0, x1) = (x[upper - 1], x[upper]);
    y[upper - 1] + (y[upper] - y[upper - 1]) * (at - x0) / (x1 - x0)
}

/// The highest height `z` (increasing) where `values` falls through `level`: going down from
/// the top, the first sample at or above `level`, interpolated with the sample above it; NaN
/// when no sample reaches `level`.
pub fn highest_crossing(z: &[f64], values: &[f64], level: f64) -> f64 {
    let Some(k) = (0..values.len()).rev().find(|&k| values[k] >= level) else {
        return f64::NAN;
    };
    if k + 1 == values.len() {
        return z[k];
    }
    let (lower, upper) = (values[k], values[k + 1]);
    z[k] + (z[k + 1] - z[k]) * (lower - level) / (lower - upper)
}

/// Grain speed (m/s) above which a grain counts as moving for the bed levels of a wave period
/// (erosion depth and sheet thickness), the same at every phase: 1 cm/s, the run diagnostics'
/// smallest reference speed. The still-bed level of the run's series instead takes 5 % of each
/// profile's largest grain speed, which is 7 cm/s at the crest of a 1.5 m/s wave and 0.5 mm/s
/// at flow reversal, where it counts the creep of the bed surface under the already reversed
/// bed stress as motion; the validation notes give d_c with both, and at 0.5 and 2 cm/s.
pub const VISIBLE_MOTION_SPEED: f64 = 0.01;

/// Grain speed that counts as moving, as a fraction of the profile's largest velocity (the
/// still-bed criterion of the run diagnostics).
pub const MOVING_FRACTION: f64 = sheetflow::diagnostics::sediment::MOVING_FRACTION;

/// The still-bed level (m) of a grain-velocity profile `u(z)`: going up from the bottom, the
/// first height where `u` reaches `MOVING_FRACTION` of `reference_speed` (interpolated); NaN
/// samples (no grains) are skipped.
pub fn still_bed_level(z: &[f64], u: &[f64], reference_speed: f64) -> f64 {
    let samples: Vec<(f64, f64)> = z
        .iter()
        .zip(u)
        .filter(|(_, u)| u.is_finite())
        .map(|(z, u)| (*z, *u))
        .collect();
    let level = MOVING_FRACTION * reference_speed;
    match samples.iter().position(|s| s.1 >= level) {
        None => f64::NAN,
        Some(0) => samples[0].0,
        Some(k) => {
            let ((z0, u0), (z1, u1)) = (samples[k - 1], samples[k]);
            z0 + (z1 - z0) * (level - u0) / (u1 - u0)
        }
    }
}

/// RMS of model minus measurement at the measured heights in [low, high], with the model
/// interpolated linearly; returns the RMS and the number of heights used.
pub fn rms_difference(
    measured_z: &[f64],
    measured: &[f64],
    model_z: &[f64],
    model: &[f64],
    [low, high]: [f64; 2],
) -> (f64, usize) {
    let squares: Vec<f64> = measured_z
        .iter()
        .zip(measured)
        .filter(|(z, _)| **z >= low && **z <= high)
        .map(|(z, value)| (interpolate(model_z, model, *z) - value).powi(2))
        .collect();
    let count = squares.len();
    ((squares.iter().sum::<f64>() / count as f64).sqrt(), count)
}

/// Mean of the finite `values` whose `times` lie in [start, end]; NaN when there are none.
pub fn time_mean(times: &[f64], values: &[f64], [start, end]: [f64; 2]) -> f64 {
    let (sum, count) = times
        .iter()
        .zip(values)
        .filter(|(t, v)| **t >= start && **t <= end && v.is_finite())
        .fold((0.0, 0), |(sum, count), (_, v)| (sum + v, count + 1));
    sum / count as f64
}

/// Phase average of `values` over the periods from `start` (s) on: the mean of the finite
/// samples in each of `bins` equal bins of the phase `((t - start) mod period) / period`; NaN
/// for a bin without samples.
pub fn phase_average(
    times: &[f64],
    values: &[f64],
    period: f64,
    start: f64,
    bins: usize,
) -> Vec<f64> {
    let mut sums = vec![(0.0, 0usize); bins];
    for (t, v) in times.iter().zip(values) {
        if *t < start || !v.is_finite() {
            continue;
        }
        let phase = ((t - start) / period).fract();
        let bin = ((phase * bins as f64) as usize).min(bins - 1);
        sums[bin].0 += v;
        sums[bin].1 += 1;
    }
    sums.iter()
        .map(|(sum, count)| sum / *count as f64)
        .collect()
}

/// Least-squares fit of `y = coefficient x^exponent` in log-log to the pairs with x > 0 and
/// y > 0: `Some((coefficient, exponent))`, or None with fewer than two distinct x.
pub fn power_law_fit(x: &[f64], y: &[f64]) -> Option<(f64, f64)> {
    let logs: Vec<(f64, f64)> = x
        .iter()
        .zip(y)
        .filter(|(x, y)| **x > 0.0 && **y > 0.0 && x.is_finite() && y.is_finite())
        .map(|(x, y)| (x.ln(), y.ln()))
        .collect();
    let count = logs.len() as f64;
    let mean_x = logs.iter().map(|(x, _)| x).sum::<f64>() / count;
    let mean_y = logs.iter().map(|(_, y)| y).sum::<f64>() / count;
    let spread: f64 = logs.iter().map(|(x, _)| (x - mean_x).powi(2)).sum();
    if logs.len() < 2 || spread <= 0.0 {
        return None;
    }
    let covariance: f64 = logs.iter().map(|(x, y)| (x - mean_x) * (y - mean_y)).sum();
    let exponent = covariance / spread;
    Some(((mean_y - exponent * mean_x).exp(), exponent))
}

/// Still-bed levels (m) of one wave period.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PeriodLevels {
    /// Mean level at the flow reversals (zero crossings of the free stream, interpolated).
    pub reversal: f64,
    /// Level at the largest and at the smallest free-stream velocity of the period.
    pub crest: f64,
    pub trough: f64,
    /// Times (s) of the crest and the trough samples.
    pub crest_time: f64,
    pub trough_time: f64,
}

impl PeriodLevels {
    /// Erosion depth at the crest, d_c = z_b(reversal) - z_b(crest) (m).
    pub fn crest_erosion(&self) -> f64 {
        self.reversal - self.crest
    }

    /// Erosion depth at the trough (m).
    pub fn trough_erosion(&self) -> f64 {
        self.reversal - self.trough
    }
}

/// The still-bed levels of every full period after `start` (s), from output samples of the
/// still-bed level and the free stream at `times`.
pub fn period_levels(
    times: &[f64],
    still_bed: &[f64],
    free_stream: &[f64],
    period: f64,
    start: f64,
) -> Vec<PeriodLevels> {
    let mut levels = Vec::new();
    let mut begin = start;
    while begin + period <= times.last().copied().unwrap_or(f64::NEG_INFINITY) + 1e-9 {
        let inside: Vec<usize> = (0..times.len())
            .filter(|&i| times[i] >= begin - 1e-9 && times[i] <= begin + period + 1e-9)
            .collect();
        let by_velocity = |a: &usize, b: &usize| free_stream[*a].total_cmp(&free_stream[*b]);
        let crest = inside.iter().copied().max_by(by_velocity);
        let trough = inside.iter().copied().min_by(by_velocity);
        let reversals: Vec<f64> = inside
            .windows(2)
            .filter(|pair| (free_stream[pair[0]] > 0.0) != (free_stream[pair[1]] > 0.0))
            .map(|pair| {
                let (a, b) = (pair[0], pair[1]);
                let weight = free_stream[a] / (free_stream[a] - free_stream[b]);
                still_bed[a] + weight * (still_bed[b] - still_bed[a])
            })
            .collect();
        if let (Some(crest), Some(trough), false) = (crest, trough, reversals.is_empty()) {
            levels.push(PeriodLevels {
                reversal: reversals.iter().sum::<f64>() / reversals.len() as f64,
                crest: still_bed[crest],
                trough: still_bed[trough],
                crest_time: times[crest],
                trough_time: times[trough],
            });
        }
        begin += period;
    }
    levels
}

/// How far a model value may lie from the measured one.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Tolerance {
    /// |model - measured| <= fraction |measured|.
    Relative(f64),
    /// |model - measured| <= this, in the check's unit.
    Absolute(f64),
    /// Within the relative or the absolute bound, whichever is wider.
    RelativeOrAbsolute { relative: f64, absolute: f64 },
    /// Same sign as the measurement and within the relative bound.
    SignAndRelative(f64),
    /// Inside the band [low, high] widened by the fraction `margin` on both sides (a value
    /// between two formulae).
    Band { low: f64, high: f64, margin: f64 },
}

impl Tolerance {
    pub fn passes(&self, measured: f64, model: f64) -> bool {
        let error = (model - measured).abs();
        if !model.is_finite() {
            return false;
        }
        match *self {
            Tolerance::Relative(fraction) => error <= fraction * measured.abs(),
            Tolerance::Absolute(bound) => error <= bound,
            Tolerance::RelativeOrAbsolute { relative, absolute } => {
                error <= (relative * measured.abs()).max(absolute)
            }
            Tolerance::SignAndRelative(fraction) => {
                model.signum() == measured.signum() && error <= fraction * measured.abs()
            }
            Tolerance::Band { low, high, margin } => {
                model >= (1.0 - margin) * low && model <= (1.0 + margin) * high
            }
        }
    }

    /// In words, with the check's `unit`.
    pub fn describe(&self, unit: &str) -> String {
        let unit = if unit.is_empty() {
            String::new()
        } else {
            format!(" {unit}")
        };
        match *self {
            Tolerance::Relative(fraction) => format!("within {:.0} %", 100.0 * fraction),
            Tolerance::Absolute(bound) => format!("within {bound}{unit}"),
            Tolerance::RelativeOrAbsolute { relative, absolute } => {
                format!("within {:.0} % or {absolute}{unit}", 100.0 * relative)
            }
            Tolerance::SignAndRelative(fraction) => {
                format!("right sign and within {:.0} %", 100.0 * fraction)
            }
            Tolerance::Band { low, high, margin } => format!(
                "within {low:.3}-{high:.3}{unit} widened by {:.0} %",
                100.0 * margin
            ),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crossings_and_interpolation_on_a_linear_profile() {
        let z: Vec<f64> = (0..11).map(|k| k as f64).collect();
        let phi: Vec<f64> = z.iter().map(|z| (0.6 - 0.06 * z).max(0.0)).collect();
        assert!((highest_crossing(&z, &phi, 0.08) - 26.0 / 3.0).abs() < 1e-12);
        assert!((interpolate(&z, &phi, 2.5) - 0.45).abs() < 1e-15);
        assert!(interpolate(&z, &phi, 11.0).is_nan());
        assert!(highest_crossing(&z, &phi, 0.7).is_nan());
        // A second, lower excursion through the level does not count: the highest one does.
        let mut bumpy = phi.clone();
        bumpy[1] = 0.05;
        assert!((highest_crossing(&z, &bumpy, 0.08) - 26.0 / 3.0).abs() < 1e-12);
    }

    #[test]
    fn the_still_bed_is_where_the_grains_start_to_move() {
        // At rest up to z = 4, then u = z - 4 up to 14: 5 % of 10 is reached at z = 4.5.
        let z: Vec<f64> = (0..15).map(|k| k as f64).collect();
        let mut u: Vec<f64> = z.iter().map(|z| (z - 4.0).max(0.0)).collect();
        u.push(f64::NAN);
        let mut z_long = z.clone();
        z_long.push(15.0);
        assert!((still_bed_level(&z_long, &u, largest(&u)) - 4.5).abs() < 1e-12);
        assert!((still_bed_level(&z_long, &u, 20.0) - 5.0).abs() < 1e-12);
    }

    #[test]
    fn rms_and_means_match_hand_values() {
        let z = [0.0, 1.0, 2.0, 3.0];
        let (rms, count) = rms_difference(
            &z,
            &[1.0, 1.0, 1.0, 1.0],
            &z,
            &[1.0, 2.0, 1.0, 4.0],
            [0.5, 3.0],
        );
        assert_eq!(count, 3);
        assert!((rms - (10.0_f64 / 3.0).sqrt()).abs() < 1e-15);
        let mean = time_mean(
            &[0.0, 1.0, 2.0, 3.0],
            &[5.0, f64::NAN, 1.0, 3.0],
            [1.0, 3.0],
        );
        assert_eq!(mean, 2.0);
    }

    #[test]
    fn erosion_depth_of_a_bed_that_breathes_with_the_flow() {
        // U = sin(2 pi t / T), z_b = -0.002 |U| at the crest and -0.001 |U| at the trough:
        // reversal 0, so d_c = 0.002 at the crest and 0.001 at the trough in every period.
        let period = 2.0;
        let times: Vec<f64> = (0..=4000).map(|k| k as f64 * 0.002).collect();
        let free_stream: Vec<f64> = times
            .iter()
            .map(|t| (std::f64::consts::TAU * t / period).sin())
            .collect();
        let still_bed: Vec<f64> = free_stream
            .iter()
            .map(|&u| if u > 0.0 { -0.002 * u } else { 0.001 * u })
            .collect();
        let levels = period_levels(&times, &still_bed, &free_stream, period, 1.0);
        assert_eq!(levels.len(), 3);
        for level in levels {
            assert!((level.crest_erosion() - 0.002).abs() < 1e-6, "{level:?}");
            assert!((level.trough_erosion() - 0.001).abs() < 1e-6, "{level:?}");
            assert!(((level.crest_time / period).fract() - 0.25).abs() < 1e-3);
        }
    }

    #[test]
    fn tolerances_pass_and_fail_where_they_should() {
        assert!(Tolerance::Relative(0.3).passes(5.1, 6.5));
        assert!(!Tolerance::Relative(0.3).passes(5.1, 0.2));
        assert!(
            Tolerance::RelativeOrAbsolute {
                relative: 0.3,
                absolute: 0.5
            }
            .passes(1.0, 1.45)
        );
        assert!(
            !Tolerance::RelativeOrAbsolute {
                relative: 0.3,
                absolute: 0.5
            }
            .passes(1.0, 1.55)
        );
        assert!(!Tolerance::SignAndRelative(0.3).passes(38.9, -38.9));
        assert!(Tolerance::SignAndRelative(0.3).passes(38.9, 45.0));
        assert!(!Tolerance::Absolute(6e-3).passes(0.0164, f64::NAN));
        let band = Tolerance::Band {
            low: 2.0,
            high: 4.0,
            margin: 0.3,
        };
        assert!(band.passes(3.0, 1.5) && band.passes(3.0, 5.1));
        assert!(!band.passes(3.0, 1.3) && !band.passes(3.0, 5.3));
    }

    #[test]
    fn the_phase_average_bins_the_periods_after_the_start() {
        // A value that is the phase bin's index plus 10 times the period's: every bin of the
        // periods 1 and 2 (from start = 1 period) averages to its index + 15.
        let period = 2.0;
        let times: Vec<f64> = (0..600).map(|k| (k as f64 + 0.5) * 0.01).collect();
        let values: Vec<f64> = times
            .iter()
            .map(|t| ((t % period) / period * 4.0).floor() + 10.0 * (t / period).floor())
            .collect();
        let average = phase_average(&times, &values, period, period, 4);
        for (bin, value) in average.iter().enumerate() {
            assert!(
                (value - (bin as f64 + 15.0)).abs() < 1e-12,
                "{bin}: {value}"
            );
        }
        assert!(phase_average(&times, &values, period, 10.0, 4)[0].is_nan());
    }

    #[test]
    fn a_power_law_is_recovered_from_its_samples() {
        let x: Vec<f64> = (1..40).map(|k| 0.1 * k as f64).collect();
        let y: Vec<f64> = x.iter().map(|x| 8.7 * x.powf(1.53)).collect();
        let (coefficient, exponent) = power_law_fit(&x, &y).unwrap();
        assert!((coefficient - 8.7).abs() < 1e-10 && (exponent - 1.53).abs() < 1e-12);
        // Pairs with a zero or negative side are left out; one distinct x fits nothing.
        let (with_zeros, _) = power_law_fit(&[0.0, 1.0, 2.0, 3.0], &[5.0, 2.0, 8.0, -1.0]).unwrap();
        assert!((with_zeros - 2.0).abs() < 1e-12);
        assert!(power_law_fit(&[1.0, 1.0], &[2.0, 3.0]).is_none());
        assert!(power_law_fit(&[], &[]).is_none());
    }
}
