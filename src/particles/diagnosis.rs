//! What a failed run needs told about its grains: the deepest contact, the consistency of
//! the arrays, and a grain that left the box.

use super::contact::dot;
use super::neighbours;
use super::{DemModel, Grain, pair_contact, wall_contact};

/// The deepest contact of a state: the ids of the two grains (`None` for a wall), the overlap
/// over the smaller diameter, and what the diagnosis of a failed run needs to tell a hard impact
/// (fast grains, a large closing speed) from a crushed packing (slow grains deep in the bed).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DeepestOverlap {
    pub first: u64,
    pub second: Option<u64>,
    pub relative_overlap: f64,
    /// Centre heights of the two grains (m); the wall's height for a wall.
    pub heights: [f64; 2],
    /// Speeds of the two grains (m/s); the wall's speed for a wall.
    pub speeds: [f64; 2],
    /// Whether each grain is a fixed (rough-bed) one; a wall counts as fixed.
    pub fixed: [bool; 2],
    /// Normal closing speed of the contact (m/s), positive while the overlap still grows.
    pub closing_speed: f64,
}

impl DemModel {
    /// The pair or grain-wall contact of largest relative overlap among the listed pairs (for the
    /// diagnosis of a failed run; a full scan of the neighbour list).
    pub fn deepest_overlap(&self) -> Option<DeepestOverlap> {
        let particles = &self.particles;
        let speed = |i: usize| dot(particles.velocity[i], particles.velocity[i]).sqrt();
        let mut deepest: Option<DeepestOverlap> = None;
        let mut consider = |candidate: DeepestOverlap| {
            if deepest.is_none_or(|d| candidate.relative_overlap > d.relative_overlap) {
                deepest = Some(candidate);
            }
        };
        for (chunk_index, chunk) in self.neighbours.chunks.iter().enumerate() {
            for local in 0..chunk.offsets.len().saturating_sub(1) {
                let i = chunk_index * neighbours::CHUNK + local;
                for &j in &chunk.neighbours[chunk.offsets[local]..chunk.offsets[local + 1]] {
                    let j = j as usize;
                    if let Some(contact) =
                        pair_contact(particles, &self.domain, &Grain::of(particles, i), j)
                    {
                        consider(DeepestOverlap {
                            first: particles.id[i],
                            second: Some(particles.id[j]),
                            relative_overlap: contact.overlap
                                / (2.0 * particles.radius[i].min(particles.radius[j])),
                            heights: [particles.position[i][2], particles.position[j][2]],
                            speeds: [speed(i), speed(j)],
                            fixed: [particles.fixed[i], particles.fixed[j]],
                            closing_speed: dot(contact.relative_velocity, contact.normal),
                        });
                    }
                }
            }
        }
        for i in 0..particles.len() {
            for (side, wall) in [self.domain.bottom, self.domain.top]
                .into_iter()
                .enumerate()
            {
                let Some(wall) = wall else { continue };
                if let Some(contact) = wall_contact(&Grain::of(particles, i), &wall, side == 1) {
                    consider(DeepestOverlap {
                        first: particles.id[i],
                        second: None,
                        relative_overlap: contact.overlap / (2.0 * particles.radius[i]),
                        heights: [particles.position[i][2], wall.height],
                        speeds: [speed(i), dot(wall.velocity, wall.velocity).sqrt()],
                        fixed: [particles.fixed[i], true],
                        closing_speed: dot(contact.relative_velocity, contact.normal),
                    });
                }
            }
        }
        deepest
    }

    /// Check that the arrays of a model read from a checkpoint fit together (one entry per
    /// grain, neighbour indices in range), so that a forged or damaged state is refused rather
    /// than crashing the run; the error says what does not fit.
    pub fn check_consistency(&self) -> Result<(), String> {
        let p = &self.particles;
        let n = p.len();
        let per_grain = [
            ("position", p.position.len()),
            ("velocity", p.velocity.len()),
            ("angular_velocity", p.angular_velocity.len()),
            ("force", p.force.len()),
            ("torque", p.torque.len()),
            ("radius", p.radius.len()),
            ("mass", p.mass.len()),
            ("inertia", p.inertia.len()),
            ("fixed", p.fixed.len()),
            ("inverse_mass", self.inverse_mass.len()),
            ("wall_history", self.wall_history.len()),
            ("previous_force", self.previous_force.len()),
            ("previous_torque", self.previous_torque.len()),
        ];
        let mut lengths: Vec<(&str, usize)> = per_grain.to_vec();
        if let Some(load) = &self.fluid {
            lengths.extend([
                ("fluid external", load.external.len()),
                ("fluid exchange", load.exchange.len()),
                ("fluid drag_coefficient", load.drag_coefficient.len()),
                ("fluid velocity", load.fluid_velocity.len()),
                ("fluid added_mass", load.added_mass.len()),
                ("fluid exchange_force", load.exchange_force.len()),
                ("fluid exchange_impulse", load.exchange_impulse.len()),
                ("fluid turbulent_velocity", load.turbulent_velocity.len()),
                ("fluid walk_state", load.walk_state.len()),
                ("fluid walk_draws", load.walk_draws.len()),
                ("fluid walk_following", load.walk_following.len()),
            ]);
        }
        if let Some((name, length)) = lengths.iter().find(|(_, length)| *length != n) {
            return Err(format!("{length} entries of {name} for {n} grains"));
        }
        self.neighbours.check_consistency(n)
    }

    /// The first mobile grain with a non-finite position or outside the box: below the bottom
    /// wall, above the top wall (or `open_top`, when given, without one: the fluid grid's top in
    /// a coupled run), or beyond a non-periodic side; as (index, position).
    pub fn escaped_grain(&self, open_top: Option<f64>) -> Option<(usize, [f64; 3])> {
        let particles = &self.particles;
        let size = self.domain.size;
        let floor = self
            .domain
            .bottom
            .map_or(f64::NEG_INFINITY, |wall| wall.height);
        let ceiling = self
            .domain
            .top
            .map(|wall| wall.height)
            .or(open_top)
            .unwrap_or(f64::INFINITY);
        (0..particles.len()).find_map(|i| {
            let p = particles.position[i];
            let r = particles.radius[i];
            let outside_sides =
                (0..2).any(|d| !self.domain.periodic[d] && (p[d] < -r || p[d] > size[d] + r));
            let outside = !particles.fixed[i]
                && (!p.iter().all(|x| x.is_finite())
                    || p[2] < floor - r
                    || p[2] > ceiling + r
                    || outside_sides);
            outside.then_some((i, p))
        })
    }
}
