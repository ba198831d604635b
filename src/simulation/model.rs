//! The coupled model: the fluid, the grains, their coupling and the forcing, and one step of
//! all of them together, `CoupledModel::step(dt)` (Oceananigans' `Model`: state and physics,
//! no clock policy, no guards, no files). The `Simulation` around it chooses the steps, checks
//! them and writes the outputs.
//!
//! One step of `dt` (s), with the forcing taken at the step's midpoint t + dt/2:
//! 1. the held current's controller (if any) sets its share of the driving acceleration;
//! 2. the coupling spreads the grains onto the grid (porosity, drag coefficients, exchange);
//! 3. the fluid takes its step (predictor and projection) under a(t + dt/2);
//! 4. the coupling interpolates the new fluid to the grains;
//! 5. calm grains fall asleep and disturbed ones wake (`particles.sleep`), then the grains
//!    take whole DEM sub-steps of at most `dem_dt` covering dt;
//! 6. the coupling books the momentum the grains exchanged; the grains are re-sorted in space
//!    when due.

use std::time::Instant;

use crate::communicator::{Communicator, SingleProcess};
use crate::coupling::Coupling;
use crate::fluid::FluidModel;
use crate::fluid::pressure::SolveFailure;
use crate::forcing::{BodyForce, CurrentControl};
use crate::grid::Grid;
use crate::parallel::Slabs;
use crate::particles::DemModel;

use super::StepTimes;
use crate::diagnostics::measured_current_on;

/// Fluid, grains, coupling and forcing.
pub struct CoupledModel {
    /// The fluid.
    pub fluid: FluidModel,
    /// The particles, when the case has any.
    pub dem: Option<DemModel>,
    /// The coupling of particles and fluid, when the case has a `[coupling]`.
    pub coupling: Option<Coupling>,
    /// The driving acceleration a(t).
    pub body_force: BodyForce,
    /// The controller of a held mean current, when the case has `forcing.current`.
    pub current: Option<CurrentControl>,
    /// DEM step (s): the fluid step is split into whole DEM sub-steps no longer than this.
    pub dem_dt: f64,
    /// The previous fluid step (s), for the coupling's time-level extrapolation.
    pub previous_dt: Option<f64>,
    /// Wall time spent in the fluid step and in the coupling so far (s); the DEM's phases are
    /// in `dem.times`.
    pub times: StepTimes,
    /// The slabs of this rank when the grains are decomposed over several ([`CoupledModel::decompose`]):
    /// `dem` then holds the grains this rank owns (and, during the DEM sub-steps, its ghosts),
    /// while every rank holds the whole fluid. (A fluid without grains keeps its own slabs,
    /// `fluid.slabs`.)
    pub slabs: Option<Slabs>,
}

/// Whether a fluid on `grid` with grains can be cut into the grains' `ranks` slabs along x:
/// its cells along x must split evenly into them (so that the fluid's slabs are the grains'),
/// and the coupling's kernel (of half-width `kernel_half_width` along x, m, when there is a
/// coupling) must reach no further than one cell (the one ghost layer of a slab). The error
/// says why not; such a fluid stays whole on every rank (docs/parallel.md).
pub fn fluid_cut_with_grains(
    grid: &Grid,
    kernel_half_width: Option<f64>,
    ranks: usize,
) -> Result<(), String> {
    if !grid.n[0].is_multiple_of(ranks) {
        return Err(format!(
            "its {} cells along x do not split evenly into {ranks} slabs",
            grid.n[0]
        ));
    }
    if let Some(width) = kernel_half_width
        && width > grid.h[0] * (1.0 + 1e-12)
    {
        return Err(format!(
            "the coupling kernel reaches {:.2} cells along x, more than the one ghost layer",
            width / grid.h[0]
        ));
    }
    Ok(())
}

/// What one step reports for the time-step policy and the guards.
#[derive(Clone, Copy, Debug)]
pub struct StepReport {
    /// The DEM sub-step taken (s), when there are grains.
    pub dem_step: Option<f64>,
}

