//! The memory a case needs against the memory this machine can give it, checked by `run` and
//! `check` before anything large is allocated, so that a case too large for the machine is
//! refused with its estimate instead of aborting on a failed allocation.
//!
//! Estimate (bytes):
//! - fluid: [`FLUID_ARRAYS`] padded arrays of f64, `8 * (nx + 2)(ny + 2)(nz + 2)` bytes each:
//!   about 26 in the model (fields, AB2 history, projection and solver work) and 8 more in the
//!   last good state a run keeps for the checkpoint of a run that a guard stops;
//! - grains: [`BYTES_PER_GRAIN`] each, from the DEM's arrays and neighbour list (about 510 bytes
//!   per grain in a packed bed, `bench dem`), the coupling's kernel weights (816 bytes) and the
//!   grains of the last good state.
//!
//! Available: the smaller of the cgroup's limit less its usage (cgroup v2 `memory.max` and
//! `memory.current`, or v1 `memory.limit_in_bytes` and `memory.usage_in_bytes`) and
//! `MemAvailable` of `/proc/meminfo`; unknown where none can be read, and then not checked.

use std::path::Path;

use super::schema::Case;

/// Memory of one grain in a coupled run (bytes): DEM arrays and neighbour list, the
/// coupling's kernel weights and the last good state's copy.
pub const BYTES_PER_GRAIN: f64 = 1400.0;

/// Padded arrays of f64 a run holds for its fluid (the model's and the last good state's).
pub const FLUID_ARRAYS: f64 = 34.0;

/// The memory a case needs (bytes): the fluid, `grains` grains and the grains' search
/// structures ([`search_bytes`]).
pub fn needed(case: &Case, grains: usize) -> f64 {
    let padded: f64 = case.domain.cells.iter().map(|&n| (n + 2) as f64).product();
    FLUID_ARRAYS * 8.0 * padded + BYTES_PER_GRAIN * grains as f64 + search_bytes(case, grains)
}

/// The memory of the grains' search structures (bytes), which grow with the box measured in
/// grain sizes, not with the grains: the neighbour cells (8 bytes each, cells of one cut-off
/// `(2 + skin) D` at the median diameter D, which overestimates the cells of a wider largest
/// grain) and the skin test's slabs of that height (56 bytes per slab in each chunk of
/// [`crate::particles::neighbours::CHUNK`] grains). A box of 10^5 grain diameters, or grains
/// of 10^-300 m, shows here.
pub fn search_bytes(case: &Case, grains: usize) -> f64 {
    let Some(particles) = &case.particles else {
        return 0.0;
    };
    let cutoff = (2.0 + particles.skin) * super::dem::median_diameter(particles);
    if cutoff.is_nan() || cutoff <= 0.0 {
        return 0.0;
    }
    let per_axis = case
        .domain
        .size
        .map(|length| (length / cutoff).floor().max(1.0));
    let chunks = (grains / crate::particles::neighbours::CHUNK + 1) as f64;
    8.0 * per_axis.iter().product::<f64>() + 56.0 * per_axis[2] * chunks
}

/// The grains a case will hold, as far as it can be told before the bed is built: the
/// `particles.count`, or the data lines of `particles.file` (read relative to `directory`).
pub fn grain_count(case: &Case, directory: &Path) -> usize {
    let Some(particles) = &case.particles else {
        return 0;
    };
    if let Some(count) = particles.count {
        return count;
    }
    particles.file.as_ref().map_or(0, |file| {
        std::fs::read_to_string(directory.join(file)).map_or(0, |text| {
            text.lines()
                .filter(|line| {
                    let line = line.trim();
                    !line.is_empty() && !line.starts_with('#')
                })
                .count()
        })
    })
}

