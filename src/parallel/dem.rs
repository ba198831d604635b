//! A DEM model decomposed into slabs: this rank's grains and its ghosts in one [`DemModel`],
//! and the steps that keep the ghosts exact (see the module above for the scheme). [`Slabs`]
//! is the bookkeeping, which works on a model it is handed; [`DecomposedDem`] holds both, for
//! the DEM alone.
//!
//! One step of `dt`:
//! 1. kick, drift and predicted velocity of every local grain (fused with the end of the step
//!    before, [`DemModel::advance_with`]);
//! 2. the ghosts' position, velocity and spin from their owners (9 values a ghost);
//! 3. if the rebuild test (`particles::skin`) fails on any rank, over its grains and ghosts
//!    after the refresh, or (the DEM alone) an owned grain lies more than a halo outside its
//!    slab: migration (the DEM alone) or new ghosts (coupled), and a new neighbour list, on
//!    every rank;
//! 4. forces and the final kick.
//!
//! Coupled to a fluid, the coupling's per-grain arrays of one fluid step follow the owned
//! grains in their order, so grains change owner only between fluid steps
//! ([`Slabs::migrate`]); the coupling sees the owned grains alone (the ghosts are taken before
//! the sub-steps and shed after them, [`Slabs::advance_coupled`]), and within the sub-steps
//! the ghosts are chosen afresh at each list build with the halo widened by the distance the
//! owned grains have drifted out of their slabs.
//!
//! The grains a rank owns come first in its arrays, in Morton order of their cells (ties by
//! id), then its ghosts, grouped by the peer that sent them in increasing rank order, each group
//! in its sender's order.

use std::collections::{HashMap, HashSet};
use std::ops::Range;
use std::time::Instant;

use crate::particles::contact::ContactHistory;
use crate::particles::migration::{GrainState, pair_key};
use crate::particles::{ContactStatistics, DemModel, morton_key};

use super::Decomposition;
use crate::communicator::Communicator;

/// Contact histories keyed by [`pair_key`].
type Histories = HashMap<(u64, u64), ContactHistory>;

/// Values of one pair's history in a message: the two ids, then the history.
const PAIR_VALUES: usize = 2 + ContactHistory::VALUES;

/// Values per ghost refreshed every step: position, velocity, spin.
const GHOST_VALUES: usize = 9;

/// This rank's part of a decomposition: which of the model's grains it owns and which are
/// ghosts, and whom it exchanges them with.
#[derive(Clone)]
pub struct Slabs {
    pub decomposition: Decomposition,
    /// Width of the ghost layer about the slab: the list cut-off 2 R_max + skin (m).
    pub halo: f64,
    rank: usize,
    /// Number of owned grains (the first ones of the model).
    owned: usize,
    /// Ranks this one exchanges ghosts with, increasing.
    peers: Vec<usize>,
    /// Per peer, the owned grains it holds as ghosts, in the order it stores them.
    sends: Vec<Vec<usize>>,
    /// Per peer, where its grains lie among the local ones.
    ghosts: Vec<Range<usize>>,
    /// Per peer, the buffer of the step's ghost refresh (kept, so a step allocates nothing).
    outgoing: Vec<Vec<f64>>,
    /// The pair histories while the ghosts are shed (between the fluid steps of a coupled run).
    held: Option<Histories>,
    /// The undivided model's contact statistics and step count when it was cut: every rank's
    /// statistics are those of all grains until its next force evaluation.
    statistics_when_cut: (ContactStatistics, u64),
    /// Messages and values sent so far, and the grains that changed owner.
    pub traffic: Traffic,
}

/// Counts of the communication of one rank.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Traffic {
    /// Point-to-point messages sent and the f64 values they carried.
    pub messages: u64,
    pub values: u64,
    /// Grains this rank sent to a new owner.
    pub migrated: u64,
    /// Collective list builds with new ghosts.
    pub rebuilds: u64,
    /// Wall time in exchanges and reductions (s).
    pub seconds: f64,
}

