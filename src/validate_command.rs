//! `sheetflow validate`: list, run and report the validation cases (src/validation).
//!
//! `validate NAME` builds the case file from the recipe into `DIR/NAME.toml`, runs it as
//! `sheetflow run` would (outputs in DIR), then compares the outputs with the measurements
//! read from the data directory and writes `validation.md`, `validation.json` and the overlay
//! figures. `--report` only compares (a finished or interrupted run); `--restart` continues a
//! run from its checkpoint first. `--all` does every case of the set into DIR/NAME/ and writes
//! `RESULTS.md`, `summary.json` and `figures/` into `--results` (default DIR).

use std::path::{Path, PathBuf};

use sheetflow::validation::{self, ValidationCase, data, report};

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
        return validate_all(request, &data, run);
    }
    let Some(name) = &request.name else {
        return Err("say which case (`sheetflow validate --list`), or --all".into());
    };
    let case = validation::find(name, request.quick, &data)?;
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
        std::fs::write(&path, case.column.case_text(&case.title))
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
    let mut evaluations = Vec::new();
    let mut failures = Vec::new();
    for case in validation::registry(request.quick) {
        let (case, quick) = run_to_report(case, &root, request);
        let directory = root.join(directory_name(&case, quick));
        if request.report_only && !directory.join("series.csv").is_file() {
            failures.push((case.name.clone(), "not run yet".to_string()));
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
                evaluations.push((evaluation, directory));
            }
            Err(error) => {
                eprintln!("validate {}: {error}", case.name);
                failures.push((case.name.clone(), error));
            }
        }
    }
    let results = request.results.clone().unwrap_or(root);
    validation::summary::write_summary(&evaluations, &failures, &results)?;
    println!("summary: {}", results.join("RESULTS.md").display());
    Ok(())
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
