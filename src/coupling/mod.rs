//! Four-way coupling of the fluid and the particles (docs/theory.md §3; thesis 4.3). The only module
//! that knows both phases.
//!
//! Forces of the fluid on grain a, with `u`, `grad p'` and `curl u` brought to the grain by the
//! kernel (see [`kernel`]):
//!
//! ```text
//! F_d  = K_a (u - v_a),   K_a = V_a beta / (1 - eps)                  drag (see [`drag`])
//! F_p  = -V_a grad p' - rho V_a g + rho V_a a(t) e_x                   pressure gradient: dynamic,
//!                                                                      hydrostatic (buoyancy), driving
//! F_am = C_M rho V_a (du/dt - dv_a/dt)                                 added mass (C_M = 0.5)
//! F_l  = Saffman–Mei shear lift                                        (see [`lift`])
//! ```
//!
//! The fluid sees `-eps grad p'` in its own equation (model A, docs/theory.md §7) and the reaction of
//! drag, added mass and lift: `-(1/V_cell) sum_a w_a F_a`. One fluid step of `dt` goes:
//!
//! 1. [`Coupling::before_fluid_step`]: at the grain positions `x_a^n`, spread the grain volumes
//!    into the porosity of cells and faces (d eps/dt from two fields built alike), evaluate `K_a`
//!    from the slip at t^n, and hand the fluid the drag on the diagonal — `-K (u - U_s)` per face,
//!    `K = sum_a w K_a / V_cell`, `U_s` the K-weighted grain velocity — semi-implicitly, as CFDEM
//!    and MFiX do, so the stiff drag of a dense bed does not limit the step;
//! 2. the fluid step;
//! 3. [`Coupling::after_fluid_step`]: interpolate u^(n+1), grad p'^(n+1/2), du/dt and the vorticity
//!    to the grains (same weights) and set their load for the DEM sub-steps;
//! 4. the DEM sub-steps, which re-evaluate the drag with each grain's current velocity and record
//!    the impulse the integrator actually delivers;
//! 5. [`Coupling::after_particles`]: the fluid owes the particles' exchange impulse minus what its
//!    semi-implicit drag already took; the difference is paid in the next fluid step.
//!
//! So momentum is conserved to round-off: fluid + particles + the impulse still owed changes only
//! by the external forces, and the debt is one step's transient of the drag. The pressure-gradient
//! pair cancels exactly too, because the fluid's face porosity is built with the very weights that
//! interpolate `grad p'` to the grains (as long as no cell is clamped at `min_porosity`).
//!
//! The first face inside a wall also takes the share of the wall's own face (see [`kernel`]), so
//! it stands for 1.5 cells: its own control volume and the wall face's half-cell. Its porosity,
//! drag coefficient and exchange source are per that volume ([`face_cells`]); the fluid on it
//! feels the per-volume force over one cell, and the wall takes the half-cell's part. Counted
//! over one cell, a packing of solid fraction 0.6 on the floor gave that face 0.9, clamped at
//! `min_porosity`, beside cells at 0.4: by continuity the fluid's displacement flow through it
//! came out 0.4 / 0.25 = 1.6 times too fast, and 0.1.0-dev.9's E2 run, whose first face sat at
//! the clamp, blew up there.
//!
//! Under `coupling.seen_fluid = "local"` ([`SeenFluid::Local`]) step 3 (and the slip of step 1)
//! takes u, grad p' and the vorticity from one-cell hats at the grain's centre instead of the
//! kernel's average; the kernel still builds the porosity and spreads every reaction. The
//! grain's `-V grad p'` is then the kernel's average (the exact pair above) plus the difference
//! to its centre's value, which is exchanged like the drag, so the ledger stays exact.
//!
//! The fluid's continuity takes the porosity rate d(eps)/dt of step 1 from the grains'
//! displacement over the previous fluid step (`coupling.porosity_rate = "previous_step"`, the
//! default) or, under [`PorosityRate::SameStep`], from their velocities at the step's start: the
//! porosity the kernel builds at `x_a + dt v_a` minus that at `x_a`, over `dt`. The second is
//! the time level of the semi-implicit drag's `U_s`, so a packed bed's pore water no longer
//! answers its grains one step late (docs/theory.md §7, "A packed bed's pore water").
//!
//! In one-way mode the fluid keeps eps = 1 and feels nothing; the grains see the kernel porosity.

