//! The particle-grid kernel (docs/theory.md §3 "Porosity"; docs/design.md §2): the weights that build the
//! porosity from grain volumes, spread the grains' reaction onto the fluid, and interpolate the
//! fluid to the grains — one set of weights for all three, so that what is spread is what is
//! interpolated.
//!
//! The kernel is a separable hat, `w(r) = prod_d (1 - |r_d| / b_d)` for `|r_d| < b_d`, with
//! half-width `b_d = max(h_d, width)`; `b_d = h_d` is the trilinear (cloud-in-cell) kernel. Along
//! each axis the samples at the nodes are normalised to sum to 1, so every grain deposits exactly
//! its volume. Nodes are cell centres or the faces normal to an axis (the staggered velocity
//! points). Along periodic axes the nodes wrap; at walls the part of the kernel beyond the wall is
//! mirrored back into the domain (a grain touching the floor keeps all its volume in the first
//! cells, docs/theory.md §7). The velocity on a wall face is prescribed, not solved for, so what
//! would land on a wall face goes to the first face inside instead: every grain's reaction
//! reaches the fluid, and the grain volume on the solved faces is the grains' volume. That first
//! face then stands for its own control volume and the wall face's half-cell: the coupling
//! divides what lands there by 1.5 cells, not one (`face_cells` in `coupling`). On a
//! rank's slab of the fluid (`fluid::slab`) the faces between slabs are open: the nodes beyond
//! them are the ghost layer, whose share the coupling hands to the neighbouring rank.

use crate::grid::{BoundaryKind, Grid};

/// Most nodes a kernel covers along one axis (half-width up to 3 cells).
pub const MAX_NODES: usize = 8;

/// Where the nodes of a field sit along one axis.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Staggering {
    /// Cell centres, padded index m at (m - 1/2) h, m = 1..=n.
    Centre,
    /// Faces, padded index m at m h: m = 1..=n when periodic (face 0 is face n), 0..=n otherwise.
    Face,
}

/// The normalised weights of one grain along one axis: padded indices and weights.
#[derive(Clone, Copy, Debug)]
pub struct AxisWeights {
    pub index: [usize; MAX_NODES],
    pub weight: [f64; MAX_NODES],
    pub count: usize,
}

impl AxisWeights {
    /// No nodes: the start of the weights that [`Kernel::axis_weights`] and
    /// [`Kernel::write_stencil`] fill in.
    pub const EMPTY: AxisWeights = AxisWeights {
        index: [0; MAX_NODES],
        weight: [0.0; MAX_NODES],
        count: 0,
    };
}

/// The kernel over a grid.
#[derive(Clone, Debug)]
pub struct Kernel {
    /// Half-width along x, y, z (m).
    pub half_width: [f64; 3],
    n: [usize; 3],
    h: [f64; 3],
    periodic: [bool; 3],
    /// Low and high faces of each axis are walls (prescribed normal velocity).
    wall: [[bool; 2]; 3],
    /// Low and high faces of each axis continue on another rank (halo faces).
    open: [[bool; 2]; 3],
    /// Position of the grid's low corner in the box (m): nonzero along x on a slab.
    origin: [f64; 3],
}

impl Kernel {
    /// A kernel of half-width `max(h_d, width)` (m) over `grid`.
    pub fn new(grid: &Grid, width: f64) -> Kernel {
        Kernel {
            half_width: std::array::from_fn(|d| grid.h[d].max(width)),
            n: grid.n,
            h: grid.h,
            periodic: std::array::from_fn(|d| grid.is_periodic(d)),
            wall: std::array::from_fn(|d| [0, 1].map(|side| grid.faces[2 * d + side].is_wall())),
            open: std::array::from_fn(|d| {
                [0, 1].map(|side| grid.faces[2 * d + side] == BoundaryKind::Halo)
            }),
            origin: [0.0; 3],
        }
    }

    /// The kernel over a slab `grid` whose low corner lies at `origin` (m) in the box.
    pub fn on_slab(grid: &Grid, width: f64, origin: [f64; 3]) -> Kernel {
        Kernel {
            origin,
            ..Kernel::new(grid, width)
        }
    }

    /// Largest half-width in cells this module supports.
    pub fn max_half_width_cells() -> f64 {
        ((MAX_NODES - 2) / 2) as f64
    }

