//! The simulation's outputs: the writers on a schedule after each step (`writers/`), the rows
//! of `periods.csv` as the forcing's periods end, and at the end the final particles, the
//! summary and the figures. Every file is written atomically (`output::write_atomic`).

use std::path::Path;

use crate::case::schema::Writer;
use crate::communicator::Communicator;
use crate::diagnostics::summary::{FlowSummary, FreeStream, Summary};
use crate::diagnostics::{self, sediment};
use crate::forcing::{CurrentControl, Forcing};
use crate::formulae::Sediment;
use crate::output::{Column, CsvSeries, write_atomic};
use crate::particles::bed;

use super::schedule::Clock;
use super::writers::WriteContext;
use super::{RunError, Simulation};
use crate::diagnostics::column_balance::{
    mobile_diameter_percentile, mobile_grain_size_and_density, transport_scale,
};

impl Simulation {
    /// Book the step into the period integrals; a completed period goes to `periods.csv`.
    pub(super) fn integrate_period(
        &mut self,
        dt: f64,
        comm: &dyn Communicator,
    ) -> Result<(), RunError> {
        let (Some(integrals), Some(dem)) = (&mut self.period_integrals, &self.model.dem) else {
            return Ok(());
        };
        let grid = self.model.fluid.whole_grid();
        let mut transport = [sediment::transport_rate(
            &dem.particles,
            grid.size[0] * grid.size[1],
        )];
        comm.sum(&mut transport);
        let [transport] = transport;
        let time = self.model.fluid.time;
        let free_stream = self
            .model
            .body_force
            .free_stream(time - 0.5 * dt)
            .unwrap_or(0.0);
        let Some(summary) = integrals.step(time, dt, transport, free_stream) else {
            return Ok(());
        };
        self.period_summaries.push(summary);
        if let Some(writers) = &mut self.writers {
            let scale = transport_scale(&self.model.fluid, dem);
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

    /// The files written once at the end: the final particles, the summary and the plots.
    pub(super) fn write_final_outputs(&self, cost: &RunCost) -> Result<(), RunError> {
        if let (Some(dem), Some(writers)) = (&self.model.dem, &self.writers) {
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
    /// with mobile grains, the flow summary without (a fluid alone, or through a bed of fixed
    /// grains, has no transport to summarise).
    pub(super) fn write_summary(&self, cost: &RunCost) -> Result<(), RunError> {
        let Some(writers) = &self.writers else {
            return Ok(());
        };
        let mobile = self
            .model
            .dem
            .as_ref()
            .filter(|dem| dem.particles.mobile_count() > 0);
        let Some(dem) = mobile else {
            let model = &self.model.fluid;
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
                step_bounds: cost.step_bounds.clone(),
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
            fluid_density: self.model.fluid.parameters.density,
            kinematic_viscosity: self.model.fluid.parameters.kinematic_viscosity(),
            gravity: dem.gravity[2].abs(),
        };
        let free_stream = free_stream(&self.model.body_force.forcing, self.model.current.as_ref());
        let mut summary = Summary::new(
            sediment,
            writers
                .series()
                .map_or(&[][..], |series| &series.sediment_samples),
            &self.period_summaries,
            writers.plan.spin_up_periods,
            free_stream,
            wall_seconds,
            dem_steps as f64 * particles.len() as f64 / wall_seconds.max(1e-9),
        );
        summary.phase_seconds = cost.phases.clone();
        summary.step_bounds = cost.step_bounds.clone();
        let directory = &writers.plan.directory;
        if let Some(lag) = writers.phase_averages().map(|w| &w.concentration_lag) {
            let mut table = CsvSeries::default();
            let path = directory.join("phase_lags.csv");
            for (k, (mean, lag)) in lag.lags().into_iter().enumerate() {
                let row = [
                    Column::new("z", "m", self.model.fluid.grid.z_centre(k + 1)),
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

    /// Write the outputs that are due at the current time, each writer on its own schedule.
    pub(super) fn write_outputs(
        &mut self,
        dt: f64,
        convergence_rate: f64,
        wall: f64,
    ) -> Result<(), RunError> {
        let clock = Clock {
            time: self.model.time(),
            step: self.model.fluid.steps,
            wall,
        };
        let Some(writers) = &mut self.writers else {
            return Ok(());
        };
        let directory = writers.plan.directory.clone();
        let mut context = WriteContext {
            model: &self.model,
            directory: &directory,
            dt,
            convergence_rate,
            wall,
            period_integrals: self.period_integrals.as_mut(),
        };
        writers.write_due(&clock, &mut context)
    }
}

/// The periodic free stream the wave formulae of the summary are evaluated on: the forcing's
/// harmonics plus the held current's target as the mean (zero without `forcing.current`);
/// None for a forcing that is not periodic.
fn free_stream(forcing: &Forcing, current: Option<&CurrentControl>) -> Option<FreeStream> {
    let mean = current.map_or(0.0, |control| control.target);
    match *forcing {
        Forcing::Sinusoidal {
            amplitude, period, ..
        } => Some(FreeStream {
            mean,
            u1: amplitude,
            u2: 0.0,
            period,
        }),
        Forcing::Stokes2 { u1, u2, period, .. } => Some(FreeStream {
            mean,
            u1,
            u2,
            period,
        }),
        _ => None,
    }
}

/// What a run cost, for its summary.
pub(super) struct RunCost {
    pub(super) wall_seconds: f64,
    pub(super) fluid_steps: u64,
    pub(super) dem_steps: u64,
    /// Wall time by phase (s), as `PhaseTimes::since` names them.
    pub(super) phases: Vec<(&'static str, f64)>,
    /// Fluid steps by the bound that set their length, as `StepBoundCounts::since` names them.
    pub(super) step_bounds: Vec<(&'static str, u64)>,
}

/// Writes `summary.md` and `summary.json` into `directory`.
fn write_summary_files(directory: &Path, markdown: String, json: String) -> Result<(), RunError> {
    for (name, text) in [("summary.md", markdown), ("summary.json", json)] {
        write_atomic(&directory.join(name), text.as_bytes())
            .map_err(|error| RunError::Output(format!("cannot write {name}: {error}")))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::formulae::oscillatory::{WaveCycle, ribberink_wave};
    use crate::formulae::threshold;

    /// A sine with a held current of 0.23 m/s (Dohmen-Janssen et al.'s E2) is evaluated as that
    /// sine about a mean of 0.23 m/s: the quasi-steady formula then carries sand with the
    /// current, where on the bare sine its net transport vanishes (up to the cycle's sampling).
    #[test]
    fn the_summary_free_stream_carries_the_held_current() {
        let forcing = Forcing::Stokes2 {
            u1: 1.47,
            u2: 0.0,
            period: 7.2,
            phase: -90.0,
        };
        let current = CurrentControl::new(0.23, 1.0);
        let stream = free_stream(&forcing, Some(&current)).unwrap();
        assert_eq!(
            (stream.mean, stream.u1, stream.u2, stream.period),
            (0.23, 1.47, 0.0, 7.2)
        );
        assert_eq!(free_stream(&forcing, None).unwrap().mean, 0.0);
        assert!(free_stream(&Forcing::None, Some(&current)).is_none());
        let sediment = Sediment {
            d50: 2.1e-4,
            d90: 2.1e-4,
            grain_density: 2650.0,
            fluid_density: 1000.0,
            kinematic_viscosity: 1e-6,
            gravity: 9.81,
        };
        let critical = threshold::critical_shields(&sediment);
        let net = |mean: f64| {
            let cycle = WaveCycle::stokes2(mean, 1.47, 0.0, 7.2, 2000);
            ribberink_wave(&sediment, &cycle, critical)
        };
        let (with_current, bare) = (net(stream.mean), net(0.0));
        assert!(with_current > 0.1, "{with_current}");
        assert!(bare.abs() < 1e-6 * with_current, "{bare}");
    }
}
