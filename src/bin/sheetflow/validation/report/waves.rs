//! The checks and figures of an oscillatory run: a tunnel row's net transport per period, the
//! erosion depth and sheet thickness at crest and trough, the phase figure.

use super::*;
use sheetflow::formulae::oscillatory::ribberink_wave_rate;

/// Period of an oscillatory case (s).
pub(super) fn period_of(case: &ValidationCase) -> Result<f64, String> {
    match case.column.drive {
        Drive::Oscillatory { period, .. } => Ok(period),
        _ => Err(format!("{} is not an oscillatory case", case.name)),
    }
}

/// The grain profiles of a run's outputs (profiles.nc, time-major, layers at `z`) and the free
/// stream (m/s) at their times.
pub(super) struct OutputProfiles {
    pub(super) times: Vec<f64>,
    pub(super) z: Vec<f64>,
    pub(super) concentration: Vec<f64>,
    pub(super) velocity: Vec<f64>,
    pub(super) free_stream: Vec<f64>,
}

/// The bed levels of the compared periods, grains moving above a given speed, with the
/// outputs' times and their still-bed and sheet-top levels (m).
pub(super) struct WaveLevels {
    periods: Vec<PeriodLevels>,
    times: Vec<f64>,
    still_bed: Vec<f64>,
    sheet_top: Vec<f64>,
}

impl OutputProfiles {
    /// The levels of every output with grains moving above `moving` (m/s), and the periods of
    /// length `period` (s) after the first.
    fn levels(&self, period: f64, moving: f64) -> WaveLevels {
        let layers = self.z.len();
        let (still_bed, sheet_top): (Vec<f64>, Vec<f64>) = (0..self.times.len())
            .map(|row| {
                let rows = row * layers..(row + 1) * layers;
                let profiles = GrainProfiles {
                    concentration: self.concentration[rows.clone()].to_vec(),
                    velocity: self.velocity[rows].to_vec(),
                    ..GrainProfiles::default()
                };
                let levels = sediment::sheet_levels_moving_above(&self.z, &profiles, moving);
                (levels.still_bed, levels.sheet_top)
            })
            .unzip();
        WaveLevels {
            periods: metrics::period_levels(
                &self.times,
                &still_bed,
                &self.free_stream,
                period,
                period,
            ),
            times: self.times.clone(),
            still_bed,
            sheet_top,
        }
    }
}

/// Mean crest erosion depth (m) of the compared periods.
pub(super) fn mean_crest_erosion(periods: &[PeriodLevels]) -> f64 {
    periods.iter().map(PeriodLevels::crest_erosion).sum::<f64>() / periods.len() as f64
}

/// A note on how d_c depends on the speed that counts as moving: at 0.5 and 2 cm/s, and with the
/// series' still bed (5 % of each profile's largest grain speed).
pub(super) fn erosion_sensitivity(
    run: &Run,
    profiles: &OutputProfiles,
    period: f64,
) -> Result<String, String> {
    let mut parts = Vec::new();
    for speed in [0.005, 0.02] {
        let levels = profiles.levels(period, speed);
        parts.push(format!(
            "{:.2} mm with {:.1} cm/s",
            mean_crest_erosion(&levels.periods) * 1e3,
            speed * 100.0
        ));
    }
    let series = metrics::period_levels(
        &run.column("time")?,
        &run.column("still_bed")?,
        &run.column("u_free_stream")?,
        period,
        period,
    );
    Ok(format!(
        "mean crest erosion depth with another speed for moving grains (the checks take {:.0} cm/s at every phase): {}; {:.2} mm with the series' still bed (5 % of each profile's largest grain speed, 0.5 mm/s at flow reversal)",
        metrics::VISIBLE_MOTION_SPEED * 100.0,
        parts.join(", "),
        mean_crest_erosion(&series) * 1e3
    ))
}

