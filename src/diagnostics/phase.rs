//! Diagnostics of periodic (wave) forcing of period T (docs/theory.md §4): profiles averaged over
//! phase bins after a spin-up, and per period the net transport rate and the phase lag of the
//! transport rate behind the free stream.
//!
//! ```text
//! <q_s>        = (1/T) int_period q_s dt                                   net transport (m^2/s)
//! lag          = arg(Q1) - arg(U1),   X1 = int_period X(t) exp(i w t) dt   first harmonics (rad)
//! ```
//!
//! For a quasi-steady response q_s ~ |U| U the lag is zero; sediment that stays in suspension
//! after the flow reverses makes it positive (q_s lags).
//!
//! The concentration answers the flow's magnitude, twice per period, so its lag at each height
//! is taken from the second harmonics: `lag_c(z) = [arg(C2(z)) - arg(S2)] / 2` with
//! `C2 = sum c(z, t) exp(2 i w t)` and `S2 = sum U0(t)^2 exp(2 i w t)` over the outputs after the
//! spin-up (degrees of the wave period; positive: c peaks after |U0|).

use serde::{Deserialize, Serialize};
use std::f64::consts::TAU;

/// Phase-binned sums of profiles: bin b covers phases [b, b + 1) / bins of the period.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct PhaseAverager {
    pub period: f64,
    pub bins: usize,
    /// Time (s) after which samples count.
    pub start: f64,
    /// `sums[bin][variable][layer]`
    sums: Vec<Vec<Vec<f64>>>,
    counts: Vec<usize>,
}

impl PhaseAverager {
    pub fn new(period: f64, bins: usize, start: f64) -> PhaseAverager {
        PhaseAverager {
            period,
            bins,
            start,
            sums: vec![Vec::new(); bins],
            counts: vec![0; bins],
        }
    }

    /// The phase bin of time t.
    pub fn bin(&self, time: f64) -> usize {
        let phase = (time / self.period).rem_euclid(1.0);
        ((phase * self.bins as f64) as usize).min(self.bins - 1)
    }

    /// Add the profiles `rows` (one per variable) sampled at `time`; ignored before the start.
    pub fn add(&mut self, time: f64, rows: &[&[f64]]) {
        if time < self.start {
            return;
        }
        let bin = self.bin(time);
        let sums = &mut self.sums[bin];
        if sums.is_empty() {
            *sums = rows.iter().map(|row| vec![0.0; row.len()]).collect();
        }
        for (sum, row) in sums.iter_mut().zip(rows) {
            for (s, value) in sum.iter_mut().zip(row.iter()) {
                *s += value;
            }
        }
        self.counts[bin] += 1;
    }

    /// Centre phase of each bin, in degrees.
    pub fn phases(&self) -> Vec<f64> {
        (0..self.bins)
            .map(|b| (b as f64 + 0.5) * 360.0 / self.bins as f64)
            .collect()
    }

    /// Averages `[variable][bin][layer]`; NaN in bins without samples.
    pub fn averages(&self, variables: usize, layers: usize) -> Vec<Vec<Vec<f64>>> {
        (0..variables)
            .map(|v| {
                (0..self.bins)
                    .map(|b| match (self.counts[b], self.sums[b].get(v)) {
                        (0, _) | (_, None) => vec![f64::NAN; layers],
                        (count, Some(sum)) => sum.iter().map(|s| s / count as f64).collect(),
                    })
                    .collect()
            })
            .collect()
    }

    /// The number of variables of the samples so far (0 before the first).
    pub fn variables(&self) -> usize {
        self.sums.iter().map(Vec::len).max().unwrap_or(0)
    }

    /// Samples so far.
    pub fn samples(&self) -> usize {
        self.counts.iter().sum()
    }
}

