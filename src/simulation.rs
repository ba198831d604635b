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
use crate::coupling::{Coupling, CouplingState};
use crate::diagnostics::phase::{ConcentrationLag, PeriodIntegrals, PeriodSummary, PhaseAverager};
use crate::diagnostics::summary::{FlowSummary, FreeStream, SedimentSample, Summary};
use crate::diagnostics::{self, sediment};
use crate::fluid::pressure::SolveFailure;
use crate::fluid::{FluidModel, FluidState};
use crate::forcing::{BodyForce, CurrentControl, Forcing};
use crate::formulae::Sediment;
use crate::output::netcdf::{self, ProfileVariable};
use crate::output::vtk::{self, CellArray};
use crate::output::{Column, CsvSeries, checkpoint, write_atomic};
use crate::particles::bed::{self, SettleReport};
use crate::particles::{DemModel, DemTimes, Particles};

/// Names, units and descriptions of the variables of `profiles.nc`, in writing order: the
/// first three always; `u_s`, `flux` and `temperature` with particles.
const PROFILE_VARIABLES: [(&str, &str, &str); 6] = [
    ("u", "m s-1", "plane-averaged fluid x-velocity"),
    (
        "p",
        "Pa",
        "plane-averaged dynamic pressure p - p_hydrostatic",
    ),
    ("c", "1", "plane-averaged solid volume fraction"),
    (
        "u_s",
        "m s-1",
        "plane-averaged particle x-velocity (volume-weighted)",
    ),
    ("flux", "m s-1", "sediment flux density c * u_s"),
    (
        "temperature",
        "m2 s-2",
        "granular temperature (velocity variance / 3)",
    ),
];

