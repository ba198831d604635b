//! The force loop of one DEM evaluation over chunks of grains, and the pass that ends a
//! velocity-Verlet step (see [`super::DemModel`]): body and fluid forces, the pairs of each
//! chunk in batches ([`super::pairs`]), the walls, and the kick, drift and prediction of the
//! next step with the record for the rebuild test ([`super::skin`]).

use super::contact::{
    ContactForce, ContactHistory, ContactLaw, WetRestitution, add, cross, dashpot_factor, dot,
    scale, sub,
};
use super::neighbours::{NeighbourChunk, PairLoad};
use super::pairs::PairBatch;
use super::sieve::{Sieve, SiftCursor};
use super::skin::{self, SlabDisplacements};
use super::{
    CHUNK, ContactStatistics, FluidLoad, Grain, Lubrication, ParticleBox, Particles, Wall,
    wall_contact, wall_gap,
};

/// How the pass that gathers the loads across chunks ends a force evaluation.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Ending {
    /// Forces only (the evaluation before the first step).
    Plain,
    /// The step's final kick v = v* + (dt/2) (F_new - F_old)/m (likewise the spin).
    Kick,
    /// The final kick, then the next step's kick, drift and prediction and its record for the
    /// rebuild test ([`StepStart::chunk`]), in the same pass.
    KickAndBeginNext,
}

/// One chunk's positions (m), velocities (m/s) and spins (rad/s).
pub(super) type ChunkMotion<'a> = (&'a mut [[f64; 3]], &'a mut [[f64; 3]], &'a mut [[f64; 3]]);

/// What the first part of a velocity-Verlet step reads for every grain: the box and the step
/// (s), the held flags (fixed or asleep), 1 / (mass + added mass) (1/kg), the moments of inertia (kg m^2), and the
/// list's reference positions and slab centres for the rebuild test (`skin`).
pub(super) struct StepStart<'a> {
    pub(super) domain: &'a ParticleBox,
    pub(super) dt: f64,
    pub(super) held: &'a [bool],
    pub(super) inverse_mass: &'a [f64],
    pub(super) inertia: &'a [f64],
    pub(super) reference: &'a [[f64; 3]],
    pub(super) centres: &'a [[f64; 3]],
}

impl StepStart<'_> {
    /// Begin the step for the chunk of grains from `first`, under the chunk's `loads` (force N,
    /// torque N m): book the first half of the exchange impulse, then for every grain not held
    /// v(t + dt/2) = v + (dt/2) F/m, x += dt v(t + dt/2) (wrapped into the box), the predicted
    /// v* = v(t + dt/2) + (dt/2) F/m and w += dt T/I; record every grain's displacement since
    /// the last list build (held grains with zero).
    pub(super) fn chunk(
        &self,
        first: usize,
        (position, velocity, spin): ChunkMotion,
        (force, torque): (&[[f64; 3]], &[[f64; 3]]),
        impulse: ChunkImpulse,
        slabs: &mut SlabDisplacements,
    ) {
        let (domain, dt, half) = (self.domain, self.dt, 0.5 * self.dt);
        if let Some((impulse, exchange_force)) = impulse {
            for (impulse, force) in impulse.iter_mut().zip(exchange_force) {
                *impulse = add(*impulse, scale(*force, half));
            }
        }
        slabs.clear();
        // The slab where a held grain at rest (d = 0) was last recorded: recording d = 0
        // again in the same slab changes no bound, so it is skipped.
        let mut resting_slab = usize::MAX;
        for local in 0..position.len() {
            let i = first + local;
            let x = &mut position[local];
            if !self.held[i] {
                let (v, w) = (&mut velocity[local], &mut spin[local]);
                let dv = scale(force[local], half * self.inverse_mass[i]);
                let half_step = add(*v, dv);
                *x = domain.wrap(add(*x, scale(half_step, dt)));
                *v = add(half_step, dv);
                *w = add(*w, scale(torque[local], dt / self.inertia[i]));
            }
            if let Some(built) = self.reference.get(i) {
                let displacement = skin::displacement(domain, *x, *built);
                if self.held[i] && displacement == [0.0; 3] {
                    let slab = slabs.slab_of(x[2]);
                    if slab == resting_slab {
                        continue;
                    }
                    resting_slab = slab;
                }
                slabs.add(x[2], displacement, self.centres);
            }
        }
    }
}

