//! The time loop: the step size, the settling stage, the steps towards each output and the
//! end, and the agreement of the ranks on every decision.

use std::sync::atomic::Ordering;
use std::time::Instant;

use crate::communicator::{Communicator, SingleProcess};
use crate::coupling::{Coupling, PorosityRate};
use crate::diagnostics;
use crate::fluid::StepLimit;
use crate::output::write_atomic;
use crate::particles::bed;
use crate::particles::bed::SettleReport;

use super::outputs::RunCost;
use super::schedule::Clock;
use super::{
    Progress, RunError, RunSummary, Simulation, SimulationState, StepBound, StepPolicy, Writers,
};

/// How a simulation began ([`Simulation::start`]).
#[derive(Clone, Copy, Debug)]
pub enum Start {
    /// Continued from a checkpoint at this simulated time (s).
    Restored { time: f64 },
    /// Fresh, after its settling stage (if the case has one).
    Fresh { settled: Option<SettleReport> },
}

impl Simulation {
    /// Begin the run: continue from the checkpointed `state` of a restart, or settle a fresh
    /// run's bed (if the case has a settling stage). A script drives a run by
    /// [`Simulation::from_case`], this, and [`Simulation::run`].
    pub fn start(&mut self, state: Option<SimulationState>) -> Result<Start, String> {
        match state {
            Some(state) => {
                let time = state.time();
                self.restore(state)
                    .map_err(|error| format!("cannot continue from the checkpoint: {error}"))?;
                Ok(Start::Restored { time })
            }
            None => {
                let settled = self
                    .settle()
                    .map_err(|error| format!("settling stopped: {error}"))?;
                Ok(Start::Fresh { settled })
            }
        }
    }

    /// The signal that asked the run to stop, if any.
    pub(super) fn interrupted(&self) -> Option<i32> {
        self.interrupt
            .as_ref()
            .map(|signal| signal.load(Ordering::SeqCst))
            .filter(|&signal| signal != 0)
            .map(|signal| signal as i32)
    }