/// Largest overlap of two grains, as a fraction of the diameter, before a run is stopped.
pub const MAX_OVERLAP: f64 = 0.05;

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
    pub every: f64,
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
    next_output: f64,
    next_vtk: f64,
    /// Simulated time (s) of the next checkpoint.
    next_checkpoint: f64,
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
    pub model: FluidModel,
    /// The particles, when the case has any.
    pub dem: Option<DemModel>,
    /// The coupling of particles and fluid, when the case has a `[coupling]`.
    pub coupling: Option<Coupling>,
    /// Per-period integrals of a periodic forcing with particles.
    pub period_integrals: Option<PeriodIntegrals>,
    /// The completed periods.
    pub period_summaries: Vec<PeriodSummary>,
    /// DEM step (s): the fluid step is split into whole DEM sub-steps no longer than this.
    pub dem_dt: f64,
    /// Settling stage to run before the time loop.
    pub settle_spec: Option<SettleSpec>,
    pub body_force: BodyForce,
    /// The controller of a held mean current, when the case has `forcing.current`.
    pub current: Option<CurrentControl>,
    pub end_time: f64,
    pub policy: StepPolicy,
    writers: Option<Writers>,
    previous_dt: Option<f64>,
    advective_rate: Option<f64>,
    /// Set to a signal number by a SIGINT/SIGTERM handler: the run checkpoints and stops.
    pub interrupt: Option<Arc<AtomicUsize>>,
    /// Contact time of two median grains (s), for the diagnosis of a failed run.
    pub contact_time: f64,
    /// True when the state came from a checkpoint (the initial outputs exist already).
    restored: bool,
    /// The last state known to be good, for the checkpoint of a run that a guard stops.
    last_good: Option<Box<SimulationState>>,
    /// When the last good state was taken, and how long to wait for the next one.
    last_snapshot: Option<Instant>,
    snapshot_interval: Duration,
    /// Wall time spent in the fluid step and in the coupling since the simulation was made (s);
    /// the DEM's phases are in `dem.times`.
    pub times: StepTimes,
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
            model,
            dem: None,
            coupling: None,
            period_integrals: None,
            period_summaries: Vec::new(),
            dem_dt: f64::INFINITY,
            settle_spec: None,
            body_force,
            current: None,
            end_time,
            policy,
            writers: None,
            previous_dt: None,
            advective_rate: None,
            interrupt: None,
            contact_time: f64::NAN,
            restored: false,
            last_good: None,
            last_snapshot: None,
            snapshot_interval: Duration::ZERO,
            times: StepTimes::default(),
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
                max_dt: spec.time.max_dt.unwrap_or(spec.time.end / 10.0),
            },
        };
        let mut simulation = Simulation::new(model, body_force, spec.time.end, policy);
        simulation.current = case::current_control(spec);
        simulation.dem = case::dem::dem_model(spec, &loaded.directory)?;
        if simulation.dem.is_some() {
            simulation.dem_dt = case::dem::dem_dt(spec);
            simulation.contact_time = case::dem::contact_time(spec);
            simulation.settle_spec = spec.settle.clone();
            simulation.coupling = case::coupling::coupling_parameters(spec)
                .map(|parameters| Coupling::new(&simulation.model.grid, parameters));
            if let Some(dem) = &mut simulation.dem {
                dem.lubrication = case::coupling::lubrication(spec);
            }
            simulation.period_integrals = simulation.body_force.period().map(PeriodIntegrals::new);
        }
        if let Some(directory) = directory {
            let every = spec.output.every.unwrap_or(spec.time.end / 100.0);
            simulation.set_output(OutputPlan {
                directory: directory.to_path_buf(),
                every,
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
        let has_free_stream = self.body_force.free_stream(0.0).is_some();
        let wants_vtk = plan.writers.contains(&Writer::Vtk);
        let phase_average = match (self.body_force.period(), &self.dem) {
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
            next_output: 0.0,
            next_vtk: if wants_vtk { 0.0 } else { f64::INFINITY },
            next_checkpoint: f64::INFINITY,
        });
        if let Some(writers) = &mut self.writers {
            writers.next_checkpoint = writers.plan.checkpoint_every.unwrap_or(f64::INFINITY);
        }
    }

    /// A copy of everything that evolves.
    pub fn state(&self) -> SimulationState {
        SimulationState {
            case: self
                .writers
                .as_ref()
                .map_or_else(String::new, |writers| writers.plan.resolved_case.clone()),
            program: crate::PROGRAM.to_string(),
            fluid: self.model.state(),
            dem: self.dem.clone(),
            coupling: self.coupling.as_ref().map(Coupling::state),
            period_integrals: self.period_integrals.clone(),
            period_summaries: self.period_summaries.clone(),
            previous_dt: self.previous_dt,
            advective_rate: self.advective_rate,
            current: self.current.clone(),
            writers: self.writers.clone(),
        }
    }

    /// Continue from `state`, taken from a simulation built from the same case; the output plan
    /// stays this simulation's. An error says what does not fit.
    pub fn restore(&mut self, state: SimulationState) -> Result<(), String> {
        self.model.restore(state.fluid)?;
        match (&mut self.dem, state.dem) {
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
        match (&mut self.coupling, state.coupling) {
            (Some(coupling), Some(saved)) => {
                let grains = self.dem.as_ref().map_or(0, |dem| dem.particles.len());
                coupling.restore(saved, &self.model.grid, grains)?;
            }
            (None, None) => {}
            _ => return Err("the checkpoint and the case disagree on the coupling".into()),
        }
        self.period_integrals = state.period_integrals;
        self.period_summaries = state.period_summaries;
        self.previous_dt = state.previous_dt;
        self.advective_rate = state.advective_rate;
        if self.current.is_some() != state.current.is_some() {
            return Err("the checkpoint and the case disagree on a held current".into());
        }
        self.current = state.current;
        if let (Some(writers), Some(mut saved)) = (&mut self.writers, state.writers) {
            saved.plan = std::mem::take(&mut writers.plan);
            saved.next_checkpoint = match saved.plan.checkpoint_every {
                Some(every) => next_multiple(every, self.model.time * (1.0 + 1e-12)),
                None => f64::INFINITY,
            };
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
        let remaining = (self.end_time - self.model.time).max(0.0);
        let outputs = (remaining / plan.every).ceil() + 1.0;
        let cells = self.model.grid.cell_count() as f64;
        let particles = self.dem.as_ref().map_or(0, |dem| dem.particles.len()) as f64;
        let mut bytes = outputs * (40.0 * 20.0 + 6.0 * 8.0 * self.model.grid.n[2] as f64);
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

    /// Keep an in-memory copy of the state as the last good one, as often as costs at most
    /// [`SNAPSHOT_OVERHEAD`] of the wall time.
    fn keep_last_good(&mut self) {
        if !self.checkpoints_enabled()
            || self
                .last_snapshot
                .is_some_and(|taken| taken.elapsed() < self.snapshot_interval)
        {
            return;
        }
        let start = Instant::now();
        self.last_good = Some(Box::new(self.state()));
        let cost = start.elapsed();
        self.snapshot_interval = cost.mul_f64(1.0 / SNAPSHOT_OVERHEAD);
        self.last_snapshot = Some(Instant::now());
    }

    /// The error of a run that stopped: with checkpoints on, the last good state is written
    /// (the current one for an output failure, whose state is fine) and the message says where.
    fn fail(&mut self, error: RunError) -> RunError {
        if !self.checkpoints_enabled() {
            return error;
        }
        let state = match (&error, self.last_good.take()) {
            (RunError::Output(_), _) | (_, None) => self.state(),
            (_, Some(state)) => *state,
        };
        let time = state.time();
        let note = match self.write_state(&state) {
            Ok(path) => format!(
                "\nthe last good state (t = {time:.6} s) is checkpointed in {}: fix the cause and \
                 continue with `sheetflow run CASE --restart DIR` (time-step settings may change)",
                path.display()
            ),
            Err(write_error) => format!("\nno checkpoint could be written either: {write_error}"),
        };
        match error {
            RunError::Pressure(failure) => {
                RunError::Unstable(format!("{}{note}", RunError::Pressure(failure)))
            }
            RunError::Unstable(message) => RunError::Unstable(format!("{message}{note}")),
            RunError::Output(message) => RunError::Output(format!("{message}{note}")),
            interrupted @ RunError::Interrupted { .. } => interrupted,
        }
    }

    /// The signal that asked the run to stop, if any.
    fn interrupted(&self) -> Option<i32> {
        self.interrupt
            .as_ref()
            .map(|signal| signal.load(Ordering::SeqCst))
            .filter(|&signal| signal != 0)
            .map(|signal| signal as i32)
    }

    /// Write a checkpoint when one is due by simulated or wall-clock time.
    fn checkpoint_if_due(&mut self, last_checkpoint: &mut Instant) -> Result<(), RunError> {
        if !self.checkpoints_enabled() {
            return Ok(());
        }
        let time = self.model.time;
        let writers = self.writers.as_mut().expect("checkpoints need writers");
        let by_time = time >= writers.next_checkpoint - 1e-9 * writers.next_checkpoint.abs();
        let by_wall =
            last_checkpoint.elapsed().as_secs_f64() >= writers.plan.checkpoint_wall_seconds;
        if !(by_time || by_wall) {
            return Ok(());
        }
        if let Some(every) = writers.plan.checkpoint_every {
            writers.next_checkpoint = next_multiple(every, time * (1.0 + 1e-12));
        }
        self.write_checkpoint()?;
        *last_checkpoint = Instant::now();
        Ok(())
    }

    /// The largest advective rate sum_d |u_d|/h_d of the current state (1/s), cached per step.
    fn advective_rate(&mut self) -> f64 {
        *self
            .advective_rate
            .get_or_insert_with(|| self.model.max_advective_rate())
    }

    /// The next step size at the current state.
    fn choose_dt(&mut self) -> f64 {
        match self.policy {
            StepPolicy::Fixed(dt) => dt,
            StepPolicy::Auto { cfl, max_dt } => {
                let rate = self.advective_rate();
                let grid = &self.model.grid;
                let advective = if rate > 0.0 {
                    cfl / rate
                } else {
                    f64::INFINITY
                };
                let inverse_h2: f64 = grid.h.iter().map(|h| 1.0 / (h * h)).sum();
                let viscous = 0.9 / (4.0 * self.model.max_total_viscosity() * inverse_h2);
                let growth = self.previous_dt.map_or(f64::INFINITY, |dt| 1.2 * dt);
                advective.min(viscous).min(max_dt).min(growth)
            }
        }
    }

    /// The step that the next call of [`Simulation::step_towards`] takes towards `target`.
    fn next_dt(&mut self, target: f64) -> f64 {
        let dt = self.choose_dt();
        let remaining = target - self.model.time;
        if remaining <= dt * (1.0 + 1e-9) {
            remaining
        } else {
            dt
        }
    }

    /// Advance one step, landing on `target` (s) when it is within reach; stop on a non-finite
    /// state or an advective Courant number above 1.
    pub fn step_towards(&mut self, target: f64) -> Result<f64, RunError> {
        let dt = self.next_dt(target);
        let midpoint = self.model.time + 0.5 * dt;
        let held_current = match &mut self.current {
            Some(control) => control.advance(measured_current(&self.model, &self.body_force), dt),
            None => 0.0,
        };
        let acceleration = self.body_force.acceleration(midpoint) + held_current;
        let start = Instant::now();
        if let (Some(coupling), Some(dem)) = (&mut self.coupling, &mut self.dem) {
            coupling.before_fluid_step(&mut self.model, dem, dt, self.previous_dt);
        }
        let fluid_start = Instant::now();
        self.model
            .step(
                dt,
                self.body_force.fluid_acceleration(midpoint) + held_current,
            )
            .map_err(RunError::Pressure)?;
        self.previous_dt = Some(dt);
        let rate = self.model.max_advective_rate();
        self.advective_rate = Some(rate);
        self.guard(rate, dt)?;
        let fluid_end = Instant::now();
        self.times.fluid += (fluid_end - fluid_start).as_secs_f64();
        if let (Some(coupling), Some(dem)) = (&mut self.coupling, &mut self.dem) {
            // The hydrostatic pressure balances gravity's bed-normal part only: along a slope
            // the weight is not a pressure gradient (the grains feel it through dem.gravity).
            let hydrostatic = [0.0, 0.0, dem.gravity[2]];
            coupling.after_fluid_step(&self.model, dem, acceleration, hydrostatic, dt);
        }
        let particles_start = Instant::now();
        self.times.coupling +=
            (fluid_start - start).as_secs_f64() + (particles_start - fluid_end).as_secs_f64();
        self.advance_particles(dt)?;
        let particles_end = Instant::now();
        if let (Some(coupling), Some(dem)) = (&mut self.coupling, &mut self.dem) {
            coupling.after_particles(&self.model, dem, dt);
        }
        self.times.coupling += particles_end.elapsed().as_secs_f64();
        if let Some(dem) = &mut self.dem {
            dem.sort_spatially_if_due();
        }
        self.integrate_period(dt)?;
        Ok(dt)
    }

    /// The wall time spent so far in each phase.
    pub fn phase_times(&self) -> PhaseTimes {
        PhaseTimes {
            dem: self
                .dem
                .as_ref()
                .map_or_else(DemTimes::default, |dem| dem.times),
            step: self.times,
        }
    }

    /// Book the step into the period integrals; a completed period goes to `periods.csv`.
    fn integrate_period(&mut self, dt: f64) -> Result<(), RunError> {
        let (Some(integrals), Some(dem)) = (&mut self.period_integrals, &self.dem) else {
            return Ok(());
        };
        let grid = &self.model.grid;
        let transport = sediment::transport_rate(&dem.particles, grid.size[0] * grid.size[1]);
        let time = self.model.time;
        let free_stream = self.body_force.free_stream(time - 0.5 * dt).unwrap_or(0.0);
        let Some(summary) = integrals.step(time, dt, transport, free_stream) else {
            return Ok(());
        };
        self.period_summaries.push(summary);
        if let Some(writers) = &mut self.writers {
            let scale = transport_scale(&self.model, dem);
            let row = [
                Column::new("period", "-", summary.index as f64),
                Column::new("time_end", "s", time),
                Column::new("net_q_s", "m^2/s", summary.net_transport),
                Column::new("net_phi", "-", summary.net_transport / scale),
                Column::new("q_s_lag_degrees", "degree", summary.transport_lag_degrees),
                Column::new("max_delta_s", "m", summary.max_thickness),
                Column::new("max_erosion_depth", "m", summary.max_erosion),
            ];
            let path = writers.plan.directory.join("periods.csv");
            writers
                .periods
                .append(&path, &row)
                .map_err(|error| RunError::Output(format!("cannot write periods.csv: {error}")))?;
        }
        Ok(())
    }

    /// Sub-step the particles over one fluid step of `dt` (s).
    fn advance_particles(&mut self, dt: f64) -> Result<(), RunError> {
        let Some(dem) = &mut self.dem else {
            return Ok(());
        };
        let substeps = (dt / self.dem_dt * (1.0 - 1e-12)).ceil().max(1.0) as u64;
        let h = dt / substeps as f64;
        dem.advance(h, substeps);
        let open_top = self.coupling.as_ref().map(|_| self.model.grid.size[2]);
        if let Some((index, position)) = dem.escaped_grain(open_top) {
            let velocity = dem.particles.velocity[index];
            let what = if position.iter().all(|x| x.is_finite()) {
                "left the domain"
            } else {
                "got a NaN or infinite position"
            };
            return Err(RunError::Unstable(format!(
                "grain {} {what} at t = {:.6} s: position [{:.4e}, {:.4e}, {:.4e}] m, \
                 velocity [{:.3e}, {:.3e}, {:.3e}] m/s; a grain shot out like this means the DEM \
                 step {h:.3e} s is too large for the contact law (contact time {:.3e} s; use \
                 time.dem_dt = \"auto\" or a smaller time.dem_fraction) or the contacts too soft \
                 (raise contact.normal_stiffness)",
                dem.particles.id[index],
                self.model.time,
                position[0],
                position[1],
                position[2],
                velocity[0],
                velocity[1],
                velocity[2],
                self.contact_time
            )));
        }
        let overlap = dem.statistics.max_relative_overlap;
        if !overlap.is_finite() || overlap > MAX_OVERLAP {
            let which = match dem.deepest_overlap() {
                Some(deepest) => match deepest.second {
                    Some(second) => format!("grains {} and {}", deepest.first, second),
                    None => format!("grain {} and a wall", deepest.first),
                },
                None => "grains".to_string(),
            };
            return Err(RunError::Unstable(format!(
                "{which} overlap by {:.1} % of their diameter at t = {:.6} s (limit {:.0} %): the \
                 contact is too soft for the load (raise contact.normal_stiffness or lower \
                 contact.target_overlap) or the DEM step {h:.3e} s too large for the contact time \
                 {:.3e} s (time.dem_dt, time.dem_fraction)",
                100.0 * overlap,
                self.model.time,
                100.0 * MAX_OVERLAP,
                self.contact_time
            )));
        }
        Ok(())
    }

    /// Run the settling stage, if the case has one: the particles settle under gravity (DEM
    /// only) and the bed is written as a particle file into the output directory.
    pub fn settle(&mut self) -> Result<Option<SettleReport>, RunError> {
        let (Some(dem), Some(spec)) = (&mut self.dem, &self.settle_spec) else {
            return Ok(None);
        };
        // Coupled grains settle under their buoyant weight, so the bed is at rest in water.
        let body_acceleration = dem.body_acceleration;
        if self.coupling.is_some() {
            let p = &dem.particles;
            let volume: f64 =
                p.radius.iter().map(|r| r.powi(3)).sum::<f64>() * 4.0 / 3.0 * std::f64::consts::PI;
            let grain_density = p.mass.iter().sum::<f64>() / volume;
            let buoyancy = self.model.parameters.density / grain_density;
            dem.body_acceleration =
                [0, 1, 2].map(|d| body_acceleration[d] - buoyancy * dem.gravity[d]);
        }
        let report = bed::settle(
            dem,
            self.dem_dt,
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

    /// Run to `end_time`, writing outputs; `report` is called about once a second of wall time.
    pub fn run(&mut self, report: &mut dyn FnMut(&Progress)) -> Result<RunSummary, RunError> {
        let start = Instant::now();
        let start_steps = self.model.steps;
        let start_dem_steps = self.dem.as_ref().map_or(0, |dem| dem.steps);
        let start_times = self.phase_times();
        let cells = self.model.grid.cell_count() as f64;
        if let Some(writers) = &self.writers {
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
        }
        let mut last_report = Instant::now();
        let mut last_checkpoint = Instant::now();
        let tolerance = 1e-12 * self.end_time.max(1.0);
        while self.model.time < self.end_time - tolerance {
            let target = match &self.writers {
                Some(writers) => writers.next_output.min(writers.next_vtk).min(self.end_time),
                None => self.end_time,
            };
            let output_due =
                self.writers.is_some() && self.next_dt(target) >= target - self.model.time;
            let previous_speeds = if output_due {
                Some(diagnostics::cell_speeds(&self.model))
            } else {
                None
            };
            self.keep_last_good();
            let dt = match self.step_towards(target) {
                Ok(dt) => dt,
                Err(error) => return Err(self.fail(error)),
            };
            if let Some(previous) = previous_speeds {
                let rate = diagnostics::convergence_rate(
                    &previous,
                    &diagnostics::cell_speeds(&self.model),
                );
                if let Err(error) = self.write_outputs(dt, rate, start.elapsed().as_secs_f64()) {
                    return Err(self.fail(error));
                }
            }
            if let Some(signal) = self.interrupted() {
                let checkpoint = self.write_checkpoint()?;
                return Err(RunError::Interrupted {
                    signal,
                    time: self.model.time,
                    checkpoint,
                });
            }
            self.checkpoint_if_due(&mut last_checkpoint)?;
            if last_report.elapsed().as_secs_f64() >= 1.0 {
                last_report = Instant::now();
                let wall = start.elapsed().as_secs_f64();
                report(&Progress {
                    time: self.model.time,
                    end_time: self.end_time,
                    steps: self.model.steps,
                    wall_seconds: wall,
                    cell_steps_per_second: (self.model.steps - start_steps) as f64 * cells / wall,
                });
            }
        }
        if self.checkpoints_enabled() {
            self.write_checkpoint()?;
        }
        let wall_seconds = start.elapsed().as_secs_f64();
        let steps = self.model.steps - start_steps;
        let cost = RunCost {
            wall_seconds,
            fluid_steps: steps,
            dem_steps: self.dem.as_ref().map_or(0, |dem| dem.steps) - start_dem_steps,
            phases: self.phase_times().since(&start_times, wall_seconds),
        };
        if let Err(error) = self.write_final_outputs(&cost) {
            return Err(self.fail(error));
        }
        Ok(RunSummary {
            steps,
            wall_seconds,
            cell_steps_per_second: steps as f64 * cells / wall_seconds.max(1e-9),
        })
    }

    /// The files written once at the end: the final particles, the summary and the plots.
    fn write_final_outputs(&self, cost: &RunCost) -> Result<(), RunError> {
        if let (Some(dem), Some(writers)) = (&self.dem, &self.writers) {
            let path = writers.plan.directory.join("particles_final.csv");
            write_atomic(&path, bed::write_particle_file(&dem.particles).as_bytes()).map_err(
                |error| RunError::Output(format!("cannot write particles_final.csv: {error}")),
            )?;
        }
        self.write_summary(cost)?;
        if let Some(writers) = &self.writers
            && writers.plan.writers.contains(&Writer::Plots)
        {
            crate::output::figures::plot_run(&writers.plan.directory).map_err(RunError::Output)?;
        }
        Ok(())
    }

    /// Write `summary.md` and `summary.json` for a run with outputs: the sheet-flow summary
    /// with particles, the flow summary without.
    fn write_summary(&self, cost: &RunCost) -> Result<(), RunError> {
        let Some(writers) = &self.writers else {
            return Ok(());
        };
        let Some(dem) = &self.dem else {
            let model = &self.model;
            let summary = FlowSummary {
                time: model.time,
                bulk_velocity: diagnostics::mean_velocity(model),
                wall_stress: diagnostics::bottom_shear_stress(model),
                density: model.parameters.density,
                kinematic_viscosity: model.parameters.kinematic_viscosity(),
                depth: model.grid.size[2],
                max_divergence: model.max_divergence(),
                wall_seconds: cost.wall_seconds,
                cell_steps_per_second: cost.fluid_steps as f64 * model.grid.cell_count() as f64
                    / cost.wall_seconds.max(1e-9),
                phase_seconds: cost.phases.clone(),
            };
            return write_summary_files(
                &writers.plan.directory,
                summary.markdown(),
                summary.json(),
            );
        };
        let (wall_seconds, dem_steps) = (cost.wall_seconds, cost.dem_steps);
        let particles = &dem.particles;
        let (d50, grain_density) = mobile_grain_size_and_density(particles);
        let d90 = mobile_diameter_percentile(particles, 0.9);
        let sediment = Sediment {
            d50,
            d90,
            grain_density,
            fluid_density: self.model.parameters.density,
            kinematic_viscosity: self.model.parameters.kinematic_viscosity(),
            gravity: dem.gravity[2].abs(),
        };
        let free_stream = match self.body_force.forcing {
            Forcing::Sinusoidal {
                amplitude, period, ..
            } => Some(FreeStream {
                mean: 0.0,
                u1: amplitude,
                u2: 0.0,
                period,
            }),
            Forcing::Stokes2 { u1, u2, period, .. } => Some(FreeStream {
                mean: 0.0,
                u1,
                u2,
                period,
            }),
            _ => None,
        };
        let mut summary = Summary::new(
            sediment,
            &writers.sediment_samples,
            &self.period_summaries,
            writers.plan.spin_up_periods,
            free_stream,
            wall_seconds,
            dem_steps as f64 * particles.len() as f64 / wall_seconds.max(1e-9),
        );
        summary.phase_seconds = cost.phases.clone();
        let directory = &writers.plan.directory;
        if let Some(lag) = &writers.concentration_lag {
            let mut table = CsvSeries::default();
            let path = directory.join("phase_lags.csv");
            for (k, (mean, lag)) in lag.lags().into_iter().enumerate() {
                let row = [
                    Column::new("z", "m", self.model.grid.z_centre(k + 1)),
                    Column::new("c_mean", "-", mean),
                    Column::new("c_lag_degrees", "degree", lag),
                ];
                table.append(&path, &row).map_err(|error| {
                    RunError::Output(format!("cannot write phase_lags.csv: {error}"))
                })?;
            }
        }
        write_summary_files(directory, summary.markdown(), summary.json())
    }

    /// Stop on a non-finite state or an advective Courant number above 1.
    fn guard(&self, rate: f64, dt: f64) -> Result<(), RunError> {
        if !rate.is_finite() {
            let (field, [i, j, k]) = self
                .model
                .first_non_finite()
                .unwrap_or(("velocity", [0, 0, 0]));
            return Err(RunError::Unstable(format!(
                "the fluid {field} became NaN or infinite at t = {:.6} s (step {}), first in cell \
                 [{i}, {j}, {k}] (1-based; x, y, z); likely cause: a step dt = {dt:.3e} s too \
                 large for the flow (reduce time.dt or time.cfl) or a NaN from the grains (see \
                 max_overlap in series.csv)",
                self.model.time, self.model.steps
            )));
        }
        if rate * dt > 1.0 {
            return Err(RunError::Unstable(format!(
                "advective Courant number {:.2} > 1 at t = {:.6} s (step {}, dt = {dt:.3e} s); \
                 use time.dt = \"auto\" or a smaller step",
                rate * dt,
                self.model.time,
                self.model.steps
            )));
        }
        Ok(())
    }

    /// Write the outputs that are due at the current time.
    fn write_outputs(&mut self, dt: f64, convergence_rate: f64, wall: f64) -> Result<(), RunError> {
        let model = &self.model;
        let time = model.time;
        let Some(writers) = &mut self.writers else {
            return Ok(());
        };
        let io_error = |what: &str, error: std::io::Error| {
            RunError::Output(format!("cannot write {what}: {error}"))
        };
        let directory = writers.plan.directory.clone();
        let slack = 1e-9 * writers.plan.every;
        if time >= writers.next_output - slack {
            writers.next_output = next_multiple(writers.plan.every, time + slack);
            if writers.plan.writers.contains(&Writer::Series) {
                let mut row = vec![
                    Column::new("time", "s", time),
                    Column::new("step", "-", model.steps as f64),
                    Column::new("dt", "s", dt),
                    Column::new("u_mean", "m/s", diagnostics::mean_velocity(model)),
                ];
                if writers.has_free_stream {
                    let free_stream = self.body_force.free_stream(time).unwrap_or(f64::NAN);
                    row.push(Column::new("u_free_stream", "m/s", free_stream));
                }
                if let Some(control) = &self.current {
                    let acceleration = writers.column.current_acceleration(time, control.impulse());
                    row.extend([
                        Column::new(
                            "u_current",
                            "m/s",
                            measured_current(model, &self.body_force),
                        ),
                        Column::new("a_current", "m/s^2", acceleration),
                    ]);
                }
                if let Some(dem) = &self.dem {
                    let statistics = dem.statistics;
                    let mobile = dem.particles.mobile_count().max(1) as f64;
                    let mean = dem.particles.mean_mobile_velocity();
                    let sediment = sediment_row(
                        model,
                        dem,
                        self.coupling.as_ref(),
                        &self.body_force,
                        self.current.as_ref().map_or(0.0, CurrentControl::impulse),
                        &mut writers.column,
                    );
                    if let Some(integrals) = &mut self.period_integrals {
                        integrals.observe_levels(sediment.thickness, sediment.erosion_depth);
                    }
                    writers.sediment_samples.push(SedimentSample {
                        time,
                        transport: sediment.transport,
                        shields: sediment.shields,
                        thickness: sediment.thickness,
                        erosion: sediment.erosion_depth,
                    });
                    let contacts = statistics.pair_contacts + statistics.wall_contacts;
                    row.extend(sediment.columns());
                    row.extend([
                        Column::new("u_s_mean", "m/s", mean[0]),
                        Column::new("w_s_mean", "m/s", mean[2]),
                        Column::new("particle_ke", "J", dem.particles.kinetic_energy()),
                        Column::new("max_overlap", "-", statistics.max_relative_overlap),
                        Column::new("contacts", "-", contacts as f64),
                        Column::new(
                            "coordination_number",
                            "-",
                            2.0 * statistics.pair_contacts as f64 / mobile,
                        ),
                    ]);
                }
                row.extend([
                    Column::new("max_divergence", "1/s", model.max_divergence()),
                    Column::new("kinetic_energy", "J", diagnostics::kinetic_energy(model)),
                    Column::new("convergence_rate", "m/s", convergence_rate),
                    Column::new("tau_bottom", "Pa", diagnostics::bottom_shear_stress(model)),
                    Column::new("cfl", "-", model.max_advective_rate() * dt),
                    Column::new(
                        "pressure_iterations",
                        "-",
                        model.last_solve.iterations as f64,
                    ),
                    Column::new("wall_time", "s", wall),
                ]);
                writers
                    .series
                    .append(&directory.join("series.csv"), &row)
                    .map_err(|error| io_error("series.csv", error))?;
            }
            if writers.plan.writers.contains(&Writer::Profiles) {
                writers.profile_times.push(time);
                let mut rows = vec![
                    diagnostics::velocity_profile(model),
                    diagnostics::profile(model, &model.pressure),
                ];
                match &self.dem {
                    Some(dem) => {
                        let grains = sediment::grain_profiles(&model.grid, &dem.particles);
                        rows.extend([
                            grains.concentration,
                            grains.velocity,
                            grains.flux,
                            grains.temperature,
                        ]);
                    }
                    None => rows.push(diagnostics::solid_fraction_profile(model)),
                }
                writers.profile_rows.resize(rows.len(), Vec::new());
                for (variable, row) in writers.profile_rows.iter_mut().zip(rows) {
                    variable.push(row);
                }
                let heights: Vec<f64> = (1..=model.grid.n[2])
                    .map(|k| model.grid.z_centre(k))
                    .collect();
                let variables: Vec<ProfileVariable> = PROFILE_VARIABLES
                    .iter()
                    .zip(&writers.profile_rows)
                    .map(|((name, units, long_name), rows)| ProfileVariable {
                        name: name.to_string(),
                        units: units.to_string(),
                        long_name: long_name.to_string(),
                        rows: rows.clone(),
                    })
                    .collect();
                let bytes = netcdf::encode(
                    "sheetflow plane-averaged profiles",
                    &writers.profile_times,
                    &heights,
                    &variables,
                );
                write_atomic(&directory.join("profiles.nc"), &bytes)
                    .map_err(|error| io_error("profiles.nc", error))?;
                if let Some(averager) = &mut writers.phase_average {
                    let latest: Vec<Vec<f64>> = writers
                        .profile_rows
                        .iter()
                        .map(|rows| rows.last().cloned().unwrap_or_default())
                        .collect();
                    averager.add(time, &latest);
                    if let (Some(lag), Some(concentration)) =
                        (&mut writers.concentration_lag, latest.get(2))
                    {
                        let free_stream = self.body_force.free_stream(time).unwrap_or(0.0);
                        lag.add(time, concentration, free_stream);
                    }
                    let averages = averager.averages(latest.len(), heights.len());
                    let variables: Vec<ProfileVariable> = PROFILE_VARIABLES
                        .iter()
                        .zip(averages)
                        .map(|((name, units, long_name), rows)| ProfileVariable {
                            name: name.to_string(),
                            units: units.to_string(),
                            long_name: format!("phase-averaged {long_name}"),
                            rows,
                        })
                        .collect();
                    let phases = averager.phases();
                    let axis = netcdf::Axis {
                        name: "phase",
                        units: "degree",
                        long_name: "phase of the forcing period (bin centre)",
                        values: &phases,
                    };
                    let bytes = netcdf::encode_on(
                        "sheetflow phase-averaged profiles",
                        &axis,
                        &heights,
                        &variables,
                    );
                    write_atomic(&directory.join("phase_averages.nc"), &bytes)
                        .map_err(|error| io_error("phase_averages.nc", error))?;
                }
            }
        }
        let vtk_slack = 1e-9 * writers.plan.vtk_every;
        if writers.plan.writers.contains(&Writer::Vtk) && time >= writers.next_vtk - vtk_slack {
            writers.next_vtk = next_multiple(writers.plan.vtk_every, time + vtk_slack);
            let vtk_directory = directory.join("vtk");
            std::fs::create_dir_all(&vtk_directory).map_err(|error| io_error("vtk/", error))?;
            let name = format!("fluid_{:06}.vti", writers.vtk_entries.len());
            let bytes = fluid_image(model);
            write_atomic(&vtk_directory.join(&name), &bytes)
                .map_err(|error| io_error(&name, error))?;
            writers.vtk_entries.push((time, name));
            if let Some(dem) = &self.dem {
                let name = format!("particles_{:06}.vtu", writers.particle_vtk_entries.len());
                write_atomic(&vtk_directory.join(&name), &particle_points(dem))
                    .map_err(|error| io_error(&name, error))?;
                writers.particle_vtk_entries.push((time, name));
                write_atomic(
                    &vtk_directory.join("particles.pvd"),
                    &vtk::encode_collection(&writers.particle_vtk_entries),
                )
                .map_err(|error| io_error("particles.pvd", error))?;
            }
            write_atomic(
                &vtk_directory.join("fluid.pvd"),
                &vtk::encode_collection(&writers.vtk_entries),
            )
            .map_err(|error| io_error("fluid.pvd", error))?;
        }
        Ok(())
    }
}

/// The first multiple `n * interval` (n = 1, 2, ...) above `time`: output times computed this
/// way are the same in every run, however it was split by restarts (a running sum drifts).
fn next_multiple(interval: f64, time: f64) -> f64 {
    let mut n = (time / interval).floor().max(0.0) + 1.0;
    while n * interval <= time {
        n += 1.0;
    }
    while n > 1.0 && (n - 1.0) * interval > time {
        n -= 1.0;
    }
    n * interval
}

/// The current in the column (m/s): the plane-averaged velocity of the top fluid layer less
/// the free stream U0(t).
fn measured_current(model: &FluidModel, body_force: &BodyForce) -> f64 {
    let lid = diagnostics::plane_average(model, &model.velocity[0], model.grid.n[2]);
    lid - body_force.free_stream(model.time).unwrap_or(0.0)
}

/// sqrt((s - 1) g D50^3) of the mobile grains (m^2/s): q_s = Phi times this.
fn transport_scale(model: &FluidModel, dem: &DemModel) -> f64 {
    let (d50, grain_density) = mobile_grain_size_and_density(&dem.particles);
    let rho = model.parameters.density;
    ((grain_density - rho) / rho * dem.gravity[2].abs() * d50.powi(3)).sqrt()
}

/// Median diameter (m) and mean density (kg/m^3) of the mobile grains.
fn mobile_grain_size_and_density(particles: &Particles) -> (f64, f64) {
    let (mass, volume) =
        (0..particles.len())
            .filter(|&i| !particles.fixed[i])
            .fold((0.0, 0.0), |(m, v), i| {
                (
                    m + particles.mass[i],
                    v + 4.0 / 3.0 * std::f64::consts::PI * particles.radius[i].powi(3),
                )
            });
    (mobile_diameter_percentile(particles, 0.5), mass / volume)
}

/// The diameter (m) below which the fraction `fraction` of the mobile grains lie, by count
/// (NaN without mobile grains).
fn mobile_diameter_percentile(particles: &Particles, fraction: f64) -> f64 {
    let mut diameters: Vec<f64> = (0..particles.len())
        .filter(|&i| !particles.fixed[i])
        .map(|i| 2.0 * particles.radius[i])
        .collect();
    diameters.sort_by(f64::total_cmp);
    let index =
        ((fraction * diameters.len() as f64) as usize).min(diameters.len().saturating_sub(1));
    diameters.get(index).copied().unwrap_or(f64::NAN)
}

/// What the sediment diagnostics keep between outputs.
#[derive(Clone, Copy, Debug, Default, Serialize, Deserialize)]
struct ColumnState {
    /// Time (s) and x momentum (kg m/s) at the last output: of fluid, mobile grains and owed
    /// exchange in the whole column, and of the part above the reference level; and the
    /// integrated acceleration of a held current (m/s).
    previous: Option<(f64, f64, f64, f64)>,
    /// Still-bed level at the first output (m): the reference of the erosion depth and the level
    /// at which `tau_bed` is taken.
    initial_still_bed: Option<f64>,
    /// Time (s) and integrated acceleration (m/s) of a held current at the last output.
    current_impulse: Option<(f64, f64)>,
}

impl ColumnState {
    /// Mean acceleration (m/s^2) of a held current since the last output (its latest value at
    /// the first one); books `impulse` at `time`.
    fn current_acceleration(&mut self, time: f64, impulse: f64) -> f64 {
        let mean = match self.current_impulse {
            Some((start, previous)) if time > start => (impulse - previous) / (time - start),
            _ => f64::NAN,
        };
        self.current_impulse = Some((time, impulse));
        mean
    }
}

/// What a run cost, for its summary.
struct RunCost {
    wall_seconds: f64,
    fluid_steps: u64,
    dem_steps: u64,
    /// Wall time by phase (s), as `PhaseTimes::since` names them.
    phases: Vec<(&'static str, f64)>,
}

/// Writes `summary.md` and `summary.json` into `directory`.
fn write_summary_files(directory: &Path, markdown: String, json: String) -> Result<(), RunError> {
    for (name, text) in [("summary.md", markdown), ("summary.json", json)] {
        write_atomic(&directory.join(name), text.as_bytes())
            .map_err(|error| RunError::Output(format!("cannot write {name}: {error}")))?;
    }
    Ok(())
}

/// Mean of the body-force acceleration over [start, end] (m/s^2), by the midpoint rule.
fn mean_acceleration(body_force: &BodyForce, start: f64, end: f64) -> f64 {
    let samples = 16;
    (0..samples)
        .map(|s| body_force.acceleration(start + (s as f64 + 0.5) / samples as f64 * (end - start)))
        .sum::<f64>()
        / samples as f64
}

/// The sediment diagnostics of `series.csv`: q_s, Phi, tau_column, tau_bed, theta, still bed, sheet
/// top, delta_s, erosion depth (docs/theory.md §4). Both stresses come from momentum balances over
/// the interval since the last output, with P_x the x momentum of fluid, mobile grains and the
/// exchange still owed, and the driving pressure gradient `rho a` acting on fluid and grains
/// alike (model A):
/// - `tau_column = (rho a (V_box - V_fixed) - dP_x/dt) / A`: the stress the floor and the fixed
///   grains exert on everything that moves, which includes the driving gradient's push on the
///   grains of the resting bed;
/// - `tau_bed = rho a (L_z - z_b) - dP_x(z > z_b)/dt / A`, the total (fluid, granular and
///   Reynolds) shear stress at the initial still-bed level z_b: the bed shear stress of the
///   momentum-integral method of the tunnel experiments (Jensen et al. 1989; Dohmen-Janssen 1999),
///   and the one `theta` uses.
///
/// On a slope both add the along-slope weight of what lies above: `g S (rho V_fluid + M_grains)
/// / A`.
fn sediment_row(
    model: &FluidModel,
    dem: &DemModel,
    coupling: Option<&Coupling>,
    body_force: &BodyForce,
    current_impulse: f64,
    column: &mut ColumnState,
) -> SedimentRow {
    let grid = &model.grid;
    let particles = &dem.particles;
    let area = grid.size[0] * grid.size[1];
    let q_s = sediment::transport_rate(particles, area);
    let (d50, grain_density) = mobile_grain_size_and_density(particles);
    let fixed_volume: f64 = (0..particles.len())
        .filter(|&i| particles.fixed[i])
        .map(|i| 4.0 / 3.0 * std::f64::consts::PI * particles.radius[i].powi(3))
        .sum();
    let rho = model.parameters.density;
    let reduced_density = grain_density - rho;
    let gravity = dem.gravity[2].abs();
    let phi = q_s / transport_scale(model, dem);
    let heights: Vec<f64> = (1..=grid.n[2]).map(|k| grid.z_centre(k)).collect();
    let levels = sediment::sheet_levels(&heights, &sediment::grain_profiles(grid, particles));
    let reference = *column.initial_still_bed.get_or_insert(levels.still_bed);
    let momentum = diagnostics::fluid_momentum(model)
        + particles.momentum()[0]
        + coupling.map_or(0.0, |coupling| coupling.owed_momentum()[0]);
    let momentum_above = diagnostics::fluid_momentum_above(model, reference)
        + sediment::grain_momentum_above(particles, reference)
        + coupling.map_or(0.0, |coupling| {
            coupling.owed_momentum_above(grid, reference)
        });
    let time = model.time;
    let box_volume = area * grid.size[2];
    // Along a slope each phase is pulled by its own weight: fluid mass plus grain mass.
    let slope_gravity = dem.gravity[0];
    let mobile_mass: f64 = (0..particles.len())
        .filter(|&i| !particles.fixed[i])
        .map(|i| particles.mass[i])
        .sum();
    let mobile_volume = sediment::grain_mass_and_volume_above(particles, f64::NEG_INFINITY).1;
    let weight =
        slope_gravity * (rho * (box_volume - fixed_volume - mobile_volume) + mobile_mass) / area;
    let (mass_above, volume_above) = sediment::grain_mass_and_volume_above(particles, reference);
    let weight_above = slope_gravity
        * (rho * ((grid.size[2] - reference) * area - volume_above) + mass_above)
        / area;
    let (tau_column, tau_bed) = match column.previous {
        Some((start, previous, previous_above, previous_impulse)) if time > start => {
            let acceleration = mean_acceleration(body_force, start, time)
                + (current_impulse - previous_impulse) / (time - start);
            let interval = time - start;
            (
                (rho * acceleration * (box_volume - fixed_volume)
                    - (momentum - previous) / interval)
                    / area
                    + weight,
                rho * acceleration * (grid.size[2] - reference) + weight_above
                    - (momentum_above - previous_above) / interval / area,
            )
        }
        _ => (f64::NAN, f64::NAN),
    };
    column.previous = Some((time, momentum, momentum_above, current_impulse));
    SedimentRow {
        transport: q_s,
        einstein_number: phi,
        tau_column,
        tau_bed,
        shields: tau_bed / (reduced_density * gravity * d50),
        still_bed: levels.still_bed,
        sheet_top: levels.sheet_top,
        thickness: levels.thickness(),
        erosion_depth: reference - levels.still_bed,
    }
}

/// The sediment diagnostics of one output of `series.csv` (docs/theory.md §4).
struct SedimentRow {
    /// Volumetric transport rate q_s (m^2/s).
    transport: f64,
    /// Einstein number Phi = q_s / sqrt((s - 1) g D^3) (-).
    einstein_number: f64,
    /// Stress on the floor under everything that moves (Pa).
    tau_column: f64,
    /// Stress at the initial still-bed level (Pa).
    tau_bed: f64,
    /// Shields number from `tau_bed` (-).
    shields: f64,
    /// Still-bed level (m).
    still_bed: f64,
    /// Top of the sheet layer (m).
    sheet_top: f64,
    /// Sheet-layer thickness delta_s (m).
    thickness: f64,
    /// Erosion depth below the initial still bed (m).
    erosion_depth: f64,
}

impl SedimentRow {
    fn columns(&self) -> [Column; 9] {
        [
            Column::new("q_s", "m^2/s", self.transport),
            Column::new("phi", "-", self.einstein_number),
            Column::new("tau_column", "Pa", self.tau_column),
            Column::new("tau_bed", "Pa", self.tau_bed),
            Column::new("theta", "-", self.shields),
            Column::new("still_bed", "m", self.still_bed),
            Column::new("sheet_top", "m", self.sheet_top),
            Column::new("delta_s", "m", self.thickness),
            Column::new("erosion_depth", "m", self.erosion_depth),
        ]
    }
}

/// The particles as VTK points: id, diameter, velocity, angular velocity, fixed.
fn particle_points(dem: &DemModel) -> Vec<u8> {
    let p = &dem.particles;
    let mut arrays = vec![
        vtk::PointArray::Integer {
            name: "id",
            values: p.id.iter().map(|&id| id as i64).collect(),
        },
        vtk::PointArray::Float {
            name: "diameter",
            components: 1,
            values: p.radius.iter().map(|r| 2.0 * r).collect(),
        },
        vtk::PointArray::Float {
            name: "velocity",
            components: 3,
            values: p.velocity.iter().flatten().copied().collect(),
        },
        vtk::PointArray::Float {
            name: "angular_velocity",
            components: 3,
            values: p.angular_velocity.iter().flatten().copied().collect(),
        },
        vtk::PointArray::Integer {
            name: "fixed",
            values: p.fixed.iter().map(|&f| f as i64).collect(),
        },
    ];
    if let Some(load) = &dem.fluid {
        arrays.push(vtk::PointArray::Float {
            name: "fluid_force",
            components: 3,
            values: load
                .external
                .iter()
                .zip(&load.exchange_force)
                .flat_map(|(a, b)| [a[0] + b[0], a[1] + b[1], a[2] + b[2]])
                .collect(),
        });
    }
    vtk::encode_particles(&p.position, &arrays)
}

/// The fluid fields at the cell centres as a VTK image.
fn fluid_image(model: &FluidModel) -> Vec<u8> {
    let grid = &model.grid;
    let mut velocity = Vec::with_capacity(3 * grid.cell_count());
    let mut pressure = Vec::with_capacity(grid.cell_count());
    let mut porosity = Vec::with_capacity(grid.cell_count());
    let mut eddy = Vec::with_capacity(grid.cell_count());
    for k in 1..=grid.n[2] {
        for j in 1..=grid.n[1] {
            for i in 1..=grid.n[0] {
                let n = grid.idx(i, j, k);
                for d in 0..3 {
                    velocity
                        .push(0.5 * (model.velocity[d][n] + model.velocity[d][n - grid.stride[d]]));
                }
                pressure.push(model.pressure[n]);
                porosity.push(model.porosity[n]);
                eddy.push(model.eddy_viscosity[n]);
            }
        }
    }
    let arrays = [
        CellArray {
            name: "u",
            components: 3,
            values: velocity,
        },
        CellArray {
            name: "p",
            components: 1,
            values: pressure,
        },
        CellArray {
            name: "eps",
            components: 1,
            values: porosity,
        },
        CellArray {
            name: "nu_t",
            components: 1,
            values: eddy,
        },
    ];
    vtk::encode_image(grid.n, grid.h, &arrays)
}
