//! Faults and bad input that must lose nothing and say why (docs/user-guide.md §3): a used
//! run directory, a second writer, values out of range or inconsistent across keys, a case
//! larger than the memory, an allocation that fails all the same, a cut particle file, a damaged checkpoint beside a good one, a disk
//! that fills mid-run, a kill inside a checkpoint write, and a last output lost to the steps'
//! rounding.

mod common;

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use common::{scratch, sheetflow, sheetflow_ok};

fn small_case(name: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("cases/small")
        .join(name)
        .display()
        .to_string()
}

fn stderr(output: &std::process::Output) -> String {
    String::from_utf8_lossy(&output.stderr).into_owned()
}

/// Run the binary and expect it to fail with every one of `expected` in its message.
fn refused(args: &[&str], expected: &[&str]) -> String {
    let output = sheetflow(args);
    let message = stderr(&output);
    assert!(
        !output.status.success(),
        "{args:?} was accepted:\n{message}"
    );
    for part in expected {
        assert!(
            message.contains(part),
            "{args:?}: the message lacks `{part}`:\n{message}"
        );
    }
    message
}

#[test]
fn a_used_run_directory_is_refused_and_overwrite_clears_the_old_run() {
    let directory = scratch("faults", "used");
    let out = directory.to_str().unwrap();
    let case = small_case("steady_sheetflow.toml");
    let short = ["--set", "time.end=0.02"];
    let mut first = vec!["run", &case, "--out", out];
    first.extend(short);
    sheetflow_ok(&first);
    std::fs::write(directory.join("notes.txt"), "mine").unwrap();
    std::fs::write(directory.join("vtk/stale.vtu"), "old").unwrap();
    let series = std::fs::read_to_string(directory.join("series.csv")).unwrap();
    refused(
        &first,
        &[
            "holds an earlier run (case.toml, series.csv, summary.json, provenance.toml, checkpoint)",
            "--restart",
            "--overwrite",
        ],
    );
    assert_eq!(
        std::fs::read_to_string(directory.join("series.csv")).unwrap(),
        series,
        "the refused run touched the old one"
    );
    let mut again = first.clone();
    again.push("--overwrite");
    sheetflow_ok(&again);
    assert!(!directory.join("vtk/stale.vtu").exists());
    assert_eq!(
        std::fs::read_to_string(directory.join("notes.txt")).unwrap(),
        "mine"
    );
    let provenance = std::fs::read_to_string(directory.join("provenance.toml")).unwrap();
    assert_eq!(
        provenance.matches("[[run]]").count(),
        1,
        "the old run's provenance stayed:\n{provenance}"
    );
    std::fs::remove_dir_all(&directory).unwrap();
}

#[test]
fn a_second_writer_is_refused_with_the_holder_named() {
    let directory = scratch("faults", "lock");
    let out = directory.to_str().unwrap().to_string();
    let case = small_case("oscillatory_sheetflow.toml");
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_sheetflow"))
        .args(["run", &case, "--set", "time.end=50", "--out", &out])
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let lock = directory.join(".sheetflow.lock");
    let started = Instant::now();
    while !lock.exists() {
        assert!(started.elapsed() < Duration::from_secs(60), "no lock file");
        std::thread::sleep(Duration::from_millis(10));
    }
    let message = refused(
        &["run", &case, "--out", &out, "--overwrite"],
        &[
            "is in use by another sheetflow run",
            &format!("process {}", child.id()),
        ],
    );
    println!("{message}");
    child.kill().unwrap();
    child.wait().unwrap();
    // The killed run's lock is stale: the next run takes it over and says so.
    let taken = sheetflow(&[
        "run",
        &case,
        "--set",
        "time.end=0.01",
        "--out",
        &out,
        "--overwrite",
    ]);
    let log = stderr(&taken);
    assert!(taken.status.success(), "{log}");
    assert!(log.contains("took over the lock of process"), "{log}");
    assert!(!lock.exists(), "the lock outlived its run");
    std::fs::remove_dir_all(&directory).unwrap();
}

