//! The written reports: `validation.md` and `validation.json` of one case, and `RESULTS.md`,
//! `summary.json`, `variants.json` and `figures/validation_summary.png` of a set of cases.

use std::path::{Path, PathBuf};

use super::report::{CheckResult, Evaluation};
use super::variants::Variant;
use sheetflow::output::plot::{RatioChart, Series};
use sheetflow::output::write_atomic;

fn format_value(value: f64) -> String {
    if !value.is_finite() {
        "-".into()
    } else if value != 0.0 && (value.abs() >= 1e4 || value.abs() < 1e-2) {
        format!("{value:.3e}")
    } else {
        format!("{value:.3}")
    }
}

fn percent(value: f64) -> String {
    if value.is_finite() {
        format!("{:+.0} %", 100.0 * value)
    } else {
        "-".into()
    }
}

/// `validation.md` of one case.
pub fn markdown(evaluation: &Evaluation) -> String {
    let mut text = format!(
        "# {}\n\n{}\n\n## Conditions\n\n",
        evaluation.title, evaluation.reference
    );
    for line in &evaluation.conditions {
        text.push_str(&format!("- {line}\n"));
    }
    text.push_str("\n## Checks\n\n| check | unit | measured | model | error | tolerance | result |\n|---|---|---|---|---|---|---|\n");
    for check in &evaluation.checks {
        text.push_str(&format!(
            "| {} | {} | {} | {} | {} | {} | {} |\n",
            check.what,
            check.unit,
            format_value(check.measured),
            format_value(check.model),
            percent(check.relative_error),
            check.tolerance,
            if check.pass { "pass" } else { "FAIL" }
        ));
    }
    text.push_str("\n## Notes\n\n");
    for line in &evaluation.notes {
        text.push_str(&format!("- {line}\n"));
    }
    text.push_str(&format!(
        "\n## Run\n\n- {} grains, {:.2} s simulated in {:.0} s of wall time\n- {}\n- {}\n- {}\n\n",
        evaluation.grains,
        evaluation.simulated_seconds,
        evaluation.wall_seconds,
        evaluation.machine,
        evaluation.program,
        evaluation.model
    ));
    for figure in &evaluation.figures {
        text.push_str(&format!("![{figure}]({figure})\n"));
    }
    text
}

pub(super) fn write_reports(evaluation: &Evaluation, run: &Path) -> Result<(), String> {
    let json = serde_json::to_string_pretty(evaluation)
        .map_err(|error| format!("cannot encode validation.json: {error}"))?;
    for (name, bytes) in [
        ("validation.md", markdown(evaluation).into_bytes()),
        ("validation.json", json.into_bytes()),
    ] {
        let path = run.join(name);
        write_atomic(&path, &bytes)
            .map_err(|error| format!("cannot write {}: {error}", path.display()))?;
    }
    Ok(())
}

fn stiffness(value: Option<f64>) -> String {
    value.map_or_else(|| "-".into(), |k| format!("{k:.3}"))
}

/// The section of RESULTS.md that sets each variant of a run ([`super::variants`]) beside
/// the run: what differs, k_n, grains, every check of both and the change between them.
fn sensitivity_table(
    evaluations: &[(Evaluation, PathBuf)],
    variants: &[(String, Variant)],
) -> String {
    if variants.is_empty() {
        return String::new();
    }
    let mut text = String::from(
        "\n## Sensitivity\n\nEach variant is the same case run again with the keys named \
         changed (`sheetflow validate NAME --plan XxY` or `--set KEY=VALUE`, into RUN.LABEL/ \
         beside the run): the contact stiffness through the impact speed of the target \
         overlap, the domain's size through the plan.\n\n| run | variant | differs from the \
         run | k_n (N/m) | grains | check | model (run) | model (variant) | change | wall time \
         of the variant (s) |\n|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for (run, variant) in variants {
        let Some((main, _)) = evaluations.iter().find(|(e, _)| &e.name == run) else {
            continue;
        };
        let mut changes = variant.changes.clone();
        if variant.evaluation.program != main.program {
            changes.push(format!(
                "program: {} -> {}",
                main.program, variant.evaluation.program
            ));
        }
        let changes = if changes.is_empty() {
            "nothing".to_string()
        } else {
            changes.join("; ")
        };
        let [k_run, k_variant] = variant.normal_stiffness;
        for check in &variant.evaluation.checks {
            let Some(reference) = main.checks.iter().find(|c| c.key == check.key) else {
                continue;
            };
            let change = if reference.model != 0.0 {
                (check.model - reference.model) / reference.model.abs()
            } else {
                f64::NAN
            };
            let incomplete = if variant.evaluation.complete {
                ""
            } else {
                " (run incomplete)"
            };
            text.push_str(&format!(
                "| {run} | {}{incomplete} | {changes} | {} -> {} | {} -> {} | {} | {} | {} | {} | {:.0} |\n",
                variant.label,
                stiffness(k_run),
                stiffness(k_variant),
                main.grains,
                variant.evaluation.grains,
                check.key,
                format_value(reference.model),
                format_value(check.model),
                percent(change),
                variant.evaluation.wall_seconds
            ));
        }
    }
    text
}

