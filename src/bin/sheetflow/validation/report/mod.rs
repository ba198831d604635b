//! Comparing a finished run with its measurements: the checks and the overlay figures
//! (`plots/validation_*.png`); `summary` writes them out.
//!
//! Averaging windows: a steady run is averaged over its second half; an oscillatory run over
//! the periods after the first (spin-up).

use std::path::{Path, PathBuf};

use serde::{Deserialize, Deserializer, Serialize};

use super::data::{self, Table};
use super::metrics::{self, PeriodLevels};
use super::profiles::{self, FineProfiles};
use super::recipe::{Drive, PERIODS};
use super::{Check, Kind, MovingReference, ProfileReference, ValidationCase};
use sheetflow::diagnostics::sediment::{self, GrainProfiles};
use sheetflow::fluid::turbulence::{TurbulenceConstants, column_eddy_viscosities};
use sheetflow::output::plot::{LinePlot, Series};
use sheetflow::output::write_atomic;

mod steady;
mod waves;

use steady::*;
use waves::*;

/// Slab height of the grain-resolved profiles, in grain diameters.
pub const PROFILE_SLAB_GRAINS: f64 = 0.25;

/// One judged check.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct CheckResult {
    pub key: String,
    pub what: String,
    pub unit: String,
    #[serde(deserialize_with = "number")]
    pub measured: f64,
    #[serde(deserialize_with = "number")]
    pub model: f64,
    /// (model - measured) / |measured|; NaN for a measured 0.
    #[serde(deserialize_with = "number")]
    pub relative_error: f64,
    pub tolerance: String,
    pub pass: bool,
    /// The value the source's own model gives for the check, where it states one (a tunnel
    /// row's 1DV model of a closed tunnel, Kranenburg et al. 2013), for the summary figure;
    /// None in a summary written before 2026-12-24.
    #[serde(default)]
    pub reference_model: Option<f64>,
}

/// A run set beside its measurements.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Evaluation {
    pub name: String,
    pub title: String,
    pub reference: String,
    pub conditions: Vec<String>,
    pub checks: Vec<CheckResult>,
    /// Further numbers and findings, one per line.
    pub notes: Vec<String>,
    pub grains: usize,
    #[serde(deserialize_with = "number")]
    pub simulated_seconds: f64,
    #[serde(deserialize_with = "number")]
    pub wall_seconds: f64,
    pub machine: String,
    pub program: String,
    /// The model's choices that the recipe leaves open to a variant: the turbulence closure
    /// and where a grain takes the fluid (empty in summaries written before 2026-12-24).
    #[serde(default)]
    pub model: String,
    /// Figures, relative to the run directory.
    pub figures: Vec<String>,
    /// Whether the run reached its end time.
    pub complete: bool,
    /// Whether this evaluation was carried over from an earlier `summary.json` because its run
    /// directory was not at hand (`validate --all --report`).
    #[serde(default)]
    pub carried: bool,
}

/// A number of a JSON file, where `null` stands for NaN (as serde_json writes NaN).
fn number<'de, D: Deserializer<'de>>(deserializer: D) -> Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(deserializer)?.unwrap_or(f64::NAN))
}

fn judge(check: &Check, measured: f64, model: f64) -> CheckResult {
    CheckResult {
        key: check.key.to_string(),
        what: check.what.clone(),
        unit: check.unit.to_string(),
        measured,
        model,
        relative_error: if measured == 0.0 {
            f64::NAN
        } else {
            (model - measured) / measured.abs()
        },
        tolerance: check.tolerance.describe(check.unit),
        pass: check.tolerance.passes(measured, model),
        reference_model: None,
    }
}

/// The CPU model and core count of this machine.
pub fn machine() -> String {
    let model = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|text| {
            text.lines()
                .find(|line| line.starts_with("model name"))
                .and_then(|line| line.split(':').nth(1))
                .map(|name| name.trim().to_string())
        })
        .unwrap_or_else(|| "unknown CPU".into());
    let cores = std::thread::available_parallelism().map_or(0, usize::from);
    let vector = if cfg!(target_arch = "x86_64") {
        if std::arch::is_x86_feature_detected!("avx512f") {
            ", AVX-512"
        } else if std::arch::is_x86_feature_detected!("avx2") {
            ", AVX2"
        } else {
            ""
        }
    } else {
        ""
    };
    format!("{model} ({cores} cores{vector})")
}

