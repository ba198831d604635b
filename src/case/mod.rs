//! Case files: load (with `--set` overrides), validate, fill defaults, and turn a case into the
//! objects a simulation is built from. Every message names the key, the value and what is
//! allowed; TOML syntax and type errors carry the file's line and column.

pub mod coupling;
pub mod dem;
mod derived;
pub mod keys;
pub mod memory;
pub mod schema;

use std::path::{Path, PathBuf};

pub use derived::{Derived, derive};
pub use schema::Case;
use schema::{
    FaceCondition, ForcingKind, InitialVelocity, Porosity, TableColumnName, TimeStep, Writer,
};

use crate::fluid::FluidParameters;
use crate::fluid::k_epsilon::GrainProperties;
use crate::fluid::turbulence::{Stratification, Turbulence, TurbulenceConstants};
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
    const TIME: [&str; 6] = [
        "time.end",
        "time.dt",
        "time.cfl",
        "time.max_dt",
        "time.dem_dt",
        "time.dem_fraction",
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
             time.dem_dt, time.dem_fraction), settle.* and the output settings other than \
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

fn check_fluid(case: &Case, checks: &mut Checks) {
    let fluid = &case.fluid;
    checks.key("fluid.density", fluid.density);
    checks.key("fluid.viscosity", fluid.viscosity);
    checks.key("fluid.smagorinsky_constant", fluid.smagorinsky_constant);
    checks.key("fluid.vreman_constant", fluid.vreman_constant);
    checks.key("fluid.von_karman_constant", fluid.von_karman_constant);
    check_closure_boundaries(case, checks);
    check_stratification(case, checks);
    checks.key("fluid.pressure_tolerance", fluid.pressure_tolerance);
    check_porosity(&fluid.porosity, checks);
    check_initial_velocity(case, checks);
}

/// The column closures (mixing length, k–ε) run from a wall at the bottom to an open top.
fn check_closure_boundaries(case: &Case, checks: &mut Checks) {
    let fluid = &case.fluid;
    let name = match fluid.turbulence {
        Turbulence::MixingLength => "mixing_length",
        Turbulence::KEpsilon => "k_epsilon",
        _ => return,
    };
    {
        let b = &case.boundaries;
        if !matches!(
            b.bottom,
            FaceCondition::NoSlip | FaceCondition::MovingWall(_) | FaceCondition::Inflow(_)
        ) || !matches!(b.top, FaceCondition::FreeSlip | FaceCondition::Pressure)
        {
            checks.fail(format!(
                "fluid.turbulence = \"{name}\" is a column closure from a wall at the bottom to \
                 an open top: it needs boundaries.bottom = \"no_slip\" (or a moving wall or \
                 inflow) and boundaries.top = \"free_slip\" or \"pressure\" (got bottom = {}, \
                 top = {})",
                describe(b.bottom),
                describe(b.top)
            ));
        }
    }
}

/// The stratification damping shortens the mixing length by the coupled grains' gradient.
fn check_stratification(case: &Case, checks: &mut Checks) {
    if !case.fluid.stratification_damping {
        return;
    }
    if case.fluid.turbulence != Turbulence::MixingLength {
        checks.fail(
            "fluid.stratification_damping = true damps the mixing length: it needs \
             fluid.turbulence = \"mixing_length\""
                .into(),
        );
    }
    if case.particles.is_none() || case.coupling.is_none() {
        checks.fail(
            "fluid.stratification_damping = true needs grains coupled to the fluid (a \
             [particles] and a [coupling] table): their concentration sets the stratification"
                .into(),
        );
    }
}

/// A uniform porosity, or a profile eps(z) of increasing heights.
fn check_porosity(porosity: &Porosity, checks: &mut Checks) {
    match porosity {
        Porosity::Uniform(eps) => checks.key("fluid.porosity", *eps),
        Porosity::Profile { profile } => {
            if profile.is_empty() {
                checks.fail(
                    "fluid.porosity.profile is empty: give at least one [z, eps] point".into(),
                );
            }
            for (n, [z, eps]) in profile.iter().enumerate() {
                checks.key_as(
                    &format!("fluid.porosity.profile[{n}] eps"),
                    "fluid.porosity",
                    *eps,
                );
                if !z.is_finite() {
                    checks.fail(format!(
                        "fluid.porosity.profile[{n}] z = {z}: not a finite height"
                    ));
                }
                if n > 0 && *z <= profile[n - 1][0] {
                    checks.fail(format!(
                        "fluid.porosity.profile[{n}] z = {z}: heights must increase (previous {})",
                        profile[n - 1][0]
                    ));
                }
            }
        }
    }
}

