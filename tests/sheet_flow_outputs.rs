//! A small oscillatory coupled run through the command line writes the sediment diagnostics:
//! the sediment columns of series.csv, one row of periods.csv per completed period, and
//! phase-averaged profiles in phase_averages.nc (docs/theory.md §4).

mod common;

use common::{TestCase, sheetflow_ok};

/// A small rough bed of 0.5 mm grains under a 0.3 m/s oscillation of period 0.1 s: three
/// periods, the first of them spin-up.
fn case() -> TestCase {
    TestCase::periodic_box([0.006, 0.004, 0.012], [3, 2, 6], "no_slip", "free_slip")
        .set("forcing.kind", "sinusoidal")
        .set("forcing.amplitude", 0.3)
        .set("forcing.period", 0.1)
        .set("fluid.initial_velocity", "free_stream")
        .set("particles.diameter", 5e-4)
        .set("particles.count", 300)
        .set("particles.insert_between", vec![8e-4, 6e-3])
        .set("particles.rough_bed", "hexagonal")
        .set("contact.normal_stiffness", 50.0)
        .set("contact.restitution", 0.9)
        .set("contact.tangential_restitution", 0.9)
        .set("contact.friction", 0.4)
        .set("settle.damping", 100.0)
        .set("settle.tolerance", 1e-3)
        .set("settle.min_time", 0.02)
        .set("settle.max_time", 0.2)
        .set("coupling.kernel_width", 0.0)
        .time(0.3, 5e-4)
        .set("output.every", 0.01)
        .set("output.phase_bins", 4)
        .set("output.spin_up_periods", 1)
}

#[test]
fn an_oscillatory_run_writes_periods_and_phase_averages() {
    let directory = common::scratch("sheet", "oscillatory");
    let path = case().write(&directory);
    let out = directory.join("out");
    sheetflow_ok(&[
        "run",
        path.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);

    let series = std::fs::read_to_string(out.join("series.csv")).unwrap();
    let header: Vec<&str> = series.lines().next().unwrap().split(',').collect();
    for column in [
        "q_s",
        "phi",
        "tau_column",
        "tau_bed",
        "theta",
        "still_bed",
        "sheet_top",
        "delta_s",
        "erosion_depth",
    ] {
        assert!(
            header.contains(&column),
            "series.csv lacks {column}: {header:?}"
        );
    }
    let last: Vec<f64> = series
        .lines()
        .last()
        .unwrap()
        .split(',')
        .map(|v| v.parse().unwrap())
        .collect();
    let at = |name: &str| last[header.iter().position(|h| *h == name).unwrap()];
    assert!(at("still_bed").is_finite() && at("still_bed") > 0.0);
    assert!(at("tau_column").is_finite() && at("tau_bed").is_finite());

    let periods = std::fs::read_to_string(out.join("periods.csv")).unwrap();
    let rows: Vec<&str> = periods.lines().collect();
    assert_eq!(
        rows[0],
        "period,time_end,net_q_s,net_phi,q_s_lag_degrees,max_delta_s,max_erosion_depth"
    );
    assert_eq!(rows.len(), 4, "{periods}");
    for row in &rows[1..] {
        let values: Vec<f64> = row.split(',').map(|v| v.parse().unwrap()).collect();
        assert!(values[2].is_finite() && values[4].abs() <= 180.0, "{row}");
    }

    let mut file = netcdf3::FileReader::open(out.join("phase_averages.nc")).unwrap();
    let phase = file.read_var_f64("phase").unwrap();
    assert_eq!(phase, vec![45.0, 135.0, 225.0, 315.0]);
    let c = file.read_var_f64("c").unwrap();
    assert_eq!(c.len(), 4 * 6);
    assert!(c.iter().all(|value| value.is_finite()), "{c:?}");
    let u = file.read_var_f64("u").unwrap();
    // Phase 45 degrees flows forward, 225 degrees backward (the free stream is 0.3 cos(w t)).
    assert!(u[5] > 0.0 && u[2 * 6 + 5] < 0.0, "{u:?}");

    let summary = std::fs::read_to_string(out.join("summary.md")).unwrap();
    for expected in [
        "Ribberink (1998) quasi-steady",
        "Dibajnia & Watanabe",
        "**measured**",
        "2 periods after 1 of spin-up",
    ] {
        assert!(
            summary.contains(expected),
            "summary.md lacks `{expected}`:\n{summary}"
        );
    }
    let json = std::fs::read_to_string(out.join("summary.json")).unwrap();
    assert!(
        json.contains("\"q_s\": ") && json.contains("\"particle_steps_per_second\": "),
        "{json}"
    );
}
