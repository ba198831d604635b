//! What a domain decomposition (`crate::parallel`) needs of a [`DemModel`]: the whole state of
//! one grain as a record that can travel to another process, a model rebuilt from such records,
//! and the tangential histories of its pairs keyed by the grains' ids (the steps that refresh
//! ghosts between the drift and the forces are [`DemModel::advance_with`]).
//!
//! A record is a flat run of `f64` (ids and counts as their bit patterns), so that every
//! message between ranks is one buffer of one type.

use std::collections::HashMap;

use super::Following;
use super::contact::ContactHistory;
use super::{DemModel, FluidLoad, Particles};

/// The state of one grain: the particle's arrays, the model's per-grain arrays and, when
/// coupled, its fluid load.
#[derive(Clone, Debug, PartialEq)]
pub struct GrainState {
    pub id: u64,
    pub position: [f64; 3],
    pub velocity: [f64; 3],
    pub angular_velocity: [f64; 3],
    pub force: [f64; 3],
    pub torque: [f64; 3],
    pub radius: f64,
    pub mass: f64,
    pub inertia: f64,
    pub fixed: bool,
    /// Contact histories with the [bottom, top] walls.
    pub wall_history: [ContactHistory; 2],
    /// Force and torque of the previous evaluation, for the final kick (N, N m).
    pub previous_force: [f64; 3],
    pub previous_torque: [f64; 3],
    /// The grain's part of the fluid load, when coupled.
    pub load: Option<GrainLoad>,
}

/// One grain's entries of a [`FluidLoad`] (units there).
#[derive(Clone, Debug, PartialEq)]
pub struct GrainLoad {
    pub external: [f64; 3],
    pub exchange: [f64; 3],
    pub drag_coefficient: f64,
    pub fluid_velocity: [f64; 3],
    pub added_mass: f64,
    pub exchange_force: [f64; 3],
    pub exchange_impulse: [f64; 3],
    pub turbulent_velocity: [f64; 3],
    pub walk_state: [f64; 3],
    pub walk_draws: u64,
    pub walk_following: Following,
}

/// Values in an encoded [`GrainState`] without a load, and those a load adds.
const GRAIN_VALUES: usize = 1 + 5 * 3 + 4 + 2 * ContactHistory::VALUES + 2 * 3;
const LOAD_VALUES: usize = 7 * 3 + 5;

impl GrainState {
    /// Values one encoded grain takes, with or without a fluid load.
    pub fn encoded_len(coupled: bool) -> usize {
        GRAIN_VALUES + if coupled { LOAD_VALUES } else { 0 }
    }

    /// Append the record to `out` ([`GrainState::encoded_len`] values).
    pub fn encode(&self, out: &mut Vec<f64>) {
        out.push(f64::from_bits(self.id));
        for vector in [
            self.position,
            self.velocity,
            self.angular_velocity,
            self.force,
            self.torque,
        ] {
            out.extend_from_slice(&vector);
        }
        out.extend_from_slice(&[
            self.radius,
            self.mass,
            self.inertia,
            f64::from(u8::from(self.fixed)),
        ]);
        for history in &self.wall_history {
            out.extend_from_slice(&history.values());
        }
        for vector in [self.previous_force, self.previous_torque] {
            out.extend_from_slice(&vector);
        }
        if let Some(load) = &self.load {
            for vector in [
                load.external,
                load.exchange,
                load.fluid_velocity,
                load.exchange_force,
                load.exchange_impulse,
                load.turbulent_velocity,
                load.walk_state,
            ] {
                out.extend_from_slice(&vector);
            }
            out.extend_from_slice(&[
                load.drag_coefficient,
                load.added_mass,
                f64::from_bits(load.walk_draws),
                load.walk_following.velocity,
                load.walk_following.coupling,
            ]);
        }
    }

    /// The record at the start of `values` (as [`GrainState::encode`] wrote it).
    pub fn decode(values: &[f64], coupled: bool) -> GrainState {
        let vector = |at: usize| [values[at], values[at + 1], values[at + 2]];
        let load = coupled.then(|| {
            let base = GRAIN_VALUES;
            GrainLoad {
                external: vector(base),
                exchange: vector(base + 3),
                fluid_velocity: vector(base + 6),
                exchange_force: vector(base + 9),
                exchange_impulse: vector(base + 12),
                turbulent_velocity: vector(base + 15),
                walk_state: vector(base + 18),
                drag_coefficient: values[base + 21],
                added_mass: values[base + 22],
                walk_draws: values[base + 23].to_bits(),
                walk_following: Following {
                    velocity: values[base + 24],
                    coupling: values[base + 25],
                },
            }
        });
        GrainState {
            id: values[0].to_bits(),
            position: vector(1),
            velocity: vector(4),
            angular_velocity: vector(7),
            force: vector(10),
            torque: vector(13),
            radius: values[16],
            mass: values[17],
            inertia: values[18],
            fixed: values[19] != 0.0,
            wall_history: [
                ContactHistory::from_values(&values[20..]),
                ContactHistory::from_values(&values[24..]),
            ],
            previous_force: vector(28),
            previous_torque: vector(31),
            load,
        }
    }
}

