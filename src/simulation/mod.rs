//! The simulation: owns a model, the time-step policy, the stop time and the output writers,
//! and runs the time loop (docs/design.md §1; Oceananigans' `Simulation` is the pattern). The model
//! does no I/O; everything written to disk is written here, through `output`.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

use serde::{Deserialize, Serialize};

use crate::case::schema::{InitialVelocity, SettleSpec, TimeStep, Writer};
use crate::case::{self, CaseError, LoadedCase};
use crate::communicator::{Communicator, SingleProcess};
use crate::coupling::{Coupling, CouplingState};
use crate::diagnostics::phase::{ConcentrationLag, PeriodIntegrals, PeriodSummary, PhaseAverager};
use crate::diagnostics::summary::SedimentSample;
use crate::diagnostics::{self};
use crate::fluid::pressure::SolveFailure;
use crate::fluid::{FluidModel, FluidState};
use crate::forcing::{BodyForce, CurrentControl};
use crate::output::{CsvSeries, checkpoint, write_atomic};
use crate::parallel::Slabs;
use crate::particles::bed::{self, SettleReport};
use crate::particles::{DemModel, DemTimes};
use schedule::{Clock, Schedule, next_multiple};

mod guards;
mod model;
mod outputs;
pub mod schedule;

pub use guards::MAX_OVERLAP;
pub use model::{CoupledModel, StepReport, fluid_cut_with_grains};
use outputs::{ColumnState, RunCost};

/// How the fluid time step is chosen.
#[derive(Clone, Copy, Debug)]
pub enum StepPolicy {
    /// A fixed step (s).
    Fixed(f64),
    /// The largest step under the advective CFL number, 0.9 times the viscous limit, `max_dt`,
    /// and 1.2 times the previous step.
    Auto { cfl: f64, max_dt: f64 },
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

/// Output state between writes (all of it but the plan goes into checkpoints).
#[derive(Clone, Serialize, Deserialize)]
struct Writers {
    #[serde(skip)]
    plan: OutputPlan,
    series: CsvSeries,
    has_free_stream: bool,
    /// Column state of the last output, for the momentum-balance bed shear stress.
    column: ColumnState,
    /// Phase-binned profiles and the lag of c(z) (periodic forcing with particles).
    phase_average: Option<PhaseAverager>,
    concentration_lag: Option<ConcentrationLag>,
    /// Rows of `periods.csv`.
    periods: CsvSeries,
    /// The sediment diagnostics of every output, for the run summary.
    sediment_samples: Vec<SedimentSample>,
    profile_times: Vec<f64>,
    /// Rows (one per output time) of each profile variable, in the order of `profile_variables`.
    profile_rows: Vec<Vec<Vec<f64>>>,
    vtk_entries: Vec<(f64, String)>,
    particle_vtk_entries: Vec<(f64, String)>,
    /// When each writer acts next: series rows, profiles, VTK frames and checkpoints by
    /// simulated time, and checkpoints by wall time (on this process's clock: not saved).
    series_schedule: Schedule,
    profiles_schedule: Schedule,
    vtk_schedule: Schedule,
    checkpoint_schedule: Schedule,
    /// Not saved: a restored state takes it from the case's plan.
    #[serde(skip)]
    wall_checkpoint_schedule: Schedule,
}

impl Writers {
    /// The schedules of the writers that run after a step.
    fn output_schedules(&self) -> [Schedule; 3] {
        [
            self.series_schedule,
            self.profiles_schedule,
            self.vtk_schedule,
        ]
    }

    /// The next simulated time (s) a writer is due at: the run lands a step on it.
    fn next_time(&self) -> f64 {
        self.output_schedules()
            .iter()
            .map(Schedule::next_time)
            .fold(f64::INFINITY, f64::min)
    }

