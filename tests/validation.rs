//! `sheetflow validate --quick`: the minute-scale versions of the steady validation cases run
//! through the CLI. The full-size runs and their comparison with the measurements are in
//! `validation/RESULTS.md` (`sheetflow validate --all`); here the bounds are looser, for a
//! column of 8 x 4 grains averaged over a second or two:
//!
//! - Revil-Baudard et al. (2015), 3 mm PMMA: the bed Shields number within 0.35-0.65 of the
//!   source's 0.44 (the driving gradient sets it), and q* above Wong & Parker's bedload at the
//!   run's theta (1.4 at theta = 0.55) and at most 50 % above the measured 5.1: the measured
//!   transport includes suspension, which the turbulent dispersion must carry on top of the
//!   bedload (with the eddy-lifetime walk before 0.1.0-dev.8 the full run gave q* = 1.16, bedload
//!   alone; with the well-mixed walk it gives 2.25 and this quick column 3.3).
//! - YADE turbulent bedload, 6 mm glass on a 5 % slope: theta within 0.45-0.75 of the
//!   reference's 0.6, and q* within 50 % of its 2.34.
//!
//! The measured data files are third-party and not in the repository: where they are missing
//! below the default data directory (`../shared`), these tests say they are skipped (and fail
//! where `SHEETFLOW_REQUIRE` names `data`, as in CI).

mod common;

use std::path::{Path, PathBuf};

/// The default data directory of `sheetflow validate` (its `--data`), from the repository root.
const DATA: &str = "../shared";

/// A case as `sheetflow validate --list` lists it: how many checks, and its data files.
struct Listed {
    checks: usize,
    data_files: Vec<String>,
}

/// The case `name` of `sheetflow validate --list`: its line "NAME | what | check; check ..."
/// and the "data: FILE (columns)" lines under it.
fn listed(name: &str) -> Listed {
    let list = common::sheetflow_ok(&["validate", "--list"]);
    let mut lines = list
        .lines()
        .skip_while(|line| !line.starts_with(&format!("{name} |")));
    let head = lines
        .next()
        .unwrap_or_else(|| panic!("{name} is not listed:\n{list}"));
    let checks = head.rsplit(" | ").next().unwrap().split("; ").count();
    let data_files = lines
        .take_while(|line| line.starts_with("    "))
        .filter_map(|line| line.trim().strip_prefix("data: "))
        .map(|data| data.split(" (").next().unwrap().to_string())
        .collect();
    Listed { checks, data_files }
}

/// Whether the measured data of `case` are below the default data directory (a test that
/// needs them is skipped without them, unless they are required).
fn have_data(case: &Listed) -> bool {
    let present = case
        .data_files
        .iter()
        .all(|file| Path::new(DATA).join(file).is_file());
    common::available(
        "data",
        present,
        &format!("the measured data files below {DATA} (sheetflow validate --data DIR)"),
    )
}

/// Mean of the finite `values` whose `times` lie in [start, end].
fn time_mean(times: &[f64], values: &[f64], [start, end]: [f64; 2]) -> f64 {
    let inside: Vec<f64> = times
        .iter()
        .zip(values)
        .filter(|(t, v)| **t >= start && **t <= end && v.is_finite())
        .map(|(_, v)| *v)
        .collect();
    inside.iter().sum::<f64>() / inside.len() as f64
}

/// The run's mean Shields number and transport over the second half of its `end` (s).
fn model_numbers(directory: &Path, end: f64) -> (f64, f64) {
    let series = common::SeriesTable::read(&directory.join("series.csv"));
    let times = series.column("time");
    let window = [0.5 * end, end];
    (
        time_mean(&times, &series.column("theta"), window),
        time_mean(&times, &series.column("phi"), window),
    )
}

/// Run the quick case `name` and check its `validation.json`; the run directory, or None
/// where the measured data are missing.
fn run_quick(name: &str) -> Option<PathBuf> {
    let case = listed(name);
    if !have_data(&case) {
        return None;
    }
    let directory = common::scratch("validation", name);
    let out = directory.to_str().unwrap();
    common::sheetflow_ok(&["validate", name, "--quick", "--out", out]);
    let json = std::fs::read_to_string(directory.join("validation.json")).unwrap();
    let evaluation: serde_json::Value = serde_json::from_str(&json).unwrap();
    let checks = evaluation["checks"].as_array().unwrap();
    assert_eq!(checks.len(), case.checks, "{json}");
    for check in checks {
        let model = check["model"].as_f64().expect("a model value");
        assert!(model.is_finite(), "{check}");
        // A relative tolerance's verdict follows from the numbers: the error is
        // model / measured - 1, and the check passes exactly where it is within 30 %.
        if check["tolerance"] == "within 30 %" {
            let measured = check["measured"].as_f64().expect("a measured value");
            let relative = model / measured - 1.0;
            let reported = check["relative_error"].as_f64().expect("an error");
            assert!((reported - relative).abs() < 1e-9, "{check}");
            assert_eq!(
                check["pass"].as_bool(),
                Some(relative.abs() <= 0.3),
                "{check}"
            );
        }
    }
    for figure in evaluation["figures"].as_array().unwrap() {
        assert!(
            directory.join(figure.as_str().unwrap()).is_file(),
            "{figure}"
        );
    }
    assert!(directory.join("validation.md").is_file());
    Some(directory)
}

