//! Neighbour search: a cell list builds a Verlet list of every particle's neighbours within
//! `R_i + R_j + skin`; the model rebuilds it before any pair that was left out could touch (the
//! test is in `skin`), so no contact is missed in between. Cost is linear in N.
//!
//! The list is a half list: a pair appears once, under the grain with the smaller id (its
//! owner), and the force loop applies +F to the owner and -F to the partner — Newton's third law
//! by construction. Each owner's partners are sorted by id, so the order in which contributions
//! are summed depends only on which pairs touch, not on the thread count or on how often the
//! list is rebuilt (see `DemModel::forces_with`).
//!
//! The tangential history of each pair lives beside its neighbour entry; a rebuild merges
//! the old and new sorted lists and carries the history of pairs that are still listed. The list
//! is stored in chunks of [`CHUNK`] particles so that the force loop can take each chunk's
//! history mutably in parallel; a pair whose partner lives in another chunk has a slot for its
//! load on the partner, and an index says, per chunk, where its grains find such loads.

use std::collections::HashMap;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::contact::ContactHistory;
use super::{ParticleBox, Particles};

/// Particles per chunk of the list.
pub const CHUNK: usize = 512;

/// The neighbours and contact histories of [`CHUNK`] consecutive particles.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct NeighbourChunk {
    /// `offsets[i]..offsets[i + 1]` indexes the neighbours of the chunk's i-th particle.
    pub offsets: Vec<usize>,
    /// Neighbour particle indices, sorted by particle id for each particle.
    pub neighbours: Vec<u32>,
    /// The contact history of each pair (its tangential stretch delta_t as seen from its
    /// owner, and its dashpot's factor).
    pub history: Vec<ContactHistory>,
    /// The load of each listed pair whose partner lives in another chunk, in list order (zero
    /// when the pair does not touch): written by the force loop, added to the partners after it.
    #[serde(skip)]
    pub partner_loads: Vec<PairLoad>,
}

/// The force and torque of one pair on its partner grain.
#[derive(Clone, Copy, Debug, Default)]
pub struct PairLoad {
    pub force: [f64; 3],
    pub torque: [f64; 3],
}

/// Where a grain finds one of its loads from a pair owned by another chunk.
#[derive(Clone, Copy, Debug)]
pub struct IncomingLoad {
    /// The owner's chunk and the slot in its `partner_loads`.
    pub source: u32,
    pub slot: u32,
    /// The partner, as an index within its own chunk.
    pub particle: u32,
}

/// Verlet list with skin.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct NeighbourList {
    /// Skin distance (m).
    pub skin: f64,
    pub chunks: Vec<NeighbourChunk>,
    /// Positions at the last build (m), for the displacement check.
    reference: Vec<[f64; 3]>,
    /// Number of builds so far.
    pub builds: u64,
    /// Per chunk, its grains' loads from pairs owned by other chunks, in (source chunk, slot)
    /// order: derived from the list (rebuilt after a checkpoint is read).
    #[serde(skip)]
    incoming: Vec<Vec<IncomingLoad>>,
}

impl NeighbourList {
    /// Check that a list read from a checkpoint fits `count` grains: empty (not built yet) or
    /// one chunk per [`CHUNK`] grains, offsets increasing up to the neighbour count, one history
    /// per neighbour, partner indices in range.
    pub fn check_consistency(&self, count: usize) -> Result<(), String> {
        if self.chunks.is_empty() {
            return Ok(());
        }
        if self.chunks.len() != count.div_ceil(CHUNK) || self.reference.len() != count {
            return Err(format!(
                "a neighbour list of {} chunks and {} reference positions for {count} grains",
                self.chunks.len(),
                self.reference.len()
            ));
        }
        for (index, chunk) in self.chunks.iter().enumerate() {
            let grains = CHUNK.min(count - index * CHUNK);
            let offsets_fit = chunk.offsets.len() == grains + 1
                && chunk.offsets.first() == Some(&0)
                && chunk.offsets.windows(2).all(|pair| pair[0] <= pair[1])
                && chunk.offsets.last() == Some(&chunk.neighbours.len());
            if !offsets_fit
                || chunk.history.len() != chunk.neighbours.len()
                || chunk.neighbours.iter().any(|&j| j as usize >= count)
            {
                return Err(format!("neighbour chunk {index} is inconsistent"));
            }
        }
        Ok(())
    }
}

