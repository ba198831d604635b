//! `profiles.nc`: the plane-averaged profiles of the fluid and the grains at every output time,
//! rewritten whole (NetCDF-3, read by any NetCDF reader).

use serde::{Deserialize, Serialize};

use crate::diagnostics::{self, sediment};
use crate::fluid::FluidModel;
use crate::fluid::turbulence::Turbulence;
use crate::fluid::turbulence::k_epsilon::KEpsilonColumn;
use crate::output::netcdf::{self, ProfileVariable};
use crate::particles::DemModel;

use super::super::schedule::Schedule;
use super::{OutputWriter, RunError, WriteContext, WriterSetup, io_error};
use crate::case::schema::Writer;

/// One plane-averaged profile of `profiles.nc`: its variable's name, units and description,
/// and one value per layer.
pub(super) struct Profile {
    pub name: &'static str,
    pub units: &'static str,
    pub long_name: &'static str,
    pub values: Vec<f64>,
}

/// The present profiles, in writing order: `u`, `p` and `c` always; `u_s`, `flux` and
/// `temperature` with particles; `nu_t` always; `k`, `epsilon` and the k budget under the k–ε
/// column closure; the contact stresses with particles.
pub(super) fn profile_rows(fluid: &FluidModel, dem: Option<&DemModel>) -> Vec<Profile> {
    let profile = |name, units, long_name, values| Profile {
        name,
        units,
        long_name,
        values,
    };
    let mut rows = vec![
        profile(
            "u",
            "m s-1",
            "plane-averaged fluid x-velocity",
            diagnostics::velocity_profile(fluid),
        ),
        profile(
            "p",
            "Pa",
            "plane-averaged dynamic pressure p - p_hydrostatic",
            diagnostics::profile(fluid, &fluid.pressure),
        ),
    ];
    let concentration = "plane-averaged solid volume fraction";
    match dem {
        Some(dem) => {
            let grains = sediment::grain_profiles(&fluid.grid, &dem.particles);
            rows.extend([
                profile("c", "1", concentration, grains.concentration),
                profile(
                    "u_s",
                    "m s-1",
                    "plane-averaged particle x-velocity (volume-weighted)",
                    grains.velocity,
                ),
                profile(
                    "flux",
                    "m s-1",
                    "sediment flux density c * u_s",
                    grains.flux,
                ),
                profile(
                    "temperature",
                    "m2 s-2",
                    "granular temperature (velocity variance / 3)",
                    grains.temperature,
                ),
            ]);
        }
        None => rows.push(profile(
            "c",
            "1",
            concentration,
            diagnostics::solid_fraction_profile(fluid),
        )),
    }
    rows.push(profile(
        "nu_t",
        "m2 s-1",
        "plane-averaged eddy viscosity of the turbulence closure",
        diagnostics::profile(fluid, &fluid.eddy_viscosity),
    ));
    if fluid.parameters.turbulence == Turbulence::KEpsilon {
        // The closure's state exists from its first step on; NaN at the start.
        let column = fluid.turbulence_column.as_ref();
        let state = |field: fn(&KEpsilonColumn) -> &Vec<f64>| {
            column.map_or_else(|| vec![f64::NAN; fluid.grid.n[2]], |c| field(c).clone())
        };
        rows.extend([
            profile(
                "k",
                "m2 s-2",
                "turbulent kinetic energy of the k-epsilon column closure (NaN at the start)",
                state(|column| &column.k),
            ),
            profile(
                "epsilon",
                "m2 s-3",
                "dissipation rate of the k-epsilon column closure (NaN at the start)",
                state(|column| &column.dissipation),
            ),
        ]);
        rows.extend(budget_rows(fluid));
    }
    if let Some(dem) = dem {
        rows.extend(contact_stress_rows(fluid, dem));
    }
    rows
}