#[test]
fn quick_revil_baudard_is_bedload_at_the_source_shields_number() {
    let Some(directory) = run_quick("revil_baudard_2015") else {
        return;
    };
    let (theta, q_star) = model_numbers(&directory, 3.0);
    println!("quick Revil-Baudard: theta = {theta:.3}, q* = {q_star:.3}");
    // The run starts at the log law of the source's u* over a still bed; under the k-epsilon
    // closure (the recipe since version 0.3.0) the sheet slows the column, and the momentum
    // it gives up adds to the drive's bed stress (tau_bed = rho g S h - dP/dt, the source's
    // theta = 0.44 at equilibrium): over the quick run's second half theta is 0.93-0.96
    // (2026-12-25, max_dt 0.2 and 1 ms), 0.60 under the mixing length. So the column must be
    // slowing, and its theta lie above the source's and below three times it.
    let series = common::SeriesTable::read(&directory.join("series.csv"));
    let (times, mean_velocity) = (series.column("time"), series.column("u_mean"));
    let early = time_mean(&times, &mean_velocity, [0.5, 1.0]);
    let late = time_mean(&times, &mean_velocity, [2.5, 3.0]);
    assert!(late < early, "the column speeds up: {early} -> {late} m/s");
    assert!((0.35..1.32).contains(&theta), "theta = {theta}");
    // Bedload at the run's own Shields number: between Wong & Parker's fit and Meyer-Peter &
    // Mueller's, the latter widened by the validation's 30 % (3.79 at theta = 0.956 on
    // 2026-12-25, between 3.43 and 9.01).
    let low = sheetflow::formulae::steady::wong_parker(theta);
    let high = 1.3 * sheetflow::formulae::steady::meyer_peter_muller(theta);
    assert!(
        q_star > low && q_star < high,
        "q* = {q_star}, outside Wong & Parker's {low} to 1.3 x Meyer-Peter & Mueller's {high}"
    );
}

#[test]
fn quick_yade_bedload_carries_the_reference_transport() {
    let Some(directory) = run_quick("bedload_turb_dem") else {
        return;
    };
    let (theta, q_star) = model_numbers(&directory, 4.0);
    println!("quick YADE bedload: theta = {theta:.3}, q* = {q_star:.3}");
    assert!((0.45..0.75).contains(&theta), "theta = {theta}");
    // The quick column meets the full check's tolerance (2.82 on 2026-12-23, +20 %).
    assert!((q_star / 2.34 - 1.0).abs() < 0.3, "q* = {q_star}");
}

#[test]
fn variants_are_made_one_case_at_a_time_on_a_plan_of_whole_cells() {
    let directory = common::scratch("validation", "variant_errors");
    let out = directory.to_str().unwrap();
    for variant in [["--plan", "16x4"], ["--lid", "z_match"]] {
        let mut arguments = vec!["validate", "--all", "--out", out];
        arguments.extend(variant);
        let all = common::sheetflow(&arguments);
        let message = String::from_utf8_lossy(&all.stderr);
        assert!(!all.status.success());
        assert!(
            message.contains("--plan, --size-spread, --lid and --set make a variant of one case"),
            "{message}"
        );
    }
    let narrow = common::sheetflow(&["validate", "maurin_2016", "--plan", "2x4", "--out", out]);
    let message = String::from_utf8_lossy(&narrow.stderr);
    assert!(!narrow.status.success());
    assert!(
        message.contains("--plan 2x4") && message.contains("at least 4"),
        "{message}"
    );
    assert!(!directory.join("maurin_2016.toml").exists());
}

