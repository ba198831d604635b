//! Checkpoint and restart: a coupled sheet-flow run that is stopped and continued from
//! its checkpoint, by an end time or by SIGINT, writes the same outputs, bit for bit, as the run
//! that went through; changed cases and damaged checkpoints are refused with the reason. SIGTERM
//! stops a run as SIGINT does, a second signal ends it at once, a run killed hard continues from
//! its wall-clock checkpoint, and a run that would fill the disk is refused before it starts.

mod common;

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use common::{scratch, sheetflow, sheetflow_ok};

fn small_oscillatory() -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("cases/small/oscillatory_sheetflow.toml")
        .display()
        .to_string()
}

/// series.csv without its wall_time column.
fn series_without_wall_time(directory: &Path) -> Vec<Vec<String>> {
    let text = std::fs::read_to_string(directory.join("series.csv")).unwrap();
    let mut rows = text.lines().map(|line| line.split(',').map(String::from));
    let header: Vec<String> = rows.next().unwrap().collect();
    let wall = header.iter().position(|name| name == "wall_time").unwrap();
    std::iter::once(header)
        .chain(rows.map(|row| row.collect()))
        .map(|mut row: Vec<String>| {
            row.remove(wall);
            row
        })
        .collect()
}

/// The newest fluid VTK file of a run.
fn last_fluid_frame(directory: &Path) -> PathBuf {
    let mut frames: Vec<PathBuf> = std::fs::read_dir(directory.join("vtk"))
        .unwrap()
        .map(|entry| entry.unwrap().path())
        .filter(|path| path.extension().is_some_and(|e| e == "vti"))
        .collect();
    frames.sort();
    frames.pop().unwrap()
}

/// Every output of `a` equals that of `b`: series (but wall time), profiles, phase averages,
/// periods, final particles (17 digits: their exact bits) and the last fluid frame (binary).
fn assert_same_outputs(a: &Path, b: &Path) {
    assert_eq!(series_without_wall_time(a), series_without_wall_time(b));
    for file in [
        "profiles.nc",
        "phase_averages.nc",
        "periods.csv",
        "phase_lags.csv",
        "particles_final.csv",
    ] {
        let (left, right) = (
            std::fs::read(a.join(file)).unwrap(),
            std::fs::read(b.join(file)).unwrap(),
        );
        assert!(left == right, "{file} differs");
    }
    assert_eq!(
        std::fs::read(last_fluid_frame(a)).unwrap(),
        std::fs::read(last_fluid_frame(b)).unwrap(),
        "the last fluid fields differ"
    );
}

#[test]
fn a_run_split_by_a_restart_writes_what_the_whole_run_writes() {
    let directory = split_run_equals_whole_run("split", &[]);
    std::fs::remove_dir_all(&directory).unwrap();
}

/// The Langevin walk of turbulent dispersion (per-grain states and draws) and the controller of a held
/// current carry their state through a checkpoint too.
#[test]
fn a_split_run_with_dispersion_and_a_held_current_is_the_whole_run() {
    let directory = split_run_equals_whole_run(
        "dispersion",
        &[
            "--set",
            "coupling.turbulent_dispersion=true",
            "--set",
            "forcing.current=0.1",
        ],
    );
    std::fs::remove_dir_all(&directory).unwrap();
}

/// Sleeping grains carry their state through a checkpoint: each grain's held flag, calm time
/// and drag at sleep, and the histories kept aside (`particles.sleep`; a gentler, slower-sleeping
/// version of the small case, in which grains fall asleep and wake within the run).
#[test]
fn a_split_run_with_sleeping_grains_is_the_whole_run() {
    let sleep = [
        "--set",
        "forcing.amplitude=0.1",
        "--set",
        "particles.sleep=true",
        "--set",
        "particles.sleep_time=0.01",
        "--set",
        "particles.sleep_speed=0.01",
    ];
    let directory = split_run_equals_whole_run("sleep", &sleep);
    let series = std::fs::read_to_string(directory.join("whole/series.csv")).unwrap();
    let header: Vec<&str> = series.lines().next().unwrap().split(',').collect();
    let column = header.iter().position(|name| *name == "asleep").unwrap();
    let most_asleep = series
        .lines()
        .skip(1)
        .map(|line| line.split(',').nth(column).unwrap().parse::<f64>().unwrap())
        .fold(0.0, f64::max);
    assert!(
        most_asleep > 0.05,
        "at most {most_asleep} of the grains asleep"
    );
    std::fs::remove_dir_all(&directory).unwrap();
}

