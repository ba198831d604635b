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
//! A new output: its file here with its type and [`OutputWriter`] impl (which builds it from
//! the case's [`WriterSetup`]), and its line in the registration `output_writers!` below. The
//! checkpoints are not writers of this kind: a checkpoint holds the whole state, these writers'
//! included, and every rank must agree to write one, so the simulation writes them itself
//! (`simulation/state.rs`) on the two schedules kept here. The guards are not outputs but tests
//! that may stop the run (`simulation/guards.rs`). `periods.csv` follows the periods of the
//! forcing, not a schedule.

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

/// What a writer is built from: the case's output plan, whether the forcing has a free stream,
/// and the period (s) of a periodic forcing that drives grains.
pub(super) struct WriterSetup<'a> {
    pub plan: &'a OutputPlan,
    pub has_free_stream: bool,
    pub period: Option<f64>,
}

impl WriterSetup<'_> {
    /// The schedule of `writer` writing every `interval` (s): by simulated time, or every
    /// `output.every_steps` fluid steps where the case asks (VTK frames always by time);
    /// `Never` where the case does not ask for the writer.
    pub fn schedule(&self, writer: Writer, interval: f64) -> Schedule {
        match (self.plan.writers.contains(&writer), self.plan.every_steps) {
            (false, _) => Schedule::Never,
            (true, Some(steps)) if writer != Writer::Vtk => Schedule::steps(steps),
            (true, _) => Schedule::simulated_time(interval),
        }
    }
}

/// An output written on a schedule.
pub(super) trait OutputWriter {
    /// The writer as the case sets it up; None where the run cannot have this output at all
    /// (one the case merely does not ask for is there with the schedule `Never`).
    fn from_setup(setup: &WriterSetup) -> Option<Self>
    where
        Self: Sized;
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

/// The registration of the output writers: one line `Name(WriterType)` each, in the order they
/// write after a step. It makes [`ScheduledOutput`], one variant per writer (a checkpoint saves
/// each writer under its name), with the static dispatch to each writer and
/// [`ScheduledOutput::all`], the writers a case sets up.
macro_rules! output_writers {
    ($($variant:ident($writer:ty)),+ $(,)?) => {
        /// One output on its schedule: a registered writer.
        #[derive(Clone, Serialize, Deserialize)]
        pub(super) enum ScheduledOutput {
            $($variant($writer)),+
        }

        impl ScheduledOutput {
            /// Every registered writer that `setup`'s run can have, in the registration's order.
            fn all(setup: &WriterSetup) -> Vec<ScheduledOutput> {
                let mut outputs = Vec::new();
                $(
                    if let Some(writer) = <$writer as OutputWriter>::from_setup(setup) {
                        outputs.push(ScheduledOutput::$variant(writer));
                    }
                )+
                outputs
            }

            fn writer(&self) -> &dyn OutputWriter {
                match self {
                    $(ScheduledOutput::$variant(writer) => writer),+
                }
            }

            fn writer_mut(&mut self) -> &mut dyn OutputWriter {
                match self {
                    $(ScheduledOutput::$variant(writer) => writer),+
                }
            }
        }
    };
}

output_writers! {
    Series(SeriesWriter),
    Profiles(ProfilesWriter),
    PhaseAverages(PhaseAverageWriter),
    Vtk(VtkWriter),
}

impl ScheduledOutput {
    /// Whether `other` is the same output (the same registered writer).
    fn same_output(&self, other: &ScheduledOutput) -> bool {
        std::mem::discriminant(self) == std::mem::discriminant(other)
    }
}

/// The output writers of a run and what it writes besides (all of it but the plan and the
/// wall-clock schedule goes into checkpoints).
#[derive(Clone, Serialize, Deserialize)]
pub(super) struct Writers {
    #[serde(skip)]
    pub plan: OutputPlan,
    /// The writers on a schedule, in the order they write after a step.
    pub outputs: Vec<ScheduledOutput>,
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
    /// The writers of `plan` (every registered one the run can have, each on the schedule the
    /// case gives it), with `has_free_stream` and the forcing's `period` (s) where a periodic
    /// forcing drives grains; the checkpoints' schedules.
    pub fn new(plan: OutputPlan, has_free_stream: bool, period: Option<f64>) -> Writers {
        let outputs = ScheduledOutput::all(&WriterSetup {
            plan: &plan,
            has_free_stream,
            period,
        });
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
            outputs,
            periods: CsvSeries::default(),
            checkpoint_schedule,
            wall_checkpoint_schedule,
            plan,
        }
    }

    /// The writer of `series.csv`, whose sediment samples the run summary averages.
    pub fn series(&self) -> Option<&SeriesWriter> {
        self.outputs.iter().find_map(|output| match output {
            ScheduledOutput::Series(writer) => Some(writer),
            _ => None,
        })
    }

    /// The writer of `phase_averages.nc`, whose concentration lags the summary writes.
    pub fn phase_averages(&self) -> Option<&PhaseAverageWriter> {
        self.outputs.iter().find_map(|output| match output {
            ScheduledOutput::PhaseAverages(writer) => Some(writer),
            _ => None,
        })
    }

    /// The next simulated time (s) a writer is due at: the run lands a step on it.
    pub fn next_time(&self) -> f64 {
        self.outputs
            .iter()
            .map(|output| output.writer().schedule().next_time())
            .fold(f64::INFINITY, f64::min)
    }

