//! The run's output writers as plug-ins, in the manner of Oceananigans's output writers: each
//! output that is written on a schedule is one type in one file of this folder that implements
//! [`OutputWriter`] (its schedule and what it writes); [`Writers`] holds one of each the case
//! asks for and the simulation asks them in turn after every step. A writer's state (the rows
//! written so far, the files of its collection, its schedule) is part of the checkpoint, so a
//! continued run writes the same files as one that went through.
//!
//! - `series.csv`: [`SeriesWriter`], with the sediment diagnostics of each row;
//! - `profiles.nc`: [`ProfilesWriter`];
//! - `phase_averages.nc`: [`PhaseAverageWriter`], under a periodic forcing with grains;
//! - `vtk/`: [`VtkWriter`].
//!
//! A new output: its file here with its type and [`OutputWriter`] impl, its field in
//! [`Writers`] and its line in [`Writers::scheduled`] and [`Writers::schedules`], and its construction in
//! [`Writers::new`]. The checkpoints (by simulated and by wall-clock time) are written by the
//! simulation itself, which alone holds the whole state; `periods.csv` follows the periods of
//! the forcing, not a schedule.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::case::schema::Writer;
use crate::diagnostics::phase::PeriodIntegrals;
use crate::output::CsvSeries;

use super::schedule::{Clock, Schedule};
use super::{CoupledModel, OutputPlan, RunError};

mod phase_averages;
mod profiles;
mod series;
mod vtk;

pub(super) use phase_averages::PhaseAverageWriter;
pub(super) use profiles::ProfilesWriter;
pub(super) use series::SeriesWriter;
pub(super) use vtk::VtkWriter;

/// What a writer sees when it writes: the model at the step's end, the step, and where its
/// files go.
pub(super) struct WriteContext<'a> {
    pub model: &'a CoupledModel,
    /// The output directory.
    pub directory: &'a Path,
    /// The step just taken (s), the pressure solve's convergence rate (m/s) and the wall time
    /// of the run so far (s).
    pub dt: f64,
    pub convergence_rate: f64,
    pub wall: f64,
    /// The integrals of the forcing's periods, which the series row tells the sheet's levels.
    pub period_integrals: Option<&'a mut PeriodIntegrals>,
}

/// An output written on a schedule.
pub(super) trait OutputWriter {
    /// When it writes next (saved in the checkpoint with the writer).
    fn schedule(&self) -> &Schedule;
    fn schedule_mut(&mut self) -> &mut Schedule;
    /// Write what is due at `context`'s state.
    fn write(&mut self, context: &mut WriteContext) -> Result<(), RunError>;
}

/// The error of a file that could not be written.
pub(super) fn io_error(what: &str, error: std::io::Error) -> RunError {
    RunError::Output(format!("cannot write {what}: {error}"))
}

/// The output writers of a run and what it writes besides (all of it but the plan and the
/// wall-clock schedule goes into checkpoints).
#[derive(Clone, Serialize, Deserialize)]
pub(super) struct Writers {
    #[serde(skip)]
    pub plan: OutputPlan,
    pub series: SeriesWriter,
    pub profiles: ProfilesWriter,
    pub phase_averages: Option<PhaseAverageWriter>,
    pub vtk: VtkWriter,
    /// Rows of `periods.csv`, one per completed period of the forcing.
    pub periods: CsvSeries,
    /// When the next checkpoint is due by simulated time.
    pub checkpoint_schedule: Schedule,
    /// ... and by wall-clock time, on this process's clock: not saved, a restored state takes
    /// it from the case's plan.
    #[serde(skip)]
    pub wall_checkpoint_schedule: Schedule,
}

impl Writers {
    /// The writers of `plan`: a schedule by simulated time (or every `every_steps` fluid
    /// steps, VTK frames aside) for each the case asks for, `Never` for the others; the phase
    /// averages with `period` (s), the forcing's period where a periodic forcing drives grains.
    pub fn new(plan: OutputPlan, has_free_stream: bool, period: Option<f64>) -> Writers {
        let schedule = |writer: Writer, interval: f64| match (
            plan.writers.contains(&writer),
            plan.every_steps,
        ) {
            (false, _) => Schedule::Never,
            (true, Some(steps)) if writer != Writer::Vtk => Schedule::steps(steps),
            (true, _) => Schedule::simulated_time(interval),
        };
        let profiles_schedule = schedule(Writer::Profiles, plan.every);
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
        Writers {
            series: SeriesWriter::new(schedule(Writer::Series, plan.every), has_free_stream),
            profiles: ProfilesWriter::new(profiles_schedule),
            phase_averages: period.map(|period| {
                PhaseAverageWriter::new(
                    profiles_schedule,
                    period,
                    plan.phase_bins,
                    plan.spin_up_periods * period,
                )
            }),
            vtk: VtkWriter::new(schedule(Writer::Vtk, plan.vtk_every)),
            periods: CsvSeries::default(),
            checkpoint_schedule,
            wall_checkpoint_schedule,
            plan,
        }
    }

    /// The writers on a schedule, in the order they write after a step.
    pub fn scheduled(&mut self) -> Vec<&mut dyn OutputWriter> {
        let mut writers: Vec<&mut dyn OutputWriter> = vec![&mut self.series, &mut self.profiles];
        if let Some(phase_averages) = &mut self.phase_averages {
            writers.push(phase_averages);
        }
        writers.push(&mut self.vtk);
        writers
    }

