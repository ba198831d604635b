//! Slabs of equal width along one horizontal axis of the box, one per rank.

use std::fmt;

use crate::particles::ParticleBox;

/// The box cut into `ranks` slabs along `axis` (0 = x, 1 = y): rank r owns
/// `r L / ranks <= x_axis < (r + 1) L / ranks`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Decomposition {
    /// The axis cut, 0 (x) or 1 (y).
    pub axis: usize,
    /// Number of ranks (slabs).
    pub ranks: usize,
    /// Length of the box along the axis (m).
    pub length: f64,
    /// Whether the box is periodic along the axis (the last slab then borders the first).
    pub periodic: bool,
}

impl Decomposition {
    /// Slabs of `domain` along `axis`, for `ranks` ranks.
    pub fn new(domain: &ParticleBox, axis: usize, ranks: usize) -> Decomposition {
        assert!(axis < 2, "slabs are cut along x or y");
        assert!(ranks >= 1, "at least one rank");
        Decomposition {
            axis,
            ranks,
            length: domain.size[axis],
            periodic: domain.periodic[axis],
        }
    }

    /// The name of the axis, "x" or "y".
    pub fn axis_name(&self) -> &'static str {
        ["x", "y"][self.axis]
    }

    /// Slab width (m).
    pub fn width(&self) -> f64 {
        self.length / self.ranks as f64
    }

    /// The rank whose slab holds `position` (positions outside the box go to the end slabs).
    pub fn owner(&self, position: [f64; 3]) -> usize {
        let slab = (position[self.axis] / self.width()).floor();
        (slab.max(0.0) as usize).min(self.ranks - 1)
    }

    /// Distance along the axis from `position` to the slab of `rank` (m), zero inside it; across
    /// the periodic wrap where that is shorter.
    pub fn distance_to_slab(&self, position: [f64; 3], rank: usize) -> f64 {
        let (low, high) = (rank as f64 * self.width(), (rank + 1) as f64 * self.width());
        let x = position[self.axis];
        let direct = |x: f64| (low - x).max(x - high).max(0.0);
        if self.periodic {
            direct(x)
                .min(direct(x - self.length))
                .min(direct(x + self.length))
        } else {
            direct(x)
        }
    }

    /// The ranks whose slabs come within `halo` (m) of the slab of `rank`, in increasing order:
    /// the ranks it exchanges ghosts with.
    pub fn peers(&self, rank: usize, halo: f64) -> Vec<usize> {
        (0..self.ranks)
            .filter(|&other| other != rank && self.gap(rank, other) < halo)
            .collect()
    }

    /// The gap between the slabs of ranks `a` and `b` along the axis (m).
    fn gap(&self, a: usize, b: usize) -> f64 {
        let steps = a.abs_diff(b);
        let steps = if self.periodic {
            steps.min(self.ranks - steps)
        } else {
            steps
        };
        steps.saturating_sub(1) as f64 * self.width()
    }
}

/// How many grains each rank would own and hold as ghosts (what `sheetflow check` prints).
#[derive(Clone, Debug, PartialEq)]
pub struct Census {
    pub owned: Vec<usize>,
    pub ghosts: Vec<usize>,
}

impl Decomposition {
    /// The grains at `positions` per rank: owned, and ghosts within `halo` (m) of the slab.
    pub fn census(&self, positions: &[[f64; 3]], halo: f64) -> Census {
        let mut census = Census {
            owned: vec![0; self.ranks],
            ghosts: vec![0; self.ranks],
        };
        for &position in positions {
            let owner = self.owner(position);
            census.owned[owner] += 1;
            for rank in (0..self.ranks).filter(|&rank| rank != owner) {
                census.ghosts[rank] += usize::from(self.distance_to_slab(position, rank) < halo);
            }
        }
        census
    }
}

impl fmt::Display for Decomposition {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} slab(s) along {} of {:.4e} m each ({})",
            self.ranks,
            self.axis_name(),
            self.width(),
            if self.periodic { "periodic" } else { "bounded" }
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn domain(periodic: bool) -> ParticleBox {
        ParticleBox {
            size: [4.0, 1.0, 1.0],
            periodic: [periodic, true],
            bottom: None,
            top: None,
        }
    }

    #[test]
    fn each_position_has_one_owner() {
        let slabs = Decomposition::new(&domain(true), 0, 4);
        assert_eq!(slabs.owner([0.0, 0.5, 0.5]), 0);
        assert_eq!(slabs.owner([0.999, 0.5, 0.5]), 0);
        assert_eq!(slabs.owner([1.0, 0.5, 0.5]), 1);
        assert_eq!(slabs.owner([3.999, 0.5, 0.5]), 3);
        assert_eq!(slabs.owner([-0.1, 0.5, 0.5]), 0);
        assert_eq!(slabs.owner([4.2, 0.5, 0.5]), 3);
    }

    #[test]
    fn distances_wrap_only_when_periodic() {
        let periodic = Decomposition::new(&domain(true), 0, 4);
        assert_eq!(periodic.distance_to_slab([0.5, 0.0, 0.0], 0), 0.0);
        assert!((periodic.distance_to_slab([1.2, 0.0, 0.0], 0) - 0.2).abs() < 1e-12);
        assert!((periodic.distance_to_slab([3.9, 0.0, 0.0], 0) - 0.1).abs() < 1e-12);
        let bounded = Decomposition::new(&domain(false), 0, 4);
        assert!((bounded.distance_to_slab([3.9, 0.0, 0.0], 0) - 2.9).abs() < 1e-12);
    }

    #[test]
    fn peers_are_the_neighbouring_slabs() {
        let periodic = Decomposition::new(&domain(true), 0, 4);
        assert_eq!(periodic.peers(0, 0.5), vec![1, 3]);
        assert_eq!(periodic.peers(2, 0.5), vec![1, 3]);
        assert_eq!(periodic.peers(0, 1.5), vec![1, 2, 3]);
        let bounded = Decomposition::new(&domain(false), 0, 4);
        assert_eq!(bounded.peers(0, 0.5), vec![1]);
        let census = periodic.census(&[[0.1, 0.0, 0.0], [1.9, 0.0, 0.0], [3.5, 0.0, 0.0]], 0.2);
        assert_eq!(census.owned, vec![1, 1, 0, 1]);
        assert_eq!(census.ghosts, vec![0, 0, 1, 1]);
        assert_eq!(
            Decomposition::new(&domain(true), 0, 2).peers(1, 0.5),
            vec![0]
        );
        assert!(
            Decomposition::new(&domain(true), 0, 1)
                .peers(0, 0.5)
                .is_empty()
        );
    }
}
