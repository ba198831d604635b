//! `sheetflow run`: load the case (or the checkpoint of a run to continue), claim the output
//! directory, build the simulation, settle its bed, decompose it over the ranks and run it to
//! its end with a progress report; a signal checkpoints and stops it.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicUsize};

use indicatif::{ProgressBar, ProgressStyle};

use sheetflow::case::{self, LoadedCase};
use sheetflow::communicator::Communicator;
use sheetflow::output::checkpoint;
use sheetflow::simulation::{PreparedRun, Progress, RunError, Simulation, SimulationState, Start};

use crate::{Failure, load};

/// A rank other than 0 of `run`: the same model without outputs, decomposed, stepping with
/// the others.
fn run_follower(
    loaded: &LoadedCase,
    state: Option<SimulationState>,
    axis: usize,
    world: &dyn Communicator,
) -> Result<(), Failure> {
    let mut simulation = Simulation::from_case(loaded, None).map_err(|error| error.to_string())?;
    simulation.start(state)?;
    simulation.model.decompose_along(world, axis)?;
    catch_signals(&mut simulation)?;
    simulation
        .run_on(world, &mut |_| {})
        .map(|_| ())
        .map_err(|error| Failure::from(format!("rank {}: run stopped: {error}", world.rank())))
}

/// The case and, for a restart, the checkpointed state to continue from.
fn load_run(
    path: &Path,
    overrides: &[String],
    restart: Option<&Path>,
) -> Result<(LoadedCase, Option<SimulationState>), String> {
    let Some(from) = restart else {
        return Ok((load(path, overrides)?, None));
    };
    let (state, file, passed_over): (SimulationState, _, _) = checkpoint::read_newest(from)?;
    for line in &passed_over {
        eprintln!("restart: passed over {line}");
    }
    if !passed_over.is_empty() {
        eprintln!("restart: continuing from {}", file.display());
    }
    if state.program != sheetflow::PROGRAM {
        eprintln!(
            "warning: the checkpoint was written by {}; this is {}",
            state.program,
            sheetflow::PROGRAM
        );
    }
    let (loaded, changes) =
        case::load_for_restart(path, overrides, &state.case).map_err(|error| {
            let lines: Vec<String> = error.messages.iter().map(|m| format!("  {m}")).collect();
            format!(
                "cannot restart {} from {}:\n{}",
                path.display(),
                from.display(),
                lines.join("\n")
            )
        })?;
    for change in changes {
        eprintln!(
            "restart: {} changes from {} to {}",
            change.key, change.old, change.new
        );
    }
    if loaded.case.time.end <= state.time() {
        return Err(format!(
            "cannot restart {} from {}: time.end = {} s is not after the checkpoint's t = {:.6} s; \
             give a later end (for example --set time.end=...)",
            path.display(),
            file.display(),
            loaded.case.time.end,
            state.time()
        ));
    }
    Ok((loaded, Some(state)))
}

/// Ask the run to checkpoint and stop at the end of its current step on the first SIGINT or
/// SIGTERM; a second one ends the process at once.
fn catch_signals(simulation: &mut Simulation) -> Result<(), String> {
    use signal_hook::consts::{SIGINT, SIGTERM};
    let requested = Arc::new(AtomicUsize::new(0));
    let seen = Arc::new(AtomicBool::new(false));
    for signal in [SIGINT, SIGTERM] {
        let registered = signal_hook::flag::register_conditional_shutdown(
            signal,
            128 + signal,
            Arc::clone(&seen),
        )
        .and_then(|_| signal_hook::flag::register(signal, Arc::clone(&seen)))
        .and_then(|_| {
            signal_hook::flag::register_usize(signal, Arc::clone(&requested), signal as usize)
        });
        registered.map_err(|error| format!("cannot install the signal handlers: {error}"))?;
    }
    simulation.interrupt = Some(requested);
    Ok(())
}

