//! Sediment diagnostics (docs/theory.md §4; thesis chapter 2): transport rate, per-layer profiles of
//! the grains, and the levels of the sheet-flow layer.
//!
//! ```text
//! q_s   = (1 / (L_x L_y)) sum_a V_a v_a,x                      transport rate (m^2/s)
//! c_k   = sum_a V_a w_k(z_a) / V_layer                          solid fraction of layer k
//! u_s,k = sum_a V_a w_k v_a,x / sum_a V_a w_k                   grain velocity (volume-weighted)
//! T_k   = (1/3) (<|v|^2>_k - |<v>_k|^2)                         granular temperature (m^2/s^2)
//! ```
//!
//! with w_k the one-cell hat in z of the porosity kernel (mirrored at walls), so every grain's
//! volume is counted once. Levels (linear interpolation between layer centres):
//! - still-bed level z_b: going up from the densest layer, the first height where the grains
//!   move (|u_s| > 5 % of max(max |u_s|, 1 cm/s)) or the bed thins (c < c_max / 2); at rest this
//!   is the bed surface, in sheet flow it lies below it, and when even the densest layer moves
//!   (the whole bed is sheet flow) it is that layer's centre;
//! - top of the sheet layer z_t: the highest height where c = 8 % (Dohmen-Janssen 1999);
//! - sheet-layer thickness delta_s = z_t - z_b; erosion depth d_c = z_b(t = 0) - z_b(t).

use crate::coupling::kernel::{Kernel, Staggering};
use crate::grid::Grid;
use crate::particles::Particles;

/// Solid fraction at the top of the sheet layer (Dohmen-Janssen 1999).
pub const SHEET_TOP_CONCENTRATION: f64 = 0.08;

/// Grain speed that counts as moving, relative to the reference speed.
pub const MOVING_FRACTION: f64 = 0.05;

/// Smallest reference speed (m/s), so that a bed at rest is not called moving by its jitter.
pub const MIN_REFERENCE_SPEED: f64 = 0.01;

/// Per-layer profiles of the grains, at the cell-centre heights.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct GrainProfiles {
    /// Solid volume fraction c (-).
    pub concentration: Vec<f64>,
    /// Volume-weighted grain x-velocity u_s (m/s); 0 where there are none.
    pub velocity: Vec<f64>,
    /// Sediment flux density c u_s (m/s).
    pub flux: Vec<f64>,
    /// Granular temperature T (m^2/s^2).
    pub temperature: Vec<f64>,
}

fn volume_of(radius: f64) -> f64 {
    4.0 / 3.0 * std::f64::consts::PI * radius.powi(3)
}

