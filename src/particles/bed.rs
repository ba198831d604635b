//! Bed generation: grain sizes, random non-overlapping insertion, a lattice start, a rough layer
//! of fixed grains and settling; the particle file a later case can start from is
//! `particle_file`'s, used from here.

use super::contact::{dot, sub};
use super::{ParticleBox, Particles};

pub use super::particle_file::{
    PARTICLE_FILE_HEADER, PARTICLE_FILE_TRAILER, read_particle_file, read_particle_file_with_lines,
    write_particle_file,
};

/// A small deterministic random generator (SplitMix64, Steele et al. 2014): the same seed gives
/// the same bed on every machine and thread count.
#[derive(Clone, Debug)]
pub struct Random {
    state: u64,
}

impl Random {
    pub fn new(seed: u64) -> Random {
        Random { state: seed }
    }

    /// Next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1).
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Standard normal (Box–Muller).
    pub fn normal(&mut self) -> f64 {
        let u = 1.0 - self.uniform();
        let v = self.uniform();
        (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
    }
}

/// Grain-size distribution (diameters in m).
#[derive(Clone, Debug, PartialEq)]
pub enum SizeDistribution {
    /// All grains of one diameter.
    Uniform(f64),
    /// Log-normal with median `d50` and geometric standard deviation `sigma_g` (>= 1), clipped to
    /// [d50 / sigma_g^2, d50 sigma_g^2].
    LogNormal { d50: f64, sigma_g: f64 },
    /// Rosin–Rammler: passing fraction 1 - exp(-(D/D63)^n) with D63 = d50 / ln(2)^(1/n), clipped
    /// to [d50/3, 3 d50].
    RosinRammler { d50: f64, spread: f64 },
    /// Listed diameters with the cumulative number fraction up to each (ending at 1).
    Discrete {
        diameters: Vec<f64>,
        cumulative: Vec<f64>,
    },
}

impl SizeDistribution {
    /// A discrete distribution from [diameter, number fraction] pairs (fractions normalised).
    pub fn list(pairs: &[[f64; 2]]) -> SizeDistribution {
        let total: f64 = pairs.iter().map(|pair| pair[1]).sum();
        let mut running = 0.0;
        let cumulative = pairs
            .iter()
            .map(|pair| {
                running += pair[1] / total;
                running
            })
            .collect();
        SizeDistribution::Discrete {
            diameters: pairs.iter().map(|pair| pair[0]).collect(),
            cumulative,
        }
    }

    /// Median diameter by number (m).
    pub fn median(&self) -> f64 {
        match self {
            SizeDistribution::Uniform(d) => *d,
            SizeDistribution::LogNormal { d50, .. }
            | SizeDistribution::RosinRammler { d50, .. } => *d50,
            SizeDistribution::Discrete {
                diameters,
                cumulative,
            } => {
                let mut order: Vec<usize> = (0..diameters.len()).collect();
                order.sort_by(|&a, &b| diameters[a].total_cmp(&diameters[b]));
                let mut running = 0.0;
                for &i in &order {
                    let fraction = cumulative[i] - if i > 0 { cumulative[i - 1] } else { 0.0 };
                    running += fraction;
                    if running >= 0.5 {
                        return diameters[i];
                    }
                }
                diameters[order[order.len() - 1]]
            }
        }
    }

    /// Draw one diameter.
    pub fn sample(&self, random: &mut Random) -> f64 {
        match *self {
            SizeDistribution::Discrete {
                ref diameters,
                ref cumulative,
            } => {
                let u = random.uniform();
                let index = cumulative
                    .partition_point(|&c| c <= u)
                    .min(diameters.len() - 1);
                diameters[index]
            }
            SizeDistribution::Uniform(d) => d,
            SizeDistribution::LogNormal { d50, sigma_g } => {
                let d = d50 * (sigma_g.ln() * random.normal()).exp();
                d.clamp(d50 / sigma_g.powi(2), d50 * sigma_g.powi(2))
            }
            SizeDistribution::RosinRammler { d50, spread } => {
                let d63 = d50 / std::f64::consts::LN_2.powf(1.0 / spread);
                let u = random.uniform();
                let d = d63 * (-(1.0 - u).ln()).powf(1.0 / spread);
                d.clamp(d50 / 3.0, 3.0 * d50)
            }
        }
    }