#[test]
fn non_finite_and_inconsistent_values_are_refused_with_the_key() {
    let stokes = Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/stokes_layer.toml");
    let stokes = stokes.to_str().unwrap();
    let settling = Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/bed_settling.toml");
    let settling = settling.to_str().unwrap();
    for (case, set, expected) in [
        (
            stokes,
            "forcing.period=inf",
            "forcing.period = inf is out of range: allowed (0, 100000]",
        ),
        (
            stokes,
            "forcing.amplitude=nan",
            "forcing.amplitude = NaN is out of range: allowed [-100, 100]",
        ),
        (
            stokes,
            "time.dt=1e-300",
            "time.dt = 1.000e-300 s takes 2.000e301 fluid steps to time.end = 20 s: at most 1e10",
        ),
        (
            settling,
            "settle.min_time=5",
            "settle.min_time = 5 s is above settle.max_time",
        ),
    ] {
        for command in ["check", "run"] {
            refused(&[command, case, "--set", set], &[expected]);
        }
    }
}

#[test]
fn an_output_interval_longer_than_the_run_is_said() {
    let stokes = Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/stokes_layer.toml");
    let output = sheetflow(&[
        "check",
        stokes.to_str().unwrap(),
        "--set",
        "output.every=100",
    ]);
    assert!(output.status.success());
    let said = String::from_utf8_lossy(&output.stdout).into_owned() + &stderr(&output);
    assert!(
        said.contains(
            "output.every = 100 s is longer than the run (time.end = 20 s): it writes only at \
             the start and the end"
        ),
        "{said}"
    );
}

#[test]
fn a_forcing_table_that_ends_before_the_run_is_refused() {
    let directory = scratch("faults", "table");
    let corpus = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fuzz_corpus");
    for file in ["table_forcing.toml", "forcing_table.csv"] {
        std::fs::copy(corpus.join(file), directory.join(file)).unwrap();
    }
    let case = directory.join("table_forcing.toml");
    let table = std::fs::read_to_string(directory.join("forcing_table.csv")).unwrap();
    let last: f64 = table
        .lines()
        .last()
        .unwrap()
        .split(',')
        .next()
        .unwrap()
        .trim()
        .parse()
        .unwrap();
    let end = format!("time.end={}", 2.0 * last + 1.0);
    refused(
        &[
            "check",
            case.to_str().unwrap(),
            "--set",
            &end,
            "--set",
            "forcing.repeat=false",
        ],
        &[
            &format!("ends at t = {last} s, before time.end"),
            "forcing.repeat",
        ],
    );
    sheetflow_ok(&[
        "check",
        case.to_str().unwrap(),
        "--set",
        &end,
        "--set",
        "forcing.repeat=true",
    ]);
    std::fs::remove_dir_all(&directory).unwrap();
}

/// A case of 2e8 cells and 2e7 grains needs about 82 GB: refused wherever less is free, with
/// the estimate; accepted past the memory check only on a machine that has it.
#[test]
fn a_case_larger_than_the_memory_is_refused_before_it_allocates() {
    let channel = Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/channel.toml");
    let args = [
        "check",
        channel.to_str().unwrap(),
        "--set",
        "domain.cells=[1000, 1000, 200]",
    ];
    let needed = 34.0 * 8.0 * 1002.0 * 1002.0 * 202.0;
    let available = sheetflow::case::memory::available().expect("Linux reports its memory");
    if available < needed {
        refused(
            &args,
            &[
                "this case needs about 52",
                "MiB of memory (1000 x 1000 x 200 cells, 0 grains)",
                "domain.cells",
            ],
        );
    } else {
        let output = sheetflow(&args);
        assert!(
            !stderr(&output).contains("of memory"),
            "{}",
            stderr(&output)
        );
    }
}