impl Slabs {
    /// Cut `model`, which every rank holds whole (as each reads the same case), into slabs
    /// along `axis`: the model keeps this rank's grains and takes ghosts from its peers.
    pub fn new(model: &mut DemModel, axis: usize, comm: &dyn Communicator) -> Slabs {
        let decomposition = Decomposition::new(&model.domain, axis, comm.size());
        let largest_radius = model.particles.radius.iter().copied().fold(0.0, f64::max);
        let halo = 2.0 * largest_radius + model.neighbours.skin;
        let rank = comm.rank();
        let histories = model.histories_by_id();
        let owned: Vec<GrainState> = (0..model.particles.len())
            .filter(|&i| decomposition.owner(model.particles.position[i]) == rank)
            .map(|i| model.grain_state(i))
            .collect();
        let mut slabs = Slabs {
            peers: decomposition.peers(rank, halo),
            decomposition,
            halo,
            rank,
            owned: 0,
            sends: Vec::new(),
            ghosts: Vec::new(),
            outgoing: Vec::new(),
            held: None,
            statistics_when_cut: (model.statistics, model.steps),
            traffic: Traffic::default(),
        };
        slabs.take_ghosts(model, sorted(owned), &histories, 0.0, comm);
        slabs
    }

    /// Number of grains this rank owns.
    pub fn owned_count(&self) -> usize {
        self.owned
    }

    /// `count` steps of `dt` (s) of the DEM alone, every rank together; grains change owner
    /// at the list builds.
    pub fn advance(&mut self, model: &mut DemModel, dt: f64, count: u64, comm: &dyn Communicator) {
        model.advance_with(dt, count, &mut |model| {
            self.refresh_ghosts(model, comm);
            let stale_here =
                model.list_needs_rebuild_from(self.owned) || self.some_grain_drifted(model);
            if self.all_agree(stale_here, comm) {
                let histories = model.histories_by_id();
                let (owned, histories) = self.leave_and_arrive(model, histories, comm);
                self.take_ghosts(model, owned, &histories, 0.0, comm);
            }
        });
    }

    /// `count` DEM sub-steps of `dt` (s) of a coupled step: the ghosts are taken first and
    /// shed at the end, the owned grains keep their order, and every list build takes new
    /// ghosts.
    pub fn advance_coupled(
        &mut self,
        model: &mut DemModel,
        dt: f64,
        count: u64,
        comm: &dyn Communicator,
    ) {
        let histories = self.held.take().unwrap_or_default();
        let owned = self.owned_states(model);
        self.take_ghosts(model, owned, &histories, 0.0, comm);
        model.advance_with(dt, count, &mut |model| {
            self.refresh_ghosts(model, comm);
            if self.all_agree(model.list_needs_rebuild_from(self.owned), comm) {
                let drift = comm.max(self.largest_drift(model));
                let histories = model.histories_by_id();
                let owned = self.owned_states(model);
                self.take_ghosts(model, owned, &histories, drift, comm);
            }
        });
        self.shed_ghosts(model);
    }

    /// Between the fluid steps of a coupled run: the grains that have left the slab go to their
    /// new owners (with the histories of their pairs) and those that arrived join, in Morton
    /// order; the model holds the owned grains alone.
    pub fn migrate(&mut self, model: &mut DemModel, comm: &dyn Communicator) {
        let histories = self.held.take().unwrap_or_else(|| model.histories_by_id());
        let (owned, histories) = self.leave_and_arrive(model, histories, comm);
        self.owned = owned.len();
        self.sends.clear();
        self.ghosts.clear();
        model.set_grains(&owned);
        model.counted_grains = Some(self.owned);
        self.held = Some(histories);
    }

    /// Drop the ghosts, keeping the histories of the local pairs for when they come back.
    pub fn shed_ghosts(&mut self, model: &mut DemModel) {
        self.held = Some(model.histories_by_id());
        let owned = self.owned_states(model);
        model.set_grains(&owned);
        self.sends.clear();
        self.ghosts.clear();
    }

    /// Every owned grain of every rank, sorted by id, on every rank (for outputs and checks).
    pub fn gather(&self, model: &DemModel, comm: &dyn Communicator) -> Vec<GrainState> {
        let coupled = model.fluid.is_some();
        let mut mine = Vec::with_capacity(self.owned * GrainState::encoded_len(coupled));
        for i in 0..self.owned {
            model.grain_state(i).encode(&mut mine);
        }
        let mut grains: Vec<GrainState> = comm
            .all_gather(&mine)
            .iter()
            .flat_map(|values| decode_all(values, coupled))
            .collect();
        grains.sort_by_key(|grain| grain.id);
        grains
    }