    /// Largest diameter the distribution can give.
    pub fn max_diameter(&self) -> f64 {
        match *self {
            SizeDistribution::Discrete { ref diameters, .. } => {
                diameters.iter().copied().fold(0.0, f64::max)
            }
            SizeDistribution::Uniform(d) => d,
            SizeDistribution::LogNormal { d50, sigma_g } => d50 * sigma_g.powi(2),
            SizeDistribution::RosinRammler { d50, .. } => 3.0 * d50,
        }
    }
}

/// Random sequential addition of `count` grains with centres in z in [z_low, z_high], without
/// overlaps (minimum image in periodic x, y). Fails when the region is too full.
pub fn random_insertion(
    particles: &mut Particles,
    domain: &ParticleBox,
    sizes: &SizeDistribution,
    density: f64,
    count: usize,
    z_range: [f64; 2],
    random: &mut Random,
) -> Result<(), String> {
    let mut grid = InsertionGrid::new(domain, sizes.max_diameter(), z_range);
    // Existing grains (e.g. a fixed layer) take part in the overlap check.
    for i in 0..particles.len() {
        grid.add(particles.position[i], i);
    }
    let mut next_id = particles.id.iter().copied().max().map_or(0, |id| id + 1);
    let mut attempts = 0usize;
    let mut inserted = 0usize;
    while inserted < count {
        attempts += 1;
        if attempts > 1000 * count + 10_000 {
            return Err(format!(
                "random insertion placed {inserted} of {count} grains: the insertion region is too full; \
                 make it taller or use fewer grains"
            ));
        }
        let diameter = sizes.sample(random);
        let p = [
            random.uniform() * domain.size[0],
            random.uniform() * domain.size[1],
            z_range[0] + random.uniform() * (z_range[1] - z_range[0]),
        ];
        if grid.is_free(p, diameter, particles, domain) {
            grid.add(p, particles.len());
            particles.push(next_id, p, diameter, density, false);
            next_id += 1;
            inserted += 1;
        }
    }
    Ok(())
}

/// The cells of the random insertion: cubes at least a largest grain wide over the insertion
/// region, each listing the grains whose centres lie in it, so that a new grain is checked
/// against the grains of its own and the 26 neighbouring cells only.
struct InsertionGrid {
    cells: Vec<Vec<usize>>,
    counts: [usize; 3],
    cell_size: [f64; 3],
    z_low: f64,
    periodic: [bool; 2],
}

impl InsertionGrid {
    fn new(domain: &ParticleBox, max_diameter: f64, z_range: [f64; 2]) -> InsertionGrid {
        let cell = max_diameter * 1.0001;
        let counts = [
            ((domain.size[0] / cell).floor() as usize).max(1),
            ((domain.size[1] / cell).floor() as usize).max(1),
            (((z_range[1] - z_range[0]) / cell).floor() as usize + 1).max(1),
        ];
        InsertionGrid {
            cells: vec![Vec::new(); counts[0] * counts[1] * counts[2]],
            counts,
            cell_size: [
                domain.size[0] / counts[0] as f64,
                domain.size[1] / counts[1] as f64,
                cell,
            ],
            z_low: z_range[0],
            periodic: [domain.periodic[0], domain.periodic[1]],
        }
    }

    /// The cell of a position (clamped into the grid).
    fn locate(&self, p: [f64; 3]) -> [usize; 3] {
        [
            ((p[0] / self.cell_size[0]) as usize).min(self.counts[0] - 1),
            ((p[1] / self.cell_size[1]) as usize).min(self.counts[1] - 1),
            (((p[2] - self.z_low).max(0.0) / self.cell_size[2]) as usize).min(self.counts[2] - 1),
        ]
    }