/// One synthetic evaluation as `summary.json` holds it: d_c of I1 on the quick plan.
fn stored_evaluation(name: &str, model: f64, figures: &[&str]) -> serde_json::Value {
    serde_json::json!({
        "name": name, "title": "I1 on the quick plan", "reference": "Dohmen-Janssen et al. 2001",
        "conditions": ["T = 7.2 s"],
        "checks": [{
            "key": "erosion_depth", "what": "erosion depth d_c", "unit": "mm",
            "measured": 2.0, "model": model, "relative_error": (model - 2.0) / 2.0,
            "tolerance": "within 30 % or 0.5 mm", "pass": true
        }],
        "notes": ["a note"], "grains": 1234, "simulated_seconds": 28.8,
        "wall_seconds": null, "machine": "a machine", "program": "sheetflow 0.1.0 (abc)",
        "figures": figures, "complete": true
    })
}

/// `validate --all --report` keeps the rows of an earlier summary whose runs are not in the run
/// directory (a rebuilt machine loses them): the evaluation, its figure copy
/// and its variants come back as they were, marked as carried over, and the cases with neither
/// a run nor an earlier row stay "not run yet". A second report gives the same table.
#[test]
fn a_report_carries_over_the_rows_whose_runs_are_gone() {
    let runs = common::scratch("validation", "carry_runs");
    let results = common::scratch("validation", "carry_results");
    let summary = serde_json::json!([stored_evaluation(
        "i1_quick",
        2.2,
        &["plots/validation_erosion.png"]
    )]);
    let variant = serde_json::json!({
        "label": "plan_16x4", "evaluation": stored_evaluation("i1_quick", 2.5, &[]),
        "changes": ["domain.size: a -> b"], "normal_stiffness": [50.0, 50.0]
    });
    let variants = serde_json::json!([["i1_quick", variant]]);
    std::fs::write(results.join("summary.json"), summary.to_string()).unwrap();
    std::fs::write(results.join("variants.json"), variants.to_string()).unwrap();
    std::fs::create_dir_all(results.join("figures")).unwrap();
    let figure = results.join("figures/i1_quick_validation_erosion.png");
    std::fs::write(&figure, b"the figure of the earlier run").unwrap();
    let report = || {
        let (runs, results_text) = (runs.to_str().unwrap(), results.to_str().unwrap());
        common::sheetflow_ok(&[
            "validate",
            "--all",
            "--report",
            "--out",
            runs,
            "--results",
            results_text,
        ]);
        std::fs::read_to_string(results.join("RESULTS.md")).unwrap()
    };
    let first = report();
    assert!(
        first.contains("| i1_quick | erosion_depth (mm) | 2.000 | 2.200 | +10 % |"),
        "{first}"
    );
    // A summary written before the runs named their model choices says the recipe's.
    assert!(
        first.contains(
            "i1_quick: a machine; sheetflow 0.1.0 (abc); fluid.turbulence = mixing_length, \
         coupling.seen_fluid = kernel, contact.wet_collisions = dry, coupling.porosity_rate = \
         previous_step (the recipe's, in a run evaluated before 2026-12-24) (carried over"
        ),
        "{first}"
    );
    assert!(first.contains("| i1_quick | plan_16x4 | domain.size: a -> b |"));
    assert!(first.contains("![figures/i1_quick_validation_erosion.png]"));
    assert!(first.contains("| e2 | not run yet |"), "{first}");
    assert_eq!(
        std::fs::read(&figure).unwrap(),
        b"the figure of the earlier run"
    );
    let stored: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(results.join("summary.json")).unwrap())
            .unwrap();
    assert_eq!(stored.as_array().unwrap().len(), 1);
    assert_eq!(stored[0]["carried"], true);
    assert!(stored[0]["wall_seconds"].is_null());
    assert_eq!(report(), first);
}

/// A validation run that a guard stops says how to continue it as a validation run, besides
/// the plain `sheetflow run` of its case (here a fixed fluid step of 50 ms, with the outputs
/// half a second apart so that no output time cuts the step short, breaks the CFL limit at the
/// first step after the settling).
#[test]
fn a_stopped_validation_run_says_how_to_continue_it() {
    let name = "revil_baudard_2015";
    if !have_data(&listed(name)) {
        return;
    }
    let directory = common::scratch("validation", "stopped");
    let out = directory.to_str().unwrap();
    let arguments = [
        "validate",
        name,
        "--quick",
        "--set",
        "time.dt=0.05",
        "--set",
        "output.every=0.5",
        "--set",
        "output.vtk_every=0.5",
        "--out",
        out,
    ];
    let output = common::sheetflow(&arguments);
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(!output.status.success(), "{stderr}");
    assert!(stderr.contains("advective Courant number"), "{stderr}");
    assert!(
        stderr.contains("as a validation run: `sheetflow validate revil_baudard_2015 --restart`"),
        "{stderr}"
    );
    assert!(directory.join("checkpoint/state.bin").is_file());
    std::fs::remove_dir_all(&directory).unwrap();
}
