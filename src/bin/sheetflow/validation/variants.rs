//! Variants of a validation run, for the sensitivity studies: the same case run again with
//! other values of some keys (`validate NAME --plan XxY` for the domain's size, `--set
//! contact.impact_speed=...` for the contact stiffness, any `--set` for another key), kept
//! next to the case's own run as `RUN.LABEL/` (e.g. `b8_quick.impact_0.40/` beside
//! `b8_quick/`). `validate --all --report` evaluates each one and lists it in RESULTS.md beside
//! the case's run, with the keys in which the two resolved case files (`case.toml`) differ.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use super::report::Evaluation;
use sheetflow::case::{self, dem};

/// One variant of a case's run, evaluated.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct Variant {
    /// The directory name after `RUN.`.
    pub label: String,
    pub evaluation: Evaluation,
    /// The keys whose values differ from the case's run, as `key: value of the run -> value
    /// of the variant`.
    pub changes: Vec<String>,
    /// k_n of the linear contact law (N/m) of the case's run and of the variant.
    pub normal_stiffness: [Option<f64>; 2],
}

/// The variants `RUN.LABEL/` of the run `RUN` in `root` that have outputs, by label.
pub fn directories(root: &Path, run: &str) -> Vec<(String, PathBuf)> {
    let prefix = format!("{run}.");
    let Ok(entries) = std::fs::read_dir(root) else {
        return Vec::new();
    };
    let mut found: Vec<(String, PathBuf)> = entries
        .filter_map(|entry| entry.ok())
        .filter_map(|entry| {
            let name = entry.file_name().to_string_lossy().into_owned();
            let label = name.strip_prefix(&prefix)?.to_string();
            let path = entry.path();
            (!label.is_empty() && path.join("series.csv").is_file()).then_some((label, path))
        })
        .collect();
    found.sort();
    found
}

/// Every leaf of a TOML table by its dotted key.
fn leaves(table: &toml::Table, prefix: &str, out: &mut BTreeMap<String, String>) {
    for (key, value) in table {
        let path = if prefix.is_empty() {
            key.clone()
        } else {
            format!("{prefix}.{key}")
        };
        match value {
            toml::Value::Table(inner) => leaves(inner, &path, out),
            other => {
                out.insert(path, other.to_string());
            }
        }
    }
}

/// The keys in which two case texts differ, as `key: a -> b` (`(none)` where a text lacks it).
pub fn changes(run: &str, variant: &str) -> Result<Vec<String>, String> {
    let flat = |text: &str| -> Result<BTreeMap<String, String>, String> {
        let table: toml::Table = toml::from_str(text).map_err(|error| error.to_string())?;
        let mut out = BTreeMap::new();
        leaves(&table, "", &mut out);
        Ok(out)
    };
    let (a, b) = (flat(run)?, flat(variant)?);
    let none = String::from("(none)");
    let mut keys: Vec<&String> = a.keys().chain(b.keys()).collect();
    keys.sort();
    keys.dedup();
    Ok(keys
        .into_iter()
        .filter(|key| a.get(*key) != b.get(*key))
        .map(|key| {
            format!(
                "{key}: {} -> {}",
                a.get(key).unwrap_or(&none),
                b.get(key).unwrap_or(&none)
            )
        })
        .collect())
}

/// k_n (N/m) of the linear contact law of a case text; None for another law or a text that
/// does not parse.
pub fn normal_stiffness(text: &str) -> Option<f64> {
    let parsed = case::parse(text, &[], "case.toml").ok()?;
    dem::linear_normal_stiffness(&parsed)
}

/// The resolved case file of a run directory.
pub fn case_text(directory: &Path) -> Result<String, String> {
    let path = directory.join("case.toml");
    std::fs::read_to_string(&path)
        .map_err(|error| format!("cannot read {}: {error}", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn changes_name_every_differing_key_and_only_those() {
        let run =
            "[domain]\nsize = [1.0, 2.0, 3.0]\n[contact]\nimpact_speed = 0.654\nfriction = 0.4\n";
        let variant = "[domain]\nsize = [2.0, 2.0, 3.0]\n[contact]\nimpact_speed = 0.402\nfriction = 0.4\nrolling_friction = 0.1\n";
        let found = changes(run, variant).unwrap();
        assert_eq!(
            found,
            vec![
                "contact.impact_speed: 0.654 -> 0.402".to_string(),
                "contact.rolling_friction: (none) -> 0.1".to_string(),
                "domain.size: [1.0, 2.0, 3.0] -> [2.0, 2.0, 3.0]".to_string(),
            ]
        );
        assert!(changes(run, run).unwrap().is_empty());
    }

    #[test]
    fn the_stiffness_of_a_recipe_case_is_the_target_overlaps() {
        // k_n = m_eff (v / (delta D))^2 with m_eff half a grain's mass.
        let column = crate::validation::quick_column("b8");
        let text = column.case_text("b8");
        let (d, density) = (column.material.diameter, column.material.grain_density);
        let half_mass = 0.5 * density * std::f64::consts::PI / 6.0 * d.powi(3);
        let speed = column.impact_speed();
        let expected = half_mass * (speed / (super::super::recipe::TARGET_OVERLAP * d)).powi(2);
        let found = normal_stiffness(&text).unwrap();
        assert!((found / expected - 1.0).abs() < 1e-12, "{found} {expected}");
        let hertz = text.replace("[contact]\n", "[contact]\nlaw = \"hertz_mindlin\"\n");
        assert_eq!(normal_stiffness(&hertz), None);
    }

    #[test]
    fn variant_directories_are_found_by_the_run_name_and_a_label() {
        let root = std::env::temp_dir().join(format!("sheetflow_variants_{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&root);
        for name in [
            "b8_quick",
            "b8_quick.impact_0.40",
            "b8_quick.plan_16x4",
            "b8_quicker.x",
            "b8_quick.",
        ] {
            std::fs::create_dir_all(root.join(name)).unwrap();
            std::fs::write(root.join(name).join("series.csv"), "time\n").unwrap();
        }
        // A variant without outputs is not listed.
        std::fs::create_dir_all(root.join("b8_quick.empty")).unwrap();
        let labels: Vec<String> = directories(&root, "b8_quick")
            .into_iter()
            .map(|(label, _)| label)
            .collect();
        assert_eq!(labels, vec!["impact_0.40", "plan_16x4"]);
        std::fs::remove_dir_all(&root).unwrap();
    }
}