    fn flat(&self, cell: [usize; 3]) -> usize {
        cell[0] + self.counts[0] * (cell[1] + self.counts[1] * cell[2])
    }

    /// List grain `index` at `p` in its cell.
    fn add(&mut self, p: [f64; 3], index: usize) {
        let cell = self.flat(self.locate(p));
        self.cells[cell].push(index);
    }

    /// The cell `offset` away from `cell`, wrapped where the box is periodic; None beyond a
    /// side that is not.
    fn neighbour(&self, cell: [usize; 3], offset: [isize; 3]) -> Option<[usize; 3]> {
        let mut index = [0usize; 3];
        for d in 0..3 {
            let n = self.counts[d] as isize;
            let value = cell[d] as isize + offset[d];
            index[d] = if d < 2 && self.periodic[d] {
                value.rem_euclid(n) as usize
            } else if (0..n).contains(&value) {
                value as usize
            } else {
                return None;
            };
        }
        Some(index)
    }

    /// Whether a grain of `diameter` at `p` overlaps none of the listed grains.
    fn is_free(
        &self,
        p: [f64; 3],
        diameter: f64,
        particles: &Particles,
        domain: &ParticleBox,
    ) -> bool {
        let cell = self.locate(p);
        let offsets = (-1..=1isize).flat_map(|dz| {
            (-1..=1isize).flat_map(move |dy| (-1..=1isize).map(move |dx| [dx, dy, dz]))
        });
        offsets
            .filter_map(|offset| self.neighbour(cell, offset))
            .flat_map(|neighbour| &self.cells[self.flat(neighbour)])
            .all(|&j| {
                let r = domain.minimum_image(sub(particles.position[j], p));
                let reach = 0.5 * diameter + particles.radius[j];
                dot(r, r) >= reach * reach
            })
    }
}

/// The thesis's "neatly ordered" start (fig. 5.6a): grains of one size on a simple cubic
/// lattice, filling x and y layer by layer from `z_low` up.
#[derive(Clone, Debug)]
pub struct LatticeStart {
    /// Grain diameter (m).
    pub diameter: f64,
    /// Grain density (kg/m^3).
    pub density: f64,
    /// Number of grains.
    pub count: usize,
    /// Lattice spacing (m), at least the diameter.
    pub spacing: f64,
    /// Bottom of the lowest layer (m).
    pub z_low: f64,
}

/// Places a [`LatticeStart`], perturbed so that the grains do not fall into columns.
///
/// A perfect lattice falls straight down into columns of grains standing exactly on top of one
/// another: an unstable equilibrium at a solid fraction near 0.45 that a kinetic-energy settling
/// criterion accepts, and that collapses once the bed is driven. So the layers are two spacings
/// apart and each grain is raised by a random fraction of a spacing (grains of adjacent layers
/// stay at least one spacing apart in z); each layer is shifted as a whole by a random offset
/// along every periodic axis; and each grain by a random horizontal offset of at most
/// `(spacing - diameter) / 2` (two sites of a layer are at least `spacing` apart, so no two
/// grains overlap). The draws come from `random`, so the same seed gives the same start.
pub fn lattice(
    particles: &mut Particles,
    domain: &ParticleBox,
    start: &LatticeStart,
    random: &mut Random,
) -> Result<(), String> {
    let LatticeStart {
        diameter,
        density,
        count,
        spacing,
        z_low,
    } = *start;
    let nx = (domain.size[0] / spacing).floor() as usize;
    let ny = (domain.size[1] / spacing).floor() as usize;
    if nx == 0 || ny == 0 || spacing < diameter {
        return Err(format!(
            "a lattice of spacing {spacing} m does not fit the box or is tighter than the diameter {diameter} m"
        ));
    }
    let site_spacing = [domain.size[0] / nx as f64, domain.size[1] / ny as f64];
    let jitter = 0.5 * (spacing - diameter);
    let first_id = particles.id.iter().copied().max().map_or(0, |id| id + 1);
    let mut layer_shift = [0.0; 2];
    for n in 0..count {
        let (i, j, k) = (n % nx, (n / nx) % ny, n / (nx * ny));
        if n % (nx * ny) == 0 {
            for axis in 0..2 {
                layer_shift[axis] = if domain.periodic[axis] {
                    random.uniform() * site_spacing[axis]
                } else {
                    0.0
                };
            }
        }
        let offset = random_in_disk(random, jitter);
        let site = [
            (i as f64 + 0.5) * site_spacing[0] + layer_shift[0] + offset[0],
            (j as f64 + 0.5) * site_spacing[1] + layer_shift[1] + offset[1],
            z_low + 0.5 * diameter + (2 * k) as f64 * spacing + random.uniform() * spacing,
        ];
        particles.push(
            first_id + n as u64,
            domain.wrap(site),
            diameter,
            density,
            false,
        );
    }
    Ok(())
}

/// A point drawn uniformly inside a horizontal disk of `radius` about the origin (rejection
/// sampling).
fn random_in_disk(random: &mut Random, radius: f64) -> [f64; 2] {
    loop {
        let point = [(); 2].map(|_| 2.0 * random.uniform() - 1.0);
        if point[0] * point[0] + point[1] * point[1] <= 1.0 {
            return point.map(|c| c * radius);
        }
    }
}

/// One layer of fixed grains of `diameter` on the bottom (z = radius): a hexagonal (triangular)
/// lattice stretched slightly to fit the periodic box, or a random layer.
pub fn rough_layer(
    particles: &mut Particles,
    domain: &ParticleBox,
    diameter: f64,
    density: f64,
    hexagonal: bool,
    random: &mut Random,
) {
    let z = domain.bottom.map_or(0.0, |wall| wall.height) + 0.5 * diameter;
    let mut next_id = particles.id.iter().copied().max().map_or(0, |id| id + 1);
    if hexagonal {
        let nx = ((domain.size[0] / diameter).floor() as usize).max(1);
        let row = diameter * 3.0_f64.sqrt() / 2.0;
        // An even number of rows keeps the stagger periodic in y.
        let ny = (((domain.size[1] / row).floor() as usize) / 2 * 2).max(2);
        let dx = domain.size[0] / nx as f64;
        let dy = domain.size[1] / ny as f64;
        for j in 0..ny {
            for i in 0..nx {
                let shift = if j % 2 == 1 { 0.5 * dx } else { 0.0 };
                let p = [(i as f64 + 0.5) * dx + shift, (j as f64 + 0.5) * dy, z];
                particles.push(next_id, domain.wrap(p), diameter, density, true);
                next_id += 1;
            }
        }
    } else {
        // Random sequential addition in the plane up to a planar coverage near 0.5.
        let target = (0.5 * domain.size[0] * domain.size[1]
            / (std::f64::consts::PI * diameter * diameter / 4.0)) as usize;
        let first = particles.len();
        let mut attempts = 0;
        while particles.len() - first < target && attempts < 200 * target {
            attempts += 1;
            let p = [
                random.uniform() * domain.size[0],
                random.uniform() * domain.size[1],
                z,
            ];
            let free = (first..particles.len()).all(|j| {
                let r = domain.minimum_image(sub(particles.position[j], p));
                dot(r, r) >= diameter * diameter
            });
            if free {
                particles.push(next_id, p, diameter, density, true);
                next_id += 1;
            }
        }
    }
}

/// How a settling stage ended.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SettleReport {
    /// Simulated settling time (s) and DEM steps.
    pub time: f64,
    pub steps: u64,
    /// Kinetic energy per mobile grain over m g D at the end (the stop criterion).
    pub relative_kinetic_energy: f64,
    /// True when the criterion was met before `max_time`.
    pub converged: bool,
}