    /// The whole model as one process would hold it, on every rank: every grain with its
    /// state, sorted by id, and the histories of every pair. A checkpoint of it restarts on any
    /// number of ranks ([`Slabs::new`]) or as one process.
    pub fn gather_model(&self, model: &DemModel, comm: &dyn Communicator) -> DemModel {
        let grains = self.gather(model, comm);
        let owned: HashSet<u64> = model.particles.id[..self.owned].iter().copied().collect();
        let local = match &self.held {
            Some(held) => held.clone(),
            None => model.histories_by_id(),
        };
        let mut mine = Vec::new();
        for (&(a, b), history) in &local {
            if owned.contains(&a) || owned.contains(&b) {
                mine.extend_from_slice(&[f64::from_bits(a), f64::from_bits(b)]);
                mine.extend_from_slice(&history.values());
            }
        }
        let mut histories = HashMap::new();
        for values in comm.all_gather(&mine) {
            for pair in values.chunks_exact(PAIR_VALUES) {
                let key = pair_key(pair[0].to_bits(), pair[1].to_bits());
                histories.insert(key, ContactHistory::from_values(&pair[2..]));
            }
        }
        let mut whole = model.clone();
        whole.replace_grains(&grains, &histories);
        whole.counted_grains = None;
        let (cut, steps) = self.statistics_when_cut;
        whole.statistics = if model.steps == steps {
            cut
        } else {
            whole_statistics(&model.statistics, comm)
        };
        whole
    }

    /// Whether `flag` is set on any rank, timed as communication.
    fn all_agree(&mut self, flag: bool, comm: &dyn Communicator) -> bool {
        let start = Instant::now();
        let any = comm.any(flag);
        self.traffic.seconds += start.elapsed().as_secs_f64();
        any
    }

    /// Whether an owned grain lies more than a halo outside the slab. The list stays valid
    /// (pairs are found by their relative motion, `particles::skin`, and ghosts follow their
    /// owners), but a grain must change owner before it could reach beyond the next slab, and
    /// the slabs should keep their share of the work.
    fn some_grain_drifted(&self, model: &DemModel) -> bool {
        self.largest_drift(model) > self.halo
    }

    /// How far the owned grains lie outside the slab at most (m).
    fn largest_drift(&self, model: &DemModel) -> f64 {
        model.particles.position[..self.owned]
            .iter()
            .map(|&position| self.decomposition.distance_to_slab(position, self.rank))
            .fold(0.0, f64::max)
    }

    fn owned_states(&self, model: &DemModel) -> Vec<GrainState> {
        (0..self.owned).map(|i| model.grain_state(i)).collect()
    }

    /// Copy the owners' position, velocity and spin into the ghosts.
    fn refresh_ghosts(&mut self, model: &mut DemModel, comm: &dyn Communicator) {
        let start = Instant::now();
        let p = &model.particles;
        self.outgoing.resize_with(self.sends.len(), Vec::new);
        for (message, send) in self.outgoing.iter_mut().zip(&self.sends) {
            message.clear();
            for &i in send {
                message.extend_from_slice(&p.position[i]);
                message.extend_from_slice(&p.velocity[i]);
                message.extend_from_slice(&p.angular_velocity[i]);
            }
        }
        let messages = std::mem::take(&mut self.outgoing);
        self.count_sent(&messages);
        let received = comm.exchange(&self.peers, &messages);
        self.outgoing = messages;
        let p = &mut model.particles;
        for (range, values) in self.ghosts.iter().zip(&received) {
            assert_eq!(
                values.len(),
                range.len() * GHOST_VALUES,
                "ghost message size"
            );
            for (i, state) in range.clone().zip(values.chunks_exact(GHOST_VALUES)) {
                p.position[i] = [state[0], state[1], state[2]];
                p.velocity[i] = [state[3], state[4], state[5]];
                p.angular_velocity[i] = [state[6], state[7], state[8]];
            }
        }
        self.traffic.seconds += start.elapsed().as_secs_f64();
    }

