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
//! `--all --jobs J` runs J cases at a time, each on its own pool of `--threads` workers: the
//! validation columns are small, so on a machine of many cores several one- or two-thread runs
//! side by side finish the set sooner than one run on every core at a time (the results do not
//! depend on the thread count). A run stopped by SIGINT or SIGTERM checkpoints, no further case
//! starts, and `--all --restart` continues every case from its checkpoint, running afresh the
//! cases that have none and only evaluating those that finished. `--all --only NAMES` runs
//! those cases alone; the others are evaluated where their runs are in DIR, else carried over.

use std::path::{Path, PathBuf};

use sheetflow::output::checkpoint;

use crate::validation::recipe::Drive;
use crate::validation::{self, ValidationCase, data, report};

mod all;
use all::validate_all;

/// What `validate` was asked to do (its command-line arguments).
#[derive(clap::Args)]
pub struct Request {
    /// A case of the set, or a tunnel / erosion condition by its name (e.g. B8, I1).
    pub name: Option<String>,
    /// List the cases with their references, checks and tolerances.
    #[arg(long)]
    pub list: bool,
    /// Run every case of the set into DIR/NAME/ and write RESULTS.md.
    #[arg(long)]
    pub all: bool,
    /// Every case on the small plan (8 x 4 grains): the steady ones also shorter.
    #[arg(long)]
    pub quick: bool,
    /// Only compare an existing run with the measurements (no run).
    #[arg(long = "report")]
    pub report_only: bool,
    /// Continue the run from its checkpoint in DIR before comparing.
    #[arg(long)]
    pub restart: bool,
    /// Replace an earlier run in the output directory (its outputs are removed first); without
    /// it a fresh run into a directory that holds a run is refused.
    #[arg(long, conflicts_with = "restart")]
    pub overwrite: bool,
    /// Output directory (default runs/validation/NAME, or runs/validation for --all).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Directory of the measured data (default ../shared).
    #[arg(long)]
    pub data: Option<PathBuf>,
    /// Where --all writes RESULTS.md, summary.json and figures/ (default: the output
    /// directory).
    #[arg(long)]
    pub results: Option<PathBuf>,
    /// The plan in grain diameters, e.g. --plan 16x4, in place of the recipe's (16 x 8,
    /// --quick 8 x 4): a variant for the sensitivity to the domain's size.
    #[arg(long, value_name = "XxY")]
    pub plan: Option<String>,
    /// Grains of a log-normal spread of sizes, its geometric standard deviation by mass
    /// (1-2; sieved sands state 1.29-1.33), around the source's D50 by mass, in place of
    /// equal spheres: a variant for the packing of the bed (run into `RUN.LABEL/` beside the
    /// case's run, e.g. `--out DIR/b8_quick.spread_1.3`, for `--all --report` to list it).
    #[arg(long, value_name = "SIGMA_G")]
    pub size_spread: Option<f64>,
    /// The lid's height over the bed's top, in mm, or `z_match`: the height where the source
    /// measured the free stream and the mean current that the run holds under its lid (a
    /// tunnel row of Kranenburg et al.'s table, where the recipe puts it since version 0.3.0),
    /// in place of the recipe's (z_match, or twice the wave boundary layer where the source
    /// states none): a variant for where the held current stands (oscillatory cases; run into
    /// `RUN.LABEL/`, e.g. `--out DIR/b7_quick.lid_50`).
    #[arg(long, value_name = "MM|z_match")]
    pub lid: Option<String>,
    /// Override a value of the recipe's case file, e.g. --set contact.impact_speed=0.4
    /// (repeatable): a variant for a sensitivity study, recorded in the case file.
    #[arg(long = "set", value_name = "KEY.PATH=VALUE")]
    pub overrides: Vec<String>,
    /// With --all: how many cases run at once (at least 1), each on --threads workers
    /// (default: the cores shared out among them).
    #[arg(long, default_value_t = 1)]
    pub jobs: usize,
    /// Workers per run (default: the machine's cores, shared out among the jobs).
    #[arg(long)]
    pub threads: Option<usize>,
    /// With --all: run only these cases of the set (comma-separated names as `--list`
    /// gives them, e.g. --only b8,b11,c11); the others are evaluated where their runs are
    /// in DIR, else carried over from the summary in --results.
    #[arg(long, value_delimiter = ',', value_name = "NAME,...")]
    pub only: Vec<String>,
}