/// The profiles of the grains on the cell layers of `grid`.
pub fn grain_profiles(grid: &Grid, particles: &Particles) -> GrainProfiles {
    let kernel = Kernel::new(grid, 0.0);
    let nz = grid.n[2];
    let mut weight = vec![0.0; nz];
    let mut momentum = vec![[0.0; 3]; nz];
    let mut energy = vec![0.0; nz];
    for i in 0..particles.len() {
        let grain = volume_of(particles.radius[i]);
        let v = particles.velocity[i];
        let layers = kernel.axis_weights(2, particles.position[i][2], Staggering::Centre);
        for c in 0..layers.count {
            let (k, w) = (layers.index[c] - 1, layers.weight[c] * grain);
            weight[k] += w;
            for d in 0..3 {
                momentum[k][d] += w * v[d];
            }
            energy[k] += w * (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
        }
    }
    let layer_volume = grid.size[0] * grid.size[1] * grid.h[2];
    let mut profiles = GrainProfiles::default();
    for k in 0..nz {
        let c = weight[k] / layer_volume;
        let (u, temperature) = if weight[k] > 0.0 {
            let mean = momentum[k].map(|m| m / weight[k]);
            let mean_square = mean.iter().map(|m| m * m).sum::<f64>();
            (
                mean[0],
                ((energy[k] / weight[k] - mean_square) / 3.0).max(0.0),
            )
        } else {
            (0.0, 0.0)
        };
        profiles.concentration.push(c);
        profiles.velocity.push(u);
        profiles.flux.push(c * u);
        profiles.temperature.push(temperature);
    }
    profiles
}

/// Transport rate q_s (m^2/s) over a floor of `area` (m^2): all grains, fixed ones at rest.
pub fn transport_rate(particles: &Particles, area: f64) -> f64 {
    (0..particles.len())
        .map(|i| volume_of(particles.radius[i]) * particles.velocity[i][0])
        .sum::<f64>()
        / area
}

/// Fraction of grain `i`'s volume above the height `z` (m): `h^2 (3 R - h) / (4 R^3)` for a
/// cap of height `h`.
fn fraction_above(particles: &Particles, i: usize, z: f64) -> f64 {
    let r = particles.radius[i];
    let cap = (particles.position[i][2] + r - z).clamp(0.0, 2.0 * r);
    cap * cap * (3.0 * r - cap) / (4.0 * r * r * r)
}

/// x momentum (kg m/s) of the mobile grains' volume above the height `z` (m): each grain counts
/// with the fraction of its sphere above the plane.
pub fn grain_momentum_above(particles: &Particles, z: f64) -> f64 {
    (0..particles.len())
        .filter(|&i| !particles.fixed[i])
        .map(|i| fraction_above(particles, i, z) * particles.mass[i] * particles.velocity[i][0])
        .sum()
}

/// Mass (kg) and volume (m^3) of the mobile grains above the height `z` (m), each grain
/// counted with the fraction of its sphere above the plane.
pub fn grain_mass_and_volume_above(particles: &Particles, z: f64) -> (f64, f64) {
    (0..particles.len())
        .filter(|&i| !particles.fixed[i])
        .fold((0.0, 0.0), |(mass, volume), i| {
            let fraction = fraction_above(particles, i, z);
            (
                mass + fraction * particles.mass[i],
                volume + fraction * volume_of(particles.radius[i]),
            )
        })
}

/// Levels of the sheet-flow layer (m); NaN where a level does not exist.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SheetLevels {
    pub still_bed: f64,
    pub sheet_top: f64,
}

impl SheetLevels {
    /// Sheet-layer thickness delta_s (m).
    pub fn thickness(&self) -> f64 {
        self.sheet_top - self.still_bed
    }
}

/// Height where `values` crosses `level` between layer centres `k - 1` and `k` (linear).
fn crossing(heights: &[f64], values: &[f64], k: usize, level: f64) -> f64 {
    let (z0, z1) = (heights[k - 1], heights[k]);
    let (v0, v1) = (values[k - 1], values[k]);
    if v1 == v0 {
        return z0;
    }
    z0 + (level - v0) / (v1 - v0) * (z1 - z0)
}

/// The still-bed level and the top of the sheet layer from the profiles at `heights`, grains
/// moving above `MOVING_FRACTION` of max(max |u_s|, `MIN_REFERENCE_SPEED`).
pub fn sheet_levels(heights: &[f64], profiles: &GrainProfiles) -> SheetLevels {
    let reference = profiles
        .velocity
        .iter()
        .map(|u| u.abs())
        .fold(MIN_REFERENCE_SPEED, f64::max);
    sheet_levels_moving_above(heights, profiles, MOVING_FRACTION * reference)
}

