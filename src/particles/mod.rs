//! The particles: soft-sphere DEM (docs/theory.md §2; thesis 4.2).
//!
//! ```text
//! m_a dv_a/dt = sum_b (F_ab,n + F_ab,t) + m_a g + F_ext,a
//! I_a dw_a/dt = sum_b R_a n_ab x F_ab,t,        I_a = (2/5) m_a R_a^2
//! ```
//!
//! integrated by velocity Verlet (half kick, drift, forces, half kick), which is second order and
//! symplectic for the conservative part. Fixed grains (a rough bed) never move and act on the
//! others like walls (infinite mass). Flat walls at the bottom and top of the box use the same
//! contact law with `R_b -> infinity`. x and y may be periodic (minimum image).
//!
//! Storage is structure-of-arrays; particles are addressed by a stable `id`. A simulation
//! re-sorts the arrays in space every [`SORT_INTERVAL`] DEM steps (between fluid steps; see
//! [`DemModel::sort_spatially`]), so an array index names a grain only until the next sort.

use serde::{Deserialize, Serialize};

pub mod bed;
pub mod checks;
pub mod contact;
mod contact_stress;
mod diagnosis;
mod fluid_load;
mod following;
mod force_loop;
mod geometry;
mod lubrication;
pub mod migration;
pub mod neighbours;
mod pairs;
mod particle_file;
mod sieve;
pub mod skin;
mod sleep;
mod store;

pub use contact_stress::ContactStress;
pub use diagnosis::DeepestOverlap;
pub use fluid_load::FluidLoad;
pub use following::Following;
use geometry::{Grain, pair_contact, wall_contact, wall_gap};
pub use geometry::{ParticleBox, Wall};
pub use lubrication::Lubrication;
pub use sleep::{Sleep, SleepChanges, SleepParameters};
use store::permute;
pub use store::{Particles, morton_key};

use std::time::Instant;

use rayon::prelude::*;

use contact::{
    ContactHistory, ContactLaw, ContactLawVisitor, ContactModel, WetRestitution, add, scale, sub,
};
use force_loop::{
    ChunkOutputs, Ending, ExchangeOutputs, FluidInputs, ForceLoop, StepStart, chunk_impulses,
};
use neighbours::{CHUNK, NeighbourList};
use pairs::PairBatch;
use skin::SlabDisplacements;

/// Contact statistics of one force evaluation.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ContactStatistics {
    /// Particle-particle contacts (each pair once) and particle-wall contacts.
    pub pair_contacts: usize,
    pub wall_contacts: usize,
    /// Largest overlap divided by the smaller diameter of the pair.
    pub max_relative_overlap: f64,
    /// Net force of the walls on the particles (N), e.g. the weight the bottom wall carries.
    pub wall_force: [f64; 3],
}

impl ContactStatistics {
    fn merge(self, other: ContactStatistics) -> ContactStatistics {
        ContactStatistics {
            pair_contacts: self.pair_contacts + other.pair_contacts,
            wall_contacts: self.wall_contacts + other.wall_contacts,
            max_relative_overlap: self.max_relative_overlap.max(other.max_relative_overlap),
            wall_force: add(self.wall_force, other.wall_force),
        }
    }
}

/// Wall time the model has spent in each phase of its steps (s), for the benchmarks' breakdown:
/// neighbour-list builds, the pair and wall force loop, and the integration passes (the kicks,
/// the drift, the rebuild test and the gathering of loads across chunks).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DemTimes {
    pub list_build: f64,
    pub pair_forces: f64,
    pub integration: f64,
}

/// DEM steps between spatial sorts of the grains ([`DemModel::sort_spatially_if_due`]).
pub const SORT_INTERVAL: u64 = 1000;

/// Below this many grains (two chunks) the DEM loops run on the calling thread: waking a worker
/// costs more than one chunk's work. From two chunks on a second thread pays (the 1252-grain E2
/// column, three chunks: 1.5x on two threads, docs/performance.md).
pub const SERIAL_PARTICLES: usize = 2 * CHUNK;

