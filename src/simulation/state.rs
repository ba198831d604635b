//! The state of a simulation and its checkpoints: what evolves ([`SimulationState`]), how it
//! is taken and restored, and when it is written.

use std::path::PathBuf;

use serde::{Deserialize, Serialize};

use crate::case::schema::Writer;
use crate::communicator::Communicator;
use crate::coupling::{Coupling, CouplingState};
use crate::diagnostics::phase::{PeriodIntegrals, PeriodSummary};
use crate::fluid::FluidState;
use crate::forcing::CurrentControl;
use crate::output::checkpoint;
use crate::parallel::Slabs;
use crate::particles::DemModel;

use super::run::agreed_flag;
use super::schedule::Clock;
use super::{RunError, Simulation, Writers};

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

impl Simulation {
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
    pub(super) fn restore_part(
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
            // The checkpoint being restored was written at this time: the next one is due an
            // interval on, and the wall clock starts again with this process. Output intervals
            // the restart changed (or writers it switched on or off) take effect from here;
            // unchanged ones go on as saved.
            let clock = Clock {
                time: self.model.time(),
                step: self.model.fluid.steps,
                wall: 0.0,
            };
            saved.continue_with(writers, &clock);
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

    pub(super) fn write_state(&self, state: &SimulationState) -> Result<PathBuf, RunError> {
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

    pub(super) fn checkpoints_enabled(&self) -> bool {
        self.writers
            .as_ref()
            .is_some_and(|writers| writers.plan.writers.contains(&Writer::Checkpoint))
    }

    /// Write a checkpoint when one is due by simulated or wall-clock time (both schedules
    /// move on when either writes).
    pub(super) fn checkpoint_if_due(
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
}