pub mod dispersion;
pub mod drag;
mod fields;
pub mod kernel;
pub mod lift;
mod parameters;
mod porosity;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::communicator::Communicator;
use crate::fluid::boundary::FieldKind;
use crate::fluid::slab::{FluidSlabs, Ranks};
use crate::fluid::{Exchange, FluidModel};
use crate::grid::Grid;
use crate::particles::contact::{add, scale, sub};
use crate::particles::{DemModel, FluidLoad};
use drag::DragInput;
pub use fields::vorticity;
use fields::{
    fluid_velocity_at, local_kernel, norm, pressure_gradients, renew, stencils_at, sum_deposits,
};
use kernel::{Kernel, Stencil};
pub use parameters::{
    CENTRED_STABLE_RELAXATION_TIMES, CouplingMode, CouplingParameters,
    PREVIOUS_STEP_STABLE_RELAXATION_TIMES, PorosityRate, SAME_STEP_STABLE_RELAXATION_TIMES,
    SeenFluid,
};
pub use porosity::face_cells;
use porosity::per_face_volume;

/// The coupling state between fluid steps.
pub struct Coupling {
    pub parameters: CouplingParameters,
    pub kernel: Kernel,
    /// Exchange impulse the fluid still owes, per face (N s), padded per component.
    owed: [Vec<f64>; 3],
    /// Grain positions of the current fluid step's weights (m).
    anchor: Vec<[f64; 3]>,
    /// The kernel's weights at each anchor, computed once per fluid step for the five passes
    /// that use them (derived from `anchor`; empty until needed).
    stencils: Vec<Stencil>,
    /// The one-cell hat that brings the fluid to the grains under [`SeenFluid::Local`]; None
    /// where the kernel itself is no wider than a cell (its weights are then the same).
    local_kernel: Option<Kernel>,
    /// Its weights at each anchor (derived from `anchor`, as `stencils` are).
    local_stencils: Vec<Stencil>,
    /// Fluid velocity at the grains before the fluid step (m/s).
    fluid_velocity_before: Vec<[f64; 3]>,
    /// Grain velocities when the sub-steps began (m/s), for the added-mass reaction.
    velocity_before: Vec<[f64; 3]>,
    /// Local porosity at each grain (-).
    grain_porosity: Vec<f64>,
    /// Porosity of the previous step (padded cells), for d eps/dt.
    previous_porosity: Option<Vec<f64>>,
    /// Cells clamped at `min_porosity` in the last porosity build.
    pub clamped_cells: usize,
}

/// What a [`Coupling`] carries from one fluid step to the next (see `output::checkpoint`).
#[derive(Clone, Serialize, Deserialize)]
pub struct CouplingState {
    owed: [Vec<f64>; 3],
    anchor: Vec<[f64; 3]>,
    fluid_velocity_before: Vec<[f64; 3]>,
    velocity_before: Vec<[f64; 3]>,
    grain_porosity: Vec<f64>,
    previous_porosity: Option<Vec<f64>>,
    clamped_cells: usize,
}

/// The coupling's per-grain arrays of one fluid step ([`Coupling::take_grain_arrays`]).
pub struct GrainArrays {
    anchor: Vec<[f64; 3]>,
    fluid_velocity_before: Vec<[f64; 3]>,
    velocity_before: Vec<[f64; 3]>,
    grain_porosity: Vec<f64>,
}

/// Volume of a sphere of radius r.
fn sphere_volume(radius: f64) -> f64 {
    4.0 / 3.0 * std::f64::consts::PI * radius.powi(3)
}