/// What one completed period gives.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PeriodSummary {
    /// Index of the period (0 = the first).
    pub index: u64,
    /// Net transport rate <q_s> (m^2/s).
    pub net_transport: f64,
    /// Phase lag of q_s's first harmonic behind the free stream's (degrees, in (-180, 180]).
    pub transport_lag_degrees: f64,
    /// Largest sheet-layer thickness and erosion depth seen at the outputs of the period (m).
    pub max_thickness: f64,
    pub max_erosion: f64,
}

/// Integrals over the current period, fed every fluid step.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct PeriodIntegrals {
    pub period: f64,
    index: u64,
    transport: f64,
    transport_harmonic: [f64; 2],
    stream_harmonic: [f64; 2],
    max_thickness: f64,
    max_erosion: f64,
}

impl PeriodIntegrals {
    pub fn new(period: f64) -> PeriodIntegrals {
        PeriodIntegrals {
            period,
            index: 0,
            transport: 0.0,
            transport_harmonic: [0.0; 2],
            stream_harmonic: [0.0; 2],
            max_thickness: f64::NAN,
            max_erosion: f64::NAN,
        }
    }

    /// Add the step from `time - dt` to `time` with the transport rate and free stream at its
    /// midpoint `(q_s, u0)`; returns the summary when the step closes a period. A step is
    /// booked whole to the period its midpoint falls in.
    pub fn step(
        &mut self,
        time: f64,
        dt: f64,
        transport: f64,
        free_stream: f64,
    ) -> Option<PeriodSummary> {
        let middle = time - 0.5 * dt;
        let angle = TAU * middle / self.period;
        self.transport += transport * dt;
        self.transport_harmonic[0] += transport * angle.cos() * dt;
        self.transport_harmonic[1] += transport * angle.sin() * dt;
        self.stream_harmonic[0] += free_stream * angle.cos() * dt;
        self.stream_harmonic[1] += free_stream * angle.sin() * dt;
        let end = (self.index + 1) as f64 * self.period;
        if time < end * (1.0 - 1e-12) {
            return None;
        }
        let phase = |h: [f64; 2]| h[1].atan2(h[0]);
        let mut lag = (phase(self.transport_harmonic) - phase(self.stream_harmonic)).to_degrees();
        if lag <= -180.0 {
            lag += 360.0;
        } else if lag > 180.0 {
            lag -= 360.0;
        }
        let summary = PeriodSummary {
            index: self.index,
            net_transport: self.transport / self.period,
            transport_lag_degrees: lag,
            max_thickness: self.max_thickness,
            max_erosion: self.max_erosion,
        };
        *self = PeriodIntegrals {
            index: self.index + 1,
            ..PeriodIntegrals::new(self.period)
        };
        Some(summary)
    }

    /// Note the sheet-layer thickness and erosion depth of an output inside the period.
    pub fn observe_levels(&mut self, thickness: f64, erosion: f64) {
        self.max_thickness = self.max_thickness.max(thickness);
        self.max_erosion = self.max_erosion.max(erosion);
    }
}

/// Second-harmonic sums of the concentration profile and of U0^2, for the lag of c(z).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct ConcentrationLag {
    pub period: f64,
    pub start: f64,
    concentration: Vec<[f64; 2]>,
    mean: Vec<f64>,
    stream: [f64; 2],
    samples: usize,
}

impl ConcentrationLag {
    pub fn new(period: f64, start: f64) -> ConcentrationLag {
        ConcentrationLag {
            period,
            start,
            concentration: Vec::new(),
            mean: Vec::new(),
            stream: [0.0; 2],
            samples: 0,
        }
    }

    /// Add the concentration profile `c` and the free stream `u0` at `time` (outputs are
    /// assumed evenly spaced); ignored before the start.
    pub fn add(&mut self, time: f64, concentration: &[f64], free_stream: f64) {
        if time < self.start {
            return;
        }
        if self.concentration.is_empty() {
            self.concentration = vec![[0.0; 2]; concentration.len()];
            self.mean = vec![0.0; concentration.len()];
        }
        let angle = 2.0 * TAU * time / self.period;
        let (cos, sin) = (angle.cos(), angle.sin());
        for ((sum, mean), c) in self
            .concentration
            .iter_mut()
            .zip(&mut self.mean)
            .zip(concentration)
        {
            sum[0] += c * cos;
            sum[1] += c * sin;
            *mean += c;
        }
        let square = free_stream * free_stream;
        self.stream[0] += square * cos;
        self.stream[1] += square * sin;
        self.samples += 1;
    }

