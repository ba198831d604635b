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
use crate::diagnostics::sediment::{self, GrainProfiles};
use crate::fluid::turbulence::{TurbulenceConstants, column_eddy_viscosities};
use crate::output::plot::{LinePlot, Series};
use crate::output::write_atomic;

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

impl Evaluation {
    pub fn passed(&self) -> bool {
        self.checks.iter().all(|check| check.pass)
    }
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

/// The closure, the fluid a grain sees, the collisions and the porosity rate of a run's case, as
/// its keys name them.
fn model_choices(case: &crate::case::Case) -> String {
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
    format!(
        "fluid.turbulence = {closure}, coupling.seen_fluid = {seen}, contact.wet_collisions = \
         {collisions}, coupling.porosity_rate = {rate}"
    )
}

/// The program (version and commit) and threads of the run's invocations, from its
/// `provenance.toml`; this program where there is none.
fn run_program(run: &Path) -> String {
    let Ok(text) = std::fs::read_to_string(run.join("provenance.toml")) else {
        return crate::PROGRAM.to_string();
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
        crate::PROGRAM.to_string()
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
    case: crate::case::Case,
}

impl Run {
    fn open(directory: &Path) -> Result<Run, String> {
        let series = read_table(&directory.join("series.csv"))?;
        let case_path = directory.join("case.toml");
        let text = std::fs::read_to_string(&case_path)
            .map_err(|error| format!("cannot read {}: {error}", case_path.display()))?;
        let case = crate::case::parse(&text, &[], &case_path.display().to_string())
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

/// The profile numbers of one side (model or measurement), from the same definitions: the
/// still-bed level of the grain velocity and the top of the sheet layer (phi = 0.08).
struct ProfileNumbers {
    still_bed: f64,
    sheet_top: f64,
}

fn profile_numbers(
    phi_z: &[f64],
    phi: &[f64],
    velocity_z: &[f64],
    velocity: &[f64],
    reference_speed: f64,
) -> ProfileNumbers {
    ProfileNumbers {
        still_bed: metrics::still_bed_level(velocity_z, velocity, reference_speed),
        sheet_top: metrics::highest_crossing(
            phi_z,
            phi,
            crate::diagnostics::sediment::SHEET_TOP_CONCENTRATION,
        ),
    }
}

fn steady(
    case: &ValidationCase,
    reference: &ProfileReference,
    run: &Run,
    data: &Path,
    evaluation: &mut Evaluation,
) -> Result<(), String> {
    let diameter = case.column.material.diameter;
    let end = run.end();
    let window = [0.5 * case.column.end_time().min(end), end];
    evaluation.notes.push(format!(
        "averaged over t = {:.2} to {:.2} s",
        window[0], window[1]
    ));
    let times = run.column("time")?;
    let q_star = metrics::time_mean(&times, &run.column("phi")?, window);
    let theta = metrics::time_mean(&times, &run.column("theta")?, window);
    evaluation.notes.push(format!(
        "model: bed Shields number theta = {theta:.3} (tau_bed at the initial still bed), q* = {q_star:.3}"
    ));
    // Measured profile.
    let table = data::read(data, &reference.source)?;
    let measured_z: Vec<f64> = table
        .numbers(reference.z)?
        .iter()
        .map(|z| z * reference.z_scale)
        .collect();
    let measured_phi = table.numbers(reference.phi)?;
    let (grain_source, grain_z, grain_u, _) = &reference.velocities[0];
    let grains = data::read(data, grain_source)?;
    let grain_z: Vec<f64> = grains
        .numbers(grain_z)?
        .iter()
        .map(|z| z * reference.z_scale)
        .collect();
    let grain_u = grains.numbers(grain_u)?;
    let measured = profile_numbers(
        &measured_z,
        &measured_phi,
        &grain_z,
        &grain_u,
        metrics::largest(&grain_u),
    );
    // Model profile, grain-resolved.
    let size = run.case.domain.size;
    let fine = profiles::averaged_profiles(
        &run.directory,
        PROFILE_SLAB_GRAINS * diameter,
        size,
        window[0],
        window[1],
    )?;
    let model_speed = match reference.moving_reference {
        MovingReference::Grains => metrics::largest(&fine.grain_velocity),
        MovingReference::FluidAbove => metrics::largest(&run.mean_profile("u", window)?.1),
    };
    let model = profile_numbers(
        &fine.z,
        &fine.phi,
        &fine.z,
        &fine.grain_velocity,
        model_speed,
    );
    let model_height = (model.sheet_top - model.still_bed) * 1e3;
    let measured_height = (measured.sheet_top - measured.still_bed) * 1e3;
    evaluation.notes.push(format!(
        "still-bed level (where the grain velocity reaches {:.0} % of the largest {} velocity): model z = {:.2} mm, measured z = {:.2} mm in the source's axis; heights are compared from there up",
        100.0 * metrics::MOVING_FRACTION,
        match reference.moving_reference {
            MovingReference::Grains => "grain",
            MovingReference::FluidAbove => "fluid",
        },
        model.still_bed * 1e3,
        measured.still_bed * 1e3
    ));
    evaluation.notes.push(format!(
        "phi = 0.08 lies {model_height:.2} mm (model) and {measured_height:.2} mm (measured, same definition) above the still bed; {} snapshots averaged",
        fine.snapshots
    ));
    let shifted_model: Vec<f64> = fine.z.iter().map(|z| z - model.still_bed).collect();
    let shifted_measured: Vec<f64> = measured_z.iter().map(|z| z - measured.still_bed).collect();
    let (rms, count) = metrics::rms_difference(
        &shifted_measured,
        &measured_phi,
        &shifted_model,
        &fine.phi,
        [0.0, measured.sheet_top - measured.still_bed],
    );
    evaluation.notes.push(format!(
        "RMS of phi(z) - phi_measured(z) over the sheet layer: {rms:.4} at {count} measured heights"
    ));
    if let Some(check) = check(case, "q_star") {
        evaluation.checks.push(judge(check, check.measured, q_star));
    }
    if let Some(check) = check(case, "z_phi_008") {
        evaluation.notes.push(format!(
            "the source states z(phi = 0.08) = {} mm above its z = 0; the check uses the same still-bed definition on both profiles",
            check.measured
        ));
        evaluation
            .checks
            .push(judge(check, measured_height, model_height));
    }
    if let Some(check) = check(case, "phi_rms") {
        evaluation.checks.push(judge(check, 0.0, rms));
    }
    steady_figures(
        reference,
        data,
        run,
        &fine,
        [&measured, &model],
        window,
        evaluation,
    )
}

fn steady_figures(
    reference: &ProfileReference,
    data: &Path,
    run: &Run,
    fine: &FineProfiles,
    [measured, model]: [&ProfileNumbers; 2],
    window: [f64; 2],
    evaluation: &mut Evaluation,
) -> Result<(), String> {
    let table = data::read(data, &reference.source)?;
    let measured_z = table.numbers(reference.z)?;
    let measured_phi = table.numbers(reference.phi)?;
    let millimetres_above = |z: f64, top: f64| (z - top) * 1e3;
    let measured_z: Vec<f64> = measured_z.iter().map(|z| z * reference.z_scale).collect();
    let phi_plot = profile_plot(
        format!("{}: solid fraction", evaluation.name),
        "phi (-)",
        ("sheetflow", &fine.z, &fine.phi, model.still_bed),
        (&measured_z, &measured_phi, measured.still_bed),
    );
    let (fluid_z, fluid_u) = run.mean_profile("u", window)?;
    let mut velocity_measured = Vec::new();
    for (source, z_column, u_column, label) in &reference.velocities {
        let table = data::read(data, source)?;
        let z = table.numbers(z_column)?;
        let u = table.numbers(u_column)?;
        velocity_measured.push(Series {
            label: (*label).to_string(),
            points: z
                .iter()
                .zip(&u)
                .map(|(z, u)| {
                    (
                        *u,
                        millimetres_above(z * reference.z_scale, measured.still_bed),
                    )
                })
                // A DEM profile writes 0 where it has no grains: above the bed that is no datum.
                .filter(|(u, height)| *u != 0.0 || *height <= 0.0)
                .collect(),
        });
    }
    let velocity_plot = LinePlot {
        title: format!("{}: velocity", evaluation.name),
        x_label: "u (m/s)".into(),
        y_label: "z above the still bed (mm)".into(),
        series: vec![
            Series {
                label: "sheetflow fluid".into(),
                points: fluid_z
                    .iter()
                    .zip(&fluid_u)
                    .map(|(z, u)| (*u, millimetres_above(*z, model.still_bed)))
                    .collect(),
            },
            Series {
                label: "sheetflow grains".into(),
                points: fine
                    .z
                    .iter()
                    .zip(&fine.grain_velocity)
                    .filter(|(_, u)| u.is_finite())
                    .map(|(z, u)| (*u, millimetres_above(*z, model.still_bed)))
                    .collect(),
            },
        ],
        log_x: false,
        dots: false,
        measured: velocity_measured,
    };
    write_figure(&run.directory, "validation_phi.png", &phi_plot, evaluation)?;
    write_figure(
        &run.directory,
        "validation_velocity.png",
        &velocity_plot,
        evaluation,
    )?;
    if let Some(source) = &reference.reynolds_stress {
        let levels = [measured, model];
        stress_figure(
            source,
            reference.z_scale,
            data,
            run,
            levels,
            window,
            evaluation,
        )?;
    }
    Ok(())
}

/// A profile figure on heights above each profile's still bed (mm): the model's curve
/// `(label, z, value, still bed)` and the measured points `(z, value, still bed)`, heights in m.
fn profile_plot(
    title: String,
    x_label: &str,
    (label, model_z, model_values, model_bed): (&str, &[f64], &[f64], f64),
    (measured_z, measured_values, measured_bed): (&[f64], &[f64], f64),
) -> LinePlot {
    let points = |z: &[f64], values: &[f64], bed: f64| {
        z.iter()
            .zip(values)
            .map(|(z, value)| (*value, (z - bed) * 1e3))
            .collect()
    };
    LinePlot {
        title,
        x_label: x_label.into(),
        y_label: "z above the still bed (mm)".into(),
        series: vec![Series {
            label: label.into(),
            points: points(model_z, model_values, model_bed),
        }],
        log_x: false,
        dots: false,
        measured: vec![Series {
            label: "measured".into(),
            points: points(measured_z, measured_values, measured_bed),
        }],
    }
}

/// The closure's Reynolds shear stress of the model's time-mean flow beside a measured
/// -<u'w'>(z), on heights above each profile's still bed; skipped (with a note) unless the run
/// uses the mixing length.
fn stress_figure(
    (source, z_column, stress_column): &(data::Source, &'static str, &'static str),
    z_scale: f64,
    data: &Path,
    run: &Run,
    [measured, model]: [&ProfileNumbers; 2],
    window: [f64; 2],
    evaluation: &mut Evaluation,
) -> Result<(), String> {
    let fluid = &run.case.fluid;
    if fluid.turbulence != crate::fluid::turbulence::Turbulence::MixingLength {
        evaluation
            .notes
            .push("no Reynolds stress figure: the run does not use the mixing length".into());
        return Ok(());
    }
    let table = data::read(data, source)?;
    let measured_z: Vec<f64> = table
        .numbers(z_column)?
        .iter()
        .map(|z| z * z_scale)
        .collect();
    let measured_stress = table.numbers(stress_column)?;
    let (z, u) = run.mean_profile("u", window)?;
    let (_, c) = run.mean_profile("c", window)?;
    let constants = crate::case::fluid_parameters(&run.case).turbulence_constants;
    let model_stress = closure_reynolds_stress(&z, &u, &c, &constants);
    evaluation.notes.push(format!(
        "Reynolds shear stress: largest {:.2e} m^2/s^2 (model, the mixing length's l^2 (dU/dz)^2 of the mean flow), {:.2e} m^2/s^2 (measured)",
        metrics::largest(&model_stress),
        metrics::largest(&measured_stress)
    ));
    let plot = profile_plot(
        format!("{}: Reynolds shear stress", evaluation.name),
        "-<u'w'> (m^2/s^2)",
        (
            "sheetflow closure, mean flow",
            &z,
            &model_stress,
            model.still_bed,
        ),
        (&measured_z, &measured_stress, measured.still_bed),
    );
    write_figure(
        &run.directory,
        "validation_reynolds_stress.png",
        &plot,
        evaluation,
    )
}

/// The mixing length's Reynolds shear stress `nu_t dU/dz` (m^2/s^2) of a mean profile `u(z)`
/// (m/s) on cell centres `z` (m, a uniform column from a wall at z = 0) with the solid
/// fraction `c(z)`: `nu_t` as the closure forms it (`column_eddy_viscosities`, with the
/// run's `constants`), `dU/dz` by central differences (one-sided at the ends).
fn closure_reynolds_stress(
    z: &[f64],
    u: &[f64],
    c: &[f64],
    constants: &TurbulenceConstants,
) -> Vec<f64> {
    if z.len() < 2 {
        return vec![0.0; z.len()];
    }
    let dz = z[1] - z[0];
    let porosity: Vec<f64> = c.iter().map(|c| 1.0 - c).collect();
    let last = z.len() - 1;
    let shear: Vec<f64> = (0..z.len())
        .map(|k| {
            let (below, above) = (k.saturating_sub(1), (k + 1).min(last));
            (u[above] - u[below]) / (z[above] - z[below])
        })
        .collect();
    let rates: Vec<f64> = shear.iter().map(|s| s.abs()).collect();
    column_eddy_viscosities(&porosity, &rates, dz, constants)
        .iter()
        .zip(&shear)
        .map(|(nu_t, shear)| nu_t * shear)
        .collect()
}

fn write_figure(
    run: &Path,
    name: &str,
    plot: &LinePlot,
    evaluation: &mut Evaluation,
) -> Result<(), String> {
    let relative = format!("plots/{name}");
    let path = run.join(&relative);
    let image = plot
        .render()
        .map_err(|error| format!("cannot draw {}: {error}", path.display()))?;
    write_atomic(&path, &image)
        .map_err(|error| format!("cannot write {}: {error}", path.display()))?;
    evaluation.figures.push(relative);
    Ok(())
}

/// Period of an oscillatory case (s).
fn period_of(case: &ValidationCase) -> Result<f64, String> {
    match case.column.drive {
        Drive::Oscillatory { period, .. } => Ok(period),
        _ => Err(format!("{} is not an oscillatory case", case.name)),
    }
}

/// The grain profiles of a run's outputs (profiles.nc, time-major, layers at `z`) and the free
/// stream (m/s) at their times.
struct OutputProfiles {
    times: Vec<f64>,
    z: Vec<f64>,
    concentration: Vec<f64>,
    velocity: Vec<f64>,
    free_stream: Vec<f64>,
}

/// The bed levels of the compared periods, grains moving above a given speed, with the
/// outputs' times and their still-bed and sheet-top levels (m).
struct WaveLevels {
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
fn mean_crest_erosion(periods: &[PeriodLevels]) -> f64 {
    periods.iter().map(PeriodLevels::crest_erosion).sum::<f64>() / periods.len() as f64
}

/// A note on how d_c depends on the speed that counts as moving: at 0.5 and 2 cm/s, and with the
/// series' still bed (5 % of each profile's largest grain speed).
fn erosion_sensitivity(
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

fn tunnel(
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

/// Notes on the still-bed levels, erosion depth and sheet thickness at crest and trough, and
/// the model's bed Shields number there (beside the source's theta_w, which is computed from a
/// friction factor, not measured).
fn levels_notes(run: &Run, levels: &WaveLevels, evaluation: &mut Evaluation) -> Result<(), String> {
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
    Ok(())
}

/// Phase-averaged q_s(t) beside the free stream, over the periods after the first. U0 is
/// drawn times a round factor ([`round_scale`]) that brings its peak to about q_s's, so both
/// curves show on one axis; the legend says the factor.
fn phase_figure(run: &Run, period: f64, evaluation: &mut Evaluation) -> Result<(), String> {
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
fn round_scale(ratio: f64) -> f64 {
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

/// Phi beside the Wong & Parker to Meyer-Peter & Mueller band at the run's mean Shields number.
fn band(case: &ValidationCase, run: &Run, evaluation: &mut Evaluation) -> Result<(), String> {
    let end = run.end();
    let window = [0.5 * case.column.end_time().min(end), end];
    let times = run.column("time")?;
    let phi = metrics::time_mean(&times, &run.column("phi")?, window);
    let theta = metrics::time_mean(&times, &run.column("theta")?, window);
    let (low, high) = (
        crate::formulae::steady::wong_parker(theta),
        crate::formulae::steady::meyer_peter_muller(theta),
    );
    evaluation.notes.push(format!(
        "averaged over t = {:.2} to {:.2} s: theta = {theta:.3} (target {}), Phi = {phi:.3}; Wong & Parker {low:.3}, Meyer-Peter & Mueller {high:.3} at that theta",
        window[0], window[1], case.column.shields
    ));
    let check = case.checks.first().ok_or("a band case has its check")?;
    let at_theta = super::Check {
        measured: (low * high).sqrt(),
        tolerance: metrics::Tolerance::Band {
            low,
            high,
            margin: 0.3,
        },
        ..check.clone()
    };
    evaluation
        .checks
        .push(judge(&at_theta, at_theta.measured, phi));
    Ok(())
}

fn erosion(case: &ValidationCase, run: &Run, evaluation: &mut Evaluation) -> Result<(), String> {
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
            crate::diagnostics::sediment::SHEET_TOP_CONCENTRATION,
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::output::netcdf::{self, ProfileVariable};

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
            String::from("time,u_free_stream,q_s,phi,theta,still_bed,delta_s,wall_time\n");
        let (mut times, mut velocity_rows) = (Vec::new(), Vec::new());
        for k in 0..=samples {
            let t = k as f64 * end / samples as f64;
            let u = (std::f64::consts::TAU * t / period).sin();
            let bed = 0.01 - if u > 0.0 { 0.002 * u } else { -0.001 * u };
            series.push_str(&format!("{t},{u},{},1,1,{bed},0.004,{t}\n", 1e-5 * u));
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
        let variables = [
            variable("c", "1", vec![c; times.len()]),
            variable("u_s", "m s-1", velocity_rows),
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
        let case = super::super::tunnel_case(&super::super::named_tunnel_rows()[0], false);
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
        let crest = evaluation
            .notes
            .iter()
            .find(|note| note.starts_with("period 1: erosion"))
            .unwrap();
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
        let sensitivity = evaluation
            .notes
            .iter()
            .find(|note| note.starts_with("mean crest erosion depth"))
            .unwrap();
        assert!(
            sensitivity.contains(
                "2.00 mm with 0.5 cm/s, 2.00 mm with 2.0 cm/s; 2.00 mm with the series' still bed"
            ),
            "{sensitivity}"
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
