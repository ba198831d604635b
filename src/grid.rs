//! Staggered (MAC) grid geometry, padded indexing and the flag matrix.
//!
//! The box `[0, Lx] x [0, Ly] x [0, Lz]` (m) is split into `nx x ny x nz` uniform cells of size
//! `dx = Lx/nx`, `dy = Ly/ny`, `dz = Lz/nz`. Every field is stored on the same padded array of
//! `(nx+2) x (ny+2) x (nz+2)` entries: one ghost layer on each side, x fastest. With padded
//! indices `i in 0..=nx+1` (interior cells `1..=nx`):
//!
//! - scalars (pressure `p`, porosity `eps`, eddy viscosity) live at cell centres `x = (i - 1/2) dx`;
//! - `u(i,j,k)` lives on the x-face `x = i dx` (the right face of cell `i`), `v` on `y = j dy`,
//!   `w` on `z = k dz`; so `w(k = 0)` is the bottom boundary face and `w(k = nz)` the top one.
//!
//! The flag matrix is the thesis's (Gelderloos 2008, sect. 4.4 and fig. 4.3): every cell of the
//! padded array carries a code, 1 for interior cells, the face's boundary code for ghost cells
//! (2 free slip, 3 no slip / moving wall, 5 prescribed pressure, 9 periodic) and 7 for the ghost
//! cells on the edges and corners of the box.

/// A face of the box.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Face {
    West,
    East,
    South,
    North,
    Bottom,
    Top,
}

impl Face {
    /// All six faces, in the order x-, x+, y-, y+, z-, z+.
    pub const ALL: [Face; 6] = [
        Face::West,
        Face::East,
        Face::South,
        Face::North,
        Face::Bottom,
        Face::Top,
    ];
    /// Axis normal to the face: 0 = x, 1 = y, 2 = z.
    pub fn axis(self) -> usize {
        match self {
            Face::West | Face::East => 0,
            Face::South | Face::North => 1,
            Face::Bottom | Face::Top => 2,
        }
    }
    /// True for the face at the high end of its axis.
    pub fn is_high(self) -> bool {
        matches!(self, Face::East | Face::North | Face::Top)
    }
}

/// Boundary condition of one face of the box (the flag of its ghost cells).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum BoundaryKind {
    /// Flag 9: the opposite face continues the domain.
    Periodic,
    /// Flag 2: zero normal velocity and zero shear stress.
    FreeSlip,
    /// Flag 3: zero velocity, or a wall moving in its own plane with `wall_velocity` (m/s).
    NoSlip { wall_velocity: [f64; 3] },
    /// Flag 5: prescribed (dynamic) pressure p' = 0; zero normal gradient of the velocity.
    Pressure,
    /// Flag 9 (the domain continues, as for a periodic face): a face between the slabs of two
    /// ranks, whose ghost layer the neighbouring rank fills (`fluid::slab`).
    Halo,
}

impl BoundaryKind {
    /// The thesis's flag code (fig. 4.3).
    pub fn flag(self) -> u8 {
        match self {
            BoundaryKind::FreeSlip => 2,
            BoundaryKind::NoSlip { .. } => 3,
            BoundaryKind::Pressure => 5,
            BoundaryKind::Periodic | BoundaryKind::Halo => 9,
        }
    }
    /// True for a solid wall (free slip or no slip): zero normal velocity, zero pressure flux.
    pub fn is_wall(self) -> bool {
        matches!(self, BoundaryKind::FreeSlip | BoundaryKind::NoSlip { .. })
    }
}

/// Grids with fewer cells than this run their loops on the calling thread.
pub const SERIAL_CELLS: usize = 16384;

/// Flag code of interior cells.
pub const FLAG_INTERIOR: u8 = 1;
/// Flag code of edge and corner ghost cells.
pub const FLAG_CORNER: u8 = 7;

/// Uniform staggered grid with one ghost layer.
#[derive(Clone, Debug)]
pub struct Grid {
    /// Number of interior cells along x, y, z.
    pub n: [usize; 3],
    /// Cell size along x, y, z (m).
    pub h: [f64; 3],
    /// Box size along x, y, z (m).
    pub size: [f64; 3],
    /// Index strides of the padded array along x, y, z.
    pub stride: [usize; 3],
    /// Boundary kinds of the six faces, in [`Face::ALL`] order.
    pub faces: [BoundaryKind; 6],
}

