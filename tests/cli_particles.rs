//! Particle cases through the command line: settling stage, particle files, outputs, and
//! malformed particle input.

mod common;

use common::{sheetflow, sheetflow_ok, write_case};

/// 150 grains of 0.5 mm on a lattice in a 5 x 5 mm box, settled, then run briefly.
const SETTLING: &str = r#"
[domain]
size = [0.005, 0.005, 0.008]
cells = [5, 5, 8]

[boundaries]
x = "periodic"
y = "periodic"
bottom = "no_slip"
top = "free_slip"

[particles]
diameter = 5.0e-4
count = 150
packing = "lattice"
rough_bed = "hexagonal"

[contact]
normal_stiffness = 5000.0
restitution = 0.9
tangential_restitution = 0.9
friction = 0.4

[settle]
damping = 200.0
tolerance = 1e-2
min_time = 0.01
max_time = 0.1

[time]
end = 0.002
dem_dt = "auto"

[output]
every = 0.001
writers = ["series", "vtk"]
"#;

fn variant(from: &str, to: &str) -> String {
    assert!(SETTLING.contains(from), "{from} not in the case");
    SETTLING.replacen(from, to, 1)
}

#[test]
fn a_settling_case_writes_a_reusable_bed_and_particle_outputs() {
    let directory = common::scratch("particles", "settle");
    let path = write_case(&directory, SETTLING);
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
    let text = SETTLING
        .replace(
            "count = 150\npacking = \"lattice\"\nrough_bed = \"hexagonal\"",
            "file = \"bed.csv\"",
        )
        .replace(
            "[settle]\ndamping = 200.0\ntolerance = 1e-2\nmin_time = 0.01\nmax_time = 0.1\n",
            "",
        );
    let path = write_case(&restart, &text);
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
        variant(
            "count = 150\npacking = \"lattice\"",
            &format!("file = \"{name}\""),
        )
    };
    let cases: Vec<(&str, String, &str)> = vec![
        (
            "two sizes",
            variant(
                "diameter = 5.0e-4",
                "diameter = 5.0e-4\nsize_distribution = { log_normal = { d50 = 5e-4, sigma_g = 1.2 } }",
            ),
            "exclude each other",
        ),
        (
            "no size",
            variant("diameter = 5.0e-4\n", ""),
            "needs a diameter or a size_distribution",
        ),
        (
            "count and file",
            variant("count = 150", "count = 150\nfile = \"bed.csv\""),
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
            variant("normal_stiffness = 5000.0", "law = \"hertz_mindlin\""),
            "needs contact.young_modulus",
        ),
        (
            "linear with modulus",
            variant(
                "normal_stiffness = 5000.0",
                "normal_stiffness = 5000.0\nyoung_modulus = 1e9",
            ),
            "does not apply to contact.law = \"linear\"",
        ),
        (
            "rolling law without its coefficient",
            variant(
                "normal_stiffness = 5000.0",
                "normal_stiffness = 5000.0\nlaw = \"linear_rolling\"",
            ),
            "needs contact.rolling_friction",
        ),
        (
            "rolling coefficient out of range",
            variant(
                "normal_stiffness = 5000.0",
                "normal_stiffness = 5000.0\nlaw = \"linear_rolling\"\nrolling_friction = 2.0",
            ),
            "contact.rolling_friction = 2",
        ),
        (
            "rolling coefficient on the linear law",
            variant(
                "normal_stiffness = 5000.0",
                "normal_stiffness = 5000.0\nrolling_friction = 0.1",
            ),
            "contact.rolling_friction does not apply to contact.law = \"linear\"",
        ),
        (
            "restitution",
            variant("restitution = 0.9\n", "restitution = 1.5\n"),
            "contact.restitution = 1.5",
        ),
        (
            "dem step",
            variant("dem_dt = \"auto\"", "dem_dt = 1e-4"),
            "too large for this contact law",
        ),
        (
            "settle without particles",
            SETTLING.split("[particles]").next().unwrap().to_string()
                + "[settle]\n[time]\nend = 0.002\n",
            "there is no [particles] table",
        ),
        (
            "walled x",
            variant("x = \"periodic\"", "x = \"free_slip\""),
            "needs boundaries.x = \"periodic\"",
        ),
        (
            "narrow box",
            variant(
                "size = [0.005, 0.005, 0.008]",
                "size = [0.005, 0.001, 0.008]",
            ),
            "less than three of the largest grains",
        ),
        (
            "insertion range",
            variant(
                "packing = \"lattice\"",
                "packing = \"lattice\"\ninsert_between = [0.002, 0.001]",
            ),
            "particles.insert_between",
        ),
        (
            "unknown key",
            variant(
                "rough_bed = \"hexagonal\"",
                "rough_bed = \"hexagonal\"\nroughness = 2",
            ),
            "unknown field `roughness`",
        ),
        (
            "unknown rough bed",
            variant("rough_bed = \"hexagonal\"", "rough_bed = \"square\""),
            "unknown variant `square`",
        ),
        (
            "unknown drag law",
            variant("[time]", "[coupling]\ndrag = \"stokes\"\n[time]"),
            "unknown variant `stokes`",
        ),
        (
            "coupling without particles",
            SETTLING.split("[particles]").next().unwrap().to_string()
                + "[coupling]\n[time]\nend = 0.002\n",
            "[coupling] is given but there is no [particles] table",
        ),
        (
            "minimum porosity",
            variant("[time]", "[coupling]\nmin_porosity = 0.95\n[time]"),
            "coupling.min_porosity = 0.95 is out of range",
        ),
        (
            "kernel too wide",
            variant("[time]", "[coupling]\n[time]").replacen(
                "cells = [5, 5, 8]",
                "cells = [50, 50, 80]",
                1,
            ),
            "at most 3 cells are supported",
        ),
        (
            "inflow needs an outlet",
            variant("bottom = \"no_slip\"", "bottom = { inflow = 0.01 }"),
            "needs boundaries.top = \"pressure\"",
        ),
        (
            "lubrication beyond the skin",
            variant(
                "[time]",
                "[coupling]\nlubrication = true\nlubrication_max_gap = 0.5\n[time]",
            ),
            "coupling.lubrication_max_gap = 0.5 is out of range: allowed (0, 0.1]",
        ),
        (
            "unknown coupling key",
            variant("[time]", "[coupling]\nsubsteps = 10\n[time]"),
            "unknown field `substeps`",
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
    let text = variant(
        "normal_stiffness = 5000.0",
        "normal_stiffness = 5000.0\nlaw = \"linear_rolling\"\nrolling_friction = 0.1",
    );
    let path = common::write_case(&directory, &text);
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