pub(super) fn tunnel(
    case: &ValidationCase,
    [closed_1dv, open_1dv]: [f64; 2],
    run: &Run,
    evaluation: &mut Evaluation,
) -> Result<(), String> {
    let period = period_of(case)?;
    let periods = read_table(&run.directory.join("periods.csv"))?;
    let index = periods.numbers("period")?;
    let net = periods.numbers("net_q_s")?;
    let compared: Vec<(f64, f64)> = index
        .iter()
        .zip(&net)
        .filter(|(i, _)| **i >= 1.0)
        .map(|(i, q)| (*i, q * 1e6))
        .collect();
    for (i, q) in index.iter().zip(&net) {
        evaluation.notes.push(format!(
            "period {i:.0}{}: net transport {:+.2} x 1e-6 m^2/s",
            if *i < 1.0 { " (spin-up)" } else { "" },
            q * 1e6
        ));
    }
    let model = compared.iter().map(|(_, q)| q).sum::<f64>() / compared.len() as f64;
    if compared.len() < PERIODS {
        evaluation.notes.push(format!(
            "only {} of the {PERIODS} compared periods are complete",
            compared.len()
        ));
    }
    evaluation.notes.push(format!(
        "the source's 1DV model: {closed_1dv:+.1} (closed tunnel), {open_1dv:+.1} (with free-surface effects) x 1e-6 m^2/s"
    ));
    if let Ok(current) = run.column("u_current") {
        let times = run.column("time")?;
        evaluation.notes.push(format!(
            "held current under the lid: {:.4} m/s on average over the compared periods",
            metrics::time_mean(&times, &current, [period, run.end()])
        ));
    }
    let levels = run
        .output_profiles()?
        .levels(period, metrics::VISIBLE_MOTION_SPEED);
    levels_notes(run, &levels, evaluation)?;
    if let Ok(note) = transport_law_note(case, run, period) {
        evaluation.notes.push(note);
    }
    if let Some(check) = check(case, "net_transport") {
        evaluation.checks.push(CheckResult {
            reference_model: Some(closed_1dv),
            ..judge(check, check.measured, model)
        });
        let measured = check.measured;
        let last = compared.last().map_or(1.0, |(i, _)| *i);
        let line = |label: &str, value: f64| Series {
            label: label.to_string(),
            points: vec![(0.5, value), (last + 0.5, value)],
        };
        let plot = LinePlot {
            title: format!("{}: net transport per period", evaluation.name),
            x_label: "period".into(),
            y_label: "<q_s> (1e-6 m^2/s)".into(),
            series: vec![
                line("measured", measured),
                line("1DV closed (source)", closed_1dv),
                line("1DV open (source)", open_1dv),
            ],
            log_x: false,
            dots: false,
            measured: vec![Series {
                label: "sheetflow, per period".into(),
                points: compared,
            }],
        };
        write_figure(
            &run.directory,
            "validation_net_transport.png",
            &plot,
            evaluation,
        )?;
    }
    phase_figure(run, period, evaluation)
}

/// The bed stress and the transport law of a run's compared periods (after the first), from its
/// series: the phase-averaged bed Shields number at the crest and the trough against the same
/// ratio of the free stream's `u |u|` (the quasi-steady quadratic law's), the fits `Phi = m
/// |theta|^n` on the onshore and the offshore half-cycles, and the net Einstein number that
/// Ribberink's (1998) wave law gives from the run's own `theta(t)`.
#[derive(Clone, Copy, Debug)]
pub(super) struct TransportLaw {
    /// Largest and smallest phase-averaged bed Shields number (-).
    pub(super) crest_shields: f64,
    pub(super) trough_shields: f64,
    /// Largest over minus smallest phase-averaged `u |u|` of the free stream (-).
    pub(super) quadratic_ratio: f64,
    /// `(m, n)` of `Phi = m |theta|^n` where `theta > FIT_SHIELDS` and where
    /// `theta < -FIT_SHIELDS`; None with too few samples.
    pub(super) onshore_fit: Option<(f64, f64)>,
    pub(super) offshore_fit: Option<(f64, f64)>,
    /// Mean Einstein number of the samples, and of Ribberink's law on their theta (-).
    pub(super) mean_phi: f64,
    pub(super) ribberink_phi: f64,
}

/// The smallest |theta| the transport-law fits take: near flow reversal Phi is a few grains'
/// motion and its logarithm is noise.
const FIT_SHIELDS: f64 = 0.3;

