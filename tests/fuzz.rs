//! Fuzzing of every user-facing reader: case files (with `--set` overrides), particle
//! files, forcing tables and checkpoints are mutated at random (a fixed seed, so a failure
//! repeats) and fed to the readers, which must return a value or an error and never panic.
//! The seeds are the ready cases and the inputs in `tests/fuzz_corpus/`. CI runs a few thousand
//! mutations; `SHEETFLOW_FUZZ_ROUNDS=100000 cargo test --release --test fuzz` runs longer.

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};

use sheetflow::case;
use sheetflow::forcing::{ForcingTable, TableColumn};
use sheetflow::output::checkpoint;
use sheetflow::particles::bed;
use sheetflow::simulation::{Simulation, SimulationState};

/// xorshift64*: a small deterministic generator.
struct Random(u64);

impl Random {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

/// Tokens that readers must survive in any position.
const TOKENS: [&str; 24] = [
    "=",
    "[",
    "]",
    "{",
    "}",
    "\"",
    ",",
    "\n",
    "#",
    ".",
    "-",
    "nan",
    "inf",
    "-inf",
    "1e308",
    "-1e308",
    "1e-320",
    "0",
    "-0.0",
    "18446744073709551616",
    "\"\"",
    "true",
    "[[",
    "\u{0}",
];

fn rounds(default: usize) -> usize {
    std::env::var("SHEETFLOW_FUZZ_ROUNDS")
        .ok()
        .and_then(|value| value.parse().ok())
        .unwrap_or(default)
}

/// One random edit of `text`: delete, insert a token, duplicate or drop a line, or truncate.
fn mutate(text: &str, random: &mut Random) -> String {
    let mut bytes = text.as_bytes().to_vec();
    for _ in 0..1 + random.below(3) {
        let at = random.below(bytes.len() + 1);
        match random.below(6) {
            0 => {
                let end = (at + 1 + random.below(12)).min(bytes.len());
                bytes.drain(at.min(end)..end);
            }
            1 | 2 => {
                let token = TOKENS[random.below(TOKENS.len())].as_bytes();
                bytes.splice(at..at, token.iter().copied());
            }
            3 => {
                let lines: Vec<&[u8]> = bytes.split(|&b| b == b'\n').collect();
                let line = lines[random.below(lines.len())].to_vec();
                bytes.splice(at..at, line.into_iter().chain([b'\n']));
            }
            4 => {
                if let Some(byte) = bytes.get_mut(at) {
                    *byte = random.next() as u8;
                }
            }
            _ => bytes.truncate(at),
        }
    }
    String::from_utf8_lossy(&bytes).into_owned()
}

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn files_in(directory: &Path, extension: &str) -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(directory)
        .unwrap()
        .map(|entry| entry.unwrap().path())
        .filter(|path| path.extension().is_some_and(|e| e == extension))
        .collect();
    files.sort();
    files
}

/// Run `work` and fail the test, naming the input, if it panics.
fn no_panic(what: &str, input: &str, work: impl FnOnce()) {
    if catch_unwind(AssertUnwindSafe(work)).is_err() {
        let path = std::env::temp_dir().join("sheetflow-fuzz-failure.txt");
        std::fs::write(&path, input).unwrap();
        panic!("{what} panicked on the input saved in {}", path.display());
    }
}

#[test]
fn case_files_and_overrides_never_panic() {
    let mut seeds: Vec<PathBuf> = files_in(&root().join("cases"), "toml");
    seeds.extend(files_in(&root().join("cases/small"), "toml"));
    seeds.extend(files_in(&root().join("tests/fuzz_corpus"), "toml"));
    let texts: Vec<(PathBuf, String)> = seeds
        .into_iter()
        .map(|path| {
            let text = std::fs::read_to_string(&path).unwrap();
            (path, text)
        })
        .collect();
    let mut random = Random(0x5eed_cafe);
    let overrides = [
        "time.end=",
        "time.end=-1",
        "domain.cells=[0, 1, 1]",
        "fluid",
        "=3",
        "a..b=1",
        "particles.count=1e9",
        "forcing.kind=\"table\"",
        "output.writers=[\"x\"]",
        "contact.friction=nan",
        "time.dt=\"auto\"",
        "boundaries.top={ moving_wall = [1] }",
    ];
    let mut accepted = 0;
    for round in 0..rounds(3000) {
        let (path, text) = &texts[round % texts.len()];
        let directory = path.parent().unwrap();
        let mutated = mutate(text, &mut random);
        let chosen: Vec<String> = (0..random.below(2))
            .map(|_| overrides[random.below(overrides.len())].to_string())
            .collect();
        no_panic("the case reader", &mutated, || {
            let resolved = case::parse(&mutated, &chosen, "fuzz")
                .and_then(|parsed| case::resolve(parsed, directory));
            if let Ok(resolved) = resolved {
                accepted += 1;
                let _ = case::derive(&resolved);
                let _ = case::warnings(&resolved);
                let _ = case::to_toml(&resolved);
            }
        });
    }
    let rounds = rounds(3000);
    println!("{accepted} of {rounds} mutated cases were valid");
    // The mutations must reach both sides of the validation: a fuzzer whose every input fails
    // to parse never reaches the deeper checks, one whose every input passes tests nothing.
    assert!(
        accepted > rounds / 100 && accepted < rounds * 9 / 10,
        "{accepted} of {rounds} mutated cases were valid"
    );
}