impl CoupledModel {
    /// A fluid-only model under `body_force`.
    pub fn new(fluid: FluidModel, body_force: BodyForce) -> CoupledModel {
        CoupledModel {
            fluid,
            dem: None,
            coupling: None,
            body_force,
            current: None,
            dem_dt: f64::INFINITY,
            previous_dt: None,
            times: StepTimes::default(),
            slabs: None,
        }
    }

    /// Cut the model into slabs along x over the ranks of `comm` (every rank holds the same
    /// whole model before): from now on each keeps its own grains and, where it can be cut
    /// ([`CoupledModel::fluid_can_be_cut`]), its own slab of the fluid; the steps must be taken
    /// with [`CoupledModel::step_on`] on every rank together. A fluid without grains that
    /// cannot be cut is an error (fewer cells along x than ranks); with grains such a fluid
    /// stays whole on every rank ([`fluid_cut_with_grains`] says when).
    pub fn decompose(&mut self, comm: &dyn Communicator) -> Result<(), String> {
        self.decompose_along(comm, 0)
    }

    /// [`CoupledModel::decompose`] into slabs along `axis` (0 = x, 1 = y). Along y the grains
    /// are cut and the fluid stays whole on every rank; a fluid without grains is cut along x
    /// only (an error names that).
    pub fn decompose_along(&mut self, comm: &dyn Communicator, axis: usize) -> Result<(), String> {
        if let Some(dem) = &mut self.dem {
            if dem.sleep.is_some() {
                return Err(String::from(
                    "particles.sleep = true runs in one process (on threads), not over MPI \
                     ranks: a grain's sleep does not travel between ranks yet",
                ));
            }
            let mut slabs = Slabs::new(dem, axis, comm);
            slabs.shed_ghosts(dem);
            self.slabs = Some(slabs);
            if axis != 0 || !self.fluid_can_be_cut(comm.size()) {
                return Ok(());
            }
        } else if axis != 0 && comm.size() > 1 {
            return Err(String::from(
                "a fluid without grains is cut into slabs along x only (--slabs x)",
            ));
        }
        if comm.size() == 1 {
            return Ok(());
        }
        self.fluid = self.fluid.slab_on(comm)?;
        if let (Some(coupling), Some(slabs)) = (&mut self.coupling, &self.fluid.slabs) {
            *coupling = coupling.slab_of(slabs);
        }
        Ok(())
    }

    /// Whether the fluid of a model with grains can be cut into the grains' `ranks` slabs
    /// ([`fluid_cut_with_grains`]).
    pub fn fluid_can_be_cut(&self, ranks: usize) -> bool {
        let half_width = self
            .coupling
            .as_ref()
            .map(|coupling| coupling.kernel.half_width[0]);
        fluid_cut_with_grains(&self.fluid.grid, half_width, ranks).is_ok()
    }

    /// Simulated time (s).
    pub fn time(&self) -> f64 {
        self.fluid.time
    }

    /// Advance everything by `dt` (s); fails only where the pressure solve does.
    pub fn step(&mut self, dt: f64) -> Result<StepReport, SolveFailure> {
        self.step_on(dt, &SingleProcess)
    }

