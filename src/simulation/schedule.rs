//! When each writer and callback of a run acts, in the manner of Oceananigans's schedules: at
//! the multiples of a simulated-time interval, every N fluid steps, or after an interval of
//! wall time. A schedule is a small value that says whether it is due at a [`Clock`] and moves
//! on once it has acted; the simulated-time and step schedules are part of the checkpoint, so a
//! restarted run writes at the same times as the run that went through. (The wall clock is the
//! process's own: a restarted run counts its wall-time intervals from its start.)

use serde::{Deserialize, Serialize};

/// Where a run stands: simulated time (s), fluid steps taken, and wall time (s) since this
/// process began the run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Clock {
    pub time: f64,
    pub step: u64,
    pub wall: f64,
}

/// When a writer or callback acts next.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub enum Schedule {
    /// Never (a writer the case does not ask for).
    #[default]
    Never,
    /// At the multiples n * `interval` of simulated time (s), from `next` on.
    SimulatedTime { interval: f64, next: f64 },
    /// Every `steps` fluid steps, from step `next` on.
    Steps { steps: u64, next: u64 },
    /// Once `interval` seconds of wall time have passed since `last` (s of wall time).
    WallTime { interval: f64, last: f64 },
}

impl Schedule {
    /// At t = 0 and every `interval` seconds of simulated time.
    pub fn simulated_time(interval: f64) -> Schedule {
        Schedule::SimulatedTime {
            interval,
            next: 0.0,
        }
    }

    /// At step 0 and every `steps` fluid steps.
    pub fn steps(steps: u64) -> Schedule {
        Schedule::Steps { steps, next: 0 }
    }

    /// Every `interval` seconds of wall time, the first `interval` after the start.
    pub fn wall_time(interval: f64) -> Schedule {
        Schedule::WallTime {
            interval,
            last: 0.0,
        }
    }

    /// Whether it is due at `clock` (a simulated time within 1e-9 of an interval counts as on
    /// it).
    pub fn is_due(&self, clock: &Clock) -> bool {
        match *self {
            Schedule::Never => false,
            Schedule::SimulatedTime { interval, next } => clock.time >= next - 1e-9 * interval,
            Schedule::Steps { next, .. } => clock.step >= next,
            Schedule::WallTime { interval, last } => clock.wall - last >= interval,
        }
    }

    /// Record that it acted at `clock`: the next multiple of the interval after it, the next
    /// multiple of the step count, or the wall time it acted at.
    pub fn advance(&mut self, clock: &Clock) {
        match self {
            Schedule::Never => {}
            Schedule::SimulatedTime { interval, next } => {
                *next = next_multiple(*interval, clock.time + 1e-9 * *interval);
            }
            Schedule::Steps { steps, next } => *next = (clock.step / *steps + 1) * *steps,
            Schedule::WallTime { last, .. } => *last = clock.wall,
        }
    }

    /// If due at `clock`, record it and return true.
    pub fn take(&mut self, clock: &Clock) -> bool {
        let due = self.is_due(clock);
        if due {
            self.advance(clock);
        }
        due
    }

    /// The simulated time (s) it is next due at, where the run must land a step (infinite for
    /// the other kinds).
    pub fn next_time(&self) -> f64 {
        match *self {
            Schedule::SimulatedTime { next, .. } => next,
            _ => f64::INFINITY,
        }
    }

    /// Whether the step that ends at step count `step`, and on `next_time()` when `lands` is
    /// set, makes it due (for what must be prepared before that step).
    pub fn due_after_step(&self, step: u64, lands: bool) -> bool {
        match *self {
            Schedule::SimulatedTime { .. } => lands,
            Schedule::Steps { next, .. } => step >= next,
            Schedule::Never | Schedule::WallTime { .. } => false,
        }
    }

    /// The schedule a restarted run continues with, where `self` is the one the case now asks
    /// for and `saved` the one in the checkpoint, written at `clock`: the saved one if the case
    /// did not change it (so that the restarted run writes at the times of the run that went
    /// through), else this one from the next of its multiples after `clock` on. A writer the case
    /// no longer asks for is `Never`.
    pub fn continued_from(self, saved: Schedule, clock: &Clock) -> Schedule {
        match (self, saved) {
            (Schedule::Never, _) => Schedule::Never,
            (
                Schedule::SimulatedTime { interval, .. },
                Schedule::SimulatedTime {
                    interval: before, ..
                },
            ) if interval == before => saved,
            (Schedule::Steps { steps, .. }, Schedule::Steps { steps: before, .. })
                if steps == before =>
            {
                saved
            }
            (Schedule::SimulatedTime { interval, .. }, _) => Schedule::SimulatedTime {
                interval,
                next: next_multiple(interval, clock.time + 1e-9 * interval),
            },
            (Schedule::Steps { steps, .. }, _) => Schedule::Steps {
                steps,
                next: (clock.step / steps + 1) * steps,
            },
            (Schedule::WallTime { .. }, _) => self,
        }
    }
}

