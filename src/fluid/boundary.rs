//! Boundary conditions: fill the ghost layer of a padded field from the flag of each face.
//!
//! For a face-normal velocity component on a wall the boundary face value is set to zero; for a
//! tangential component the ghost value mirrors the first interior value so that the wall value
//! (the average of the two) is the wall velocity: `ghost = 2 U_wall - interior` for no slip, and
//! `ghost = interior` (zero shear) for free slip. A prescribed-pressure face takes zero normal
//! gradient for every velocity component and `p' = 0` on the face (`ghost = -interior`).
//! Periodic faces copy the opposite interior layer; a face between two ranks' slabs (halo) is
//! left to the neighbouring rank. Faces are filled x, then y, then z, so edge and corner ghosts
//! (flag 7) are consistent.

use crate::grid::{BoundaryKind, Grid};

/// Which kind of quantity a field holds, for ghost filling.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FieldKind {
    /// Velocity component along the axis (0, 1, 2) stored on faces normal to it.
    Velocity(usize),
    /// Pressure-like scalar at cell centres: zero on a prescribed-pressure face, zero normal
    /// gradient on walls.
    Pressure,
    /// Any other cell-centred scalar (porosity, eddy viscosity): zero normal gradient everywhere.
    Scalar,
}

/// Fill all ghost values of `field` from its interior values and the face boundary kinds.
pub fn fill_ghosts(grid: &Grid, field: &mut [f64], kind: FieldKind) {
    for axis in 0..3 {
        fill_axis(grid, field, kind, axis);
    }
}

fn fill_axis(grid: &Grid, field: &mut [f64], kind: FieldKind, axis: usize) {
    let n = grid.n[axis];
    for high in [false, true] {
        let face = grid.faces[2 * axis + high as usize];
        let ghost = if high { n + 1 } else { 0 };
        let interior = if high { n } else { 1 };
        match face {
            BoundaryKind::Periodic => {
                let source = if high { 1 } else { n };
                copy_slab(grid, field, axis, ghost, source, |value| value);
            }
            BoundaryKind::FreeSlip | BoundaryKind::NoSlip { .. } => {
                let wall_velocity = match face {
                    BoundaryKind::NoSlip { wall_velocity } => Some(wall_velocity),
                    _ => None,
                };
                match kind {
                    FieldKind::Velocity(component) if component == axis => {
                        // Normal velocity: the wall's (zero, or an inflow through a porous
                        // plate) on the wall face, odd reflection beyond it.
                        let wall_face = if high { n } else { 0 };
                        let normal = wall_velocity.map_or(0.0, |velocity| velocity[axis]);
                        set_slab(grid, field, axis, wall_face, normal);
                        if high {
                            copy_slab(grid, field, axis, n + 1, n - 1, |value| -value);
                        }
                    }
                    FieldKind::Velocity(component) => match wall_velocity {
                        Some(velocity) => {
                            let twice_wall = 2.0 * velocity[component];
                            copy_slab(grid, field, axis, ghost, interior, |value| {
                                twice_wall - value
                            })
                        }
                        None => copy_slab(grid, field, axis, ghost, interior, |value| value),
                    },
                    FieldKind::Pressure | FieldKind::Scalar => {
                        copy_slab(grid, field, axis, ghost, interior, |value| value)
                    }
                }
            }
            BoundaryKind::Pressure => match kind {
                FieldKind::Pressure => {
                    copy_slab(grid, field, axis, ghost, interior, |value| -value)
                }
                _ => copy_slab(grid, field, axis, ghost, interior, |value| value),
            },
            // The neighbouring rank fills it (`fluid::slab::Ranks::fill`).
            BoundaryKind::Halo => {}
        }
    }
}

/// Assign `field[slab at coordinate target] = map(field[slab at coordinate source])` over the
/// whole padded extent of the other two axes.
fn copy_slab(
    grid: &Grid,
    field: &mut [f64],
    axis: usize,
    target: usize,
    source: usize,
    map: impl Fn(f64) -> f64,
) {
    let offset = source as isize - target as isize;
    let step = offset * grid.stride[axis] as isize;
    for_each_in_slab(grid, axis, target, |index| {
        field[index] = map(field[(index as isize + step) as usize]);
    });
}

fn set_slab(grid: &Grid, field: &mut [f64], axis: usize, coordinate: usize, value: f64) {
    for_each_in_slab(grid, axis, coordinate, |index| field[index] = value);
}

/// Visit every padded index whose coordinate along `axis` equals `coordinate`.
fn for_each_in_slab(grid: &Grid, axis: usize, coordinate: usize, mut visit: impl FnMut(usize)) {
    let (a, b) = match axis {
        0 => (1, 2),
        1 => (0, 2),
        _ => (0, 1),
    };
    for q in 0..grid.n[b] + 2 {
        for p in 0..grid.n[a] + 2 {
            let index = coordinate * grid.stride[axis] + p * grid.stride[a] + q * grid.stride[b];
            visit(index);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn channel_grid(top: BoundaryKind) -> Grid {
        let faces = [
            BoundaryKind::Periodic,
            BoundaryKind::Periodic,
            BoundaryKind::FreeSlip,
            BoundaryKind::FreeSlip,
            BoundaryKind::NoSlip {
                wall_velocity: [0.0; 3],
            },
            top,
        ];
        Grid::new([1.0, 1.0, 1.0], [3, 2, 4], faces)
    }

    #[test]
    fn moving_wall_ghost_gives_wall_velocity_on_the_face() {
        let grid = channel_grid(BoundaryKind::NoSlip {
            wall_velocity: [0.05, 0.0, 0.0],
        });
        let mut u = vec![0.01; grid.len()];
        fill_ghosts(&grid, &mut u, FieldKind::Velocity(0));
        let top = grid.idx(2, 1, 4);
        let ghost = grid.idx(2, 1, 5);
        assert!((0.5 * (u[top] + u[ghost]) - 0.05).abs() < 1e-15);
        let bottom_ghost = grid.idx(2, 1, 0);
        assert!((u[bottom_ghost] + 0.01).abs() < 1e-15);
    }

    #[test]
    fn wall_normal_velocity_is_zero_and_periodic_copies() {
        let grid = channel_grid(BoundaryKind::FreeSlip);
        let mut w: Vec<f64> = (0..grid.len()).map(|n| n as f64).collect();
        fill_ghosts(&grid, &mut w, FieldKind::Velocity(2));
        assert_eq!(w[grid.idx(2, 1, 0)], 0.0);
        assert_eq!(w[grid.idx(2, 1, 4)], 0.0);
        assert_eq!(w[grid.idx(0, 1, 2)], w[grid.idx(3, 1, 2)]);
        assert_eq!(w[grid.idx(4, 1, 2)], w[grid.idx(1, 1, 2)]);
    }

    #[test]
    fn pressure_face_is_dirichlet_for_pressure_only() {
        let grid = channel_grid(BoundaryKind::Pressure);
        let mut p = vec![3.0; grid.len()];
        fill_ghosts(&grid, &mut p, FieldKind::Pressure);
        assert_eq!(p[grid.idx(1, 1, 5)], -3.0);
        assert_eq!(p[grid.idx(1, 1, 0)], 3.0);
        let mut w = vec![3.0; grid.len()];
        fill_ghosts(&grid, &mut w, FieldKind::Velocity(2));
        assert_eq!(w[grid.idx(1, 1, 4)], 3.0);
        assert_eq!(w[grid.idx(1, 1, 5)], 3.0);
    }
}