/// The memory available to this process (bytes), where the machine says.
pub fn available() -> Option<f64> {
    let read_number = |path: &str| -> Option<f64> {
        std::fs::read_to_string(path)
            .ok()?
            .trim()
            .parse::<f64>()
            .ok()
    };
    let cgroup = [
        ("/sys/fs/cgroup/memory.max", "/sys/fs/cgroup/memory.current"),
        (
            "/sys/fs/cgroup/memory/memory.limit_in_bytes",
            "/sys/fs/cgroup/memory/memory.usage_in_bytes",
        ),
    ]
    .iter()
    .find_map(|(limit, usage)| {
        let limit = read_number(limit)?;
        // cgroup v1 writes "no limit" as a number near 2^63.
        (limit < 1e18).then(|| limit - read_number(usage).unwrap_or(0.0))
    });
    let meminfo = std::fs::read_to_string("/proc/meminfo")
        .ok()
        .and_then(|text| {
            let line = text
                .lines()
                .find(|line| line.starts_with("MemAvailable:"))?;
            let kilobytes: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
            Some(kilobytes * 1024.0)
        });
    match (cgroup, meminfo) {
        (Some(a), Some(b)) => Some(a.min(b)),
        (a, b) => a.or(b),
    }
}

/// Refuse a case that needs `needed` bytes where `available` are free, with the estimate and
/// how to shrink the case (`cells`: the fluid's cells, `grains`: the grains).
pub fn check_fits(
    needed: f64,
    available: Option<f64>,
    cells: [usize; 3],
    grains: usize,
) -> Result<(), String> {
    let Some(available) = available else {
        return Ok(());
    };
    if needed <= available {
        return Ok(());
    }
    let mib = |bytes: f64| bytes / 1048576.0;
    Err(format!(
        "this case needs about {:.0} MiB of memory ({} x {} x {} cells, {grains} grains) but \
         only {:.0} MiB are available: use fewer cells (domain.cells) or grains, or split the \
         fluid over MPI ranks (docs/parallel.md)",
        mib(needed),
        cells[0],
        cells[1],
        cells[2],
        mib(available)
    ))
}

/// [`check_fits`] for a case whose files lie in `directory`, against this machine.
pub fn check_case_fits(case: &Case, directory: &Path) -> Result<(), String> {
    let grains = grain_count(case, directory);
    check_fits(needed(case, grains), available(), case.domain.cells, grains)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_case_larger_than_the_memory_is_refused_with_its_estimate() {
        let gib = 1024.0 * 1048576.0;
        let refused = check_fits(30.0 * gib, Some(23.0 * gib), [1000, 500, 300], 0).unwrap_err();
        assert!(
            refused.contains("30720 MiB") && refused.contains("23552 MiB"),
            "{refused}"
        );
        assert!(refused.contains("domain.cells"), "{refused}");
        assert!(check_fits(1.0 * gib, Some(23.0 * gib), [10, 10, 10], 0).is_ok());
        assert!(check_fits(1e30, None, [10, 10, 10], 0).is_ok());
    }

    #[test]
    fn grains_far_smaller_than_the_box_need_their_search_cells() {
        let text = |diameter: f64| {
            format!(
                "[domain]\nsize = [0.01, 0.01, 0.01]\ncells = [2, 2, 2]\n\
                 [boundaries]\nx = \"periodic\"\ny = \"periodic\"\nbottom = \"no_slip\"\n\
                 top = \"free_slip\"\n[fluid]\ndensity = 1000.0\nviscosity = 1e-3\n\
                 [particles]\ndiameter = {diameter}\ncount = 10\n[time]\nend = 0.1\n"
            )
        };
        let case = |diameter: f64| {
            crate::case::parse(&text(diameter), &[], "test").expect("the test case parses")
        };
        // 1 mm grains, skin 0.1 D: 4 x 4 x 4 cells of 2.1 mm.
        let skin = case(1e-3).particles.unwrap().skin;
        let cells = (0.01 / ((2.0 + skin) * 1e-3)).floor().powi(3);
        assert!((search_bytes(&case(1e-3), 10) - (8.0 * cells + 56.0 * cells.cbrt())).abs() < 1e-9);
        // Grains of 1e-300 m would need about 1e900 bytes of cells: refused, not allocated.
        let tiny = case(1e-300);
        assert!(needed(&tiny, 10) > 1e300);
        assert!(check_fits(needed(&tiny, 10), Some(1e10), tiny.domain.cells, 10).is_err());
    }

    #[test]
    fn this_machine_reports_some_memory() {
        // Linux always has /proc/meminfo; the value must be a plausible amount (16 MiB to
        // 64 TiB).
        let bytes = available().expect("the available memory is known on Linux");
        assert!((16.0 * 1048576.0..7e13).contains(&bytes), "{bytes}");
    }
}
