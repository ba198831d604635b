//! Shared helpers of the integration tests.
#![allow(dead_code)]

use std::path::Path;

mod builder;
#[allow(unused_imports)]
pub use builder::TestCase;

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
    while simulation.model.fluid.time < time - 1e-12 * time.max(1.0) {
        simulation.step_towards(time).expect("step succeeds");
    }
}

/// Whether a test that needs `what` ("python", "mpi" or "data") can run: `present` says whether
/// it is here. A missing one skips the test with a message naming `how` to get it, unless the
/// comma-separated list in `SHEETFLOW_REQUIRE` names it (`.ci/run` names what CI installs):
/// there a missing tool fails the test, so that it cannot pass without having run.
pub fn available(what: &str, present: bool, how: &str) -> bool {
    if present {
        return true;
    }
    let required = std::env::var("SHEETFLOW_REQUIRE").unwrap_or_default();
    assert!(
        !required.split(',').any(|name| name.trim() == what),
        "{what} is required here (SHEETFLOW_REQUIRE={required}) but missing: {how}"
    );
    eprintln!("skipped: {what} is missing ({how})");
    false
}

/// A fresh scratch directory for one test.
pub fn scratch(prefix: &str, name: &str) -> std::path::PathBuf {
    let directory =
        std::env::temp_dir().join(format!("sheetflow-{prefix}-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&directory);
    std::fs::create_dir_all(&directory).unwrap();
    directory
}

/// Write `text` as `case.toml` in `directory`.
pub fn write_case(directory: &Path, text: &str) -> std::path::PathBuf {
    let path = directory.join("case.toml");
    std::fs::write(&path, text).unwrap();
    path
}

/// Run the sheetflow binary.
pub fn sheetflow(args: &[&str]) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_sheetflow"))
        .args(args)
        .output()
        .expect("the binary runs")
}

/// Run the sheetflow binary, expect success, and return its standard output.
pub fn sheetflow_ok(args: &[&str]) -> String {
    let output = sheetflow(args);
    assert!(
        output.status.success(),
        "sheetflow {args:?} failed:\n{}",
        String::from_utf8_lossy(&output.stderr)
    );
    String::from_utf8_lossy(&output.stdout).into_owned()
}

/// Terminal settling velocity (m/s) of a sphere of `diameter` (m) and density `grain_density`
/// in a fluid of `density` and dynamic viscosity `viscosity`, by Schiller–Naumann
/// (docs/theory.md §6), solved by fixed-point iteration independently of the library's drag laws.
pub fn schiller_naumann_terminal_velocity(
    diameter: f64,
    grain_density: f64,
    density: f64,
    viscosity: f64,
) -> f64 {
    schiller_naumann_terminal_velocity_under(9.81, diameter, grain_density, density, viscosity)
}

/// The same under gravity `g` (m/s^2).
pub fn schiller_naumann_terminal_velocity_under(
    g: f64,
    diameter: f64,
    grain_density: f64,
    density: f64,
    viscosity: f64,
) -> f64 {
    let s = grain_density / density;
    let mut w: f64 = 0.01;
    for _ in 0..200 {
        let reynolds = density * w * diameter / viscosity;
        let drag_coefficient = 24.0 / reynolds * (1.0 + 0.15 * reynolds.powf(0.687));
        w = (4.0 * (s - 1.0) * g * diameter / (3.0 * drag_coefficient)).sqrt();
    }
    w
}

/// The drag law of a case-file name ("koch_hill", ...), as a case file reads it.
pub fn drag_model(name: &str) -> sheetflow::coupling::drag::DragModel {
    toml::Value::String(name.into())
        .try_into()
        .unwrap_or_else(|error| panic!("no drag law {name}: {error}"))
}

/// A run's `series.csv`, read back by column name.
pub struct SeriesTable {
    header: Vec<String>,
    rows: Vec<Vec<f64>>,
}

impl SeriesTable {
    /// Read `path`; every value must parse as a number (lines starting with `#`, such as a
    /// particle file's trailer, are comments).
    pub fn read(path: &Path) -> SeriesTable {
        let text = std::fs::read_to_string(path)
            .unwrap_or_else(|error| panic!("cannot read {}: {error}", path.display()));
        let mut lines = text.lines();
        let header = lines
            .next()
            .expect("a header")
            .split(',')
            .map(String::from)
            .collect();
        let rows = lines
            .filter(|line| !line.starts_with('#'))
            .map(|line| line.split(',').map(|v| v.parse().unwrap()).collect())
            .collect();
        SeriesTable { header, rows }
    }

    /// The column names, in file order.
    pub fn names(&self) -> &[String] {
        &self.header
    }

    /// The column `name`, one value per row.
    pub fn column(&self, name: &str) -> Vec<f64> {
        let index = self
            .header
            .iter()
            .position(|h| h == name)
            .unwrap_or_else(|| panic!("series.csv has no column {name}"));
        self.rows.iter().map(|row| row[index]).collect()
    }
}

/// x, y momentum of the fluid (sum over the face unknowns of rho eps u V_cell) (kg m/s).
pub fn fluid_momentum(simulation: &Simulation, axis: usize) -> f64 {
    let model = &simulation.model.fluid;
    let grid = &model.grid;
    let volume = grid.cell_volume() * model.parameters.density;
    let mut sum = 0.0;
    for k in 1..=grid.n[2] {
        for j in 1..=grid.n[1] {
            for i in 1..=grid.n[0] {
                let n = grid.idx(i, j, k);
                sum += volume * model.porosity_face[axis][n] * model.velocity[axis][n];
            }
        }
    }
    sum
}

/// 64 grains of 0.3 mm on a jittered lattice in mid-water, moving in all directions.
pub fn grain_file(name: &str) -> std::path::PathBuf {
    let directory = scratch("conservation", name);
    let path = directory.join("grains.csv");
    let mut text = String::from("id,x,y,z,diameter,density,fixed,vx,vy,vz,wx,wy,wz\n");
    let mut id = 0;
    for k in 0..4 {
        for j in 0..4 {
            for i in 0..4 {
                let phase = id as f64;
                let x = 0.6e-3 + 1.2e-3 * i as f64 + 2e-5 * phase.sin();
                let y = 0.6e-3 + 1.2e-3 * j as f64 + 2e-5 * phase.cos();
                // Layers 0.05 mm apart, alternate layers approaching: they collide.
                let z = 3.0e-3 + 0.35e-3 * k as f64;
                let approach = if k % 2 == 0 { 0.02 } else { -0.02 };
                let v = [
                    0.05 * (1.3 * phase).sin(),
                    0.03 * (0.7 * phase).cos(),
                    approach,
                ];
                text.push_str(&format!(
                    "{id},{x},{y},{z},3e-4,2650,0,{},{},{},0,0,0\n",
                    v[0], v[1], v[2]
                ));
                id += 1;
            }
        }
    }
    std::fs::write(&path, text).unwrap();
    path
}

/// The 64 colliding grains of [`grain_file`] between free-slip lids in a 4.8 x 4.8 x 9.6 mm box
/// periodic in x and y, four-way coupled (Koch–Hill, added mass, lift), under a body force of
/// `acceleration` (m/s^2), for 0.02 s in steps of 5e-4 s.
pub fn colliding_grains_case(name: &str, acceleration: f64) -> TestCase {
    let file = grain_file(name);
    TestCase::periodic_box(COLLIDING_BOX, [4, 4, 8], "free_slip", "free_slip")
        .constant_forcing(acceleration)
        .grains_from(&file, 3e-4)
        .set("contact.friction", 0.3)
        .set("coupling.drag", "koch_hill")
        .set("coupling.added_mass", 0.5)
        .set("coupling.lift", true)
        .set("coupling.kernel_width", 0.0)
        .time(0.02, 5e-4)
}

/// The box of [`colliding_grains_case`] (m).
pub const COLLIDING_BOX: [f64; 3] = [4.8e-3, 4.8e-3, 9.6e-3];