impl Coupling {
    /// A copy of the state carried between steps.
    pub fn state(&self) -> CouplingState {
        CouplingState {
            owed: self.owed.clone(),
            anchor: self.anchor.clone(),
            fluid_velocity_before: self.fluid_velocity_before.clone(),
            velocity_before: self.velocity_before.clone(),
            grain_porosity: self.grain_porosity.clone(),
            previous_porosity: self.previous_porosity.clone(),
            clamped_cells: self.clamped_cells,
        }
    }

    /// Continue from `state` (for `grains` grains on `grid`); an error says what does not fit.
    pub fn restore(
        &mut self,
        state: CouplingState,
        grid: &Grid,
        grains: usize,
    ) -> Result<(), String> {
        let per_grain = [
            state.anchor.len(),
            state.fluid_velocity_before.len(),
            state.velocity_before.len(),
            state.grain_porosity.len(),
        ];
        let fits = per_grain.iter().all(|&len| len == grains || len == 0)
            && state.owed.iter().all(|owed| owed.len() == grid.len())
            && state
                .previous_porosity
                .as_ref()
                .is_none_or(|eps| eps.len() == grid.len());
        if !fits {
            return Err(format!(
                "the coupling state does not fit {grains} grains on {} cells",
                grid.cell_count()
            ));
        }
        self.owed = state.owed;
        self.anchor = state.anchor;
        self.stencils.clear();
        self.local_stencils.clear();
        self.fluid_velocity_before = state.fluid_velocity_before;
        self.velocity_before = state.velocity_before;
        self.grain_porosity = state.grain_porosity;
        self.previous_porosity = state.previous_porosity;
        self.clamped_cells = state.clamped_cells;
        Ok(())
    }

    /// Take the per-grain arrays of the last fluid step out (they are made afresh at the next
    /// one), for a checkpoint of a model whose grains are not this coupling's
    /// (`Simulation::on_whole`).
    pub fn take_grain_arrays(&mut self) -> GrainArrays {
        self.stencils.clear();
        self.local_stencils.clear();
        GrainArrays {
            anchor: std::mem::take(&mut self.anchor),
            fluid_velocity_before: std::mem::take(&mut self.fluid_velocity_before),
            velocity_before: std::mem::take(&mut self.velocity_before),
            grain_porosity: std::mem::take(&mut self.grain_porosity),
        }
    }

    /// Put back what [`Coupling::take_grain_arrays`] took.
    pub fn put_grain_arrays(&mut self, arrays: GrainArrays) {
        self.anchor = arrays.anchor;
        self.fluid_velocity_before = arrays.fluid_velocity_before;
        self.velocity_before = arrays.velocity_before;
        self.grain_porosity = arrays.grain_porosity;
    }

    /// A coupling over `grid`.
    pub fn new(grid: &Grid, parameters: CouplingParameters) -> Coupling {
        let kernel = Kernel::new(grid, parameters.kernel_width);
        let local_kernel = local_kernel(&kernel, Kernel::new(grid, 0.0), parameters.seen_fluid);
        let zeros = || std::array::from_fn(|_| vec![0.0; grid.len()]);
        Coupling {
            parameters,
            kernel,
            owed: zeros(),
            anchor: Vec::new(),
            stencils: Vec::new(),
            local_kernel,
            local_stencils: Vec::new(),
            fluid_velocity_before: Vec::new(),
            velocity_before: Vec::new(),
            grain_porosity: Vec::new(),
            previous_porosity: None,
            clamped_cells: 0,
        }
    }

    /// This rank's coupling on its slab `slabs` of the fluid, cut from the whole coupling that
    /// every rank holds alike (the per-grain arrays are made afresh at the next fluid step).
    pub fn slab_of(&self, slabs: &FluidSlabs) -> Coupling {
        let grid = slabs.grid();
        let origin = [slabs.start() as f64 * slabs.whole.h[0], 0.0, 0.0];
        Coupling {
            parameters: self.parameters.clone(),
            kernel: Kernel::on_slab(&grid, self.parameters.kernel_width, origin),
            owed: self
                .owed
                .each_ref()
                .map(|owed| slabs.cut_padded_owned(owed)),
            anchor: Vec::new(),
            stencils: Vec::new(),
            local_kernel: self
                .local_kernel
                .as_ref()
                .map(|_| Kernel::on_slab(&grid, 0.0, origin)),
            local_stencils: Vec::new(),
            fluid_velocity_before: Vec::new(),
            velocity_before: Vec::new(),
            grain_porosity: Vec::new(),
            previous_porosity: self
                .previous_porosity
                .as_ref()
                .map(|eps| slabs.cut_padded(eps)),
            clamped_cells: self.clamped_cells,
        }
    }