/// Per chunk of `count` grains, its part of the fluid load's delivered exchange impulse and the
/// exchange force that adds to it, when there is a fluid and `book` is set (None otherwise).
pub(super) fn chunk_impulses(
    fluid: &mut Option<FluidLoad>,
    count: usize,
    book: bool,
) -> Vec<ChunkImpulse<'_>> {
    match (fluid, book) {
        (Some(load), true) => load
            .exchange_impulse
            .chunks_mut(CHUNK)
            .zip(load.exchange_force.chunks(CHUNK))
            .map(Some)
            .collect(),
        _ => (0..count.div_ceil(CHUNK)).map(|_| None).collect(),
    }
}

/// What one evaluation of the force loop reads: the grains, the box, the body forces and the
/// contact laws.
pub(super) struct ForceLoop<'a, L, W> {
    pub(super) particles: &'a Particles,
    pub(super) domain: &'a ParticleBox,
    /// Gravity plus the extra body force per unit mass (m/s^2).
    pub(super) body_acceleration: [f64; 3],
    pub(super) settling_damping: f64,
    pub(super) fluid: Option<FluidInputs<'a>>,
    pub(super) lubrication: Option<&'a Lubrication>,
    pub(super) wet: Option<&'a WetRestitution>,
    pub(super) law: &'a L,
    pub(super) wall_law: &'a W,
    pub(super) dt: f64,
    /// The contacts of grains `0..counted` (as a pair's owner) enter the statistics.
    pub(super) counted: usize,
}

/// One chunk's delivered exchange impulse and the exchange force that adds to it, when coupled.
pub(super) type ChunkImpulse<'a> = Option<(&'a mut [[f64; 3]], &'a [[f64; 3]])>;

/// What the force loop reads of the fluid's load (see [`FluidLoad`]).
pub(super) struct FluidInputs<'a> {
    pub(super) external: &'a [[f64; 3]],
    pub(super) exchange: &'a [[f64; 3]],
    pub(super) drag_coefficient: &'a [f64],
    pub(super) fluid_velocity: &'a [[f64; 3]],
}

/// One chunk's part of the fluid load that the force loop writes: the exchange force at the
/// current velocity and the impulse delivered so far.
pub(super) struct ExchangeOutputs<'a> {
    pub(super) force: &'a mut [[f64; 3]],
    pub(super) impulse: &'a mut [[f64; 3]],
}

/// What the force loop writes for one chunk of grains.
pub(super) struct ChunkOutputs<'a> {
    pub(super) force: &'a mut [[f64; 3]],
    pub(super) torque: &'a mut [[f64; 3]],
    pub(super) wall_history: &'a mut [[ContactHistory; 2]],
    pub(super) exchange: Option<ExchangeOutputs<'a>>,
}

/// The running sums of the force loop over one chunk: the grain whose pairs are being added
/// (an index within the chunk) with its force and torque so far, and the contact statistics.
pub(super) struct ChunkSum {
    pub(super) first: usize,
    pub(super) owner: usize,
    pub(super) owner_force: [f64; 3],
    pub(super) owner_torque: [f64; 3],
    pub(super) statistics: ContactStatistics,
}