/// The closure, the fluid a grain sees, the collisions, the porosity rate, the k–ε closure's
/// bed length limit and the grains' sleep of a run's case, as its keys name them.
fn model_choices(case: &sheetflow::case::Case) -> String {
    let name = |value: serde_json::Value| value.as_str().unwrap_or("?").to_string();
    let closure = name(serde_json::to_value(case.fluid.turbulence).unwrap_or_default());
    let seen = case.coupling.as_ref().map_or("-".to_string(), |coupling| {
        name(serde_json::to_value(coupling.seen_fluid).unwrap_or_default())
    });
    let collisions = case.contact.as_ref().map_or("-".to_string(), |contact| {
        name(serde_json::to_value(contact.wet_collisions).unwrap_or_default())
    });
    let rate = case.coupling.as_ref().map_or("-".to_string(), |coupling| {
        name(serde_json::to_value(coupling.porosity_rate).unwrap_or_default())
    });
    let limit = case.fluid.bed_length_limit;
    let sleep = case
        .particles
        .as_ref()
        .is_some_and(|particles| particles.sleep);
    format!(
        "fluid.turbulence = {closure}, coupling.seen_fluid = {seen}, contact.wet_collisions = \
         {collisions}, coupling.porosity_rate = {rate}, fluid.bed_length_limit = {limit}, \
         particles.sleep = {sleep}"
    )
}

/// The program (version and commit) and threads of the run's invocations, from its
/// `provenance.toml`; this program where there is none.
fn run_program(run: &Path) -> String {
    let Ok(text) = std::fs::read_to_string(run.join("provenance.toml")) else {
        return sheetflow::PROGRAM.to_string();
    };
    let value = |line: &str, key: &str| {
        line.strip_prefix(key).map(|rest| {
            rest.trim_start_matches([' ', '='])
                .trim_matches('"')
                .to_string()
        })
    };
    let mut runs = Vec::new();
    let mut program = String::new();
    for line in text.lines() {
        if let Some(found) = value(line, "program") {
            program = found;
        } else if let Some(threads) = value(line, "threads") {
            runs.push(format!("{program}, {threads} thread(s)"));
        }
    }
    if runs.is_empty() {
        sheetflow::PROGRAM.to_string()
    } else {
        runs.join("; then ")
    }
}

fn read_table(path: &Path) -> Result<Table, String> {
    let text = std::fs::read_to_string(path)
        .map_err(|error| format!("cannot read {}: {error}", path.display()))?;
    Table::parse(&text, &path.display().to_string())
}

/// The run's outputs that every family reads.
struct Run {
    directory: PathBuf,
    series: Table,
    case: sheetflow::case::Case,
}

impl Run {
    fn open(directory: &Path) -> Result<Run, String> {
        let series = read_table(&directory.join("series.csv"))?;
        let case_path = directory.join("case.toml");
        let text = std::fs::read_to_string(&case_path)
            .map_err(|error| format!("cannot read {}: {error}", case_path.display()))?;
        let case = sheetflow::case::parse(&text, &[], &case_path.display().to_string())
            .map_err(|error| error.messages.join("; "))?;
        Ok(Run {
            directory: directory.to_path_buf(),
            series,
            case,
        })
    }

    fn column(&self, name: &str) -> Result<Vec<f64>, String> {
        self.series.numbers(name)
    }

    fn end(&self) -> f64 {
        self.column("time")
            .ok()
            .and_then(|times| times.last().copied())
            .unwrap_or(f64::NAN)
    }

    /// The run's grains, fixed ones included: those of its final state, or for a run that has
    /// not ended those of its settled bed (0 when neither file is there).
    fn grains(&self) -> usize {
        let settled = self
            .case
            .settle
            .as_ref()
            .map(|settle| settle.output.as_str());
        let count = |name: &str| {
            std::fs::read_to_string(self.directory.join(name))
                .ok()
                .map(|text| text.lines().count().saturating_sub(1))
        };
        count("particles_final.csv")
            .or_else(|| settled.and_then(count))
            .unwrap_or(0)
    }

    /// The variables `names` of profiles.nc, each as stored (time-major for profiles).
    fn profile_variables<const N: usize>(&self, names: [&str; N]) -> Result<[Vec<f64>; N], String> {
        let path = self.directory.join("profiles.nc");
        let mut file = netcdf3::FileReader::open(&path)
            .map_err(|error| format!("cannot open {}: {error:?}", path.display()))?;
        let mut values = Vec::with_capacity(N);
        for name in names {
            values.push(
                file.read_var_f64(name).map_err(|error| {
                    format!("{}: no variable {name}: {error:?}", path.display())
                })?,
            );
        }
        Ok(values.try_into().expect("one vector per name"))
    }