    /// Whether a writer is due after the step to `step` (landing on `next_time` if `lands`).
    fn due_after_step(&self, step: u64, lands: bool) -> bool {
        self.output_schedules()
            .iter()
            .any(|schedule| schedule.due_after_step(step, lands))
    }
}

/// Everything that evolves in a simulation: with the case it was built from, it continues the
/// run on the same trajectory (`sheetflow run CASE --restart DIR`; see `output::checkpoint`).
#[derive(Clone, Serialize, Deserialize)]
pub struct SimulationState {
    /// The resolved case text the run was built from.
    pub case: String,
    /// Program version and git commit that wrote the state.
    pub program: String,
    fluid: FluidState,
    dem: Option<DemModel>,
    coupling: Option<CouplingState>,
    period_integrals: Option<PeriodIntegrals>,
    period_summaries: Vec<PeriodSummary>,
    previous_dt: Option<f64>,
    advective_rate: Option<f64>,
    current: Option<CurrentControl>,
    writers: Option<Writers>,
}

impl SimulationState {
    /// Simulated time of the state (s).
    pub fn time(&self) -> f64 {
        self.fluid.time()
    }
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
    /// Set to a signal number by a SIGINT/SIGTERM handler: the run checkpoints and stops.
    pub interrupt: Option<Arc<AtomicUsize>>,
    /// Contact time of two median grains (s), for the diagnosis of a failed run.
    pub contact_time: f64,
    /// Largest overlap of two grains before the run stops (fraction of D,
    /// [`case::dem::overlap_limit`]).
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

    /// Build the simulation of a loaded case, writing into `directory` (None: no output).
    pub fn from_case(
        loaded: &LoadedCase,
        directory: Option<&Path>,
    ) -> Result<Simulation, CaseError> {
        let spec = &loaded.case;
        let grid = case::grid(spec);
        let body_force = case::body_force(spec, &loaded.directory)?;
        let mut model = FluidModel::new(grid, case::fluid_parameters(spec));
        let porosity = spec.fluid.porosity.clone();
        model.set_porosity(|_, _, z| case::porosity_at(&porosity, z));
        let size = spec.domain.size;
        let initial = spec.fluid.initial_velocity;
        let top_velocity = match spec.boundaries.top {
            case::schema::FaceCondition::MovingWall(v) => v,
            _ => [0.0; 3],
        };
        let free_stream = body_force.free_stream(0.0).unwrap_or(0.0);
        let kappa = spec.fluid.von_karman_constant;
        model
            .set_velocity(|component, [x, y, z]| match initial {
                InitialVelocity::Rest => 0.0,
                InitialVelocity::Linear => top_velocity[component] * z / size[2],
                InitialVelocity::FreeStream => {
                    if component == 0 {
                        free_stream
                    } else {
                        0.0
                    }
                }
                InitialVelocity::Uniform(u) => {
                    if component == 0 {
                        u
                    } else {
                        0.0
                    }
                }
                InitialVelocity::LogLaw {
                    friction_velocity,
                    bed,
                    roughness,
                } => {
                    if component == 0 && z - bed > roughness {
                        friction_velocity / kappa * ((z - bed) / roughness).ln()
                    } else {
                        0.0
                    }
                }
                InitialVelocity::TaylorGreen(amplitude) => {
                    let kx = std::f64::consts::TAU / size[0];
                    let ky = std::f64::consts::TAU / size[1];
                    match component {
                        0 => amplitude * (kx * x).sin() * (ky * y).cos(),
                        1 => -amplitude * kx / ky * (kx * x).cos() * (ky * y).sin(),
                        _ => 0.0,
                    }
                }
            })
            .map_err(|failure| CaseError {
                messages: vec![format!("initial velocity: {failure}")],
            })?;
        let policy = match spec.time.dt {
            TimeStep::Fixed(dt) => StepPolicy::Fixed(dt),
            TimeStep::Auto(_) => StepPolicy::Auto {
                cfl: spec.time.cfl,
                max_dt: spec
                    .time
                    .max_dt
                    .unwrap_or_else(|| case::keys::default_for_end("time.max_dt", spec.time.end)),
            },
        };
        let mut simulation = Simulation::new(model, body_force, spec.time.end, policy);
        simulation.model.current = case::current_control(spec);
        simulation.model.dem = case::dem::dem_model(spec, &loaded.directory)?;
        if simulation.model.dem.is_some() {
            simulation.model.dem_dt = case::dem::dem_dt(spec);
            simulation.contact_time = case::dem::contact_time(spec);
            simulation.overlap_limit = case::dem::overlap_limit(spec);
            simulation.settle_spec = spec.settle.clone();
            simulation.model.coupling = case::coupling::coupling_parameters(spec)
                .map(|parameters| Coupling::new(&simulation.model.fluid.grid, parameters));
            if let Some(dem) = &mut simulation.model.dem {
                dem.lubrication = case::coupling::lubrication(spec);
            }
            simulation.period_integrals = simulation
                .model
                .body_force
                .period()
                .map(PeriodIntegrals::new);
        }
        if let Some(directory) = directory {
            let every = spec
                .output
                .every
                .unwrap_or_else(|| case::keys::default_for_end("output.every", spec.time.end));
            simulation.set_output(OutputPlan {
                directory: directory.to_path_buf(),
                every,
                every_steps: spec.output.every_steps,
                writers: spec.output.writers.clone(),
                vtk_every: spec.output.vtk_every.unwrap_or(every),
                phase_bins: spec.output.phase_bins,
                spin_up_periods: spec.output.spin_up_periods,
                resolved_case: case::to_toml(spec),
                checkpoint_every: spec.output.checkpoint_every,
                checkpoint_wall_seconds: 60.0 * spec.output.checkpoint_wall_minutes,
            });
        }
        Ok(simulation)
    }

