//! Particle cases through the command line: settling stage, particle files, outputs, and
//! malformed particle input.

mod common;

use common::{TestCase, sheetflow, sheetflow_ok, write_case};

/// 150 grains of 0.5 mm on a lattice in a 5 x 5 mm box, settled, then run briefly.
fn settling() -> TestCase {
    TestCase::periodic_box([0.005, 0.005, 0.008], [5, 5, 8], "no_slip", "free_slip")
        .set("particles.diameter", 5.0e-4)
        .set("particles.count", 150)
        .set("particles.packing", "lattice")
        .set("particles.rough_bed", "hexagonal")
        .set("contact.normal_stiffness", 5000.0)
        .set("contact.restitution", 0.9)
        .set("contact.tangential_restitution", 0.9)
        .set("contact.friction", 0.4)
        .set("settle.damping", 200.0)
        .set("settle.tolerance", 1e-2)
        .set("settle.min_time", 0.01)
        .set("settle.max_time", 0.1)
        .set("time.end", 0.002)
        .set("time.dem_dt", "auto")
        .set("output.every", 0.001)
        .set("output.writers", vec!["series", "vtk"])
}

/// The settling case without grains and their contacts: the box and time only.
fn no_grains() -> TestCase {
    settling()
        .without("particles")
        .without("contact")
        .without("settle")
}

