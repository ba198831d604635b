//! Normal lubrication between two close grains that do not touch (Reynolds' thin-film limit).

use serde::{Deserialize, Serialize};

use super::contact::{dot, scale, sub};
use super::{ParticleBox, Particles};

/// Normal lubrication between two close grains that do not touch (Reynolds' thin-film limit for
/// two spheres; Kim & Karrila 1991, §9.3): with the gap h = |r| - R_a - R_b and the approach
/// speed v_n = (v_a - v_b) . n (n from a to b),
///
/// ```text
/// F_a = -6 pi mu R*^2 v_n / max(h, h_min) n,   R* = R_a R_b / (R_a + R_b),   for h < h_max
/// ```
///
/// The fluid solver resolves the flow between grains down to a cell; this adds the squeeze-film
/// force it cannot. `h_min` stands for surface roughness (the force stays finite at contact) and
/// `h_max` must not exceed the neighbour-list skin.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Lubrication {
    /// Fluid dynamic viscosity mu (Pa s).
    pub viscosity: f64,
    /// Smallest gap the force is evaluated at (m).
    pub min_gap: f64,
    /// Gap beyond which there is no lubrication force (m).
    pub max_gap: f64,
}

impl Lubrication {
    /// The force on grain i from grain j, if their gap is below the cut-off.
    #[inline(always)]
    pub(super) fn force(
        &self,
        particles: &Particles,
        domain: &ParticleBox,
        i: usize,
        j: usize,
    ) -> Option<[f64; 3]> {
        let r = domain.minimum_image(sub(particles.position[j], particles.position[i]));
        let (ri, rj) = (particles.radius[i], particles.radius[j]);
        let distance = dot(r, r).sqrt();
        let gap = distance - ri - rj;
        if gap >= self.max_gap || gap <= 0.0 {
            return None;
        }
        let normal = scale(r, 1.0 / distance);
        let approach = dot(sub(particles.velocity[i], particles.velocity[j]), normal);
        let effective_radius = ri * rj / (ri + rj);
        let magnitude =
            6.0 * std::f64::consts::PI * self.viscosity * effective_radius.powi(2) * approach
                / gap.max(self.min_gap);
        Some(scale(normal, -magnitude))
    }
}
