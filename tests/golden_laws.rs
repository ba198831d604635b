//! Golden values of the drag and contact laws, in the style of LAMMPS's
//! `unittest/force-styles`: each file in `tests/golden/` lists inputs and the values the laws
//! gave for them, and every law must reproduce them to 1e-12 (relative to the largest value of
//! the row). A change to a law that moves any value fails here; a deliberate change regenerates
//! the files with
//!
//! ```text
//! SHEETFLOW_REGENERATE_GOLDEN=1 cargo test --release --test golden_laws
//! ```
//!
//! and the diff of the files is reviewed with the change. Each file's header also carries one
//! value worked out by hand from the law's published formula, and the file's row for it must
//! match that hand value (checked here too), so the files are anchored outside the code.

use std::path::{Path, PathBuf};

use sheetflow::coupling::drag::{DragInput, DragModel};
use sheetflow::particles::contact::{
    ContactForce, ContactGeometry, ContactLaw, ContactModel, ContactParameters,
};

const TOLERANCE: f64 = 1e-12;

fn golden_path(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/golden")
        .join(name)
}

fn regenerate() -> bool {
    std::env::var_os("SHEETFLOW_REGENERATE_GOLDEN").is_some()
}

/// The header comment lines of a golden file (kept when it is regenerated).
fn header(text: &str) -> String {
    text.lines()
        .take_while(|line| line.starts_with('#') || line.trim().is_empty())
        .map(|line| format!("{line}\n"))
        .collect()
}

/// Compares `computed` rows with the file's, or rewrites the file when regenerating. A row is
/// a line of whitespace-separated numbers after its name; the first `inputs` numbers are inputs.
fn check_rows(name: &str, rows: &[(String, Vec<f64>)], inputs: usize) {
    let path = golden_path(name);
    let text = std::fs::read_to_string(&path).unwrap_or_default();
    if regenerate() {
        let mut out = header(&text);
        for (label, values) in rows {
            let numbers: Vec<String> = values.iter().map(|v| format!("{v:e}")).collect();
            out.push_str(&format!("{label} {}\n", numbers.join(" ")));
        }
        std::fs::write(&path, out).unwrap();
        return;
    }
    let stored = parse_rows(&text);
    assert_eq!(
        stored.len(),
        rows.len(),
        "{name}: {} rows stored, {} computed",
        stored.len(),
        rows.len()
    );
    for ((label, values), (stored_label, stored_values)) in rows.iter().zip(&stored) {
        assert_eq!(label, stored_label, "{name}: row order");
        assert_eq!(
            values[..inputs],
            stored_values[..inputs],
            "{name} {label}: inputs"
        );
        let scale = stored_values[inputs..]
            .iter()
            .fold(f64::MIN_POSITIVE, |m, v| m.max(v.abs()));
        for (n, (value, stored)) in values.iter().zip(stored_values).enumerate().skip(inputs) {
            assert!(
                (value - stored).abs() <= TOLERANCE * scale,
                "{name} {label}: value {n} is {value:e}, golden {stored:e}"
            );
        }
    }
}

fn parse_rows(text: &str) -> Vec<(String, Vec<f64>)> {
    text.lines()
        .filter(|line| !line.starts_with('#') && !line.trim().is_empty())
        .map(|line| {
            let mut words = line.split_whitespace();
            let label = words.next().unwrap().to_string();
            let values = words.map(|w| w.parse().unwrap()).collect();
            (label, values)
        })
        .collect()
}

/// The hand value a file's header states as `# hand: LABEL INDEX VALUE`.
fn hand_values(name: &str) -> Vec<(String, usize, f64)> {
    let text = std::fs::read_to_string(golden_path(name)).unwrap();
    text.lines()
        .filter_map(|line| line.strip_prefix("# hand: "))
        .map(|rest| {
            let words: Vec<&str> = rest.split_whitespace().collect();
            (
                words[0].to_string(),
                words[1].parse().unwrap(),
                words[2].parse().unwrap(),
            )
        })
        .collect()
}

fn check_hand_values(name: &str, hand_tolerance: f64) {
    let rows = parse_rows(&std::fs::read_to_string(golden_path(name)).unwrap());
    let hand = hand_values(name);
    assert!(!hand.is_empty(), "{name} states no hand value");
    for (label, index, value) in hand {
        let (_, values) = rows
            .iter()
            .find(|(l, _)| *l == label)
            .unwrap_or_else(|| panic!("{name}: no row {label}"));
        let golden = values[index];
        assert!(
            (golden / value - 1.0).abs() < hand_tolerance,
            "{name} {label}: golden {golden:e}, by hand {value:e}"
        );
    }
}

/// A drag law's name in a case file (`coupling.drag`), from its serde name.
fn drag_name(law: DragModel) -> String {
    serde_json::to_value(law)
        .ok()
        .and_then(|value| value.as_str().map(str::to_string))
        .expect("a drag law serialises to its name")
}

