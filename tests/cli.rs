//! The command line: bad case files fail cleanly with a message naming the key, `--set`
//! overrides, `check`, and the output directory of docs/design.md §3.

mod common;

use common::{TestCase, sheetflow, sheetflow_ok, write_case};

/// A fluid-only slice driven by a small body force, with series, profiles and VTK output.
fn good() -> TestCase {
    TestCase::slice([0.01, 0.002, 0.01], [8, 2, 8], "no_slip", "free_slip")
        .constant_forcing(0.001)
        .time(0.05, 0.005)
        .set("output.every", 0.01)
        .set("output.writers", vec!["series", "profiles", "vtk"])
}

/// The good case's text with the first occurrence of `from` replaced: for what only a text
/// edit can make (a syntax error).
fn edited(from: &str, to: &str) -> String {
    let text = good().text();
    assert!(text.contains(from), "{from} not in the good case:\n{text}");
    text.replacen(from, to, 1)
}

#[test]
fn bad_case_files_fail_with_a_clear_message_and_no_panic() {
    let cases: Vec<(&str, String, &str)> = vec![
        (
            "unknown key",
            good().set("time.ende", 3.0).text(),
            "unknown field `ende`",
        ),
        (
            "unknown table",
            good().set("fluids.density", 1000.0).text(),
            "unknown field `fluids`",
        ),
        (
            "wrong type",
            good().set_toml("domain.cells", "[8, \"two\", 8]").text(),
            "invalid type: string \"two\", expected usize",
        ),
        (
            "negative viscosity",
            good().set("fluid.viscosity", -1.0e-3).text(),
            "fluid.viscosity = -0.001",
        ),
        (
            "zero cells",
            good().set("domain.cells", vec![8, 0, 8]).text(),
            "domain.cells[1] (y) = 0",
        ),
        (
            "negative cells",
            good().set("domain.cells", vec![8, -2, 8]).text(),
            "invalid value: integer `-2`, expected usize",
        ),
        (
            "zero size",
            good().set("domain.size", vec![0.01, 0.0, 0.01]).text(),
            "domain.size[1] (y) = 0",
        ),
        (
            "moving wall normal velocity",
            good()
                .set_toml("boundaries.top", "{ moving_wall = [0.05, 0.0, 0.1] }")
                .text(),
            "normal (z) component must be 0",
        ),
        (
            "dt larger than end",
            good().set("time.dt", 1.0).text(),
            "larger than time.end",
        ),
        (
            "dt beyond viscous limit",
            good().time(50.0, 5.0).text(),
            "viscous stability limit",
        ),
        (
            "unknown boundary",
            good().set("boundaries.x", "wrap").text(),
            "unknown variant `wrap`",
        ),
        (
            "pressure on a side",
            good().set("boundaries.x", "pressure").text(),
            "boundaries.x = \"pressure\": the side faces take \"periodic\", \"free_slip\" or \"no_slip\"",
        ),
        (
            "periodic bottom",
            good().set("boundaries.bottom", "periodic").text(),
            "boundaries.bottom = \"periodic\": the bottom takes \"no_slip\", \"free_slip\"",
        ),
        (
            "missing forcing key",
            good().without("forcing.acceleration").text(),
            "forcing.acceleration is required",
        ),
        (
            "key of another kind",
            good().set("forcing.period", 5.0).text(),
            "forcing.period does not apply",
        ),
        (
            "a length limit without k-epsilon",
            good().set("fluid.bed_length_limit", true).text(),
            "fluid.bed_length_limit = true bounds the k–ε closure's length scale: it needs \
             fluid.turbulence = \"k_epsilon\"",
        ),
        (
            "a wall damping without the length limit",
            good().set("fluid.bed_wall_damping", true).text(),
            "fluid.bed_wall_damping = true damps the k–ε closure's length over the bed: it \
             needs fluid.bed_length_limit = true",
        ),
        (
            "a wall damping without grains",
            good().set("fluid.bed_wall_damping", true).text(),
            "fluid.bed_wall_damping = true needs grains coupled to the fluid",
        ),
        (
            "sinusoid without period",
            good()
                .without("forcing.acceleration")
                .set("forcing.kind", "sinusoidal")
                .set("forcing.amplitude", 1.0)
                .text(),
            "forcing.period is required",
        ),
        (
            "missing table file",
            good()
                .without("forcing.acceleration")
                .set("forcing.kind", "table")
                .set("forcing.file", "nowhere.csv")
                .text(),
            "cannot read",
        ),
        (
            "bad time step word",
            good().set("time.dt", "fast").text(),
            "a time step in seconds or \"auto\"",
        ),
        (
            "cfl out of range",
            good().set("time.dt", "auto").set("time.cfl", 3.0).text(),
            "time.cfl = 3",
        ),
        (
            "porosity out of range",
            good().set("fluid.porosity", 1.5).text(),
            "fluid.porosity = 1.5",
        ),
        (
            "porosity profile not increasing",
            good()
                .set_toml(
                    "fluid.porosity",
                    "{ profile = [[0.002, 0.5], [0.001, 1.0]] }",
                )
                .text(),
            "heights must increase",
        ),
        (
            "vtk_every without vtk",
            good()
                .set("output.writers", vec!["series"])
                .set("output.vtk_every", 0.01)
                .text(),
            "has no \"vtk\"",
        ),
        (
            "output by time and by steps",
            good().set("output.every_steps", 2).text(),
            "output.every and output.every_steps exclude each other",
        ),
        (
            "zero output steps",
            good()
                .without("output.every")
                .set("output.every_steps", 0)
                .text(),
            "output.every_steps = 0 is out of range",
        ),
        (
            "unknown writer",
            good().set("output.writers", vec!["series", "movie"]).text(),
            "unknown variant `movie`",
        ),
        (
            "linear start without moving wall",
            good().set("fluid.initial_velocity", "linear").text(),
            "needs boundaries.top",
        ),
        (
            "TOML syntax",
            edited("[time]", "[time"),
            "unclosed table, expected `]`",
        ),
        (
            "missing required table",
            good().without("time").text(),
            "missing field `time`",
        ),
    ];
    assert!(cases.len() >= 20);
    let directory = common::scratch("cli", "bad");
    for (what, text, expected) in &cases {
        let path = write_case(&directory, text);
        for command in ["check", "run"] {
            let output = sheetflow(
                &[
                    command,
                    path.to_str().unwrap(),
                    "--out",
                    directory.join("out").to_str().unwrap(),
                ][..if command == "check" { 2 } else { 4 }],
            );
            let stderr = String::from_utf8_lossy(&output.stderr);
            assert!(!output.status.success(), "{what}: `{command}` succeeded");
            assert_ne!(
                output.status.code(),
                Some(101),
                "{what}: `{command}` panicked: {stderr}"
            );
            assert!(!stderr.contains("panicked"), "{what}: {stderr}");
            assert!(
                stderr.contains(expected),
                "{what}: expected `{expected}` in:\n{stderr}"
            );
        }
    }
}