/// The initial velocity and what it needs of the boundaries.
fn check_initial_velocity(case: &Case, checks: &mut Checks) {
    let fluid = &case.fluid;
    match fluid.initial_velocity {
        InitialVelocity::LogLaw {
            friction_velocity,
            bed,
            roughness,
        } => {
            let height = case.domain.size[2];
            checks.key(
                "fluid.initial_velocity.log_law.friction_velocity",
                friction_velocity,
            );
            checks.range(
                "fluid.initial_velocity.log_law.bed",
                bed,
                0.0,
                height,
                false,
            );
            checks.range(
                "fluid.initial_velocity.log_law.roughness",
                roughness,
                0.0,
                height,
                true,
            );
        }
        InitialVelocity::Linear => {
            if !matches!(case.boundaries.top, FaceCondition::MovingWall(_)) {
                checks.fail(
                    "fluid.initial_velocity = \"linear\" needs boundaries.top = { moving_wall = [...] }: \
                     the profile runs from 0 at the bottom to the wall velocity"
                        .into(),
                );
            }
        }
        InitialVelocity::Uniform(u) => {
            if !u.is_finite() || u.abs() > 100.0 {
                checks.fail(format!(
                    "fluid.initial_velocity.uniform = {u} is out of range: allowed [-100, 100] m/s"
                ));
            }
        }
        InitialVelocity::TaylorGreen(amplitude) => {
            if case.boundaries.x != FaceCondition::Periodic
                || case.boundaries.y != FaceCondition::Periodic
            {
                checks.fail(
                    "fluid.initial_velocity = { taylor_green = ... } needs boundaries.x and boundaries.y = \"periodic\""
                        .into(),
                );
            }
            checks.key("fluid.initial_velocity.taylor_green", amplitude);
        }
        InitialVelocity::FreeStream => {
            let has_free_stream = match case.forcing.kind {
                ForcingKind::Sinusoidal | ForcingKind::Stokes2 => true,
                ForcingKind::Table => case.forcing.column == Some(TableColumnName::Velocity),
                ForcingKind::None | ForcingKind::Constant => false,
            };
            if !has_free_stream {
                checks.fail(
                    "fluid.initial_velocity = \"free_stream\" needs a forcing with a free stream: \
                     kind = \"sinusoidal\", \"stokes2\" or a \"table\" with column = \"velocity\""
                        .into(),
                );
            }
        }
        InitialVelocity::Rest => {}
    }
}

fn check_forcing(case: &mut Case, directory: &Path, checks: &mut Checks) {
    let kind = case.forcing.kind;
    let name = match kind {
        ForcingKind::None => "none",
        ForcingKind::Constant => "constant",
        ForcingKind::Sinusoidal => "sinusoidal",
        ForcingKind::Stokes2 => "stokes2",
        ForcingKind::Table => "table",
    };
    check_forcing_keys_apply(&case.forcing, name, checks);
    check_current(case, checks);
    let end = case.time.end;
    check_forcing_kind(&mut case.forcing, name, directory, end, checks);
}

/// Every key given in `[forcing]` belongs to its kind (`name`), or to every kind.
fn check_forcing_keys_apply(forcing: &schema::Forcing, name: &str, checks: &mut Checks) {
    let kind = forcing.kind;
    let present = [
        ("acceleration", forcing.acceleration.is_some()),
        ("amplitude", forcing.amplitude.is_some()),
        ("u1", forcing.u1.is_some()),
        ("u2", forcing.u2.is_some()),
        ("period", forcing.period.is_some()),
        ("phase", forcing.phase.is_some()),
        ("file", forcing.file.is_some()),
        ("column", forcing.column.is_some()),
        ("repeat", forcing.repeat.is_some()),
    ];
    let allowed: &[&str] = match kind {
        ForcingKind::None => &[],
        ForcingKind::Constant => &["acceleration"],
        ForcingKind::Sinusoidal => &["amplitude", "period", "phase"],
        ForcingKind::Stokes2 => &["u1", "u2", "period", "phase"],
        ForcingKind::Table => &["file", "column", "repeat"],
    };
    for (key, is_present) in present {
        if is_present && !allowed.contains(&key) {
            let list = if allowed.is_empty() {
                "none besides mean_acceleration, slope, current".to_string()
            } else {
                allowed.join(", ") + ", mean_acceleration, slope, current"
            };
            checks.fail(format!(
                "forcing.{key} does not apply to forcing.kind = \"{name}\" (its keys: {list})"
            ));
        }
    }
}

