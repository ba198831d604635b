//! The `sheetflow` command line (docs/design.md §3): run, check, bench, formula, validate.

mod allocator;
mod formula_command;
mod validate_command;

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicUsize};

use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};

use sheetflow::bench::ranks::RankBench;
use sheetflow::case::{self, LoadedCase};
use sheetflow::communicator::{Communicator, SingleProcess};
use sheetflow::output::{self, checkpoint};
use sheetflow::parallel::Decomposition;
use sheetflow::simulation::{Progress, RunError, Simulation, SimulationState, Start};

#[derive(Parser)]
#[command(
    name = "sheetflow",
    version,
    about = "CFD-DEM solver for sand transport in sheet flow"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a case.
    Run {
        /// The case file (TOML).
        case: PathBuf,
        /// Output directory (default runs/<case file stem>/).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Override a case value, e.g. --set time.end=20 (repeatable).
        #[arg(long = "set", value_name = "KEY.PATH=VALUE")]
        overrides: Vec<String>,
        /// Number of threads (default: all cores).
        #[arg(long)]
        threads: Option<usize>,
        /// Continue the run whose checkpoint is in DIR/checkpoint/ (output goes on in DIR
        /// unless --out says otherwise).
        #[arg(long, value_name = "DIR")]
        restart: Option<PathBuf>,
        /// Replace an earlier run in the output directory: its outputs are removed first
        /// (without it, a fresh run into a directory that holds a run is refused).
        #[arg(long, conflicts_with = "restart")]
        overwrite: bool,
        /// On MPI ranks: cut the box into slabs along x (default) or y. Along y the fluid
        /// stays whole on every rank.
        #[arg(long, default_value = "x", value_parser = ["x", "y"])]
        slabs: String,
    },
    /// Validate a case; print the resolved case and the derived numbers.
    Check {
        case: PathBuf,
        #[arg(long = "set", value_name = "KEY.PATH=VALUE")]
        overrides: Vec<String>,
        /// Print the decomposition of the grains over this many ranks (default: the ranks of
        /// an `mpirun`, else none).
        #[arg(long)]
        ranks: Option<usize>,
        /// With --ranks: slabs along x (default) or y.
        #[arg(long, default_value = "x", value_parser = ["x", "y"])]
        slabs: String,
    },
    /// Evaluate a transport formula, threshold or settling velocity, e.g.
    /// `sheetflow formula meyer_peter_muller --theta 0.1:1.5:8`; `sheetflow formula list` lists
    /// them, `sheetflow formula NAME --help` gives one formula's keys and defaults.
    #[command(disable_help_flag = true)]
    Formula {
        /// The formula's name.
        #[arg(allow_hyphen_values = true)]
        name: String,
        /// --key value pairs; one value may be a range low:high:count.
        #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
        arguments: Vec<String>,
    },
    /// Remake the PNG figures of a run directory in DIR/plots/.
    Plot {
        /// A directory written by `sheetflow run`.
        directory: PathBuf,
    },
    /// Validation against measurements: `validate --list`, `validate NAME`, `validate --all`.
    Validate(validate_command::Request),
    /// Throughput benchmarks: fluid, dem, coupled, sheetflow (default: all).
    Bench {
        /// Which benchmark (default: all).
        name: Option<String>,
        #[arg(long)]
        threads: Option<usize>,
        /// Largest bed `bench dem` times (default: all, up to 10^6 grains).
        #[arg(long)]
        max_particles: Option<usize>,
        /// `bench ranks`: 10^4 grains per rank (weak scaling) instead of 2 x 10^4 in all.
        #[arg(long)]
        weak: bool,
        /// `bench ranks`: timed steps of each state (default 1000).
        #[arg(long)]
        steps: Option<u64>,
        /// `bench ranks`: write every grain's id and position after the sheared run here.
        #[arg(long)]
        positions: Option<PathBuf>,
    },
}

/// A failed command: the message and the process exit code.
struct Failure {
    message: String,
    code: u8,
}

impl From<String> for Failure {
    fn from(message: String) -> Failure {
        Failure { message, code: 1 }
    }
}

/// The system allocator, with a message and exit status 3 where an allocation fails.
#[global_allocator]
static ALLOCATOR: allocator::Allocator = allocator::Allocator;

