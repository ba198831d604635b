//! The `sheetflow` command line (docs/design.md §3): run, check, bench, formula, validate.

mod allocator;
mod bench;
mod bench_command;
mod check_command;
mod formula_command;
mod run_command;
mod validate_command;
mod validation;

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{Parser, Subcommand};

use bench_command::bench;
use check_command::check;
use run_command::{RunRequest, run};

use crate::bench::ranks::RankBench;
use sheetflow::case::{self, LoadedCase};
use sheetflow::communicator::{Communicator, SingleProcess};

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
    let result = dispatch(cli.command, &*world, several_ranks);
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(failure) => {
            eprintln!("error: {}", failure.message);
            ExitCode::from(failure.code)
        }
    }
}

/// Carry out one command of the command line on the ranks of `world` (`several_ranks`: their
/// number where there are more than one).
fn dispatch(
    command: Command,
    world: &dyn Communicator,
    several_ranks: Option<usize>,
) -> Result<(), Failure> {
    match command {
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
            run(&request, axis, world, "")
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
        Command::Validate(request) => validate(&request),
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
                world,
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
    }
}

/// `sheetflow validate`: its cases run as `sheetflow run` runs a case, on one process.
fn validate(request: &validate_command::Request) -> Result<(), Failure> {
    let overwrite = request.overwrite;
    let runner = |case: &Path, directory: &Path, restart: bool, label: &str| {
        let request = RunRequest {
            path: case,
            out: Some(directory.to_path_buf()),
            overrides: &[],
            restart: restart.then(|| directory.to_path_buf()),
            overwrite,
        };
        run(&request, 0, &SingleProcess, label).map_err(|failure| validate_command::RunFailure {
            interrupted: failure.code > 128,
            message: failure.message,
        })
    };
    let validate = || validate_command::validate(request, &runner).map_err(Failure::from);
    if request.jobs > 1 {
        // Each job starts its own pool of workers (validate_command::run_concurrently).
        validate()
    } else {
        on_threads(request.threads, validate)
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