    /// Send the owned grains that left the slab to their new owners with the histories of
    /// their pairs (from `histories`, the local ones) and take those that arrived: the new
    /// owned grains in Morton order, and the histories with the arrivals' ones put first.
    fn leave_and_arrive(
        &mut self,
        model: &DemModel,
        mut histories: Histories,
        comm: &dyn Communicator,
    ) -> (Vec<GrainState>, Histories) {
        let start = Instant::now();
        let coupled = model.fluid.is_some();
        let mut kept = Vec::with_capacity(self.owned);
        let mut leaving: Vec<Vec<GrainState>> = vec![Vec::new(); self.peers.len()];
        let mut destination: HashMap<u64, usize> = HashMap::new();
        for i in 0..self.owned {
            let grain = model.grain_state(i);
            let owner = self.decomposition.owner(grain.position);
            if owner == self.rank {
                kept.push(grain);
                continue;
            }
            let Some(peer) = self.peers.iter().position(|&p| p == owner) else {
                panic!(
                    "grain {} crossed more than one slab ({} m wide) between two list builds",
                    grain.id,
                    self.decomposition.width()
                );
            };
            destination.insert(grain.id, peer);
            leaving[peer].push(grain);
        }
        let mut messages: Vec<Vec<f64>> = leaving
            .iter()
            .map(|grains| {
                let mut message = vec![grains.len() as f64];
                for grain in grains {
                    grain.encode(&mut message);
                }
                message
            })
            .collect();
        let mut pair_counts = vec![0usize; self.peers.len()];
        let mut pair_values: Vec<Vec<f64>> = vec![Vec::new(); self.peers.len()];
        for (&(a, b), history) in &histories {
            let mut peers: Vec<usize> = [a, b]
                .iter()
                .filter_map(|id| destination.get(id).copied())
                .collect();
            peers.dedup();
            for peer in peers {
                pair_counts[peer] += 1;
                pair_values[peer].extend_from_slice(&[f64::from_bits(a), f64::from_bits(b)]);
                pair_values[peer].extend_from_slice(&history.values());
            }
        }
        for ((message, count), values) in messages.iter_mut().zip(pair_counts).zip(pair_values) {
            message.push(count as f64);
            message.extend(values);
        }
        self.traffic.migrated += destination.len() as u64;
        self.count_sent(&messages);
        let received = comm.exchange(&self.peers, &messages);
        for message in &received {
            let (grains, carried) = decode_migration(message, coupled);
            kept.extend(grains);
            // The sender owned these grains: its histories of their pairs are the true ones.
            histories.extend(carried);
        }
        self.traffic.seconds += start.elapsed().as_secs_f64();
        (sorted(kept), histories)
    }

    /// Make `owned` (in this order) this rank's grains, take as ghosts the peers' grains
    /// within the halo plus `drift` (m) of the slab, and rebuild the model's arrays and list
    /// with `histories`.
    fn take_ghosts(
        &mut self,
        model: &mut DemModel,
        owned: Vec<GrainState>,
        histories: &Histories,
        drift: f64,
        comm: &dyn Communicator,
    ) {
        let start = Instant::now();
        let reach = self.halo + drift;
        self.peers = self.decomposition.peers(self.rank, reach);
        self.sends = self
            .peers
            .iter()
            .map(|&peer| {
                (0..owned.len())
                    .filter(|&i| {
                        self.decomposition.distance_to_slab(owned[i].position, peer) < reach
                    })
                    .collect()
            })
            .collect();
        let messages: Vec<Vec<f64>> = self
            .sends
            .iter()
            .map(|send| {
                let mut message = Vec::new();
                for &i in send {
                    owned[i].encode(&mut message);
                }
                message
            })
            .collect();
        self.count_sent(&messages);
        let received = comm.exchange(&self.peers, &messages);
        self.owned = owned.len();
        self.ghosts.clear();
        let coupled = model.fluid.is_some();
        let mut grains = owned;
        for values in &received {
            let first = grains.len();
            grains.extend(decode_all(values, coupled));
            self.ghosts.push(first..grains.len());
        }
        self.traffic.rebuilds += 1;
        self.traffic.seconds += start.elapsed().as_secs_f64();
        model.replace_grains(&grains, histories);
        model.counted_grains = Some(self.owned);
    }