#[test]
fn particle_files_and_forcing_tables_never_panic() {
    let corpus = root().join("tests/fuzz_corpus");
    let particles = std::fs::read_to_string(corpus.join("particles.csv")).unwrap();
    let table = std::fs::read_to_string(corpus.join("forcing_table.csv")).unwrap();
    let mut random = Random(0xbead_f00d);
    let (mut particle_files, mut tables) = (0, 0);
    for _ in 0..rounds(3000) {
        let mutated = mutate(&particles, &mut random);
        no_panic("the particle-file reader", &mutated, || {
            particle_files += usize::from(bed::read_particle_file(&mutated).is_ok());
        });
        let mutated = mutate(&table, &mut random);
        let column = if random.below(2) == 0 {
            TableColumn::Acceleration
        } else {
            TableColumn::Velocity
        };
        let repeat = random.below(2) == 0;
        no_panic("the forcing-table reader", &mutated, || {
            tables += usize::from(ForcingTable::parse(&mutated, column, repeat).is_ok());
        });
    }
    let rounds = rounds(3000);
    println!("valid: {particle_files} particle files, {tables} forcing tables of {rounds}");
    for (what, valid) in [
        ("particle files", particle_files),
        ("forcing tables", tables),
    ] {
        assert!(
            valid > rounds / 100 && valid < rounds * 9 / 10,
            "{valid} of {rounds} mutated {what} were valid"
        );
    }
}

#[test]
fn checkpoints_never_panic_even_with_a_valid_checksum() {
    // A real state: the small coupled steady case, built (not settled) and taken one step on.
    let path = root().join("cases/small/steady_sheetflow.toml");
    let loaded = case::load(&path, &[]).unwrap();
    let mut simulation = Simulation::from_case(&loaded, None).unwrap();
    simulation.step_towards(1.0).unwrap();
    let bytes = checkpoint::encode(&simulation.state());
    let payload = checkpoint::payload(&bytes).to_vec();
    let mut random = Random(0x0dd_ba11);
    let (mut decoded, mut restored, mut corrupt_frames_accepted) = (0, 0, 0);
    for round in 0..rounds(300) {
        let mut damaged = payload.clone();
        for _ in 0..1 + random.below(4) {
            let at = random.below(damaged.len());
            match random.below(3) {
                0 => damaged[at] = random.next() as u8,
                1 => damaged.truncate(at),
                _ => {
                    let end = (at + 8).min(damaged.len());
                    damaged[at..end].fill(0xff);
                }
            }
        }
        // Reframe with a matching checksum, so that the decoder itself is exercised; every
        // tenth round keeps the damaged frame as it is.
        let file = if round % 10 == 0 {
            let mut raw = bytes.clone();
            let at = random.below(raw.len());
            raw[at] ^= 0x10;
            raw
        } else {
            checkpoint::frame(&damaged)
        };
        no_panic("the checkpoint reader", &format!("round {round}"), || {
            if let Ok(state) = checkpoint::decode::<SimulationState>(&file, "fuzz") {
                decoded += 1;
                corrupt_frames_accepted += usize::from(round % 10 == 0);
                let mut target = Simulation::from_case(&loaded, None).unwrap();
                if target.restore(state).is_ok() {
                    restored += 1;
                }
            }
        });
    }
    println!("{decoded} damaged checkpoints decoded, {restored} restored");
    // A flipped bit under the original checksum must always be caught.
    assert_eq!(
        corrupt_frames_accepted, 0,
        "a corrupt frame passed its checksum"
    );
    // The reframed damage must reach the decoder's deeper paths at least sometimes.
    assert!(decoded > 0, "no damaged checkpoint ever decoded");
}

/// The dotted paths of every leaf of a TOML table (arrays count as leaves).
fn leaves(table: &toml::Table, prefix: &str, out: &mut Vec<String>) {
    for (key, value) in table {
        let path = if prefix.is_empty() {
            key.clone()
        } else {
            format!("{prefix}.{key}")
        };
        match value {
            toml::Value::Table(inner) => leaves(inner, &path, out),
            _ => out.push(path),
        }
    }
}

