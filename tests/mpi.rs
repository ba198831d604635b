//! The decomposed DEM on real MPI ranks (cargo feature `mpi`; `scripts/install-mpi.sh`):
//! `sheetflow bench ranks` on 1 process and under `mpirun -np 2` and `-np 4` (oversubscribed
//! on a 2-core machine) shears the 2 x 10^4-grain peer bed for 300 steps and writes every
//! grain's position; all three must agree within 1e-10 D (the bound of `tests/decomposition.rs`,
//! which explains it). Without `mpirun` on the PATH the test says so and is skipped, or fails
//! where `SHEETFLOW_REQUIRE` names `mpi` (as `.ci/run` does after installing OpenMPI).
#![cfg(feature = "mpi")]

mod common;

use std::path::Path;
use std::process::Command;

/// Whether `mpirun` is on the PATH (see `common::available`).
fn have_mpirun() -> bool {
    let present = Command::new("mpirun").arg("--version").output().is_ok();
    common::available("mpi", present, "scripts/install-mpi.sh installs OpenMPI")
}

/// Rows `id,x,y,z,...` of a CSV file with a header, sorted by id.
fn positions(path: &Path) -> Vec<(u64, [f64; 3])> {
    let text = std::fs::read_to_string(path).expect("the positions file exists");
    let mut grains: Vec<(u64, [f64; 3])> = text
        .lines()
        .skip(1)
        .filter(|line| !line.starts_with('#'))
        .map(|line| {
            let fields: Vec<&str> = line.split(',').collect();
            let value = |k: usize| fields[k].parse::<f64>().expect("a number");
            (
                fields[0].parse().expect("an id"),
                [value(1), value(2), value(3)],
            )
        })
        .collect();
    grains.sort_by_key(|grain| grain.0);
    grains
}

/// The grains of a run's `particles_final.csv`, by id.
fn final_positions(directory: &Path) -> Vec<(u64, [f64; 3])> {
    positions(&directory.join("particles_final.csv"))
}

/// The largest distance between the same grain in two lists sorted by id, in `diameter`s.
fn largest_separation(a: &[(u64, [f64; 3])], b: &[(u64, [f64; 3])], diameter: f64) -> f64 {
    assert_eq!(a.len(), b.len(), "the runs keep every grain");
    a.iter()
        .zip(b)
        .map(|((id, p), (other, q))| {
            assert_eq!(id, other);
            (0..3).map(|k| (p[k] - q[k]).powi(2)).sum::<f64>().sqrt() / diameter
        })
        .fold(0.0, f64::max)
}

/// `sheetflow ARGUMENTS` as one process (`ranks` None) or under `mpirun -np RANKS`; it must
/// succeed. Returns its standard output.
fn sheetflow(ranks: Option<usize>, arguments: &[&str]) -> String {
    let binary = env!("CARGO_BIN_EXE_sheetflow");
    let mut command = match ranks {
        None => Command::new(binary),
        Some(count) => {
            let mut command = Command::new("mpirun");
            command.args(["--oversubscribe", "-np", &count.to_string(), binary]);
            command
        }
    };
    let output = command
        .args(arguments)
        .env("OMPI_ALLOW_RUN_AS_ROOT", "1")
        .env("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1")
        .output()
        .expect("sheetflow starts");
    assert!(
        output.status.success(),
        "{ranks:?} ranks: {}",
        String::from_utf8_lossy(&output.stderr)
    );
    String::from_utf8_lossy(&output.stdout).into_owned()
}

fn bench_ranks(ranks: Option<usize>, out: &Path) {
    let out = out.to_str().expect("a UTF-8 path");
    let arguments = [
        "bench",
        "ranks",
        "--threads",
        "1",
        "--steps",
        "300",
        "--positions",
        out,
    ];
    print!("{}", sheetflow(ranks, &arguments));
}

fn sheetflow_run(ranks: Option<usize>, arguments: &[&str]) {
    let case = ["run", "cases/small/steady_sheetflow.toml", "--threads", "1"];
    sheetflow(ranks, &[&case[..], arguments].concat());
}

#[test]
fn a_sheared_bed_follows_the_same_trajectory_on_1_2_and_4_mpi_ranks() {
    if !have_mpirun() {
        return;
    }
    let directory = std::env::temp_dir().join(format!("sheetflow_mpi_{}", std::process::id()));
    std::fs::create_dir_all(&directory).expect("a scratch directory");
    let one = directory.join("one.csv");
    bench_ranks(None, &one);
    let expected = positions(&one);
    assert_eq!(expected.len(), 20_000);
    for ranks in [2, 4] {
        let path = directory.join(format!("ranks_{ranks}.csv"));
        bench_ranks(Some(ranks), &path);
        let largest = largest_separation(&positions(&path), &expected, 2e-4);
        println!("{ranks} MPI ranks: largest separation {largest:.2e} D");
        assert!(largest < 1e-10, "{ranks} ranks: {largest:e} D");
    }
    std::fs::remove_dir_all(&directory).ok();
}

/// `mpirun -np 2 sheetflow run` of the small steady case for 20 fluid steps writes the grains
/// of the one-process run within 1e-10 D; a run stopped half way on 2 ranks and continued from
/// its checkpoint on 2 and on 4 ranks ends where the run that went through ends.
#[test]
fn a_coupled_run_on_mpi_ranks_matches_one_process_and_restarts_on_any_rank_count() {
    // 3 cells along x: the fluid stays whole on every rank.
    check_coupled_run("whole", &[]);
}

/// The same on 4 cells along x, where the fluid is cut into the grains' slabs.
#[test]
fn a_coupled_run_with_the_fluid_on_slabs_matches_one_process_on_mpi_ranks() {
    check_coupled_run("slabs", &["--set", "domain.cells=[4, 2, 6]"]);
}

/// The same with the grains cut along y (`--slabs y`; the fluid stays whole).
#[test]
fn a_coupled_run_on_slabs_along_y_matches_one_process_on_mpi_ranks() {
    check_coupled_run("along_y", &["--slabs", "y"]);
}

fn check_coupled_run(name: &str, cells: &[&str]) {
    if !have_mpirun() {
        return;
    }
    let directory =
        std::env::temp_dir().join(format!("sheetflow_mpi_run_{name}_{}", std::process::id()));
    let out = |name: &str| directory.join(name).to_str().unwrap().to_string();
    let run = |ranks: Option<usize>, arguments: &[&str]| {
        sheetflow_run(ranks, &[arguments, cells].concat());
    };
    run(None, &["--out", &out("one"), "--set", "time.end=0.01"]);
    run(Some(2), &["--out", &out("two"), "--set", "time.end=0.01"]);
    let one = final_positions(&directory.join("one"));
    let separation = largest_separation(&final_positions(&directory.join("two")), &one, 5e-4);
    println!("2 MPI ranks against one process: {separation:.2e} D");
    assert!(separation < 1e-10, "{separation:e} D");
    for ranks in [2, 4] {
        let name = format!("restarted_{ranks}");
        run(Some(2), &["--out", &out(&name), "--set", "time.end=0.005"]);
        run(
            Some(ranks),
            &["--restart", &out(&name), "--set", "time.end=0.01"],
        );
        let separation = largest_separation(&final_positions(&directory.join(&name)), &one, 5e-4);
        println!("stopped on 2 ranks, continued on {ranks}: {separation:.2e} D");
        assert!(separation < 1e-10, "{ranks} ranks: {separation:e} D");
    }
    std::fs::remove_dir_all(&directory).ok();
}