/// Uniform cells over the box, each at least one cut-off wide, with the grains copied in cell
/// order so that scanning a cell reads contiguous memory.
struct CellGrid {
    count: [usize; 3],
    size: [f64; 3],
    /// The grains of cell c are the sorted slots `start[c]..start[c + 1]`.
    start: Vec<usize>,
    /// Per sorted slot: the grain's index, id, centre and radius ([x, y, z, R], m), held flag.
    particle: Vec<u32>,
    id: Vec<u64>,
    sphere: Vec<[f64; 4]>,
    held: Vec<bool>,
}

impl CellGrid {
    fn new(particles: &Particles, domain: &ParticleBox, cutoff: f64) -> CellGrid {
        // z may extend beyond the box for particles above an open top: clamp into the end cells.
        let count: [usize; 3] =
            std::array::from_fn(|d| ((domain.size[d] / cutoff).floor() as usize).max(1));
        let size: [f64; 3] = std::array::from_fn(|d| domain.size[d] / count[d] as f64);
        let cells = count[0] * count[1] * count[2];
        let cell_of: Vec<usize> = particles
            .position
            .iter()
            .map(|p| Self::index(count, size, *p))
            .collect();
        let mut start = vec![0usize; cells + 1];
        for &c in &cell_of {
            start[c + 1] += 1;
        }
        for c in 0..cells {
            start[c + 1] += start[c];
        }
        let mut fill = start.clone();
        let n = particles.len();
        let mut grid = CellGrid {
            count,
            size,
            start,
            particle: vec![0; n],
            id: vec![0; n],
            sphere: vec![[0.0; 4]; n],
            held: vec![false; n],
        };
        for (i, &c) in cell_of.iter().enumerate() {
            let slot = fill[c];
            fill[c] += 1;
            let [x, y, z] = particles.position[i];
            grid.particle[slot] = i as u32;
            grid.id[slot] = particles.id[i];
            grid.sphere[slot] = [x, y, z, particles.radius[i]];
            grid.held[slot] = particles.held[i];
        }
        grid
    }

    /// The cell coordinate along axis d: floor(p / size) clamped into the grid (the cast
    /// truncates towards zero and sends negative values and NaN to 0, which the clamp wants).
    fn coordinate(count: [usize; 3], size: [f64; 3], p: [f64; 3], d: usize) -> usize {
        ((p[d] / size[d]) as usize).min(count[d] - 1)
    }

    fn index(count: [usize; 3], size: [f64; 3], p: [f64; 3]) -> usize {
        let c: [usize; 3] = std::array::from_fn(|d| Self::coordinate(count, size, p, d));
        c[0] + count[0] * (c[1] + count[1] * c[2])
    }

    /// Distinct neighbouring cell coordinates along axis d (wrapping when periodic): the first
    /// `len` entries of the array.
    fn neighbour_coordinates(&self, at: usize, d: usize, periodic: bool) -> ([usize; 3], usize) {
        let n = self.count[d] as isize;
        let mut out = [0; 3];
        let mut len = 0;
        for offset in -1..=1isize {
            let c = at as isize + offset;
            let c = if periodic {
                c.rem_euclid(n)
            } else if c < 0 || c >= n {
                continue;
            } else {
                c
            };
            if !out[..len].contains(&(c as usize)) {
                out[len] = c as usize;
                len += 1;
            }
        }
        (out, len)
    }

    /// The neighbouring cells of cell coordinate `at` along x as runs of consecutive
    /// coordinates (first, last): one run, or two where a periodic x wraps.
    fn x_runs(&self, at: usize, periodic: bool) -> ([(usize, usize); 2], usize) {
        let n = self.count[0];
        let (low, high) = (at.saturating_sub(1), (at + 1).min(n - 1));
        if !periodic {
            return ([(low, high), (0, 0)], 1);
        }
        if n <= 3 {
            // Every cell neighbours every other.
            return ([(0, n - 1), (0, 0)], 1);
        }
        if at == 0 {
            ([(0, 1), (n - 1, n - 1)], 2)
        } else if at == n - 1 {
            ([(n - 2, n - 1), (0, 0)], 2)
        } else {
            ([(low, high), (0, 0)], 1)
        }
    }
}

impl NeighbourList {
    /// An empty list; call [`NeighbourList::build`] before use.
    pub fn new(skin: f64) -> NeighbourList {
        NeighbourList {
            skin,
            chunks: Vec::new(),
            reference: Vec::new(),
            builds: 0,
            incoming: Vec::new(),
        }
    }