    /// Run `write` with the whole model in hand: on several ranks every rank sends its grains
    /// to all (`Slabs::gather_model`), rank 0 writes with them in place of its own, and every
    /// rank learns whether that failed. The coupling's per-grain arrays are recomputed at every
    /// fluid step, so a checkpoint written this way holds none.
    pub(super) fn on_whole(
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
    pub(super) fn fail_on(&mut self, comm: &dyn Communicator, error: RunError) -> RunError {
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
    pub(super) fn advective_rate(&mut self, comm: &dyn Communicator) -> f64 {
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
    pub(super) fn fluid_max(&self, comm: &dyn Communicator, value: f64) -> f64 {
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
    pub(super) fn fluid_mean(&self, comm: &dyn Communicator, value: f64) -> f64 {
        diagnostics::fluid_mean_on(&self.model.fluid, comm, value)
    }

    /// The next step size at the current state and the bound that set it.
    pub(super) fn choose_dt(&mut self, comm: &dyn Communicator) -> (f64, StepBound) {
        match self.policy {
            StepPolicy::Fixed(dt) => (dt, StepBound::Fixed),
            StepPolicy::Auto { cfl, max_dt } => {
                let rate = self.advective_rate(comm);
                let viscosity = self.fluid_max(comm, self.model.fluid.max_total_viscosity());
                let fluid = &self.model.fluid;
                let inverse_h2 = fluid
                    .parameters
                    .vertical_diffusion
                    .explicit_inverse_h2(fluid.grid.h, fluid.grid.varying_axes());
                let (dt, limit) =
                    crate::fluid::automatic_step(cfl, rate, viscosity, inverse_h2, max_dt);
                let bound = match limit {
                    StepLimit::Advective => StepBound::Advective,
                    StepLimit::Viscous => StepBound::Viscous,
                    StepLimit::MaxDt => StepBound::MaxDt,
                };
                let growth = self.model.previous_dt.map_or(f64::INFINITY, |dt| 1.2 * dt);
                let pore_water = self.pore_water_limit(comm);
                [
                    (growth, StepBound::Growth),
                    (pore_water, StepBound::PoreWater),
                ]
                .into_iter()
                .fold((dt, bound), |shortest, candidate| {
                    if candidate.0 < shortest.0 {
                        candidate
                    } else {
                        shortest
                    }
                })
            }
        }
    }

    /// The longest fluid step that keeps a packed bed's pore water stable when the porosity
    /// rate is taken in the same step, or centred: the rate's
    /// [`PorosityRate::stable_relaxation_times`] drag relaxation times of the fastest-relaxing
    /// pore water (s), from the drag the fluid took in the last step (so from a run's second
    /// step on: the first knows none yet); unbounded otherwise.
    fn pore_water_limit(&self, comm: &dyn Communicator) -> f64 {
        let Some(coupling) = &self.model.coupling else {
            return f64::INFINITY;
        };
        let porosity_rate = coupling.parameters.porosity_rate;
        if porosity_rate == PorosityRate::PreviousStep {
            return f64::INFINITY;
        }
        let rate = self.fluid_max(comm, self.model.fluid.max_drag_rate());
        porosity_rate.stable_relaxation_times() / rate
    }

    /// The step that the next call of [`Simulation::step_towards`] takes towards `target`, and
    /// the bound that set it.
    pub(super) fn next_dt(&mut self, target: f64, comm: &dyn Communicator) -> (f64, StepBound) {
        let (dt, bound) = self.choose_dt(comm);
        let remaining = target - self.model.fluid.time;
        // The steps' sum drifts from the target by rounding (about 2e-13 s after 500 steps at
        // t = 29 s): within the run's time tolerance of a full step the step lands, where it
        // would have left a sliver of that size for a step of its own, restarted the growth
        // bound from it, and at the end stopped the run short of its last output.
        if remaining <= dt * (1.0 + 1e-9) + time_tolerance(target) {
            let landing = if remaining < dt {
                StepBound::Landing
            } else {
                bound
            };
            (remaining, landing)
        } else {
            (dt, bound)
        }
    }

    /// Advance one step, landing on `target` (s) when it is within reach; stop on a non-finite
    /// state or an advective Courant number above 1.
    pub fn step_towards(&mut self, target: f64) -> Result<f64, RunError> {
        self.step_towards_on(target, &SingleProcess)
    }

    /// [`Simulation::step_towards`] of a model decomposed over the ranks of `comm`
    /// ([`CoupledModel::decompose`](super::CoupledModel::decompose)), every rank together. The guards see this rank's grains.
    pub fn step_towards_on(
        &mut self,
        target: f64,
        comm: &dyn Communicator,
    ) -> Result<f64, RunError> {
        let (dt, bound) = self.next_dt(target, comm);
        self.step_bounds.add(bound);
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
    pub(super) fn open_outputs(&mut self) -> Result<(), RunError> {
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
    pub(super) fn next_target(&mut self, comm: &dyn Communicator) -> (f64, bool) {
        let target = self
            .writers
            .as_ref()
            .map_or(f64::INFINITY, Writers::next_time)
            .min(self.end_time);
        let lands = self.next_dt(target, comm).0 >= target - self.model.fluid.time;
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

    /// Where a SIGINT or SIGTERM reached any rank: checkpoint the state and stop with
    /// [`RunError::Interrupted`] (every rank together).
    fn stop_on_signal(&mut self, comm: &dyn Communicator) -> Result<(), RunError> {
        let signal = comm.max(self.interrupted().map_or(0.0, f64::from));
        if signal <= 0.0 {
            return Ok(());
        }
        let mut written = None;
        self.on_whole(comm, |s| {
            written = Some(s.write_checkpoint()?);
            Ok(())
        })?;
        Err(RunError::Interrupted {
            signal: signal as i32,
            time: self.model.fluid.time,
            checkpoint: written.unwrap_or_default(),
        })
    }

    /// [`Simulation::run`] of a model decomposed over the ranks of `comm`
    /// ([`CoupledModel::decompose`](super::CoupledModel::decompose)), every rank together: rank 0 holds the outputs and decides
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
        let start_bounds = self.step_bounds;
        let cells = self.model.fluid.whole_cells() as f64;
        self.on_whole(comm, Simulation::open_outputs)?;
        let mut last_report = Instant::now();
        while self.model.fluid.time < self.end_time - time_tolerance(self.end_time) {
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
            self.stop_on_signal(comm)?;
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
            step_bounds: self.step_bounds.since(&start_bounds),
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

/// How close (s) a simulated time counts as on `time` (s): 1e-12 of it, at least 1e-12 s. The run
/// ends within it of its end, and a step within it of a full step lands on its target.
pub(super) fn time_tolerance(time: f64) -> f64 {
    1e-12 * time.abs().max(1.0)
}

/// Rank 0's `values`, on every rank (the decisions rank 0 takes for all).
pub(super) fn agreed_values<const N: usize>(comm: &dyn Communicator, values: [f64; N]) -> [f64; N] {
    if comm.size() == 1 {
        return values;
    }
    let all = comm.all_gather(&values);
    std::array::from_fn(|k| all[0][k])
}

/// Rank 0's `flag`, on every rank.
pub(super) fn agreed_flag(comm: &dyn Communicator, flag: bool) -> bool {
    agreed_values(comm, [f64::from(u8::from(flag))])[0] != 0.0
}