/// An allocation that fails although the estimate passed (another program took the memory,
/// or the estimate was short) ends the run with a message and exit status 3, not an abort:
/// here the test-only switch refuses any single allocation above 4 MiB, and a 128^3 grid's
/// fields (16 MiB each) ask for more.
#[test]
fn a_failed_allocation_is_said_and_ends_the_run_with_status_3() {
    let directory = scratch("faults", "allocation");
    let out = directory.join("run");
    let output = std::process::Command::new(env!("CARGO_BIN_EXE_sheetflow"))
        .args([
            "run",
            Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("cases/channel.toml")
                .to_str()
                .unwrap(),
            "--set",
            "domain.cells=[128, 128, 128]",
            "--out",
            out.to_str().unwrap(),
        ])
        .env("SHEETFLOW_TEST_ALLOCATION_LIMIT", (4 << 20).to_string())
        .output()
        .unwrap();
    let message = stderr(&output);
    assert_eq!(output.status.code(), Some(3), "{message}");
    assert!(
        message.contains("error: out of memory: an allocation of")
            && message.contains("MiB failed")
            && message.contains("sheetflow check CASE"),
        "{message}"
    );
    assert!(!message.contains("panicked"), "{message}");
    std::fs::remove_dir_all(&directory).unwrap();
}

/// A settled bed from a small run, as a particle file (with its trailer).
fn settled_bed(directory: &Path) -> (PathBuf, String) {
    let case = small_case("steady_sheetflow.toml");
    let out = directory.join("bed");
    sheetflow_ok(&[
        "run",
        &case,
        "--set",
        "time.end=0.01",
        "--out",
        out.to_str().unwrap(),
    ]);
    let text = std::fs::read_to_string(out.join("settled_bed.csv")).unwrap();
    assert!(text.ends_with(&format!("# grains: {}\n", text.lines().count() - 2)));
    (PathBuf::from(case), text)
}

#[test]
fn a_cut_or_misplaced_particle_file_is_refused_with_its_line() {
    let directory = scratch("faults", "particles");
    let (case, text) = settled_bed(&directory);
    let grains = text.lines().count() - 2;
    let bed = directory.join("bed.csv");
    // The case places grains by count; a file replaces the count, so it is removed first.
    let case_text = std::fs::read_to_string(&case).unwrap();
    let without_count: String = case_text
        .lines()
        .filter(|line| {
            let line = line.trim_start();
            !line.starts_with("count") && !line.starts_with("rough_bed")
        })
        .map(|line| format!("{line}\n"))
        .collect();
    let case = directory.join("from_file.toml");
    std::fs::write(&case, without_count).unwrap();
    let start_from = |content: &str, expected: &[&str]| {
        std::fs::write(&bed, content).unwrap();
        let file = format!("particles.file=\"{}\"", bed.display());
        refused(&["check", case.to_str().unwrap(), "--set", &file], expected)
    };
    let lines: Vec<&str> = text.lines().collect();
    // Cut at a line boundary, the trailer mended back on: the count gives it away.
    let half: String = lines[..1 + grains / 2]
        .iter()
        .map(|line| format!("{line}\n"))
        .collect();
    let with_trailer = format!("{half}# grains: {grains}\n");
    start_from(
        &with_trailer,
        &[&format!(
            "declares {grains} grains in its trailer but holds {}",
            grains / 2
        )],
    );
    // Cut inside a value, no trailer.
    let cut = &text[..text.len() / 2];
    start_from(cut, &["ends inside line", "cut short"]);
    // A grain far above the box: named by its line.
    let mut moved: Vec<String> = lines.iter().map(|line| line.to_string()).collect();
    let mut fields: Vec<String> = moved[5].split(',').map(String::from).collect();
    fields[3] = "0.5".into();
    moved[5] = fields.join(",");
    let moved = moved.join("\n") + "\n";
    start_from(&moved, &["line 6: grain", "above the box's top"]);
    // Two grains in one place.
    let mut doubled: Vec<String> = lines.iter().map(|line| line.to_string()).collect();
    let mut twin: Vec<String> = doubled[3].split(',').map(String::from).collect();
    let original: Vec<String> = doubled[2].split(',').map(String::from).collect();
    twin[1..4].clone_from_slice(&original[1..4]);
    doubled[3] = twin.join(",");
    let doubled = doubled.join("\n") + "\n";
    start_from(&doubled, &["line 4: grain", "overlaps grain", "line 3"]);
    // No grain at all: refused, not a run of NaN diagnostics.
    std::fs::write(&bed, format!("{}\n# grains: 0\n", lines[0])).unwrap();
    let file = format!("particles.file=\"{}\"", bed.display());
    refused(
        &[
            "run",
            case.to_str().unwrap(),
            "--set",
            &file,
            "--out",
            directory.join("empty").to_str().unwrap(),
        ],
        &["[particles] holds no grain"],
    );
    std::fs::remove_dir_all(&directory).unwrap();
}