impl DemModel {
    /// The whole state of grain `i`.
    pub fn grain_state(&self, i: usize) -> GrainState {
        let p = &self.particles;
        let load = self.fluid.as_ref().map(|load| GrainLoad {
            external: load.external[i],
            exchange: load.exchange[i],
            drag_coefficient: load.drag_coefficient[i],
            fluid_velocity: load.fluid_velocity[i],
            added_mass: load.added_mass[i],
            exchange_force: load.exchange_force[i],
            exchange_impulse: load.exchange_impulse[i],
            turbulent_velocity: load.turbulent_velocity[i],
            walk_state: load.walk_state[i],
            walk_draws: load.walk_draws[i],
            walk_following: load.walk_following[i],
        });
        GrainState {
            id: p.id[i],
            position: p.position[i],
            velocity: p.velocity[i],
            angular_velocity: p.angular_velocity[i],
            force: p.force[i],
            torque: p.torque[i],
            radius: p.radius[i],
            mass: p.mass[i],
            inertia: p.inertia[i],
            fixed: p.fixed[i],
            wall_history: self.wall_history[i],
            previous_force: self.previous_force[i],
            previous_torque: self.previous_torque[i],
            load,
        }
    }

    /// Make `grains`, in this order, the model's grains, and rebuild the neighbour list with
    /// the pair histories of `histories` (keyed by [`pair_key`]; pairs not in it start at
    /// zero). The forces stay current: each record carries the last evaluation's.
    pub fn replace_grains(
        &mut self,
        grains: &[GrainState],
        histories: &HashMap<(u64, u64), ContactHistory>,
    ) {
        self.set_grains(grains);
        self.build_list();
        self.neighbours.set_histories(&self.particles, histories);
    }

    /// Make `grains`, in this order, the model's grains, without a neighbour list (the next
    /// step builds one, with zero histories), every grain awake. The forces stay current.
    pub fn set_grains(&mut self, grains: &[GrainState]) {
        let mut particles = Particles::default();
        let coupled = grains.first().is_some_and(|grain| grain.load.is_some());
        let mut load = coupled.then(|| FluidLoad::zero(0));
        self.wall_history.clear();
        self.previous_force.clear();
        self.previous_torque.clear();
        for grain in grains {
            particles.id.push(grain.id);
            particles.position.push(grain.position);
            particles.velocity.push(grain.velocity);
            particles.angular_velocity.push(grain.angular_velocity);
            particles.force.push(grain.force);
            particles.torque.push(grain.torque);
            particles.radius.push(grain.radius);
            particles.mass.push(grain.mass);
            particles.inertia.push(grain.inertia);
            particles.fixed.push(grain.fixed);
            particles.held.push(grain.fixed);
            self.wall_history.push(grain.wall_history);
            self.previous_force.push(grain.previous_force);
            self.previous_torque.push(grain.previous_torque);
            if let (Some(load), Some(grain)) = (&mut load, &grain.load) {
                load.external.push(grain.external);
                load.exchange.push(grain.exchange);
                load.drag_coefficient.push(grain.drag_coefficient);
                load.fluid_velocity.push(grain.fluid_velocity);
                load.added_mass.push(grain.added_mass);
                load.exchange_force.push(grain.exchange_force);
                load.exchange_impulse.push(grain.exchange_impulse);
                load.turbulent_velocity.push(grain.turbulent_velocity);
                load.walk_state.push(grain.walk_state);
                load.walk_draws.push(grain.walk_draws);
                load.walk_following.push(grain.walk_following);
            }
        }
        self.particles = particles;
        if self.fluid.is_some() || load.is_some() {
            self.fluid = Some(load.unwrap_or_else(|| FluidLoad::zero(grains.len())));
        }
        self.update_inverse_mass();
        if let Some(sleep) = &mut self.sleep {
            sleep.restart(grains.len());
        }
        self.neighbours.clear();
        self.slab_scratch.clear();
        self.slab_centres.clear();
    }

    /// The nonzero contact histories of the listed pairs, keyed by [`pair_key`].
    pub fn histories_by_id(&self) -> HashMap<(u64, u64), ContactHistory> {
        self.neighbours.histories_by_id(&self.particles)
    }
}

/// The key of the pair of grains `a` and `b`: their ids, smaller first.
pub fn pair_key(a: u64, b: u64) -> (u64, u64) {
    (a.min(b), a.max(b))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grain(load: bool) -> GrainState {
        let mut next = 0.0;
        let mut value = || {
            next += 1.25;
            next
        };
        let mut vector = || [value(), value(), value()];
        GrainState {
            id: u64::MAX - 7,
            position: vector(),
            velocity: vector(),
            angular_velocity: vector(),
            force: vector(),
            torque: vector(),
            radius: 1e-4,
            mass: 2e-8,
            inertia: 3e-17,
            fixed: true,
            wall_history: [
                ContactHistory {
                    stretch: vector(),
                    damping_scale: 0.375,
                },
                ContactHistory {
                    stretch: vector(),
                    damping_scale: 2.5,
                },
            ],
            previous_force: vector(),
            previous_torque: vector(),
            load: load.then(|| GrainLoad {
                external: vector(),
                exchange: vector(),
                drag_coefficient: 4e-5,
                fluid_velocity: vector(),
                added_mass: 5e-9,
                exchange_force: vector(),
                exchange_impulse: vector(),
                turbulent_velocity: vector(),
                walk_state: vector(),
                walk_draws: u64::MAX - 3,
                walk_following: Following {
                    velocity: -0.25,
                    coupling: 0.75,
                },
            }),
        }
    }

    #[test]
    fn a_record_reads_back_as_it_was_written() {
        for coupled in [false, true] {
            let grain = grain(coupled);
            let mut values = Vec::new();
            grain.encode(&mut values);
            assert_eq!(values.len(), GrainState::encoded_len(coupled));
            assert_eq!(GrainState::decode(&values, coupled), grain);
        }
    }
}
