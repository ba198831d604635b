//! Case files: load (with `--set` overrides), validate, fill defaults, and turn a case into the
//! objects a simulation is built from. Every message names the key, the value and what is
//! allowed; TOML syntax and type errors carry the file's line and column.

pub mod coupling;
pub mod dem;
mod derived;
mod fluid;
mod forcing;
pub mod keys;
pub mod memory;
pub mod schema;

use std::path::{Path, PathBuf};

pub use derived::{Derived, derive};
use fluid::check_fluid;
pub use fluid::{fluid_parameters, initial_velocity, porosity_at};
use forcing::check_forcing;
pub use forcing::{body_force, current_control};
pub use schema::Case;
use schema::{
    FaceCondition, ForcingKind, InitialVelocity, Porosity, TableColumnName, TimeStep, Writer,
};

use crate::fluid::turbulence::k_epsilon::GrainProperties;
use crate::fluid::turbulence::{Stratification, Turbulence, TurbulenceConstants};
use crate::fluid::{FluidParameters, VerticalDiffusion};
use crate::forcing::{BodyForce, Forcing, ForcingTable, TableColumn};
use crate::grid::{BoundaryKind, Grid};

/// A case that could not be read or is not valid: one or more messages.
#[derive(Debug, Clone, PartialEq)]
pub struct CaseError {
    pub messages: Vec<String>,
}

impl CaseError {
    fn one(message: impl Into<String>) -> CaseError {
        CaseError {
            messages: vec![message.into()],
        }
    }
}

impl std::fmt::Display for CaseError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        for (n, message) in self.messages.iter().enumerate() {
            if n > 0 {
                writeln!(f)?;
            }
            write!(f, "{message}")?;
        }
        Ok(())
    }
}

impl std::error::Error for CaseError {}

/// A validated case with defaults filled, and where it came from.
#[derive(Clone, Debug)]
pub struct LoadedCase {
    pub case: Case,
    /// Directory of the case file: relative paths in the case are resolved against it.
    pub directory: PathBuf,
    /// File stem, the default output directory name.
    pub stem: String,
}

/// Read, override, validate and resolve a case file.
pub fn load(path: &Path, overrides: &[String]) -> Result<LoadedCase, CaseError> {
    let text = std::fs::read_to_string(path).map_err(|error| {
        CaseError::one(format!("cannot read case file {}: {error}", path.display()))
    })?;
    let directory = path
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_else(|| PathBuf::from("."));
    let stem = path
        .file_stem()
        .map(|stem| stem.to_string_lossy().into_owned())
        .unwrap_or_else(|| "case".to_string());
    let case = parse(&text, overrides, &path.display().to_string())?;
    let case = resolve(case, &directory)?;
    Ok(LoadedCase {
        case,
        directory,
        stem,
    })
}

/// A key whose value differs between the case a checkpoint was written with and the case of
/// its restart.
#[derive(Clone, Debug, PartialEq)]
pub struct CaseChange {
    /// Dotted key, e.g. `time.end`.
    pub key: String,
    pub old: String,
    pub new: String,
}

/// Keys a restart may change: the end time, the time-step settings (the state stays
/// consistent, the trajectory continues with the new steps), the finished settle stage, and the
/// output settings except those that shape the phase-average accumulators.
pub fn restart_may_change(key: &str) -> bool {
    const TIME: [&str; 7] = [
        "time.end",
        "time.dt",
        "time.cfl",
        "time.max_dt",
        "time.dem_dt",
        "time.dem_fraction",
        "time.vertical_diffusion",
    ];
    TIME.contains(&key)
        || key.starts_with("settle.")
        || (key.starts_with("output.")
            && key != "output.phase_bins"
            && key != "output.spin_up_periods")
}