/// The first multiple `n * interval` (n = 1, 2, ...) above `time`: output times computed this
/// way are the same in every run, however it was split by restarts (a running sum drifts).
pub fn next_multiple(interval: f64, time: f64) -> f64 {
    let mut n = (time / interval).floor().max(0.0) + 1.0;
    while n * interval <= time {
        n += 1.0;
    }
    while n > 1.0 && (n - 1.0) * interval > time {
        n -= 1.0;
    }
    n * interval
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(time: f64, step: u64, wall: f64) -> Clock {
        Clock { time, step, wall }
    }

    #[test]
    fn a_restart_keeps_an_unchanged_schedule_and_starts_a_changed_one_from_its_time() {
        let clock = at(0.15, 30, 7.0);
        let saved = Schedule::SimulatedTime {
            interval: 0.01,
            next: 0.16,
        };
        // Unchanged: the saved schedule, bit for bit, whatever its next time.
        let same = Schedule::simulated_time(0.01).continued_from(saved, &clock);
        assert_eq!(same, saved);
        // A finer interval: its first multiple after the restart time.
        let finer = Schedule::simulated_time(0.002).continued_from(saved, &clock);
        let Schedule::SimulatedTime { interval, next } = finer else {
            panic!("{finer:?}");
        };
        assert_eq!(interval, 0.002);
        assert!((next - 0.152).abs() < 1e-12, "{next}");
        // Steps instead of times, and a writer switched off.
        let steps = Schedule::steps(8).continued_from(saved, &clock);
        assert_eq!(steps, Schedule::Steps { steps: 8, next: 32 });
        assert_eq!(
            Schedule::Never.continued_from(saved, &clock),
            Schedule::Never
        );
        // A writer switched on: from its next multiple, not from t = 0.
        let on = Schedule::simulated_time(0.05).continued_from(Schedule::Never, &clock);
        assert_eq!(
            on,
            Schedule::SimulatedTime {
                interval: 0.05,
                next: 0.2
            }
        );
    }

    #[test]
    fn a_simulated_time_schedule_lands_on_the_multiples_of_its_interval() {
        let mut schedule = Schedule::simulated_time(0.1);
        let mut acted = Vec::new();
        // Steps of 0.03 s: due at the first step on or past each multiple.
        for n in 0..=20 {
            let clock = at(0.03 * n as f64, n, 0.0);
            if schedule.take(&clock) {
                acted.push(n);
            }
        }
        assert_eq!(acted, vec![0, 4, 7, 10, 14, 17, 20]);
        // Within 1e-9 of the interval counts as on it.
        let mut schedule = Schedule::simulated_time(0.1);
        schedule.advance(&at(0.0, 0, 0.0));
        assert!(schedule.is_due(&at(0.1 - 1e-12, 1, 0.0)));
        assert_eq!(schedule.next_time(), 0.1);
    }

    #[test]
    fn a_step_schedule_acts_every_n_steps_and_a_wall_schedule_after_its_interval() {
        let mut steps = Schedule::steps(3);
        let acted: Vec<u64> = (0..10).filter(|&n| steps.take(&at(0.0, n, 0.0))).collect();
        assert_eq!(acted, vec![0, 3, 6, 9]);
        assert!(steps.due_after_step(12, false));
        assert!(!steps.due_after_step(11, true));
        let mut wall = Schedule::wall_time(60.0);
        assert!(!wall.take(&at(0.0, 0, 59.0)));
        assert!(wall.take(&at(0.0, 0, 61.0)));
        assert!(!wall.take(&at(0.0, 0, 120.0)));
        assert!(wall.take(&at(0.0, 0, 121.0)));
        assert!(!Schedule::Never.is_due(&at(1e9, u64::MAX, 1e9)));
    }

    #[test]
    fn next_multiple_is_the_first_multiple_above() {
        assert_eq!(next_multiple(0.1, 0.0), 0.1);
        assert_eq!(next_multiple(0.5, 1.0), 1.5);
        assert_eq!(next_multiple(0.5, 1.2), 1.5);
        assert!((next_multiple(0.01, 0.3) - 0.31).abs() < 1e-15);
    }
}