/// The grains' contact stress on the planes through the layers' centres
/// (`DemModel::contact_stress`): `contact_shear_stress` and `contact_normal_stress`, after every
/// other profile so that a writer restored from an older checkpoint keeps its variables.
fn contact_stress_rows(fluid: &FluidModel, dem: &DemModel) -> Vec<Profile> {
    let stress = dem.contact_stress(&heights(fluid));
    vec![
        Profile {
            name: "contact_shear_stress",
            units: "Pa",
            long_name: "x shear stress the grains above the plane exert on those below through their contacts",
            values: stress.shear,
        },
        Profile {
            name: "contact_normal_stress",
            units: "Pa",
            long_name: "normal stress across the plane through the grains' contacts, compressive positive",
            values: stress.normal,
        },
    ]
}

/// The k equation's budget of the k–ε column closure (`FluidModel::turbulence_budget`), NaN at
/// the start:
/// `k_production`, `k_drag_damping`, `k_buoyancy` and `k_transport` (with `epsilon`, the terms
/// whose sum is dk/dt).
fn budget_rows(fluid: &FluidModel) -> Vec<Profile> {
    let [production, drag_damping, buoyancy, transport] = match fluid.turbulence_budget() {
        Some(budget) => [
            budget.production,
            budget.drag_damping,
            budget.buoyancy,
            budget.transport,
        ],
        None => std::array::from_fn(|_| vec![f64::NAN; fluid.grid.n[2]]),
    };
    let profile = |name, long_name, values| Profile {
        name,
        units: "m2 s-3",
        long_name,
        values,
    };
    vec![
        profile(
            "k_production",
            "shear production of k, nu_t (dU/dz)^2 (NaN at the start)",
            production,
        ),
        profile(
            "k_drag_damping",
            "the grains' drag damping of k, 2 (1 - t_mf) Gamma k, a sink (NaN at the start)",
            drag_damping,
        ),
        profile(
            "k_buoyancy",
            "buoyancy term of k under a stable stratification of grains (NaN at the start)",
            buoyancy,
        ),
        profile(
            "k_transport",
            "turbulent and viscous transport of k, d/dz[(nu + nu_t/sigma_k) dk/dz] (NaN at the \
             start)",
            transport,
        ),
    ]
}

/// The profiles a writer continues: all of `latest`, or, for a writer restored from a
/// checkpoint of a program that wrote fewer (the k budget came on 2026-12-25, at the end of the
/// list), the ones its files already have, so that every variable keeps a row at every time.
pub(super) fn continued(mut latest: Vec<Profile>, written: usize) -> Vec<Profile> {
    if written > 0 {
        latest.truncate(written);
    }
    latest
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
    /// [`profile_rows`].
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
        let latest = continued(
            profile_rows(fluid, context.model.dem.as_ref()),
            self.rows.len(),
        );
        self.rows.resize(latest.len(), Vec::new());
        let variables: Vec<ProfileVariable> = latest
            .into_iter()
            .zip(&mut self.rows)
            .map(|(profile, rows)| {
                rows.push(profile.values);
                ProfileVariable {
                    name: profile.name.to_string(),
                    units: profile.units.to_string(),
                    long_name: profile.long_name.to_string(),
                    rows: rows.clone(),
                }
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

#[cfg(test)]
mod tests {
    use super::*;

    fn named(names: &[&'static str]) -> Vec<Profile> {
        names
            .iter()
            .map(|name| Profile {
                name,
                units: "1",
                long_name: "",
                values: vec![0.0],
            })
            .collect()
    }

    /// A fresh writer takes every profile; one restored with fewer written variables (a
    /// checkpoint from before the k budget) keeps those, in their order.
    #[test]
    fn a_continued_writer_keeps_the_variables_its_files_began_with() {
        let latest = || named(&["u", "k", "epsilon", "k_production", "k_transport"]);
        let names = |profiles: Vec<Profile>| -> Vec<&str> {
            profiles.into_iter().map(|profile| profile.name).collect()
        };
        assert_eq!(names(continued(latest(), 0)).len(), 5);
        assert_eq!(names(continued(latest(), 3)), ["u", "k", "epsilon"]);
        assert_eq!(names(continued(latest(), 5)).len(), 5);
    }
}