impl<L: ContactLaw, W: ContactLaw> ForceLoop<'_, L, W> {
    /// The exchange force `exchange + K (u - v)` on grain i at its current velocity (N).
    #[inline(always)]
    fn exchange_force(&self, fluid: &FluidInputs, i: usize) -> [f64; 3] {
        let slip = sub(fluid.fluid_velocity[i], self.particles.velocity[i]);
        add(fluid.exchange[i], scale(slip, fluid.drag_coefficient[i]))
    }

    /// Set the body forces of the chunk's grains, and with a fluid their exchange forces, whose
    /// impulse over the second half of the step (`dt / 2`) is booked as delivered.
    fn set_body_forces(&self, first: usize, out: &mut ChunkOutputs) {
        let half_step = 0.5 * self.dt;
        for local in 0..out.force.len() {
            let i = first + local;
            let exchange_force = match (&self.fluid, &mut out.exchange) {
                (Some(fluid), Some(exchange)) => {
                    let force = self.exchange_force(fluid, i);
                    exchange.force[local] = force;
                    if half_step > 0.0 {
                        exchange.impulse[local] =
                            add(exchange.impulse[local], scale(force, half_step));
                    }
                    force
                }
                _ => [0.0; 3],
            };
            (out.force[local], out.torque[local]) = self.body_force(i, exchange_force);
        }
    }

    /// Body force and torque on grain i: gravity and the extra body force, the settling
    /// damping, the fluid's forces (`exchange_force` with the external ones); zero on a held
    /// grain (fixed or asleep), whose exchange force still reaches the fluid.
    #[inline(always)]
    fn body_force(&self, i: usize, exchange_force: [f64; 3]) -> ([f64; 3], [f64; 3]) {
        let particles = self.particles;
        if particles.held[i] {
            return ([0.0; 3], [0.0; 3]);
        }
        let mass = particles.mass[i];
        let damping = self.settling_damping;
        let (mut force, torque) = if damping > 0.0 {
            (
                sub(
                    scale(self.body_acceleration, mass),
                    scale(particles.velocity[i], damping * mass),
                ),
                scale(
                    particles.angular_velocity[i],
                    -damping * particles.inertia[i],
                ),
            )
        } else {
            (scale(self.body_acceleration, mass), [0.0; 3])
        };
        if let Some(fluid) = &self.fluid {
            force = add(force, add(fluid.external[i], exchange_force));
        }
        (force, torque)
    }

    /// Forces on the grains `first..first + force.len()` of one chunk: body forces, then the
    /// chunk's pairs in list order (those close enough to touch, or to lubricate, evaluated a
    /// batch at a time, see [`pairs`]), each grain's walls after its own pairs.
    pub(super) fn chunk(
        &self,
        first: usize,
        list: &mut NeighbourChunk,
        batch: &mut PairBatch,
        out: &mut ChunkOutputs,
    ) -> ContactStatistics {
        self.set_body_forces(first, out);
        let mut sum = ChunkSum {
            first,
            owner: 0,
            owner_force: out.force[0],
            owner_torque: out.torque[0],
            statistics: ContactStatistics::default(),
        };
        let NeighbourChunk {
            offsets,
            neighbours,
            history,
            partner_loads,
        } = list;
        // Pairs that do not touch leave their slot and their history at zero.
        partner_loads.fill(PairLoad::default());
        let count = out.force.len();
        let gap = self
            .lubrication
            .map_or(0.0, |lubrication| lubrication.max_gap);
        let sieve = Sieve::new(self.particles, self.domain, gap, first, count);
        let mut cursor = SiftCursor::default();
        let mut offered = 0;
        while !sieve.fill(batch, (offsets, neighbours), &mut cursor) {
            offered = self.add_batch(
                batch,
                (history, offered..cursor.pair),
                partner_loads,
                out,
                &mut sum,
            );
        }
        let listed = neighbours.len();
        self.add_batch(
            batch,
            (history, offered..listed),
            partner_loads,
            out,
            &mut sum,
        );
        self.close_remaining(&mut sum, out);
        sum.statistics
    }

    /// Evaluate a batch of the chunk's pairs and add their loads in list order: to the owner's
    /// running sum, and to the partner directly when it is in the chunk, otherwise into the
    /// pair's slot of `partner_loads`. `offered` are the list's pairs offered since the last
    /// batch: their histories are zeroed once the batch has read its own, and the kept pairs'
    /// new stretches written back. The sums live in local variables (registers) while the
    /// batch is added. Returns the end of `offered`.
    fn add_batch(
        &self,
        batch: &mut PairBatch,
        (history, offered): (&mut [ContactHistory], std::ops::Range<usize>),
        partner_loads: &mut [PairLoad],
        out: &mut ChunkOutputs,
        sum: &mut ChunkSum,
    ) -> usize {
        let first = sum.first;
        batch.gather(self.particles, first, history, self.law.resists_rolling());
        let end = offered.end;
        history[offered].fill(ContactHistory::NONE);
        if batch.len == 0 {
            return end;
        }
        batch.evaluate(self.law, self.wet, self.dt);
        let count = out.force.len();
        let (mut owner, mut owner_force, mut owner_torque) =
            (sum.owner, sum.owner_force, sum.owner_torque);
        let mut statistics = sum.statistics;
        for lane in 0..batch.len {
            while owner < batch.owner[lane] as usize {
                let (force, torque) = (owner_force, owner_torque);
                (out.force[owner], out.torque[owner]) =
                    self.with_walls(first, owner, force, torque, out, &mut statistics);
                owner += 1;
                (owner_force, owner_torque) = (out.force[owner], out.torque[owner]);
            }
            let partner = batch.partner[lane] as usize;
            let (mut force, owner_torque_lane, mut partner_torque) = batch.loads_of(lane);
            let touching = batch.touching[lane];
            if first + owner < self.counted {
                statistics.pair_contacts += touching as usize;
                statistics.max_relative_overlap = statistics
                    .max_relative_overlap
                    .max(batch.relative_overlap[lane]);
            }
            if !touching && let Some(lubrication) = self.lubrication {
                force = lubrication
                    .force(self.particles, self.domain, first + owner, partner)
                    .unwrap_or_default();
                partner_torque = [0.0; 3];
            }
            history[batch.pair[lane] as usize] = batch.history_of(lane);
            owner_force = add(owner_force, force);
            owner_torque = add(owner_torque, owner_torque_lane);
            let load = PairLoad {
                force: scale(force, -1.0),
                torque: partner_torque,
            };
            let local = partner.wrapping_sub(first);
            if local < count {
                out.force[local] = add(out.force[local], load.force);
                out.torque[local] = add(out.torque[local], load.torque);
            } else {
                partner_loads[batch.slot[lane] as usize] = load;
            }
        }
        (sum.owner, sum.owner_force, sum.owner_torque) = (owner, owner_force, owner_torque);
        sum.statistics = statistics;
        batch.len = 0;
        end
    }

    /// Close the sums of the chunk's remaining grains, from the current owner on.
    fn close_remaining(&self, sum: &mut ChunkSum, out: &mut ChunkOutputs) {
        let (force, torque) = (sum.owner_force, sum.owner_torque);
        let first = sum.first;
        (out.force[sum.owner], out.torque[sum.owner]) =
            self.with_walls(first, sum.owner, force, torque, out, &mut sum.statistics);
        for local in sum.owner + 1..out.force.len() {
            let (force, torque) = (out.force[local], out.torque[local]);
            (out.force[local], out.torque[local]) =
                self.with_walls(first, local, force, torque, out, &mut sum.statistics);
        }
    }

    /// The final force and torque of grain `first + local` from its pair sums: its wall
    /// contacts added, if it is mobile and near a wall.
    #[inline(always)]
    fn with_walls(
        &self,
        first: usize,
        local: usize,
        force: [f64; 3],
        torque: [f64; 3],
        out: &mut ChunkOutputs,
        statistics: &mut ContactStatistics,
    ) -> ([f64; 3], [f64; 3]) {
        let i = first + local;
        let history = &mut out.wall_history[local];
        if self.particles.held[i] || !self.near_a_wall(i, history) {
            return (force, torque);
        }
        // Copies, so that the sums' own variables stay in registers.
        let (mut force, mut torque, mut counted) = (force, torque, *statistics);
        let owner = Grain::of(self.particles, i);
        self.walls(&owner, history, &mut force, &mut torque, &mut counted);
        if i < self.counted {
            *statistics = counted;
        }
        (force, torque)
    }

    /// Whether grain i may touch a wall, or still has a wall history to clear.
    #[inline(always)]
    fn near_a_wall(&self, i: usize, history: &[ContactHistory; 2]) -> bool {
        let (z, radius) = (self.particles.position[i][2], self.particles.radius[i]);
        let touches = |wall: Option<Wall>, above: bool| {
            wall.is_some_and(|wall| wall_gap(z, &wall, above) < radius)
        };
        touches(self.domain.bottom, false)
            || touches(self.domain.top, true)
            || *history != [ContactHistory::NONE; 2]
    }

    /// The contacts of a mobile grain with the bottom and top walls.
    #[inline(never)]
    fn walls(
        &self,
        owner: &Grain,
        history: &mut [ContactHistory; 2],
        force: &mut [f64; 3],
        torque: &mut [f64; 3],
        statistics: &mut ContactStatistics,
    ) {
        let walls = [self.domain.bottom, self.domain.top];
        for (side, (wall, history)) in walls.iter().zip(history).enumerate() {
            let Some(wall) = wall else { continue };
            let Some(mut contact) = wall_contact(owner, wall, side == 1) else {
                if *history != ContactHistory::NONE {
                    *history = ContactHistory::NONE;
                }
                continue;
            };
            contact.damping_scale = dashpot_factor(history.damping_scale, self.wet, &contact);
            history.damping_scale = contact.damping_scale;
            let ContactForce { total, tangential } =
                self.wall_law.force(&contact, &mut history.stretch, self.dt);
            *force = add(*force, total);
            *torque = add(
                *torque,
                scale(cross(contact.normal, tangential), owner.radius),
            );
            if self.wall_law.resists_rolling() {
                // A wall does not turn: the grain rolls at its own spin.
                let rolling = self.wall_law.rolling_torque(
                    contact.normal,
                    dot(total, contact.normal),
                    contact.effective_radius,
                    scale(owner.surface_spin, 1.0 / owner.radius),
                );
                *torque = add(*torque, rolling);
            }
            statistics.wall_contacts += 1;
            statistics.wall_force = add(statistics.wall_force, total);
            statistics.max_relative_overlap = statistics
                .max_relative_overlap
                .max(contact.overlap / (2.0 * owner.radius));
        }
    }
}