#[test]
fn a_damaged_checkpoint_gives_way_to_the_good_one_beside_it() {
    let directory = scratch("faults", "damaged");
    let out = directory.to_str().unwrap();
    let case = small_case("oscillatory_sheetflow.toml");
    sheetflow_ok(&["run", &case, "--set", "time.end=0.1", "--out", out]);
    refused(
        &["run", &case, "--set", "time.end=0.05", "--restart", out],
        &["time.end = 0.05 s is not after the checkpoint's t = 0.100000 s"],
    );
    let latest = directory.join("checkpoint/state.bin");
    assert!(directory.join("checkpoint/state.previous.bin").is_file());
    let mut bytes = std::fs::read(&latest).unwrap();
    let middle = bytes.len() / 2;
    bytes[middle] ^= 0xff;
    std::fs::write(&latest, &bytes).unwrap();
    let output = sheetflow(&["run", &case, "--set", "time.end=0.15", "--restart", out]);
    let log = stderr(&output);
    assert!(output.status.success(), "{log}");
    assert!(
        log.contains("passed over") && log.contains("state.bin is corrupt"),
        "{log}"
    );
    assert!(
        log.contains("continuing from") && log.contains("state.previous.bin"),
        "{log}"
    );
    // Without any checkpoint folder the message names the folder.
    std::fs::remove_dir_all(directory.join("checkpoint")).unwrap();
    refused(
        &["run", &case, "--set", "time.end=0.2", "--restart", out],
        &[
            "holds no checkpoint: the folder",
            "checkpoint does not exist",
        ],
    );
    std::fs::remove_dir_all(&directory).unwrap();
}

/// Every `.NAME.tmp` file under `directory` (none may outlive a write that failed).
fn temporaries(directory: &Path) -> Vec<String> {
    let mut found = Vec::new();
    for folder in [
        directory.to_path_buf(),
        directory.join("checkpoint"),
        directory.join("vtk"),
    ] {
        if let Ok(entries) = std::fs::read_dir(&folder) {
            for entry in entries.flatten() {
                let name = entry.file_name().to_string_lossy().into_owned();
                if name.ends_with(".tmp") || name == "state.new.bin" {
                    found.push(name);
                }
            }
        }
    }
    found
}

/// A disk that fills mid-run (writes made to fail by the test-only switch
/// `SHEETFLOW_TEST_FAIL_WRITES_AFTER`): the run stops with the reason, leaves no temporary
/// files, and continues from its last checkpoint once there is room again.
#[test]
fn a_disk_that_fills_mid_run_loses_only_the_time_since_the_last_checkpoint() {
    let directory = scratch("faults", "full");
    let out = directory.to_str().unwrap();
    let case = small_case("oscillatory_sheetflow.toml");
    let output = std::process::Command::new(env!("CARGO_BIN_EXE_sheetflow"))
        .args(["run", &case, "--set", "time.end=0.2", "--out", out])
        .env(sheetflow::output::FAIL_WRITES_AFTER, "60")
        .output()
        .unwrap();
    let log = stderr(&output);
    assert!(
        !output.status.success(),
        "the run ignored its full disk:\n{log}"
    );
    assert!(log.contains("No space left on device"), "{log}");
    assert!(
        log.contains(&format!(
            "to continue: `sheetflow run {case} --restart {out} --set time.end=0.2`"
        )),
        "{log}"
    );
    assert_eq!(temporaries(&directory), Vec::<String>::new(), "{log}");
    let (state, _, _): (sheetflow::simulation::SimulationState, _, _) =
        sheetflow::output::checkpoint::read_newest(&directory).expect("a checkpoint survived");
    assert!(state.time() > 0.0, "the checkpoint is the start");
    let restart = sheetflow(&["run", &case, "--set", "time.end=0.2", "--restart", out]);
    assert!(restart.status.success(), "{}", stderr(&restart));
    assert!(directory.join("summary.json").is_file());
    std::fs::remove_dir_all(&directory).unwrap();
}