    /// Attach output writers.
    pub fn set_output(&mut self, plan: OutputPlan) {
        let has_free_stream = self.model.body_force.free_stream(0.0).is_some();
        let schedule = |writer: Writer, interval: f64| match (
            plan.writers.contains(&writer),
            plan.every_steps,
        ) {
            (false, _) => Schedule::Never,
            (true, Some(steps)) if writer != Writer::Vtk => Schedule::steps(steps),
            (true, _) => Schedule::simulated_time(interval),
        };
        let (series_schedule, profiles_schedule, vtk_schedule) = (
            schedule(Writer::Series, plan.every),
            schedule(Writer::Profiles, plan.every),
            schedule(Writer::Vtk, plan.vtk_every),
        );
        let checkpoints = plan.writers.contains(&Writer::Checkpoint);
        let checkpoint_schedule = match plan.checkpoint_every {
            Some(every) if checkpoints => Schedule::SimulatedTime {
                interval: every,
                next: every,
            },
            _ => Schedule::Never,
        };
        let wall_checkpoint_schedule = if checkpoints {
            Schedule::wall_time(plan.checkpoint_wall_seconds)
        } else {
            Schedule::Never
        };
        let phase_average = match (self.model.body_force.period(), &self.model.dem) {
            (Some(period), Some(_)) => Some(PhaseAverager::new(
                period,
                plan.phase_bins,
                plan.spin_up_periods * period,
            )),
            _ => None,
        };
        let concentration_lag = phase_average
            .as_ref()
            .map(|averager| ConcentrationLag::new(averager.period, averager.start));
        self.writers = Some(Writers {
            concentration_lag,
            plan,
            series: CsvSeries::default(),
            has_free_stream,
            column: ColumnState::default(),
            phase_average,
            sediment_samples: Vec::new(),
            periods: CsvSeries::default(),
            profile_times: Vec::new(),
            profile_rows: Vec::new(),
            vtk_entries: Vec::new(),
            particle_vtk_entries: Vec::new(),
            series_schedule,
            profiles_schedule,
            vtk_schedule,
            checkpoint_schedule,
            wall_checkpoint_schedule,
        });
    }

    /// A copy of everything that evolves.
    pub fn state(&self) -> SimulationState {
        SimulationState {
            case: self
                .writers
                .as_ref()
                .map_or_else(String::new, |writers| writers.plan.resolved_case.clone()),
            program: crate::PROGRAM.to_string(),
            fluid: self.model.fluid.state(),
            dem: self.model.dem.clone(),
            coupling: self.model.coupling.as_ref().map(Coupling::state),
            period_integrals: self.period_integrals.clone(),
            period_summaries: self.period_summaries.clone(),
            previous_dt: self.model.previous_dt,
            advective_rate: self.advective_rate,
            current: self.model.current.clone(),
            writers: self.writers.clone(),
        }
    }

    /// Go back to this rank's part of a state this decomposed simulation took itself
    /// ([`Simulation::state`] on every rank together, with the grains' `slabs` then); every
    /// rank calls it together.
    fn restore_part(
        &mut self,
        state: SimulationState,
        slabs: Option<Slabs>,
        comm: &dyn Communicator,
    ) -> Result<(), String> {
        self.model.fluid.restore_on(state.fluid, comm)?;
        self.model.dem = state.dem;
        self.model.slabs = slabs;
        if let (Some(coupling), Some(saved)) = (&mut self.model.coupling, state.coupling) {
            let grains = self.model.dem.as_ref().map_or(0, |dem| dem.particles.len());
            coupling.restore(saved, &self.model.fluid.grid, grains)?;
        }
        self.period_integrals = state.period_integrals;
        self.period_summaries = state.period_summaries;
        self.model.previous_dt = state.previous_dt;
        self.advective_rate = state.advective_rate;
        self.model.current = state.current;
        if let (Some(writers), Some(mut saved)) = (&mut self.writers, state.writers) {
            saved.plan = std::mem::take(&mut writers.plan);
            *writers = saved;
        }
        Ok(())
    }