impl Grid {
    /// A grid over `size` (m) with `cells` interior cells and the given face boundary kinds.
    pub fn new(size: [f64; 3], cells: [usize; 3], faces: [BoundaryKind; 6]) -> Grid {
        let h = [
            size[0] / cells[0] as f64,
            size[1] / cells[1] as f64,
            size[2] / cells[2] as f64,
        ];
        let stride = [1, cells[0] + 2, (cells[0] + 2) * (cells[1] + 2)];
        Grid {
            n: cells,
            h,
            size,
            stride,
            faces,
        }
    }

    /// Length of a padded field array.
    pub fn len(&self) -> usize {
        (self.n[0] + 2) * (self.n[1] + 2) * (self.n[2] + 2)
    }

    /// Always false: a grid has at least one cell.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// Number of interior cells.
    pub fn cell_count(&self) -> usize {
        self.n[0] * self.n[1] * self.n[2]
    }

    /// Volume of one cell (m^3).
    pub fn cell_volume(&self) -> f64 {
        self.h[0] * self.h[1] * self.h[2]
    }

    /// Padded linear index of (i, j, k).
    #[inline(always)]
    pub fn idx(&self, i: usize, j: usize, k: usize) -> usize {
        i + self.stride[1] * j + self.stride[2] * k
    }

    /// Smallest number of items one parallel task takes: `items_per_task` normally, and all of
    /// them (a single task on the calling thread, no thread wake-ups) for grids below
    /// [`SERIAL_CELLS`], where waking workers costs more than the work they would share.
    pub fn min_len(&self, items_per_task: usize) -> usize {
        if self.cell_count() < SERIAL_CELLS {
            usize::MAX
        } else {
            items_per_task
        }
    }

    /// Length of one padded z-plane.
    pub fn plane_len(&self) -> usize {
        self.stride[2]
    }

    /// The grid of the slab of `count` cells along x that starts after `start` cells (of this
    /// grid's `nx`), with `halo` faces where [`BoundaryKind::Halo`] replaces this grid's x faces:
    /// the same cells, the same y and z.
    pub fn slab(&self, start: usize, count: usize, halo: [bool; 2]) -> Grid {
        let mut faces = self.faces;
        for (side, halo) in halo.into_iter().enumerate() {
            if halo {
                faces[side] = BoundaryKind::Halo;
            }
        }
        assert!(
            start + count <= self.n[0] && count > 0,
            "a slab lies inside the grid"
        );
        let mut grid = Grid::new(
            [count as f64 * self.h[0], self.size[1], self.size[2]],
            [count, self.n[1], self.n[2]],
            faces,
        );
        grid.h = self.h;
        grid
    }

    /// Boundary kind of a face.
    pub fn face(&self, face: Face) -> BoundaryKind {
        self.faces[face as usize]
    }

    /// True when the axis is periodic (both its faces are).
    pub fn is_periodic(&self, axis: usize) -> bool {
        self.faces[2 * axis] == BoundaryKind::Periodic
    }

    /// The axes along which a field can vary: every axis but one of a single cell between
    /// periodic or free-slip faces, whose ghosts repeat that cell (the normal velocity is zero
    /// on both free-slip faces), so that every difference along it, and the stresses and
    /// advection it carries, is zero: a column run's 2 x 1 x N grid is uniform in y, as is the
    /// thesis's slice of one cell between free-slip side walls. The viscous limit of the step
    /// sums only these axes.
    pub fn varying_axes(&self) -> [bool; 3] {
        let mirrored =
            |face: BoundaryKind| matches!(face, BoundaryKind::Periodic | BoundaryKind::FreeSlip);
        std::array::from_fn(|axis| {
            let uniform = self.n[axis] == 1
                && mirrored(self.faces[2 * axis])
                && mirrored(self.faces[2 * axis + 1]);
            !uniform
        })
    }

    /// Padded index range (inclusive) of the face-velocity unknowns of component `axis` along its
    /// own axis: faces on walls are not unknowns, faces on a pressure boundary are.
    pub fn face_range(&self, axis: usize) -> (usize, usize) {
        let n = self.n[axis];
        if self.is_periodic(axis) {
            return (1, n);
        }
        let hi = if self.faces[2 * axis + 1].is_wall() {
            n - 1
        } else {
            n
        };
        (1, hi)
    }