impl Request {
    /// Whether `--all` runs the case `name` (with `--report` it runs none).
    fn runs(&self, name: &str) -> bool {
        !self.report_only
            && (self.only.is_empty()
                || self.only.iter().any(|only| only.eq_ignore_ascii_case(name)))
    }
}

/// Why a run did not finish: the message, and whether a signal stopped it (its state is then
/// checkpointed).
#[derive(Debug)]
pub struct RunFailure {
    pub message: String,
    pub interrupted: bool,
}

impl From<String> for RunFailure {
    fn from(message: String) -> RunFailure {
        RunFailure {
            message,
            interrupted: false,
        }
    }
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
/// command's own function); its lines to the terminal begin with the label when it is not
/// empty (several runs at once).
pub type Runner<'a> = &'a (dyn Fn(&Path, &Path, bool, &str) -> Result<(), RunFailure> + Sync);

pub fn validate(request: &Request, run: Runner) -> Result<(), String> {
    let data = data::data_directory(request.data.as_deref());
    if request.list {
        print_list();
        return Ok(());
    }
    if request.jobs == 0 {
        return Err("--jobs must be at least 1".into());
    }
    if request.jobs > 1 && !request.all {
        return Err("--jobs runs several cases of --all at once; one case takes --threads".into());
    }
    if !request.only.is_empty() && !request.all {
        return Err(
            "--only picks cases of --all (`sheetflow validate --all --only b8,b11`)".into(),
        );
    }
    if request.all {
        if request.plan.is_some()
            || request.size_spread.is_some()
            || request.lid.is_some()
            || !request.overrides.is_empty()
        {
            return Err(
                "--plan, --size-spread, --lid and --set make a variant of one case (`sheetflow \
                 validate NAME --plan ... --out DIR`); --all runs the recipe as it is"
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
    case.column.size_spread = request.size_spread.map(check_size_spread).transpose()?;
    if let Some(lid) = &request.lid {
        case.column.water_depth = Some(lid_water(lid, &case)?);
    }
    let default = Path::new("runs")
        .join("validation")
        .join(directory_name(&case, request.quick));
    let directory = request.out.clone().unwrap_or(default);
    let work = Work {
        data: &data,
        request,
        run,
    };
    let evaluation = work
        .run_and_evaluate(&case, &directory, Leg::asked(request), "")
        .map_err(|failure| failure.message)?;
    print_evaluation(&evaluation, &directory);
    Ok(())
}

/// Lowest and highest `--lid` (m over the bed's top): the recipe's least water, and a metre.
const LID_RANGE: [f64; 2] = [0.02, 1.0];

/// The water over the bed (m) that `--lid` asks of an oscillatory case: `z_match` where its
/// source states that height, else a height in mm within [`LID_RANGE`].
fn lid_water(text: &str, case: &ValidationCase) -> Result<f64, String> {
    let Drive::Oscillatory {
        matching_height, ..
    } = case.column.drive
    else {
        return Err(format!(
            "--lid {text}: {} is a steady case, whose water depth is its source's",
            case.name
        ));
    };
    if text.eq_ignore_ascii_case("z_match") {
        return matching_height.ok_or_else(|| {
            format!(
                "--lid z_match: the source of {} states no height for its velocities; give the \
                 lid's height over the bed in mm",
                case.name
            )
        });
    }
    let [lowest, highest] = LID_RANGE;
    text.trim()
        .parse::<f64>()
        .ok()
        .map(|millimetres| millimetres * 1e-3)
        .filter(|height| (lowest..=highest).contains(height))
        .ok_or_else(|| {
            format!(
                "--lid {text}: expected the lid's height over the bed in mm, from {} to {}, or \
                 z_match",
                lowest * 1e3,
                highest * 1e3
            )
        })
}

/// Largest geometric standard deviation of `--size-spread`: beyond it the log-normal's clipped
/// tails (sigma_g^-2 to sigma_g^2 times its median) hold grains of more than 16 times each
/// other's size, for which one contact stiffness and DEM step do not serve.
const MAX_SIZE_SPREAD: f64 = 2.0;

/// `--size-spread`'s value, if it lies in [1, MAX_SIZE_SPREAD].
fn check_size_spread(sigma_g: f64) -> Result<f64, String> {
    if (1.0..=MAX_SIZE_SPREAD).contains(&sigma_g) {
        Ok(sigma_g)
    } else {
        Err(format!(
            "--size-spread {sigma_g}: the geometric standard deviation must lie in [1, \
             {MAX_SIZE_SPREAD}] (sieved sands state 1.29-1.33)"
        ))
    }
}

fn directory_name(case: &ValidationCase, quick: bool) -> String {
    if quick {
        format!("{}_quick", case.name)
    } else {
        case.name.clone()
    }
}

/// What a case's run does before it is compared with the measurements.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Leg {
    /// Run from the start.
    Fresh,
    /// Continue from the checkpoint in the run directory.
    Continue,
    /// Nothing: `--report`, or a run `--all --restart` finds finished.
    None,
}

impl Leg {
    /// The leg the command line asks for: none with `--report`, from the checkpoint with
    /// `--restart`, else from the start.
    fn asked(request: &Request) -> Leg {
        match (request.report_only, request.restart) {
            (true, _) => Leg::None,
            (false, true) => Leg::Continue,
            (false, false) => Leg::Fresh,
        }
    }

    /// The leg of a case under `--all`: as asked, except that with `--restart` a run with no
    /// checkpoint starts afresh and a finished run (it has its `summary.json`) is only
    /// evaluated.
    fn under_all(request: &Request, directory: &Path) -> Leg {
        match Leg::asked(request) {
            Leg::Continue if !checkpoint::latest(directory).is_file() => Leg::Fresh,
            Leg::Continue if directory.join("summary.json").is_file() => Leg::None,
            leg => leg,
        }
    }
}

/// What every run of one `validate` command shares: the data directory, the request and the
/// function that runs a case file.
struct Work<'a> {
    data: &'a Path,
    request: &'a Request,
    run: Runner<'a>,
}

impl Work<'_> {
    /// Build the case file into `directory`, run it there as `leg` says and compare the
    /// outputs with the measurements.
    fn run_and_evaluate(
        &self,
        case: &ValidationCase,
        directory: &Path,
        leg: Leg,
        label: &str,
    ) -> Result<report::Evaluation, RunFailure> {
        let request = self.request;
        // Fail before a long run when the measurements are not at hand.
        for source in &case.sources {
            data::read(self.data, source)?;
        }
        if leg != Leg::None {
            std::fs::create_dir_all(directory)
                .map_err(|error| format!("cannot create {}: {error}", directory.display()))?;
            let path = directory.join(format!("{}.toml", case.name));
            let mut text = case.column.case_text(&case.title);
            if !request.overrides.is_empty() {
                text =
                    sheetflow::case::with_overrides(&text, &request.overrides, "the recipe's case")
                        .map_err(|error| error.to_string())?;
            }
            std::fs::write(&path, text)
                .map_err(|error| format!("cannot write {}: {error}", path.display()))?;
            eprintln!("validate {}: case file {}", case.name, path.display());
            (self.run)(&path, directory, leg == Leg::Continue, label).map_err(|failure| {
                RunFailure {
                    message: format!(
                        "{}\nas a validation run: `sheetflow validate {} --restart` with the \
                         options it ran with continues it (a time-step setting may change with \
                         --set)",
                        failure.message, case.name
                    ),
                    interrupted: failure.interrupted,
                }
            })?;
        }
        Ok(report::evaluate(case, directory, self.data)?)
    }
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
    use super::all::{Row, rows_of_all, run_concurrently};
    use super::{Leg, Request, RunFailure, lid_water, parse_plan, validate};
    use std::sync::atomic::{AtomicUsize, Ordering};

    fn request(report_only: bool, restart: bool) -> Request {
        Request {
            name: None,
            list: false,
            all: true,
            quick: true,
            report_only,
            restart,
            overwrite: false,
            out: None,
            data: None,
            results: None,
            plan: None,
            size_spread: None,
            lid: None,
            overrides: Vec::new(),
            jobs: 2,
            threads: None,
            only: Vec::new(),
        }
    }

    #[test]
    fn only_runs_the_named_cases_and_evaluates_or_carries_over_the_others() {
        let root = std::env::temp_dir().join(format!("sheetflow-only-{}", std::process::id()));
        // A finished run of I1 is in the directory; no summary to carry rows from.
        let i1 = root.join("i1_quick");
        std::fs::create_dir_all(&i1).unwrap();
        std::fs::write(i1.join("series.csv"), b"t\n").unwrap();
        let mut only = request(false, false);
        only.only = vec!["B8".into(), "c11".into()];
        let rows = rows_of_all(&only, &root, &root).unwrap();
        let set = crate::validation::registry(true).len();
        assert_eq!(rows.len(), set, "every case of the set has its row");
        let (mut fresh, mut evaluated, mut missing) = (Vec::new(), Vec::new(), 0);
        for row in &rows {
            match row {
                Row::Run {
                    case,
                    leg: Leg::Fresh,
                    ..
                } => fresh.push(case.name.clone()),
                Row::Run {
                    directory,
                    leg: Leg::None,
                    ..
                } => evaluated.push(directory.clone()),
                Row::Missing(name) => {
                    assert!(!["b8", "c11", "i1"].contains(&name.as_str()), "{name}");
                    missing += 1;
                }
                _ => panic!("nothing to carry over or continue"),
            }
        }
        assert_eq!(
            fresh,
            ["b8", "c11"],
            "the named cases run, in the set's order"
        );
        assert_eq!(
            evaluated,
            [i1],
            "a case not named is evaluated from its run"
        );
        assert_eq!(missing, set - 3);
        // Without --only every case runs.
        let all = rows_of_all(&request(false, false), &root, &root).unwrap();
        assert!(all.iter().all(|row| matches!(
            row,
            Row::Run {
                leg: Leg::Fresh,
                ..
            }
        )));
        // A name outside the set, and --only without --all, are refused.
        only.only = vec!["b9".into()];
        let error = rows_of_all(&only, &root, &root).err().unwrap();
        assert!(
            error.contains("--only b9") && error.contains("b11"),
            "{error}"
        );
        (only.all, only.jobs) = (false, 1);
        let error = validate(&only, &|_, _, _, _| Ok(())).unwrap_err();
        assert!(
            error.contains("--only") && error.contains("--all"),
            "{error}"
        );
        std::fs::remove_dir_all(&root).unwrap();
    }

    #[test]
    fn all_with_restart_continues_checkpointed_runs_and_leaves_finished_ones_alone() {
        let root = std::env::temp_dir().join(format!("sheetflow-legs-{}", std::process::id()));
        let (fresh, interrupted, finished) = (
            root.join("fresh"),
            root.join("interrupted"),
            root.join("finished"),
        );
        for directory in [&interrupted, &finished] {
            std::fs::create_dir_all(directory.join("checkpoint")).unwrap();
            std::fs::write(sheetflow::output::checkpoint::latest(directory), b"state").unwrap();
        }
        std::fs::write(finished.join("summary.json"), b"{}").unwrap();
        let restart = request(false, true);
        assert_eq!(Leg::under_all(&restart, &fresh), Leg::Fresh);
        assert_eq!(Leg::under_all(&restart, &interrupted), Leg::Continue);
        assert_eq!(Leg::under_all(&restart, &finished), Leg::None);
        // Without --restart every case runs from the start; with --report none runs.
        for directory in [&fresh, &interrupted, &finished] {
            assert_eq!(
                Leg::under_all(&request(false, false), directory),
                Leg::Fresh
            );
            assert_eq!(Leg::under_all(&request(true, true), directory), Leg::None);
        }
        std::fs::remove_dir_all(&root).unwrap();
    }

    /// Four tasks of 0.2 s that record how many run at once and on how many workers.
    fn four_tasks(jobs: usize, threads: Option<usize>) -> (Vec<(usize, usize)>, usize) {
        let (running, most) = (AtomicUsize::new(0), AtomicUsize::new(0));
        let outcomes = run_concurrently(4, jobs, threads, &|k| {
            let now = running.fetch_add(1, Ordering::SeqCst) + 1;
            most.fetch_max(now, Ordering::SeqCst);
            // A parallel loop inside the task runs on the task's own pool.
            let sum: usize = rayon::iter::ParallelIterator::sum(
                rayon::iter::IntoParallelIterator::into_par_iter(0..1000_usize),
            );
            std::thread::sleep(std::time::Duration::from_millis(200));
            running.fetch_sub(1, Ordering::SeqCst);
            Ok::<_, RunFailure>((k + sum, rayon::current_num_threads()))
        });
        let results = outcomes.into_iter().map(|o| o.unwrap().unwrap()).collect();
        (results, most.into_inner())
    }

    #[test]
    fn jobs_run_side_by_side_each_on_its_own_workers_and_report_in_order() {
        let (results, most) = four_tasks(2, Some(1));
        assert_eq!(most, 2, "two jobs run two tasks at once");
        for (k, (value, workers)) in results.into_iter().enumerate() {
            assert_eq!(value, k + 499_500, "task {k}'s result in its place");
            assert_eq!(workers, 1, "task {k} on a pool of --threads workers");
        }
        let (results, most) = four_tasks(2, Some(2));
        assert_eq!(most, 2);
        assert!(results.iter().all(|&(_, workers)| workers == 2));
        let (_, most) = four_tasks(1, None);
        assert_eq!(most, 1, "one job runs the tasks in turn");
    }

    #[test]
    fn no_task_starts_after_one_was_stopped_by_a_signal() {
        let outcomes = run_concurrently(4, 1, None, &|k| match k {
            1 => Err(RunFailure {
                message: "interrupted".into(),
                interrupted: true,
            }),
            _ => Ok(k),
        });
        assert!(matches!(outcomes[0], Some(Ok(0))));
        assert!(matches!(&outcomes[1], Some(Err(failure)) if failure.interrupted));
        assert!(outcomes[2].is_none() && outcomes[3].is_none());
        // A failure that is not a signal does not stop the others.
        let outcomes = run_concurrently(3, 2, Some(1), &|k| match k {
            0 => Err(RunFailure::from(String::from("diverged"))),
            _ => Ok(k),
        });
        assert!(matches!(&outcomes[0], Some(Err(failure)) if !failure.interrupted));
        assert!(matches!(outcomes[1], Some(Ok(1))) && matches!(outcomes[2], Some(Ok(2))));
    }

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

    /// `--lid z_match` puts a tunnel row's lid where its source measured the current (B7:
    /// 200 mm over the bed's top, within one layer of the column); a height in mm sets it; a
    /// source with no stated height, a steady case and a height out of range are refused.
    #[test]
    fn the_lid_variant_stands_where_it_is_asked() {
        let case = |name: &str| {
            crate::validation::registry(true)
                .into_iter()
                .find(|case| case.name == name)
                .expect("a case of the set")
        };
        let mut b7 = case("b7");
        assert_eq!(lid_water("z_match", &b7), Ok(0.2));
        assert_eq!(lid_water("150", &b7), Ok(0.15));
        b7.column.water_depth = Some(lid_water("z_match", &b7).unwrap());
        let text = b7.column.case_text(&b7.title);
        let parsed = sheetflow::case::parse(&text, &[], "b7").unwrap();
        let resolved = sheetflow::case::resolve(parsed, std::path::Path::new(".")).unwrap();
        let diameter = 2.1e-4;
        let bed_top = diameter + crate::validation::recipe::bed_depth(diameter, 1.03);
        let layer = resolved.domain.size[2] / resolved.domain.cells[2] as f64;
        let lid_over_bed = resolved.domain.size[2] - bed_top;
        assert!(
            (0.0..layer).contains(&(lid_over_bed - 0.2)),
            "{lid_over_bed} m over the bed"
        );
        for refused in ["5", "2000", "high"] {
            let error = lid_water(refused, &b7).unwrap_err();
            assert!(error.contains("in mm, from 20 to 1000"), "{error}");
        }
        let i1 = case("i1");
        assert!(
            lid_water("z_match", &i1)
                .unwrap_err()
                .contains("states no height")
        );
        assert_eq!(lid_water("100", &i1), Ok(0.1));
        let steady = case("shields_0_1");
        assert!(
            lid_water("100", &steady)
                .unwrap_err()
                .contains("steady case")
        );
    }
}