    /// The whole coupling on rank 0, put together from every rank's slab of it (every rank
    /// calls it; None on the others), without per-grain arrays.
    pub fn gather_on(&self, slabs: &FluidSlabs, comm: &dyn Communicator) -> Option<Coupling> {
        let mut message: Vec<f64> = self.owed.concat();
        if let Some(previous) = &self.previous_porosity {
            message.extend_from_slice(previous);
        }
        let parts = crate::fluid::slab::gather_to_first(&message, comm)?;
        let lengths: Vec<usize> = (0..parts.len())
            .map(|rank| slabs.slab_grid(rank).len())
            .collect();
        let field = |index: usize| {
            let pieces: Vec<&[f64]> = parts
                .iter()
                .zip(&lengths)
                .map(|(part, &len)| &part[index * len..(index + 1) * len])
                .collect();
            slabs.assemble_padded(&pieces)
        };
        let mut whole = Coupling::new(&slabs.whole, self.parameters.clone());
        whole.owed = std::array::from_fn(field);
        whole.previous_porosity = self.previous_porosity.as_ref().map(|_| field(3));
        whole.clamped_cells = self.clamped_cells;
        Some(whole)
    }

    fn four_way(&self) -> bool {
        self.parameters.mode == CouplingMode::FourWay
    }

    /// Move the anchors to `positions`, with every grain's stencils: only those of the grains
    /// that moved are written again.
    fn renew_stencils(&mut self, positions: &[[f64; 3]]) {
        renew(&self.kernel, &self.anchor, positions, &mut self.stencils);
        if let Some(kernel) = &self.local_kernel {
            renew(kernel, &self.anchor, positions, &mut self.local_stencils);
        }
        self.anchor.clear();
        self.anchor.extend_from_slice(positions);
    }

    /// The kernels' weights at the anchor positions, unless they are there already.
    fn update_stencils(&mut self) {
        if self.stencils.len() != self.anchor.len() {
            self.stencils = stencils_at(&self.kernel, &self.anchor);
        }
        if let Some(kernel) = &self.local_kernel
            && self.local_stencils.len() != self.anchor.len()
        {
            self.local_stencils = stencils_at(kernel, &self.anchor);
        }
    }

    /// The weights that bring the fluid to the grains: the one-cell hats under
    /// [`SeenFluid::Local`], else the kernel's own.
    fn seen_stencils(&self) -> &[Stencil] {
        match self.local_kernel {
            Some(_) => &self.local_stencils,
            None => &self.stencils,
        }
    }

    /// Step 1: porosity into the fluid (four-way), drag coefficients, the fluid's exchange.
    /// `previous_dt` is the length of the previous fluid step (the interval over which the grains
    /// moved the porosity), `dt` the coming one.
    pub fn before_fluid_step(
        &mut self,
        fluid: &mut FluidModel,
        dem: &mut DemModel,
        dt: f64,
        previous_dt: Option<f64>,
        comm: &dyn Communicator,
    ) {
        let grid = fluid.grid.clone();
        self.renew_stencils(&dem.particles.position);
        let (cell, face, clamped) = self.porosity(&grid, dem, &fluid.slabs, comm);
        self.clamped_cells = clamped;
        if self.four_way() {
            let rate = self.porosity_rate(fluid, dem, &cell, dt, previous_dt, comm);
            fluid.update_porosity(&cell, &face, &rate, comm);
        }
        let at_grains: Vec<(f64, [f64; 3])> = self
            .stencils
            .par_iter()
            .zip(self.seen_stencils())
            .map(|(stencil, seen)| {
                let eps = stencil.interpolate(&grid, &cell, None).min(1.0);
                (eps, fluid_velocity_at(seen, &grid, fluid))
            })
            .collect();
        (self.grain_porosity, self.fluid_velocity_before) = at_grains.into_iter().unzip();
        self.previous_porosity = Some(cell);
        let load = self.drag_coefficients(fluid, dem);
        if self.four_way() {
            let exchange = self.fluid_exchange(&grid, dem, &load, dt, fluid.slabs.as_ref(), comm);
            fluid.exchange = Some(exchange);
        }
        dem.set_fluid_load(load);
    }

