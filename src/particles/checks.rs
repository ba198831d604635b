//! Checks of a set of grains: how far two grains may overlap before a run stops, and whether
//! grains read from a file fit their box (inside it, above its floor, smaller than it, and
//! not overlapping each other deeper than that limit).

use super::{ParticleBox, Particles};

/// Largest overlap of two grains, as a fraction of the diameter, before a run is stopped,
/// for contacts whose stiffness is not set by a target overlap (or set by one of at most
/// 2 %).
pub const MAX_OVERLAP: f64 = 0.05;

/// The overlap guard of contacts whose stiffness comes from `contact.target_overlap`, in
/// target overlaps: the target holds at the impact speed, and the strongest impacts of a sheet
/// reach about twice it (the recipe's 2 % target saw up to 5-6 % at 5 u* alone), so 2.5
/// targets catch a real breach and keep [`MAX_OVERLAP`] for the 2 % target.
pub const OVERLAP_LIMIT_IN_TARGETS: f64 = 2.5;

/// The overlap guard (fraction of D) of a case whose contacts overlap by `target_overlap` at
/// their impact speed (`None`: stiffness given directly): [`MAX_OVERLAP`], or
/// [`OVERLAP_LIMIT_IN_TARGETS`] targets where that is larger.
pub fn overlap_limit(target_overlap: Option<f64>) -> f64 {
    target_overlap.map_or(MAX_OVERLAP, |target| {
        MAX_OVERLAP.max(OVERLAP_LIMIT_IN_TARGETS * target)
    })
}

/// The first grain of `particles` (read from a file, grain i on line `lines[i]`) that does not
/// fit `domain`, in words with its line: a grain larger than the box, outside it (x and y in
/// [0, L], z below the top), below the floor by more than `overlap_limit` of its diameter, or
/// overlapping another grain by more than that.
pub fn first_misfit(
    particles: &Particles,
    lines: &[usize],
    domain: &ParticleBox,
    overlap_limit: f64,
) -> Option<String> {
    let floor = domain.bottom.map_or(0.0, |wall| wall.height);
    let top = domain.top.map_or(domain.size[2], |wall| wall.height);
    let smallest_side = domain.size.iter().copied().fold(f64::INFINITY, f64::min);
    for i in 0..particles.len() {
        let [x, y, z] = particles.position[i];
        let radius = particles.radius[i];
        let diameter = 2.0 * radius;
        let what = if diameter > smallest_side {
            Some(format!(
                "its diameter {diameter:.4e} m is larger than the box's smallest side \
                 {smallest_side:.4e} m"
            ))
        } else if !(0.0..=domain.size[0]).contains(&x) || !(0.0..=domain.size[1]).contains(&y) {
            Some(format!(
                "it lies outside the box's plan [0, {}] x [0, {}] m",
                domain.size[0], domain.size[1]
            ))
        } else if z - radius < floor - overlap_limit * diameter {
            Some(format!(
                "its bottom z - D/2 = {:.4e} m lies below the floor at {floor} m",
                z - radius
            ))
        } else if z > top {
            Some(format!("its centre lies above the box's top at {top} m"))
        } else {
            None
        };
        if let Some(what) = what {
            return Some(describe(particles, lines, i, &what));
        }
    }
    deepest_file_overlap(particles, domain, overlap_limit).map(|(a, b, overlap)| {
        describe(
            particles,
            lines,
            a.max(b),
            &format!(
                "it overlaps grain {} (line {}) by {:.1} % of their mean diameter, more than the \
                 {:.1} % a run allows",
                particles.id[a.min(b)],
                lines[a.min(b)],
                100.0 * overlap,
                100.0 * overlap_limit
            ),
        )
    })
}

fn describe(particles: &Particles, lines: &[usize], i: usize, what: &str) -> String {
    let [x, y, z] = particles.position[i];
    format!(
        "line {}: grain {} at ({x:.4e}, {y:.4e}, {z:.4e}) m, diameter {:.4e} m: {what}",
        lines[i],
        particles.id[i],
        2.0 * particles.radius[i]
    )
}