/// Run the small case whole and split at t = 0.15 s under `physics`, check that both write the
/// same files, and return the scratch directory (`whole/` and `split/`).
fn split_run_equals_whole_run(name: &str, physics: &[&str]) -> std::path::PathBuf {
    let directory = scratch("restart", name);
    let (whole, split) = (directory.join("whole"), directory.join("split"));
    let case = small_oscillatory();
    let with = |arguments: &[&str]| -> Vec<String> {
        arguments
            .iter()
            .chain(physics)
            .map(|a| a.to_string())
            .collect()
    };
    let run = |arguments: Vec<String>| {
        let arguments: Vec<&str> = arguments.iter().map(String::as_str).collect();
        sheetflow_ok(&arguments);
    };
    run(with(&["run", &case, "--out", whole.to_str().unwrap()]));
    run(with(&[
        "run",
        &case,
        "--set",
        "time.end=0.15",
        "--out",
        split.to_str().unwrap(),
    ]));
    let arguments = with(&["run", &case, "--restart", split.to_str().unwrap()]);
    let arguments: Vec<&str> = arguments.iter().map(String::as_str).collect();
    let output = sheetflow(&arguments);
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(output.status.success(), "{stderr}");
    assert!(
        stderr.contains("restart: time.end changes from 0.15 to 0.3"),
        "{stderr}"
    );
    assert!(
        stderr.contains("continuing from t = 0.150000 s"),
        "{stderr}"
    );
    assert_same_outputs(&whole, &split);
    let provenance = std::fs::read_to_string(split.join("provenance.toml")).unwrap();
    assert_eq!(provenance.matches("[[run]]").count(), 2, "{provenance}");
    assert!(provenance.contains("restart_time = 1.5e-1"), "{provenance}");
    assert!(provenance.contains(sheetflow::PROGRAM), "{provenance}");
    directory
}

#[test]
fn sigint_checkpoints_and_the_restart_continues_the_same_trajectory() {
    let directory = scratch("restart", "sigint");
    let (whole, interrupted) = (directory.join("whole"), directory.join("interrupted"));
    let case = small_oscillatory();
    let end = "time.end=0.8";
    let child = std::process::Command::new(env!("CARGO_BIN_EXE_sheetflow"))
        .args(["run", &case, "--set", end, "--out"])
        .arg(&interrupted)
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // Interrupt once the time loop runs (a few outputs written), well before the end.
    let started = Instant::now();
    loop {
        let rows = std::fs::read_to_string(interrupted.join("series.csv"))
            .map_or(0, |text| text.lines().count());
        if rows > 6 {
            break;
        }
        assert!(started.elapsed() < Duration::from_secs(120), "no outputs");
        std::thread::sleep(Duration::from_millis(20));
    }
    let status = std::process::Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(status.success());
    let output = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(130), "{stderr}");
    assert!(stderr.contains("interrupted by SIGINT at t = "), "{stderr}");
    assert!(stderr.contains("--restart"), "{stderr}");
    let rows_at_stop = std::fs::read_to_string(interrupted.join("series.csv"))
        .unwrap()
        .lines()
        .count();
    assert!(rows_at_stop < 162, "the run was not interrupted early");
    sheetflow_ok(&[
        "run",
        &case,
        "--set",
        end,
        "--restart",
        interrupted.to_str().unwrap(),
    ]);
    sheetflow_ok(&["run", &case, "--set", end, "--out", whole.to_str().unwrap()]);
    assert_same_outputs(&whole, &interrupted);
    std::fs::remove_dir_all(&directory).unwrap();
}

