//! `sheetflow validate --all`: every case of the set into DIR/NAME/, several at a time with
//! `--jobs`, then `RESULTS.md`, `summary.json`, `variants.json` and `figures/` into `--results`;
//! with `--report` (or for the cases `--only` leaves out) the earlier summary's rows where their
//! runs are gone.

use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use crate::validation::{self, ValidationCase, report, variants};

use super::{Leg, Request, RunFailure, Runner, Work, directory_name, print_evaluation};

/// The case whose run `--all` reports, and whether it is the quick version: for a case it does
/// not run (`--report`, or not named by `--only`) and with no full run of it in `root`, its
/// `--quick` run where there is one (the summary then names it NAME_quick).
fn run_to_report(case: ValidationCase, root: &Path, request: &Request) -> (ValidationCase, bool) {
    let has_run = |quick: bool, case: &ValidationCase| {
        root.join(directory_name(case, quick))
            .join("series.csv")
            .is_file()
    };
    if request.runs(&case.name) || request.quick || has_run(false, &case) {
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

/// What `--all` reports of one case of the set, in the set's order.
pub(super) enum Row {
    /// Its run is not in DIR (`--report`): the earlier summary's row, marked as carried, with
    /// its variants.
    Carried(Box<report::Evaluation>, Vec<(String, variants::Variant)>),
    /// To run as `leg` says and evaluate (the quick version with `quick`) in `directory`.
    Run {
        case: Box<ValidationCase>,
        quick: bool,
        directory: PathBuf,
        leg: Leg,
    },
    /// Neither run nor in the earlier summary.
    Missing(String),
}

pub(super) fn validate_all(request: &Request, data: &Path, run: Runner) -> Result<(), String> {
    let root = request
        .out
        .clone()
        .unwrap_or_else(|| Path::new("runs").join("validation"));
    let results = request.results.clone().unwrap_or_else(|| root.clone());
    let rows = rows_of_all(request, &root, &results)?;
    let to_run: Vec<(&ValidationCase, &Path, Leg)> = rows
        .iter()
        .filter_map(|row| match row {
            Row::Run {
                case,
                directory,
                leg,
                ..
            } => Some((&**case, directory.as_path(), *leg)),
            _ => None,
        })
        .collect();
    let work = Work { data, request, run };
    let several = request.jobs > 1;
    let outcomes = run_concurrently(to_run.len(), request.jobs, request.threads, &|k| {
        let (case, directory, leg) = to_run[k];
        let label = if several {
            file_name(directory)
        } else {
            String::new()
        };
        work.run_and_evaluate(case, directory, leg, &label)
    });
    refuse_interrupted(&to_run, &outcomes)?;
    let mut outcomes = outcomes.into_iter();
    let mut evaluations = Vec::new();
    let mut variants = Vec::new();
    let mut failures = Vec::new();
    for row in rows {
        match row {
            Row::Carried(evaluation, kept) => {
                variants.extend(kept);
                evaluations.push((*evaluation, results.clone()));
            }
            Row::Missing(name) => failures.push((name, "not run yet".to_string())),
            Row::Run {
                case,
                quick,
                directory,
                ..
            } => match outcomes.next().flatten() {
                Some(Ok(mut evaluation)) => {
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
                Some(Err(failure)) => {
                    eprintln!("validate {}: {}", case.name, failure.message);
                    failures.push((case.name.clone(), failure.message));
                }
                None => failures.push((case.name.clone(), "not started".to_string())),
            },
        }
    }
    validation::summary::write_summary(&evaluations, &variants, &failures, &results)?;
    println!("summary: {}", results.join("RESULTS.md").display());
    Ok(())
}

/// An error naming the runs a signal stopped (each checkpointed), with how to continue them.
fn refuse_interrupted<T>(
    to_run: &[(&ValidationCase, &Path, Leg)],
    outcomes: &[Option<Result<T, RunFailure>>],
) -> Result<(), String> {
    let interrupted: Vec<String> = to_run
        .iter()
        .zip(outcomes)
        .filter(|(_, outcome)| matches!(outcome, Some(Err(failure)) if failure.interrupted))
        .map(|((_, directory, _), _)| file_name(directory))
        .collect();
    if interrupted.is_empty() {
        return Ok(());
    }
    Err(format!(
        "validate --all stopped by a signal; {} checkpointed: `sheetflow validate --all \
         --restart` with the same options continues them and runs the cases not finished",
        interrupted.join(", ")
    ))
}

/// Every case of the set as `--all` treats it: run where the request runs it (every case,
/// or those `--only` names; none with `--report`); otherwise evaluated where its run is in
/// `root`, else carried over from the summary in `results`.
pub(super) fn rows_of_all(
    request: &Request,
    root: &Path,
    results: &Path,
) -> Result<Vec<Row>, String> {
    let registry = validation::registry(request.quick);
    if let Some(unknown) = request.only.iter().find(|only| {
        !registry
            .iter()
            .any(|case| case.name.eq_ignore_ascii_case(only))
    }) {
        let names: Vec<&str> = registry.iter().map(|case| case.name.as_str()).collect();
        return Err(format!(
            "--only {unknown}: no such case in the set; the set: {}",
            names.join(", ")
        ));
    }
    let (previous, previous_variants) = if request.report_only || !request.only.is_empty() {
        validation::summary::previous(results)?
    } else {
        (Vec::new(), Vec::new())
    };
    let mut rows = Vec::new();
    for case in registry {
        let runs = request.runs(&case.name);
        let (case, quick) = run_to_report(case, root, request);
        let directory = root.join(directory_name(&case, quick));
        if runs || directory.join("series.csv").is_file() {
            let leg = if runs {
                Leg::under_all(request, &directory)
            } else {
                Leg::None
            };
            rows.push(Row::Run {
                case: Box::new(case),
                quick,
                directory,
                leg,
            });
            continue;
        }
        // The run is not here: keep what the summary said of it before, if anything.
        let names = [directory_name(&case, false), directory_name(&case, true)];
        rows.push(match previous.iter().find(|e| names.contains(&e.name)) {
            Some(earlier) => {
                println!("{}: carried over from {}", earlier.name, results.display());
                let mut earlier = earlier.clone();
                earlier.carried = true;
                let kept = previous_variants
                    .iter()
                    .filter(|(run, _)| *run == earlier.name)
                    .cloned()
                    .collect();
                Row::Carried(Box::new(earlier), kept)
            }
            None => Row::Missing(case.name.clone()),
        });
    }
    Ok(rows)
}

/// The last component of a path, as text.
fn file_name(path: &Path) -> String {
    path.file_name()
        .map(|name| name.to_string_lossy().into_owned())
        .unwrap_or_default()
}

/// Results of `task(0..count)`, `jobs` at a time. With one job they run in turn on the calling
/// thread (and its pool); with more, each job is a thread that is the first worker of its own
/// pool of `threads` workers (default: the machine's cores shared out among the jobs) and takes
/// the next task when it is done with one. Once a task was stopped by a signal no other task
/// starts: those not started are None.
pub(super) fn run_concurrently<T: Send>(
    count: usize,
    jobs: usize,
    threads: Option<usize>,
    task: &(dyn Fn(usize) -> Result<T, RunFailure> + Sync),
) -> Vec<Option<Result<T, RunFailure>>> {
    let outcomes: Mutex<Vec<Option<Result<T, RunFailure>>>> =
        Mutex::new((0..count).map(|_| None).collect());
    let (next, stop) = (AtomicUsize::new(0), AtomicBool::new(false));
    let take_tasks = || {
        while !stop.load(Ordering::SeqCst) {
            let k = next.fetch_add(1, Ordering::SeqCst);
            if k >= count {
                break;
            }
            let outcome = task(k);
            if matches!(&outcome, Err(failure) if failure.interrupted) {
                stop.store(true, Ordering::SeqCst);
            }
            outcomes.lock().expect("no job panics holding the lock")[k] = Some(outcome);
        }
    };
    if jobs <= 1 {
        take_tasks();
        return outcomes.into_inner().expect("no job panicked");
    }
    let cores = std::thread::available_parallelism().map_or(1, usize::from);
    let threads = threads.unwrap_or((cores / jobs).max(1));
    std::thread::scope(|scope| {
        for _ in 0..jobs.min(count) {
            scope.spawn(|| {
                let pool = rayon::ThreadPoolBuilder::new()
                    .num_threads(threads)
                    .use_current_thread()
                    .build();
                match pool {
                    // The pool lives while this thread takes tasks, which run on it.
                    Ok(_pool) => take_tasks(),
                    Err(error) => {
                        eprintln!("validate --all: cannot start a job's worker threads: {error}");
                    }
                }
            });
        }
    });
    outcomes.into_inner().expect("no job panicked")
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
    let run = file_name(directory);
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