/// The phase bins of the transport law's averages: 15 degrees, about three outputs each at 72
/// outputs a period.
const LAW_PHASE_BINS: usize = 24;

/// Ribberink's (1998) critical Shields number, as in the run summaries' formula table.
const RIBBERINK_CRITICAL: f64 = 0.05;

pub(super) fn transport_law(
    times: &[f64],
    theta: &[f64],
    phi: &[f64],
    free_stream: &[f64],
    period: f64,
) -> TransportLaw {
    let compared: Vec<usize> = (0..times.len())
        .filter(|&i| times[i] >= period && theta[i].is_finite() && phi[i].is_finite())
        .collect();
    let pick = |values: &[f64]| -> Vec<f64> { compared.iter().map(|&i| values[i]).collect() };
    let (times, theta, phi) = (pick(times), pick(theta), pick(phi));
    let quadratic: Vec<f64> = compared
        .iter()
        .map(|&i| free_stream[i] * free_stream[i].abs())
        .collect();
    let extremes = |values: &[f64]| {
        let average = metrics::phase_average(&times, values, period, period, LAW_PHASE_BINS);
        let finite = average.iter().copied().filter(|v| v.is_finite());
        (
            finite.clone().fold(f64::NEG_INFINITY, f64::max),
            finite.fold(f64::INFINITY, f64::min),
        )
    };
    let (crest_shields, trough_shields) = extremes(&theta);
    let (quadratic_crest, quadratic_trough) = extremes(&quadratic);
    let fit = |sign: f64| {
        let (x, y): (Vec<f64>, Vec<f64>) = theta
            .iter()
            .zip(&phi)
            .filter(|(theta, _)| sign * **theta > FIT_SHIELDS)
            .map(|(theta, phi)| (sign * theta, sign * phi))
            .unzip();
        metrics::power_law_fit(&x, &y)
    };
    let mean = |values: &[f64]| values.iter().sum::<f64>() / values.len() as f64;
    let ribberink: Vec<f64> = theta
        .iter()
        .map(|theta| ribberink_wave_rate(*theta, RIBBERINK_CRITICAL))
        .collect();
    TransportLaw {
        crest_shields,
        trough_shields,
        quadratic_ratio: quadratic_crest / -quadratic_trough,
        onshore_fit: fit(1.0),
        offshore_fit: fit(-1.0),
        mean_phi: mean(&phi),
        ribberink_phi: mean(&ribberink),
    }
}

/// The note of [`transport_law`] for a tunnel run, its Einstein numbers in 1e-6 m^2/s.
fn transport_law_note(case: &ValidationCase, run: &Run, period: f64) -> Result<String, String> {
    let law = transport_law(
        &run.column("time")?,
        &run.column("theta")?,
        &run.column("phi")?,
        &run.column("u_free_stream")?,
        period,
    );
    let scale = case.column.material.transport_scale() * 1e6;
    let fit = |fit: Option<(f64, f64)>| {
        fit.map_or("too few samples".to_string(), |(m, n)| {
            format!("Phi = {m:.2} |theta|^{n:.2}")
        })
    };
    Ok(format!(
        "bed stress and transport law over the compared periods: phase-averaged bed Shields number {:+.2} at the crest, {:+.2} at the trough (ratio {:.2}; the free stream's u|u| {:.2}, the quasi-steady quadratic law's); onshore {}, offshore {} (least squares where |theta| > {FIT_SHIELDS}); Ribberink's (1998) wave law on the run's own theta(t) (theta_cr {RIBBERINK_CRITICAL}; its theta' is a skin friction, the run's the total stress at the still bed) gives a net {:+.2}, the run's samples {:+.2} x 1e-6 m^2/s",
        law.crest_shields,
        law.trough_shields,
        law.crest_shields / -law.trough_shields,
        law.quadratic_ratio,
        fit(law.onshore_fit),
        fit(law.offshore_fit),
        law.ribberink_phi * scale,
        law.mean_phi * scale,
    ))
}

