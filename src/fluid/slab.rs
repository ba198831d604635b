//! The fluid cut into slabs along x over the ranks of a run (docs/parallel.md, "The fluid on
//! slabs").
//!
//! Rank r owns the cells `starts[r]..starts[r + 1]` of the whole grid's `nx` (0-based), over the
//! whole of y and z, and holds them on a padded grid of its own ([`Grid::slab`]). The x faces
//! between two slabs are [`BoundaryKind::Halo`](crate::grid::BoundaryKind::Halo): their ghost
//! layer is the neighbour's last (or first) interior layer, sent before the local boundary
//! conditions fill y and z ([`Ranks::fill`]), so edges and corners come out as on the whole grid.
//! Every field has the same one-layer halo, the staggered velocity too: the face between two
//! slabs is the west rank's last face unknown and the east rank's ghost face 0, as face 0 and
//! face nx are one face of a periodic whole grid. The box's x walls stay walls of the end slabs;
//! along a periodic x the first and the last slab are neighbours.
//!
//! The pressure solve's transforms need whole lines. y is whole on every rank; for x the solve
//! transposes the field ([`FluidSlabs::to_modes`], one all-to-all) so that each rank holds all of
//! x for its share `y_starts[r]..y_starts[r + 1]` of the y modes, where the x transform and the
//! tridiagonal solves in z are local, and transposes back ([`FluidSlabs::from_modes`]).
//!
//! What the coupling spreads onto the grid near a face between slabs lands partly in the ghost
//! layer; [`FluidSlabs::fold_halos`], the reverse of the halo exchange, adds that share to the
//! neighbour's cells.
//!
//! Sums over cells (dot products, means, plane averages) are per-rank partial sums added in
//! rank order, so every rank gets the same bits; they differ from the one-process sums in
//! round-off only.

use super::boundary::{FieldKind, fill_ghosts};
use crate::communicator::Communicator;
use crate::grid::Grid;

/// The slabs of one rank: where its cells lie in the whole grid and who its neighbours are.
#[derive(Clone, Debug)]
pub struct FluidSlabs {
    /// The whole grid.
    pub whole: Grid,
    /// First cell along x of each rank's slab, and `nx` at the end (`ranks + 1` entries).
    pub starts: Vec<usize>,
    /// First y mode of each rank's share in the pressure solve, and `ny` at the end.
    pub y_starts: Vec<usize>,
    /// This rank.
    pub rank: usize,
    /// The rank across the low x face of the slab (None at a wall).
    pub west: Option<usize>,
    /// The rank across the high x face of the slab (None at a wall).
    pub east: Option<usize>,
}

/// Even shares of `count` items over `ranks`: the first item of each share and `count` at the end.
fn even_starts(count: usize, ranks: usize) -> Vec<usize> {
    (0..=ranks).map(|r| r * count / ranks).collect()
}

impl FluidSlabs {
    /// Rank `rank`'s slab of `whole` cut into `ranks` slabs of (nearly) equal width; an error
    /// when there are fewer cells along x than ranks.
    pub fn new(whole: &Grid, ranks: usize, rank: usize) -> Result<FluidSlabs, String> {
        let nx = whole.n[0];
        if nx < ranks {
            return Err(format!(
                "the fluid's {nx} cells along x cannot be cut into {ranks} slabs (domain.cells \
                 along x must be at least the number of ranks)"
            ));
        }
        let periodic = whole.is_periodic(0);
        let west = match rank {
            0 if periodic => Some(ranks - 1),
            0 => None,
            _ => Some(rank - 1),
        };
        let east = if rank + 1 < ranks {
            Some(rank + 1)
        } else if periodic {
            Some(0)
        } else {
            None
        };
        Ok(FluidSlabs {
            whole: whole.clone(),
            starts: even_starts(nx, ranks),
            y_starts: even_starts(whole.n[1], ranks),
            rank,
            west,
            east,
        })
    }

    /// Number of ranks.
    pub fn ranks(&self) -> usize {
        self.starts.len() - 1
    }

    /// First cell of this rank's slab along x (0-based).
    pub fn start(&self) -> usize {
        self.starts[self.rank]
    }

    /// Cells of this rank's slab along x.
    pub fn count(&self) -> usize {
        self.width(self.rank)
    }

    fn width(&self, rank: usize) -> usize {
        self.starts[rank + 1] - self.starts[rank]
    }

    fn y_modes(&self, rank: usize) -> std::ops::Range<usize> {
        self.y_starts[rank]..self.y_starts[rank + 1]
    }

    /// This rank's y modes in the pressure solve.
    pub fn own_y_modes(&self) -> std::ops::Range<usize> {
        self.y_modes(self.rank)
    }

