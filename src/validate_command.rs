//! `sheetflow validate`: list, run and report the validation cases (src/validation).
//!
//! `validate NAME` builds the case file from the recipe into `DIR/NAME.toml`, runs it as
//! `sheetflow run` would (outputs in DIR), then compares the outputs with the measurements
//! read from the data directory and writes `validation.md`, `validation.json` and the overlay
//! figures. `--report` only compares (a finished or interrupted run); `--restart` continues a
//! run from its checkpoint first. `--all` does every case of the set into DIR/NAME/ and writes
//! `RESULTS.md`, `summary.json`, `variants.json` and `figures/` into `--results` (default DIR).
//! `--all --report` carries over from the summary already in `--results` the cases whose runs
//! are not in DIR, marked as such, so that a subset run again updates its rows alone.

use std::path::{Path, PathBuf};

use sheetflow::validation::{self, ValidationCase, data, report, variants};

/// What `validate` was asked to do.
pub struct Request {
    pub name: Option<String>,
    pub list: bool,
    pub all: bool,
    pub quick: bool,
    pub report_only: bool,
    pub restart: bool,
    pub out: Option<PathBuf>,
    pub data: Option<PathBuf>,
    pub results: Option<PathBuf>,
    /// `--plan XxY`: the plan in grain diameters in place of the recipe's.
    pub plan: Option<String>,
    /// `--set`: overrides of the recipe's case file.
    pub overrides: Vec<String>,
}

/// Smallest side of a `--plan` in grain diameters: one horizontal cell of the recipe.
const MIN_PLAN_GRAINS: f64 = validation::recipe::HORIZONTAL_CELL_GRAINS;

/// Read `--plan XxY` (grain diameters, each at least one horizontal cell of the recipe).
fn parse_plan(text: &str) -> Result<[f64; 2], String> {
    let invalid = || {
        format!(
            "--plan {text}: expected the plan in grain diameters as XxY, e.g. --plan 16x4, each \
             side at least {MIN_PLAN_GRAINS} (one horizontal cell of the recipe)"
        )
    };
    let (x, y) = text.split_once(['x', 'X']).ok_or_else(invalid)?;
    let side = |value: &str| {
        value
            .trim()
            .parse::<f64>()
            .ok()
            .filter(|side| side.is_finite() && *side >= MIN_PLAN_GRAINS)
            .ok_or_else(invalid)
    };
    Ok([side(x)?, side(y)?])
}

/// Runs a case file into a directory, continuing from its checkpoint when asked (the `run`
/// command's own function).
pub type Runner<'a> = &'a dyn Fn(&Path, &Path, bool) -> Result<(), String>;

pub fn validate(request: &Request, run: Runner) -> Result<(), String> {
    let data = data::data_directory(request.data.as_deref());
    if request.list {
        print_list();
        return Ok(());
    }
    if request.all {
        if request.plan.is_some() || !request.overrides.is_empty() {
            return Err(
                "--plan and --set make a variant of one case (`sheetflow validate NAME --plan \
                 ... --out DIR`); --all runs the recipe as it is"
                    .into(),
            );
        }
        return validate_all(request, &data, run);
    }
    let Some(name) = &request.name else {
        return Err("say which case (`sheetflow validate --list`), or --all".into());
    };
    let mut case = validation::find(name, request.quick, &data)?;
    case.column.plan_grains = request.plan.as_deref().map(parse_plan).transpose()?;
    let default = Path::new("runs")
        .join("validation")
        .join(directory_name(&case, request.quick));
    let directory = request.out.clone().unwrap_or(default);
    let evaluation = run_and_evaluate(&case, &directory, &data, request, run)?;
    print_evaluation(&evaluation, &directory);
    Ok(())
}

fn directory_name(case: &ValidationCase, quick: bool) -> String {
    if quick {
        format!("{}_quick", case.name)
    } else {
        case.name.clone()
    }
}

fn run_and_evaluate(
    case: &ValidationCase,
    directory: &Path,
    data: &Path,
    request: &Request,
    run: Runner,
) -> Result<report::Evaluation, String> {
    // Fail before a long run when the measurements are not at hand.
    for source in &case.sources {
        data::read(data, source)?;
    }
    if !request.report_only {
        std::fs::create_dir_all(directory)
            .map_err(|error| format!("cannot create {}: {error}", directory.display()))?;
        let path = directory.join(format!("{}.toml", case.name));
        let mut text = case.column.case_text(&case.title);
        if !request.overrides.is_empty() {
            text = sheetflow::case::with_overrides(&text, &request.overrides, "the recipe's case")
                .map_err(|error| error.to_string())?;
        }
        std::fs::write(&path, text)
            .map_err(|error| format!("cannot write {}: {error}", path.display()))?;
        eprintln!("validate {}: case file {}", case.name, path.display());
        run(&path, directory, request.restart)?;
    }
    report::evaluate(case, directory, data)
}

fn print_evaluation(evaluation: &report::Evaluation, directory: &Path) {
    for check in &evaluation.checks {
        println!(
            "{} {}: measured {:.4} {}, model {:.4}, {} -> {}",
            evaluation.name,
            check.key,
            check.measured,
            check.unit,
            check.model,
            check.tolerance,
            if check.pass { "pass" } else { "FAIL" }
        );
    }
    println!("report: {}", directory.join("validation.md").display());
}