    /// `K_a` of every grain from the slip at the start of the step, in a fresh load.
    fn drag_coefficients(&self, fluid: &FluidModel, dem: &DemModel) -> FluidLoad {
        let particles = &dem.particles;
        let mut load = match &dem.fluid {
            Some(previous) if previous.drag_coefficient.len() == particles.len() => {
                previous.clone()
            }
            _ => FluidLoad::zero(particles.len()),
        };
        let (density, viscosity) = (fluid.parameters.density, fluid.parameters.viscosity);
        let law = self.parameters.drag;
        let factor = self.parameters.drag_factor;
        let turbulence = &load.turbulent_velocity;
        load.drag_coefficient
            .par_iter_mut()
            .enumerate()
            .for_each(|(i, coefficient)| {
                let seen = add(self.fluid_velocity_before[i], turbulence[i]);
                let slip = sub(seen, particles.velocity[i]);
                *coefficient = factor
                    * law.coefficient(&DragInput {
                        porosity: self.grain_porosity[i],
                        slip: norm(slip),
                        diameter: 2.0 * particles.radius[i],
                        density,
                        viscosity,
                    });
            });
        load
    }

    /// The fluid's semi-implicit drag and the debt of the previous step, per face.
    fn fluid_exchange(
        &mut self,
        grid: &Grid,
        dem: &DemModel,
        load: &FluidLoad,
        dt: f64,
        slabs: Option<&FluidSlabs>,
        comm: &dyn Communicator,
    ) -> Exchange {
        let mut exchange = Exchange::zero(grid);
        let cell_volume = grid.cell_volume();
        let stencils = &self.stencils;
        let velocity = &dem.particles.velocity;
        // One axis per task, each summed over the grains in their order (see solid_fractions).
        let faces = exchange
            .coefficient
            .par_iter_mut()
            .zip(&mut exchange.source);
        faces.enumerate().for_each(|(axis, (k, s))| {
            for (i, stencil) in stencils.iter().enumerate() {
                let coefficient = load.drag_coefficient[i] / cell_volume;
                let velocity = velocity[i][axis];
                stencil.for_each_node(grid, Some(axis), |n, weight| {
                    k[n] += weight * coefficient;
                    s[n] += weight * coefficient * velocity;
                });
            }
        });
        sum_deposits(grid, &mut exchange.coefficient, slabs, comm);
        sum_deposits(grid, &mut exchange.source, slabs, comm);
        for axis in 0..3 {
            // The debt is paid through `applied`, which after_particles books against it.
            for (source, owed) in exchange.source[axis].iter_mut().zip(&self.owed[axis]) {
                *source += *owed / (cell_volume * dt);
            }
            per_face_volume(grid, axis, &mut exchange.coefficient[axis]);
            per_face_volume(grid, axis, &mut exchange.source[axis]);
        }
        exchange
    }

    /// The turbulent walk's statistics over the column of `fluid` now, where the walk is on
    /// (a sleeping grain's wake test reads its spread).
    pub fn walk_profile(&self, fluid: &FluidModel) -> Option<dispersion::EddyProfile> {
        self.parameters
            .dispersion_seed
            .map(|_| dispersion::EddyProfile::of(fluid))
    }