/// The keys that go with every kind: the mean acceleration, the slope and the held current
/// (which needs an open lid).
fn check_current(case: &Case, checks: &mut Checks) {
    let forcing = &case.forcing;
    checks.key("forcing.mean_acceleration", forcing.mean_acceleration);
    checks.key("forcing.slope", forcing.slope);
    if let Some(current) = forcing.current {
        checks.key("forcing.current", current);
    }
    if let Some(scale) = forcing.current_time_scale {
        checks.key("forcing.current_time_scale", scale);
        if forcing.current.is_none() {
            checks.fail("forcing.current_time_scale needs forcing.current".into());
        }
    }
    let open_top = matches!(
        case.boundaries.top,
        FaceCondition::FreeSlip | FaceCondition::Pressure
    );
    if forcing.current.is_some() && !open_top {
        checks.fail(format!(
            "forcing.current holds the velocity under an open lid: boundaries.top must be \"free_slip\" or \"pressure\", not {:?}",
            case.boundaries.top
        ));
    }
}

/// The keys of the forcing's kind (`name`): required ones present and in range, defaults
/// filled in, a table read from `directory` that covers the run to `end` (s).
fn check_forcing_kind(
    forcing: &mut schema::Forcing,
    name: &str,
    directory: &Path,
    end: f64,
    checks: &mut Checks,
) {
    let kind = forcing.kind;
    match kind {
        ForcingKind::None => {}
        ForcingKind::Constant => {
            checks.require("forcing.acceleration", forcing.acceleration, name);
        }
        ForcingKind::Sinusoidal | ForcingKind::Stokes2 => {
            let amplitudes: Vec<(&str, Option<f64>)> = if kind == ForcingKind::Sinusoidal {
                vec![("forcing.amplitude", forcing.amplitude)]
            } else {
                vec![("forcing.u1", forcing.u1), ("forcing.u2", forcing.u2)]
            };
            for (key, value) in amplitudes {
                checks.require(key, value, name);
            }
            checks.require("forcing.period", forcing.period, name);
            let phase = *forcing.phase.get_or_insert(0.0);
            checks.key("forcing.phase", phase);
        }
        ForcingKind::Table => {
            forcing.column.get_or_insert(TableColumnName::Acceleration);
            forcing.repeat.get_or_insert(false);
            match &forcing.file {
                None => checks.fail("forcing.file is required for forcing.kind = \"table\"".into()),
                Some(file) => match read_table(forcing, directory) {
                    Err(message) => checks.fail(format!("forcing.file = \"{file}\": {message}")),
                    Ok(table) => check_table_covers(&table, file, end, checks),
                },
            }
        }
    }
}

/// A table that does not repeat must reach the run's end (`end`, s).
fn check_table_covers(table: &ForcingTable, file: &str, end: f64, checks: &mut Checks) {
    let last = table.times.last().copied().unwrap_or(0.0);
    if !table.repeat && last < end {
        checks.fail(format!(
            "forcing.file = \"{file}\" ends at t = {last} s, before time.end = {end} s: extend \
             the table, set forcing.repeat = true, or end the run by then"
        ));
    }
}

/// Read the forcing table named by the case.
fn read_table(forcing: &schema::Forcing, directory: &Path) -> Result<ForcingTable, String> {
    let file = forcing.file.as_deref().unwrap_or_default();
    let path = directory.join(file);
    let text = std::fs::read_to_string(&path)
        .map_err(|error| format!("cannot read {}: {error}", path.display()))?;
    let column = match forcing.column {
        Some(TableColumnName::Velocity) => TableColumn::Velocity,
        _ => TableColumn::Acceleration,
    };
    ForcingTable::parse(&text, column, forcing.repeat.unwrap_or(false))
}

