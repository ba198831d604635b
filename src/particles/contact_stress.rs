//! The grains' contact stress on horizontal planes, by the method of planes (Todd, Evans &
//! Daivis 1995; in granular beds e.g. Campbell 1989):
//!
//! ```text
//! tau_c(h)   =  (1/A) sum_{contacts across h} F_x(on the lower body, from the upper)   (Pa)
//! sigma_c(h) = -(1/A) sum_{contacts across h} F_z(on the lower body, from the upper)   (Pa)
//! ```
//!
//! A contact lies across the plane at height h when one body's centre lies below h and the
//! other's at or above it (the floor counts as a body below every grain, a lid above); A = L_x L_y is the
//! plan. `tau_c` is the shear stress that the grains above h exert on those below, `sigma_c` the
//! normal stress, compressive positive. In a bed at rest the grains above h are in balance, so
//! sigma_c(h) is their buoyant weight per unit area and tau_c(h) the horizontal load they carry
//! (a body force, the fluid's drag); under a sheet, tau_c / sigma_c is the bed's mobilised
//! friction, which reaches the grains' friction angle where the bed yields (the Coulomb depth of
//! the mobile layer). The kinetic (streaming) part of the granular stress, rho_s c <u'w'>, is not
//! in it: it matters in the dilute sheet, not in the bed below it.
//!
//! Each contact's force is the law's for the present state with the stored tangential stretch
//! (no further integration), so the diagnostic changes nothing; pairs of two fixed grains (the
//! rough layer) carry nothing and are left out. The pairs of two sleeping grains, which the
//! neighbour list leaves out while both sleep, are taken from the histories the sleep keeps
//! aside for them: sleeping grains keep the overlaps and stretches they fell asleep with, and so
//! the static forces they had.

use std::collections::HashMap;

use super::contact::{ContactHistory, ContactLaw, dashpot_factor, rotate_into_plane};
use super::sleep::for_each_listed_pair;
use super::{DemModel, Grain, pair_contact, wall_contact};

/// The contact stresses on planes at given heights.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ContactStress {
    /// Shear stress tau_c (Pa) of the grains above each plane on those below, along x.
    pub shear: Vec<f64>,
    /// Normal stress sigma_c (Pa), compressive positive.
    pub normal: Vec<f64>,
}

impl DemModel {
    /// The contact stress on the horizontal planes at `heights` (m, in any order).
    pub fn contact_stress(&self, heights: &[f64]) -> ContactStress {
        let mut stress = ContactStress {
            shear: vec![0.0; heights.len()],
            normal: vec![0.0; heights.len()],
        };
        let particles = &self.particles;
        let law = self.law.law();
        let mut book_pair = |i: usize, j: usize, history: &ContactHistory| {
            let owner = Grain::of(particles, i);
            if let Some(force) = self.present_force(law, &owner, j, history) {
                let heights_of = [owner.position[2], particles.position[j][2]];
                stress.add_across(heights, heights_of, force);
            }
        };
        for_each_listed_pair(&self.neighbours, |i, j, history| {
            // Two fixed grains (the rough layer) carry nothing between them.
            if !(particles.fixed[i] && particles.fixed[j]) {
                book_pair(i, j, history);
            }
        });
        if let Some(sleep) = &self.sleep {
            // The pairs of two sleeping grains, which the list leaves out while both sleep.
            let index: HashMap<u64, usize> =
                (0..particles.len()).map(|i| (particles.id[i], i)).collect();
            for (&(first, second), history) in sleep.dormant_pairs() {
                if let (Some(&i), Some(&j)) = (index.get(&first), index.get(&second)) {
                    book_pair(i, j, history);
                }
            }
        }
        let wall_law = self.wall_law.law();
        let walls = [self.domain.bottom, self.domain.top];
        for i in (0..particles.len()).filter(|&i| !particles.fixed[i]) {
            let grain = Grain::of(particles, i);
            for (side, wall) in walls.iter().enumerate() {
                let Some(wall) = wall else { continue };
                let Some(mut contact) = wall_contact(&grain, wall, side == 1) else {
                    continue;
                };
                let history = self.wall_history[i][side];
                contact.damping_scale = dashpot_factor(
                    history.damping_scale,
                    self.wet_restitution.as_ref(),
                    &contact,
                );
                let mut stretch = history.stretch;
                let on_grain = wall_law.force(&contact, &mut stretch, 0.0).total;
                stress.add_across(heights, [grain.position[2], wall.height], on_grain);
            }
        }
        let area = self.domain.size[0] * self.domain.size[1];
        for value in stress.shear.iter_mut().chain(stress.normal.iter_mut()) {
            *value /= area;
        }
        stress
    }

    /// The force on `owner` from grain `j` (N) in the present state, with the pair's stored
    /// stretch turned into the present tangent plane; None while they do not touch.
    fn present_force(
        &self,
        law: &dyn ContactLaw,
        owner: &Grain,
        j: usize,
        history: &ContactHistory,
    ) -> Option<[f64; 3]> {
        let mut contact = pair_contact(&self.particles, &self.domain, owner, j)?;
        contact.damping_scale = dashpot_factor(
            history.damping_scale,
            self.wet_restitution.as_ref(),
            &contact,
        );
        let mut stretch = rotate_into_plane(history.stretch, contact.normal);
        Some(law.force(&contact, &mut stretch, 0.0).total)
    }
}

impl ContactStress {
    /// Book the force `on_first` (N) that the body at height `heights[0]` receives from the
    /// body at `heights[1]` on every plane between the two centres.
    fn add_across(&mut self, planes: &[f64], heights: [f64; 2], on_first: [f64; 3]) {
        let (low, high, on_lower) = if heights[0] <= heights[1] {
            (heights[0], heights[1], on_first)
        } else {
            (heights[1], heights[0], neg(on_first))
        };
        for (k, &plane) in planes.iter().enumerate() {
            if low < plane && plane <= high {
                self.shear[k] += on_lower[0];
                self.normal[k] -= on_lower[2];
            }
        }
    }
}

fn neg(v: [f64; 3]) -> [f64; 3] {
    [-v[0], -v[1], -v[2]]
}