    /// This rank's padded grid.
    pub fn grid(&self) -> Grid {
        self.slab_grid(self.rank)
    }

    /// The neighbours, each once (on two periodic ranks the other rank is both).
    fn neighbours(&self) -> Vec<usize> {
        let mut peers: Vec<usize> = self.west.into_iter().chain(self.east).collect();
        peers.dedup();
        peers
    }

    /// Fill the halo layers of `fields` (padded, on this rank's `grid`) from the neighbours:
    /// one message to each neighbour per call, whatever the number of fields.
    pub fn exchange_halos(&self, grid: &Grid, fields: &mut [&mut [f64]], comm: &dyn Communicator) {
        let nx = grid.n[0];
        let peers = self.neighbours();
        let messages = self.layer_messages(grid, fields, &peers, [(self.east, nx), (self.west, 1)]);
        let received = comm.exchange(&peers, &messages);
        for (&peer, message) in peers.iter().zip(received) {
            let mut values = message.into_iter();
            for field in fields.iter_mut() {
                if self.west == Some(peer) {
                    for_each_in_layer(grid, 0, |n| field[n] = next_value(&mut values));
                }
                if self.east == Some(peer) {
                    for_each_in_layer(grid, nx + 1, |n| field[n] = next_value(&mut values));
                }
            }
        }
    }

    /// The reverse of [`FluidSlabs::exchange_halos`] for sums spread onto the grid (the
    /// coupling's deposits): what `fields` hold in their x ghost layers is added to the
    /// neighbour's layer that the ghost layer stands for, and the ghost layers are cleared.
    pub fn fold_halos(&self, grid: &Grid, fields: &mut [&mut [f64]], comm: &dyn Communicator) {
        let nx = grid.n[0];
        let peers = self.neighbours();
        let messages =
            self.layer_messages(grid, fields, &peers, [(self.west, 0), (self.east, nx + 1)]);
        let received = comm.exchange(&peers, &messages);
        for field in fields.iter_mut() {
            for i in [0, nx + 1] {
                for_each_in_layer(grid, i, |n| field[n] = 0.0);
            }
        }
        for (&peer, message) in peers.iter().zip(received) {
            let mut values = message.into_iter();
            for field in fields.iter_mut() {
                if self.east == Some(peer) {
                    for_each_in_layer(grid, nx, |n| field[n] += next_value(&mut values));
                }
                if self.west == Some(peer) {
                    for_each_in_layer(grid, 1, |n| field[n] += next_value(&mut values));
                }
            }
        }
    }

    /// One message per peer: for every field, the x layers of `sides` (a neighbour and the
    /// padded layer it is sent) whose neighbour is that peer, in the order of `sides`.
    fn layer_messages(
        &self,
        grid: &Grid,
        fields: &[&mut [f64]],
        peers: &[usize],
        sides: [(Option<usize>, usize); 2],
    ) -> Vec<Vec<f64>> {
        peers
            .iter()
            .map(|&peer| {
                let mut message = Vec::new();
                for field in fields {
                    for (neighbour, layer) in sides {
                        if neighbour == Some(peer) {
                            for_each_in_layer(grid, layer, |n| message.push(field[n]));
                        }
                    }
                }
                message
            })
            .collect()
    }

    /// Transpose a compact field of this rank's slab (x fastest, then y, z) into its share of
    /// the y modes: all of x for the y indices of [`FluidSlabs::own_y_modes`], every z.
    pub fn to_modes(&self, slab: &[f64], comm: &dyn Communicator) -> Vec<f64> {
        let [nx, ny, nz] = self.whole.n;
        let width = self.count();
        let own = self.own_y_modes();
        let mut modes = vec![0.0; nx * own.len() * nz];
        let place = |modes: &mut [f64], from: usize, block: &mut dyn Iterator<Item = f64>| {
            let (offset, width) = (self.starts[from], self.width(from));
            for k in 0..nz {
                for (local, _) in own.clone().enumerate() {
                    let row = offset + nx * (local + own.len() * k);
                    for value in &mut modes[row..row + width] {
                        *value = next_value(block);
                    }
                }
            }
        };
        let rows_for = |rank: usize| {
            let mut block = Vec::with_capacity(width * self.y_modes(rank).len() * nz);
            for k in 0..nz {
                for j in self.y_modes(rank) {
                    let row = width * (j + ny * k);
                    block.extend_from_slice(&slab[row..row + width]);
                }
            }
            block
        };
        let peers = self.others();
        let messages: Vec<Vec<f64>> = peers.iter().map(|&peer| rows_for(peer)).collect();
        let received = comm.exchange(&peers, &messages);
        place(&mut modes, self.rank, &mut rows_for(self.rank).into_iter());
        for (&peer, block) in peers.iter().zip(received) {
            place(&mut modes, peer, &mut block.into_iter());
        }
        modes
    }

