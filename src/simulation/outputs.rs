//! The simulation's output writers: `series.csv` (with the sediment diagnostics),
//! `profiles.nc`, the VTK frames, `periods.csv`, and at the end the final particles, the
//! summary and the figures. Every file is written atomically (`output::write_atomic`).

use std::path::Path;

use crate::case::schema::Writer;
use crate::communicator::Communicator;
use crate::diagnostics::summary::{FlowSummary, FreeStream, SedimentSample, Summary};
use crate::diagnostics::{self, sediment};
use crate::fluid::FluidModel;
use crate::forcing::{CurrentControl, Forcing};
use crate::formulae::Sediment;
use crate::output::netcdf::{self, ProfileVariable};
use crate::output::vtk::{self, CellArray};
use crate::output::{Column, CsvSeries, write_atomic};
use crate::particles::DemModel;
use crate::particles::bed;

use super::schedule::Clock;
use super::{RunError, Simulation};
use crate::diagnostics::column_balance::{
    SedimentRow, mobile_diameter_percentile, mobile_grain_size_and_density, sediment_row,
    transport_scale,
};
use crate::diagnostics::measured_current;

/// The error of a file that could not be written.
fn io_error(what: &str, error: std::io::Error) -> RunError {
    RunError::Output(format!("cannot write {what}: {error}"))
}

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

    /// Write the outputs that are due at the current time: the series row, the profiles and
    /// the VTK frames, each on its own schedule.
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
        let series = writers.series_schedule.take(&clock);
        let profiles = writers.profiles_schedule.take(&clock);
        let vtk_due = writers.vtk_schedule.take(&clock);
        if series {
            self.write_series_row(dt, convergence_rate, wall)?;
        }
        if profiles {
            self.write_profiles()?;
        }
        if vtk_due {
            self.write_vtk_frame()?;
        }
        Ok(())
    }

    /// One row of `series.csv` (and the sediment samples the summary averages).
    fn write_series_row(
        &mut self,
        dt: f64,
        convergence_rate: f64,
        wall: f64,
    ) -> Result<(), RunError> {
        let model = &self.model.fluid;
        let time = model.time;
        let writers = self.writers.as_mut().expect("outputs need writers");
        let directory = writers.plan.directory.clone();
        let mut row = vec![
            Column::new("time", "s", time),
            Column::new("step", "-", model.steps as f64),
            Column::new("dt", "s", dt),
            Column::new("u_mean", "m/s", diagnostics::mean_velocity(model)),
        ];
        if writers.has_free_stream {
            let free_stream = self.model.body_force.free_stream(time).unwrap_or(f64::NAN);
            row.push(Column::new("u_free_stream", "m/s", free_stream));
        }
        if let Some(control) = &self.model.current {
            let acceleration = writers.column.current_acceleration(time, control.impulse());
            row.extend([
                Column::new(
                    "u_current",
                    "m/s",
                    measured_current(model, &self.model.body_force),
                ),
                Column::new("a_current", "m/s^2", acceleration),
            ]);
        }
        if let Some(dem) = &self.model.dem {
            let statistics = dem.statistics;
            let mobile = dem.particles.mobile_count().max(1) as f64;
            let mean = dem.particles.mean_mobile_velocity();
            let sediment = sediment_row(
                model,
                dem,
                self.model.coupling.as_ref(),
                &self.model.body_force,
                self.model
                    .current
                    .as_ref()
                    .map_or(0.0, CurrentControl::impulse),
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
        Ok(())
    }

    /// `profiles.nc` with the current profiles appended, and `phase_averages.nc`.
    fn write_profiles(&mut self) -> Result<(), RunError> {
        let model = &self.model.fluid;
        let time = model.time;
        let writers = self.writers.as_mut().expect("outputs need writers");
        let directory = writers.plan.directory.clone();
        writers.profile_times.push(time);
        let mut rows = vec![
            diagnostics::velocity_profile(model),
            diagnostics::profile(model, &model.pressure),
        ];
        match &self.model.dem {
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
        netcdf::write(
            &directory.join("profiles.nc"),
            "sheetflow plane-averaged profiles",
            &writers.profile_times,
            &heights,
            &variables,
        )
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
                let free_stream = self.model.body_force.free_stream(time).unwrap_or(0.0);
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
            netcdf::write_on(
                &directory.join("phase_averages.nc"),
                "sheetflow phase-averaged profiles",
                &axis,
                &heights,
                &variables,
            )
            .map_err(|error| io_error("phase_averages.nc", error))?;
        }
        Ok(())
    }

    /// The VTK frames of the fluid and the grains, and their collections.
    fn write_vtk_frame(&mut self) -> Result<(), RunError> {
        let model = &self.model.fluid;
        let time = model.time;
        let writers = self.writers.as_mut().expect("outputs need writers");
        let directory = writers.plan.directory.clone();
        let vtk_directory = directory.join("vtk");
        std::fs::create_dir_all(&vtk_directory).map_err(|error| io_error("vtk/", error))?;
        let name = format!("fluid_{:06}.vti", writers.vtk_entries.len());
        let bytes = fluid_image(model);
        write_atomic(&vtk_directory.join(&name), &bytes).map_err(|error| io_error(&name, error))?;
        writers.vtk_entries.push((time, name));
        if let Some(dem) = &self.model.dem {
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
        Ok(())
    }
}

/// sqrt((s - 1) g D50^3) of the mobile grains (m^2/s): q_s = Phi times this.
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
}

/// Writes `summary.md` and `summary.json` into `directory`.
fn write_summary_files(directory: &Path, markdown: String, json: String) -> Result<(), RunError> {
    for (name, text) in [("summary.md", markdown), ("summary.json", json)] {
        write_atomic(&directory.join(name), text.as_bytes())
            .map_err(|error| RunError::Output(format!("cannot write {name}: {error}")))?;
    }
    Ok(())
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
