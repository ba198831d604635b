//! The box the grains live in (periodic sides, flat walls) and the geometry of a contact:
//! the minimum image, the overlap, the normal and the contact point's velocity of a pair or of
//! a grain and a wall.

use serde::{Deserialize, Serialize};

use super::Particles;
use super::contact::{ContactGeometry, add, cross, dot, scale, sub};

/// A flat wall: the plane z = `height` moving in its own plane with `velocity`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Wall {
    pub height: f64,
    pub velocity: [f64; 3],
}

/// The box the particles live in.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ParticleBox {
    /// [Lx, Ly, Lz] (m).
    pub size: [f64; 3],
    /// Periodic x and y.
    pub periodic: [bool; 2],
    /// Wall below the particles (normal +z), usually at z = 0.
    pub bottom: Option<Wall>,
    /// Wall above the particles (normal -z).
    pub top: Option<Wall>,
}

impl ParticleBox {
    /// A box of `size` (m), periodic in x and y, over a wall at rest at z = 0, open at the top:
    /// the column of a bed on its floor.
    pub fn periodic_over_floor(size: [f64; 3]) -> ParticleBox {
        ParticleBox {
            size,
            periodic: [true, true],
            bottom: Some(Wall {
                height: 0.0,
                velocity: [0.0; 3],
            }),
            top: None,
        }
    }

    /// Minimum-image form of a separation vector: L is subtracted beyond L/2 and added below
    /// -L/2, without a branch (in a narrow column half the listed pairs cross a periodic side,
    /// so a branch would be mispredicted often); `value - L * (+1, 0 or -1)` rounds exactly as
    /// `value - L`, `value` and `value + L` do.
    #[inline(always)]
    pub fn minimum_image(&self, mut r: [f64; 3]) -> [f64; 3] {
        for (d, value) in r.iter_mut().enumerate().take(2) {
            if self.periodic[d] {
                let length = self.size[d];
                let half = 0.5 * length;
                let images = i32::from(*value > half) - i32::from(*value < -half);
                *value -= length * f64::from(images);
            }
        }
        r
    }

    /// Map a position back into [0, L) along periodic axes.
    #[inline(always)]
    pub fn wrap(&self, mut p: [f64; 3]) -> [f64; 3] {
        for (d, value) in p.iter_mut().enumerate().take(2) {
            if self.periodic[d] {
                let length = self.size[d];
                if *value >= length {
                    *value -= length;
                } else if *value < 0.0 {
                    *value += length;
                }
            }
        }
        p
    }
}

/// A grain's side of its contacts, read once for all of its pairs.
pub(super) struct Grain {
    pub(super) position: [f64; 3],
    pub(super) velocity: [f64; 3],
    /// R w: the velocity of the surface about the centre per unit normal (m/s).
    pub(super) surface_spin: [f64; 3],
    pub(super) radius: f64,
    pub(super) mass: f64,
    pub(super) fixed: bool,
}

impl Grain {
    #[inline(always)]
    pub(super) fn of(particles: &Particles, i: usize) -> Grain {
        let radius = particles.radius[i];
        Grain {
            position: particles.position[i],
            velocity: particles.velocity[i],
            surface_spin: scale(particles.angular_velocity[i], radius),
            radius,
            mass: particles.mass[i],
            fixed: particles.fixed[i],
        }
    }
}

impl Grain {
    /// Effective mass of a contact with grain j (kg): m_a m_j / (m_a + m_j), or the mobile
    /// grain's mass when the other one is fixed.
    #[inline(always)]
    pub(super) fn effective_mass_with(&self, particles: &Particles, j: usize) -> f64 {
        let (mi, mj) = (self.mass, particles.mass[j]);
        match (self.fixed, particles.fixed[j]) {
            (false, true) => mi,
            (true, false) => mj,
            _ => mi * mj / (mi + mj),
        }
    }
}

/// Geometry of the contact of grain `a` with grain j, if they overlap.
#[inline(always)]
pub(super) fn pair_contact(
    particles: &Particles,
    domain: &ParticleBox,
    a: &Grain,
    j: usize,
) -> Option<ContactGeometry> {
    let r = domain.minimum_image(sub(particles.position[j], a.position));
    let rj = particles.radius[j];
    let reach = a.radius + rj;
    let distance_squared = dot(r, r);
    if distance_squared >= reach * reach {
        return None;
    }
    let distance = distance_squared.sqrt();
    let normal = scale(r, 1.0 / distance);
    let spin = add(a.surface_spin, scale(particles.angular_velocity[j], rj));
    let relative_velocity = add(sub(a.velocity, particles.velocity[j]), cross(spin, normal));
    let effective_mass = a.effective_mass_with(particles, j);
    Some(ContactGeometry {
        normal,
        overlap: reach - distance,
        relative_velocity,
        effective_mass,
        effective_radius: a.radius * rj / (a.radius + rj),
        damping_scale: 1.0,
    })
}

/// Geometry of the contact of grain `a` with a wall below (`above = false`) or above it.
#[inline(always)]
pub(super) fn wall_contact(a: &Grain, wall: &Wall, above: bool) -> Option<ContactGeometry> {
    let radius = a.radius;
    let gap = wall_gap(a.position[2], wall, above);
    let normal = if above {
        [0.0, 0.0, 1.0]
    } else {
        [0.0, 0.0, -1.0]
    };
    if gap >= radius {
        return None;
    }
    let relative_velocity = add(
        sub(a.velocity, wall.velocity),
        cross(a.surface_spin, normal),
    );
    Some(ContactGeometry {
        normal,
        overlap: radius - gap,
        relative_velocity,
        effective_mass: a.mass,
        effective_radius: radius,
        damping_scale: 1.0,
    })
}

/// Distance (m) from the centre height `z` to a wall below (`above = false`) or above it.
#[inline(always)]
pub(super) fn wall_gap(z: f64, wall: &Wall, above: bool) -> f64 {
    if above {
        wall.height - z
    } else {
        z - wall.height
    }
}