    /// The positions at the last build (empty before the first).
    /// Forget the list (its grains are gone); the next build starts from zero histories.
    pub fn clear(&mut self) {
        self.chunks.clear();
        self.reference.clear();
        self.incoming.clear();
    }

    pub fn reference_positions(&self) -> &[[f64; 3]] {
        &self.reference
    }

    /// Build the list, carrying over the history of pairs that stay listed.
    pub fn build(&mut self, particles: &Particles, domain: &ParticleBox) {
        let max_radius = particles.radius.iter().copied().fold(0.0, f64::max);
        let cutoff = 2.0 * max_radius + self.skin;
        let cells = CellGrid::new(particles, domain, cutoff);
        let old_chunks = std::mem::take(&mut self.chunks);
        let skin = self.skin;
        let n = particles.len();
        self.chunks = (0..n.div_ceil(CHUNK))
            .into_par_iter()
            .map(|chunk| {
                let first = chunk * CHUNK;
                let last = (first + CHUNK).min(n);
                let old = old_chunks.get(chunk);
                let mut built = NeighbourChunk {
                    offsets: Vec::with_capacity(last - first + 1),
                    neighbours: Vec::new(),
                    history: Vec::new(),
                    partner_loads: Vec::new(),
                };
                built.offsets.push(0);
                let mut found: Vec<(u64, u32)> = Vec::new();
                let mut partners: Vec<u32> = Vec::new();
                for i in first..last {
                    found.clear();
                    collect_neighbours(particles, domain, &cells, i, skin, &mut found);
                    found.sort_unstable();
                    partners.clear();
                    partners.extend(found.iter().map(|&(_, j)| j));
                    let old_list = old.map(|old| {
                        let local = i - first;
                        let range = old.offsets[local]..old.offsets[local + 1];
                        (&old.neighbours[range.clone()], &old.history[range])
                    });
                    carry_history(particles, &partners, old_list, &mut built.history);
                    built.neighbours.extend_from_slice(&partners);
                    built.offsets.push(built.neighbours.len());
                }
                built
            })
            .collect();
        self.reference = particles.position.clone();
        self.builds += 1;
        self.index_partner_loads();
    }

    /// Follow a reordering of the grains (`order[new] = old`): the same pairs with the same
    /// owners and histories, in the new numbering.
    pub fn permute(&mut self, order: &[usize]) {
        if self.chunks.is_empty() {
            return;
        }
        let count = order.len();
        let mut new_index = vec![0u32; count];
        for (new, &old) in order.iter().enumerate() {
            new_index[old] = new as u32;
        }
        let old_chunks = std::mem::take(&mut self.chunks);
        self.chunks = (0..count.div_ceil(CHUNK))
            .into_par_iter()
            .map(|chunk| {
                let grains = &order[chunk * CHUNK..(chunk * CHUNK + CHUNK).min(count)];
                let mut permuted = NeighbourChunk {
                    offsets: Vec::with_capacity(grains.len() + 1),
                    ..NeighbourChunk::default()
                };
                permuted.offsets.push(0);
                for &old in grains {
                    let source = &old_chunks[old / CHUNK];
                    let local = old % CHUNK;
                    let range = source.offsets[local]..source.offsets[local + 1];
                    let partners = &source.neighbours[range.clone()];
                    permuted
                        .neighbours
                        .extend(partners.iter().map(|&j| new_index[j as usize]));
                    permuted.history.extend_from_slice(&source.history[range]);
                    permuted.offsets.push(permuted.neighbours.len());
                }
                permuted
            })
            .collect();
        self.reference = order.iter().map(|&old| self.reference[old]).collect();
        self.index_partner_loads();
    }

    /// Index the pairs whose partner lives in another chunk, unless done since the last build
    /// (a list read from a checkpoint comes without the index).
    pub fn ensure_partner_index(&mut self) {
        if self.incoming.len() != self.chunks.len() {
            self.index_partner_loads();
        }
    }

    /// Per chunk, the loads its grains receive from pairs owned by other chunks.
    pub fn incoming_loads(&self) -> &[Vec<IncomingLoad>] {
        &self.incoming
    }

    /// Give every cross-chunk pair a slot in its owner chunk's `partner_loads` (in list order)
    /// and list, per partner chunk, where its grains find those loads (in owner-chunk, then
    /// slot order, the order in which they are added).
    fn index_partner_loads(&mut self) {
        let mut incoming = vec![Vec::new(); self.chunks.len()];
        for (source, chunk) in self.chunks.iter_mut().enumerate() {
            let first = source * CHUNK;
            let count = chunk.offsets.len().saturating_sub(1);
            let mut slot = 0;
            for &j in &chunk.neighbours {
                let j = j as usize;
                if j.wrapping_sub(first) >= count {
                    incoming[j / CHUNK].push(IncomingLoad {
                        source: source as u32,
                        slot,
                        particle: (j % CHUNK) as u32,
                    });
                    slot += 1;
                }
            }
            chunk.partner_loads = vec![PairLoad::default(); slot as usize];
        }
        self.incoming = incoming;
    }