    /// [`CoupledModel::step`] on the ranks of `comm`, every rank together: grains change
    /// owner first, the coupling's sums over grains are summed over the ranks (in rank order,
    /// so every rank's fluid stays the same), and the DEM sub-steps exchange ghosts.
    pub fn step_on(
        &mut self,
        dt: f64,
        comm: &dyn Communicator,
    ) -> Result<StepReport, SolveFailure> {
        if let (Some(slabs), Some(dem)) = (&mut self.slabs, &mut self.dem) {
            slabs.migrate(dem, comm);
        }
        let midpoint = self.fluid.time + 0.5 * dt;
        let held_current = match &mut self.current {
            Some(control) => {
                control.advance(measured_current_on(&self.fluid, &self.body_force, comm), dt)
            }
            None => 0.0,
        };
        let acceleration = self.body_force.acceleration(midpoint) + held_current;
        let start = Instant::now();
        if let (Some(coupling), Some(dem)) = (&mut self.coupling, &mut self.dem) {
            coupling.before_fluid_step(&mut self.fluid, dem, dt, self.previous_dt, comm);
        }
        let fluid_start = Instant::now();
        self.fluid.step_on(
            dt,
            self.body_force.fluid_acceleration(midpoint) + held_current,
            comm,
        )?;
        self.previous_dt = Some(dt);
        let fluid_end = Instant::now();
        self.times.fluid += (fluid_end - fluid_start).as_secs_f64();
        if let (Some(coupling), Some(dem)) = (&mut self.coupling, &mut self.dem) {
            // The hydrostatic pressure balances gravity's bed-normal part only: along a slope
            // the weight is not a pressure gradient (the grains feel it through dem.gravity).
            let hydrostatic = [0.0, 0.0, dem.gravity[2]];
            coupling.after_fluid_step(&self.fluid, dem, acceleration, hydrostatic, dt, comm);
        }
        let particles_start = Instant::now();
        self.times.coupling +=
            (fluid_start - start).as_secs_f64() + (particles_start - fluid_end).as_secs_f64();
        let dem_step = self.advance_particles(dt, comm);
        let particles_end = Instant::now();
        if let (Some(coupling), Some(dem)) = (&mut self.coupling, &mut self.dem) {
            coupling.after_particles(&self.fluid, dem, dt, comm);
        }
        self.times.coupling += particles_end.elapsed().as_secs_f64();
        // Slabs keep their grains in order themselves (at every migration).
        if let (Some(dem), None) = (&mut self.dem, &self.slabs) {
            dem.sort_spatially_if_due();
        }
        Ok(StepReport { dem_step })
    }

    /// Whole DEM sub-steps of at most `dem_dt` over one fluid step of `dt` (s); the sub-step.
    fn advance_particles(&mut self, dt: f64, comm: &dyn Communicator) -> Option<f64> {
        let dem = self.dem.as_mut()?;
        let substeps = (dt / self.dem_dt * (1.0 - 1e-12)).ceil().max(1.0) as u64;
        let h = dt / substeps as f64;
        match &mut self.slabs {
            Some(slabs) => slabs.advance_coupled(dem, h, substeps, comm),
            None => {
                let walk = match (&dem.sleep, &self.coupling) {
                    (Some(_), Some(coupling)) => coupling.walk_profile(&self.fluid),
                    _ => None,
                };
                dem.update_sleep(dt, |z| walk.as_ref().map_or(0.0, |walk| walk.spread_at(z)));
                dem.advance(h, substeps)
            }
        }
        Some(h)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::BoundaryKind;

    /// A fluid with grains is cut when its cells split evenly into the slabs and the kernel
    /// reaches at most one cell along x; the error says which condition failed.
    #[test]
    fn a_fluid_with_grains_is_cut_only_where_its_slabs_are_the_grains() {
        let faces = [BoundaryKind::Periodic; 4]
            .into_iter()
            .chain([BoundaryKind::FreeSlip; 2])
            .collect::<Vec<_>>()
            .try_into()
            .unwrap();
        let grid = Grid::new([0.012, 0.004, 0.01], [6, 2, 5], faces);
        assert!(fluid_cut_with_grains(&grid, Some(0.002), 3).is_ok());
        assert!(fluid_cut_with_grains(&grid, None, 2).is_ok());
        let uneven = fluid_cut_with_grains(&grid, Some(0.002), 4).unwrap_err();
        assert!(uneven.contains("6 cells along x"), "{uneven}");
        let wide = fluid_cut_with_grains(&grid, Some(0.003), 2).unwrap_err();
        assert!(wide.contains("1.50 cells"), "{wide}");
    }
}
