//! When the Verlet list must be rebuilt: a bound on how far two grains that may touch have
//! moved relative to each other since the last build.
//!
//! A pair left out of the list was at least `R_i + R_j + skin` apart at the build; it can touch
//! only once its relative displacement `|d_j - d_i|` exceeds the skin (d = x - x_build, nearest
//! periodic image). The classic test bounds that by `2 max |d|` (rebuild when one grain has
//! moved half the skin). In sheet flow that test fires every few steps although neighbours move
//! together: a layer at 1.5 m/s carries its grains one skin in a few steps while they barely
//! move relative to one another.
//!
//! Two grains that touch are less than one cut-off (`2 R_max + skin`) apart in z, so they lie in
//! the same or in adjacent horizontal slabs of that height. Per slab s the pass records, for the
//! grains now in it (fixed grains with d = 0 included):
//!
//! ```text
//! box:     low_s <= d <= high_s                (component by component)
//! sphere:  |d - c_s| <= rho_s                  (c_s any centre, here the last step's box middle)
//! ```
//!
//! and for two slabs a, b (a = b, or adjacent) and any grains i in a and j in b:
//!
//! ```text
//! |d_j - d_i|^2 <= sum_c (max(high_a,c, high_b,c) - min(low_a,c, low_b,c))^2
//! |d_j - d_i|   <= |c_b - c_a| + rho_a + rho_b
//! ```
//!
//! The list is safe while, for every such pair of slabs, one of the bounds stays within the
//! skin, or while no grain has moved half the skin (the classic test, which the sphere bound
//! contains when the centres are zero). Every bound is rigorous, so no contact is ever missed; a
//! displacement seen through the periodic image (a grain that travelled more than half the box)
//! only makes the bound looser. Forces do not depend on when the list is rebuilt (see
//! `neighbours`), so the test changes run time only.

use super::ParticleBox;
use super::contact::{dot, sub};

/// The displacements since the last build, slab by slab (see the module's doc).
#[derive(Clone, Debug, Default)]
pub struct SlabDisplacements {
    /// Slab height (m).
    height: f64,
    /// Per slab: component-wise least and greatest displacement (m; +inf and -inf when empty),
    /// and the largest squared distance of a displacement from the slab's centre (m^2).
    low: Vec<[f64; 3]>,
    high: Vec<[f64; 3]>,
    radius_squared: Vec<f64>,
    /// The slabs holding grains: `occupied.0..occupied.1`.
    occupied: (usize, usize),
    /// The largest |d|^2 of any grain (m^2).
    largest_squared: f64,
}

impl SlabDisplacements {
    /// Empty slabs of `height` (m) over `box_height` (m).
    pub fn new(box_height: f64, height: f64) -> SlabDisplacements {
        let count = ((box_height / height).floor() as usize).max(1);
        SlabDisplacements {
            height,
            low: vec![[f64::INFINITY; 3]; count],
            high: vec![[f64::NEG_INFINITY; 3]; count],
            radius_squared: vec![0.0; count],
            occupied: (count, 0),
            largest_squared: 0.0,
        }
    }

    /// Number of slabs.
    pub fn len(&self) -> usize {
        self.low.len()
    }

    /// True when there are no slabs (never, once built by `new`).
    pub fn is_empty(&self) -> bool {
        self.low.is_empty()
    }

    /// Forget every recorded displacement, keeping the slabs.
    pub fn clear(&mut self) {
        let (first, last) = self.occupied;
        for slab in first..last {
            self.low[slab] = [f64::INFINITY; 3];
            self.high[slab] = [f64::NEG_INFINITY; 3];
            self.radius_squared[slab] = 0.0;
        }
        self.occupied = (self.len(), 0);
        self.largest_squared = 0.0;
    }

    /// The slab of height z (m), clamped into the box (the cast sends negative values and NaN
    /// to 0).
    #[inline(always)]
    pub fn slab_of(&self, z: f64) -> usize {
        ((z / self.height) as usize).min(self.len() - 1)
    }

    /// Record the displacement `d` (m) of a grain now at height `z` (m), measured against the
    /// slab centres `centres`.
    #[inline(always)]
    pub fn add(&mut self, z: f64, d: [f64; 3], centres: &[[f64; 3]]) {
        let slab = self.slab_of(z);
        let (low, high) = (&mut self.low[slab], &mut self.high[slab]);
        for c in 0..3 {
            low[c] = least(low[c], d[c]);
            high[c] = greatest(high[c], d[c]);
        }
        let from_centre = sub(d, centres[slab]);
        self.radius_squared[slab] =
            greatest(self.radius_squared[slab], dot(from_centre, from_centre));
        self.largest_squared = greatest(self.largest_squared, dot(d, d));
        self.occupied = (self.occupied.0.min(slab), self.occupied.1.max(slab + 1));
    }

    /// Take in what `other` (same slabs and centres) recorded.
    pub fn merge(&mut self, other: &SlabDisplacements) {
        let (first, last) = other.occupied;
        for slab in first..last {
            for c in 0..3 {
                self.low[slab][c] = self.low[slab][c].min(other.low[slab][c]);
                self.high[slab][c] = self.high[slab][c].max(other.high[slab][c]);
            }
            self.radius_squared[slab] = self.radius_squared[slab].max(other.radius_squared[slab]);
        }
        if first < last {
            self.occupied = (self.occupied.0.min(first), self.occupied.1.max(last));
        }
        self.largest_squared = self.largest_squared.max(other.largest_squared);
    }

