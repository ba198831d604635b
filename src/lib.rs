//! sheetflow: a CFD–DEM solver for sand transport in sheet flow.
//!
//! Layout (docs/design.md §2): `case` reads and validates case files; `grid` is the staggered grid
//! and its flag matrix; `fluid` the volume-averaged incompressible flow solver; `forcing` the
//! driving body force a(t); `diagnostics` the derived flow quantities; `output` the file
//! writers; `simulation` the time loop that joins them; `parallel` the decomposition over
//! processes (MPI ranks). The program on top of it, `src/bin/sheetflow/` (the command line, the
//! validation harness and the benchmarks), uses nothing that a script cannot reach through this
//! library: `case::load`, then `simulation::Simulation::prepare`, `start` and `run`.
//! Physics modules do no I/O and know no clock.

pub mod case;
pub mod communicator;
pub mod coupling;
pub mod diagnostics;
pub mod fluid;
pub mod forcing;
pub mod formulae;
pub mod grid;
pub mod output;
pub mod parallel;
pub mod particles;
pub mod simulation;

/// Program name, version and the git commit it was built from (`build.rs`), as written into
/// checkpoints and `provenance.toml`.
pub const PROGRAM: &str = concat!(
    "sheetflow ",
    env!("CARGO_PKG_VERSION"),
    " (",
    env!("SHEETFLOW_GIT_COMMIT"),
    ")"
);