/// SIGKILL while a checkpoint is being written, tried until a kill lands inside the write (a
/// temporary or staged file is left): the restart takes the newest whole checkpoint and ends
/// the run.
#[test]
fn a_kill_inside_a_checkpoint_write_loses_no_checkpoint() {
    let case = small_case("oscillatory_sheetflow.toml");
    for attempt in 0..40 {
        let directory = scratch("faults", &format!("kill-{attempt}"));
        let out = directory.to_str().unwrap().to_string();
        let settings = [
            "--set",
            "time.end=0.3",
            "--set",
            "output.checkpoint_every=0.001",
        ];
        let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_sheetflow"))
            .args(["run", &case, "--out", &out])
            .args(settings)
            .stderr(std::process::Stdio::null())
            .spawn()
            .unwrap();
        let started = Instant::now();
        let checkpoint = directory.join("checkpoint");
        let mut caught = false;
        while started.elapsed() < Duration::from_secs(60) {
            let writing = std::fs::read_dir(&checkpoint).is_ok_and(|entries| {
                entries.flatten().any(|entry| {
                    let name = entry.file_name().to_string_lossy().into_owned();
                    name.ends_with(".tmp") || name == "state.new.bin"
                })
            });
            // A kill inside the run's first checkpoint write leaves nothing to continue from
            // (the run restarts from the beginning); the test wants one with a checkpoint
            // before it.
            let earlier = ["state.bin", "state.previous.bin"]
                .iter()
                .any(|name| checkpoint.join(name).exists());
            if writing && earlier {
                child.kill().unwrap();
                caught = true;
                break;
            }
            if child.try_wait().unwrap().is_some() {
                break;
            }
        }
        child.kill().ok();
        child.wait().unwrap();
        if !caught || temporaries(&directory).is_empty() {
            std::fs::remove_dir_all(&directory).unwrap();
            continue;
        }
        println!(
            "attempt {attempt}: killed inside a checkpoint write, leaving {:?}",
            temporaries(&directory)
        );
        let mut args = vec!["run", case.as_str()];
        args.extend(settings);
        args.extend(["--restart", out.as_str()]);
        let restart = sheetflow(&args);
        let log = stderr(&restart);
        assert!(restart.status.success(), "{log}");
        assert!(directory.join("summary.json").is_file());
        assert_eq!(temporaries(&directory), Vec::<String>::new(), "{log}");
        std::fs::remove_dir_all(&directory).unwrap();
        return;
    }
    panic!("no kill of 40 landed inside a checkpoint write");
}

/// A run under fixed steps of 0.1 ms writing every 0.05 s to t = 30 s: the steps' sum drifts
/// from the output times by rounding (by more than 1e-9 of a step from t = 25 s on), and a step
/// that fell short by that much left a sliver of about 1e-13 s for a step of its own, and at the
/// end stopped the run within the end's tolerance without its last row (a complete run then
/// read as incomplete). Every row lands on its output time, the last on the end, and no row's
/// step is a sliver.
#[test]
fn a_run_lands_every_output_and_its_end_without_slivers() {
    let directory = scratch("faults", "landing");
    let path =
        common::TestCase::periodic_box([0.01, 0.01, 0.01], [1, 1, 2], "no_slip", "free_slip")
            .time(30.0, 1e-4)
            .set("output.every", 0.05)
            .write(&directory);
    let out = directory.join("run");
    sheetflow_ok(&[
        "run",
        path.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    let series = common::SeriesTable::read(&out.join("series.csv"));
    let (times, steps) = (series.column("time"), series.column("dt"));
    assert_eq!(times.len(), 601, "rows");
    for (row, (time, dt)) in times.iter().zip(&steps).enumerate().skip(1) {
        assert!(
            (time - 0.05 * row as f64).abs() < 1e-9,
            "row {row} at t = {time}"
        );
        assert!(*dt > 0.5e-4, "row {row} at t = {time}: a step of {dt} s");
    }
    std::fs::remove_dir_all(&directory).unwrap();
}