/// The DEM model: particles, box, contact law, neighbour list and body forces.
#[derive(Clone, Serialize, Deserialize)]
pub struct DemModel {
    pub particles: Particles,
    pub domain: ParticleBox,
    pub law: ContactModel,
    /// Law of particle-wall contacts; the particle law unless a case gives the walls their own.
    pub wall_law: ContactModel,
    pub neighbours: NeighbourList,
    /// Gravity (m/s^2).
    pub gravity: [f64; 3],
    /// Extra body force per unit mass on mobile particles (m/s^2), e.g. a driving pressure gradient.
    pub body_acceleration: [f64; 3],
    /// Linear drag rate (1/s) on the velocity and spin of mobile particles, used only to settle
    /// beds faster (a stand-in for the water; zero in physical runs).
    pub settling_damping: f64,
    /// Simulated time (s) and steps taken.
    pub time: f64,
    pub steps: u64,
    /// Statistics of the last force evaluation.
    pub statistics: ContactStatistics,
    /// Forces of the fluid, when coupled.
    pub fluid: Option<FluidLoad>,
    /// Normal lubrication between close grains, when switched on.
    pub lubrication: Option<Lubrication>,
    /// Wet collisions: each contact's normal dashpot is fixed at first touch by the restitution
    /// of its Stokes number (`contact::wet`), when switched on.
    pub wet_restitution: Option<WetRestitution>,
    /// Sleeping grains (`sleep`), when switched on: calm grains deep in a bed are held until
    /// disturbed.
    pub sleep: Option<Sleep>,
    /// 1 / (m + added mass) of mobile grains, 0 for fixed ones (1/kg).
    inverse_mass: Vec<f64>,
    /// Wall contact histories, per particle: [bottom, top].
    wall_history: Vec<[ContactHistory; 2]>,
    /// Forces and torques of the previous evaluation, for the corrector.
    previous_force: Vec<[f64; 3]>,
    previous_torque: Vec<[f64; 3]>,
    forces_current: bool,
    /// The step count at the last [`DemModel::sort_spatially`].
    sorted_at_step: u64,
    /// The rebuild test's per-chunk record of displacements and its slab centres (`skin`):
    /// scratch, remade when missing.
    #[serde(skip)]
    slab_scratch: Vec<SlabDisplacements>,
    #[serde(skip)]
    slab_centres: Vec<[f64; 3]>,
    /// Wall time per phase since the model was made or read (s).
    #[serde(skip)]
    pub times: DemTimes,
    /// When set, only the contacts of grains `0..n` (a pair counted under its smaller id)
    /// enter [`DemModel::statistics`]: a decomposed model's own grains, not its ghosts.
    #[serde(skip)]
    pub counted_grains: Option<usize>,
}

/// [`DemModel::forces_with`] as the work the grains' law is dispatched to by its own type
/// ([`ContactModel::dispatch`]), so that the pair kernel is compiled for each law.
struct ForcesWith<'a> {
    dem: &'a mut DemModel,
    wall_law: &'a ContactModel,
    dt: f64,
    ending: Ending,
}

impl ContactLawVisitor for ForcesWith<'_> {
    type Output = ContactStatistics;

    fn visit<L: ContactLaw>(self, law: &L) -> ContactStatistics {
        self.dem
            .forces_with(law, self.wall_law, self.dt, self.ending)
    }
}

impl DemModel {
    /// A model over `particles`; the neighbour list is built on the first step.
    pub fn new(
        particles: Particles,
        domain: ParticleBox,
        law: ContactModel,
        skin: f64,
    ) -> DemModel {
        let count = particles.len();
        let mut model = DemModel {
            particles,
            domain,
            law,
            wall_law: law,
            neighbours: NeighbourList::new(skin),
            gravity: [0.0, 0.0, -9.81],
            body_acceleration: [0.0; 3],
            settling_damping: 0.0,
            time: 0.0,
            steps: 0,
            statistics: ContactStatistics::default(),
            fluid: None,
            lubrication: None,
            wet_restitution: None,
            sleep: None,
            inverse_mass: Vec::new(),
            wall_history: vec![[ContactHistory::NONE; 2]; count],
            previous_force: vec![[0.0; 3]; count],
            previous_torque: vec![[0.0; 3]; count],
            forces_current: false,
            sorted_at_step: 0,
            slab_scratch: Vec::new(),
            slab_centres: Vec::new(),
            times: DemTimes::default(),
            counted_grains: None,
        };
        model.update_inverse_mass();
        model
    }