/// The case whose run `--all` reports, and whether it is the quick version: with
/// `--report` and no full run of a case in `root`, its `--quick` run where there is one (the
/// summary then names it NAME_quick).
fn run_to_report(case: ValidationCase, root: &Path, request: &Request) -> (ValidationCase, bool) {
    let has_run = |quick: bool, case: &ValidationCase| {
        root.join(directory_name(case, quick))
            .join("series.csv")
            .is_file()
    };
    if !request.report_only || request.quick || has_run(false, &case) {
        return (case, request.quick);
    }
    match validation::registry(true)
        .into_iter()
        .find(|quick| quick.name == case.name)
    {
        Some(quick) if has_run(true, &quick) => (quick, true),
        _ => (case, false),
    }
}

fn validate_all(request: &Request, data: &Path, run: Runner) -> Result<(), String> {
    let root = request
        .out
        .clone()
        .unwrap_or_else(|| Path::new("runs").join("validation"));
    let results = request.results.clone().unwrap_or_else(|| root.clone());
    let (previous, previous_variants) = if request.report_only {
        validation::summary::previous(&results)?
    } else {
        (Vec::new(), Vec::new())
    };
    let mut evaluations = Vec::new();
    let mut variants = Vec::new();
    let mut failures = Vec::new();
    for case in validation::registry(request.quick) {
        let (case, quick) = run_to_report(case, &root, request);
        let directory = root.join(directory_name(&case, quick));
        if request.report_only && !directory.join("series.csv").is_file() {
            // The run is not here: keep what the summary said of it before, if anything.
            let names = [directory_name(&case, false), directory_name(&case, true)];
            match previous.iter().find(|e| names.contains(&e.name)) {
                Some(earlier) => {
                    println!("{}: carried over from {}", earlier.name, results.display());
                    let mut earlier = earlier.clone();
                    earlier.carried = true;
                    variants.extend(
                        previous_variants
                            .iter()
                            .filter(|(run, _)| *run == earlier.name)
                            .cloned(),
                    );
                    evaluations.push((earlier, results.clone()));
                }
                None => failures.push((case.name.clone(), "not run yet".to_string())),
            }
            continue;
        }
        match run_and_evaluate(&case, &directory, data, request, run) {
            Ok(mut evaluation) => {
                print_evaluation(&evaluation, &directory);
                if quick && !request.quick {
                    evaluation.name = directory_name(&case, true);
                    evaluation
                        .title
                        .push_str(", on the quick plan (8 x 4 grains)");
                }
                variants.extend(evaluate_variants(&case, &root, &directory, data));
                evaluations.push((evaluation, directory));
            }
            Err(error) => {
                eprintln!("validate {}: {error}", case.name);
                failures.push((case.name.clone(), error));
            }
        }
    }
    validation::summary::write_summary(&evaluations, &variants, &failures, &results)?;
    println!("summary: {}", results.join("RESULTS.md").display());
    Ok(())
}

/// The variants `RUN.LABEL/` of the run in `directory` ([`variants`]), each evaluated against
/// the measurements and set beside the run's case file; a variant that cannot be evaluated is
/// reported and left out.
fn evaluate_variants(
    case: &ValidationCase,
    root: &Path,
    directory: &Path,
    data: &Path,
) -> Vec<(String, variants::Variant)> {
    let run = directory
        .file_name()
        .map(|name| name.to_string_lossy().into_owned())
        .unwrap_or_default();
    let Ok(run_case) = variants::case_text(directory) else {
        return Vec::new();
    };
    let mut found = Vec::new();
    for (label, path) in variants::directories(root, &run) {
        let evaluated = report::evaluate(case, &path, data).and_then(|evaluation| {
            let text = variants::case_text(&path)?;
            Ok(variants::Variant {
                label: label.clone(),
                evaluation,
                changes: variants::changes(&run_case, &text)?,
                normal_stiffness: [
                    variants::normal_stiffness(&run_case),
                    variants::normal_stiffness(&text),
                ],
            })
        });
        match evaluated {
            Ok(variant) => {
                println!("variant {run}.{label}: {}", variant.changes.join("; "));
                found.push((run.clone(), variant));
            }
            Err(error) => eprintln!("variant {run}.{label}: {error}"),
        }
    }
    found
}

/// A number with at most four significant decimals, trailing zeros dropped.
fn short(value: f64) -> String {
    let text = format!("{value:.4}");
    text.trim_end_matches('0').trim_end_matches('.').to_string()
}

fn print_list() {
    println!("# validation cases: name | what | checks (measured, tolerance)");
    for case in validation::registry(false) {
        let checks: Vec<String> = case
            .checks
            .iter()
            .map(|check| {
                format!(
                    "{} = {} {} ({})",
                    check.key,
                    short(check.measured),
                    check.unit,
                    check.tolerance.describe(check.unit)
                )
            })
            .collect();
        println!("{} | {} | {}", case.name, case.title, checks.join("; "));
        println!("    reference: {}", case.reference);
        for source in &case.sources {
            println!("    data: {} ({})", source.file, source.columns);
        }
    }
    println!(
        "# and any tunnel row of {} or mobile-bed row of {} by its condition name \
         (e.g. `sheetflow validate MA5010`); --quick runs every case on the small plan (8 x 4 grains), the steady ones also for a shorter time",
        validation::TUNNEL_TABLE.file,
        validation::EROSION_TABLE.file
    );
}

#[cfg(test)]
mod tests {
    use super::parse_plan;

    #[test]
    fn a_plan_reads_as_x_by_y_grain_diameters_of_at_least_one_cell() {
        assert_eq!(parse_plan("16x4"), Ok([16.0, 4.0]));
        assert_eq!(parse_plan("12 X 8.5"), Ok([12.0, 8.5]));
        for bad in ["16", "16x", "3x8", "16x-4", "ax4", "16xNaN"] {
            let error = parse_plan(bad).unwrap_err();
            assert!(
                error.contains("--plan") && error.contains("at least 4"),
                "{bad}: {error}"
            );
        }
    }
}
