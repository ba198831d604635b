//! Every case under `cases/small/` (the minute-scale versions of the ready sheet-flow cases) runs
//! through the command line and writes its output files, and the files open: the series and
//! period tables parse, the NetCDF files read back, the VTK files are VTK XML, the PNG figures
//! decode.

mod common;

use common::sheetflow_ok;

fn check_outputs(case: &std::path::Path, out: &std::path::Path) {
    let name = case.display();
    let series = std::fs::read_to_string(out.join("series.csv")).unwrap();
    let rows: Vec<&str> = series.lines().collect();
    assert!(rows.len() > 2, "{name}: series.csv has {} rows", rows.len());
    let header: Vec<&str> = rows[0].split(',').collect();
    // The rates over an output interval (the momentum-balance stresses and the convergence
    // rate) have no interval yet at the first row; every other value is a number.
    let first_row_only = ["tau_column", "tau_bed", "theta", "convergence_rate"];
    for (number, row) in rows[1..].iter().enumerate() {
        for (column, value) in header.iter().zip(row.split(',')) {
            let value: f64 = value
                .parse()
                .unwrap_or_else(|_| panic!("{name}: `{value}` in series.csv"));
            let may_be_undefined = number == 0 && first_row_only.contains(column);
            assert!(
                value.is_finite() || may_be_undefined,
                "{name}: {column} = {value} in row {} of series.csv",
                number + 1
            );
        }
    }
    let mut profiles = netcdf3::FileReader::open(out.join("profiles.nc")).unwrap();
    for variable in [
        "u",
        "p",
        "c",
        "u_s",
        "flux",
        "temperature",
        "nu_t",
        "contact_shear_stress",
        "contact_normal_stress",
    ] {
        let values = profiles.read_var_f64(variable).unwrap();
        assert!(
            values.iter().all(|v| v.is_finite()),
            "{name}: {variable} not finite"
        );
    }
    let summary = std::fs::read_to_string(out.join("summary.md")).unwrap();
    assert!(summary.contains("**measured**"), "{name}: summary.md");
    assert!(out.join("summary.json").exists() && out.join("settled_bed.csv").exists());
    let text = std::fs::read_to_string(case).unwrap();
    if text.contains("kind = \"sinusoidal\"") || text.contains("kind = \"stokes2\"") {
        let periods = std::fs::read_to_string(out.join("periods.csv")).unwrap();
        assert!(
            periods.lines().count() >= 2,
            "{name}: periods.csv\n{periods}"
        );
        let lags = std::fs::read_to_string(out.join("phase_lags.csv")).unwrap();
        assert!(lags.starts_with("z,c_mean,c_lag_degrees"), "{name}: {lags}");
        let mut phases = netcdf3::FileReader::open(out.join("phase_averages.nc")).unwrap();
        assert!(!phases.read_var_f64("phase").unwrap().is_empty());
        assert!(
            phases
                .read_var_f64("c")
                .unwrap()
                .iter()
                .all(|v| v.is_finite())
        );
    }
    for figure in [
        "transport",
        "shields",
        "sheet_layer",
        "concentration",
        "velocity",
        "particles",
    ] {
        let path = out.join("plots").join(format!("{figure}.png"));
        let bytes =
            std::fs::read(&path).unwrap_or_else(|_| panic!("{name}: no {}", path.display()));
        let reader = png::Decoder::new(std::io::Cursor::new(bytes))
            .read_info()
            .unwrap();
        assert_eq!(
            (reader.info().width, reader.info().height),
            (
                sheetflow::output::plot::WIDTH,
                sheetflow::output::plot::HEIGHT
            ),
            "{name}: {figure}"
        );
    }
    let vtk = out.join("vtk");
    if vtk.exists() {
        for collection in ["fluid.pvd", "particles.pvd"] {
            let text = std::fs::read_to_string(vtk.join(collection)).unwrap();
            assert!(
                text.contains("<VTKFile") && text.contains("<Collection"),
                "{name}: {collection}"
            );
        }
        let first = std::fs::read(vtk.join("particles_000000.vtu")).unwrap();
        let head = String::from_utf8_lossy(&first[..first.len().min(400)]).into_owned();
        assert!(
            head.contains("<VTKFile") && head.contains("UnstructuredGrid"),
            "{name}: {head}"
        );
    }
}