    /// Padded index ranges (inclusive) along x, y, z of the face unknowns of velocity
    /// component `axis`: its own axis as in [`Grid::face_range`], all interior cells otherwise.
    pub fn unknown_ranges(&self, axis: usize) -> [(usize, usize); 3] {
        std::array::from_fn(|d| {
            if d == axis {
                self.face_range(d)
            } else {
                (1, self.n[d])
            }
        })
    }

    /// Height of the centre of padded cell layer `k` (m).
    pub fn z_centre(&self, k: usize) -> f64 {
        (k as f64 - 0.5) * self.h[2]
    }

    /// Fraction (0 to 1) of padded cell layer `k` that lies above the height `z` (m).
    pub fn fraction_above(&self, k: usize, z: f64) -> f64 {
        ((self.z_centre(k) + 0.5 * self.h[2] - z) / self.h[2]).clamp(0.0, 1.0)
    }

    /// Coordinate of the centre of padded cell `index` along `axis` (m).
    pub fn centre(&self, axis: usize, index: usize) -> f64 {
        (index as f64 - 0.5) * self.h[axis]
    }

    /// The flag matrix of the padded grid (thesis fig. 4.3), x fastest.
    pub fn flag_matrix(&self) -> Vec<u8> {
        let mut flags = vec![FLAG_INTERIOR; self.len()];
        for k in 0..self.n[2] + 2 {
            for j in 0..self.n[1] + 2 {
                for i in 0..self.n[0] + 2 {
                    let index = [i, j, k];
                    let mut ghost_faces = Face::ALL.iter().filter(|face| {
                        let axis = face.axis();
                        let at = index[axis];
                        if face.is_high() {
                            at == self.n[axis] + 1
                        } else {
                            at == 0
                        }
                    });
                    let first = ghost_faces.next();
                    let flag = match (first, ghost_faces.next()) {
                        (None, _) => FLAG_INTERIOR,
                        (Some(face), None) => self.face(*face).flag(),
                        (Some(_), Some(_)) => FLAG_CORNER,
                    };
                    flags[self.idx(i, j, k)] = flag;
                }
            }
        }
        flags
    }

    /// The x-z cross-section of the flag matrix at padded row `j`, top row first, as text.
    pub fn flag_cross_section_xz(&self, j: usize) -> String {
        let flags = self.flag_matrix();
        let mut text = String::new();
        for k in (0..self.n[2] + 2).rev() {
            let row: Vec<String> = (0..self.n[0] + 2)
                .map(|i| flags[self.idx(i, j, k)].to_string())
                .collect();
            text.push_str(&row.join(" "));
            text.push('\n');
        }
        text
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flag_matrix_matches_thesis_figure_c2() {
        // Appendix C: periodic x (9), no-slip bottom (3), prescribed-pressure top (5), corners 7.
        let faces = [
            BoundaryKind::Periodic,
            BoundaryKind::Periodic,
            BoundaryKind::FreeSlip,
            BoundaryKind::FreeSlip,
            BoundaryKind::NoSlip {
                wall_velocity: [0.0; 3],
            },
            BoundaryKind::Pressure,
        ];
        let grid = Grid::new([0.02, 0.0012, 0.02], [6, 1, 4], faces);
        let section = grid.flag_cross_section_xz(1);
        let expected = "7 5 5 5 5 5 5 7\n9 1 1 1 1 1 1 9\n9 1 1 1 1 1 1 9\n\
                        9 1 1 1 1 1 1 9\n9 1 1 1 1 1 1 9\n7 3 3 3 3 3 3 7\n";
        assert_eq!(section, expected);
        let flags = grid.flag_matrix();
        assert_eq!(flags[grid.idx(1, 0, 1)], 2);
    }

    #[test]
    fn face_ranges_follow_boundaries() {
        let wall = BoundaryKind::NoSlip {
            wall_velocity: [0.0; 3],
        };
        let faces = [
            BoundaryKind::Periodic,
            BoundaryKind::Periodic,
            BoundaryKind::FreeSlip,
            BoundaryKind::FreeSlip,
            wall,
            BoundaryKind::Pressure,
        ];
        let grid = Grid::new([1.0, 1.0, 1.0], [4, 5, 6], faces);
        assert_eq!(grid.face_range(0), (1, 4));
        assert_eq!(grid.face_range(1), (1, 4));
        assert_eq!(grid.face_range(2), (1, 6));
    }
}