    /// Reorder the grains so that grains close in space are close in memory again, keeping
    /// ids, contact histories and the neighbour list (a permutation of every per-grain array).
    /// Grains that travel far — a sheet layer crosses the box many times — otherwise scatter
    /// over memory until nearly every contact misses the cache (LAMMPS sorts atoms every
    /// 1000 steps for the same reason). The physics is unchanged; sums over grains change in
    /// the last bits only. Call between fluid steps when coupled (the coupling's per-grain
    /// arrays of a fluid step follow the grains' order).
    pub fn sort_spatially(&mut self) {
        let diameter = 2.0 * self.particles.radius.iter().copied().fold(0.0, f64::max);
        let order = self
            .particles
            .spatial_order(diameter.max(f64::MIN_POSITIVE));
        self.particles.permute(&order);
        permute(&mut self.inverse_mass, &order);
        permute(&mut self.wall_history, &order);
        permute(&mut self.previous_force, &order);
        permute(&mut self.previous_torque, &order);
        if let Some(load) = &mut self.fluid {
            load.permute(&order);
        }
        if let Some(sleep) = &mut self.sleep {
            sleep.permute(&order);
        }
        self.neighbours.permute(&order);
        self.sorted_at_step = self.steps;
    }

    /// [`DemModel::sort_spatially`] when [`SORT_INTERVAL`] steps have passed since the last sort.
    pub fn sort_spatially_if_due(&mut self) {
        if self.steps >= self.sorted_at_step + SORT_INTERVAL {
            self.sort_spatially();
        }
    }

    /// Set the fluid load (its arrays sized to the particles); the forces are re-evaluated
    /// before the next step.
    pub fn set_fluid_load(&mut self, load: FluidLoad) {
        self.fluid = Some(load);
        self.update_inverse_mass();
        self.forces_current = false;
    }

    /// The exchange impulse delivered since the last call (N s per grain), and reset it.
    pub fn take_exchange_impulse(&mut self) -> Vec<[f64; 3]> {
        match &mut self.fluid {
            Some(load) => {
                let zero = vec![[0.0; 3]; load.exchange_impulse.len()];
                std::mem::replace(&mut load.exchange_impulse, zero)
            }
            None => vec![[0.0; 3]; self.particles.len()],
        }
    }

    fn update_inverse_mass(&mut self) {
        let p = &self.particles;
        self.inverse_mass = (0..p.len())
            .map(|i| {
                let added = self.fluid.as_ref().map_or(0.0, |load| load.added_mass[i]);
                if p.fixed[i] {
                    0.0
                } else {
                    1.0 / (p.mass[i] + added)
                }
            })
            .collect();
    }

    /// The shortest binary contact time among the particles (s), at `impact_speed` (m/s).
    pub fn contact_time(&self, impact_speed: f64) -> f64 {
        let (mut mass, mut radius) = (f64::INFINITY, f64::INFINITY);
        for i in 0..self.particles.len() {
            mass = mass.min(self.particles.mass[i]);
            radius = radius.min(self.particles.radius[i]);
        }
        self.law
            .contact_time(0.5 * mass, 0.5 * radius, impact_speed)
    }

    /// One velocity-Verlet step of `dt` (s). The dashpots need the velocity at the new time,
    /// which plain velocity Verlet only has half a step late (a first-order error in the
    /// restitution); the forces are therefore evaluated with the predicted velocity
    /// `v* = v(t + dt/2) + (dt/2) F(t)/m` and the final kick corrects it with the new forces
    /// (Groot & Warren 1997, lambda = 1/2). Conservative forces are unaffected.
    pub fn step(&mut self, dt: f64) {
        self.advance(dt, 1);
    }

    /// `count` steps of `dt` (s), as `count` calls of [`DemModel::step`] take them, bit for bit;
    /// between two steps one pass over the grains ends the first (the final kick) and begins
    /// the next (kick, drift, prediction), where separate steps make two.
    pub fn advance(&mut self, dt: f64, count: u64) {
        self.advance_with(dt, count, &mut |model| {
            let start = Instant::now();
            let stale = model.list_is_stale();
            model.times.integration += start.elapsed().as_secs_f64();
            if stale {
                model.build_list();
            }
        });
    }

    /// [`DemModel::advance`] with `between` run after each drift, before the forces, in place
    /// of the list test: it must leave a list that is valid for the positions it leaves (a
    /// decomposed model refreshes its ghosts there and rebuilds with the other ranks,
    /// `crate::parallel`). The step's record for the rebuild test is in the model
    /// ([`DemModel::list_needs_rebuild_from`]).
    pub fn advance_with(&mut self, dt: f64, count: u64, between: &mut dyn FnMut(&mut DemModel)) {
        for step in 0..count {
            if step == 0 {
                if !self.forces_current {
                    self.rebuild_if_needed();
                    self.compute_forces(0.0, Ending::Plain);
                }
                let start = Instant::now();
                self.kick_drift_predict(dt);
                self.times.integration += start.elapsed().as_secs_f64();
            }
            between(self);
            std::mem::swap(&mut self.particles.force, &mut self.previous_force);
            std::mem::swap(&mut self.particles.torque, &mut self.previous_torque);
            let ending = if step + 1 < count {
                Ending::KickAndBeginNext
            } else {
                Ending::Kick
            };
            self.compute_forces(dt, ending);
            self.time += dt;
            self.steps += 1;
        }
    }