    /// The schedules of the writers that write after a step, in the order of
    /// [`Writers::scheduled`].
    fn schedules(&self) -> Vec<Schedule> {
        let phase_averages = self.phase_averages.as_ref().map(|w| *w.schedule());
        [*self.series.schedule(), *self.profiles.schedule()]
            .into_iter()
            .chain(phase_averages)
            .chain([*self.vtk.schedule()])
            .collect()
    }

    /// The next simulated time (s) a writer is due at: the run lands a step on it.
    pub fn next_time(&self) -> f64 {
        self.schedules()
            .iter()
            .map(Schedule::next_time)
            .fold(f64::INFINITY, f64::min)
    }

    /// Whether a writer is due after the step to `step` (landing on `next_time` if `lands`).
    pub fn due_after_step(&self, step: u64, lands: bool) -> bool {
        self.schedules()
            .iter()
            .any(|schedule| schedule.due_after_step(step, lands))
    }

    /// Write every output that is due at `clock`, each on its own schedule.
    pub fn write_due(&mut self, clock: &Clock, context: &mut WriteContext) -> Result<(), RunError> {
        for writer in self.scheduled() {
            if writer.schedule_mut().take(clock) {
                writer.write(context)?;
            }
        }
        Ok(())
    }

    /// Take over the schedules of `case`, the writers the case now asks for, in these writers
    /// restored from a checkpoint written at `clock`: an interval the restart did not change
    /// goes on as saved, a changed one (or a writer switched on or off) from here; the
    /// checkpoints' schedules are the case's, the next one an interval after `clock`. The plan
    /// is the case's.
    pub fn continue_with(&mut self, case: &mut Writers, clock: &Clock) {
        self.plan = std::mem::take(&mut case.plan);
        self.checkpoint_schedule = case.checkpoint_schedule;
        if let Schedule::SimulatedTime { interval, next } = &mut self.checkpoint_schedule {
            *next = super::schedule::next_multiple(*interval, clock.time * (1.0 + 1e-12));
        }
        self.wall_checkpoint_schedule = case.wall_checkpoint_schedule;
        let continued = |saved: &mut dyn OutputWriter, asked: &dyn OutputWriter| {
            let schedule = asked.schedule().continued_from(*saved.schedule(), clock);
            *saved.schedule_mut() = schedule;
        };
        continued(&mut self.series, &case.series);
        continued(&mut self.profiles, &case.profiles);
        continued(&mut self.vtk, &case.vtk);
        match (&mut self.phase_averages, &case.phase_averages) {
            (Some(saved), Some(asked)) => continued(saved, asked),
            (saved, asked) => saved.clone_from(asked),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plan(writers: Vec<Writer>, every_steps: Option<u64>) -> OutputPlan {
        OutputPlan {
            every: 0.1,
            every_steps,
            writers,
            vtk_every: 0.5,
            phase_bins: 12,
            spin_up_periods: 1.0,
            checkpoint_every: Some(2.0),
            checkpoint_wall_seconds: 600.0,
            ..OutputPlan::default()
        }
    }

    /// Each writer the case asks for writes on its interval (every N steps where asked, the VTK
    /// frames always by time), the others never; the phase averages exist only with a period
    /// and follow the profiles; the first checkpoint is an interval in.
    #[test]
    fn each_writer_takes_the_schedule_the_plan_gives_it() {
        let asked = vec![Writer::Series, Writer::Vtk, Writer::Checkpoint];
        let writers = Writers::new(plan(asked.clone(), None), false, None);
        assert_eq!(*writers.series.schedule(), Schedule::simulated_time(0.1));
        assert_eq!(*writers.profiles.schedule(), Schedule::Never);
        assert_eq!(*writers.vtk.schedule(), Schedule::simulated_time(0.5));
        assert!(writers.phase_averages.is_none());
        assert_eq!(
            writers.checkpoint_schedule,
            Schedule::SimulatedTime {
                interval: 2.0,
                next: 2.0
            }
        );
        let by_steps = Writers::new(plan(asked, Some(3)), false, Some(5.0));
        assert_eq!(*by_steps.series.schedule(), Schedule::steps(3));
        assert_eq!(*by_steps.vtk.schedule(), Schedule::simulated_time(0.5));
        let phase = by_steps.phase_averages.as_ref().unwrap();
        assert_eq!(phase.schedule(), by_steps.profiles.schedule());
        assert_eq!(by_steps.next_time(), 0.0);
    }

    /// A restored set of writers keeps a schedule the case did not change and takes a changed
    /// one from the restart's time on; its plan and checkpoint schedules become the case's.
    #[test]
    fn a_restart_continues_unchanged_schedules_and_restarts_changed_ones() {
        let clock = Clock {
            time: 0.95,
            step: 40,
            wall: 0.0,
        };
        let asked = vec![Writer::Series, Writer::Profiles, Writer::Checkpoint];
        let mut saved = Writers::new(plan(asked.clone(), None), false, None);
        saved.series.schedule_mut().advance(&clock);
        let series_saved = *saved.series.schedule();
        let mut case = Writers::new(plan(asked, None), false, None);
        *case.profiles.schedule_mut() = Schedule::simulated_time(0.2);
        saved.continue_with(&mut case, &clock);
        assert_eq!(*saved.series.schedule(), series_saved);
        assert_eq!(
            *saved.profiles.schedule(),
            Schedule::SimulatedTime {
                interval: 0.2,
                next: 1.0
            }
        );
        assert_eq!(
            saved.checkpoint_schedule,
            Schedule::SimulatedTime {
                interval: 2.0,
                next: 2.0
            }
        );
        assert_eq!(saved.plan.checkpoint_wall_seconds, 600.0);
    }
}