/// Notes on the still-bed levels, erosion depth and sheet thickness at crest and trough, and
/// the model's bed Shields number there (beside the source's theta_w, which is computed from a
/// friction factor, not measured).
pub(super) fn levels_notes(
    run: &Run,
    levels: &WaveLevels,
    evaluation: &mut Evaluation,
) -> Result<(), String> {
    let times = run.column("time")?;
    let thickness: Vec<f64> = levels
        .sheet_top
        .iter()
        .zip(&levels.still_bed)
        .map(|(top, bed)| top - bed)
        .collect();
    let shields = run.column("theta").ok();
    let at = |values: &[f64], t: f64| metrics::interpolate(&times, values, t);
    let at_output = |values: &[f64], t: f64| metrics::interpolate(&levels.times, values, t);
    for (k, level) in levels.periods.iter().enumerate() {
        let (crest, trough) = (level.crest_time, level.trough_time);
        let bed_shields = shields.as_ref().map_or(String::new(), |theta| {
            format!(
                "; bed Shields number {:.2} at the crest, {:.2} at the trough",
                at(theta, crest),
                at(theta, trough)
            )
        });
        evaluation.notes.push(format!(
            "period {}: erosion depth {:.2} mm at the crest, {:.2} mm at the trough; delta_s {:.2} mm at the crest, {:.2} mm at the trough{bed_shields}",
            k + 1,
            level.crest_erosion() * 1e3,
            level.trough_erosion() * 1e3,
            at_output(&thickness, crest) * 1e3,
            at_output(&thickness, trough) * 1e3
        ));
    }
    evaluation.notes.push(format!(
        "bed levels: grains moving faster than {:.0} cm/s (the same at every phase); delta_s per period from the still bed to the instantaneous c = 0.08",
        metrics::VISIBLE_MOTION_SPEED * 100.0
    ));
    if let Some(note) = crest_friction_note(run, levels) {
        evaluation.notes.push(note);
    }
    Ok(())
}

/// The grains' contact stress at the crest's still bed of each compared period, where
/// profiles.nc holds it (programs of 2026-12-25 on; None otherwise): tau_c and sigma_c
/// interpolated to the still bed at the crest's output, beside the series' bed stress there, and
/// the mobilised friction tau_c / sigma_c at which the bed yields (docs/theory.md §4).
fn crest_friction_note(run: &Run, levels: &WaveLevels) -> Option<String> {
    let [z, shear, normal] = run
        .profile_variables(["z", "contact_shear_stress", "contact_normal_stress"])
        .ok()?;
    let (times, bed_stress) = (run.column("time").ok()?, run.column("tau_bed").ok()?);
    let layers = z.len();
    let crests: Vec<[f64; 3]> = levels
        .periods
        .iter()
        .filter_map(|level| {
            let output = (0..levels.times.len()).min_by(|&a, &b| {
                let distance = |k: usize| (levels.times[k] - level.crest_time).abs();
                distance(a).total_cmp(&distance(b))
            })?;
            let rows = output * layers..(output + 1) * layers;
            let still_bed = levels.still_bed[output];
            Some([
                metrics::interpolate(&z, &shear[rows.clone()], still_bed),
                metrics::interpolate(&z, &normal[rows], still_bed),
                metrics::interpolate(&times, &bed_stress, level.crest_time),
            ])
        })
        .collect();
    if crests.is_empty() {
        return None;
    }
    let mean = |index: usize| crests.iter().map(|c| c[index]).sum::<f64>() / crests.len() as f64;
    let frictions: Vec<String> = crests
        .iter()
        .map(|[shear, normal, _]| format!("{:.2}", shear / normal))
        .collect();
    Some(format!(
        "crest contact stress at the still bed: tau_c {:.2} Pa (the bed stress tau_bed {:.2} Pa), sigma_c {:.2} Pa; mobilised friction tau_c / sigma_c {:.2} (per period {})",
        mean(0),
        mean(2),
        mean(1),
        mean(0) / mean(1),
        frictions.join(", ")
    ))
}