    /// The inverse of [`FluidSlabs::to_modes`]: this rank's slab from every rank's share of the
    /// y modes, written into `slab`.
    pub fn from_modes(&self, modes: &[f64], slab: &mut [f64], comm: &dyn Communicator) {
        let [nx, ny, nz] = self.whole.n;
        let width = self.count();
        let own = self.own_y_modes();
        let segment_for = |rank: usize| {
            let (offset, width) = (self.starts[rank], self.width(rank));
            let mut block = Vec::with_capacity(width * own.len() * nz);
            for k in 0..nz {
                for local in 0..own.len() {
                    let row = offset + nx * (local + own.len() * k);
                    block.extend_from_slice(&modes[row..row + width]);
                }
            }
            block
        };
        let mut place = |from: usize, block: Vec<f64>| {
            let mut values = block.into_iter();
            for k in 0..nz {
                for j in self.y_modes(from) {
                    let row = width * (j + ny * k);
                    for value in &mut slab[row..row + width] {
                        *value = next_value(&mut values);
                    }
                }
            }
        };
        let peers = self.others();
        let messages: Vec<Vec<f64>> = peers.iter().map(|&peer| segment_for(peer)).collect();
        let received = comm.exchange(&peers, &messages);
        place(self.rank, segment_for(self.rank));
        for (&peer, block) in peers.iter().zip(received) {
            place(peer, block);
        }
    }

    /// Every rank but this one.
    fn others(&self) -> Vec<usize> {
        (0..self.ranks()).filter(|&r| r != self.rank).collect()
    }

    /// The whole padded field from every rank's padded field on its slab grid, in rank order.
    /// The x ghost layers of the whole field are the end slabs' ghosts.
    pub fn assemble_padded(&self, parts: &[&[f64]]) -> Vec<f64> {
        let whole = &self.whole;
        let mut out = vec![0.0; whole.len()];
        let last = self.ranks() - 1;
        for (rank, part) in parts.iter().enumerate() {
            let local = self.slab_grid(rank);
            let first = if rank == 0 { 0 } else { 1 };
            let end = self.width(rank) + usize::from(rank == last);
            for k in 0..whole.n[2] + 2 {
                for j in 0..whole.n[1] + 2 {
                    for i in first..=end {
                        out[whole.idx(self.starts[rank] + i, j, k)] = part[local.idx(i, j, k)];
                    }
                }
            }
        }
        out
    }

    /// The whole compact field (x fastest) from every rank's compact slab field, in rank order.
    pub fn assemble_compact(&self, parts: &[&[f64]]) -> Vec<f64> {
        let [nx, ny, nz] = self.whole.n;
        let mut out = vec![0.0; nx * ny * nz];
        for (rank, part) in parts.iter().enumerate() {
            let width = self.width(rank);
            for (row, values) in part.chunks(width).enumerate() {
                let start = self.starts[rank] + nx * row;
                out[start..start + width].copy_from_slice(values);
            }
        }
        out
    }

    /// The padded grid of `rank`'s slab.
    pub fn slab_grid(&self, rank: usize) -> Grid {
        let ranks = self.ranks();
        let periodic = self.whole.is_periodic(0);
        let halo = [rank > 0 || periodic, rank + 1 < ranks || periodic];
        self.whole.slab(self.starts[rank], self.width(rank), halo)
    }

    /// This rank's part of a whole padded field: its cells and the ghost layers around them.
    pub fn cut_padded(&self, whole_field: &[f64]) -> Vec<f64> {
        let grid = self.grid();
        let (ws, ls) = (self.whole.stride, grid.stride);
        let mut out = vec![0.0; grid.len()];
        for k in 0..grid.n[2] + 2 {
            for j in 0..grid.n[1] + 2 {
                let source = self.start() + ws[1] * j + ws[2] * k;
                let target = ls[1] * j + ls[2] * k;
                out[target..target + ls[1]].copy_from_slice(&whole_field[source..source + ls[1]]);
            }
        }
        out
    }

    /// [`FluidSlabs::cut_padded`] with the x ghost layers cleared: for fields summed over the
    /// cells (a debt owed to the grains), whose ghost layers belong to the neighbours.
    pub fn cut_padded_owned(&self, whole_field: &[f64]) -> Vec<f64> {
        let grid = self.grid();
        let mut out = self.cut_padded(whole_field);
        for i in [0, grid.n[0] + 1] {
            for_each_in_layer(&grid, i, |n| out[n] = 0.0);
        }
        out
    }