fn main() -> ExitCode {
    allocator::read_test_limit();
    let cli = Cli::parse();
    let world = world();
    let several_ranks = (world.size() > 1).then_some(world.size());
    let on_ranks = matches!(
        cli.command,
        Command::Bench { .. } | Command::Check { .. } | Command::Run { .. }
    );
    if several_ranks.is_some() && !on_ranks {
        if world.rank() == 0 {
            eprintln!(
                "error: on {} ranks sheetflow runs `run`, `bench` and `check` only \
                 (docs/parallel.md)",
                world.size()
            );
        }
        return ExitCode::from(2);
    }
    let result: Result<(), Failure> = match cli.command {
        Command::Run {
            case,
            out,
            overrides,
            threads,
            restart,
            overwrite,
            slabs,
        } => on_threads(threads, || {
            let axis = slab_axis(&slabs);
            let request = RunRequest {
                path: &case,
                out,
                overrides: &overrides,
                restart,
                overwrite,
            };
            run(&request, axis, &*world, "")
        }),
        Command::Check {
            case,
            overrides,
            ranks,
            slabs,
        } if world.rank() == 0 => check(
            &case,
            &overrides,
            ranks
                .or(several_ranks)
                .map(|ranks| (ranks, slab_axis(&slabs))),
        )
        .map_err(Failure::from),
        Command::Check { .. } => Ok(()),
        Command::Validate(request) => {
            let overwrite = request.overwrite;
            let runner = |case: &Path, directory: &Path, restart: bool, label: &str| {
                let request = RunRequest {
                    path: case,
                    out: Some(directory.to_path_buf()),
                    overrides: &[],
                    restart: restart.then(|| directory.to_path_buf()),
                    overwrite,
                };
                run(&request, 0, &SingleProcess, label).map_err(|failure| {
                    validate_command::RunFailure {
                        interrupted: failure.code > 128,
                        message: failure.message,
                    }
                })
            };
            let validate = || validate_command::validate(&request, &runner).map_err(Failure::from);
            if request.jobs > 1 {
                // Each job starts its own pool of workers (validate_command::run_concurrently).
                validate()
            } else {
                on_threads(request.threads, validate)
            }
        }
        Command::Bench {
            name,
            threads,
            max_particles,
            weak,
            steps,
            positions,
        } => on_threads(threads, || {
            let ranks = RankBench {
                weak,
                steps,
                positions,
            };
            bench(
                name.as_deref(),
                max_particles.unwrap_or(usize::MAX),
                &ranks,
                &*world,
            )
            .map_err(Failure::from)
        }),
        Command::Plot { directory } => sheetflow::output::figures::plot_run(&directory)
            .map(|written| {
                for path in written {
                    println!("{}", path.display());
                }
            })
            .map_err(Failure::from),
        Command::Formula { name, arguments } => formula_command::formula(&name, &arguments)
            .map(|lines| {
                for line in lines {
                    println!("{line}");
                }
            })
            .map_err(Failure::from),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(failure) => {
            eprintln!("error: {}", failure.message);
            ExitCode::from(failure.code)
        }
    }
}

/// Run `work` on a pool of `threads` workers (default: one per core). The calling thread is
/// the pool's first worker, so a parallel loop starts on it without handing the job to a
/// sleeping thread and waiting for it to come back (with one thread, nothing is handed over at
/// all); it also stays the thread that calls MPI. Work under it must not block on another OS
/// thread that uses the pool: with one thread the pool is the caller alone, and a job handed to
/// it from elsewhere would wait for it forever (thread ranks, `communicator::threads`, are for the
/// tests and never run under here).
fn on_threads(
    threads: Option<usize>,
    work: impl FnOnce() -> Result<(), Failure>,
) -> Result<(), Failure> {
    let mut builder = rayon::ThreadPoolBuilder::new();
    if let Some(threads) = threads {
        if threads == 0 {
            return Err(String::from("--threads must be at least 1").into());
        }
        builder = builder.num_threads(threads);
    }
    builder
        .use_current_thread()
        .build_global()
        .map_err(|error| format!("cannot start the worker threads: {error}"))?;
    work()
}

/// The ranks of this run: MPI's world when built with the `mpi` feature (one rank when
/// started without `mpirun`), otherwise this one process.
fn world() -> Box<dyn Communicator> {
    #[cfg(feature = "mpi")]
    if let Some(world) = sheetflow::communicator::mpi_ranks::MpiRanks::initialize() {
        return Box::new(world);
    }
    Box::new(SingleProcess)
}

fn load(path: &Path, overrides: &[String]) -> Result<LoadedCase, String> {
    case::load(path, overrides).map_err(|error| {
        let lines: Vec<String> = error.messages.iter().map(|m| format!("  {m}")).collect();
        format!("invalid case {}:\n{}", path.display(), lines.join("\n"))
    })
}