/// Most steps a run may take (fluid steps, or DEM steps with a fixed `time.dem_dt`): 10^10
/// steps are years of computing, so a larger count is a mistyped step.
pub const MAX_STEPS: f64 = 1e10;

fn check_time_and_output(case: &mut Case, checks: &mut Checks) {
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

/// Reject a fixed time step beyond the explicit viscous stability limit.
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

/// The fluid parameters of a validated case.
pub fn fluid_parameters(case: &Case) -> FluidParameters {
    let fluid = &case.fluid;
    FluidParameters {
        density: fluid.density,
        viscosity: fluid.viscosity,
        turbulence: fluid.turbulence,
        turbulence_constants: TurbulenceConstants {
            smagorinsky: fluid.smagorinsky_constant,
            vreman: fluid.vreman_constant,
            von_karman: fluid.von_karman_constant,
            stratification: stratification(case),
            grains: coupled_grains(case),
        },
        solver: fluid.pressure_solver,
        pressure_tolerance: fluid.pressure_tolerance,
    }
}

/// The stratification of a case's grains, when `fluid.stratification_damping` is on (a
/// validated case has grains then).
fn stratification(case: &Case) -> Option<Stratification> {
    let particles = case.particles.as_ref()?;
    case.fluid.stratification_damping.then(|| Stratification {
        density_excess: particles.density / case.fluid.density - 1.0,
        gravity: crate::forcing::GRAVITY,
    })
}

/// The coupled grains' density ratio and gravity, which the k–ε closure's drag damping and
/// buoyancy need; None without grains coupled to the fluid.
fn coupled_grains(case: &Case) -> Option<GrainProperties> {
    let particles = case.particles.as_ref()?;
    case.coupling.as_ref()?;
    Some(GrainProperties {
        density_ratio: particles.density / case.fluid.density,
        gravity: crate::forcing::GRAVITY,
    })
}

/// The body force of a validated case (reads a forcing table from `directory`).
pub fn body_force(case: &Case, directory: &Path) -> Result<BodyForce, CaseError> {
    let f = &case.forcing;
    let phase = f.phase.unwrap_or(0.0).to_radians();
    let forcing = match f.kind {
        ForcingKind::None => Forcing::None,
        ForcingKind::Constant => Forcing::Constant {
            acceleration: f.acceleration.unwrap_or(0.0),
        },
        ForcingKind::Sinusoidal => Forcing::Sinusoidal {
            amplitude: f.amplitude.unwrap_or(0.0),
            period: f.period.unwrap_or(1.0),
            phase,
        },
        ForcingKind::Stokes2 => Forcing::Stokes2 {
            u1: f.u1.unwrap_or(0.0),
            u2: f.u2.unwrap_or(0.0),
            period: f.period.unwrap_or(1.0),
            phase,
        },
        ForcingKind::Table => Forcing::Table(
            read_table(f, directory)
                .map_err(|message| CaseError::one(format!("forcing.file: {message}")))?,
        ),
    };
    Ok(BodyForce {
        forcing,
        mean_acceleration: f.mean_acceleration,
        slope: f.slope,
    })
}

/// The controller of the case's held mean current, if it has one.
pub fn current_control(case: &Case) -> Option<crate::forcing::CurrentControl> {
    let f = &case.forcing;
    let target = f.current?;
    let period = matches!(f.kind, ForcingKind::Sinusoidal | ForcingKind::Stokes2)
        .then_some(f.period)
        .flatten();
    let time_scale = f
        .current_time_scale
        .unwrap_or_else(|| period.map_or(1.0, |period| 0.5 * period));
    Some(crate::forcing::CurrentControl::new(target, time_scale))
}

/// Porosity at height z (m) from the case's uniform value or piecewise-linear profile
/// (constant beyond its ends).
pub fn porosity_at(porosity: &Porosity, z: f64) -> f64 {
    match porosity {
        Porosity::Uniform(eps) => *eps,
        Porosity::Profile { profile } => {
            let upper = profile.partition_point(|point| point[0] <= z);
            if upper == 0 {
                return profile[0][1];
            }
            if upper == profile.len() {
                return profile[profile.len() - 1][1];
            }
            let [z0, e0] = profile[upper - 1];
            let [z1, e1] = profile[upper];
            e0 + (z - z0) / (z1 - z0) * (e1 - e0)
        }
    }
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
