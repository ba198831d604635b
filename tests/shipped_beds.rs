//! The shipped cases' beds (docs/theory.md §2): a case that settles a bed must settle it into a
//! stable random packing, with a bulk solid fraction of 0.55-0.65, that does not compact once
//! the run starts. A lattice that falls into columns passes a kinetic-energy settling test at a
//! solid fraction near 0.45 and then collapses under the flow: on the thesis's case, the bed top
//! fell by 2 D within the first 0.1 s.

mod common;

use std::path::{Path, PathBuf};

use sheetflow::particles::bed::{self, BedPacking};
use sheetflow::simulation::Simulation;

use common::advance_to;

/// A random packing of monodisperse spheres: from random loose packing at high friction to
/// random close packing (Scott & Kilgour 1969; Onoda & Liniger 1990).
const RANDOM_PACKING: std::ops::Range<f64> = 0.55..0.65;

fn case_path(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("cases")
        .join(name)
}

/// The case built with `overrides`, its bed settled.
fn settled(path: &Path, overrides: &[&str]) -> Simulation {
    let overrides: Vec<String> = overrides.iter().map(|o| o.to_string()).collect();
    let loaded = sheetflow::case::load(path, &overrides).expect("case loads");
    let mut simulation = Simulation::from_case(&loaded, None).expect("case builds");
    let report = simulation.settle().expect("settling runs");
    assert!(
        report.is_some_and(|report| report.converged),
        "{}: the bed did not settle",
        path.display()
    );
    simulation
}

fn packing(simulation: &Simulation) -> BedPacking {
    let dem = simulation.model.dem.as_ref().expect("the case has grains");
    bed::packing(&dem.particles, &dem.domain)
}

/// The thesis's standard case on a fifth of its length (1000 grains, the same depth, grains,
/// contact law and forcing): settled, then driven for 0.1 s.
#[test]
fn the_thesis_bed_is_a_random_packing_that_does_not_compact_when_driven() {
    let mut simulation = settled(
        &case_path("thesis_standard.toml"),
        &[
            "domain.size=[0.01, 0.004, 0.025]",
            "domain.cells=[10, 4, 25]",
            "particles.count=1000",
        ],
    );
    let diameter = 5e-4;
    let settled = packing(&simulation);
    advance_to(&mut simulation, 0.1);
    let driven = packing(&simulation);
    println!("settled {settled:?}\ndriven  {driven:?}");
    assert!(
        RANDOM_PACKING.contains(&settled.bulk_solid_fraction),
        "settled bulk solid fraction {}",
        settled.bulk_solid_fraction
    );
    // Under the flow the top grains may be lifted or carried, never packed down: the bed top
    // stays within a tenth of a grain and the bulk does not gain more than 0.01 in solid
    // fraction (the collapsing lattice lost 2 D and gained 0.13).
    assert!(
        driven.top > settled.top - 0.1 * diameter,
        "the bed top fell from {} to {} m",
        settled.top,
        driven.top
    );
    let bulk_after = sheetflow::particles::bed::solid_fraction(
        &simulation.model.dem.as_ref().unwrap().particles,
        &simulation.model.dem.as_ref().unwrap().domain,
        settled.bottom + 2.0 * diameter,
        settled.top - 2.0 * diameter,
    );
    assert!(
        bulk_after < settled.bulk_solid_fraction + 0.01,
        "the bulk compacted from {} to {bulk_after}",
        settled.bulk_solid_fraction
    );
}

/// Every shipped case that settles a bed, at full size: about 15 minutes on 2 cores.
/// `cargo test --release --test shipped_beds -- --ignored --nocapture`
#[test]
#[ignore]
fn every_shipped_bed_is_a_random_packing() {
    let mut failures = Vec::new();
    let mut entries: Vec<PathBuf> = std::fs::read_dir(case_path(""))
        .unwrap()
        .map(|entry| entry.unwrap().path())
        .filter(|path| path.extension().is_some_and(|e| e == "toml"))
        .collect();
    entries.sort();
    for path in entries {
        let text = std::fs::read_to_string(&path).unwrap();
        if !text.contains("\n[settle]") {
            continue;
        }
        let fraction = packing(&settled(&path, &[])).bulk_solid_fraction;
        println!("{}: bulk solid fraction {fraction:.4}", path.display());
        if !RANDOM_PACKING.contains(&fraction) {
            failures.push(format!("{}: {fraction}", path.display()));
        }
    }
    assert!(failures.is_empty(), "not a random packing: {failures:?}");
}