#[test]
fn restarts_with_changed_physics_or_damaged_checkpoints_are_refused() {
    let directory = scratch("restart", "refused");
    let run = directory.join("run");
    let case = small_oscillatory();
    sheetflow_ok(&[
        "run",
        &case,
        "--set",
        "time.end=0.02",
        "--out",
        run.to_str().unwrap(),
    ]);
    let restart = |extra: &[&str]| {
        let mut arguments = vec!["run", case.as_str(), "--restart", run.to_str().unwrap()];
        arguments.extend_from_slice(extra);
        let output = sheetflow(&arguments);
        assert!(!output.status.success(), "{extra:?} was accepted");
        assert_ne!(output.status.code(), Some(101), "{extra:?} panicked");
        String::from_utf8_lossy(&output.stderr).into_owned()
    };
    let message = restart(&[
        "--set",
        "contact.normal_stiffness=60.0",
        "--set",
        "fluid.viscosity=2e-3",
    ]);
    assert!(
        message.contains("contact.normal_stiffness (50.0 -> 60.0)")
            && message.contains("fluid.viscosity (0.001 -> 0.002)"),
        "{message}"
    );
    let message = restart(&["--set", "output.phase_bins=6"]);
    assert!(message.contains("output.phase_bins (4 -> 6)"), "{message}");

    // With the previous checkpoint beside it a damaged latest one gives way to it
    // (tests/faults.rs); alone, each damage is refused with its reason.
    std::fs::remove_file(run.join("checkpoint/state.previous.bin")).unwrap();
    let latest = run.join("checkpoint/state.bin");
    let bytes = std::fs::read(&latest).unwrap();
    let mut damaged = bytes.clone();
    let middle = damaged.len() / 2;
    damaged[middle] ^= 0x55;
    std::fs::write(&latest, &damaged).unwrap();
    assert!(restart(&[]).contains("is corrupt"));
    std::fs::write(&latest, &bytes[..bytes.len() / 3]).unwrap();
    assert!(restart(&[]).contains("is truncated"));
    let mut future = bytes.clone();
    let next_version = sheetflow::output::checkpoint::FORMAT_VERSION + 1;
    future[16..20].copy_from_slice(&next_version.to_le_bytes());
    std::fs::write(&latest, &future).unwrap();
    let message = restart(&[]);
    assert!(
        message.contains(&format!("checkpoint format version {next_version}")),
        "{message}"
    );
    std::fs::write(&latest, b"not a checkpoint").unwrap();
    assert!(restart(&[]).contains("not a sheetflow checkpoint"));
    std::fs::remove_dir_all(run.join("checkpoint")).unwrap();
    let message = restart(&[]);
    assert!(
        message.contains("holds no checkpoint: the folder") && message.contains("does not exist"),
        "{message}"
    );
    std::fs::remove_dir_all(&directory).unwrap();
}

/// Sends `signal` (a `kill` name such as "TERM") to the process.
fn send(signal: &str, child: &std::process::Child) {
    let status = std::process::Command::new("kill")
        .args([&format!("-{signal}"), &child.id().to_string()])
        .status()
        .unwrap();
    assert!(status.success());
}

/// Waits until `file` in `directory` exists and has more than `lines` lines.
fn wait_for(directory: &Path, file: &str, lines: usize) {
    let started = Instant::now();
    while std::fs::read_to_string(directory.join(file)).map_or(0, |text| text.lines().count())
        <= lines
    {
        assert!(started.elapsed() < Duration::from_secs(120), "no {file}");
        std::thread::sleep(Duration::from_millis(10));
    }
}

/// SIGTERM (what a batch scheduler sends at the end of a job) stops the run as SIGINT does:
/// a checkpoint, the restart command, exit status 128 + 15.
#[test]
fn sigterm_checkpoints_and_stops() {
    let directory = scratch("restart", "sigterm");
    let child = std::process::Command::new(env!("CARGO_BIN_EXE_sheetflow"))
        .args([
            "run",
            &small_oscillatory(),
            "--set",
            "time.end=0.8",
            "--out",
        ])
        .arg(&directory)
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    wait_for(&directory, "series.csv", 6);
    send("TERM", &child);
    let output = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(143), "{stderr}");
    assert!(
        stderr.contains("interrupted by SIGTERM at t = "),
        "{stderr}"
    );
    assert!(directory.join("checkpoint/state.bin").exists());
    std::fs::remove_dir_all(&directory).unwrap();
}

/// A second signal ends the process at once, without waiting for the step to end: on a grid
/// whose every step takes about a second, the first SIGINT is still waiting for its step when
/// the second arrives 0.1 s later.
#[test]
fn a_second_signal_ends_the_run_at_once() {
    let directory = scratch("restart", "second-signal");
    let case = Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/channel.toml");
    let child = std::process::Command::new(env!("CARGO_BIN_EXE_sheetflow"))
        .arg("run")
        .arg(&case)
        .args([
            "--set",
            "domain.cells=[256, 128, 128]",
            "--set",
            "output.every=1e-4",
            "--set",
            "time.dt=1e-4",
            "--threads",
            "1",
            "--out",
        ])
        .arg(&directory)
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    wait_for(&directory, "series.csv", 1);
    let started = Instant::now();
    send("INT", &child);
    std::thread::sleep(Duration::from_millis(100));
    send("INT", &child);
    let output = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    println!(
        "stopped {:.2} s after the first signal",
        started.elapsed().as_secs_f64()
    );
    assert_eq!(output.status.code(), Some(130), "{stderr}");
    assert!(
        !stderr.contains("interrupted by SIGINT"),
        "the run stopped gracefully, not at once: {stderr}"
    );
    std::fs::remove_dir_all(&directory).unwrap();
}