    /// Whether a writer is due after the step to `step` (landing on `next_time` if `lands`).
    pub fn due_after_step(&self, step: u64, lands: bool) -> bool {
        self.outputs
            .iter()
            .any(|output| output.writer().schedule().due_after_step(step, lands))
    }

    /// Write every output that is due at `clock`, each on its own schedule.
    pub fn write_due(&mut self, clock: &Clock, context: &mut WriteContext) -> Result<(), RunError> {
        for output in &mut self.outputs {
            let writer = output.writer_mut();
            if writer.schedule_mut().take(clock) {
                writer.write(context)?;
            }
        }
        Ok(())
    }

    /// Take over the schedules of `case`, the writers the case now asks for, in these writers
    /// restored from a checkpoint written at `clock`: an interval the restart did not change
    /// goes on as saved, a changed one (or a writer switched on or off) from here; a writer
    /// the case has and the checkpoint has not starts afresh, one the case no longer has goes.
    /// The checkpoints' schedules are the case's, the next one an interval after `clock`. The
    /// plan is the case's.
    pub fn continue_with(&mut self, case: &mut Writers, clock: &Clock) {
        self.plan = std::mem::take(&mut case.plan);
        self.checkpoint_schedule = case.checkpoint_schedule;
        if let Schedule::SimulatedTime { interval, next } = &mut self.checkpoint_schedule {
            *next = super::schedule::next_multiple(*interval, clock.time * (1.0 + 1e-12));
        }
        self.wall_checkpoint_schedule = case.wall_checkpoint_schedule;
        let mut saved: Vec<Option<ScheduledOutput>> = std::mem::take(&mut self.outputs)
            .into_iter()
            .map(Some)
            .collect();
        self.outputs = std::mem::take(&mut case.outputs)
            .into_iter()
            .map(|asked| {
                let kept = saved
                    .iter_mut()
                    .find(|saved| saved.as_ref().is_some_and(|s| s.same_output(&asked)))
                    .and_then(Option::take);
                match kept {
                    Some(mut kept) => {
                        let schedule = asked
                            .writer()
                            .schedule()
                            .continued_from(*kept.writer().schedule(), clock);
                        *kept.writer_mut().schedule_mut() = schedule;
                        kept
                    }
                    None => asked,
                }
            })
            .collect();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The schedule of each writer, by its registered name.
    fn schedules(writers: &Writers) -> Vec<(&'static str, Schedule)> {
        writers
            .outputs
            .iter()
            .map(|output| {
                let name = match output {
                    ScheduledOutput::Series(_) => "series",
                    ScheduledOutput::Profiles(_) => "profiles",
                    ScheduledOutput::PhaseAverages(_) => "phase_averages",
                    ScheduledOutput::Vtk(_) => "vtk",
                };
                (name, *output.writer().schedule())
            })
            .collect()
    }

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
        assert_eq!(
            schedules(&writers),
            [
                ("series", Schedule::simulated_time(0.1)),
                ("profiles", Schedule::Never),
                ("vtk", Schedule::simulated_time(0.5)),
            ]
        );
        assert!(writers.phase_averages().is_none());
        assert_eq!(
            writers.checkpoint_schedule,
            Schedule::SimulatedTime {
                interval: 2.0,
                next: 2.0
            }
        );
        let by_steps = Writers::new(plan(asked, Some(3)), false, Some(5.0));
        assert_eq!(
            schedules(&by_steps),
            [
                ("series", Schedule::steps(3)),
                ("profiles", Schedule::Never),
                ("phase_averages", Schedule::Never),
                ("vtk", Schedule::simulated_time(0.5)),
            ],
            "the phase averages follow the profiles"
        );
        let with_profiles = Writers::new(plan(vec![Writer::Profiles], Some(3)), false, Some(5.0));
        assert_eq!(
            schedules(&with_profiles)[2],
            ("phase_averages", Schedule::steps(3))
        );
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
        saved.outputs[0].writer_mut().schedule_mut().advance(&clock);
        let series_saved = *saved.outputs[0].writer().schedule();
        // The restart asks for the profiles every 0.2 s, and now has a period to average over.
        let mut case = Writers::new(plan(asked, None), false, Some(5.0));
        for output in &mut case.outputs {
            if let ScheduledOutput::Profiles(_) | ScheduledOutput::PhaseAverages(_) = output {
                *output.writer_mut().schedule_mut() = Schedule::simulated_time(0.2);
            }
        }
        saved.continue_with(&mut case, &clock);
        let continued = Schedule::SimulatedTime {
            interval: 0.2,
            next: 1.0,
        };
        assert_eq!(
            schedules(&saved),
            [
                ("series", series_saved),
                ("profiles", continued),
                ("phase_averages", Schedule::simulated_time(0.2)),
                ("vtk", Schedule::Never),
            ],
            "an unchanged schedule goes on, a changed one from the restart, a new writer afresh"
        );
        assert_eq!(
            saved.checkpoint_schedule,
            Schedule::SimulatedTime {
                interval: 2.0,
                next: 2.0
            }
        );
        assert_eq!(saved.plan.checkpoint_wall_seconds, 600.0);
        let mut without_period = Writers::new(plan(vec![Writer::Series], None), false, None);
        saved.continue_with(&mut without_period, &clock);
        assert!(
            saved.phase_averages().is_none(),
            "a writer the case no longer has goes"
        );
    }
}