    /// Weights of a grain at coordinate `x` (m) along `axis` for nodes of `staggering`.
    pub fn axis_weights(&self, axis: usize, x: f64, staggering: Staggering) -> AxisWeights {
        let mut out = AxisWeights::EMPTY;
        self.write_axis_weights(axis, x, staggering, &mut out);
        out
    }

    /// [`Kernel::axis_weights`] written into `out` (its first `count` nodes; the rest are
    /// left as they were and never read).
    fn write_axis_weights(
        &self,
        axis: usize,
        x: f64,
        staggering: Staggering,
        out: &mut AxisWeights,
    ) {
        let x = x - self.origin[axis];
        let (h, b) = (self.h[axis], self.half_width[axis]);
        let (inverse_h, inverse_b) = (1.0 / h, 1.0 / b);
        let offset = match staggering {
            Staggering::Centre => 0.5,
            Staggering::Face => 0.0,
        };
        // Node m sits at (m - offset) h; the kernel covers |x - node| < b.
        let first = ((x - b) * inverse_h + offset).floor() as i64 + 1;
        let last = ((x + b) * inverse_h + offset).ceil() as i64 - 1;
        out.count = 0;
        let mut total = 0.0;
        for m in first..=last.min(first + MAX_NODES as i64 - 1) {
            let node = (m as f64 - offset) * h;
            let weight = 1.0 - ((x - node) * inverse_b).abs();
            if weight <= 0.0 {
                continue;
            }
            out.index[out.count] = self.fold(axis, m, staggering);
            out.weight[out.count] = weight;
            out.count += 1;
            total += weight;
        }
        let scale = 1.0 / total;
        for weight in &mut out.weight[..out.count] {
            *weight *= scale;
        }
    }

    /// The padded index of node m inside the domain: wrapped along periodic axes, mirrored at
    /// walls (clamped if a kernel wider than the domain reaches past the far wall); nodes on a
    /// wall face move to the first face inside.
    fn fold(&self, axis: usize, m: i64, staggering: Staggering) -> usize {
        let n = self.n[axis] as i64;
        let [open_low, open_high] = self.open[axis];
        if (open_low && m < 1) || (open_high && m > n) {
            // The ghost layer beyond a face between slabs (a grain on the face itself may
            // reach a face node one further by a weight of round-off).
            return m.clamp(0, n + 1) as usize;
        }
        if self.periodic[axis] {
            let mut m = m;
            while m < 1 {
                m += n;
            }
            while m > n {
                m -= n;
            }
            return m as usize;
        }
        let folded = match staggering {
            Staggering::Centre => {
                if m < 1 {
                    1 - m
                } else if m > n {
                    2 * n + 1 - m
                } else {
                    m
                }
            }
            Staggering::Face => {
                if m < 0 {
                    -m
                } else if m > n {
                    2 * n - m
                } else {
                    m
                }
            }
        };
        match staggering {
            Staggering::Centre => folded.clamp(1, n) as usize,
            Staggering::Face => {
                let [low_wall, high_wall] = self.wall[axis];
                let low = if low_wall { 1 } else { 0 };
                let high = if high_wall { n - 1 } else { n };
                folded.clamp(low, high.max(low)) as usize
            }
        }
    }

    /// The 1-D weights of a grain at `position` along every axis, for centres and for faces.
    pub fn stencil(&self, position: [f64; 3]) -> Stencil {
        let mut stencil = Stencil {
            centre: [AxisWeights::EMPTY; 3],
            face: [AxisWeights::EMPTY; 3],
        };
        self.write_stencil(position, &mut stencil);
        stencil
    }

    /// [`Kernel::stencil`] written into `stencil`, in place: a stencil is 816 bytes, and the
    /// coupling renews every grain's at every fluid step.
    pub fn write_stencil(&self, position: [f64; 3], stencil: &mut Stencil) {
        for (d, weights) in stencil.centre.iter_mut().enumerate() {
            self.write_axis_weights(d, position[d], Staggering::Centre, weights);
        }
        for (d, weights) in stencil.face.iter_mut().enumerate() {
            self.write_axis_weights(d, position[d], Staggering::Face, weights);
        }
    }
}

/// The weights of one grain for all four staggered node sets (cell centres and the faces
/// normal to x, y, z), computed once and used for as many fields as needed.
#[derive(Clone, Copy, Debug)]
pub struct Stencil {
    centre: [AxisWeights; 3],
    face: [AxisWeights; 3],
}