    /// Total number of listed pairs.
    /// The nonzero contact histories of the listed pairs, keyed by the ids of the two grains,
    /// smaller first (the pair's owner, whose frame the history is in).
    pub fn histories_by_id(&self, particles: &Particles) -> HashMap<(u64, u64), ContactHistory> {
        let mut histories = HashMap::new();
        for (index, chunk) in self.chunks.iter().enumerate() {
            for local in 0..chunk.offsets.len().saturating_sub(1) {
                let owner = particles.id[index * CHUNK + local];
                let pairs = chunk.offsets[local]..chunk.offsets[local + 1];
                for (&partner, history) in chunk.neighbours[pairs.clone()]
                    .iter()
                    .zip(&chunk.history[pairs])
                {
                    if *history != ContactHistory::NONE {
                        histories.insert((owner, particles.id[partner as usize]), *history);
                    }
                }
            }
        }
        histories
    }

    /// Set every listed pair's history from `histories` (keyed as [`NeighbourList::histories_by_id`]
    /// gives them), zero where it has none.
    pub fn set_histories(
        &mut self,
        particles: &Particles,
        histories: &HashMap<(u64, u64), ContactHistory>,
    ) {
        for (index, chunk) in self.chunks.iter_mut().enumerate() {
            for local in 0..chunk.offsets.len().saturating_sub(1) {
                let owner = particles.id[index * CHUNK + local];
                for pair in chunk.offsets[local]..chunk.offsets[local + 1] {
                    let partner = particles.id[chunk.neighbours[pair] as usize];
                    chunk.history[pair] = histories
                        .get(&(owner, partner))
                        .copied()
                        .unwrap_or_default();
                }
            }
        }
    }

    pub fn pair_count(&self) -> usize {
        self.chunks.iter().map(|chunk| chunk.neighbours.len()).sum()
    }

    /// Bytes held by the list.
    pub fn memory_bytes(&self) -> usize {
        self.chunks
            .iter()
            .map(|chunk| {
                chunk.offsets.capacity() * 8
                    + chunk.neighbours.capacity() * 4
                    + chunk.history.capacity() * std::mem::size_of::<ContactHistory>()
                    + chunk.partner_loads.capacity() * 48
            })
            .sum::<usize>()
            + self
                .incoming
                .iter()
                .map(|loads| loads.capacity() * 12)
                .sum::<usize>()
            + self.reference.capacity() * 24
    }
}

/// Append the partners of particle i — neighbours within R_i + R_j + skin with a larger id — to
/// `found` as (id, index); pairs of two held grains (fixed or asleep) are left out, since
/// neither moves.
fn collect_neighbours(
    particles: &Particles,
    domain: &ParticleBox,
    cells: &CellGrid,
    i: usize,
    skin: f64,
    found: &mut Vec<(u64, u32)>,
) {
    let p = particles.position[i];
    let at: [usize; 3] =
        std::array::from_fn(|d| CellGrid::coordinate(cells.count, cells.size, p, d));
    let (x_runs, run_count) = cells.x_runs(at[0], domain.periodic[0]);
    let (ys, y_count) = cells.neighbour_coordinates(at[1], 1, domain.periodic[1]);
    let (zs, z_count) = cells.neighbour_coordinates(at[2], 2, false);
    let reach_from_i = particles.radius[i] + skin;
    let id = particles.id[i];
    let held = particles.held[i];
    // Every candidate is written and kept only if it qualifies: the tests are unpredictable
    // branches otherwise.
    let mut kept = found.len();
    for &cz in &zs[..z_count] {
        for &cy in &ys[..y_count] {
            let row = cells.count[0] * (cy + cells.count[1] * cz);
            for &(first, last) in &x_runs[..run_count] {
                let slots = cells.start[row + first]..cells.start[row + last + 1];
                if found.len() < kept + slots.len() {
                    found.resize(kept + slots.len(), (0, 0));
                }
                for slot in slots {
                    let [x, y, z, radius] = cells.sphere[slot];
                    let r = domain.minimum_image(super::contact::sub([x, y, z], p));
                    let reach = reach_from_i + radius;
                    let partner = (cells.id[slot] > id)
                        & !(held & cells.held[slot])
                        & (super::contact::dot(r, r) < reach * reach);
                    found[kept] = (cells.id[slot], cells.particle[slot]);
                    kept += partner as usize;
                }
            }
        }
    }
    found.truncate(kept);
}