    /// Continue from `state`, taken from a simulation built from the same case; the output plan
    /// stays this simulation's. An error says what does not fit.
    pub fn restore(&mut self, state: SimulationState) -> Result<(), String> {
        self.model.fluid.restore(state.fluid)?;
        match (&mut self.model.dem, state.dem) {
            (Some(dem), Some(saved)) if dem.particles.len() == saved.particles.len() => {
                saved
                    .check_consistency()
                    .map_err(|error| format!("the particle state is damaged: {error}"))?;
                *dem = saved;
            }
            (None, None) => {}
            (Some(dem), Some(saved)) => {
                return Err(format!(
                    "the checkpoint holds {} grains, the case {}",
                    saved.particles.len(),
                    dem.particles.len()
                ));
            }
            _ => return Err("the checkpoint and the case disagree on having particles".into()),
        }
        match (&mut self.model.coupling, state.coupling) {
            (Some(coupling), Some(saved)) => {
                let grains = self.model.dem.as_ref().map_or(0, |dem| dem.particles.len());
                coupling.restore(saved, &self.model.fluid.grid, grains)?;
            }
            (None, None) => {}
            _ => return Err("the checkpoint and the case disagree on the coupling".into()),
        }
        self.period_integrals = state.period_integrals;
        self.period_summaries = state.period_summaries;
        self.model.previous_dt = state.previous_dt;
        self.advective_rate = state.advective_rate;
        if self.model.current.is_some() != state.current.is_some() {
            return Err("the checkpoint and the case disagree on a held current".into());
        }
        self.model.current = state.current;
        if let (Some(writers), Some(mut saved)) = (&mut self.writers, state.writers) {
            saved.plan = std::mem::take(&mut writers.plan);
            // The checkpoint being restored was written at this time: the next one is due
            // an interval on. The wall clock starts again with this process.
            saved.checkpoint_schedule = writers.checkpoint_schedule;
            if let Schedule::SimulatedTime { interval, next } = &mut saved.checkpoint_schedule {
                *next = next_multiple(*interval, self.model.fluid.time * (1.0 + 1e-12));
            }
            saved.wall_checkpoint_schedule = writers.wall_checkpoint_schedule;
            // Output intervals the restart changed (or writers it switched on or off) take
            // effect from here; unchanged ones go on as saved.
            let clock = Clock {
                time: self.model.time(),
                step: self.model.fluid.steps,
                wall: 0.0,
            };
            saved.series_schedule = writers
                .series_schedule
                .continued_from(saved.series_schedule, &clock);
            saved.profiles_schedule = writers
                .profiles_schedule
                .continued_from(saved.profiles_schedule, &clock);
            saved.vtk_schedule = writers
                .vtk_schedule
                .continued_from(saved.vtk_schedule, &clock);
            *writers = saved;
        }
        self.restored = true;
        Ok(())
    }

    /// About how many bytes the run's outputs take on disk when it ends: two checkpoints, the
    /// VTK frames, the series and the profiles (0 without outputs).
    pub fn output_estimate(&self) -> u64 {
        let Some(writers) = &self.writers else {
            return 0;
        };
        let plan = &writers.plan;
        let remaining = (self.end_time - self.model.fluid.time).max(0.0);
        let outputs = (remaining / plan.every).ceil() + 1.0;
        let cells = self.model.fluid.grid.cell_count() as f64;
        let particles = self.model.dem.as_ref().map_or(0, |dem| dem.particles.len()) as f64;
        let mut bytes = outputs * (40.0 * 20.0 + 6.0 * 8.0 * self.model.fluid.grid.n[2] as f64);
        if plan.writers.contains(&Writer::Vtk) {
            let frames = (remaining / plan.vtk_every).ceil() + 1.0;
            bytes += frames * 2.0 * (6.0 * 8.0 * cells + 17.0 * 8.0 * particles);
        }
        if plan.writers.contains(&Writer::Checkpoint) {
            bytes += 2.0 * checkpoint::encoded_len(&self.state()) as f64;
        }
        bytes as u64
    }

