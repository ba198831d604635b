//! The Python example `scripts/read_outputs.py` reads a run directory with pandas and xarray
//! as docs/outputs.md documents it. Skipped, with a message, where python3 or its packages are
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
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("scripts/read_outputs.py");
    let output = Command::new("python3")
        .arg(&script)
        .arg(&directory)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert!(
        output.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&output.stderr)
    );
    println!("{stdout}");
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
    std::fs::remove_dir_all(&directory).unwrap();
}
