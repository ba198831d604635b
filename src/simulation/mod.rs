//! The simulation: owns a model, the time-step policy, the stop time and the output writers,
//! and runs the time loop (docs/design.md §1; Oceananigans' `Simulation` is the pattern). The model
//! does no I/O; everything written to disk is written here, through `output`.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::AtomicUsize;
use std::time::{Duration, Instant};

use crate::case::schema::{SettleSpec, Writer};
use crate::diagnostics::phase::{PeriodIntegrals, PeriodSummary};
use crate::fluid::FluidModel;
use crate::fluid::pressure::SolveFailure;
use crate::forcing::BodyForce;
use crate::parallel::Slabs;
use crate::particles::DemTimes;

mod assembly;
mod guards;
mod model;
mod outputs;
mod run;
pub mod schedule;
mod state;
mod writers;

pub use assembly::PreparedRun;
pub use guards::MAX_OVERLAP;
pub use model::{CoupledModel, StepReport, fluid_cut_with_grains};
pub use run::Start;
use run::agreed_flag;
pub use state::SimulationState;
use writers::Writers;

/// How the fluid time step is chosen.
#[derive(Clone, Copy, Debug)]
pub enum StepPolicy {
    /// A fixed step (s).
    Fixed(f64),
    /// The largest step under the advective CFL number, 0.9 times the viscous limit, `max_dt`,
    /// and 1.2 times the previous step.
    Auto { cfl: f64, max_dt: f64 },
}

/// What set the length of a fluid step: one of the automatic step's bounds, the case's fixed
/// step, or the landing on an output time or the end (a step cut short to meet it).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StepBound {
    /// `time.dt` fixed.
    Fixed,
    /// The advective Courant number `time.cfl`.
    Advective,
    /// 0.9 of the explicit viscous limit.
    Viscous,
    /// `time.max_dt`.
    MaxDt,
    /// At most 1.2 times the previous step.
    Growth,
    /// The porosity rate's bound on a packed bed's pore water
    /// ([`crate::coupling::PorosityRate::stable_relaxation_times`]).
    PoreWater,
    /// Cut short to land on an output time or the end.
    Landing,
}

impl StepBound {
    /// Every bound, in the order the run's summary lists them.
    pub const ALL: [StepBound; 7] = [
        StepBound::Fixed,
        StepBound::Advective,
        StepBound::Viscous,
        StepBound::MaxDt,
        StepBound::Growth,
        StepBound::PoreWater,
        StepBound::Landing,
    ];

    /// The bound's name in `summary.md` and `summary.json`.
    pub fn name(self) -> &'static str {
        match self {
            StepBound::Fixed => "fixed",
            StepBound::Advective => "advective",
            StepBound::Viscous => "viscous",
            StepBound::MaxDt => "max_dt",
            StepBound::Growth => "growth",
            StepBound::PoreWater => "pore_water",
            StepBound::Landing => "landing",
        }
    }
}

/// How many fluid steps each [`StepBound`] has set so far in this process (a continued run
/// counts from its restart, as its wall time does).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct StepBoundCounts {
    counts: [u64; StepBound::ALL.len()],
}

impl StepBoundCounts {
    /// Count one step set by `bound`.
    pub fn add(&mut self, bound: StepBound) {
        self.counts[bound as usize] += 1;
    }

    /// The steps each bound set since `start`, by name, the bounds that set none left out.
    pub fn since(&self, start: &StepBoundCounts) -> Vec<(&'static str, u64)> {
        StepBound::ALL
            .iter()
            .map(|&bound| {
                let index = bound as usize;
                (bound.name(), self.counts[index] - start.counts[index])
            })
            .filter(|&(_, steps)| steps > 0)
            .collect()
    }
}

/// Why a run stopped early.
#[derive(Debug)]
pub enum RunError {
    /// The pressure solve failed.
    Pressure(SolveFailure),
    /// The state became unusable (NaN, CFL breach, overlap, a grain out of the domain).
    Unstable(String),
    /// An output file could not be written.
    Output(String),
    /// SIGINT or SIGTERM arrived; the state at `time` (s) was checkpointed.
    Interrupted {
        signal: i32,
        time: f64,
        checkpoint: PathBuf,
    },
}

impl std::fmt::Display for RunError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            RunError::Pressure(failure) => write!(
                f,
                "{failure} (reduce time.cfl or time.dt), or fluid.pressure_tolerance is below \
                 round-off (raise it)"
            ),
            RunError::Unstable(message) | RunError::Output(message) => write!(f, "{message}"),
            RunError::Interrupted {
                signal,
                time,
                checkpoint,
            } => write!(
                f,
                "interrupted by {} at t = {time:.6} s; the state is checkpointed in {}: continue \
                 with `sheetflow run CASE --restart {}`",
                signal_name(*signal),
                checkpoint.display(),
                checkpoint
                    .parent()
                    .and_then(Path::parent)
                    .unwrap_or(Path::new("."))
                    .display()
            ),
        }
    }
}

/// "SIGINT", "SIGTERM" or the number.
fn signal_name(signal: i32) -> String {
    match signal {
        2 => "SIGINT".into(),
        15 => "SIGTERM".into(),
        other => format!("signal {other}"),
    }
}

impl std::error::Error for RunError {}