    /// True when some pair of grains in the same or adjacent slabs may have moved more than
    /// `skin` (m) relative to each other, by every bound of the module's doc.
    pub fn may_exceed(&self, skin: f64, centres: &[[f64; 3]]) -> bool {
        if self.largest_squared <= 0.25 * skin * skin {
            return false;
        }
        let (first, last) = self.occupied;
        (first..last).any(|a| {
            let partners = a..(a + 2).min(last);
            partners.into_iter().any(|b| {
                let box_bound: f64 = (0..3)
                    .map(|c| {
                        let extent = self.high[a][c].max(self.high[b][c])
                            - self.low[a][c].min(self.low[b][c]);
                        extent * extent
                    })
                    .sum();
                let between = sub(centres[b], centres[a]);
                let sphere_bound = dot(between, between).sqrt()
                    + self.radius_squared[a].sqrt()
                    + self.radius_squared[b].sqrt();
                box_bound > skin * skin && sphere_bound > skin
            })
        })
    }

    /// The middle of each occupied slab's box, as the centres of the next step (zero where a
    /// slab is empty).
    pub fn box_middles(&self, centres: &mut [[f64; 3]]) {
        for (slab, centre) in centres.iter_mut().enumerate() {
            *centre = if self.low[slab][0] <= self.high[slab][0] {
                std::array::from_fn(|c| 0.5 * (self.low[slab][c] + self.high[slab][c]))
            } else {
                [0.0; 3]
            };
        }
    }
}

/// The smaller of a kept value and a new one (one instruction, where `f64::min` needs three for
/// its NaN rule; a NaN `new` is ignored, as `f64::min` ignores it).
#[inline(always)]
fn least(kept: f64, new: f64) -> f64 {
    if new < kept { new } else { kept }
}

/// The larger of a kept value and a new one (see [`least`]).
#[inline(always)]
fn greatest(kept: f64, new: f64) -> f64 {
    if new > kept { new } else { kept }
}

/// The displacement of a grain at `position` since the list was built with it at `reference`
/// (m), through the nearest periodic image.
#[inline(always)]
pub fn displacement(domain: &ParticleBox, position: [f64; 3], reference: [f64; 3]) -> [f64; 3] {
    domain.minimum_image(sub(position, reference))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::particles::bed::Random;

    /// The bound never lets a pair in the same or adjacent slabs exceed the skin: random
    /// displacement fields (a sheared layer with fluctuations, pure noise) checked against the
    /// largest relative displacement over all pairs by brute force.
    #[test]
    fn no_pair_within_reach_exceeds_the_skin_unnoticed() {
        let mut random = Random::new(5);
        let (height, skin) = (1.0, 0.2);
        let mut unsafe_seen = 0;
        let mut safe_seen = 0;
        for trial in 0..400 {
            let shear = [0.0, 0.02, 0.2][trial % 3];
            let noise = 0.002 + 0.06 * random.uniform();
            let grains: Vec<(f64, [f64; 3])> = (0..60)
                .map(|_| {
                    let z = 6.0 * random.uniform();
                    let d = [
                        shear * z + noise * (random.uniform() - 0.5),
                        noise * (random.uniform() - 0.5),
                        noise * (random.uniform() - 0.5),
                    ];
                    (z, d)
                })
                .collect();
            let centres = vec![[shear * 3.0, 0.0, 0.0]; 6];
            let mut slabs = SlabDisplacements::new(6.0, height);
            for &(z, d) in &grains {
                slabs.add(z, d, &centres);
            }
            let mut worst: f64 = 0.0;
            for &(zi, di) in &grains {
                for &(zj, dj) in &grains {
                    if (zi - zj).abs() < height {
                        let r = sub(dj, di);
                        worst = worst.max(dot(r, r).sqrt());
                    }
                }
            }
            if slabs.may_exceed(skin, &centres) {
                unsafe_seen += 1;
            } else {
                safe_seen += 1;
                assert!(worst <= skin, "trial {trial}: {worst} > {skin} unnoticed");
            }
        }
        // Both verdicts occur, so the test exercises the bound.
        assert!(
            unsafe_seen > 40 && safe_seen > 40,
            "{unsafe_seen} {safe_seen}"
        );
    }

    /// A layer moving as a block many skins far never needs a rebuild; one grain that moves
    /// against it by more than the skin does.
    #[test]
    fn a_block_translation_needs_no_rebuild_but_relative_motion_does() {
        let centres = vec![[0.0; 3]; 4];
        let mut slabs = SlabDisplacements::new(4.0, 1.0);
        for k in 0..20 {
            slabs.add(0.2 * k as f64, [0.5, 0.1, 0.0], &centres);
        }
        assert!(!slabs.may_exceed(0.01, &centres));
        slabs.add(1.5, [0.5 - 0.02, 0.1, 0.0], &centres);
        assert!(slabs.may_exceed(0.01, &centres));
        slabs.clear();
        slabs.add(3.5, [0.004, 0.0, 0.0], &centres);
        assert!(!slabs.may_exceed(0.01, &centres));
    }
}