/// The evaluations of a summary, as `RESULTS.md`'s table lists them.
pub const SUMMARY_FILE: &str = "summary.json";
/// The variants of a summary's runs, by run name (the Sensitivity table).
pub const VARIANTS_FILE: &str = "variants.json";

/// The evaluations of a set of cases and the variants of their runs, by run name.
pub type Summary = (Vec<Evaluation>, Vec<(String, Variant)>);

/// The evaluations and variants of the summary written before into `directory`, if there is
/// one: what `validate --all --report` carries over for runs that are not at hand. A summary
/// without `variants.json` (written before there was one) has no variants.
pub fn previous(directory: &Path) -> Result<Summary, String> {
    let read = |name: &str| -> Result<Option<String>, String> {
        let path = directory.join(name);
        if !path.is_file() {
            return Ok(None);
        }
        std::fs::read_to_string(&path)
            .map(Some)
            .map_err(|error| format!("cannot read {}: {error}", path.display()))
    };
    let decode_error = |name: &str, error: serde_json::Error| {
        format!("cannot read {}: {error}", directory.join(name).display())
    };
    let evaluations = match read(SUMMARY_FILE)? {
        Some(text) => {
            serde_json::from_str(&text).map_err(|error| decode_error(SUMMARY_FILE, error))?
        }
        None => Vec::new(),
    };
    let variants = match read(VARIANTS_FILE)? {
        Some(text) => {
            serde_json::from_str(&text).map_err(|error| decode_error(VARIANTS_FILE, error))?
        }
        None => Vec::new(),
    };
    Ok((evaluations, variants))
}

/// `RESULTS.md`, `summary.json`, `variants.json` and `figures/` of a set of evaluations (with the variants of
/// their runs, by run name), into `directory`; each case's figures are copied as `figures/<case>_<figure>.png`.
pub fn write_summary(
    evaluations: &[(Evaluation, PathBuf)],
    variants: &[(String, Variant)],
    failures: &[(String, String)],
    directory: &Path,
) -> Result<(), String> {
    let figures = directory.join("figures");
    std::fs::create_dir_all(&figures)
        .map_err(|error| format!("cannot create {}: {error}", figures.display()))?;
    let mut text = results_table(evaluations, failures);
    text.push_str(&sensitivity_table(evaluations, variants));
    text.push_str(&model_choices(evaluations));
    text.push_str(&notes_per_case(evaluations, directory)?);
    let image = ratio_chart(evaluations)
        .render()
        .map_err(|error| format!("cannot draw the summary figure: {error}"))?;
    write_atomic(&figures.join("validation_summary.png"), &image)
        .map_err(|error| format!("cannot write the summary figure: {error}"))?;
    text.push_str("\n![figures/validation_summary.png](figures/validation_summary.png)\n");
    let json =
        serde_json::to_string_pretty(&evaluations.iter().map(|(e, _)| e).collect::<Vec<_>>())
            .map_err(|error| format!("cannot encode summary.json: {error}"))?;
    let variants_json = serde_json::to_string_pretty(variants)
        .map_err(|error| format!("cannot encode {VARIANTS_FILE}: {error}"))?;
    for (name, bytes) in [
        ("RESULTS.md", text.into_bytes()),
        (SUMMARY_FILE, json.into_bytes()),
        (VARIANTS_FILE, variants_json.into_bytes()),
    ] {
        let path = directory.join(name);
        write_atomic(&path, &bytes)
            .map_err(|error| format!("cannot write {}: {error}", path.display()))?;
    }
    Ok(())
}