/// Load the case of a restart: `path` with `overrides`, where the defaults that derive from the
/// end time (time.max_dt, output.every, output.vtk_every, output.checkpoint_every) and are not
/// given keep the values of
/// `original`, the resolved case text stored in the checkpoint. Returns the case and the keys
/// that changed, or an error naming every key that may not change.
pub fn load_for_restart(
    path: &Path,
    overrides: &[String],
    original: &str,
) -> Result<(LoadedCase, Vec<CaseChange>), CaseError> {
    let text = std::fs::read_to_string(path).map_err(|error| {
        CaseError::one(format!("cannot read case file {}: {error}", path.display()))
    })?;
    let before = parse(original, &[], "the case stored in the checkpoint")?;
    let mut after = parse(&text, overrides, &path.display().to_string())?;
    after.time.max_dt = after.time.max_dt.or(before.time.max_dt);
    if after.output.every_steps.is_none() {
        after.output.every = after.output.every.or(before.output.every);
    }
    if after.output.writers.contains(&Writer::Vtk) {
        after.output.vtk_every = after.output.vtk_every.or(before.output.vtk_every);
    }
    if after.output.writers.contains(&Writer::Checkpoint) {
        after.output.checkpoint_every = after
            .output
            .checkpoint_every
            .or(before.output.checkpoint_every);
    }
    let mut loaded = load(path, overrides)?;
    loaded.case = resolve(after, &loaded.directory)?;
    let changes = case_changes(&before, &loaded.case);
    let refused: Vec<String> = changes
        .iter()
        .filter(|change| !restart_may_change(&change.key))
        .map(|change| format!("{} ({} -> {})", change.key, change.old, change.new))
        .collect();
    if !refused.is_empty() {
        return Err(CaseError::one(format!(
            "the case differs from the one the checkpoint was written with in {}; a restart may \
             change only time.end, the time-step settings (time.dt, time.cfl, time.max_dt, \
             time.dem_dt, time.dem_fraction, time.vertical_diffusion), settle.* and the output settings other than \
             output.phase_bins and output.spin_up_periods: start a new run for the others",
            refused.join(", ")
        )));
    }
    Ok((loaded, changes))
}

/// The dotted keys whose resolved values differ between two cases.
fn case_changes(before: &Case, after: &Case) -> Vec<CaseChange> {
    let flatten = |case: &Case| {
        let table: toml::Table =
            toml::from_str(&to_toml(case)).expect("a resolved case reads back as TOML");
        let mut leaves = std::collections::BTreeMap::new();
        flatten_into(&table, "", &mut leaves);
        leaves
    };
    let (old, new) = (flatten(before), flatten(after));
    let keys: std::collections::BTreeSet<&String> = old.keys().chain(new.keys()).collect();
    let absent = || "(unset)".to_string();
    keys.into_iter()
        .filter(|key| old.get(*key) != new.get(*key))
        .map(|key| CaseChange {
            key: key.clone(),
            old: old.get(key).cloned().unwrap_or_else(absent),
            new: new.get(key).cloned().unwrap_or_else(absent),
        })
        .collect()
}

fn flatten_into(
    table: &toml::Table,
    prefix: &str,
    leaves: &mut std::collections::BTreeMap<String, String>,
) {
    for (key, value) in table {
        let path = format!("{prefix}{key}");
        match value {
            toml::Value::Table(inner) => flatten_into(inner, &format!("{path}."), leaves),
            other => {
                leaves.insert(path, other.to_string());
            }
        }
    }
}

/// Parse case text and apply `key.path=value` overrides (no validation of ranges).
pub fn parse(text: &str, overrides: &[String], origin: &str) -> Result<Case, CaseError> {
    if overrides.is_empty() {
        return toml::from_str(text).map_err(|error| CaseError::one(format!("{origin}: {error}")));
    }
    let mut table: toml::Table =
        toml::from_str(text).map_err(|error| CaseError::one(format!("{origin}: {error}")))?;
    for assignment in overrides {
        apply_override(&mut table, assignment)?;
    }
    table.try_into().map_err(|error| {
        CaseError::one(format!(
            "{origin} with --set {}: {error}",
            overrides.join(" --set ")
        ))
    })
}

/// Case text with `key.path=value` overrides written into it, as `run --set` applies them, so
/// that a case file records its variant (`validate --set`). The text is written anew from the
/// parsed table: the leading comment lines are kept, the others are lost.
pub fn with_overrides(text: &str, overrides: &[String], origin: &str) -> Result<String, CaseError> {
    let mut table: toml::Table =
        toml::from_str(text).map_err(|error| CaseError::one(format!("{origin}: {error}")))?;
    for assignment in overrides {
        apply_override(&mut table, assignment)?;
    }
    let body = toml::to_string(&table)
        .map_err(|error| CaseError::one(format!("{origin} with --set: {error}")))?;
    let header: String = text
        .lines()
        .take_while(|line| line.starts_with('#'))
        .map(|line| format!("{line}\n"))
        .collect();
    Ok(format!(
        "{header}# with --set {}\n\n{body}",
        overrides.join(" --set ")
    ))
}

