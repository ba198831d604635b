//! `profiles.nc`: the plane-averaged profiles of the fluid and the grains at every output time,
//! rewritten whole (NetCDF-3, read by any NetCDF reader).

use serde::{Deserialize, Serialize};

use crate::diagnostics::{self, sediment};
use crate::fluid::FluidModel;
use crate::output::netcdf::{self, ProfileVariable};
use crate::particles::DemModel;

use super::super::schedule::Schedule;
use super::{OutputWriter, RunError, WriteContext, WriterSetup, io_error};
use crate::case::schema::Writer;

/// Names, units and descriptions of the variables of `profiles.nc`, in writing order: the
/// first three always; `u_s`, `flux` and `temperature` with particles.
pub(super) const PROFILE_VARIABLES: [(&str, &str, &str); 6] = [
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

/// The present profile of each variable of [`PROFILE_VARIABLES`] (one value per layer).
pub(super) fn profile_rows(fluid: &FluidModel, dem: Option<&DemModel>) -> Vec<Vec<f64>> {
    let mut rows = vec![
        diagnostics::velocity_profile(fluid),
        diagnostics::profile(fluid, &fluid.pressure),
    ];
    match dem {
        Some(dem) => {
            let grains = sediment::grain_profiles(&fluid.grid, &dem.particles);
            rows.extend([
                grains.concentration,
                grains.velocity,
                grains.flux,
                grains.temperature,
            ]);
        }
        None => rows.push(diagnostics::solid_fraction_profile(fluid)),
    }
    rows
}

/// The heights of the layers' centres (m).
pub(super) fn heights(fluid: &FluidModel) -> Vec<f64> {
    (1..=fluid.grid.n[2])
        .map(|k| fluid.grid.z_centre(k))
        .collect()
}

/// The writer of `profiles.nc`.
#[derive(Clone, Serialize, Deserialize)]
pub(in crate::simulation) struct ProfilesWriter {
    times: Vec<f64>,
    /// Rows (one per output time) of each profile variable, in the order of
    /// [`PROFILE_VARIABLES`].
    rows: Vec<Vec<Vec<f64>>>,
    schedule: Schedule,
}

impl ProfilesWriter {
    pub fn new(schedule: Schedule) -> ProfilesWriter {
        ProfilesWriter {
            times: Vec::new(),
            rows: Vec::new(),
            schedule,
        }
    }
}

impl OutputWriter for ProfilesWriter {
    fn from_setup(setup: &WriterSetup) -> Option<ProfilesWriter> {
        Some(ProfilesWriter::new(
            setup.schedule(Writer::Profiles, setup.plan.every),
        ))
    }

    fn schedule(&self) -> &Schedule {
        &self.schedule
    }

    fn schedule_mut(&mut self) -> &mut Schedule {
        &mut self.schedule
    }

    /// `profiles.nc` with the present profiles appended.
    fn write(&mut self, context: &mut WriteContext) -> Result<(), RunError> {
        let fluid = &context.model.fluid;
        self.times.push(fluid.time);
        let rows = profile_rows(fluid, context.model.dem.as_ref());
        self.rows.resize(rows.len(), Vec::new());
        for (variable, row) in self.rows.iter_mut().zip(rows) {
            variable.push(row);
        }
        let variables: Vec<ProfileVariable> = PROFILE_VARIABLES
            .iter()
            .zip(&self.rows)
            .map(|((name, units, long_name), rows)| ProfileVariable {
                name: name.to_string(),
                units: units.to_string(),
                long_name: long_name.to_string(),
                rows: rows.clone(),
            })
            .collect();
        netcdf::write(
            &context.directory.join("profiles.nc"),
            "sheetflow plane-averaged profiles",
            &self.times,
            &heights(fluid),
            &variables,
        )
        .map_err(|error| io_error("profiles.nc", error))
    }
}