/// Progress of a run, for a progress bar or log lines.
#[derive(Clone, Copy, Debug)]
pub struct Progress {
    pub time: f64,
    pub end_time: f64,
    pub steps: u64,
    pub wall_seconds: f64,
    pub cell_steps_per_second: f64,
}

/// What a finished run reports.
#[derive(Clone, Copy, Debug)]
pub struct RunSummary {
    pub steps: u64,
    pub wall_seconds: f64,
    pub cell_steps_per_second: f64,
}

/// Output settings of a simulation.
#[derive(Clone, Debug, Default)]
pub struct OutputPlan {
    pub directory: PathBuf,
    /// Interval of the series rows and profiles (s), or every `every_steps` fluid steps.
    pub every: f64,
    pub every_steps: Option<u64>,
    pub writers: Vec<Writer>,
    pub vtk_every: f64,
    /// Phase bins and spin-up periods of the phase averages (periodic forcing with particles).
    pub phase_bins: usize,
    pub spin_up_periods: f64,
    /// The resolved case text, written as `case.toml`.
    pub resolved_case: String,
    /// Checkpoint intervals: simulated time (s; None: none) and wall-clock time (s).
    pub checkpoint_every: Option<f64>,
    pub checkpoint_wall_seconds: f64,
}

/// Share of wall time the in-memory copy of the last good state may cost.
const SNAPSHOT_OVERHEAD: f64 = 0.02;

/// A model, its forcing, its clock policy and its outputs.
pub struct Simulation {
    /// Fluid, grains, coupling and forcing.
    pub model: CoupledModel,
    /// Per-period integrals of a periodic forcing with particles.
    pub period_integrals: Option<PeriodIntegrals>,
    /// The completed periods.
    pub period_summaries: Vec<PeriodSummary>,
    /// Settling stage to run before the time loop.
    pub settle_spec: Option<SettleSpec>,
    pub end_time: f64,
    pub policy: StepPolicy,
    writers: Option<Writers>,
    advective_rate: Option<f64>,
    /// How many fluid steps each bound has set (for the summary's account of the cost).
    pub step_bounds: StepBoundCounts,
    /// Set to a signal number by a SIGINT/SIGTERM handler: the run checkpoints and stops.
    pub interrupt: Option<Arc<AtomicUsize>>,
    /// Contact time of two median grains (s), for the diagnosis of a failed run.
    pub contact_time: f64,
    /// Largest overlap of two grains before the run stops (fraction of D,
    /// [`crate::case::dem::overlap_limit`]).
    pub overlap_limit: f64,
    /// True when the state came from a checkpoint (the initial outputs exist already).
    restored: bool,
    /// The last state known to be good, for the checkpoint of a run that a guard stops (on
    /// ranks: this rank's part of it, with the slabs of its grains then).
    last_good: Option<Box<SimulationState>>,
    last_good_slabs: Option<Slabs>,
    /// When the last good state was taken, and how long to wait for the next one.
    last_snapshot: Option<Instant>,
    snapshot_interval: Duration,
}

/// Wall time of the fluid and the coupling phases of the time loop (s).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StepTimes {
    pub fluid: f64,
    pub coupling: f64,
}

/// The wall time spent so far in each phase of a run (s): the DEM's and the time loop's.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PhaseTimes {
    pub dem: DemTimes,
    pub step: StepTimes,
}

impl PhaseTimes {
    /// The seconds spent in each phase since `start`, by name, the outputs and everything else
    /// last (what is left of `wall_seconds`).
    pub fn since(&self, start: &PhaseTimes, wall_seconds: f64) -> Vec<(&'static str, f64)> {
        let phases = [
            ("list_build", self.dem.list_build - start.dem.list_build),
            ("pair_forces", self.dem.pair_forces - start.dem.pair_forces),
            ("integration", self.dem.integration - start.dem.integration),
            ("coupling", self.step.coupling - start.step.coupling),
            ("fluid", self.step.fluid - start.step.fluid),
        ];
        let counted: f64 = phases.iter().map(|(_, seconds)| seconds).sum();
        let mut all = phases.to_vec();
        all.push(("outputs_and_rest", (wall_seconds - counted).max(0.0)));
        all
    }
}

impl Simulation {
    /// A simulation without outputs.
    pub fn new(
        model: FluidModel,
        body_force: BodyForce,
        end_time: f64,
        policy: StepPolicy,
    ) -> Simulation {
        Simulation {
            model: CoupledModel::new(model, body_force),
            period_integrals: None,
            period_summaries: Vec::new(),
            settle_spec: None,
            end_time,
            policy,
            writers: None,
            advective_rate: None,
            step_bounds: StepBoundCounts::default(),
            interrupt: None,
            contact_time: f64::NAN,
            overlap_limit: MAX_OVERLAP,
            restored: false,
            last_good: None,
            last_good_slabs: None,
            last_snapshot: None,
            snapshot_interval: Duration::ZERO,
        }
    }

    /// The wall time spent so far in each phase.
    pub fn phase_times(&self) -> PhaseTimes {
        PhaseTimes {
            dem: self
                .model
                .dem
                .as_ref()
                .map_or_else(DemTimes::default, |dem| dem.times),
            step: self.model.times,
        }
    }
}