    /// The grain profiles of every output of profiles.nc, with the free stream of series.csv
    /// at their times.
    fn output_profiles(&self) -> Result<OutputProfiles, String> {
        let [times, z, concentration, velocity] =
            self.profile_variables(["time", "z", "c", "u_s"])?;
        let (series_times, free_stream) = (self.column("time")?, self.column("u_free_stream")?);
        let free_stream = times
            .iter()
            .map(|t| metrics::interpolate(&series_times, &free_stream, *t))
            .collect();
        Ok(OutputProfiles {
            times,
            z,
            concentration,
            velocity,
            free_stream,
        })
    }

    /// Time mean over [start, end] of the plane-averaged `variable` of profiles.nc, with the
    /// cell-centre heights: (z, mean).
    fn mean_profile(
        &self,
        variable: &str,
        [start, end]: [f64; 2],
    ) -> Result<(Vec<f64>, Vec<f64>), String> {
        let [times, z, values] = self.profile_variables(["time", "z", variable])?;
        let rows: Vec<usize> = (0..times.len())
            .filter(|&r| times[r] >= start - 1e-9 && times[r] <= end + 1e-9)
            .collect();
        let layers = z.len();
        let mean = (0..layers)
            .map(|k| rows.iter().map(|r| values[r * layers + k]).sum::<f64>() / rows.len() as f64)
            .collect();
        Ok((z, mean))
    }
}

/// Compare the run in `run` with the measurements of `case` (data from `data`); writes
/// `validation.md`, `validation.json` and the figures into `run`.
pub fn evaluate(case: &ValidationCase, run: &Path, data: &Path) -> Result<Evaluation, String> {
    let outputs = Run::open(run)?;
    let mut evaluation = Evaluation {
        name: case.name.clone(),
        title: case.title.clone(),
        reference: case.reference.clone(),
        conditions: case.conditions.clone(),
        checks: Vec::new(),
        notes: Vec::new(),
        grains: outputs.grains(),
        simulated_seconds: outputs.end(),
        wall_seconds: outputs
            .column("wall_time")
            .map_or(f64::NAN, |wall| total_wall_time(&wall)),
        machine: machine(),
        program: run_program(run),
        model: model_choices(&outputs.case),
        figures: Vec::new(),
        complete: outputs.end() >= case.column.end_time() * (1.0 - 1e-9),
        carried: false,
    };
    if !evaluation.complete {
        evaluation.notes.push(format!(
            "INCOMPLETE: the run reached t = {:.3} s of {} s; the numbers below use what there is",
            outputs.end(),
            case.column.end_time()
        ));
    }
    std::fs::create_dir_all(run.join("plots"))
        .map_err(|error| format!("cannot create {}/plots: {error}", run.display()))?;
    match &case.kind {
        Kind::Steady(reference) => steady(case, reference, &outputs, data, &mut evaluation)?,
        Kind::Tunnel {
            closed_1dv,
            open_1dv,
        } => tunnel(case, [*closed_1dv, *open_1dv], &outputs, &mut evaluation)?,
        Kind::Erosion => erosion(case, &outputs, &mut evaluation)?,
        Kind::Band => band(case, &outputs, &mut evaluation)?,
    }
    super::summary::write_reports(&evaluation, run)?;
    Ok(evaluation)
}

/// The wall time of all the legs of a run (s) from its `wall_time` column, which starts again
/// from zero at every restart: each leg adds its last value (NaN for an empty column). Time a
/// leg spent past the checkpoint it was continued from is not in the column, so not counted.
fn total_wall_time(wall: &[f64]) -> f64 {
    let Some(&last) = wall.last() else {
        return f64::NAN;
    };
    let ended_legs: f64 = wall
        .windows(2)
        .filter(|pair| pair[1] < pair[0])
        .map(|pair| pair[0])
        .sum();
    ended_legs + last
}

fn check<'a>(case: &'a ValidationCase, key: &str) -> Option<&'a Check> {
    case.checks.iter().find(|check| check.key == key)
}

#[cfg(test)]
mod tests {
    use super::*;
    use sheetflow::output::netcdf::{self, ProfileVariable};

