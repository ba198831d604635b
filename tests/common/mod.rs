//! Shared helpers of the integration tests.
#![allow(dead_code)]

use std::path::Path;

use sheetflow::case::{self, LoadedCase};
use sheetflow::simulation::Simulation;

/// Build a simulation (no output files) from case text.
pub fn simulation(text: &str) -> Simulation {
    let parsed = case::parse(text, &[], "test case").expect("test case parses");
    let resolved = case::resolve(parsed, Path::new(".")).expect("test case is valid");
    let loaded = LoadedCase {
        case: resolved,
        directory: ".".into(),
        stem: "test".into(),
    };
    Simulation::from_case(&loaded, None).expect("test simulation builds")
}

/// Step a simulation until `time` (s), landing on it exactly.
pub fn advance_to(simulation: &mut Simulation, time: f64) {
    while simulation.model.time < time - 1e-12 * time.max(1.0) {
        simulation.step_towards(time).expect("step succeeds");
    }
}