impl Stencil {
    /// Call `visit(padded index, weight)` for the nodes of the field whose nodes are the faces
    /// normal to `face_axis` (None: cell centres).
    #[inline]
    pub fn for_each_node(
        &self,
        grid: &Grid,
        face_axis: Option<usize>,
        mut visit: impl FnMut(usize, f64),
    ) {
        let axes: [&AxisWeights; 3] = std::array::from_fn(|d| {
            if face_axis == Some(d) {
                &self.face[d]
            } else {
                &self.centre[d]
            }
        });
        for c in 0..axes[2].count {
            for b in 0..axes[1].count {
                let weight_yz = axes[2].weight[c] * axes[1].weight[b];
                let row = grid.idx(0, axes[1].index[b], axes[2].index[c]);
                for a in 0..axes[0].count {
                    visit(row + axes[0].index[a], weight_yz * axes[0].weight[a]);
                }
            }
        }
    }

    /// The kernel average of a padded field.
    pub fn interpolate(&self, grid: &Grid, field: &[f64], face_axis: Option<usize>) -> f64 {
        let mut sum = 0.0;
        self.for_each_node(grid, face_axis, |n, weight| sum += weight * field[n]);
        sum
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::BoundaryKind;

    fn grid() -> Grid {
        let periodic = BoundaryKind::Periodic;
        let wall = BoundaryKind::NoSlip {
            wall_velocity: [0.0; 3],
        };
        Grid::new(
            [1.0, 0.5, 1.0],
            [10, 5, 10],
            [periodic, periodic, periodic, periodic, wall, wall],
        )
    }

    #[test]
    fn weights_sum_to_one_everywhere_and_are_trilinear_at_one_cell() {
        let grid = grid();
        for width in [0.0, 0.1, 0.25, 0.3] {
            let kernel = Kernel::new(&grid, width);
            for step in 0..97 {
                let z = step as f64 / 96.0;
                for face_axis in [None, Some(0), Some(2)] {
                    let mut total = 0.0;
                    kernel
                        .stencil([0.37, 0.01, z])
                        .for_each_node(&grid, face_axis, |_, w| total += w);
                    assert!((total - 1.0).abs() < 1e-14, "width {width} z {z}: {total}");
                }
            }
        }
        // Trilinear: a point a quarter cell right of centre 3 (x = 0.25 + 0.025) gives 3/4, 1/4.
        let weights = Kernel::new(&grid, 0.0).axis_weights(0, 0.275, Staggering::Centre);
        assert_eq!(weights.count, 2);
        assert_eq!(&weights.index[..2], &[3, 4]);
        assert!((weights.weight[0] - 0.75).abs() < 1e-14);
    }

    #[test]
    fn a_linear_field_is_interpolated_exactly_away_from_walls() {
        let grid = grid();
        let kernel = Kernel::new(&grid, 0.2);
        let mut field = vec![0.0; grid.len()];
        for k in 1..=10 {
            for j in 1..=5 {
                for i in 1..=10 {
                    field[grid.idx(i, j, k)] = 3.0 * grid.z_centre(k);
                }
            }
        }
        let value = kernel
            .stencil([0.5, 0.2, 0.47])
            .interpolate(&grid, &field, None);
        assert!((value - 1.41).abs() < 1e-12, "{value}");
    }

    #[test]
    fn the_part_beyond_a_wall_is_mirrored_and_periodic_nodes_wrap() {
        let grid = grid();
        let kernel = Kernel::new(&grid, 0.2);
        // Half-width 2 cells at z = 0.02: raw nodes k = -1..=2 fold to 2, 1, 1, 2 (k = 3 is out of reach).
        let weights = kernel.axis_weights(2, 0.02, Staggering::Centre);
        let mut by_index = [0.0; 4];
        for c in 0..weights.count {
            by_index[weights.index[c]] += weights.weight[c];
        }
        assert!((by_index[1] + by_index[2] - 1.0).abs() < 1e-14);
        assert!(by_index[1] > by_index[2] && by_index[2] > 0.0);
        assert!(by_index[3] == 0.0 && by_index[0] == 0.0);
        let weights = kernel.axis_weights(0, 0.99, Staggering::Face);
        assert!(
            weights.index[..weights.count]
                .iter()
                .all(|&m| (1..=10).contains(&m))
        );
        assert!(weights.index[..weights.count].contains(&1));
    }
}