#[test]
fn a_settling_case_writes_a_reusable_bed_and_particle_outputs() {
    let directory = common::scratch("particles", "settle");
    let path = settling().write(&directory);
    let out = directory.join("out");
    let output = sheetflow(&[
        "run",
        path.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(output.status.success(), "{stderr}");
    assert!(stderr.contains("settle: settled"), "{stderr}");
    let bed = std::fs::read_to_string(out.join("settled_bed.csv")).unwrap();
    let particles = sheetflow::particles::bed::read_particle_file(&bed).unwrap();
    let fixed = particles.fixed.iter().filter(|f| **f).count();
    assert_eq!(particles.len() - fixed, 150);
    assert!(fixed > 50, "a hexagonal rough layer of {fixed} grains");
    // Settled: every mobile grain rests above the fixed layer, none left hanging high up.
    for i in 0..particles.len() {
        assert!(
            particles.position[i][2] < 0.004,
            "grain {} at {:?}",
            particles.id[i],
            particles.position[i]
        );
    }
    assert!(out.join("particles_final.csv").exists());
    let pvd = std::fs::read_to_string(out.join("vtk/particles.pvd")).unwrap();
    assert_eq!(pvd.matches("<DataSet").count(), 3, "{pvd}");
    let vtu = std::fs::read(out.join("vtk/particles_000002.vtu")).unwrap();
    let head = String::from_utf8_lossy(&vtu[..vtu.len().min(2000)]);
    for name in [
        "\"id\"",
        "\"diameter\"",
        "\"velocity\"",
        "\"angular_velocity\"",
        "\"fixed\"",
        "NumberOfPoints",
    ] {
        assert!(head.contains(name), "{name} missing from the particle file");
    }
    let series = std::fs::read_to_string(out.join("series.csv")).unwrap();
    let header = series.lines().next().unwrap();
    for column in [
        "particle_ke",
        "max_overlap",
        "contacts",
        "coordination_number",
    ] {
        assert!(header.contains(column), "{column} missing from {header}");
    }
    // A later case starts from the settled bed.
    let restart = directory.join("restart");
    std::fs::create_dir_all(&restart).unwrap();
    std::fs::copy(out.join("settled_bed.csv"), restart.join("bed.csv")).unwrap();
    let path = settling()
        .without("particles.count")
        .without("particles.packing")
        .without("particles.rough_bed")
        .set("particles.file", "bed.csv")
        .without("settle")
        .write(&restart);
    let stdout = sheetflow_ok(&["check", path.to_str().unwrap()]);
    assert!(
        stdout.contains(&format!(
            "particles        = {} (150 mobile, {fixed} fixed)",
            150 + fixed
        )),
        "{stdout}"
    );
    for expected in [
        "contact time",
        "DEM step",
        "DEM sub-steps",
        "expected overlap",
    ] {
        assert!(stdout.contains(expected), "{expected} missing:\n{stdout}");
    }
}

#[test]
fn malformed_particle_input_fails_with_a_clear_message() {
    let directory = common::scratch("particles", "bad");
    std::fs::write(directory.join("short.csv"), "id,x,y,z\n1,0,0,0\n").unwrap();
    let header = sheetflow::particles::bed::PARTICLE_FILE_HEADER;
    std::fs::write(
        directory.join("nan.csv"),
        format!("{header}\n1,0.001,0.001,NaN,5e-4,2650,0,0,0,0,0,0,0\n"),
    )
    .unwrap();
    std::fs::write(
        directory.join("twice.csv"),
        format!("{header}\n1,0.001,0.001,0.001,5e-4,2650,0,0,0,0,0,0,0\n1,0.002,0.001,0.001,5e-4,2650,0,0,0,0,0,0,0\n"),
    )
    .unwrap();
    let from_file = |name: &str| {
        settling()
            .without("particles.count")
            .without("particles.packing")
            .set("particles.file", name)
            .text()
    };
    let cases: Vec<(&str, String, &str)> = vec![
        (
            "two sizes",
            settling()
                .set_toml(
                    "particles.size_distribution",
                    "{ log_normal = { d50 = 5e-4, sigma_g = 1.2 } }",
                )
                .text(),
            "exclude each other",
        ),
        (
            "no size",
            settling().without("particles.diameter").text(),
            "needs a diameter or a size_distribution",
        ),
        (
            "count and file",
            settling().set("particles.file", "bed.csv").text(),
            "particles.count and particles.file",
        ),
        ("file header", from_file("short.csv"), "expected the header"),
        (
            "file NaN",
            from_file("nan.csv"),
            "z = `NaN` is not a finite number",
        ),
        (
            "file duplicate id",
            from_file("twice.csv"),
            "id 1 appears twice",
        ),
        ("file missing", from_file("absent.csv"), "cannot read"),
        (
            "hertz without modulus",
            settling()
                .without("contact.normal_stiffness")
                .set("contact.law", "hertz_mindlin")
                .text(),
            "needs contact.young_modulus",
        ),
        (
            "linear with modulus",
            settling().set("contact.young_modulus", 1e9).text(),
            "contact.young_modulus does not apply to contact.law = \"linear\" (it is read by \
             \"hertz_mindlin\")",
        ),
        (
            "a law not registered",
            settling().set("contact.law", "hooke").text(),
            "contact.law = \"hooke\" is not a contact law: one of \"linear\", \
             \"hertz_mindlin\", \"linear_rolling\"",
        ),
        (
            "rolling law without its coefficient",
            settling().set("contact.law", "linear_rolling").text(),
            "needs contact.rolling_friction",
        ),
        (
            "rolling coefficient out of range",
            settling()
                .set("contact.law", "linear_rolling")
                .set("contact.rolling_friction", 2.0)
                .text(),
            "contact.rolling_friction = 2",
        ),
        (
            "rolling coefficient on the linear law",
            settling().set("contact.rolling_friction", 0.1).text(),
            "contact.rolling_friction does not apply to contact.law = \"linear\"",
        ),
        (
            "restitution",
            settling().set("contact.restitution", 1.5).text(),
            "contact.restitution = 1.5",
        ),
        (
            "dem step",
            settling().set("time.dem_dt", 1e-4).text(),
            "too large for this contact law",
        ),
        (
            "settle without particles",
            no_grains().section("settle").text(),
            "there is no [particles] table",
        ),
        (
            "walled x",
            settling().set("boundaries.x", "free_slip").text(),
            "needs boundaries.x = \"periodic\"",
        ),
        (
            "narrow box",
            settling()
                .set("domain.size", vec![0.005, 0.001, 0.008])
                .text(),
            "less than three of the largest grains",
        ),
        (
            "insertion range",
            settling()
                .set("particles.insert_between", vec![0.002, 0.001])
                .text(),
            "particles.insert_between",
        ),
        (
            "unknown key",
            settling().set("particles.roughness", 2).text(),
            "unknown field `roughness`",
        ),
        (
            "unknown rough bed",
            settling().set("particles.rough_bed", "square").text(),
            "unknown variant `square`",
        ),
        (
            "unknown drag law",
            settling().set("coupling.drag", "stokes").text(),
            "unknown variant `stokes`",
        ),
        (
            "coupling without particles",
            no_grains().section("coupling").text(),
            "[coupling] is given but there is no [particles] table",
        ),
        (
            "minimum porosity",
            settling().set("coupling.min_porosity", 0.95).text(),
            "coupling.min_porosity = 0.95 is out of range",
        ),
        (
            "kernel too wide",
            settling()
                .section("coupling")
                .set("domain.cells", vec![50, 50, 80])
                .text(),
            "at most 3 cells are supported",
        ),
        (
            "inflow needs an outlet",
            settling()
                .set_toml("boundaries.bottom", "{ inflow = 0.01 }")
                .text(),
            "needs boundaries.top = \"pressure\"",
        ),
        (
            "lubrication beyond the skin",
            settling()
                .set("coupling.lubrication", true)
                .set("coupling.lubrication_max_gap", 0.5)
                .text(),
            "coupling.lubrication_max_gap = 0.5 is out of range: allowed (0, 0.1]",
        ),
        (
            "unknown coupling key",
            settling().set("coupling.substeps", 10).text(),
            "unknown field `substeps`",
        ),
        (
            "stratification without a mixing length",
            settling().set("fluid.stratification_damping", true).text(),
            "fluid.stratification_damping = true damps the mixing length: it needs fluid.turbulence = \"mixing_length\"",
        ),
        (
            "stratification without grains",
            no_grains()
                .set("fluid.turbulence", "mixing_length")
                .set("fluid.stratification_damping", true)
                .text(),
            "fluid.stratification_damping = true needs grains coupled to the fluid",
        ),
    ];
    for (what, text, expected) in &cases {
        let path = write_case(&directory, text);
        let output = sheetflow(&["check", path.to_str().unwrap()]);
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert!(!output.status.success(), "{what}: accepted");
        assert_ne!(
            output.status.code(),
            Some(101),
            "{what}: panicked: {stderr}"
        );
        assert!(
            stderr.contains(expected),
            "{what}: expected `{expected}` in:\n{stderr}"
        );
    }
}

/// A case with the rolling-resistance law runs, and its resolved case names the law and its
/// coefficient.
#[test]
fn a_case_with_rolling_friction_runs() {
    let directory = common::scratch("particles", "rolling");
    let path = settling()
        .set("contact.law", "linear_rolling")
        .set("contact.rolling_friction", 0.1)
        .write(&directory);
    let out = directory.join("out");
    common::sheetflow_ok(&[
        "run",
        path.to_str().unwrap(),
        "--set",
        "time.end=0.001",
        "--out",
        out.to_str().unwrap(),
    ]);
    let resolved = std::fs::read_to_string(out.join("case.toml")).unwrap();
    assert!(resolved.contains("law = \"linear_rolling\""), "{resolved}");
    assert!(resolved.contains("rolling_friction = 0.1"), "{resolved}");
    std::fs::remove_dir_all(&directory).unwrap();
}

/// `check --ranks N` prints the slabs, the halo and each rank's grains: the owned counts add up
/// to the case's grains and every rank of a periodic box has two peers.
#[test]
fn check_prints_the_decomposition_over_ranks() {
    let stdout = sheetflow_ok(&["check", "cases/small/steady_sheetflow.toml", "--ranks", "4"]);
    assert!(
        stdout.contains("decomposition    = 4 slab(s) along x"),
        "{stdout}"
    );
    assert!(stdout.contains("halo             = "), "{stdout}");
    let total: usize = stdout
        .lines()
        .filter(|line| line.starts_with("particles        = "))
        .map(|line| {
            line[19..]
                .split(' ')
                .next()
                .unwrap()
                .parse::<usize>()
                .unwrap()
        })
        .sum();
    let owned: usize = stdout
        .lines()
        .filter(|line| line.starts_with("rank "))
        .map(|line| {
            assert!(
                line.ends_with("peers [0, 2]") || line.ends_with("peers [1, 3]"),
                "{line}"
            );
            let after = line.split("= ").nth(1).unwrap();
            after.split(' ').next().unwrap().parse::<usize>().unwrap()
        })
        .sum();
    assert_eq!(owned, total, "{stdout}");
}

/// `check --ranks 2` says whether the fluid is cut with the grains: not on the small steady
/// case's 3 cells along x, on 4, and never along y (`--slabs y` cuts the grains along y).
#[test]
fn check_prints_whether_the_fluid_is_cut_into_slabs() {
    let case = "cases/small/steady_sheetflow.toml";
    let three = sheetflow_ok(&["check", case, "--ranks", "2"]);
    assert!(
        three.contains("fluid slabs      = none, the fluid is whole on every rank: its 3 cells"),
        "{three}"
    );
    let four = sheetflow_ok(&[
        "check",
        case,
        "--ranks",
        "2",
        "--set",
        "domain.cells=[4, 2, 6]",
    ]);
    assert!(
        four.contains("rank 0: cells 0..2, y modes 0..1; rank 1: cells 2..4, y modes 1..2"),
        "{four}"
    );
    let along_y = sheetflow_ok(&["check", case, "--ranks", "2", "--slabs", "y"]);
    assert!(
        along_y.contains("decomposition    = 2 slab(s) along y"),
        "{along_y}"
    );
    assert!(along_y.contains("cut along x only"), "{along_y}");
}