    fn rebuild_if_needed(&mut self) {
        if self.list_needs_rebuild() {
            self.build_list();
        }
    }

    /// Whether some listed pair may have moved more than the skin since the last build,
    /// recorded afresh from the present positions (the step's own record, made during the
    /// drift, misses positions changed since, such as ghosts refreshed by their owners).
    pub fn list_needs_rebuild(&mut self) -> bool {
        self.list_needs_rebuild_from(0)
    }

    /// [`DemModel::list_needs_rebuild`] with the record made afresh only for the chunks from
    /// the one that holds grain `first` on; the earlier chunks keep the record their drift made
    /// this step (a decomposed model's owned grains come first, its refreshed ghosts after).
    pub fn list_needs_rebuild_from(&mut self, first: usize) -> bool {
        if self.neighbours.reference_positions().len() != self.particles.len() {
            return true;
        }
        self.prepare_slab_scratch();
        let domain = &self.domain;
        let (position, reference) = (
            &self.particles.position,
            self.neighbours.reference_positions(),
        );
        let centres = &self.slab_centres;
        self.slab_scratch
            .par_iter_mut()
            .enumerate()
            .skip(first / CHUNK)
            .for_each(|(chunk, slabs)| {
                slabs.clear();
                let grains = chunk * CHUNK..((chunk + 1) * CHUNK).min(position.len());
                for i in grains {
                    let d = skin::displacement(domain, position[i], reference[i]);
                    slabs.add(position[i][2], d, centres);
                }
            });
        self.list_is_stale()
    }

    /// Build the neighbour list; the rebuild test starts again from zero displacements.
    fn build_list(&mut self) {
        let start = Instant::now();
        self.neighbours.build(&self.particles, &self.domain);
        self.times.list_build += start.elapsed().as_secs_f64();
        self.slab_centres
            .iter_mut()
            .for_each(|centre| *centre = [0.0; 3]);
    }

    /// Make the rebuild test's scratch fit the grains: one record per chunk, slabs one list
    /// cut-off (2 R_max + skin) high.
    fn prepare_slab_scratch(&mut self) {
        let chunks = self.particles.len().div_ceil(CHUNK);
        if self.slab_scratch.len() == chunks && !self.slab_centres.is_empty() {
            return;
        }
        let largest_radius = self.particles.radius.iter().copied().fold(0.0, f64::max);
        let height = (2.0 * largest_radius + self.neighbours.skin).max(f64::MIN_POSITIVE);
        let slabs = SlabDisplacements::new(self.domain.size[2], height);
        self.slab_centres = vec![[0.0; 3]; slabs.len()];
        self.slab_scratch = vec![slabs; chunks];
    }

    /// Whether some pair may have moved more than the skin since the last build, by the chunks'
    /// records of this step (`skin`); the slab centres move to this step's box middles.
    fn list_is_stale(&mut self) -> bool {
        if self.neighbours.reference_positions().len() != self.particles.len() {
            return true;
        }
        let Some((total, rest)) = self.slab_scratch.split_first_mut() else {
            return false;
        };
        for slabs in rest.iter() {
            total.merge(slabs);
        }
        let stale = total.may_exceed(self.neighbours.skin, &self.slab_centres);
        total.box_middles(&mut self.slab_centres);
        stale
    }

