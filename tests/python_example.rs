//! The Python example `scripts/read_outputs.py` reads a run directory with pandas and xarray
//! as docs/outputs.md documents it, and the analysis scripts read what the program writes. Skipped, with a message, where python3 or its packages are
//! missing (`python3 -m pip install pandas xarray scipy`), and failed there where
//! `SHEETFLOW_REQUIRE` names `python` (`.ci/run` does once it has installed them).

mod common;

use std::path::Path;
use std::process::Command;

fn python_with_packages() -> bool {
    Command::new("python3")
        .args(["-c", "import pandas, xarray, scipy"])
        .output()
        .is_ok_and(|output| output.status.success())
}

#[test]
fn the_python_example_reads_a_sheet_flow_run() {
    if !common::available(
        "python",
        python_with_packages(),
        "python3 -m pip install pandas xarray scipy",
    ) {
        return;
    }
    let directory = common::scratch("python", "oscillatory");
    let case = Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/small/oscillatory_sheetflow.toml");
    common::sheetflow_ok(&[
        "run",
        case.to_str().unwrap(),
        "--out",
        directory.to_str().unwrap(),
    ]);
    let stdout = run_script("read_outputs.py", &[directory.as_os_str()]);
    // What the script read must be what the files hold.
    let rows = |file: &str| {
        std::fs::read_to_string(directory.join(file))
            .unwrap()
            .lines()
            .count()
            - 1
    };
    assert!(
        stdout.contains(&format!("series.csv: {} rows", rows("series.csv"))),
        "{stdout}"
    );
    let periods = rows("periods.csv");
    assert!(periods > 0);
    assert_eq!(stdout.matches("net q_s").count(), periods, "{stdout}");
    for needle in [
        "mean q_s over the second half",
        "largest solid fraction",
        "profiles.nc: ",
    ] {
        assert!(stdout.contains(needle), "{needle} missing: {stdout}");
    }
    the_granular_stress_script_reads_the_run(&directory);
    std::fs::remove_dir_all(&directory).unwrap();
}

/// `scripts/granular_stress.py` on the same run: its crest is the phase bin of the top layer's
/// largest velocity in `phase_averages.nc`, and the contact shear stress it gives at the crest's
/// still bed is the file's at that height.
fn the_granular_stress_script_reads_the_run(directory: &Path) {
    let stdout = run_script("granular_stress.py", &[directory.as_os_str()]);
    let mut file = netcdf3::FileReader::open(directory.join("phase_averages.nc")).unwrap();
    let z = file.read_var_f64("z").unwrap();
    let velocity = file.read_var_f64("u").unwrap();
    let shear = file.read_var_f64("contact_shear_stress").unwrap();
    let layers = z.len();
    let bins = velocity.len() / layers;
    let top = |bin: usize| velocity[bin * layers + layers - 1];
    let crest = (0..bins)
        .max_by(|&a, &b| top(a).total_cmp(&top(b)))
        .unwrap();
    assert!(
        stdout.contains(&format!("crest in phase bin {crest} ")),
        "crest {crest}: {stdout}"
    );
    let line = stdout
        .lines()
        .find(|line| line.contains("crest still bed"))
        .expect("a crest still-bed line");
    let number_after = |label: &str| -> f64 {
        let rest = &line[line.find(label).unwrap() + label.len()..];
        rest.split_whitespace().next().unwrap().parse().unwrap()
    };
    let (level, stress) = (number_after("z_b = "), number_after("tau_c = "));
    let layer = (0..layers)
        .min_by(|&a, &b| {
            (z[a] * 1e3 - level)
                .abs()
                .total_cmp(&(z[b] * 1e3 - level).abs())
        })
        .unwrap();
    assert!((z[layer] * 1e3 - level).abs() < 1e-3, "{line}");
    assert!(
        (shear[crest * layers + layer] - stress).abs() < 1e-3,
        "{line}: the file has {}",
        shear[crest * layers + layer]
    );
}

/// `scripts/sheet_depth.py` sets a run's crest erosion depth and sheet thickness (the mean of
/// the compared periods' levels in `validation.json`) beside Dohmen-Janssen et al.'s (2001) fits, d_c = 4.5
/// theta_w D50 and delta_s = 13 theta_w D50 for 0.21 mm sand. For E2 its wave Shields number
/// (Swart's friction factor at k_s = D50) lies within 2 % of the source's tabulated 2.02, and
/// its line carries the ratios of period notes with known depths.
#[test]
fn the_sheet_depth_script_sets_a_run_beside_the_erosion_fits() {
    let data = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared");
    let table = data.join(
        "validation/dohmen-janssen-2001-erosion-depth/dohmen-janssen2001_table2_conditions_erosion_depth.csv",
    );
    if !common::available("python", python3_present(), "python3")
        || !common::available(
            "data",
            table.is_file(),
            "the measured data files below ../shared",
        )
    {
        return;
    }
    let run = common::scratch("python", "sheet_depth").join("e2_quick");
    std::fs::create_dir_all(&run).unwrap();
    let period = |n: u32, erosion: f64, sheet: f64| {
        format!(
            "\"period {n}: erosion depth {erosion:.2} mm at the crest, 0.50 mm at the trough; \
             delta_s {sheet:.2} mm at the crest, 3.00 mm at the trough; bed Shields number 2.00 \
             at the crest, -1.50 at the trough\""
        )
    };
    std::fs::write(
        run.join("validation.json"),
        format!(
            "{{\"name\": \"e2_quick\", \"notes\": [{}, {}, \"bed levels: grains moving faster than 1 cm/s\"]}}",
            period(1, 2.0, 5.0),
            period(2, 2.2, 6.0)
        ),
    )
    .unwrap();
    let stdout = run_script(
        "sheet_depth.py",
        &["--data".as_ref(), data.as_os_str(), run.as_os_str()],
    );
    // E2: D50 0.21 mm, T 7.2 s, u_a 1.47 m/s.
    let (d50, period, velocity) = (0.21e-3_f64, 7.2_f64, 1.47_f64);
    let excursion = velocity * period / std::f64::consts::TAU;
    let friction = (5.213 * (d50 / excursion).powf(0.194) - 5.977).exp();
    let theta = friction * velocity * velocity / (2.0 * 1.65 * 9.81 * d50);
    assert!((theta / 2.02 - 1.0).abs() < 0.02, "theta_w {theta}");
    let (erosion_fit, sheet_fit) = (4.5 * theta * d50 * 1e3, 13.0 * theta * d50 * 1e3);
    let expected = format!(
        "E2 | 0.210 | {theta:.3} | 2 | 2.10 / {erosion_fit:.2} ({:.2}) | 5.50 / {sheet_fit:.2} ({:.2})",
        2.1 / erosion_fit,
        5.5 / sheet_fit
    );
    assert!(stdout.contains(&expected), "`{expected}` not in:\n{stdout}");
    std::fs::remove_dir_all(run.parent().unwrap()).unwrap();
}

/// Run `scripts/NAME` with `args` under python3, expect success and return its output.
fn run_script(name: &str, args: &[&std::ffi::OsStr]) -> String {
    let script = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scripts")
        .join(name);
    let output = Command::new("python3")
        .arg(&script)
        .args(args)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&output.stdout).into_owned();
    assert!(
        output.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&output.stderr)
    );
    println!("{stdout}");
    stdout
}

fn python3_present() -> bool {
    Command::new("python3")
        .arg("--version")
        .output()
        .is_ok_and(|output| output.status.success())
}
