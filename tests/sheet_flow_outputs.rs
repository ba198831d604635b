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

/// sqrt((s - 1) g D^3) of the case's grains (m^2/s): the scale of the Einstein number.
fn einstein_scale() -> f64 {
    ((2650.0 / 998.0 - 1.0) * 9.81 * 5e-4_f64.powi(3)).sqrt()
}
/// (rho_s - rho) g D of the case's grains (Pa): the scale of the Shields number.
const SHIELDS_SCALE: f64 = (2650.0 - 998.0) * 9.81 * 5e-4;

/// The sediment columns of `series.csv` (each a function of its name) hold their known values:
/// - `phi` and `theta` are `q_s` and `tau_bed` in their scales, at every row;
/// - the still bed lies between the lowest layer's centre (1 mm) and the still bed it started
///   from, which the erosion depth measures exactly;
/// - after the spin-up the bed stresses repeat from period to period (10 outputs a period)
///   within a tenth of their amplitude, and each reverses with the flow: half a period apart
///   they have opposite signs at their crests.
fn check_sediment_columns(column: &dyn Fn(&str) -> Vec<f64>) {
    let (q_s, phi) = (column("q_s"), column("phi"));
    let (tau_bed, theta) = (column("tau_bed"), column("theta"));
    for row in 1..q_s.len() {
        assert!(
            (phi[row] * einstein_scale() / q_s[row] - 1.0).abs() < 1e-9,
            "row {row}"
        );
        assert!(
            (theta[row] * SHIELDS_SCALE / tau_bed[row] - 1.0).abs() < 1e-9,
            "row {row}"
        );
    }
    let (still_bed, erosion) = (column("still_bed"), column("erosion_depth"));
    for row in 0..still_bed.len() {
        assert!(still_bed[row] >= 1e-3 - 1e-12 && still_bed[row] <= still_bed[0] + 1e-12);
        assert!((still_bed[0] - still_bed[row] - erosion[row]).abs() < 1e-12);
    }
    for name in ["tau_bed", "tau_column"] {
        let stress = column(name);
        let last_two_periods = &stress[10..];
        let amplitude = last_two_periods.iter().fold(0.0_f64, |a, s| a.max(s.abs()));
        for row in 11..=20 {
            let repeat = stress[row + 10] - stress[row];
            assert!(
                repeat.abs() < 0.1 * amplitude,
                "{name} at rows {row}: {stress:?}"
            );
        }
        let crest = (11..=20)
            .max_by(|&a, &b| stress[a].total_cmp(&stress[b]))
            .unwrap();
        let half_later = if crest + 5 <= 30 {
            crest + 5
        } else {
            crest - 5
        };
        assert!(
            stress[half_later] < -0.5 * stress[crest],
            "{name}: {stress:?}"
        );
    }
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
    let rows: Vec<Vec<f64>> = series
        .lines()
        .skip(1)
        .map(|line| line.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    let column = |name: &str| -> Vec<f64> {
        let index = header.iter().position(|h| *h == name).unwrap();
        rows.iter().map(|row| row[index]).collect()
    };
    check_sediment_columns(&column);

    let periods = std::fs::read_to_string(out.join("periods.csv")).unwrap();
    let rows: Vec<&str> = periods.lines().collect();
    assert_eq!(
        rows[0],
        "period,time_end,net_q_s,net_phi,q_s_lag_degrees,max_delta_s,max_erosion_depth"
    );
    assert_eq!(rows.len(), 4, "{periods}");
    for row in &rows[1..] {
        let values: Vec<f64> = row.split(',').map(|v| v.parse().unwrap()).collect();
        // net_phi is net_q_s in the Einstein scale, and a symmetric sinusoid carries little
        // net: under a tenth of the peak transport rate (7.9e-5 m^2/s here).
        let (net_q_s, net_phi, lag) = (values[2], values[3], values[4]);
        assert!(
            (net_phi * einstein_scale() / net_q_s - 1.0).abs() < 1e-9,
            "{row}"
        );
        assert!(net_q_s.abs() < 0.1 * 7.9e-5 && lag.abs() <= 180.0, "{row}");
    }

    let mut file = netcdf3::FileReader::open(out.join("phase_averages.nc")).unwrap();
    let phase = file.read_var_f64("phase").unwrap();
    assert_eq!(phase, vec![45.0, 135.0, 225.0, 315.0]);
    let c = file.read_var_f64("c").unwrap();
    assert_eq!(c.len(), 4 * 6);
    // Conservation: at every phase the profile holds all the grains, the 300 mobile ones
    // (0.818 mm of solid over the floor) and the fixed layer (at most one hexagonal layer of
    // 0.5 mm spheres, pi / (2 sqrt 3) x 2/3 D = 0.302 mm), and the same amount at each phase.
    let layer = 0.012 / 6.0;
    let solid: Vec<f64> = c
        .chunks(6)
        .map(|profile| profile.iter().sum::<f64>() * layer)
        .collect();
    let mobile = 300.0 * std::f64::consts::PI / 6.0 * 5e-4_f64.powi(3) / (0.006 * 0.004);
    let fixed_at_most = std::f64::consts::PI / (2.0 * 3.0_f64.sqrt()) * 2.0 / 3.0 * 5e-4;
    for height in &solid {
        assert!(
            *height > mobile && *height < mobile + fixed_at_most,
            "solid {solid:?}, mobile {mobile}"
        );
        assert!((height / solid[0] - 1.0).abs() < 1e-9, "solid {solid:?}");
    }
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