#[test]
fn set_overrides_are_validated_like_the_file() {
    let directory = common::scratch("cli", "set");
    let path = good().write(&directory);
    let path = path.to_str().unwrap();
    let stdout = sheetflow_ok(&[
        "check",
        path,
        "--set",
        "time.end=0.2",
        "--set",
        "fluid.turbulence=vreman",
    ]);
    assert!(stdout.contains("end = 0.2"), "{stdout}");
    assert!(stdout.contains("turbulence = \"vreman\""), "{stdout}");
    for (assignment, expected) in [
        ("fluid.viscosity=-1", "fluid.viscosity = -1"),
        ("time.ende=3", "unknown field `ende`"),
        ("fluid.turbulence=k_omega", "unknown variant `k_omega`"),
        ("time.end", "expected key.path=value"),
        ("time.end.x=1", "`end` is a value, not a table"),
    ] {
        let output = sheetflow(&["check", path, "--set", assignment]);
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert!(!output.status.success(), "--set {assignment} accepted");
        assert!(
            stderr.contains(expected),
            "--set {assignment}: expected `{expected}` in {stderr}"
        );
    }
}

#[test]
fn check_prints_derived_numbers() {
    let directory = common::scratch("cli", "check");
    let path = good()
        .without("forcing.acceleration")
        .set("forcing.kind", "sinusoidal")
        .set("forcing.amplitude", 0.5)
        .set("forcing.period", 5.0)
        .set("fluid.initial_velocity", "free_stream")
        .write(&directory);
    let stdout = sheetflow_ok(&["check", path.to_str().unwrap()]);
    for expected in [
        "cell size (m)",
        "time step",
        "viscous limit",
        "Reynolds number",
        "Stokes layer",
        "phase = 0.0",
        "7 2 2",
    ] {
        assert!(
            stdout.contains(expected),
            "`{expected}` missing from:\n{stdout}"
        );
    }
}

