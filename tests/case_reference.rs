//! `docs/case-reference.md` is generated from the key table (`src/case/keys.rs`) and must match
//! it; after a change to the table, regenerate it with
//! `SHEETFLOW_REGENERATE_DOCS=1 cargo test --release --test case_reference`.

use std::path::Path;

#[test]
fn the_case_reference_matches_the_key_table() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/case-reference.md");
    let generated = sheetflow::case::keys::reference_markdown();
    if std::env::var_os("SHEETFLOW_REGENERATE_DOCS").is_some() {
        std::fs::write(&path, &generated).unwrap();
        return;
    }
    let stored = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(
        stored == generated,
        "docs/case-reference.md is stale: regenerate it with \
         SHEETFLOW_REGENERATE_DOCS=1 cargo test --release --test case_reference"
    );
}

/// Every key the shipped cases use is in the table (and so in the reference).
#[test]
fn every_key_of_every_shipped_case_is_documented() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    for folder in ["cases", "cases/small"] {
        for entry in std::fs::read_dir(root.join(folder)).unwrap() {
            let path = entry.unwrap().path();
            if path.extension().is_none_or(|e| e != "toml") {
                continue;
            }
            let loaded = sheetflow::case::load(&path, &[]).expect("a shipped case loads");
            let resolved: toml::Table =
                toml::from_str(&sheetflow::case::to_toml(&loaded.case)).unwrap();
            for (table, values) in &resolved {
                for name in values.as_table().unwrap().keys() {
                    let key = format!("{table}.{name}");
                    assert!(
                        sheetflow::case::keys::KEYS.iter().any(|k| k.path == key),
                        "{}: {key} is not in the key table",
                        path.display()
                    );
                }
            }
        }
    }
}