    /// The grains' fluid load of the last step (zero at the first), its turbulent velocities
    /// advanced over `dt` (s) by the walk where the turbulent dispersion is on.
    fn dispersed_load(
        &self,
        fluid: &FluidModel,
        dem: &mut DemModel,
        dt: f64,
        comm: &dyn Communicator,
    ) -> FluidLoad {
        let mut load = dem
            .fluid
            .take()
            .unwrap_or_else(|| FluidLoad::zero(self.anchor.len()));
        if let Some(seed) = self.parameters.dispersion_seed {
            let profile = dispersion::EddyProfile::of_on(fluid, comm);
            dispersion::advance(&mut load, &dem.particles, &profile, dt, seed);
        }
        load
    }

    /// Step 3: the fluid at the grains after the fluid step of `dt` (s), driven by `acceleration`
    /// (m/s^2 along x): the grains' load for the sub-steps.
    pub fn after_fluid_step(
        &mut self,
        fluid: &FluidModel,
        dem: &mut DemModel,
        acceleration: f64,
        gravity: [f64; 3],
        dt: f64,
        comm: &dyn Communicator,
    ) {
        self.update_stencils();
        let grid = &fluid.grid;
        let stencils = &self.stencils;
        let seen_stencils = self.seen_stencils();
        let local = self.local_kernel.is_some();
        let (density, viscosity) = (fluid.parameters.density, fluid.parameters.viscosity);
        let gradients = pressure_gradients(grid, &fluid.pressure);
        let gradient_at = |stencil: &Stencil| -> [f64; 3] {
            std::array::from_fn(|axis| stencil.interpolate(grid, &gradients[axis], Some(axis)))
        };
        let curl = self
            .parameters
            .lift
            .then(|| vorticity_with_halos(fluid, comm));
        let mut load = self.dispersed_load(fluid, dem, dt, comm);
        let particles = &dem.particles;
        let added_mass_coefficient = self.parameters.added_mass;
        let before = &self.fluid_velocity_before;
        let turbulence = &load.turbulent_velocity;
        load.external
            .par_iter_mut()
            .zip(load.exchange.par_iter_mut())
            .zip(load.added_mass.par_iter_mut())
            .zip(load.fluid_velocity.par_iter_mut())
            .enumerate()
            .for_each(
                |(i, (((external, exchange), added_mass), fluid_velocity))| {
                    let seen = &seen_stencils[i];
                    *fluid_velocity = fluid_velocity_at(seen, grid, fluid);
                    // The kernel's grad p', whose reaction the fluid's -eps grad p' holds
                    // exactly (same weights as the face porosity).
                    let pressure_gradient = gradient_at(&stencils[i]);
                    let volume = sphere_volume(particles.radius[i]);
                    *external = pressure_and_body_force(
                        pressure_gradient,
                        volume,
                        density,
                        gravity,
                        acceleration,
                    );
                    *added_mass = added_mass_coefficient * density * volume;
                    let fluid_acceleration = scale(sub(*fluid_velocity, before[i]), 1.0 / dt);
                    let mut exchange_force = scale(fluid_acceleration, *added_mass);
                    if local {
                        // The grain feels grad p' at its centre: the difference from the
                        // kernel's average is exchanged, so that the fluid takes its reaction
                        // and the pressure pair still cancels.
                        let difference = sub(gradient_at(seen), pressure_gradient);
                        exchange_force = sub(exchange_force, scale(difference, volume));
                    }
                    if let Some(curl) = &curl {
                        let omega: [f64; 3] =
                            std::array::from_fn(|d| seen.interpolate(grid, &curl[d], None));
                        let slip = sub(*fluid_velocity, particles.velocity[i]);
                        let diameter = 2.0 * particles.radius[i];
                        let lift = lift::saffman_mei(diameter, slip, omega, density, viscosity);
                        exchange_force = add(exchange_force, lift);
                    }
                    *exchange = exchange_force;
                    // The drag of the sub-steps sees the turbulent fluctuation too.
                    *fluid_velocity = add(*fluid_velocity, turbulence[i]);
                },
            );
        self.velocity_before.clone_from(&particles.velocity);
        dem.set_fluid_load(load);
    }