    /// Write the current state as the checkpoint of the output directory; its path.
    pub fn write_checkpoint(&self) -> Result<PathBuf, RunError> {
        self.write_state(&self.state())
    }

    fn write_state(&self, state: &SimulationState) -> Result<PathBuf, RunError> {
        let Some(writers) = &self.writers else {
            return Err(RunError::Output(
                "no output directory to write a checkpoint to".into(),
            ));
        };
        let directory = &writers.plan.directory;
        checkpoint::write(directory, &checkpoint::encode(state)).map_err(|error| {
            RunError::Output(format!(
                "cannot write the checkpoint in {}: {error}",
                checkpoint::folder(directory).display()
            ))
        })?;
        Ok(checkpoint::latest(directory))
    }

    fn checkpoints_enabled(&self) -> bool {
        self.writers
            .as_ref()
            .is_some_and(|writers| writers.plan.writers.contains(&Writer::Checkpoint))
    }

    /// The signal that asked the run to stop, if any.
    fn interrupted(&self) -> Option<i32> {
        self.interrupt
            .as_ref()
            .map(|signal| signal.load(Ordering::SeqCst))
            .filter(|&signal| signal != 0)
            .map(|signal| signal as i32)
    }

    /// Write a checkpoint when one is due by simulated or wall-clock time (both schedules
    /// move on when either writes).
    fn checkpoint_if_due(
        &mut self,
        clock: &Clock,
        comm: &dyn Communicator,
    ) -> Result<(), RunError> {
        let due = self.writers.as_mut().is_some_and(|writers| {
            let due = writers.checkpoint_schedule.is_due(clock)
                || writers.wall_checkpoint_schedule.is_due(clock);
            if due {
                writers.checkpoint_schedule.advance(clock);
                writers.wall_checkpoint_schedule.advance(clock);
            }
            due
        });
        if !agreed_flag(comm, due) {
            return Ok(());
        }
        self.on_whole(comm, |simulation| simulation.write_checkpoint().map(|_| ()))
    }

    /// Run `write` with the whole model in hand: on several ranks every rank sends its grains
    /// to all (`Slabs::gather_model`), rank 0 writes with them in place of its own, and every
    /// rank learns whether that failed. The coupling's per-grain arrays are recomputed at every
    /// fluid step, so a checkpoint written this way holds none.
    fn on_whole(
        &mut self,
        comm: &dyn Communicator,
        write: impl FnOnce(&mut Simulation) -> Result<(), RunError>,
    ) -> Result<(), RunError> {
        let grains = match (&self.model.slabs, &self.model.dem) {
            (Some(slabs), Some(dem)) if comm.size() > 1 => Some(slabs.gather_model(dem, comm)),
            _ => None,
        };
        let fluid = match &self.model.fluid.slabs {
            Some(_) => Some(self.model.fluid.gather_on(comm)),
            None => None,
        };
        let coupling = match (&self.model.fluid.slabs, &self.model.coupling) {
            (Some(slabs), Some(coupling)) => coupling.gather_on(slabs, comm),
            _ => None,
        };
        if grains.is_none() && fluid.is_none() {
            return write(self);
        }
        let result = if comm.rank() == 0 {
            let own_grains = grains.map(|whole| self.model.dem.replace(whole));
            let own_coupling = coupling.map(|whole| self.model.coupling.replace(whole));
            let arrays = (own_grains.is_some() && own_coupling.is_none())
                .then(|| {
                    self.model
                        .coupling
                        .as_mut()
                        .map(Coupling::take_grain_arrays)
                })
                .flatten();
            let own_fluid = fluid
                .flatten()
                .map(|whole| std::mem::replace(&mut self.model.fluid, whole));
            let result = write(self);
            if let Some(own) = own_grains {
                self.model.dem = own;
            }
            if let Some(own) = own_fluid {
                self.model.fluid = own;
            }
            if let Some(own) = own_coupling {
                self.model.coupling = own;
            }
            if let (Some(coupling), Some(arrays)) = (self.model.coupling.as_mut(), arrays) {
                coupling.put_grain_arrays(arrays);
            }
            result
        } else {
            Ok(())
        };
        if comm.any(result.is_err()) {
            return result.and(Err(RunError::Output(String::from(
                "rank 0 could not write the outputs (its message is above)",
            ))));
        }
        result
    }