/// RESULTS.md's head and its table: one row per check, then the cases that did not run.
fn results_table(evaluations: &[(Evaluation, PathBuf)], failures: &[(String, String)]) -> String {
    let mut text = String::from(
        "# Validation results\n\nMade by `sheetflow validate --all` (see docs/validation.md); \
         every case is built by one recipe (`src/bin/sheetflow/validation/recipe.rs`), with no \
         parameter tuned per case. A case that misses its tolerance stays here as a FAIL, with \
         what was found about why in its notes. Each run names the program that made it (the \
         list below the table); validation/README.md tells which runs predate a change of the \
         recipe or the model.\n\n| case | check | measured | model | error | \
         tolerance | result | grains | wall time (s) |\n|---|---|---|---|---|---|---|---|---|\n",
    );
    for (evaluation, _) in evaluations {
        for check in &evaluation.checks {
            let unit = if check.unit.is_empty() {
                String::new()
            } else {
                format!(" ({})", check.unit)
            };
            let result = match (check.pass, evaluation.complete) {
                (true, true) => "pass",
                (false, true) => "FAIL",
                (true, false) => "pass (run incomplete)",
                (false, false) => "FAIL (run incomplete)",
            };
            text.push_str(&format!(
                "| {} | {}{unit} | {} | {} | {} | {} | {result} | {} | {:.0} |\n",
                evaluation.name,
                check.key,
                format_value(check.measured),
                format_value(check.model),
                percent(check.relative_error),
                check.tolerance,
                evaluation.grains,
                evaluation.wall_seconds
            ));
        }
    }
    for (name, error) in failures {
        text.push_str(&format!("| {name} | {error} | | | | | not run | | |\n"));
    }
    text
}

/// The list of each run's machine, program and model choices.
fn model_choices(evaluations: &[(Evaluation, PathBuf)]) -> String {
    let mut text = String::from("\nMachine, program and model choices of each run:\n\n");
    for (evaluation, _) in evaluations {
        let carried = if evaluation.carried {
            " (carried over from the previous summary: its run directory was not at hand)"
        } else {
            ""
        };
        let model = if evaluation.model.is_empty() {
            "fluid.turbulence = mixing_length, coupling.seen_fluid = kernel, contact.wet_collisions \
             = dry, coupling.porosity_rate = previous_step (the recipe's, in a run evaluated \
             before 2026-12-24)"
        } else {
            &evaluation.model
        };
        text.push_str(&format!(
            "- {}: {}; {}; {model}{carried}\n",
            evaluation.name, evaluation.machine, evaluation.program
        ));
    }
    text
}

/// Each case's notes and figures, the figures copied into `directory`'s `figures/`.
fn notes_per_case(
    evaluations: &[(Evaluation, PathBuf)],
    directory: &Path,
) -> Result<String, String> {
    let mut text = String::from("\n## Notes per case\n");
    for (evaluation, run) in evaluations {
        text.push_str(&format!(
            "\n### {}\n\n{}\n\n",
            evaluation.name, evaluation.title
        ));
        for line in &evaluation.notes {
            text.push_str(&format!("- {line}\n"));
        }
        text.push('\n');
        for figure in &evaluation.figures {
            let name = Path::new(figure)
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default();
            let copy = format!("figures/{}_{name}", evaluation.name);
            // A carried-over evaluation keeps the copy made when its run was at hand.
            let kept = evaluation.carried && directory.join(&copy).is_file();
            if !kept {
                std::fs::copy(run.join(figure), directory.join(&copy))
                    .map_err(|error| format!("cannot copy {figure}: {error}"))?;
            }
            text.push_str(&format!("![{copy}]({copy})\n"));
        }
    }
    Ok(text)
}

/// The summary figure: every check with a measured value other than zero on its own row, the
/// table's first at the top, with its model / measured and, for a tunnel row, the source's 1DV
/// model's.
fn ratio_chart(evaluations: &[(Evaluation, PathBuf)]) -> RatioChart {
    let checks: Vec<(&Evaluation, &CheckResult)> = evaluations
        .iter()
        .flat_map(|(evaluation, _)| {
            evaluation
                .checks
                .iter()
                .map(move |check| (evaluation, check))
        })
        .filter(|(_, check)| check.measured != 0.0)
        .collect();
    let top = checks.len() as f64 - 1.0;
    let (mut rows, mut ratios, mut references) = (Vec::new(), Vec::new(), Vec::new());
    for (index, (evaluation, check)) in checks.iter().enumerate() {
        let row = top - index as f64;
        rows.push(format!("{} {}", evaluation.name, check.key));
        ratios.push((row, check.model / check.measured));
        if let Some(reference) = check.reference_model {
            references.push((row, reference / check.measured));
        }
    }
    rows.reverse();
    RatioChart {
        title: "model / measured, every check (log scale)".into(),
        rows,
        series: vec![
            Series {
                label: "sheetflow".into(),
                points: ratios,
            },
            Series {
                label: "1DV model, closed tunnel (Kranenburg et al. 2013)".into(),
                points: references,
            },
        ],
        guides: vec![0.7, 1.0, 1.3],
    }
}
