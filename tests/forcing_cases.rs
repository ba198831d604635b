//! Forcing through case files: tables read relative to the case file, the mean current term,
//! and a frictionless column that must follow the imposed free stream exactly.

mod common;

use std::path::PathBuf;

use common::{TestCase, advance_to};
use sheetflow::diagnostics;
use sheetflow::simulation::Simulation;

fn scratch(name: &str) -> PathBuf {
    let directory =
        std::env::temp_dir().join(format!("sheetflow-forcing-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&directory).unwrap();
    directory
}

/// A closed column with free-slip walls everywhere: no friction, so u(t) = integral of a.
fn column(forcing: fn(TestCase) -> TestCase) -> String {
    let column = TestCase::periodic_box([0.004, 0.004, 0.004], [2, 2, 4], "free_slip", "free_slip")
        .time(2.0, 0.002);
    forcing(column).text()
}

fn load(directory: &std::path::Path, text: &str) -> Simulation {
    let path = directory.join("case.toml");
    std::fs::write(&path, text).unwrap();
    let loaded = sheetflow::case::load(&path, &[]).unwrap();
    Simulation::from_case(&loaded, None).unwrap()
}

#[test]
fn acceleration_table_equals_the_constant_forcing() {
    let directory = scratch("table");
    std::fs::write(
        directory.join("a.csv"),
        "time,acceleration\n0.0, 0.002\n10.0, 0.002\n",
    )
    .unwrap();
    let mut table = load(
        &directory,
        &column(|case| {
            case.set("forcing.kind", "table")
                .set("forcing.file", "a.csv")
        }),
    );
    let mut constant = load(&directory, &column(|case| case.constant_forcing(0.002)));
    advance_to(&mut table, 1.0);
    advance_to(&mut constant, 1.0);
    assert_eq!(table.model.fluid.velocity, constant.model.fluid.velocity);
    let u = diagnostics::mean_velocity(&table.model.fluid);
    assert!((u - 0.002).abs() < 1e-15, "u = {u}");
}

#[test]
fn mean_acceleration_adds_a_current_to_a_sinusoidal_free_stream() {
    let directory = scratch("current");
    let text = column(|case| {
        case.set("forcing.kind", "sinusoidal")
            .set("forcing.amplitude", 0.2)
            .set("forcing.period", 1.0)
            .set("forcing.phase", -90.0)
            .set("forcing.mean_acceleration", 0.01)
    });
    let mut simulation = load(&directory, &text);
    for time in [0.25, 0.5, 1.3, 2.0] {
        advance_to(&mut simulation, time);
        // U0 = 0.2 cos(2 pi t - pi/2) = 0.2 sin(2 pi t) starts at 0; the current adds 0.01 t.
        let expected = 0.2 * (std::f64::consts::TAU * time).sin() + 0.01 * time;
        let u = diagnostics::mean_velocity(&simulation.model.fluid);
        // Midpoint forcing integrates the sinusoid with an O(dt^2) error.
        assert!(
            (u - expected).abs() < 2e-5,
            "t = {time}: u = {u}, expected {expected}"
        );
    }
}

#[test]
fn velocity_table_is_followed_by_a_frictionless_column() {
    let directory = scratch("velocity");
    std::fs::write(
        directory.join("u.txt"),
        "# t U0\n0 0\n0.5 0.3\n1.0 -0.1\n1.5 0.0\n",
    )
    .unwrap();
    let text = column(|case| {
        case.set("forcing.kind", "table")
            .set("forcing.file", "u.txt")
            .set("forcing.column", "velocity")
            .set("forcing.repeat", true)
            .set("fluid.initial_velocity", "free_stream")
    });
    let mut simulation = load(&directory, &text);
    for (time, expected) in [(0.5, 0.3), (1.0, -0.1), (1.25, -0.05), (2.0, 0.3)] {
        advance_to(&mut simulation, time);
        let u = diagnostics::mean_velocity(&simulation.model.fluid);
        assert!(
            (u - expected).abs() < 1e-12,
            "t = {time}: u = {u}, expected {expected}"
        );
    }
}