/// The axis of `--slabs x|y`.
fn slab_axis(name: &str) -> usize {
    usize::from(name == "y")
}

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
struct RunRequest<'a> {
    /// The case file.
    path: &'a Path,
    /// Output directory (default: the restart's, else runs/<case stem>/).
    out: Option<PathBuf>,
    /// The `--set` overrides.
    overrides: &'a [String],
    /// The run directory to continue from.
    restart: Option<PathBuf>,
    /// Replace an earlier run in the output directory.
    overwrite: bool,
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

/// Take the run directory for this run: create it, lock it against a second writer, refuse
/// (or with `overwrite` clear) an earlier run there when this one is `fresh`, and remove the
/// temporary files a killed run left. The lock is held until the returned value is dropped.
fn claim_directory(
    directory: &Path,
    fresh: bool,
    overwrite: bool,
    say: &dyn Fn(String),
) -> Result<output::run_directory::RunLock, String> {
    use output::run_directory;
    std::fs::create_dir_all(directory).map_err(|error| {
        format!(
            "cannot create the output directory {}: {error}",
            directory.display()
        )
    })?;
    let lock = run_directory::lock(directory)?;
    if !lock.note.is_empty() {
        say(format!("{}: {}", directory.display(), lock.note));
    }
    if fresh {
        run_directory::claim_for_fresh_run(directory, overwrite)?;
    }
    let removed = run_directory::remove_stray_temporaries(directory);
    if removed > 0 {
        say(format!(
            "{}: removed {removed} temporary file(s) left by an interrupted write",
            directory.display()
        ));
    }
    Ok(lock)
}