#[test]
fn every_small_case_runs_and_writes_readable_outputs() {
    let directory = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/small");
    let mut cases: Vec<_> = std::fs::read_dir(&directory)
        .unwrap()
        .map(|entry| entry.unwrap().path())
        .filter(|path| {
            path.extension()
                .is_some_and(|extension| extension == "toml")
        })
        .collect();
    cases.sort();
    assert!(cases.len() >= 5, "{cases:?}");
    for case in &cases {
        let stem = case.file_stem().unwrap().to_string_lossy().into_owned();
        // Each small case has its full version with the same file name.
        assert!(
            directory
                .join("..")
                .join(case.file_name().unwrap())
                .exists(),
            "{stem}"
        );
        let out = common::scratch("small", &stem);
        sheetflow_ok(&[
            "run",
            case.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]);
        check_outputs(case, &out);
    }
}

/// Under the k–ε column closure `profiles.nc` carries the closure's state, k and epsilon, NaN
/// only at the start (before its first step), and its `nu_t` is theirs: C_mu k^2 / epsilon
/// (C_mu = 0.09), or less where the explicit stresses' stability bound holds it; and the
/// terms of its k budget.
#[test]
fn under_k_epsilon_the_profiles_carry_the_closure_state() {
    let case =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/small/steady_sheetflow.toml");
    let out = common::scratch("small", "k_epsilon_profiles");
    sheetflow_ok(&[
        "run",
        case.to_str().unwrap(),
        "--set",
        "fluid.turbulence=k_epsilon",
        "--set",
        "time.end=0.02",
        "--out",
        out.to_str().unwrap(),
    ]);
    let mut profiles = netcdf3::FileReader::open(out.join("profiles.nc")).unwrap();
    let layers = profiles.read_var_f64("z").unwrap().len();
    let [k, epsilon, nu_t] =
        ["k", "epsilon", "nu_t"].map(|name| profiles.read_var_f64(name).unwrap());
    assert!(k.len() >= 3 * layers, "{} values", k.len());
    assert!(
        k[..layers]
            .iter()
            .chain(&epsilon[..layers])
            .all(|v| v.is_nan())
    );
    let mut equal = 0;
    for n in layers..k.len() {
        assert!(
            k[n] > 0.0 && epsilon[n] > 0.0,
            "k {} epsilon {}",
            k[n],
            epsilon[n]
        );
        let closure = 0.09 * k[n] * k[n] / epsilon[n];
        assert!(
            nu_t[n] <= closure * (1.0 + 1e-12),
            "nu_t {} against {closure}",
            nu_t[n]
        );
        equal += usize::from((nu_t[n] / closure - 1.0).abs() < 1e-9);
    }
    assert!(
        2 * equal >= k.len() - layers,
        "{equal} of {} equal",
        k.len() - layers
    );
    // The k budget: NaN at the start like the state; then production and the drag damping are
    // sources and sinks of one sign, the buoyancy a sink, and the transport only moves k (its
    // column integral vanishes at every output).
    let [production, damping, buoyancy, transport] = [
        "k_production",
        "k_drag_damping",
        "k_buoyancy",
        "k_transport",
    ]
    .map(|name| profiles.read_var_f64(name).unwrap());
    assert!(transport[..layers].iter().all(|v| v.is_nan()));
    for n in layers..k.len() {
        assert!(production[n] >= 0.0 && damping[n] >= 0.0 && buoyancy[n] <= 0.0);
    }
    for row in transport[layers..].chunks(layers) {
        let integral: f64 = row.iter().sum();
        let scale: f64 = row.iter().map(|t| t.abs()).sum();
        assert!(integral.abs() <= 1e-9 * scale, "{integral} of {scale}");
    }
    assert!(damping[layers..].iter().any(|d| *d > 0.0));
}