/// Say what is about to run (through `say`): the grid, the first step and the end, and the
/// grains.
fn say_what_runs(
    simulation: &Simulation,
    loaded: &LoadedCase,
    derived: &case::Derived,
    directory: &Path,
    say: &dyn Fn(String),
) {
    say(format!(
        "sheetflow {}: {} cells, initial dt {:.3e} s ({}), end {} s, output in {}",
        env!("CARGO_PKG_VERSION"),
        derived.cell_count,
        derived.dt,
        derived.dt_reason,
        loaded.case.time.end,
        directory.display()
    ));
    if let Some(dem) = &simulation.model.dem {
        say(format!(
            "particles: {} ({} fixed), DEM step {:.3e} s",
            dem.particles.len(),
            dem.particles.len() - dem.particles.mobile_count(),
            simulation.model.dem_dt
        ));
        if dem.particles.mobile_count() == 0 {
            say(
                "particles: every grain is fixed: a flow through a fixed bed, summarised as a \
                 flow (no transport)"
                    .to_string(),
            );
        }
    }
}

/// Cut the model over the ranks of `world` along `axis` and say how (through `say`).
fn decompose(
    simulation: &mut Simulation,
    world: &dyn Communicator,
    axis: usize,
    say: &dyn Fn(String),
) -> Result<(), String> {
    simulation.model.decompose_along(world, axis)?;
    let fluid = match &simulation.model.fluid.slabs {
        Some(slabs) => format!("the fluid's {} cells along x cut too", slabs.whole.n[0]),
        None => String::from("the fluid whole on every rank"),
    };
    say(format!(
        "ranks: {}, slabs along {} ({fluid}), {} thread(s) each",
        world.size(),
        ["x", "y"][axis],
        rayon::current_num_threads()
    ));
    Ok(())
}

/// The progress of a run: a bar on a terminal, else a line every 10 s of wall time.
struct ProgressReport {
    bar: Option<ProgressBar>,
    last_line: std::time::Instant,
}

impl ProgressReport {
    fn new(terminal: bool) -> ProgressReport {
        let bar = terminal.then(|| {
            let bar = ProgressBar::new(1000);
            bar.set_style(
                ProgressStyle::with_template(
                    "{bar:40} {percent:>3}% {msg} [{elapsed_precise}, ETA {eta}]",
                )
                .expect("the template is valid"),
            );
            bar
        });
        ProgressReport {
            bar,
            last_line: std::time::Instant::now(),
        }
    }

    fn report(&mut self, progress: &Progress, say: &dyn Fn(String)) {
        let message = format!(
            "t = {:.4} / {} s, {} steps, {:.3e} cell-steps/s",
            progress.time, progress.end_time, progress.steps, progress.cell_steps_per_second
        );
        match &self.bar {
            Some(bar) => {
                bar.set_position((1000.0 * progress.time / progress.end_time) as u64);
                bar.set_message(message);
            }
            None => {
                if self.last_line.elapsed().as_secs_f64() >= 10.0 {
                    self.last_line = std::time::Instant::now();
                    say(format!("{message}, wall {:.1} s", progress.wall_seconds));
                }
            }
        }
    }

    fn finish(&self) {
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
    }
}

/// Say how the run began (through `say`): the restart's time, or the settling stage's outcome.
fn report_start(start: Start, say: &dyn Fn(String)) {
    match start {
        Start::Restored { time } => say(format!("restart: continuing from t = {time:.6} s")),
        Start::Fresh {
            settled: Some(report),
        } => {
            let state = if report.converged {
                "settled"
            } else {
                "NOT settled (settle.max_time reached)"
            };
            say(format!(
                "settle: {state} after {:.4} s ({} DEM steps), kinetic energy {:.2e} m g D per \
                 grain",
                report.time, report.steps, report.relative_kinetic_energy
            ));
        }
        Start::Fresh { settled: None } => {}
    }
}