/// [`sheet_levels`] with grains that move faster than `moving` (m/s) counted as moving: a
/// threshold fixed over a wave period, where the one of [`sheet_levels`] follows the largest
/// speed of each profile (so it is 150 times lower at flow reversal than at the crest of a
/// 1.5 m/s wave).
pub fn sheet_levels_moving_above(
    heights: &[f64],
    profiles: &GrainProfiles,
    moving: f64,
) -> SheetLevels {
    let c = &profiles.concentration;
    let speed: Vec<f64> = profiles.velocity.iter().map(|u| u.abs()).collect();
    let c_max = c.iter().copied().fold(0.0, f64::max);
    if c_max < SHEET_TOP_CONCENTRATION {
        return SheetLevels {
            still_bed: f64::NAN,
            sheet_top: f64::NAN,
        };
    }
    let dense = 0.5 * c_max;
    // The floor layers may be below c_max / 2 (a rough layer); start at the densest layer. If
    // even that one moves, the whole bed is in motion and the still bed is the densest layer.
    let densest = c.iter().position(|&value| value == c_max).unwrap_or(0);
    let mut still_bed = f64::NAN;
    if speed[densest] > moving {
        still_bed = heights[densest];
    } else {
        for k in densest + 1..c.len() {
            if speed[k] > moving {
                still_bed = crossing(heights, &speed, k, moving);
                break;
            }
            if c[k] < dense {
                still_bed = crossing(heights, c, k, dense);
                break;
            }
        }
    }
    let sheet_top = (1..c.len())
        .rev()
        .find(|&k| c[k - 1] >= SHEET_TOP_CONCENTRATION && c[k] < SHEET_TOP_CONCENTRATION)
        .map_or(f64::NAN, |k| {
            crossing(heights, c, k, SHEET_TOP_CONCENTRATION)
        });
    SheetLevels {
        still_bed,
        sheet_top,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::BoundaryKind;

    fn grid(cells: [usize; 3], size: [f64; 3]) -> Grid {
        let periodic = BoundaryKind::Periodic;
        let wall = BoundaryKind::NoSlip {
            wall_velocity: [0.0; 3],
        };
        Grid::new(
            size,
            cells,
            [periodic, periodic, periodic, periodic, wall, wall],
        )
    }

    /// A slab of grains on a simple cubic lattice of spacing s fills z in [0, 2 mm] at solid
    /// fraction (pi/6) D^3 / s^3 and moves at known speeds.
    fn slab(spacing: f64, diameter: f64, layers: usize, speed: impl Fn(f64) -> f64) -> Particles {
        let mut particles = Particles::default();
        let count = (4e-3 / spacing).round() as usize;
        let mut id = 0;
        for k in 0..layers {
            for j in 0..count {
                for i in 0..count {
                    let position = [i, j, k].map(|c| (c as f64 + 0.5) * spacing);
                    particles.push(id, position, diameter, 2650.0, false);
                    particles.velocity[id as usize] = [speed(position[2]), 0.0, 0.0];
                    id += 1;
                }
            }
        }
        particles
    }

    #[test]
    fn a_uniform_slab_gives_its_solid_fraction_and_the_exact_transport_rate() {
        // Spacing 0.25 mm, D = 0.25 mm: c = pi/6 = 0.5236; 8 layers = 2 mm; cells of 0.5 mm.
        let (spacing, diameter) = (2.5e-4, 2.5e-4);
        let particles = slab(spacing, diameter, 8, |_| 0.3);
        let grid = grid([4, 4, 12], [4e-3, 4e-3, 6e-3]);
        let profiles = grain_profiles(&grid, &particles);
        let expected = std::f64::consts::PI / 6.0;
        // Layers 1-3 lie inside the slab (layer 4 straddles its top).
        for k in 0..3 {
            let c = profiles.concentration[k];
            assert!((c - expected).abs() < 1e-12, "layer {k}: c = {c}");
            assert!((profiles.velocity[k] - 0.3).abs() < 1e-12);
            assert!(
                profiles.temperature[k] < 1e-12 * 0.09,
                "{}",
                profiles.temperature[k]
            );
        }
        assert!(profiles.concentration[5..].iter().all(|&c| c == 0.0));
        // q_s = c u H = (pi/6) 0.3 m/s 2 mm.
        let q = transport_rate(&particles, 16e-6);
        assert!((q - expected * 0.3 * 2e-3).abs() < 1e-15, "{q}");
        let total: f64 = profiles.flux.iter().sum::<f64>() * grid.h[2];
        assert!((total - q).abs() < 1e-15);
    }

    #[test]
    fn momentum_above_a_level_counts_the_part_of_each_grain_above_it() {
        // One grain of radius r moving at 0.2 m/s: below the plane nothing, centred on it half,
        // a cap of height r/2 above it 5/32 of the grain, wholly above all of it.
        let mut particles = Particles::default();
        let (diameter, speed) = (2e-4, 0.2);
        particles.push(0, [1e-3, 1e-3, 1e-3], diameter, 2650.0, false);
        particles.velocity[0] = [speed, 0.0, 0.0];
        let momentum = particles.mass[0] * speed;
        let r = 0.5 * diameter;
        for (plane, fraction) in [
            (1e-3 + 1.5 * r, 0.0),
            (1e-3 + 0.5 * r, 5.0 / 32.0),
            (1e-3, 0.5),
            (1e-3 - 1.5 * r, 1.0),
        ] {
            let above = grain_momentum_above(&particles, plane);
            assert!(
                (above - fraction * momentum).abs() < 1e-12 * momentum,
                "plane {plane}: {above} vs {}",
                fraction * momentum
            );
        }
        // The slab's momentum above its mid-height is half of it (the lattice is symmetric).
        let slab = slab(2.5e-4, 2.5e-4, 8, |_| 0.3);
        let half = grain_momentum_above(&slab, 1e-3);
        assert!((half - 0.5 * slab.momentum()[0]).abs() < 1e-12 * slab.momentum()[0]);
    }

    #[test]
    fn granular_temperature_is_a_third_of_the_velocity_variance() {
        let mut particles = slab(2.5e-4, 2.5e-4, 4, |_| 0.0);
        for (i, v) in particles.velocity.iter_mut().enumerate() {
            let sign = if i % 2 == 0 { 1.0 } else { -1.0 };
            *v = [0.2 + 0.1 * sign, 0.0, 0.0];
        }
        let grid = grid([4, 4, 12], [4e-3, 4e-3, 6e-3]);
        let profiles = grain_profiles(&grid, &particles);
        assert!((profiles.velocity[0] - 0.2).abs() < 1e-12);
        assert!((profiles.temperature[0] - 0.01 / 3.0).abs() < 1e-12);
    }

    #[test]
    fn a_prescribed_profile_gives_the_expected_levels() {
        // c = 0.6 below 2 mm, falling linearly to 0 at 4 mm; u_s = 0 below 1.5 mm, rising
        // linearly by 1 m/s per mm above. Moving threshold 0.05 * u_max; c = 8 % at
        // z = 4 - 2 * 0.08/0.6 mm.
        let heights: Vec<f64> = (0..50).map(|k| (k as f64 + 0.5) * 1e-4).collect();
        let concentration: Vec<f64> = heights
            .iter()
            .map(|&z| {
                if z < 2e-3 {
                    0.6
                } else {
                    (0.6 * (4e-3 - z) / 2e-3).max(0.0)
                }
            })
            .collect();
        let velocity: Vec<f64> = heights
            .iter()
            .map(|&z| ((z - 1.5e-3) * 1e3).max(0.0))
            .collect();
        let profiles = GrainProfiles {
            flux: concentration
                .iter()
                .zip(&velocity)
                .map(|(c, u)| c * u)
                .collect(),
            temperature: vec![0.0; 50],
            concentration,
            velocity,
        };
        let levels = sheet_levels(&heights, &profiles);
        let u_max = (4.95e-3 - 1.5e-3) * 1e3;
        let expected_bed = 1.5e-3 + MOVING_FRACTION * u_max * 1e-3;
        assert!((levels.still_bed - expected_bed).abs() < 1e-9, "{levels:?}");
        let expected_top = 4e-3 - 2e-3 * 0.08 / 0.6;
        assert!((levels.sheet_top - expected_top).abs() < 1e-9, "{levels:?}");
        assert!((levels.thickness() - (expected_top - expected_bed)).abs() < 1e-9);
        // A fixed threshold of 0.1 m/s: 0.1 mm above where the grains start to move.
        let fixed = sheet_levels_moving_above(&heights, &profiles, 0.1);
        assert!((fixed.still_bed - 1.6e-3).abs() < 1e-9, "{fixed:?}");
        assert_eq!(fixed.sheet_top, levels.sheet_top);
        // At rest the still bed is the bed surface, where c falls to c_max / 2 (3 mm).
        let resting = GrainProfiles {
            velocity: vec![0.0; 50],
            ..profiles
        };
        let levels = sheet_levels(&heights, &resting);
        assert!((levels.still_bed - 3e-3).abs() < 1e-9, "{levels:?}");
        // A bed moving all through: the still bed is the densest (first) layer.
        let sliding = GrainProfiles {
            velocity: vec![0.5; 50],
            ..resting
        };
        assert_eq!(sheet_levels(&heights, &sliding).still_bed, heights[0]);
    }
}