    /// In clear water over a wall, a log-law profile u = (u* / kappa) ln(z / z0) under a
    /// free-slip top at h has the closure's stress u*^2 (1 - z / h) (the open-channel stress
    /// that the mixing length's sqrt(1 - zeta / h) is built to carry): within 1 % of u*^2 from
    /// the tenth cell up (the central difference of ln z errs by (dz / z)^2 / 3, twice that in
    /// the square), and the sign follows the shear.
    #[test]
    fn the_closure_stress_of_a_log_profile_is_the_open_channel_stress() {
        let constants = TurbulenceConstants::STANDARD;
        let (kappa, friction_velocity, depth, cells) = (constants.von_karman, 0.05, 0.1, 200);
        let dz = depth / cells as f64;
        let z: Vec<f64> = (0..cells).map(|k| (k as f64 + 0.5) * dz).collect();
        let u: Vec<f64> = z
            .iter()
            .map(|z| friction_velocity / kappa * (z / 1e-5).ln())
            .collect();
        let stress = closure_reynolds_stress(&z, &u, &vec![0.0; cells], &constants);
        for k in 10..cells - 1 {
            let expected = friction_velocity.powi(2) * (1.0 - z[k] / depth);
            let error = (stress[k] - expected).abs() / friction_velocity.powi(2);
            assert!(
                error < 0.01,
                "z = {}: {} against {expected}",
                z[k],
                stress[k]
            );
        }
        let reversed: Vec<f64> = u.iter().map(|u| -u).collect();
        let negative = closure_reynolds_stress(&z, &reversed, &vec![0.0; cells], &constants);
        assert_eq!(negative[50], -stress[50]);
    }

    /// Three legs of 30, 45 and 12 s (the column restarts after each restart) make 87 s.
    #[test]
    fn the_free_streams_scale_is_the_round_factor_at_most_the_ratio() {
        assert_eq!(round_scale(160.0), 100.0);
        assert_eq!(round_scale(499.0), 200.0);
        assert_eq!(round_scale(500.0), 500.0);
        assert_eq!(round_scale(4.0), 2.0);
        assert_eq!(round_scale(1.0), 1.0);
        assert_eq!(round_scale(1000.0), 1000.0);
        assert!((round_scale(0.03) - 0.02).abs() < 1e-15);
        for bad in [0.0, -3.0, f64::NAN, f64::INFINITY] {
            assert_eq!(round_scale(bad), 1.0);
        }
    }

    #[test]
    fn the_wall_time_adds_up_the_legs_of_a_restarted_run() {
        let wall = [0.5, 10.0, 30.0, 1.0, 20.0, 45.0, 2.0, 12.0];
        assert_eq!(total_wall_time(&wall), 87.0);
        assert_eq!(total_wall_time(&[3.0, 7.0]), 7.0);
        assert!(total_wall_time(&[]).is_nan());
    }