#[test]
fn drag_laws_reproduce_their_golden_values() {
    let mut rows = Vec::new();
    for law in DragModel::ALL {
        let name = drag_name(law);
        for porosity in [0.4, 0.6, 0.9, 0.99, 1.0] {
            for slip in [1e-4, 1e-2, 0.1, 1.0] {
                let input = DragInput {
                    porosity,
                    slip,
                    diameter: 5e-4,
                    density: 998.0,
                    viscosity: 1e-3,
                };
                rows.push((
                    name.to_string(),
                    vec![porosity, slip, law.coefficient(&input)],
                ));
            }
        }
    }
    // Labels repeat per law; make each unique by its row number within the law.
    let rows: Vec<(String, Vec<f64>)> = rows
        .into_iter()
        .enumerate()
        .map(|(n, (name, values))| (format!("{name}/{}", n % 20), values))
        .collect();
    check_rows("drag_laws.txt", &rows, 2);
    check_hand_values("drag_laws.txt", 1e-9);
}

/// Koch–Hill's dense branch is the Carman–Kozeny equation (Carman 1937): at Re -> 0,
/// -dp/dx = 180 mu phi^2 U / (eps^3 D^2), so K = 30 pi mu D phi / eps per grain.
#[test]
fn koch_hill_is_carman_kozeny_in_a_dense_bed_at_low_reynolds_number() {
    let (mu, diameter) = (1e-3, 5e-4);
    for porosity in [0.4, 0.5] {
        let input = DragInput {
            porosity,
            slip: 1e-9,
            diameter,
            density: 998.0,
            viscosity: mu,
        };
        let phi = 1.0 - porosity;
        let carman_kozeny = 30.0 * std::f64::consts::PI * mu * diameter * phi / porosity;
        let koch_hill = DragModel::KochHill.coefficient(&input);
        assert!(
            (koch_hill / carman_kozeny - 1.0).abs() < 1e-6,
            "eps {porosity}: {koch_hill:e} vs {carman_kozeny:e}"
        );
    }
}

/// Inputs of one contact: (overlap, normal tilt from z (rad), relative velocity x, z, effective
/// mass, effective radius, initial stretch x, dt).
type ContactInputs = [f64; 8];

fn contact_row(law: &dyn ContactLaw, inputs: ContactInputs) -> Vec<f64> {
    let [
        overlap,
        tilt,
        vx,
        vz,
        effective_mass,
        effective_radius,
        stretch,
        dt,
    ] = inputs;
    let geometry = ContactGeometry {
        normal: [tilt.sin(), 0.0, tilt.cos()],
        overlap,
        relative_velocity: [vx, 0.01 * vx, vz],
        effective_mass,
        effective_radius,
        damping_scale: 1.0,
    };
    // The initial stretch lies in the tangent plane.
    let mut history = [stretch * tilt.cos(), 0.0, -stretch * tilt.sin()];
    let ContactForce { total, tangential } = law.force(&geometry, &mut history, dt);
    let rolling = law.rolling_torque(
        geometry.normal,
        dot(total, geometry.normal),
        effective_radius,
        RELATIVE_SPIN,
    );
    let mut row = inputs.to_vec();
    row.extend(total);
    row.extend(tangential);
    row.extend(history);
    row.extend(rolling);
    row
}

/// w_a - w_b of every golden contact (rad/s), for the rolling torque.
const RELATIVE_SPIN: [f64; 3] = [10.0, -5.0, 2.0];

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

#[test]
fn contact_laws_reproduce_their_golden_values() {
    // Every registered law, in the registry's order, from one set of numbers (each law takes
    // the ones it reads): k_n = 10 N/m, k_t = 2/7 k_n, e = e_t = 0.9, mu = 0.4, E = 5 MPa,
    // nu = 0.3, mu_r = 0.1.
    let parameters = ContactParameters {
        normal_stiffness: 10.0,
        tangential_stiffness: Some(10.0 * 2.0 / 7.0),
        restitution: 0.9,
        tangential_restitution: 0.9,
        friction: 0.4,
        young_modulus: Some(5e6),
        poisson_ratio: Some(0.3),
        rolling_friction: Some(0.1),
    };
    let laws = ContactModel::NAMES
        .iter()
        .map(|name| (*name, ContactModel::build(name, &parameters).unwrap()));
    let inputs: [ContactInputs; 5] = [
        // The hand-checked contact: normal along z, sticking.
        [1e-6, 0.0, 0.01, 0.02, 5.55e-9, 5e-5, 0.0, 1e-6],
        // Tilted normal, carried stretch, receding.
        [2e-6, 0.3, -0.05, -0.01, 5.55e-9, 5e-5, 3e-7, 1e-6],
        // Sliding: the stretch exceeds the Coulomb limit and is capped.
        [1e-6, 0.1, 0.2, 0.0, 5.55e-9, 5e-5, 1e-5, 1e-6],
        // A wall contact (effective mass and radius of the grain alone).
        [5e-7, 0.0, 0.0, 0.1, 1.11e-8, 1e-4, 0.0, 2e-6],
        // Deep overlap, large slip.
        [1e-5, 1.2, 1.0, 0.5, 5.55e-9, 5e-5, -2e-6, 5e-7],
    ];
    let mut rows = Vec::new();
    for (name, law) in laws {
        for (n, input) in inputs.iter().enumerate() {
            rows.push((format!("{name}/{n}"), contact_row(law.law(), *input)));
        }
    }
    check_rows("contact_laws.txt", &rows, 8);
    check_hand_values("contact_laws.txt", 1e-12);
}