/// Let the bed settle under gravity until the kinetic energy per mobile grain falls below
/// `tolerance` times m g D (mean mass and diameter) — checked every 100 steps after at least
/// `min_time` — or until `max_time`. The model's `settling_damping` (a linear drag standing in
/// for the water) is applied meanwhile and switched off at the end.
pub fn settle(
    model: &mut super::DemModel,
    dt: f64,
    damping: f64,
    tolerance: f64,
    min_time: f64,
    max_time: f64,
) -> SettleReport {
    let particles = &model.particles;
    let mobile = particles.mobile_count().max(1) as f64;
    let mean_mass: f64 = (0..particles.len())
        .filter(|&i| !particles.fixed[i])
        .map(|i| particles.mass[i])
        .sum::<f64>()
        / mobile;
    let mean_diameter: f64 = (0..particles.len())
        .filter(|&i| !particles.fixed[i])
        .map(|i| 2.0 * particles.radius[i])
        .sum::<f64>()
        / mobile;
    let g = dot(model.gravity, model.gravity).sqrt();
    let scale = mean_mass * g * mean_diameter;
    let start_time = model.time;
    let start_steps = model.steps;
    model.settling_damping = damping;
    let mut relative = f64::INFINITY;
    let mut converged = false;
    while model.time - start_time < max_time {
        model.advance(dt, 100);
        relative = model.particles.kinetic_energy() / mobile / scale;
        if model.time - start_time >= min_time && relative < tolerance {
            converged = true;
            break;
        }
    }
    model.settling_damping = 0.0;
    SettleReport {
        time: model.time - start_time,
        steps: model.steps - start_steps,
        relative_kinetic_energy: relative,
        converged,
    }
}