/// The table that holds the leaf `path`, and the leaf's own key.
fn parent_of<'a>(table: &'a mut toml::Table, path: &str) -> (&'a mut toml::Table, String) {
    let mut parts: Vec<&str> = path.split('.').collect();
    let last = parts.pop().unwrap().to_string();
    let mut current = table;
    for part in parts {
        current = current.get_mut(part).unwrap().as_table_mut().unwrap();
    }
    (current, last)
}

/// Values that a key may be given by mistake: other types, extremes and non-finite numbers.
fn odd_value(random: &mut Random) -> toml::Value {
    use toml::Value;
    match random.below(12) {
        0 => Value::Float(f64::NAN),
        1 => Value::Float(f64::INFINITY),
        2 => Value::Float(f64::NEG_INFINITY),
        3 => Value::Float(1e308),
        4 => Value::Float(-1e308),
        5 => Value::Float(1e-320),
        6 => Value::Integer(0),
        7 => Value::Integer(-1),
        8 => Value::Integer(i64::MAX),
        9 => Value::String("x".into()),
        10 => Value::Boolean(true),
        _ => Value::Array(vec![]),
    }
}

/// Whether a refusal names what is wrong: a key of the key table, a table, or the line of a
/// TOML error.
fn names_a_key(message: &str) -> bool {
    message.contains("line ")
        || message.contains('[')
        || case::keys::KEYS.iter().any(|key| {
            message.contains(key.path) || message.contains(key.path.rsplit('.').next().unwrap())
        })
}

/// The case `text` (files in `directory`) read, checked against the memory and, when small
/// enough to step here, built and run for three fluid steps (a guard may stop it). `Err` holds
/// the refusal's message, or None for a case too large for this test to step.
fn refuse_or_run(text: &str, directory: &Path) -> Result<(), Option<String>> {
    let resolved = case::parse(text, &[], "fuzz")
        .and_then(|parsed| case::resolve(parsed, directory))
        .map_err(|error| Some(error.to_string()))?;
    let small = resolved.domain.cells.iter().product::<usize>() <= 200_000
        && case::memory::grain_count(&resolved, directory) <= 5_000;
    if case::memory::check_case_fits(&resolved, directory).is_err() || !small {
        return Err(None);
    }
    let loaded = case::LoadedCase {
        case: resolved,
        directory: directory.to_path_buf(),
        stem: "fuzz".into(),
    };
    let mut simulation =
        Simulation::from_case(&loaded, None).map_err(|error| Some(error.to_string()))?;
    let end = simulation.end_time;
    for _ in 0..3 {
        if simulation.step_towards(end).is_err() {
            break;
        }
    }
    Ok(())
}

/// A property test of the case reader, at the level of keys: the shipped small cases with one
/// to three keys dropped, duplicated into another table, retyped or set to extreme and
/// non-finite numbers. Every result is a refusal that names the key (or table, or line), or a
/// case that passes the memory check, builds and runs a few fluid steps without a panic (a
/// guard may stop it, with its diagnosis).
#[test]
fn mutated_keys_are_refused_by_name_or_run_without_a_panic() {
    let seeds: Vec<(PathBuf, toml::Table)> = files_in(&root().join("cases/small"), "toml")
        .into_iter()
        .map(|path| {
            let table = std::fs::read_to_string(&path).unwrap().parse().unwrap();
            (path, table)
        })
        .collect();
    let mut random = Random(0x0dd_ca5e);
    let rounds = rounds(1000);
    let (mut refused, mut ran) = (0, 0);
    for round in 0..rounds {
        let (path, seed) = &seeds[round % seeds.len()];
        let mut table = seed.clone();
        for _ in 0..1 + random.below(3) {
            let mut paths = Vec::new();
            leaves(&table, "", &mut paths);
            let Some(chosen) = paths.get(random.below(paths.len())).cloned() else {
                break;
            };
            let (parent, key) = parent_of(&mut table, &chosen);
            match random.below(4) {
                0 => {
                    parent.remove(&key);
                }
                1 => {
                    let value = parent[key.as_str()].clone();
                    if let Some(toml::Value::Table(other)) = table.get_mut("time") {
                        other.insert(key, value);
                    }
                }
                _ => {
                    parent.insert(key, odd_value(&mut random));
                }
            }
        }
        let text = toml::to_string(&table).unwrap_or_default();
        let directory = path.parent().unwrap();
        no_panic("a case with mutated keys", &text, || {
            match refuse_or_run(&text, directory) {
                Ok(()) => ran += 1,
                Err(message) => {
                    if let Some(message) = message {
                        assert!(
                            names_a_key(&message),
                            "a refusal without its key:\n{message}\n{text}"
                        );
                    }
                    refused += 1;
                }
            }
        });
    }
    println!("{rounds} mutated cases: {refused} refused by name, {ran} ran a few steps");
    assert!(
        refused > 0 && ran > 0,
        "the mutations reached one side only: {refused} refused, {ran} ran"
    );
}