    /// This rank's part of a whole compact field (x fastest).
    pub fn cut_compact(&self, whole_field: &[f64]) -> Vec<f64> {
        let nx = self.whole.n[0];
        let width = self.count();
        whole_field
            .chunks(nx)
            .flat_map(|row| &row[self.start()..self.start() + width])
            .copied()
            .collect()
    }
}

/// Every rank's `values` on rank 0, in rank order (None on the other ranks).
pub fn gather_to_first(values: &[f64], comm: &dyn Communicator) -> Option<Vec<Vec<f64>>> {
    if comm.rank() == 0 {
        let peers: Vec<usize> = (1..comm.size()).collect();
        let nothing = vec![Vec::new(); peers.len()];
        let mut all = vec![values.to_vec()];
        all.extend(comm.exchange(&peers, &nothing));
        Some(all)
    } else {
        comm.exchange(&[0], &[values.to_vec()]);
        None
    }
}

fn next_value(values: &mut dyn Iterator<Item = f64>) -> f64 {
    values
        .next()
        .expect("a halo or transpose message holds what its sender was asked for")
}

/// Visit every padded index of the layer at padded x index `i`, y then z (the whole padded
/// extent of both).
fn for_each_in_layer(grid: &Grid, i: usize, mut visit: impl FnMut(usize)) {
    for k in 0..grid.n[2] + 2 {
        for j in 0..grid.n[1] + 2 {
            visit(grid.idx(i, j, k));
        }
    }
}

/// Where the fluid's loops run: on the whole grid in one process, or on this rank's slab.
#[derive(Clone, Copy)]
pub enum Ranks<'a> {
    /// The whole grid, no messages.
    One,
    /// This rank's slab, with the messages to the other ranks.
    Slabs {
        slabs: &'a FluidSlabs,
        comm: &'a dyn Communicator,
    },
}

impl<'a> Ranks<'a> {
    /// The slabs of a model, or the whole grid when it has none.
    pub fn of(slabs: &'a Option<FluidSlabs>, comm: &'a dyn Communicator) -> Ranks<'a> {
        match slabs {
            Some(slabs) => Ranks::Slabs { slabs, comm },
            None => Ranks::One,
        }
    }

    /// Fill the ghosts of `field`: halos from the neighbours, then the boundary conditions.
    pub fn fill(&self, grid: &Grid, field: &mut [f64], kind: FieldKind) {
        self.fill_all(grid, &mut [(field, kind)]);
    }

    /// [`Ranks::fill`] for several fields, with one message per neighbour for all of them.
    pub fn fill_all(&self, grid: &Grid, fields: &mut [(&mut [f64], FieldKind)]) {
        if let Ranks::Slabs { slabs, comm } = self {
            let mut halos: Vec<&mut [f64]> = fields.iter_mut().map(|(f, _)| &mut **f).collect();
            slabs.exchange_halos(grid, &mut halos, *comm);
        }
        for (field, kind) in fields.iter_mut() {
            fill_ghosts(grid, field, *kind);
        }
    }

    /// The sum over ranks of a value, added in rank order.
    pub fn sum(&self, value: f64) -> f64 {
        match self {
            Ranks::One => value,
            Ranks::Slabs { comm, .. } => {
                let mut values = [value];
                comm.sum(&mut values);
                values[0]
            }
        }
    }

    /// [`Ranks::sum`] element by element.
    pub fn sum_all(&self, values: &mut [f64]) {
        if let Ranks::Slabs { comm, .. } = self {
            comm.sum(values);
        }
    }

    /// The smallest value over ranks, element by element.
    pub fn min_all(&self, values: &mut [f64]) {
        if let Ranks::Slabs { comm, .. } = self {
            let all = comm.all_gather(values);
            for (k, value) in values.iter_mut().enumerate() {
                *value = all.iter().map(|rank| rank[k]).fold(f64::INFINITY, f64::min);
            }
        }
    }

    /// The whole grid, of which `grid` is this rank's slab (or all).
    pub fn whole_grid<'g>(&self, grid: &'g Grid) -> &'g Grid
    where
        'a: 'g,
    {
        match self {
            Ranks::One => grid,
            Ranks::Slabs { slabs, .. } => &slabs.whole,
        }
    }

    /// Whether `flag` is set on any rank.
    pub fn any(&self, flag: bool) -> bool {
        match self {
            Ranks::One => flag,
            Ranks::Slabs { comm, .. } => comm.any(flag),
        }
    }
}