    fn count_sent(&mut self, messages: &[Vec<f64>]) {
        self.traffic.messages += messages.len() as u64;
        self.traffic.values += messages.iter().map(|m| m.len() as u64).sum::<u64>();
    }
}

/// The DEM alone, decomposed: this rank's model (owned grains first, then the ghosts) and its
/// slabs.
pub struct DecomposedDem {
    pub model: DemModel,
    pub slabs: Slabs,
}

impl DecomposedDem {
    /// This rank's part of `model`, which every rank holds whole, in slabs along `axis`.
    pub fn new(mut model: DemModel, axis: usize, comm: &dyn Communicator) -> DecomposedDem {
        let slabs = Slabs::new(&mut model, axis, comm);
        DecomposedDem { model, slabs }
    }

    /// Number of grains this rank owns.
    pub fn owned_count(&self) -> usize {
        self.slabs.owned_count()
    }

    /// Number of ghosts this rank holds.
    pub fn ghost_count(&self) -> usize {
        self.model.particles.len() - self.slabs.owned_count()
    }

    /// `count` steps of `dt` (s), every rank together.
    pub fn advance(&mut self, dt: f64, count: u64, comm: &dyn Communicator) {
        self.slabs.advance(&mut self.model, dt, count, comm);
    }

    /// Every grain of every rank, sorted by id, on every rank.
    pub fn gather(&self, comm: &dyn Communicator) -> Vec<GrainState> {
        self.slabs.gather(&self.model, comm)
    }

    /// The whole model, on every rank ([`Slabs::gather_model`]).
    pub fn gather_model(&self, comm: &dyn Communicator) -> DemModel {
        self.slabs.gather_model(&self.model, comm)
    }
}

/// The contact statistics of all ranks from each rank's own (`DemModel::counted_grains`):
/// counts and the walls' force summed in rank order, the largest overlap.
fn whole_statistics(own: &ContactStatistics, comm: &dyn Communicator) -> ContactStatistics {
    let [x, y, z] = own.wall_force;
    let mut sums = [own.pair_contacts as f64, own.wall_contacts as f64, x, y, z];
    comm.sum(&mut sums);
    let [pairs, walls, x, y, z] = sums;
    ContactStatistics {
        pair_contacts: pairs as usize,
        wall_contacts: walls as usize,
        max_relative_overlap: comm.max(own.max_relative_overlap),
        wall_force: [x, y, z],
    }
}

/// Grains in Morton order of their cells (one largest diameter wide), ties by id.
fn sorted(mut grains: Vec<GrainState>) -> Vec<GrainState> {
    let largest_radius = grains.iter().map(|grain| grain.radius).fold(0.0, f64::max);
    let cell = (2.0 * largest_radius).max(f64::MIN_POSITIVE);
    grains.sort_by_key(|grain| (morton_key(grain.position, cell), grain.id));
    grains
}

/// The grains of a message of whole records.
fn decode_all(values: &[f64], coupled: bool) -> Vec<GrainState> {
    values
        .chunks_exact(GrainState::encoded_len(coupled))
        .map(|record| GrainState::decode(record, coupled))
        .collect()
}

/// Contact histories keyed by [`pair_key`].
type PairHistories = Vec<((u64, u64), ContactHistory)>;

/// A migration message: its grains, then the histories of their pairs.
fn decode_migration(message: &[f64], coupled: bool) -> (Vec<GrainState>, PairHistories) {
    let length = GrainState::encoded_len(coupled);
    let grain_count = message[0] as usize;
    let grains_end = 1 + grain_count * length;
    let grains = decode_all(&message[1..grains_end], coupled);
    let pairs = message[grains_end] as usize;
    let histories = message[grains_end + 1..]
        .chunks_exact(PAIR_VALUES)
        .take(pairs)
        .map(|pair| {
            let key = pair_key(pair[0].to_bits(), pair[1].to_bits());
            (key, ContactHistory::from_values(&pair[2..]))
        })
        .collect();
    (grains, histories)
}
