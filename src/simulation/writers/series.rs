//! `series.csv`: one row per output time of the flow's, the grains' and the sediment's numbers
//! (docs/outputs.md), and the sediment samples the run summary averages.

use serde::{Deserialize, Serialize};

use crate::diagnostics::column_balance::{ColumnState, SedimentRow, sediment_row};
use crate::diagnostics::summary::SedimentSample;
use crate::diagnostics::{self, measured_current};
use crate::forcing::CurrentControl;
use crate::output::{Column, CsvSeries};

use super::super::schedule::Schedule;
use super::{OutputWriter, RunError, WriteContext, WriterSetup, io_error};
use crate::case::schema::Writer;

/// The writer of `series.csv`.
#[derive(Clone, Serialize, Deserialize)]
pub(in crate::simulation) struct SeriesWriter {
    series: CsvSeries,
    /// Whether the forcing has a free stream (its column `u_free_stream`).
    has_free_stream: bool,
    /// Column state of the last output, for the momentum-balance bed shear stress.
    column: ColumnState,
    /// The sediment diagnostics of every row, for the run summary.
    pub sediment_samples: Vec<SedimentSample>,
    schedule: Schedule,
}

impl SeriesWriter {
    pub fn new(schedule: Schedule, has_free_stream: bool) -> SeriesWriter {
        SeriesWriter {
            series: CsvSeries::default(),
            has_free_stream,
            column: ColumnState::default(),
            sediment_samples: Vec::new(),
            schedule,
        }
    }

    /// The grains' and the sediment's columns of a row, with its sample recorded for the
    /// summary and the sheet's levels for the period integrals.
    fn grain_columns(&mut self, context: &mut WriteContext) -> Vec<Column> {
        let model = context.model;
        let Some(dem) = &model.dem else {
            return Vec::new();
        };
        let fluid = &model.fluid;
        let statistics = dem.statistics;
        let mobile = dem.particles.mobile_count().max(1) as f64;
        let mean = dem.particles.mean_mobile_velocity();
        let sediment = sediment_row(
            fluid,
            dem,
            model.coupling.as_ref(),
            &model.body_force,
            model.current.as_ref().map_or(0.0, CurrentControl::impulse),
            &mut self.column,
        );
        if let Some(integrals) = context.period_integrals.as_deref_mut() {
            integrals.observe_levels(sediment.thickness, sediment.erosion_depth);
        }
        self.sediment_samples.push(SedimentSample {
            time: fluid.time,
            transport: sediment.transport,
            shields: sediment.shields,
            thickness: sediment.thickness,
            erosion: sediment.erosion_depth,
        });
        let contacts = statistics.pair_contacts + statistics.wall_contacts;
        let mut columns = sediment.columns().to_vec();
        columns.extend([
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
        if dem.sleep.is_some() {
            let asleep = dem.particles.asleep_count() as f64 / mobile;
            columns.push(Column::new("asleep", "-", asleep));
        }
        columns
    }
}

impl OutputWriter for SeriesWriter {
    fn from_setup(setup: &WriterSetup) -> Option<SeriesWriter> {
        let schedule = setup.schedule(Writer::Series, setup.plan.every);
        Some(SeriesWriter::new(schedule, setup.has_free_stream))
    }

    fn schedule(&self) -> &Schedule {
        &self.schedule
    }

    fn schedule_mut(&mut self) -> &mut Schedule {
        &mut self.schedule
    }

    /// One row of `series.csv`.
    fn write(&mut self, context: &mut WriteContext) -> Result<(), RunError> {
        let model = context.model;
        let fluid = &model.fluid;
        let (time, dt) = (fluid.time, context.dt);
        let mut row = vec![
            Column::new("time", "s", time),
            Column::new("step", "-", fluid.steps as f64),
            Column::new("dt", "s", dt),
            Column::new("u_mean", "m/s", diagnostics::mean_velocity(fluid)),
        ];
        if self.has_free_stream {
            let free_stream = model.body_force.free_stream(time).unwrap_or(f64::NAN);
            row.push(Column::new("u_free_stream", "m/s", free_stream));
        }
        if let Some(control) = &model.current {
            let acceleration = self.column.current_acceleration(time, control.impulse());
            row.extend([
                Column::new(
                    "u_current",
                    "m/s",
                    measured_current(fluid, &model.body_force),
                ),
                Column::new("a_current", "m/s^2", acceleration),
            ]);
        }
        row.extend(self.grain_columns(context));
        row.extend([
            Column::new("max_divergence", "1/s", fluid.max_divergence()),
            Column::new("kinetic_energy", "J", diagnostics::kinetic_energy(fluid)),
            Column::new("convergence_rate", "m/s", context.convergence_rate),
            Column::new("tau_bottom", "Pa", diagnostics::bottom_shear_stress(fluid)),
            Column::new("cfl", "-", fluid.max_advective_rate() * dt),
            Column::new(
                "pressure_iterations",
                "-",
                fluid.last_solve.iterations as f64,
            ),
            Column::new("wall_time", "s", context.wall),
        ]);
        self.series
            .append(&context.directory.join("series.csv"), &row)
            .map_err(|error| io_error("series.csv", error))
    }
}

impl SedimentRow {
    /// The sediment's columns of a `series.csv` row.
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