/// Volume fraction of grains between heights z_low and z_high over the whole box cross-section
/// (exact sphere-slab intersections).
pub fn solid_fraction(particles: &Particles, domain: &ParticleBox, z_low: f64, z_high: f64) -> f64 {
    let mut volume = 0.0;
    for i in 0..particles.len() {
        let (zc, r) = (particles.position[i][2], particles.radius[i]);
        let a = (z_low - zc).max(-r);
        let b = (z_high - zc).min(r);
        if b > a {
            // int_a^b pi (r^2 - s^2) ds
            volume += std::f64::consts::PI * (r * r * (b - a) - (b.powi(3) - a.powi(3)) / 3.0);
        }
    }
    volume / (domain.size[0] * domain.size[1] * (z_high - z_low))
}

/// The packing of a settled bed, from its mobile grains.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BedPacking {
    /// Height below which 95 % of the mobile grain centres lie (m): the bed top, robust to a
    /// few loose grains above it.
    pub top: f64,
    /// Lowest point of any mobile grain (m): the floor, or the top of a rough layer.
    pub bottom: f64,
    /// Solid fraction of the bulk, from 2 median diameters above `bottom` to 2 below `top`;
    /// NaN when the bed is too thin to have a bulk.
    pub bulk_solid_fraction: f64,
}