/// The first pair (in file order of the later grain) whose overlap exceeds `overlap_limit` of
/// their mean diameter, found on a grid of cells of the largest diameter (periodic in x and
/// y where the box is): the pair and the overlap.
fn deepest_file_overlap(
    particles: &Particles,
    domain: &ParticleBox,
    overlap_limit: f64,
) -> Option<(usize, usize, f64)> {
    let largest = particles.radius.iter().copied().fold(0.0, f64::max) * 2.0;
    if particles.len() < 2 || largest <= 0.0 {
        return None;
    }
    let cells: [i64; 3] =
        std::array::from_fn(|d| ((domain.size[d] / largest).floor() as i64).clamp(1, 1 << 20));
    let cell_of = |p: [f64; 3]| -> [i64; 3] {
        std::array::from_fn(|d| ((p[d] / largest).floor() as i64).clamp(0, cells[d] - 1))
    };
    let mut grid: std::collections::HashMap<[i64; 3], Vec<usize>> = Default::default();
    for i in 0..particles.len() {
        grid.entry(cell_of(particles.position[i]))
            .or_default()
            .push(i);
    }
    for b in 0..particles.len() {
        let centre = cell_of(particles.position[b]);
        for offset in neighbour_offsets() {
            let mut cell: [i64; 3] = std::array::from_fn(|d| centre[d] + offset[d]);
            for d in 0..2 {
                if domain.periodic[d] {
                    cell[d] = cell[d].rem_euclid(cells[d]);
                }
            }
            let Some(members) = grid.get(&cell) else {
                continue;
            };
            for &a in members.iter().filter(|&&a| a < b) {
                let mut separation: [f64; 3] =
                    std::array::from_fn(|d| particles.position[b][d] - particles.position[a][d]);
                for ((component, periodic), length) in
                    separation.iter_mut().zip(domain.periodic).zip(domain.size)
                {
                    if periodic {
                        *component -= length * (*component / length).round();
                    }
                }
                let distance = separation.iter().map(|s| s * s).sum::<f64>().sqrt();
                let contact = particles.radius[a] + particles.radius[b];
                let overlap = (contact - distance) / contact;
                if overlap > overlap_limit {
                    return Some((a, b, overlap));
                }
            }
        }
    }
    None
}

/// The 27 cell offsets of a cell and its neighbours.
fn neighbour_offsets() -> impl Iterator<Item = [i64; 3]> {
    (0..27).map(|n| [n % 3 - 1, (n / 3) % 3 - 1, n / 9 - 1])
}

#[cfg(test)]
mod tests {
    use super::*;

    fn column() -> ParticleBox {
        ParticleBox::periodic_over_floor([0.004, 0.004, 0.012])
    }

    fn grains(positions: &[[f64; 3]], diameter: f64) -> Particles {
        let mut particles = Particles::default();
        for (i, position) in positions.iter().enumerate() {
            particles.push(i as u64, *position, diameter, 2650.0, false);
        }
        particles
    }

    #[test]
    fn the_overlap_limit_follows_the_target_and_keeps_five_percent_at_least() {
        assert_eq!(overlap_limit(None), 0.05);
        assert_eq!(overlap_limit(Some(0.02)), 0.05);
        assert!((overlap_limit(Some(0.04)) - 0.10).abs() < 1e-15);
    }

    #[test]
    fn grains_that_do_not_fit_are_named_by_line() {
        let d = 0.001;
        let lines = [2, 3, 5];
        let good = grains(&[[0.001, 0.001, 0.0005], [0.002, 0.001, 0.0005]], d);
        assert_eq!(first_misfit(&good, &lines, &column(), 0.05), None);
        let far = grains(&[[0.001, 0.001, 0.0005], [0.002, 0.001, 0.5]], d);
        let message = first_misfit(&far, &lines, &column(), 0.05).unwrap();
        assert!(message.starts_with("line 3: grain 1") && message.contains("above"));
        let below = grains(&[[0.001, 0.001, 0.0002]], d);
        let message = first_misfit(&below, &lines, &column(), 0.05).unwrap();
        assert!(message.contains("below the floor"), "{message}");
        let outside = grains(&[[0.005, 0.001, 0.0005]], d);
        assert!(
            first_misfit(&outside, &lines, &column(), 0.05)
                .unwrap()
                .contains("outside the box's plan")
        );
        let huge = grains(&[[0.002, 0.002, 0.003]], 0.005);
        assert!(
            first_misfit(&huge, &lines, &column(), 0.05)
                .unwrap()
                .contains("larger than the box")
        );
    }

    #[test]
    fn overlapping_grains_are_found_across_the_periodic_side() {
        let d = 0.001;
        let lines = [2, 3, 4];
        // 10 % overlap across x = 0 / x = L.
        let pair = grains(
            &[
                [0.00005, 0.001, 0.0005],
                [0.002, 0.003, 0.0005],
                [0.00315, 0.001, 0.0005],
            ],
            d,
        );
        let message = first_misfit(&pair, &lines, &column(), 0.05).unwrap();
        assert!(
            message.starts_with("line 4: grain 2") && message.contains("overlaps grain 0"),
            "{message}"
        );
        assert!(message.contains("10.0 %"), "{message}");
        assert_eq!(first_misfit(&pair, &lines, &column(), 0.2), None);
    }
}