/// Phase-averaged q_s(t) beside the free stream, over the periods after the first. U0 is
/// drawn times a round factor ([`round_scale`]) that brings its peak to about q_s's, so both
/// curves show on one axis; the legend says the factor.
pub(super) fn phase_figure(
    run: &Run,
    period: f64,
    evaluation: &mut Evaluation,
) -> Result<(), String> {
    let times = run.column("time")?;
    let transport = run.column("q_s")?;
    let free_stream = run.column("u_free_stream")?;
    let bins = 24;
    let mut sums = vec![[0.0; 3]; bins];
    for ((t, q), u) in times.iter().zip(&transport).zip(&free_stream) {
        if *t < period || !q.is_finite() {
            continue;
        }
        let bin = (((t / period).fract() * bins as f64) as usize).min(bins - 1);
        sums[bin][0] += q;
        sums[bin][1] += u;
        sums[bin][2] += 1.0;
    }
    let phase = |b: usize| 360.0 * (b as f64 + 0.5) / bins as f64;
    let averages = |field: usize, factor: f64| -> Vec<(f64, f64)> {
        (0..bins)
            .filter(|&b| sums[b][2] > 0.0)
            .map(|b| (phase(b), factor * sums[b][field] / sums[b][2]))
            .collect()
    };
    let transport = averages(0, 1e5);
    let mut free_stream = averages(1, 1.0);
    let largest = |points: &[(f64, f64)]| points.iter().fold(0.0_f64, |m, p| m.max(p.1.abs()));
    let scale = round_scale(largest(&transport) / largest(&free_stream));
    for point in &mut free_stream {
        point.1 *= scale;
    }
    let plot = LinePlot {
        title: format!("{}: phase-averaged transport", evaluation.name),
        x_label: "phase (degrees from the start)".into(),
        y_label: format!("q_s (1e-5 m^2/s), U0 (m/s) x {scale}"),
        series: vec![
            Series {
                label: "q_s (1e-5 m^2/s)".into(),
                points: transport,
            },
            Series {
                label: format!("free stream U0 (m/s) x {scale}"),
                points: free_stream,
            },
        ],
        log_x: false,
        dots: false,
        measured: Vec::new(),
    };
    write_figure(&run.directory, "validation_phase.png", &plot, evaluation)
}

/// The largest of 1, 2 or 5 x 10^k that is at most `ratio` (1 when `ratio` is not a positive
/// number): a round factor that brings one curve to about the size of another on one axis.
pub(super) fn round_scale(ratio: f64) -> f64 {
    if !(ratio.is_finite() && ratio > 0.0) {
        return 1.0;
    }
    let mut decade = 10f64.powf(ratio.log10().floor());
    if ratio >= 10.0 * decade {
        // log10 of an exact power of ten may round just below it.
        decade *= 10.0;
    }
    let mantissa = if ratio >= 5.0 * decade {
        5.0
    } else if ratio >= 2.0 * decade {
        2.0
    } else {
        1.0
    };
    mantissa * decade
}

pub(super) fn erosion(
    case: &ValidationCase,
    run: &Run,
    evaluation: &mut Evaluation,
) -> Result<(), String> {
    let period = period_of(case)?;
    let profiles = run.output_profiles()?;
    let wave = profiles.levels(period, metrics::VISIBLE_MOTION_SPEED);
    levels_notes(run, &wave, evaluation)?;
    evaluation
        .notes
        .push(erosion_sensitivity(run, &profiles, period)?);
    let levels = &wave.periods;
    let erosion = mean_crest_erosion(levels) * 1e3;
    if let Some(check) = check(case, "erosion_depth") {
        evaluation
            .checks
            .push(judge(check, check.measured, erosion));
    }
    if let Some(check) = check(case, "sheet_thickness") {
        let (z, c) = run.mean_profile("c", [period, run.end()])?;
        let top = metrics::highest_crossing(
            &z,
            &c,
            sheetflow::diagnostics::sediment::SHEET_TOP_CONCENTRATION,
        );
        let crest_bed = levels.iter().map(|level| level.crest).sum::<f64>() / levels.len() as f64;
        evaluation.notes.push(format!(
            "time-mean c = 0.08 at z = {:.2} mm; still bed at the crest z = {:.2} mm",
            top * 1e3,
            crest_bed * 1e3
        ));
        evaluation
            .checks
            .push(judge(check, check.measured, (top - crest_bed) * 1e3));
    }
    phase_figure(run, period, evaluation)
}