/// Measures the packing of the bed of mobile grains in `particles` (see [`BedPacking`]).
pub fn packing(particles: &Particles, domain: &ParticleBox) -> BedPacking {
    let mobile: Vec<usize> = (0..particles.len())
        .filter(|&i| !particles.fixed[i])
        .collect();
    if mobile.is_empty() {
        return BedPacking {
            top: f64::NAN,
            bottom: f64::NAN,
            bulk_solid_fraction: f64::NAN,
        };
    }
    let mut heights: Vec<f64> = mobile.iter().map(|&i| particles.position[i][2]).collect();
    heights.sort_by(f64::total_cmp);
    let top = heights[(0.95 * heights.len() as f64) as usize];
    let bottom = mobile
        .iter()
        .map(|&i| particles.position[i][2] - particles.radius[i])
        .fold(f64::INFINITY, f64::min);
    let mut diameters: Vec<f64> = mobile.iter().map(|&i| 2.0 * particles.radius[i]).collect();
    diameters.sort_by(f64::total_cmp);
    let median = diameters[diameters.len() / 2];
    let (low, high) = (bottom + 2.0 * median, top - 2.0 * median);
    let bulk_solid_fraction = if high > low {
        solid_fraction(particles, domain, low, high)
    } else {
        f64::NAN
    };
    BedPacking {
        top,
        bottom,
        bulk_solid_fraction,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_follow_their_distribution() {
        let mut random = Random::new(3);
        let list = SizeDistribution::list(&[[1e-4, 1.0], [3e-4, 3.0]]);
        let draws: Vec<f64> = (0..20000).map(|_| list.sample(&mut random)).collect();
        let fine = draws.iter().filter(|&&d| d == 1e-4).count() as f64 / draws.len() as f64;
        assert!((fine - 0.25).abs() < 0.01, "fraction of fine grains {fine}");
        assert_eq!(list.median(), 3e-4);
        assert_eq!(list.max_diameter(), 3e-4);
        let lognormal = SizeDistribution::LogNormal {
            d50: 2e-4,
            sigma_g: 1.3,
        };
        let mut draws: Vec<f64> = (0..20001).map(|_| lognormal.sample(&mut random)).collect();
        draws.sort_by(f64::total_cmp);
        assert!(
            (draws[10000] / 2e-4 - 1.0).abs() < 0.02,
            "median {}",
            draws[10000]
        );
        let rosin = SizeDistribution::RosinRammler {
            d50: 2e-4,
            spread: 3.0,
        };
        let mut draws: Vec<f64> = (0..20001).map(|_| rosin.sample(&mut random)).collect();
        draws.sort_by(f64::total_cmp);
        assert!(
            (draws[10000] / 2e-4 - 1.0).abs() < 0.02,
            "median {}",
            draws[10000]
        );
    }

    #[test]
    fn particle_files_round_trip() {
        let mut particles = Particles::default();
        particles.push(7, [1e-3, 2e-3, 3e-3], 2e-4, 2650.0, false);
        particles.push(9, [4e-3, 5e-3, 1e-4], 3e-4, 2500.0, true);
        particles.velocity[0] = [0.1, -0.2, 0.3];
        particles.angular_velocity[1] = [1.0, 2.0, -3.0];
        let again = read_particle_file(&write_particle_file(&particles)).unwrap();
        assert_eq!(again.id, particles.id);
        assert_eq!(again.position, particles.position);
        assert_eq!(again.velocity, particles.velocity);
        assert_eq!(again.angular_velocity, particles.angular_velocity);
        assert_eq!(again.fixed, particles.fixed);
        for i in 0..2 {
            assert!((again.mass[i] / particles.mass[i] - 1.0).abs() < 1e-14);
        }
    }

    #[test]
    fn the_lattice_start_has_no_overlaps_and_no_columns() {
        let domain = ParticleBox {
            size: [0.01, 0.004, 0.05],
            periodic: [true, true],
            bottom: None,
            top: None,
        };
        let diameter = 5e-4;
        let start = LatticeStart {
            diameter,
            density: 2650.0,
            count: 1000,
            spacing: 1.05 * diameter,
            z_low: 0.0,
        };
        let mut particles = Particles::default();
        lattice(&mut particles, &domain, &start, &mut Random::new(7)).unwrap();
        assert_eq!(particles.len(), 1000);
        let mut closest_overlap = f64::INFINITY;
        let mut stacked = 0;
        for a in 0..particles.len() {
            let mut below_closest = f64::INFINITY;
            for b in 0..particles.len() {
                if a == b {
                    continue;
                }
                let d = domain.minimum_image(sub(particles.position[a], particles.position[b]));
                closest_overlap = closest_overlap.min(dot(d, d).sqrt() - diameter);
                if d[2] > 0.5 * diameter && d[2] < 3.0 * diameter {
                    below_closest = below_closest.min((d[0] * d[0] + d[1] * d[1]).sqrt());
                }
            }
            // A grain directly above another (within 0.05 D) would stand on it as a column.
            if below_closest < 0.05 * diameter {
                stacked += 1;
            }
        }
        assert!(
            closest_overlap >= 0.0,
            "grains overlap by {}",
            -closest_overlap
        );
        // Layer shifts uniform over a site: about pi (0.05 D)^2 / (1.05 D)^2 = 0.7 % land on a
        // grain below by chance; an unshifted lattice stacks every grain above the first layer.
        assert!(
            stacked < 30,
            "{stacked} of 1000 grains stand on the grain below"
        );
    }
}