    /// Per layer: the mean concentration and its lag behind |U0| (degrees of the period,
    /// in (-90, 90]); NaN where there are no grains.
    pub fn lags(&self) -> Vec<(f64, f64)> {
        let stream = self.stream[1].atan2(self.stream[0]);
        self.concentration
            .iter()
            .zip(&self.mean)
            .map(|(sum, mean)| {
                let mut lag = (sum[1].atan2(sum[0]) - stream).to_degrees();
                while lag <= -180.0 {
                    lag += 360.0;
                }
                while lag > 180.0 {
                    lag -= 360.0;
                }
                let mean = mean / self.samples as f64;
                (mean, if mean > 1e-9 { 0.5 * lag } else { f64::NAN })
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn net_transport_and_lag_of_a_synthetic_response() {
        // q_s = 1e-5 + 4e-5 cos(w t - 30 deg), U0 = cos(w t): net 1e-5, lag +30 degrees.
        let period = 5.0;
        let mut integrals = PeriodIntegrals::new(period);
        let dt = period / 1000.0;
        let mut summaries = Vec::new();
        for step in 1..=2000 {
            let time = step as f64 * dt;
            let angle = TAU * (time - 0.5 * dt) / period;
            let q = 1e-5 + 4e-5 * (angle - 30f64.to_radians()).cos();
            if step == 700 {
                integrals.observe_levels(2e-3, 1e-3);
            }
            if let Some(summary) = integrals.step(time, dt, q, angle.cos()) {
                summaries.push(summary);
            }
        }
        assert_eq!(summaries.len(), 2);
        for summary in &summaries {
            assert!((summary.net_transport - 1e-5).abs() < 1e-15, "{summary:?}");
            assert!(
                (summary.transport_lag_degrees - 30.0).abs() < 1e-9,
                "{summary:?}"
            );
        }
        assert_eq!(summaries[0].max_thickness, 2e-3);
        assert!(summaries[1].max_thickness.is_nan());
    }

    #[test]
    fn the_concentration_lag_is_recovered_from_a_synthetic_response() {
        // U0 = cos(w t); c = 0.1 + 0.05 cos(2 (w t - 20 deg)) peaks 20 degrees after |U0|.
        let period = 4.0;
        let mut lag = ConcentrationLag::new(period, 4.0);
        for i in 0..400 {
            let time = i as f64 * 0.02;
            let phase = TAU * time / period;
            let c = 0.1 + 0.05 * (2.0 * (phase - 20f64.to_radians())).cos();
            lag.add(time, &[c, 0.0], phase.cos());
        }
        let lags = lag.lags();
        assert!((lags[0].0 - 0.1).abs() < 1e-12, "{lags:?}");
        assert!((lags[0].1 - 20.0).abs() < 1e-9, "{lags:?}");
    }

    #[test]
    fn phase_bins_average_samples_of_the_same_phase() {
        let mut averager = PhaseAverager::new(2.0, 4, 2.0);
        averager.add(1.0, &[&[100.0]]); // before the spin-up ends: ignored
        averager.add(2.1, &[&[1.0]]); // phase 0.05 -> bin 0
        averager.add(4.2, &[&[3.0]]); // phase 0.1 -> bin 0
        averager.add(3.1, &[&[5.0]]); // phase 0.55 -> bin 2
        let averages = averager.averages(1, 1);
        assert_eq!(averages[0][0], vec![2.0]);
        assert_eq!(averages[0][2], vec![5.0]);
        assert!(averages[0][1][0].is_nan());
        assert_eq!(averager.samples(), 3);
        assert_eq!(averager.phases(), vec![45.0, 135.0, 225.0, 315.0]);
    }
}