    /// A run directory with a known answer: a free stream U = U1 sin(w t) of period T; at every
    /// output the grains rest up to a bed level that drops 2 mm at every crest and 1 mm at every
    /// trough, above it they move with the flow at 10 (m/s)/m times the height above that
    /// level, so they reach 1 cm/s 1 mm above it: a still bed 2 mm lower at the crest than at
    /// flow reversal, and 1 mm lower at the trough. c(z) = 0.6 up to 10 mm and falls linearly
    /// to 0 at 16 mm, through 0.08 at 15.2 mm. Net transports per period are given.
    /// The note of `evaluation` that starts with `prefix`.
    fn note_starting<'a>(evaluation: &'a Evaluation, prefix: &str) -> &'a str {
        evaluation
            .notes
            .iter()
            .find(|note| note.starts_with(prefix))
            .unwrap_or_else(|| panic!("no note `{prefix}...` in {:?}", evaluation.notes))
    }

    fn synthetic_run(case: &ValidationCase, directory: &Path, net: &[f64]) {
        std::fs::create_dir_all(directory).unwrap();
        std::fs::write(
            directory.join("case.toml"),
            case.column.case_text(&case.title),
        )
        .unwrap();
        let period = period_of(case).unwrap();
        let end = case.column.end_time();
        let samples = (end / period * 72.0).round() as usize;
        let z: Vec<f64> = (0..300).map(|k| (k as f64 + 0.5) * 1e-4).collect();
        let c: Vec<f64> = z
            .iter()
            .map(|z| (0.6 * (0.016 - z) / 0.006).clamp(0.0, 0.6))
            .collect();
        let mut series =
            String::from("time,u_free_stream,q_s,phi,theta,still_bed,delta_s,tau_bed,wall_time\n");
        let (mut times, mut velocity_rows) = (Vec::new(), Vec::new());
        for k in 0..=samples {
            let t = k as f64 * end / samples as f64;
            let u = (std::f64::consts::TAU * t / period).sin();
            let bed = 0.01 - if u > 0.0 { 0.002 * u } else { -0.001 * u };
            series.push_str(&format!(
                "{t},{u},{},1,1,{bed},0.004,{},{t}\n",
                1e-5 * u,
                0.4 * u
            ));
            times.push(t);
            velocity_rows.push(
                z.iter()
                    .map(|z| u.signum() * 10.0 * (z - bed).max(0.0))
                    .collect(),
            );
        }
        std::fs::write(directory.join("series.csv"), series).unwrap();
        let mut periods = String::from(
            "period,time_end,net_q_s,net_phi,q_s_lag_degrees,max_delta_s,max_erosion_depth\n",
        );
        for (index, q) in net.iter().enumerate() {
            periods.push_str(&format!(
                "{index},{},{q},0,0,0,0\n",
                (index + 1) as f64 * period
            ));
        }
        std::fs::write(directory.join("periods.csv"), periods).unwrap();
        let variable = |name: &str, units: &str, rows: Vec<Vec<f64>>| ProfileVariable {
            name: name.into(),
            units: units.into(),
            long_name: name.into(),
            rows,
        };
        // A bed whose contacts carry the weight of a packing of 0.6 above each height and half
        // of it in shear: a mobilised friction of 0.5 everywhere.
        let normal: Vec<f64> = z
            .iter()
            .map(|z| 1650.0 * 9.81 * 0.6 * (0.016 - z).max(0.0))
            .collect();
        let shear: Vec<f64> = normal.iter().map(|sigma| 0.5 * sigma).collect();
        let variables = [
            variable("c", "1", vec![c; times.len()]),
            variable("u_s", "m s-1", velocity_rows),
            variable("contact_shear_stress", "Pa", vec![shear; times.len()]),
            variable("contact_normal_stress", "Pa", vec![normal; times.len()]),
        ];
        netcdf::write(
            &directory.join("profiles.nc"),
            "synthetic",
            &times,
            &z,
            &variables,
        )
        .unwrap();
    }

    #[test]
    fn a_tunnel_run_is_judged_on_the_periods_after_the_spin_up() {
        let b8 = super::super::named_tunnel_rows()
            .into_iter()
            .find(|row| row.condition == "B8")
            .unwrap();
        let case = super::super::tunnel_case(&b8, false);
        let directory =
            std::env::temp_dir().join(format!("sheetflow-report-tunnel-{}", std::process::id()));
        // Spin-up period 0 is left out: the mean of 40, 36 and 44 (x 1e-6 m^2/s) is 40.
        synthetic_run(&case, &directory, &[-90e-6, 40e-6, 36e-6, 44e-6]);
        let evaluation = evaluate(&case, &directory, Path::new("/nonexistent")).unwrap();
        let check = &evaluation.checks[0];
        assert!((check.model - 40.0).abs() < 1e-9, "{}", check.model);
        assert!(check.pass, "40 against the measured 38.9");
        assert!(directory.join("validation.md").is_file());
        assert!(
            directory
                .join("plots/validation_net_transport.png")
                .is_file()
        );
        let crest = note_starting(&evaluation, "period 1: erosion");
        assert!(
            crest.contains("2.00 mm at the crest, 1.00 mm at the trough"),
            "{crest}"
        );
        assert!(
            crest.ends_with("bed Shields number 1.00 at the crest, 1.00 at the trough"),
            "{crest}"
        );
        std::fs::remove_dir_all(&directory).unwrap();
    }

    /// A skewed free stream U1 cos + U2 cos 2 (B8's amplitudes) whose bed Shields number follows
    /// the quadratic law, theta = 1.5 u |u|, and whose Einstein number is 8.7 |theta|^1.53:
    /// the fits give m and n back on both half-cycles, the crest-to-trough ratio of theta is
    /// the free stream's u|u| ratio, and Ribberink's net is the mean of his law on the
    /// samples. The spin-up period, with theta doubled, is left out.
    #[test]
    fn the_transport_law_of_a_run_is_read_back_from_its_series() {
        let (period, u1, u2) = (6.5, 1.0042, 0.2658);
        let times: Vec<f64> = (0..=4 * 72).map(|k| k as f64 * period / 72.0).collect();
        let free_stream: Vec<f64> = times
            .iter()
            .map(|t| {
                let phase = std::f64::consts::TAU * t / period;
                u1 * phase.cos() + u2 * (2.0 * phase).cos()
            })
            .collect();
        let theta: Vec<f64> = times
            .iter()
            .zip(&free_stream)
            .map(|(t, u)| if *t < period { 3.0 } else { 1.5 } * u * u.abs())
            .collect();
        let phi: Vec<f64> = theta
            .iter()
            .map(|theta| 8.7 * theta.abs().powf(1.53) * theta.signum())
            .collect();
        let law = transport_law(&times, &theta, &phi, &free_stream, period);
        for (m, n) in [law.onshore_fit.unwrap(), law.offshore_fit.unwrap()] {
            assert!(
                (m - 8.7).abs() < 1e-9 && (n - 1.53).abs() < 1e-12,
                "{m} {n}"
            );
        }
        let ratio = law.crest_shields / -law.trough_shields;
        assert!((ratio - law.quadratic_ratio).abs() < 1e-12, "{ratio}");
        // The skewed stream's crest-to-trough ratio of u|u| lies near (1.27 / 0.74)^2 = 2.95,
        // below it by the 15-degree bins' averaging.
        assert!(law.quadratic_ratio > 2.6 && law.quadratic_ratio < 2.95);
        let compared: Vec<f64> = times
            .iter()
            .zip(&theta)
            .filter(|(t, _)| **t >= period)
            .map(|(_, theta)| sheetflow::formulae::oscillatory::ribberink_wave_rate(*theta, 0.05))
            .collect();
        let expected = compared.iter().sum::<f64>() / compared.len() as f64;
        assert!((law.ribberink_phi - expected).abs() < 1e-12 && expected > 0.0);
        // A run whose theta never changes sign fits no offshore law.
        let onshore = vec![1.0; times.len()];
        assert!(
            transport_law(&times, &onshore, &onshore, &free_stream, period)
                .offshore_fit
                .is_none()
        );
    }

    #[test]
    fn an_erosion_run_gives_the_crest_erosion_and_the_sheet_thickness() {
        let case = super::super::erosion_case(&super::super::named_erosion_rows()[0], false);
        let directory =
            std::env::temp_dir().join(format!("sheetflow-report-erosion-{}", std::process::id()));
        synthetic_run(&case, &directory, &[]);
        // A run without its final state counts the grains of its settled bed.
        std::fs::write(directory.join("settled_bed.csv"), "id,x\n1,0\n2,0\n3,0\n").unwrap();
        let evaluation = evaluate(&case, &directory, Path::new("/nonexistent")).unwrap();
        assert_eq!(evaluation.grains, 3);
        let erosion = &evaluation.checks[0];
        assert!((erosion.model - 2.0).abs() < 1e-3, "{}", erosion.model);
        assert!(erosion.pass);
        // The bed's levels shift with the speed that counts as moving, its drop does not.
        let sensitivity = note_starting(&evaluation, "mean crest erosion depth");
        assert!(
            sensitivity.contains(
                "2.00 mm with 0.5 cm/s, 2.00 mm with 2.0 cm/s; 2.00 mm with the series' still bed"
            ),
            "{sensitivity}"
        );
        // The contacts at the crest's still bed (9 mm): sigma_c = 1650 g 0.6 (16 - 9) mm =
        // 67.98 Pa, tau_c half of it, under the series' bed stress 0.4 Pa at the crest.
        let friction = note_starting(&evaluation, "crest contact stress");
        assert!(
            friction.contains(
                "tau_c 33.99 Pa (the bed stress tau_bed 0.40 Pa), sigma_c 67.98 Pa; mobilised friction tau_c / sigma_c 0.50 (per period 0.50, 0.50, 0.50)"
            ),
            "{friction}"
        );
        // The time-mean c = 0.08 at 15.2 mm, the crest's still bed at 8 + 1 mm.
        let thickness = &evaluation.checks[1];
        let expected = 16.0 - 6.0 * 0.08 / 0.6 - 9.0;
        assert!(
            (thickness.model - expected).abs() < 1e-3,
            "{} vs {expected}",
            thickness.model
        );
        std::fs::remove_dir_all(&directory).unwrap();
    }
}