/// Push the history of each new neighbour: the old value where the pair was listed before
/// (both lists are sorted by id), zero otherwise.
fn carry_history(
    particles: &Particles,
    found: &[u32],
    old: Option<(&[u32], &[ContactHistory])>,
    history: &mut Vec<ContactHistory>,
) {
    let Some((old_neighbours, old_history)) = old else {
        history.extend(std::iter::repeat_n(ContactHistory::NONE, found.len()));
        return;
    };
    let mut k = 0;
    for &j in found {
        let id = particles.id[j as usize];
        while k < old_neighbours.len() && particles.id[old_neighbours[k] as usize] < id {
            k += 1;
        }
        if k < old_neighbours.len() && old_neighbours[k] == j {
            history.push(old_history[k]);
        } else {
            history.push(ContactHistory::NONE);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::particles::bed::Random;

    /// The pairs (smaller id, larger id) within R_i + R_j + skin by brute force over all pairs,
    /// nearest periodic image, two fixed grains excepted.
    fn pairs_by_brute_force(
        particles: &Particles,
        domain: &ParticleBox,
        skin: f64,
    ) -> Vec<(u64, u64)> {
        let mut pairs = Vec::new();
        for i in 0..particles.len() {
            for j in 0..particles.len() {
                let (a, b) = (particles.id[i], particles.id[j]);
                if a >= b || (particles.held[i] && particles.held[j]) {
                    continue;
                }
                let r = super::super::skin::displacement(
                    domain,
                    particles.position[j],
                    particles.position[i],
                );
                let r = super::super::contact::dot(r, r);
                let reach = particles.radius[i] + particles.radius[j] + skin;
                if r < reach * reach {
                    pairs.push((a, b));
                }
            }
        }
        pairs.sort_unstable();
        pairs
    }

    /// Grains of two sizes scattered through boxes of 1 to 7 cells along x and y (periodic or
    /// not, so every way the cell stencil wraps is met), some fixed, with shuffled ids: the list
    /// holds exactly the pairs the brute-force search finds, each once under the smaller id and
    /// sorted by partner id.
    #[test]
    fn the_list_holds_exactly_the_pairs_within_reach() {
        let mut random = Random::new(17);
        let skin = 2e-5;
        for cells in [1, 2, 3, 4, 5, 7] {
            for periodic in [true, false] {
                let cutoff = 2.0 * 1.5e-4 + skin;
                let size = [
                    cells as f64 * cutoff * 1.01,
                    cells as f64 * cutoff * 1.02,
                    1.5e-3,
                ];
                let domain = ParticleBox {
                    size,
                    periodic: [periodic, periodic],
                    bottom: None,
                    top: None,
                };
                let mut particles = Particles::default();
                let count = 40 * cells * cells;
                for k in 0..count {
                    let position = [
                        random.uniform() * size[0],
                        random.uniform() * size[1],
                        random.uniform() * size[2],
                    ];
                    let diameter = if k % 3 == 0 { 3e-4 } else { 2e-4 };
                    let id = (k as u64 * 7919) % count as u64;
                    particles.push(id, position, diameter, 2650.0, k % 5 == 0);
                }
                let mut list = NeighbourList::new(skin);
                list.build(&particles, &domain);
                let mut listed = Vec::new();
                for (chunk_index, chunk) in list.chunks.iter().enumerate() {
                    for local in 0..chunk.offsets.len() - 1 {
                        let i = chunk_index * CHUNK + local;
                        let partners =
                            &chunk.neighbours[chunk.offsets[local]..chunk.offsets[local + 1]];
                        let ids: Vec<u64> =
                            partners.iter().map(|&j| particles.id[j as usize]).collect();
                        assert!(
                            ids.windows(2).all(|pair| pair[0] < pair[1]),
                            "partners not sorted by id"
                        );
                        listed.extend(ids.iter().map(|&id| (particles.id[i], id)));
                    }
                }
                listed.sort_unstable();
                assert_eq!(
                    listed,
                    pairs_by_brute_force(&particles, &domain, skin),
                    "{cells} cells, periodic {periodic}"
                );
            }
        }
    }
}