    /// The stop of a run: on one process [`Simulation::fail`]; on several ranks, which all
    /// stop together, every rank goes back to its part of the last good state and rank 0
    /// writes it whole as the checkpoint (the current one for an output failure).
    fn fail_on(&mut self, comm: &dyn Communicator, error: RunError) -> RunError {
        if comm.size() == 1 {
            return self.fail(error);
        }
        if !agreed_flag(comm, self.checkpoints_enabled()) {
            return error;
        }
        let last_good = self.last_good.take();
        let slabs = self.last_good_slabs.take();
        let went_back = match (&error, last_good) {
            (RunError::Output(_), _) | (_, None) => Ok(false),
            (_, Some(state)) => self.restore_part(*state, slabs, comm).map(|()| true),
        };
        let mut written = None;
        let note = match went_back.and_then(|went_back| {
            self.on_whole(comm, |s| {
                written = Some(s.write_checkpoint()?);
                Ok(())
            })
            .map_err(|error| error.to_string())
            .map(|()| went_back)
        }) {
            Ok(went_back) => {
                let which = if went_back { "last good" } else { "current" };
                let place = written.map_or_else(
                    || String::from("rank 0's output directory"),
                    |path| path.display().to_string(),
                );
                format!(
                    "\nthe {which} state (t = {:.6} s) is checkpointed in {place}: fix the cause \
                     and continue with `sheetflow run CASE --restart DIR` (time-step settings may \
                     change)",
                    self.model.fluid.time,
                )
            }
            Err(write_error) => format!("\nno checkpoint could be written either: {write_error}"),
        };
        error.with_note(&note)
    }

    /// The largest advective rate sum_d |u_d|/h_d of the current state (1/s), cached per step.
    fn advective_rate(&mut self, comm: &dyn Communicator) -> f64 {
        match self.advective_rate {
            Some(rate) => rate,
            None => {
                let rate = self.fluid_max(comm, self.model.fluid.max_advective_rate());
                *self.advective_rate.insert(rate)
            }
        }
    }

    /// The largest of `value` over the ranks when the fluid is on slabs (each rank holds the
    /// value of its own cells), NaN if any is NaN; `value` itself for a whole fluid.
    fn fluid_max(&self, comm: &dyn Communicator, value: f64) -> f64 {
        if self.model.fluid.slabs.is_none() {
            return value;
        }
        comm.all_gather(&[value])
            .iter()
            .map(|values| values[0])
            .fold(0.0, |a, b| {
                if a.is_nan() || b.is_nan() {
                    f64::NAN
                } else {
                    a.max(b)
                }
            })
    }

    /// The mean over the whole fluid of a mean `value` over this rank's cells: the cells'
    /// average over the ranks when the fluid is on slabs, `value` itself for a whole fluid.
    fn fluid_mean(&self, comm: &dyn Communicator, value: f64) -> f64 {
        diagnostics::fluid_mean_on(&self.model.fluid, comm, value)
    }

    /// The next step size at the current state.
    fn choose_dt(&mut self, comm: &dyn Communicator) -> f64 {
        match self.policy {
            StepPolicy::Fixed(dt) => dt,
            StepPolicy::Auto { cfl, max_dt } => {
                let rate = self.advective_rate(comm);
                let viscosity = self.fluid_max(comm, self.model.fluid.max_total_viscosity());
                let h = self.model.fluid.grid.h;
                let (dt, _) = crate::fluid::automatic_step(cfl, rate, viscosity, h, max_dt);
                let growth = self.model.previous_dt.map_or(f64::INFINITY, |dt| 1.2 * dt);
                dt.min(growth)
            }
        }
    }

    /// The step that the next call of [`Simulation::step_towards`] takes towards `target`.
    fn next_dt(&mut self, target: f64, comm: &dyn Communicator) -> f64 {
        let dt = self.choose_dt(comm);
        let remaining = target - self.model.fluid.time;
        if remaining <= dt * (1.0 + 1e-9) {
            remaining
        } else {
            dt
        }
    }

    /// Advance one step, landing on `target` (s) when it is within reach; stop on a non-finite
    /// state or an advective Courant number above 1.
    pub fn step_towards(&mut self, target: f64) -> Result<f64, RunError> {
        self.step_towards_on(target, &SingleProcess)
    }

