//! The grains' store: structure-of-arrays state addressed by a stable id, and the spatial
//! sort (Morton order) that keeps neighbours close in memory.

use serde::{Deserialize, Serialize};

use super::contact::{add, dot, scale};

/// Structure-of-arrays particle storage.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct Particles {
    /// Stable identifier.
    pub id: Vec<u64>,
    /// Centre position (m).
    pub position: Vec<[f64; 3]>,
    /// Velocity (m/s).
    pub velocity: Vec<[f64; 3]>,
    /// Angular velocity (rad/s).
    pub angular_velocity: Vec<[f64; 3]>,
    /// Force of the last evaluation (N).
    pub force: Vec<[f64; 3]>,
    /// Torque of the last evaluation (N m).
    pub torque: Vec<[f64; 3]>,
    /// Radius (m).
    pub radius: Vec<f64>,
    /// Mass (kg).
    pub mass: Vec<f64>,
    /// Moment of inertia (2/5) m R^2 (kg m^2).
    pub inertia: Vec<f64>,
    /// Immobile grain (rough bed).
    pub fixed: Vec<bool>,
    /// Held in place for the coming steps: a fixed grain, or a grain asleep (`super::sleep`).
    /// The DEM's loops read this where a grain's being immobile matters (its integration, its
    /// body forces, its walls, the effective mass of its contacts, the list's pairs); the rest
    /// of the program reads `fixed`.
    pub held: Vec<bool>,
}

impl Particles {
    /// Number of particles.
    pub fn len(&self) -> usize {
        self.id.len()
    }

    /// True when there are none.
    pub fn is_empty(&self) -> bool {
        self.id.is_empty()
    }

    /// Add a sphere of `diameter` (m) and `density` (kg/m^3) at rest at `position`.
    pub fn push(&mut self, id: u64, position: [f64; 3], diameter: f64, density: f64, fixed: bool) {
        let radius = 0.5 * diameter;
        let mass = density * std::f64::consts::PI / 6.0 * diameter.powi(3);
        self.id.push(id);
        self.position.push(position);
        self.velocity.push([0.0; 3]);
        self.angular_velocity.push([0.0; 3]);
        self.force.push([0.0; 3]);
        self.torque.push([0.0; 3]);
        self.radius.push(radius);
        self.mass.push(mass);
        self.inertia.push(0.4 * mass * radius * radius);
        self.fixed.push(fixed);
        self.held.push(fixed);
    }

    /// Whether grain i is asleep: held, though not fixed.
    pub fn is_asleep(&self, i: usize) -> bool {
        self.held[i] && !self.fixed[i]
    }

    /// Number of grains asleep.
    pub fn asleep_count(&self) -> usize {
        (0..self.len()).filter(|&i| self.is_asleep(i)).count()
    }

    /// Number of mobile (not fixed) particles.
    pub fn mobile_count(&self) -> usize {
        self.fixed.iter().filter(|fixed| !**fixed).count()
    }

    /// Translational plus rotational kinetic energy of the mobile particles (J).
    pub fn kinetic_energy(&self) -> f64 {
        (0..self.len())
            .filter(|&i| !self.fixed[i])
            .map(|i| {
                0.5 * self.mass[i] * dot(self.velocity[i], self.velocity[i])
                    + 0.5
                        * self.inertia[i]
                        * dot(self.angular_velocity[i], self.angular_velocity[i])
            })
            .sum()
    }

    /// Mean velocity of the mobile particles (m/s); zero without any.
    pub fn mean_mobile_velocity(&self) -> [f64; 3] {
        let mobile = self.mobile_count().max(1) as f64;
        (0..self.len())
            .filter(|&i| !self.fixed[i])
            .fold([0.0; 3], |sum, i| {
                add(sum, scale(self.velocity[i], 1.0 / mobile))
            })
    }

    /// Total linear momentum of the mobile particles (kg m/s).
    pub fn momentum(&self) -> [f64; 3] {
        (0..self.len())
            .filter(|&i| !self.fixed[i])
            .fold([0.0; 3], |sum, i| {
                add(sum, scale(self.velocity[i], self.mass[i]))
            })
    }

    /// Reorder the arrays so that grains close in space are close in memory: by cells of size
    /// `cell` (m) in Morton (Z-) order, which makes any run of consecutive grains — a chunk of
    /// the force loop — a compact block, so that few of its pairs reach into other chunks (a
    /// quarter in a dense bed, against a half for columns sorted row by row). Call before a
    /// model is built (contact histories refer to array positions); a model sorts itself with
    /// [`DemModel::sort_spatially`](super::DemModel::sort_spatially).
    pub fn sort_spatially(&mut self, cell: f64) {
        let order = self.spatial_order(cell);
        self.permute(&order);
    }

    /// The order of [`Particles::sort_spatially`]: `order[new] = old`, ties broken by id.
    pub fn spatial_order(&self, cell: f64) -> Vec<usize> {
        let mut order: Vec<usize> = (0..self.len()).collect();
        order.sort_by_key(|&i| (morton_key(self.position[i], cell), self.id[i]));
        order
    }

    /// Put grain `order[new]` at position `new` of every array.
    pub fn permute(&mut self, order: &[usize]) {
        permute(&mut self.id, order);
        permute(&mut self.position, order);
        permute(&mut self.velocity, order);
        permute(&mut self.angular_velocity, order);
        permute(&mut self.force, order);
        permute(&mut self.torque, order);
        permute(&mut self.radius, order);
        permute(&mut self.mass, order);
        permute(&mut self.inertia, order);
        permute(&mut self.fixed, order);
        permute(&mut self.held, order);
    }

    /// Bytes held per particle by this storage.
    pub fn bytes_per_particle() -> usize {
        8 + 5 * 24 + 3 * 8 + 2
    }
}

/// The Morton (Z-order) key of the cell of size `cell` (m) that holds `position`.
pub fn morton_key(position: [f64; 3], cell: f64) -> u64 {
    let [x, y, z] = position.map(|x| spread_bits((x / cell).floor().max(0.0) as u64));
    x | (y << 1) | (z << 2)
}

/// The 21 low bits of `x` moved to every third bit (bit k to bit 3k): interleaving three such
/// values gives the Morton key of a cell.
fn spread_bits(x: u64) -> u64 {
    let mut x = x & 0x1f_ffff;
    x = (x | x << 32) & 0x001f_0000_0000_ffff;
    x = (x | x << 16) & 0x001f_0000_ff00_00ff;
    x = (x | x << 8) & 0x100f_00f0_0f00_f00f;
    x = (x | x << 4) & 0x10c3_0c30_c30c_30c3;
    x = (x | x << 2) & 0x1249_2492_4924_9249;
    x
}

/// Put `values[order[new]]` at `new`.
pub(super) fn permute<T: Copy>(values: &mut Vec<T>, order: &[usize]) {
    *values = order.iter().map(|&i| values[i]).collect();
}

#[cfg(test)]
mod tests {
    use super::spread_bits;

    #[test]
    fn spread_bits_moves_bit_k_to_bit_3k() {
        for x in [0_u64, 1, 0b101, 0x1f_ffff, 0x12_3456, 0xff_ffff] {
            let expected = (0..21).fold(0, |spread, k| spread | ((x >> k) & 1) << (3 * k));
            assert_eq!(spread_bits(x), expected, "x = {x:#x}");
        }
    }
}