/// `sheetflow run`: on one process, or on the ranks of `world` (rank 0 writes the outputs and
/// prints; every rank reads the case and the checkpoint). A non-empty `label` begins every
/// line it prints and rules out the progress bar: several runs share the terminal
/// (`validate --all --jobs`).
fn run(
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
    let _lock = claim_directory(&directory, state.is_none(), request.overwrite, &say)?;
    let derived = case::derive(&loaded.case);
    for warning in case::warnings(&loaded.case) {
        say(format!("warning: {warning}"));
    }
    case::memory::check_case_fits(&loaded.case, &loaded.directory)?;
    let mut simulation =
        Simulation::from_case(&loaded, Some(&directory)).map_err(|error| error.to_string())?;
    output::preflight(&directory, simulation.output_estimate())?;
    let restart_time = state.as_ref().map(SimulationState::time);
    output::record_provenance(
        &directory,
        &std::env::args().collect::<Vec<_>>(),
        rayon::current_num_threads(),
        restart.as_deref().zip(restart_time),
    )
    .map_err(|error| {
        format!(
            "cannot write {}/provenance.toml: {error}",
            directory.display()
        )
    })?;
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

fn check(path: &Path, overrides: &[String], ranks: Option<(usize, usize)>) -> Result<(), String> {
    let loaded = load(path, overrides)?;
    let case = &loaded.case;
    case::memory::check_case_fits(case, &loaded.directory)?;
    let derived = case::derive(case);
    println!(
        "# resolved case ({}), every default filled in",
        path.display()
    );
    println!("{}", case::keys::annotate(&case::to_toml(case)));
    println!("# derived numbers");
    let h = derived.cell_size;
    println!(
        "cells            = {} ({} x {} x {})",
        derived.cell_count, case.domain.cells[0], case.domain.cells[1], case.domain.cells[2]
    );
    println!(
        "cell size (m)    = {:.4e} x {:.4e} x {:.4e}",
        h[0], h[1], h[2]
    );
    println!("kinematic nu     = {:.4e} m^2/s", derived.nu);
    println!(
        "velocity scale   = {:.4e} m/s ({})",
        derived.velocity_scale, derived.velocity_source
    );
    println!("Reynolds number  = {:.4e} (U Lz / nu)", derived.reynolds);
    println!(
        "advective dt     = {:.4e} s at CFL {}",
        derived.advective_dt, case.time.cfl
    );
    println!("viscous limit dt = {:.4e} s", derived.viscous_dt);
    println!(
        "time step        = {:.4e} s, set by {}",
        derived.dt, derived.dt_reason
    );
    println!(
        "steps to end     = {:.0} (estimate)",
        derived.estimated_steps
    );
    if let Some(delta) = derived.stokes_layer {
        println!(
            "Stokes layer     = {:.4e} m = sqrt(2 nu / omega), {:.1} cells across",
            delta,
            delta / h[2]
        );
    }
    println!(
        "memory (fluid)   = {:.1} MiB",
        derived.memory_bytes / 1048576.0
    );
    print_particles(&loaded, ranks)?;
    if let Some((ranks, axis)) = ranks {
        print_fluid_decomposition(case, ranks, axis);
    }
    println!("flag matrix (x-z section at the first y row, top first):");
    let grid = case::grid(case);
    if grid.n[0] <= 60 && grid.n[2] <= 60 {
        print!("{}", grid.flag_cross_section_xz(1));
    } else {
        println!(
            "  (grid too large to print; faces: {:?})",
            grid.faces.map(|face| face.flag())
        );
    }
    for warning in case::warnings(case) {
        println!("warning: {warning}");
    }
    Ok(())
}

/// The particle part of `check`: counts, contact time, DEM step, sub-steps, overlap.
fn print_particles(loaded: &LoadedCase, ranks: Option<(usize, usize)>) -> Result<(), String> {
    let case = &loaded.case;
    if case.particles.is_none() {
        return Ok(());
    }
    let dem = case::dem::dem_model(case, &loaded.directory)
        .map_err(|error| error.to_string())?
        .expect("the case has particles");
    let contact_time = case::dem::contact_time(case);
    let dem_dt = case::dem::dem_dt(case);
    let derived = case::derive(case);
    println!(
        "particles        = {} ({} mobile, {} fixed)",
        dem.particles.len(),
        dem.particles.mobile_count(),
        dem.particles.len() - dem.particles.mobile_count()
    );
    println!("contact time     = {contact_time:.4e} s (two median grains)");
    println!(
        "DEM step         = {dem_dt:.4e} s = t_c / {:.1}",
        contact_time / dem_dt
    );
    println!(
        "DEM sub-steps    = {:.0} per fluid step (initial)",
        (derived.dt / dem_dt).ceil()
    );
    if let Some(overlap) = case::dem::expected_overlap(case) {
        println!(
            "expected overlap = {:.3} % of D at contact.impact_speed",
            100.0 * overlap
        );
    }
    println!(
        "memory (DEM)     = {:.1} MiB (about 450 bytes per grain)",
        450.0 * dem.particles.len() as f64 / 1048576.0
    );
    if let Some((ranks, axis)) = ranks {
        print_decomposition(&dem, ranks, axis)?;
    }
    print_coupling(case);
    Ok(())
}

/// The decomposition part of `check`: slabs along x, the halo and each rank's grains.
fn print_decomposition(
    dem: &sheetflow::particles::DemModel,
    ranks: usize,
    axis: usize,
) -> Result<(), String> {
    if ranks == 0 {
        return Err(String::from("--ranks must be at least 1"));
    }
    let slabs = Decomposition::new(&dem.domain, axis, ranks);
    let largest_radius = dem.particles.radius.iter().copied().fold(0.0, f64::max);
    let halo = 2.0 * largest_radius + dem.neighbours.skin;
    let census = slabs.census(&dem.particles.position, halo);
    println!("decomposition    = {slabs}");
    println!(
        "halo             = {halo:.4e} m = 2 R_max + skin ({:.2} slab widths)",
        halo / slabs.width()
    );
    for rank in 0..ranks {
        println!(
            "rank {rank:<11} = {} grains owned, {} ghosts, peers {:?}",
            census.owned[rank],
            census.ghosts[rank],
            slabs.peers(rank, halo)
        );
    }
    if slabs.width() < 0.5 * dem.neighbours.skin {
        println!(
            "warning: slabs narrower than half the skin: grains may cross two in one list period"
        );
    }
    Ok(())
}

/// The fluid part of `check --ranks`: its slabs along x, or why it stays whole on every rank.
fn print_fluid_decomposition(case: &case::Case, ranks: usize, axis: usize) {
    let grid = case::grid(case);
    let cut = if axis == 1 {
        Err(String::from("the fluid is cut along x only"))
    } else if case.particles.is_none() {
        sheetflow::fluid::slab::FluidSlabs::new(&grid, ranks, 0).map(|_| ())
    } else {
        let half_width = case::coupling::coupling_parameters(case)
            .map(|parameters| grid.h[0].max(parameters.kernel_width));
        sheetflow::simulation::fluid_cut_with_grains(&grid, half_width, ranks)
    };
    match cut {
        Ok(()) => {
            let widths: Vec<String> = (0..ranks)
                .map(|rank| {
                    let slabs = sheetflow::fluid::slab::FluidSlabs::new(&grid, ranks, rank)
                        .expect("checked above");
                    let modes = slabs.own_y_modes();
                    format!(
                        "rank {rank}: cells {}..{}, y modes {}..{}",
                        slabs.start(),
                        slabs.start() + slabs.count(),
                        modes.start,
                        modes.end
                    )
                })
                .collect();
            println!(
                "fluid slabs      = along x, one ghost layer a side ({} values a field per face); {}",
                (grid.n[1] + 2) * (grid.n[2] + 2),
                widths.join("; ")
            );
        }
        Err(why) => println!("fluid slabs      = none, the fluid is whole on every rank: {why}"),
    }
}

/// The coupling part of `check`: mode, drag law, kernel, and the particle response time the
/// fluid step must resolve.
fn print_coupling(case: &case::Case) {
    let Some(parameters) = case::coupling::coupling_parameters(case) else {
        println!("coupling         = none: particles and fluid do not interact (no [coupling])");
        return;
    };
    let spec = case.particles.as_ref().expect("coupling needs particles");
    let diameter = case::dem::median_diameter(spec);
    let grid = case::grid(case);
    let half_width: Vec<String> = (0..3)
        .map(|d| format!("{:.2}", grid.h[d].max(parameters.kernel_width) / grid.h[d]))
        .collect();
    println!(
        "coupling         = {}, drag {}, added mass C_M = {}, lift {}, lubrication {}",
        toml::Value::try_from(parameters.mode).expect("a name"),
        toml::Value::try_from(parameters.drag).expect("a name"),
        parameters.added_mass,
        parameters.lift,
        case::coupling::lubrication(case).map_or("off".to_string(), |lubrication| format!(
            "for gaps below {:.2e} m",
            lubrication.max_gap
        ))
    );
    println!(
        "kernel           = hat, half-width [{}] cells, cells = [{:.2}, {:.2}, {:.2}] D",
        half_width.join(", "),
        grid.h[0] / diameter,
        grid.h[1] / diameter,
        grid.h[2] / diameter
    );
    let viscosity = case.fluid.viscosity;
    println!(
        "response time    = {:.3e} s = rho_s D^2 / (18 mu) (Stokes)",
        spec.density * diameter * diameter / (18.0 * viscosity)
    );
}

fn bench(
    name: Option<&str>,
    largest: usize,
    ranks: &RankBench,
    world: &dyn Communicator,
) -> Result<(), String> {
    let print = |result: &sheetflow::bench::BenchResult| println!("{}", result.line());
    if world.size() > 1 {
        return match name {
            Some("dem") => {
                sheetflow::bench::ranks::dem(&mut { print }, world, largest);
                Ok(())
            }
            Some("ranks") => {
                sheetflow::bench::ranks::ranks(&mut { print }, world, ranks);
                Ok(())
            }
            Some("messages") => {
                sheetflow::bench::ranks::messages(world);
                Ok(())
            }
            Some("coupled") => {
                sheetflow::bench::coupled_on(&mut { print }, world);
                Ok(())
            }
            Some("fluid") => {
                let rank = world.rank();
                sheetflow::bench::fluid_on(
                    &mut |result| {
                        if rank == 0 {
                            print(result);
                        }
                    },
                    world,
                );
                Ok(())
            }
            _ => Err(format!(
                "on {} ranks `bench` runs `fluid`, `dem`, `coupled`, `ranks` and `messages` only",
                world.size()
            )),
        };
    }
    match name {
        Some("ranks") => {
            sheetflow::bench::ranks::ranks(&mut { print }, world, ranks);
            Ok(())
        }
        None => {
            sheetflow::bench::fluid(&mut |result| println!("{}", result.line()));
            sheetflow::bench::dem(&mut |result| println!("{}", result.line()), largest);
            sheetflow::bench::coupled(&mut |result| println!("{}", result.line()));
            sheetflow::bench::sheetflow(&mut |result| println!("{}", result.line()));
            Ok(())
        }
        Some("sheetflow") => {
            sheetflow::bench::sheetflow(&mut |result| println!("{}", result.line()));
            Ok(())
        }
        Some("fluid") => {
            sheetflow::bench::fluid(&mut |result| println!("{}", result.line()));
            Ok(())
        }
        Some("dem") => {
            sheetflow::bench::dem(&mut |result| println!("{}", result.line()), largest);
            Ok(())
        }
        Some("coupled") => {
            sheetflow::bench::coupled(&mut |result| println!("{}", result.line()));
            Ok(())
        }
        Some(other) => Err(format!(
            "unknown benchmark `{other}`: available: fluid, dem, coupled, sheetflow, ranks \
             (and, on several MPI ranks, messages)"
        )),
    }
}