/// A run killed hard (SIGKILL, no chance to write anything) continues from the checkpoint it
/// wrote by wall-clock time (`output.checkpoint_wall_minutes`), with no checkpoint due by
/// simulated time.
#[test]
fn a_killed_run_continues_from_its_wall_clock_checkpoint() {
    let directory = scratch("restart", "wall-clock");
    let case = small_oscillatory();
    let overrides = [
        "--set",
        "time.end=0.8",
        "--set",
        "output.checkpoint_wall_minutes=0.002",
    ];
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_sheetflow"))
        .arg("run")
        .arg(&case)
        .args(overrides)
        .arg("--out")
        .arg(&directory)
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let state = directory.join("checkpoint/state.bin");
    wait_for(&directory, "series.csv", 6);
    let started = Instant::now();
    while !state.exists() {
        assert!(started.elapsed() < Duration::from_secs(60), "no checkpoint");
        std::thread::sleep(Duration::from_millis(10));
    }
    // Let the checkpoint's atomic rename finish, then kill.
    std::thread::sleep(Duration::from_millis(50));
    child.kill().unwrap();
    let status = child.wait().unwrap();
    assert_eq!(
        status.code(),
        None,
        "the run ended by itself before the kill"
    );
    let mut args = vec!["run", &case];
    args.extend(overrides);
    args.extend(["--restart", directory.to_str().unwrap()]);
    sheetflow_ok(&args);
    // The continued run reaches the end, its rows in time order without a gap or a repeat.
    let series = series_without_wall_time(&directory);
    let times: Vec<f64> = series[1..]
        .iter()
        .map(|row| row[0].parse().unwrap())
        .collect();
    assert!(
        (times.last().unwrap() - 0.8).abs() < 1e-9,
        "the run ended at {:?}",
        times.last()
    );
    let steps: Vec<f64> = times.windows(2).map(|pair| pair[1] - pair[0]).collect();
    assert!(
        steps
            .iter()
            .all(|step| (step - steps[0]).abs() < 1e-9 * steps[0].max(1.0)),
        "rows not evenly spaced after the restart: {times:?}"
    );
    let summary = std::fs::read_to_string(directory.join("summary.json")).unwrap();
    assert!(summary.contains("\"q_s\""), "{summary}");
    std::fs::remove_dir_all(&directory).unwrap();
}

/// The disk-space check: a run that would write more than the disk holds is refused before it
/// starts, with the sizes and what to change.
#[test]
fn a_run_that_would_fill_the_disk_is_refused_before_it_starts() {
    let directory = scratch("restart", "disk");
    let case = Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/channel.toml");
    // 10^8 VTK frames of 5000 cells: about 5e13 bytes.
    let output = sheetflow(&[
        "run",
        case.to_str().unwrap(),
        "--set",
        "time.end=100",
        "--set",
        "output.writers=[\"vtk\"]",
        "--set",
        "output.vtk_every=1e-6",
        "--out",
        directory.to_str().unwrap(),
    ]);
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(!output.status.success(), "{stderr}");
    assert!(stderr.contains("MB are free there"), "{stderr}");
    assert!(!directory.join("series.csv").exists());
    std::fs::remove_dir_all(&directory).unwrap();
}

/// A restart may change the output interval, and the change takes effect at the restart: the
/// rows up to it keep the first run's interval, the rows after it come at the new one.
#[test]
fn a_restart_writes_at_a_changed_output_interval_from_its_time_on() {
    let directory = scratch("restart", "interval");
    let out = directory.join("run");
    let case = small_oscillatory();
    let out_text = out.to_str().unwrap();
    sheetflow_ok(&["run", &case, "--set", "time.end=0.05", "--out", out_text]);
    let output = sheetflow(&[
        "run",
        &case,
        "--set",
        "time.end=0.06",
        "--set",
        "output.every=0.0025",
        "--restart",
        out_text,
    ]);
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(output.status.success(), "{stderr}");
    assert!(
        stderr.contains("restart: output.every changes from 0.005 to 0.0025"),
        "{stderr}"
    );
    let rows = series_without_wall_time(&out);
    let times: Vec<f64> = rows[1..]
        .iter()
        .map(|row| row[0].parse().unwrap())
        .collect();
    let expected: Vec<f64> = (0..=10)
        .map(|n| 0.005 * n as f64)
        .chain((1..=4).map(|n| 0.05 + 0.0025 * n as f64))
        .collect();
    assert_eq!(times.len(), expected.len(), "{times:?}");
    for (time, expected) in times.iter().zip(&expected) {
        assert!((time - expected).abs() < 1e-9, "{times:?}");
    }
    std::fs::remove_dir_all(&directory).unwrap();
}