/// What `sheetflow run` was asked to do.
pub struct RunRequest<'a> {
    /// The case file.
    pub path: &'a Path,
    /// Output directory (default: the restart's, else runs/<case stem>/).
    pub out: Option<PathBuf>,
    /// The `--set` overrides.
    pub overrides: &'a [String],
    /// The run directory to continue from.
    pub restart: Option<PathBuf>,
    /// Replace an earlier run in the output directory.
    pub overwrite: bool,
}

impl RunRequest<'_> {
    /// The command that continues this run from its checkpoint in `directory`: the same case
    /// file and overrides, so that the continuation runs the same case.
    fn continuation(&self, directory: &Path) -> String {
        let mut words = vec![
            "sheetflow run".to_string(),
            shell_word(&self.path.display().to_string()),
            "--restart".to_string(),
            shell_word(&directory.display().to_string()),
        ];
        for value in self.overrides {
            words.push("--set".to_string());
            words.push(shell_word(value));
        }
        format!("`{}`", words.join(" "))
    }
}

/// `word` quoted for a POSIX shell where it needs it.
fn shell_word(word: &str) -> String {
    let plain = |c: char| c.is_ascii_alphanumeric() || "-_./=:,+@%".contains(c);
    if !word.is_empty() && word.chars().all(plain) {
        word.to_string()
    } else {
        format!("'{}'", word.replace('\'', "'\\''"))
    }
}

/// `sheetflow run`: on one process, or on the ranks of `world` (rank 0 writes the outputs and
/// prints; every rank reads the case and the checkpoint). A non-empty `label` begins every
/// line it prints and rules out the progress bar: several runs share the terminal
/// (`validate --all --jobs`).
pub fn run(
    request: &RunRequest,
    axis: usize,
    world: &dyn Communicator,
    label: &str,
) -> Result<(), Failure> {
    let say = |line: String| match label {
        "" => eprintln!("{line}"),
        _ => eprintln!("{label}: {line}"),
    };
    let RunRequest {
        path,
        overrides,
        ref restart,
        ..
    } = *request;
    let (loaded, state) = load_run(path, overrides, restart.as_deref())?;
    let directory = request
        .out
        .clone()
        .or_else(|| restart.clone())
        .unwrap_or_else(|| Path::new("runs").join(&loaded.stem));
    if world.rank() != 0 {
        return run_follower(&loaded, state, axis, world);
    }
    let restart_time = state.as_ref().map(SimulationState::time);
    let command: Vec<String> = std::env::args().collect();
    let PreparedRun {
        mut simulation,
        lock: _lock,
        notes,
    } = Simulation::prepare(
        &loaded,
        &directory,
        restart.as_deref().zip(restart_time),
        request.overwrite,
        &command,
    )?;
    for note in notes {
        say(note);
    }
    let derived = case::derive(&loaded.case);
    say_what_runs(&simulation, &loaded, &derived, &directory, &say);
    report_start(simulation.start(state)?, &say);
    if world.size() > 1 {
        decompose(&mut simulation, world, axis, &say)?;
    }
    catch_signals(&mut simulation)?;
    let mut progress = ProgressReport::new(std::io::stderr().is_terminal() && label.is_empty());
    let summary = simulation.run_on(world, &mut |at: &Progress| progress.report(at, &say));
    progress.finish();
    let continuation = request.continuation(&directory);
    let summary = summary.map_err(|error| match error {
        RunError::Interrupted { signal, .. } => Failure {
            message: format!("run stopped: {error}\nto continue: {continuation}"),
            code: 128 + signal as u8,
        },
        other => Failure::from(format!("run stopped: {other}\nto continue: {continuation}")),
    })?;
    say(format!(
        "done: {} steps in {:.2} s wall ({:.3e} cell-steps/s); output in {}",
        summary.steps,
        summary.wall_seconds,
        summary.cell_steps_per_second,
        directory.display()
    ));
    Ok(())
}
