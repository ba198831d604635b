//! `vtk/`: a VTK image of the fluid (`fluid_NNNNNN.vti`: u, p, eps, nu_t at the cell centres)
//! and the grains as points (`particles_NNNNNN.vtu`) at every frame, with their collections
//! (`fluid.pvd`, `particles.pvd`) for ParaView.

use serde::{Deserialize, Serialize};

use crate::fluid::FluidModel;
use crate::output::vtk::{self, CellArray};
use crate::output::write_atomic;
use crate::particles::DemModel;

use super::super::schedule::Schedule;
use super::{OutputWriter, RunError, WriteContext, WriterSetup, io_error};
use crate::case::schema::Writer;

/// The writer of the VTK frames.
#[derive(Clone, Serialize, Deserialize)]
pub(in crate::simulation) struct VtkWriter {
    /// (time, file name) of every frame of the fluid and of the grains.
    fluid_frames: Vec<(f64, String)>,
    particle_frames: Vec<(f64, String)>,
    schedule: Schedule,
}

impl VtkWriter {
    pub fn new(schedule: Schedule) -> VtkWriter {
        VtkWriter {
            fluid_frames: Vec::new(),
            particle_frames: Vec::new(),
            schedule,
        }
    }
}

impl OutputWriter for VtkWriter {
    fn from_setup(setup: &WriterSetup) -> Option<VtkWriter> {
        Some(VtkWriter::new(
            setup.schedule(Writer::Vtk, setup.plan.vtk_every),
        ))
    }

    fn schedule(&self) -> &Schedule {
        &self.schedule
    }

    fn schedule_mut(&mut self) -> &mut Schedule {
        &mut self.schedule
    }

    /// The frames of the fluid and the grains, and their collections.
    fn write(&mut self, context: &mut WriteContext) -> Result<(), RunError> {
        let fluid = &context.model.fluid;
        let time = fluid.time;
        let vtk_directory = context.directory.join("vtk");
        std::fs::create_dir_all(&vtk_directory).map_err(|error| io_error("vtk/", error))?;
        let name = format!("fluid_{:06}.vti", self.fluid_frames.len());
        let bytes = fluid_image(fluid);
        write_atomic(&vtk_directory.join(&name), &bytes).map_err(|error| io_error(&name, error))?;
        self.fluid_frames.push((time, name));
        if let Some(dem) = &context.model.dem {
            let name = format!("particles_{:06}.vtu", self.particle_frames.len());
            write_atomic(&vtk_directory.join(&name), &particle_points(dem))
                .map_err(|error| io_error(&name, error))?;
            self.particle_frames.push((time, name));
            write_atomic(
                &vtk_directory.join("particles.pvd"),
                &vtk::encode_collection(&self.particle_frames),
            )
            .map_err(|error| io_error("particles.pvd", error))?;
        }
        write_atomic(
            &vtk_directory.join("fluid.pvd"),
            &vtk::encode_collection(&self.fluid_frames),
        )
        .map_err(|error| io_error("fluid.pvd", error))
    }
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