/// `output.every_steps`: the series and the profiles every N fluid steps (here every 3 of the
/// 10), on their own schedule beside the VTK frames' simulated-time one.
#[test]
fn series_and_profiles_follow_a_step_schedule() {
    let directory = common::scratch("cli", "steps");
    let path = good()
        .without("output.every")
        .set("output.every_steps", 3)
        .set("output.vtk_every", 0.025)
        .write(&directory);
    let out = directory.join("out");
    sheetflow_ok(&[
        "run",
        path.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    let steps = common::SeriesTable::read(&out.join("series.csv")).column("step");
    assert_eq!(steps, vec![0.0, 3.0, 6.0, 9.0]);
    let frames = std::fs::read_dir(out.join("vtk"))
        .unwrap()
        .filter(|entry| {
            let name = entry.as_ref().unwrap().file_name();
            name.to_string_lossy().ends_with(".vti")
        })
        .count();
    assert_eq!(frames, 3, "VTK frames at t = 0, 0.025 and 0.05 s");
    std::fs::remove_dir_all(&directory).unwrap();
}

#[test]
fn run_writes_the_output_directory_and_the_resolved_case_reruns() {
    let directory = common::scratch("cli", "run");
    let path = good().write(&directory);
    let out = directory.join("out");
    let output = sheetflow(&[
        "run",
        path.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    // series.csv: header and one row per output time (t = 0, 0.01, ..., 0.05).
    let series = std::fs::read_to_string(out.join("series.csv")).unwrap();
    let mut lines = series.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(header[0], "time");
    for column in [
        "u_mean",
        "max_divergence",
        "kinetic_energy",
        "convergence_rate",
        "wall_time",
    ] {
        assert!(header.contains(&column), "{column} missing from {header:?}");
    }
    let times: Vec<f64> = lines
        .map(|line| line.split(',').next().unwrap().parse().unwrap())
        .collect();
    assert_eq!(times.len(), 6, "{series}");
    assert!((times[5] - 0.05).abs() < 1e-12);
    // profiles.nc: read back with an independent NetCDF-3 reader.
    let mut file = netcdf3::FileReader::open(out.join("profiles.nc")).unwrap();
    let z = file.read_var_f64("z").unwrap();
    assert_eq!(z.len(), 8);
    assert!((z[0] - 0.000625).abs() < 1e-15);
    let u = file.read_var_f64("u").unwrap();
    assert_eq!(u.len(), 6 * 8);
    assert!(u[5 * 8 + 4] > 0.0, "the body force accelerates the flow");
    let data_set = file.data_set();
    let units = data_set.get_var_attr_as_string("u", "units").unwrap();
    assert_eq!(units, "m s-1");
    for name in ["p", "c", "time"] {
        assert!(data_set.get_var(name).is_some(), "{name} missing");
    }
    // VTK files and the collection.
    let pvd = std::fs::read_to_string(out.join("vtk/fluid.pvd")).unwrap();
    assert_eq!(pvd.matches("<DataSet").count(), 6, "{pvd}");
    assert!(out.join("vtk/fluid_000005.vti").exists());
    // A fluid-only run ends with its summary (the flow regime) and, when asked, its plots.
    let summary = std::fs::read_to_string(out.join("summary.json")).unwrap();
    assert!(summary.contains("\"friction_reynolds\""), "{summary}");
    assert!(out.join("summary.md").exists());
    let with_plots = directory.join("with_plots");
    sheetflow_ok(&[
        "run",
        path.to_str().unwrap(),
        "--set",
        "output.writers=[\"series\", \"profiles\", \"plots\"]",
        "--out",
        with_plots.to_str().unwrap(),
    ]);
    for plot in ["mean_flow.png", "velocity.png"] {
        assert!(with_plots.join("plots").join(plot).exists(), "{plot}");
    }
    // The resolved case runs as it is.
    let resolved = out.join("case.toml");
    let again = sheetflow(&["check", resolved.to_str().unwrap()]);
    assert!(
        again.status.success(),
        "{}",
        String::from_utf8_lossy(&again.stderr)
    );
    // No temporary file is left behind.
    let leftovers: Vec<_> = std::fs::read_dir(&out)
        .unwrap()
        .filter_map(|entry| entry.ok())
        .filter(|entry| entry.file_name().to_string_lossy().ends_with(".tmp"))
        .collect();
    assert!(leftovers.is_empty());
}

/// Every ready case in `cases/` is valid: `sheetflow check` accepts it.
#[test]
fn every_ready_case_passes_check() {
    let directory = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("cases");
    let mut checked = 0;
    for entry in std::fs::read_dir(&directory).unwrap() {
        let path = entry.unwrap().path();
        if path
            .extension()
            .is_some_and(|extension| extension == "toml")
        {
            let output = common::sheetflow(&["check", path.to_str().unwrap()]);
            assert!(
                output.status.success(),
                "{}: {}",
                path.display(),
                String::from_utf8_lossy(&output.stderr)
            );
            checked += 1;
        }
    }
    assert!(checked >= 9, "only {checked} cases found");
}

#[test]
fn formula_prints_values_tables_and_clear_errors() {
    let stdout = sheetflow_ok(&["formula", "meyer_peter_muller", "--theta", "1"]);
    assert!(stdout.contains("theta=1 phi=7.442680e0"), "{stdout}");
    let table = sheetflow_ok(&[
        "formula",
        "ribberink",
        "--theta",
        "0.02:1.5:5",
        "--theta_cr",
        "0.05",
    ]);
    let lines: Vec<&str> = table.lines().collect();
    assert_eq!(lines.len(), 5, "{table}");
    assert!(lines[0].contains("theta=0.02") && lines[0].contains("phi=0.000000e0"));
    assert!(lines[4].contains("theta=1.5"));
    let listing = sheetflow_ok(&["formula", "list"]);
    assert!(listing.contains("dibajnia_watanabe") && listing.contains("phase_lag"));
    // One formula's keys with their defaults.
    let help = sheetflow_ok(&["formula", "swart", "--help"]);
    assert!(
        help.contains("--ks <VALUE>") && help.contains("default 0.001"),
        "{help}"
    );
    for (arguments, expected) in [
        (
            vec!["formula", "stokes_drag"],
            "unknown formula `stokes_drag`",
        ),
        (
            vec!["formula", "wilson", "--thet", "1"],
            "wilson: unexpected argument '--thet' found",
        ),
        (
            vec!["formula", "wilson", "--theta"],
            "a value is required for '--theta <VALUE>'",
        ),
        (
            vec!["formula", "wilson", "--theta", "abc"],
            "`abc` is not a finite number",
        ),
        (
            vec!["formula", "wilson", "--theta", "0:1:1"],
            "must be 2 to 10000",
        ),
        (
            vec!["formula", "swart", "--ks", "-1"],
            "--ks = -1: must be positive",
        ),
        (
            vec!["formula", "wilson", "--rho_s", "900"],
            "--rho_s must exceed --rho",
        ),
    ] {
        let output = sheetflow(&arguments);
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert!(!output.status.success(), "{arguments:?} accepted");
        assert!(
            stderr.contains(expected),
            "{arguments:?}: expected `{expected}` in {stderr}"
        );
    }
}

/// `series.csv` without its `wall_time` column (the one value two runs of a case differ in).
fn series_without_wall_time(directory: &std::path::Path) -> Vec<Vec<String>> {
    let text = std::fs::read_to_string(directory.join("series.csv")).unwrap();
    let rows: Vec<Vec<String>> = text
        .lines()
        .map(|line| line.split(',').map(String::from).collect())
        .collect();
    let wall = rows[0].iter().position(|name| name == "wall_time").unwrap();
    rows.into_iter()
        .map(|mut row| {
            row.remove(wall);
            row
        })
        .collect()
}

/// A program that drives a run through the library alone (`Simulation::prepare`, `start`,
/// `run`, as a script or a Python binding would) writes what `sheetflow run` writes, and the
/// prepared directory is protected as the command line's is: a second fresh run into it is
/// refused.
#[test]
fn a_run_driven_through_the_library_writes_what_the_command_line_writes() {
    use sheetflow::simulation::Simulation;
    let directory = common::scratch("cli", "library_run");
    let path = good().write(&directory);
    let by_command = directory.join("by_command");
    sheetflow_ok(&[
        "run",
        path.to_str().unwrap(),
        "--out",
        by_command.to_str().unwrap(),
    ]);
    let by_library = directory.join("by_library");
    let loaded = sheetflow::case::load(&path, &[]).unwrap();
    {
        let mut prepared = Simulation::prepare(&loaded, &by_library, None, false, &[]).unwrap();
        prepared.simulation.start(None).unwrap();
        let summary = prepared.simulation.run(&mut |_| {}).unwrap();
        assert_eq!(summary.steps, 10);
    }
    assert_eq!(
        series_without_wall_time(&by_library),
        series_without_wall_time(&by_command)
    );
    for file in ["profiles.nc", "case.toml", "vtk/fluid_000005.vti"] {
        assert_eq!(
            std::fs::read(by_library.join(file)).unwrap(),
            std::fs::read(by_command.join(file)).unwrap(),
            "{file}"
        );
    }
    let Err(refused) = Simulation::prepare(&loaded, &by_library, None, false, &[]) else {
        panic!("a second fresh run into a directory that holds a run was let in");
    };
    assert!(refused.contains("--overwrite"), "{refused}");
}