    /// In one pass: v(t + dt/2) = v + (dt/2) F/m, x += dt v(t + dt/2), and the predicted
    /// v* = v(t + dt/2) + (dt/2) F/m (likewise for the spin, without a position); with a fluid,
    /// the exchange impulse of the step's first half is booked as delivered. Each chunk records
    /// its grains' displacements since the last list build for the rebuild test (`skin`; fixed
    /// grains count with zero).
    fn kick_drift_predict(&mut self, dt: f64) {
        self.prepare_slab_scratch();
        let chunks_per_task = self.chunks_per_task();
        let impulses = chunk_impulses(&mut self.fluid, self.particles.len(), true);
        let p = &mut self.particles;
        let start = StepStart {
            domain: &self.domain,
            dt,
            held: &p.held,
            inverse_mass: &self.inverse_mass,
            inertia: &p.inertia,
            reference: self.neighbours.reference_positions(),
            centres: &self.slab_centres,
        };
        p.position
            .par_chunks_mut(CHUNK)
            .zip(p.velocity.par_chunks_mut(CHUNK))
            .zip(p.angular_velocity.par_chunks_mut(CHUNK))
            .zip(p.force.par_chunks(CHUNK).zip(p.torque.par_chunks(CHUNK)))
            .zip(
                impulses
                    .into_par_iter()
                    .zip(self.slab_scratch.par_iter_mut()),
            )
            .enumerate()
            .with_min_len(chunks_per_task)
            .for_each(
                |(chunk, ((((position, velocity), spin), loads), (impulse, slabs)))| {
                    start.chunk(
                        chunk * CHUNK,
                        (position, velocity, spin),
                        loads,
                        impulse,
                        slabs,
                    );
                },
            );
    }

    /// Chunks per parallel task of the per-grain passes: all of them below
    /// [`SERIAL_PARTICLES`] (waking worker threads costs more than the work they share), one
    /// otherwise.
    fn chunks_per_task(&self) -> usize {
        if self.particles.len() < SERIAL_PARTICLES {
            usize::MAX
        } else {
            1
        }
    }

    /// Contact, wall and body forces on every mobile particle; `dt` integrates the histories
    /// and books the exchange impulse of the step's second half. The pass that gathers the
    /// loads across chunks then ends the step as `ending` says.
    fn compute_forces(&mut self, dt: f64, ending: Ending) {
        // The grains' law by type, for the pair kernel; the walls' law through its enum (a
        // few contacts per step, where a match costs nothing).
        let (law, wall_law) = (self.law, self.wall_law);
        self.statistics = law.dispatch(ForcesWith {
            dem: self,
            wall_law: &wall_law,
            dt,
            ending,
        });
        self.forces_current = true;
    }

    /// Forces on every grain, then the end of the step, in two parallel passes over chunks
    /// of [`CHUNK`] grains ([`DemModel::pair_pass`], [`DemModel::ending_pass`]). Every grain
    /// sums the same contributions in the same order whatever the thread count.
    fn forces_with<L: ContactLaw, W: ContactLaw>(
        &mut self,
        law: &L,
        wall_law: &W,
        dt: f64,
        ending: Ending,
    ) -> ContactStatistics {
        self.neighbours.ensure_partner_index();
        let mut force = std::mem::take(&mut self.particles.force);
        let mut torque = std::mem::take(&mut self.particles.torque);
        let start = Instant::now();
        let statistics = self.pair_pass((law, wall_law), dt, &mut force, &mut torque);
        let middle = Instant::now();
        self.times.pair_forces += (middle - start).as_secs_f64();
        self.prepare_slab_scratch();
        self.ending_pass(dt, ending, &mut force, &mut torque);
        self.times.integration += middle.elapsed().as_secs_f64();
        self.particles.force = force;
        self.particles.torque = torque;
        statistics
            .into_iter()
            .fold(ContactStatistics::default(), ContactStatistics::merge)
    }