    /// [`Simulation::step_towards`] of a model decomposed over the ranks of `comm`
    /// ([`CoupledModel::decompose`]), every rank together. The guards see this rank's grains.
    pub fn step_towards_on(
        &mut self,
        target: f64,
        comm: &dyn Communicator,
    ) -> Result<f64, RunError> {
        let dt = self.next_dt(target, comm);
        let report = self.model.step_on(dt, comm).map_err(RunError::Pressure)?;
        let rate = self.fluid_max(comm, self.model.fluid.max_advective_rate());
        self.advective_rate = Some(rate);
        self.guard(rate, dt)?;
        if let Some(dem_step) = report.dem_step {
            // Each rank guards its own grains; all stop together.
            let verdict = self.guard_particles(dem_step);
            if comm.size() > 1 && comm.any(verdict.is_err()) {
                verdict?;
                return Err(RunError::Unstable(String::from(
                    "the grains of another rank failed a guard (its diagnosis is in that rank's \
                     error output)",
                )));
            }
            verdict?;
        }
        self.integrate_period(dt, comm)?;
        Ok(dt)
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

    /// Run the settling stage, if the case has one: the particles settle under gravity (DEM
    /// only) and the bed is written as a particle file into the output directory.
    pub fn settle(&mut self) -> Result<Option<SettleReport>, RunError> {
        let (Some(dem), Some(spec)) = (&mut self.model.dem, &self.settle_spec) else {
            return Ok(None);
        };
        // Coupled grains settle under their buoyant weight, so the bed is at rest in water.
        let body_acceleration = dem.body_acceleration;
        if self.model.coupling.is_some() {
            let p = &dem.particles;
            let volume: f64 =
                p.radius.iter().map(|r| r.powi(3)).sum::<f64>() * 4.0 / 3.0 * std::f64::consts::PI;
            let grain_density = p.mass.iter().sum::<f64>() / volume;
            let buoyancy = self.model.fluid.parameters.density / grain_density;
            dem.body_acceleration =
                [0, 1, 2].map(|d| body_acceleration[d] - buoyancy * dem.gravity[d]);
        }
        let report = bed::settle(
            dem,
            self.model.dem_dt,
            spec.damping,
            spec.tolerance,
            spec.min_time,
            spec.max_time,
        );
        dem.body_acceleration = body_acceleration;
        dem.time = 0.0;
        if let Some(writers) = &self.writers {
            std::fs::create_dir_all(&writers.plan.directory).map_err(|error| {
                RunError::Output(format!(
                    "cannot create {}: {error}",
                    writers.plan.directory.display()
                ))
            })?;
            let path = writers.plan.directory.join(&spec.output);
            write_atomic(&path, bed::write_particle_file(&dem.particles).as_bytes()).map_err(
                |error| RunError::Output(format!("cannot write {}: {error}", path.display())),
            )?;
        }
        Ok(Some(report))
    }

    /// Create the output directory and its `case.toml`, and write the outputs of the start
    /// (not on a restart: the run that wrote the checkpoint wrote them).
    fn open_outputs(&mut self) -> Result<(), RunError> {
        let Some(writers) = &self.writers else {
            return Ok(());
        };
        std::fs::create_dir_all(&writers.plan.directory).map_err(|error| {
            RunError::Output(format!(
                "cannot create output directory {}: {error}",
                writers.plan.directory.display()
            ))
        })?;
        write_atomic(
            &writers.plan.directory.join("case.toml"),
            writers.plan.resolved_case.as_bytes(),
        )
        .map_err(|error| RunError::Output(format!("cannot write case.toml: {error}")))?;
        if !self.restored
            && let Err(error) = self.write_outputs(0.0, f64::NAN, 0.0)
        {
            return Err(self.fail(error));
        }
        Ok(())
    }

    /// The time the next step heads for (the next writer's time, or the end) and whether a
    /// writer will be due after that step.
    fn next_target(&mut self, comm: &dyn Communicator) -> (f64, bool) {
        let target = self
            .writers
            .as_ref()
            .map_or(f64::INFINITY, Writers::next_time)
            .min(self.end_time);
        let lands = self.next_dt(target, comm) >= target - self.model.fluid.time;
        let next_step = self.model.fluid.steps + 1;
        let output_due = self
            .writers
            .as_ref()
            .is_some_and(|writers| writers.due_after_step(next_step, lands));
        (target, output_due)
    }

    /// Run to `end_time`, writing outputs; `report` is called about once a second of wall time.
    pub fn run(&mut self, report: &mut dyn FnMut(&Progress)) -> Result<RunSummary, RunError> {
        self.run_on(&SingleProcess, report)
    }

    /// [`Simulation::run`] of a model decomposed over the ranks of `comm`
    /// ([`CoupledModel::decompose`]), every rank together: rank 0 holds the outputs and decides
    /// when they are due, the others follow its decisions and send it their grains for each
    /// output (docs/parallel.md). The steps land on the same times on every rank.
    pub fn run_on(
        &mut self,
        comm: &dyn Communicator,
        report: &mut dyn FnMut(&Progress),
    ) -> Result<RunSummary, RunError> {
        let start = Instant::now();
        let start_steps = self.model.fluid.steps;
        let start_dem_steps = self.model.dem.as_ref().map_or(0, |dem| dem.steps);
        let start_times = self.phase_times();
        let cells = self.model.fluid.whole_cells() as f64;
        self.on_whole(comm, Simulation::open_outputs)?;
        let mut last_report = Instant::now();
        let tolerance = 1e-12 * self.end_time.max(1.0);
        while self.model.fluid.time < self.end_time - tolerance {
            let (target, output_due) = self.next_target(comm);
            let [target, output_due] =
                agreed_values(comm, [target, f64::from(u8::from(output_due))]);
            let output_due = output_due != 0.0;
            let previous_speeds = output_due.then(|| diagnostics::cell_speeds(&self.model.fluid));
            self.keep_last_good_on(comm);
            let dt = match self.step_towards_on(target, comm) {
                Ok(dt) => dt,
                Err(error) => return Err(self.fail_on(comm, error)),
            };
            if let Some(previous) = previous_speeds {
                let speeds = diagnostics::cell_speeds(&self.model.fluid);
                let rate = self.fluid_mean(comm, diagnostics::convergence_rate(&previous, &speeds));
                let wall = start.elapsed().as_secs_f64();
                if let Err(error) = self.on_whole(comm, |s| s.write_outputs(dt, rate, wall)) {
                    return Err(self.fail_on(comm, error));
                }
            }
            let signal = self.interrupted().map_or(0.0, f64::from);
            let signal = comm.max(signal);
            if signal > 0.0 {
                let mut written = None;
                self.on_whole(comm, |s| {
                    written = Some(s.write_checkpoint()?);
                    Ok(())
                })?;
                return Err(RunError::Interrupted {
                    signal: signal as i32,
                    time: self.model.fluid.time,
                    checkpoint: written.unwrap_or_default(),
                });
            }
            let clock = Clock {
                time: self.model.fluid.time,
                step: self.model.fluid.steps,
                wall: start.elapsed().as_secs_f64(),
            };
            self.checkpoint_if_due(&clock, comm)?;
            if last_report.elapsed().as_secs_f64() >= 1.0 {
                last_report = Instant::now();
                let wall = start.elapsed().as_secs_f64();
                report(&Progress {
                    time: self.model.fluid.time,
                    end_time: self.end_time,
                    steps: self.model.fluid.steps,
                    wall_seconds: wall,
                    cell_steps_per_second: (self.model.fluid.steps - start_steps) as f64 * cells
                        / wall,
                });
            }
        }
        if agreed_flag(comm, self.checkpoints_enabled()) {
            self.on_whole(comm, |s| s.write_checkpoint().map(|_| ()))?;
        }
        let wall_seconds = start.elapsed().as_secs_f64();
        let steps = self.model.fluid.steps - start_steps;
        let cost = RunCost {
            wall_seconds,
            fluid_steps: steps,
            dem_steps: self.model.dem.as_ref().map_or(0, |dem| dem.steps) - start_dem_steps,
            phases: self.phase_times().since(&start_times, wall_seconds),
        };
        if let Err(error) = self.on_whole(comm, |s| s.write_final_outputs(&cost)) {
            return Err(self.fail_on(comm, error));
        }
        Ok(RunSummary {
            steps,
            wall_seconds,
            cell_steps_per_second: steps as f64 * cells / wall_seconds.max(1e-9),
        })
    }
}

/// Rank 0's `values`, on every rank (the decisions rank 0 takes for all).
fn agreed_values<const N: usize>(comm: &dyn Communicator, values: [f64; N]) -> [f64; N] {
    if comm.size() == 1 {
        return values;
    }
    let all = comm.all_gather(&values);
    std::array::from_fn(|k| all[0][k])
}

/// Rank 0's `flag`, on every rank.
fn agreed_flag(comm: &dyn Communicator, flag: bool) -> bool {
    agreed_values(comm, [f64::from(u8::from(flag))])[0] != 0.0
}
