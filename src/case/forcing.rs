//! The forcing of a case: its checks (the kind and the keys each kind takes, a table's file and
//! reach, a held current) and the driving acceleration and current control built from it.

use super::*;

pub(super) fn check_forcing(case: &mut Case, directory: &Path, checks: &mut Checks) {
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
pub(super) fn check_forcing_keys_apply(forcing: &schema::Forcing, name: &str, checks: &mut Checks) {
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
pub(super) fn check_current(case: &Case, checks: &mut Checks) {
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
pub(super) fn check_forcing_kind(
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
pub(super) fn check_table_covers(table: &ForcingTable, file: &str, end: f64, checks: &mut Checks) {
    let last = table.times.last().copied().unwrap_or(0.0);
    if !table.repeat && last < end {
        checks.fail(format!(
            "forcing.file = \"{file}\" ends at t = {last} s, before time.end = {end} s: extend \
             the table, set forcing.repeat = true, or end the run by then"
        ));
    }
}

/// Read the forcing table named by the case.
pub(super) fn read_table(
    forcing: &schema::Forcing,
    directory: &Path,
) -> Result<ForcingTable, String> {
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