    /// The force loop: each chunk first sets its grains' body forces, then walks its pairs in
    /// order, adding +F to the owner and -F to the partner — directly when the partner is in
    /// the chunk, otherwise into the pair's slot of the chunk's `partner_loads`, which the
    /// ending pass adds to the partners in chunk and slot order. Returns each chunk's contact
    /// statistics.
    fn pair_pass<L: ContactLaw, W: ContactLaw>(
        &mut self,
        (law, wall_law): (&L, &W),
        dt: f64,
        force: &mut [[f64; 3]],
        torque: &mut [[f64; 3]],
    ) -> Vec<ContactStatistics> {
        let chunks_per_task = self.chunks_per_task();
        let chunk_count = self.neighbours.chunks.len();
        // The fluid's inputs are read; its exchange force and delivered impulse are written per
        // chunk, in the same pass.
        let (fluid, exchange_outputs): (Option<FluidInputs>, Vec<Option<ExchangeOutputs>>) =
            match &mut self.fluid {
                Some(load) => (
                    Some(FluidInputs {
                        external: &load.external,
                        exchange: &load.exchange,
                        drag_coefficient: &load.drag_coefficient,
                        fluid_velocity: &load.fluid_velocity,
                    }),
                    load.exchange_force
                        .chunks_mut(CHUNK)
                        .zip(load.exchange_impulse.chunks_mut(CHUNK))
                        .map(|(force, impulse)| Some(ExchangeOutputs { force, impulse }))
                        .collect(),
                ),
                None => (None, (0..chunk_count).map(|_| None).collect()),
            };
        let force_loop = ForceLoop {
            particles: &self.particles,
            domain: &self.domain,
            body_acceleration: add(self.gravity, self.body_acceleration),
            settling_damping: self.settling_damping,
            fluid,
            lubrication: self.lubrication.as_ref(),
            wet: self.wet_restitution.as_ref(),
            law,
            wall_law,
            dt,
            counted: self.counted_grains.unwrap_or(usize::MAX),
        };
        force
            .par_chunks_mut(CHUNK)
            .zip(torque.par_chunks_mut(CHUNK))
            .zip(self.neighbours.chunks.par_iter_mut())
            .zip(self.wall_history.par_chunks_mut(CHUNK))
            .zip(exchange_outputs.into_par_iter())
            .enumerate()
            .with_min_len(chunks_per_task)
            // One pair batch per parallel task, not per chunk (it is 18 kB to set up).
            .map_init(
                PairBatch::new,
                |batch, (chunk, ((((force, torque), list), wall_history), exchange))| {
                    let mut outputs = ChunkOutputs {
                        force,
                        torque,
                        wall_history,
                        exchange,
                    };
                    force_loop.chunk(chunk * CHUNK, list, batch, &mut outputs)
                },
            )
            .collect()
    }

    /// The pass that ends the step: each grain gathers its loads from the other chunks, then,
    /// as `ending` says, takes the final kick and begins the next step.
    fn ending_pass(
        &mut self,
        dt: f64,
        ending: Ending,
        force: &mut [[f64; 3]],
        torque: &mut [[f64; 3]],
    ) {
        let chunks_per_task = self.chunks_per_task();
        let (correct, begin_next) = (ending != Ending::Plain, ending == Ending::KickAndBeginNext);
        let impulses = chunk_impulses(&mut self.fluid, self.particles.len(), begin_next);
        let chunks = &self.neighbours.chunks;
        let Particles {
            position,
            velocity,
            angular_velocity,
            held,
            inertia,
            ..
        } = &mut self.particles;
        let start = StepStart {
            domain: &self.domain,
            dt,
            held,
            inverse_mass: &self.inverse_mass,
            inertia,
            reference: self.neighbours.reference_positions(),
            centres: &self.slab_centres,
        };
        let (previous_force, previous_torque) = (&self.previous_force, &self.previous_torque);
        let half_step = 0.5 * dt;
        force
            .par_chunks_mut(CHUNK)
            .zip(torque.par_chunks_mut(CHUNK))
            .zip(self.neighbours.incoming_loads().par_iter())
            .zip(velocity.par_chunks_mut(CHUNK))
            .zip(angular_velocity.par_chunks_mut(CHUNK))
            .zip(position.par_chunks_mut(CHUNK))
            .zip(
                impulses
                    .into_par_iter()
                    .zip(self.slab_scratch.par_iter_mut()),
            )
            .enumerate()
            .with_min_len(chunks_per_task)
            .for_each(
                |(chunk, ((((((force, torque), incoming), velocity), spin), position), next))| {
                    for load in incoming {
                        let value = &chunks[load.source as usize].partner_loads[load.slot as usize];
                        let local = load.particle as usize;
                        force[local] = add(force[local], value.force);
                        torque[local] = add(torque[local], value.torque);
                    }
                    let first = chunk * CHUNK;
                    for (local, held) in start.held[first..first + force.len()].iter().enumerate() {
                        let i = first + local;
                        if *held {
                            force[local] = [0.0; 3];
                            torque[local] = [0.0; 3];
                        } else if correct {
                            // The final kick: v = v* + (dt/2) (F_new - F_old)/m, likewise the spin.
                            let change = sub(force[local], previous_force[i]);
                            let factor = half_step * start.inverse_mass[i];
                            velocity[local] = add(velocity[local], scale(change, factor));
                            let change = sub(torque[local], previous_torque[i]);
                            let factor = half_step / start.inertia[i];
                            spin[local] = add(spin[local], scale(change, factor));
                        }
                    }
                    if begin_next {
                        let (impulse, slabs) = next;
                        let grains = (position, velocity, spin);
                        start.chunk(first, grains, (force, torque), impulse, slabs);
                    }
                },
            );
    }
}
