//! `phase_averages.nc`: the profiles of `profiles.nc` averaged in bins of the forcing's phase
//! after the spin-up, and the lag of the concentration behind the free stream at each height
//! (`phase_lags.csv`, written with the summary), under a periodic forcing with grains.

use serde::{Deserialize, Serialize};

use crate::diagnostics::phase::{ConcentrationLag, PhaseAverager};
use crate::output::netcdf::{self, ProfileVariable};

use super::super::schedule::Schedule;
use super::profiles::{continued, heights, profile_rows};
use super::{OutputWriter, RunError, WriteContext, WriterSetup, io_error};
use crate::case::schema::Writer;

/// The writer of `phase_averages.nc`, on the schedule of the profiles.
#[derive(Clone, Serialize, Deserialize)]
pub(in crate::simulation) struct PhaseAverageWriter {
    averager: PhaseAverager,
    /// The lag of c(z) behind the free stream, for `phase_lags.csv`.
    pub concentration_lag: ConcentrationLag,
    schedule: Schedule,
}

impl PhaseAverageWriter {
    /// Averages in `bins` bins of the forcing's `period` (s) from `start` (s) on.
    pub fn new(schedule: Schedule, period: f64, bins: usize, start: f64) -> PhaseAverageWriter {
        let averager = PhaseAverager::new(period, bins, start);
        PhaseAverageWriter {
            concentration_lag: ConcentrationLag::new(averager.period, averager.start),
            averager,
            schedule,
        }
    }
}

impl OutputWriter for PhaseAverageWriter {
    /// Under a periodic forcing with grains only, on the schedule of the profiles.
    fn from_setup(setup: &WriterSetup) -> Option<PhaseAverageWriter> {
        let plan = setup.plan;
        setup.period.map(|period| {
            PhaseAverageWriter::new(
                setup.schedule(Writer::Profiles, plan.every),
                period,
                plan.phase_bins,
                plan.spin_up_periods * period,
            )
        })
    }

    fn schedule(&self) -> &Schedule {
        &self.schedule
    }

    fn schedule_mut(&mut self) -> &mut Schedule {
        &mut self.schedule
    }

    /// The present profiles into their phase's bin and the concentration's lag, then
    /// `phase_averages.nc` rewritten.
    fn write(&mut self, context: &mut WriteContext) -> Result<(), RunError> {
        let model = context.model;
        let fluid = &model.fluid;
        let time = fluid.time;
        let latest = continued(
            profile_rows(fluid, model.dem.as_ref()),
            self.averager.variables(),
        );
        let values: Vec<&[f64]> = latest
            .iter()
            .map(|profile| profile.values.as_slice())
            .collect();
        self.averager.add(time, &values);
        if let Some(concentration) = latest.iter().find(|profile| profile.name == "c") {
            let free_stream = model.body_force.free_stream(time).unwrap_or(0.0);
            self.concentration_lag
                .add(time, &concentration.values, free_stream);
        }
        let heights = heights(fluid);
        let averages = self.averager.averages(latest.len(), heights.len());
        let variables: Vec<ProfileVariable> = latest
            .iter()
            .zip(averages)
            .map(|(profile, rows)| ProfileVariable {
                name: profile.name.to_string(),
                units: profile.units.to_string(),
                long_name: format!("phase-averaged {}", profile.long_name),
                rows,
            })
            .collect();
        let phases = self.averager.phases();
        let axis = netcdf::Axis {
            name: "phase",
            units: "degree",
            long_name: "phase of the forcing period (bin centre)",
            values: &phases,
        };
        netcdf::write_on(
            &context.directory.join("phase_averages.nc"),
            "sheetflow phase-averaged profiles",
            &axis,
            &heights,
            &variables,
        )
        .map_err(|error| io_error("phase_averages.nc", error))
    }
}