/// Apply one `--set key.path=value`; the value is read as TOML, or as a bare string.
fn apply_override(table: &mut toml::Table, assignment: &str) -> Result<(), CaseError> {
    let Some((path, raw)) = assignment.split_once('=') else {
        return Err(CaseError::one(format!(
            "--set {assignment}: expected key.path=value, e.g. --set time.end=20"
        )));
    };
    let keys: Vec<&str> = path.trim().split('.').collect();
    if keys.iter().any(|key| key.is_empty()) {
        return Err(CaseError::one(format!(
            "--set {assignment}: empty key in `{path}`"
        )));
    }
    let raw = raw.trim();
    let value = match toml::from_str::<toml::Table>(&format!("value = {raw}")) {
        Ok(mut parsed) => parsed
            .remove("value")
            .expect("the parsed table has the key"),
        Err(_) => toml::Value::String(raw.to_string()),
    };
    let (last, parents) = keys.split_last().expect("keys is not empty");
    let mut current = table;
    for key in parents {
        let entry = current
            .entry(key.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        current = match entry {
            toml::Value::Table(inner) => inner,
            _ => {
                return Err(CaseError::one(format!(
                    "--set {assignment}: `{key}` is a value, not a table"
                )));
            }
        };
    }
    current.insert(last.to_string(), value);
    Ok(())
}

/// Collects validation messages.
#[derive(Default)]
struct Checks {
    messages: Vec<String>,
}

impl Checks {
    fn fail(&mut self, message: String) {
        self.messages.push(message);
    }
    /// Checks a number key against its interval in the key table.
    fn key(&mut self, path: &str, value: f64) {
        self.key_as(path, path, value);
    }
    /// [`Checks::key`] for an entry of a list or table, named `name` in the message (for
    /// example `particles.size_distribution.list[2] diameter`), with the interval of `path`.
    fn key_as(&mut self, name: &str, path: &str, value: f64) {
        let interval = keys::interval(path);
        self.range(name, value, interval.low, interval.high, interval.low_open);
    }
    /// Checks a number against an interval whose bounds depend on other keys.
    fn range(&mut self, key: &str, value: f64, low: f64, high: f64, low_open: bool) {
        let below = if low_open { value <= low } else { value < low };
        if !value.is_finite() || below || value > high {
            let bracket = if low_open { "(" } else { "[" };
            self.fail(format!(
                "{key} = {value} is out of range: allowed {bracket}{low}, {high}]"
            ));
        }
    }
    /// A key the forcing's `kind` needs, checked against its interval where it is given
    /// (NaN and infinities are out of every interval).
    fn require(&mut self, key: &str, value: Option<f64>, kind: &str) {
        match value {
            Some(value) => self.key(key, value),
            None => self.fail(format!("{key} is required for forcing.kind = \"{kind}\"")),
        }
    }
}

/// Validate and fill every default (so the resolved case re-runs as is).
pub fn resolve(mut case: Case, directory: &Path) -> Result<Case, CaseError> {
    let mut checks = Checks::default();
    check_domain(&case, &mut checks);
    check_boundaries(&case, &mut checks);
    check_fluid(&case, &mut checks);
    check_forcing(&mut case, directory, &mut checks);
    check_time_and_output(&mut case, &mut checks);
    if checks.messages.is_empty() {
        check_stability(&case, &mut checks);
    }
    if checks.messages.is_empty() {
        dem::check(&case, directory, &mut checks);
        if checks.messages.is_empty() {
            coupling::check(&case, &mut checks);
        }
        if case.particles.is_some() && case.contact.is_none() {
            case.contact = Some(dem::default_contact());
        }
    }
    if checks.messages.is_empty() {
        Ok(case)
    } else {
        Err(CaseError {
            messages: checks.messages,
        })
    }
}

fn check_domain(case: &Case, checks: &mut Checks) {
    for (axis, name) in ["x", "y", "z"].iter().enumerate() {
        checks.key_as(
            &format!("domain.size[{axis}] ({name})"),
            "domain.size",
            case.domain.size[axis],
        );
        let cells = case.domain.cells[axis];
        if cells == 0 || cells > 100_000 {
            checks.fail(format!(
                "domain.cells[{axis}] ({name}) = {cells} is out of range: allowed 1 to 100000"
            ));
        }
    }
    let total: f64 = case.domain.cells.iter().map(|&n| n as f64).product();
    if total > 2e8 {
        checks.fail(format!(
            "domain.cells = {:?} gives {total:.3e} cells: at most 2e8 fit this machine's memory",
            case.domain.cells
        ));
    }
}

fn check_boundaries(case: &Case, checks: &mut Checks) {
    let b = &case.boundaries;
    for (key, condition) in [("x", b.x), ("y", b.y)] {
        if !matches!(
            condition,
            FaceCondition::Periodic | FaceCondition::FreeSlip | FaceCondition::NoSlip
        ) {
            checks.fail(format!(
                "boundaries.{key} = {}: the side faces take \"periodic\", \"free_slip\" or \"no_slip\"",
                describe(condition)
            ));
        }
    }
    if matches!(b.bottom, FaceCondition::Periodic | FaceCondition::Pressure) {
        checks.fail(format!(
            "boundaries.bottom = {}: the bottom takes \"no_slip\", \"free_slip\", \
             {{ moving_wall = [ux, uy, 0] }} or {{ inflow = w }}",
            describe(b.bottom)
        ));
    }
    if let FaceCondition::Inflow(velocity) = b.bottom {
        checks.key("boundaries.bottom.inflow", velocity);
        if b.top != FaceCondition::Pressure {
            checks.fail(format!(
                "boundaries.bottom = {{ inflow = {velocity} }} needs boundaries.top = \"pressure\" \
                 for the water to leave (top is {})",
                describe(b.top)
            ));
        }
    }
    if case.time.vertical_diffusion == VerticalDiffusion::Implicit {
        for (key, condition) in [("bottom", b.bottom), ("top", b.top)] {
            if !matches!(
                condition,
                FaceCondition::NoSlip | FaceCondition::FreeSlip | FaceCondition::MovingWall(_)
            ) {
                checks.fail(format!(
                    "time.vertical_diffusion = \"implicit\" needs a wall at boundaries.{key} \
                     (\"no_slip\", \"free_slip\" or {{ moving_wall = [ux, uy, 0] }}), not {}: \
                     use \"explicit\" there",
                    describe(condition)
                ));
            }
        }
    }
    if let FaceCondition::Inflow(_) = b.top {
        checks.fail("boundaries.top = { inflow = ... }: only the bottom takes an inflow".into());
    }
    if b.top == FaceCondition::Periodic {
        checks.fail(
            "boundaries.top = \"periodic\": the top takes \"pressure\", \"free_slip\", \"no_slip\" \
             or { moving_wall = [ux, uy, 0] }"
                .to_string(),
        );
    }
    for (key, condition) in [("bottom", b.bottom), ("top", b.top)] {
        if let FaceCondition::MovingWall(velocity) = condition {
            if velocity.iter().any(|v| !v.is_finite()) {
                checks.fail(format!(
                    "boundaries.{key}.moving_wall = {velocity:?}: not a finite velocity"
                ));
            } else if velocity[2] != 0.0 {
                checks.fail(format!(
                    "boundaries.{key}.moving_wall = {velocity:?}: a wall moves in its own plane, \
                     so the normal (z) component must be 0"
                ));
            }
        }
    }
}

fn describe(condition: FaceCondition) -> String {
    match condition {
        FaceCondition::Periodic => "\"periodic\"".into(),
        FaceCondition::FreeSlip => "\"free_slip\"".into(),
        FaceCondition::NoSlip => "\"no_slip\"".into(),
        FaceCondition::Pressure => "\"pressure\"".into(),
        FaceCondition::MovingWall(v) => format!("{{ moving_wall = {v:?} }}"),
        FaceCondition::Inflow(w) => format!("{{ inflow = {w} }}"),
    }
}

/// Most steps a run may take (fluid steps, or DEM steps with a fixed `time.dem_dt`): 10^10
/// steps are years of computing, so a larger count is a mistyped step.
pub const MAX_STEPS: f64 = 1e10;

fn check_time_and_output(case: &mut Case, checks: &mut Checks) {
    check_time(case, checks);
    check_output(case, checks);
}

/// `[time]`: the end, the steps and their count; fills in `time.max_dt`'s default.
fn check_time(case: &mut Case, checks: &mut Checks) {
    let end = case.time.end;
    checks.key("time.end", end);
    checks.key("time.cfl", case.time.cfl);
    if let TimeStep::Fixed(dt) = case.time.dt {
        if !dt.is_finite() || dt <= 0.0 {
            checks.fail(format!(
                "time.dt = {dt} is out of range: a positive number of seconds or \"auto\""
            ));
        } else if dt > end {
            checks.fail(format!(
                "time.dt = {dt} s is larger than time.end = {end} s: the run would not take a single step"
            ));
        }
    }
    let max_dt = *case
        .time
        .max_dt
        .get_or_insert(keys::default_for_end("time.max_dt", end));
    checks.key("time.max_dt", max_dt);
    let (step_key, shortest_step) = match case.time.dt {
        TimeStep::Fixed(dt) => ("time.dt", dt),
        TimeStep::Auto(_) => ("time.max_dt", max_dt),
    };
    let steps = end / shortest_step;
    if shortest_step > 0.0 && steps > MAX_STEPS {
        checks.fail(format!(
            "{step_key} = {shortest_step:.3e} s takes {steps:.3e} fluid steps to time.end = {end} s: \
             at most {MAX_STEPS:.0e}; give a larger step"
        ));
    }
}

/// `[output]`: the intervals and the writers; fills in the defaults that follow `time.end`.
fn check_output(case: &mut Case, checks: &mut Checks) {
    let end = case.time.end;
    if let Some(steps) = case.output.every_steps {
        checks.key("output.every_steps", steps as f64);
        if case.output.every.is_some() {
            checks.fail(
                "output.every and output.every_steps exclude each other: series and profiles \
                 are written by simulated time or by steps"
                    .to_string(),
            );
        }
    }
    if case.output.every_steps.is_none() {
        let every = *case
            .output
            .every
            .get_or_insert(keys::default_for_end("output.every", end));
        checks.key("output.every", every);
    }
    checks.key("output.phase_bins", case.output.phase_bins as f64);
    checks.key("output.spin_up_periods", case.output.spin_up_periods);
    let checkpoints = case.output.writers.contains(&Writer::Checkpoint);
    if let Some(checkpoint_every) = case.output.checkpoint_every {
        checks.key("output.checkpoint_every", checkpoint_every);
    } else if checkpoints {
        case.output.checkpoint_every = Some(keys::default_for_end("output.checkpoint_every", end));
    }
    checks.key(
        "output.checkpoint_wall_minutes",
        case.output.checkpoint_wall_minutes,
    );
    let default_wall_minutes = keys::default_number("output.checkpoint_wall_minutes");
    if (case.output.checkpoint_every.is_some()
        || case.output.checkpoint_wall_minutes != default_wall_minutes)
        && !checkpoints
    {
        checks.fail(format!(
            "output.checkpoint_every / checkpoint_wall_minutes are set but output.writers = {:?} \
             has no \"checkpoint\"",
            case.output.writers
        ));
    }
    if let Some(vtk_every) = case.output.vtk_every {
        checks.key("output.vtk_every", vtk_every);
        if !case.output.writers.contains(&Writer::Vtk) {
            checks.fail(format!(
                "output.vtk_every = {vtk_every} is set but output.writers = {:?} has no \"vtk\"",
                case.output.writers
            ));
        }
    }
    let mut seen = Vec::new();
    for writer in &case.output.writers {
        if seen.contains(writer) {
            checks.fail(format!("output.writers lists {writer:?} twice"));
        }
        seen.push(*writer);
    }
}

/// The output intervals of a case that are longer than its run: each writes only at the
/// start (and the end), which is allowed (a case shortened with `--set time.end=...`) but said.
fn intervals_beyond_the_end(case: &Case) -> Vec<String> {
    let end = case.time.end;
    [
        ("output.every", case.output.every),
        ("output.vtk_every", case.output.vtk_every),
        ("output.checkpoint_every", case.output.checkpoint_every),
    ]
    .into_iter()
    .filter_map(|(key, every)| Some((key, every?)))
    .filter(|(_, every)| *every > end)
    .map(|(key, every)| {
        format!(
            "{key} = {every} s is longer than the run (time.end = {end} s): it writes only at \
             the start and the end"
        )
    })
    .collect()
}

fn check_stability(case: &Case, checks: &mut Checks) {
    if let TimeStep::Fixed(dt) = case.time.dt {
        let derived = derive(case);
        if dt > derived.viscous_dt {
            checks.fail(format!(
                "time.dt = {dt} s exceeds the viscous stability limit {:.3e} s of this grid \
                 (dt <= 1 / (4 nu sum 1/h^2)); use a smaller step or \"auto\"",
                derived.viscous_dt
            ));
        }
    }
}

/// The grid of a validated case.
pub fn grid(case: &Case) -> Grid {
    let b = &case.boundaries;
    let side = |condition: FaceCondition| match condition {
        FaceCondition::Periodic => BoundaryKind::Periodic,
        FaceCondition::FreeSlip => BoundaryKind::FreeSlip,
        FaceCondition::NoSlip => BoundaryKind::NoSlip {
            wall_velocity: [0.0; 3],
        },
        FaceCondition::Pressure => BoundaryKind::Pressure,
        FaceCondition::MovingWall(wall_velocity) => BoundaryKind::NoSlip { wall_velocity },
        FaceCondition::Inflow(w) => BoundaryKind::NoSlip {
            wall_velocity: [0.0, 0.0, w],
        },
    };
    let faces = [
        side(b.x),
        side(b.x),
        side(b.y),
        side(b.y),
        side(b.bottom),
        side(b.top),
    ];
    Grid::new(case.domain.size, case.domain.cells, faces)
}

/// The resolved case as TOML text.
pub fn to_toml(case: &Case) -> String {
    toml::to_string(case).expect("a case always serialises")
}

/// Advice on a valid case that may not do what its author intends.
pub fn warnings(case: &Case) -> Vec<String> {
    let mut warnings = Vec::new();
    let f = &case.forcing;
    let start_velocity = match f.kind {
        ForcingKind::Sinusoidal => {
            f.amplitude.unwrap_or(0.0) * f.phase.unwrap_or(0.0).to_radians().cos()
        }
        ForcingKind::Stokes2 => {
            let phase = f.phase.unwrap_or(0.0).to_radians();
            f.u1.unwrap_or(0.0) * phase.cos() + f.u2.unwrap_or(0.0) * (2.0 * phase).cos()
        }
        _ => 0.0,
    };
    if case.fluid.initial_velocity == InitialVelocity::Rest && start_velocity.abs() > 1e-12 {
        warnings.push(format!(
            "the free stream starts at U0(0) = {start_velocity} m/s but the fluid starts at rest: \
             the difference stays as a mean current; set fluid.initial_velocity = \"free_stream\""
        ));
    }
    warnings.extend(intervals_beyond_the_end(case));
    warnings.extend(coupling::warnings(case));
    warnings
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn with_overrides_records_the_variant_and_keeps_the_header() {
        let text = "# A column\n# built by a recipe\n\n[contact]\n# stiffness\nimpact_speed = 0.654\nfriction = 0.4\n";
        let overrides = ["contact.impact_speed=0.4".to_string()];
        let varied = with_overrides(text, &overrides, "test").unwrap();
        assert!(varied.starts_with(
            "# A column\n# built by a recipe\n# with --set contact.impact_speed=0.4\n"
        ));
        let table: toml::Table = toml::from_str(&varied).unwrap();
        assert_eq!(table["contact"]["impact_speed"].as_float(), Some(0.4));
        assert_eq!(table["contact"]["friction"].as_float(), Some(0.4));
        let error =
            with_overrides(text, &["contact.impact_speed".to_string()], "test").unwrap_err();
        assert!(
            error.to_string().contains("expected key.path=value"),
            "{error}"
        );
    }
}