    /// Step 5: after the sub-steps, book the exchange impulse the fluid owes (four-way).
    pub fn after_particles(
        &mut self,
        fluid: &FluidModel,
        dem: &mut DemModel,
        dt: f64,
        comm: &dyn Communicator,
    ) {
        let mut impulse = dem.take_exchange_impulse();
        if let Some(load) = &dem.fluid {
            for (i, impulse) in impulse.iter_mut().enumerate() {
                let change = sub(dem.particles.velocity[i], self.velocity_before[i]);
                *impulse = sub(*impulse, scale(change, load.added_mass[i]));
            }
        }
        if !self.four_way() {
            return;
        }
        let grid = &fluid.grid;
        let cell_volume = grid.cell_volume();
        let Some(exchange) = &fluid.exchange else {
            return;
        };
        for (axis, (owed, applied)) in self.owed.iter_mut().zip(&exchange.applied).enumerate() {
            // The force density on a face next to a wall acts over its 1.5 cells.
            for (n, (owed, applied)) in owed.iter_mut().zip(applied).enumerate() {
                *owed -= dt * cell_volume * face_cells(grid, axis, n) * applied;
            }
        }
        self.update_stencils();
        let stencils = &self.stencils;
        let book = |owed: &mut [Vec<f64>; 3]| {
            // One axis per task, each summed over the grains in their order (see
            // solid_fractions).
            owed.par_iter_mut().enumerate().for_each(|(axis, owed)| {
                for (stencil, impulse) in stencils.iter().zip(&impulse) {
                    stencil.for_each_node(grid, Some(axis), |n, weight| {
                        owed[n] -= weight * impulse[axis]
                    });
                }
            });
        };
        if comm.size() == 1 {
            book(&mut self.owed);
            return;
        }
        // On several ranks each books its own grains' impulse into a zero field; the sum over
        // ranks (or, on slabs, the shares in the ghost layers handed to their owners) then
        // meets the debt.
        let mut booked: [Vec<f64>; 3] = std::array::from_fn(|_| vec![0.0; grid.len()]);
        book(&mut booked);
        sum_deposits(grid, &mut booked, fluid.slabs.as_ref(), comm);
        for (owed, booked) in self.owed.iter_mut().zip(&booked) {
            for (owed, booked) in owed.iter_mut().zip(booked) {
                *owed += *booked;
            }
        }
    }

    /// Total x, y, z momentum the fluid still owes the particles (N s).
    pub fn owed_momentum(&self) -> [f64; 3] {
        std::array::from_fn(|axis| self.owed[axis].iter().sum())
    }

    /// The x part of [`Coupling::owed_momentum`] on faces above the height `z` (m), each face
    /// weighted by the fraction of its cell layer above `z`.
    pub fn owed_momentum_above(&self, grid: &Grid, z: f64) -> f64 {
        let plane = grid.plane_len();
        self.owed[0]
            .iter()
            .enumerate()
            .map(|(n, value)| grid.fraction_above(n / plane, z) * value)
            .sum()
    }
}

/// The fluid's vorticity (1/s) for the grains' lift, its halos filled on slabs.
fn vorticity_with_halos(fluid: &FluidModel, comm: &dyn Communicator) -> [Vec<f64>; 3] {
    let grid = &fluid.grid;
    let mut curl = vorticity(grid, &fluid.velocity);
    if fluid.slabs.is_some() {
        let [x, y, z] = &mut curl;
        Ranks::of(&fluid.slabs, comm).fill_all(
            grid,
            &mut [
                (x, FieldKind::Scalar),
                (y, FieldKind::Scalar),
                (z, FieldKind::Scalar),
            ],
        );
    }
    curl
}

/// The pressure-gradient and body forces on a grain of `volume` (m^3) in fluid of `density`
/// (kg/m^3): `-V grad p' - rho V g + rho V a e_x` (N), with the driving `acceleration` along x.
fn pressure_and_body_force(
    pressure_gradient: [f64; 3],
    volume: f64,
    density: f64,
    gravity: [f64; 3],
    acceleration: f64,
) -> [f64; 3] {
    let mut force = scale(pressure_gradient, -volume);
    force = sub(force, scale(gravity, density * volume));
    force[0] += density * volume * acceleration;
    force
}
