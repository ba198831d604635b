//! Flow through a fixed packed bed (solid fraction about 0.6) driven by a pressure gradient
//! `-dp/dx = rho a`: at steady state the fluid's momentum balance is `eps (-dp/dx) = beta u`
//! (model A: the grains also carry `(1 - eps)(-dp/dx)` through the pressure-gradient force), so
//! `-dp/dx = n K(eps, u) u / eps` with n grains per volume. The measured pressure drop per
//! length must match the drag law's own prediction at the measured velocity within 5 %, and for
//! `ergun_wen_yu` Ergun's equation
//! `-dp/dx = 150 mu (1 - eps)^2 U / (eps^3 D^2) + 1.75 rho (1 - eps) U^2 / (eps^3 D)`,
//! U = eps u the superficial velocity.
//!
//! The grains sit on a cubic lattice of spacing 0.955 D (fixed grains may overlap), two lattice
//! spacings per cell, so the trilinear kernel gives a uniform porosity.

mod common;

use common::TestCase;

use sheetflow::coupling::drag::{DragInput, DragModel};

const D: f64 = 5e-4;
const RHO: f64 = 998.0;
const MU: f64 = 1e-3;

fn lattice_file(name: &str, spacing: f64, counts: [usize; 3]) -> std::path::PathBuf {
    let directory = common::scratch("packed", name);
    let path = directory.join("bed.csv");
    let mut text = String::from("id,x,y,z,diameter,density,fixed,vx,vy,vz,wx,wy,wz\n");
    let mut id = 0;
    for k in 0..counts[2] {
        for j in 0..counts[1] {
            for i in 0..counts[0] {
                let [x, y, z] = [i, j, k].map(|c| (c as f64 + 0.5) * spacing);
                text.push_str(&format!("{id},{x},{y},{z},{D},2650,1,0,0,0,0,0,0\n"));
                id += 1;
            }
        }
    }
    std::fs::write(&path, text).unwrap();
    path
}

/// The lattice bed under `drag` and the forcing `acceleration`, run to steady state.
fn steady_bed(drag: &str, acceleration: f64) -> sheetflow::simulation::Simulation {
    let spacing = 0.955 * D;
    let counts = [16, 8, 8];
    let size = counts.map(|c| c as f64 * spacing);
    let file = lattice_file(&format!("{drag}-{acceleration}"), spacing, counts);
    let mut simulation = TestCase::periodic_box(size, [8, 4, 4], "free_slip", "free_slip")
        .fluid(RHO, MU)
        .constant_forcing(acceleration)
        .grains_from(&file, D)
        .set("coupling.drag", drag)
        .set("coupling.kernel_width", 0.0)
        .set("coupling.min_porosity", 0.1)
        .time(0.01, 2e-4)
        .simulation();
    common::advance_to(&mut simulation, 0.01);
    simulation
}

/// Run to steady state; return (porosity, interstitial velocity) measured in the bed.
fn steady_flow(drag: &str, acceleration: f64) -> (f64, f64) {
    let simulation = steady_bed(drag, acceleration);
    let model = &simulation.model.fluid;
    let grid = &model.grid;
    let (mut eps, mut u, mut count) = (0.0, 0.0, 0.0);
    for k in 1..=grid.n[2] {
        for j in 1..=grid.n[1] {
            for i in 1..=grid.n[0] {
                let n = grid.idx(i, j, k);
                eps += model.porosity[n];
                u += model.velocity[0][n];
                count += 1.0;
            }
        }
    }
    let spread = (0..grid.len())
        .filter(|&n| model.porosity[n] < 1.0)
        .map(|n| (model.porosity[n] - eps / count).abs())
        .fold(0.0f64, f64::max);
    assert!(spread < 1e-9, "porosity not uniform: {spread}");
    (eps / count, u / count)
}

/// The law's drag coefficient per unit volume n K_a (kg m^-3 s^-1) of the bed at porosity `eps`
/// and slip `u`: n grains per volume, K_a the law's coefficient per grain.
fn drag_per_volume(drag: DragModel, eps: f64, u: f64) -> f64 {
    let coefficient = drag.coefficient(&DragInput {
        porosity: eps,
        slip: u.abs(),
        diameter: D,
        density: RHO,
        viscosity: MU,
    });
    let grains_per_volume = (1.0 - eps) / (std::f64::consts::PI / 6.0 * D.powi(3));
    grains_per_volume * coefficient
}

fn law_prediction(drag: DragModel, eps: f64, u: f64) -> f64 {
    drag_per_volume(drag, eps, u) * u / eps
}

/// The drag relaxation time of the pore water, `rho eps / K`, that the guards quote: K is the
/// drag coefficient per unit volume, n K_a with n grains per volume and K_a the law's
/// coefficient per grain at the bed's slip (the grains are fixed). Every cell of the lattice
/// holds the same porosity and slip, so each must give the law's value to the steadiness of
/// the flow (1e-6).
#[test]
fn the_drag_relaxation_time_is_rho_eps_over_the_laws_drag_per_volume() {
    let simulation = steady_bed("koch_hill", 400.0);
    let fluid = &simulation.model.fluid;
    let grid = &fluid.grid;
    let n = grid.idx(3, 2, 2);
    let (eps, u) = (fluid.porosity[n], fluid.velocity[0][n]);
    let expected = RHO * eps / drag_per_volume(common::drag_model("koch_hill"), eps, u);
    let relaxation = fluid
        .drag_relaxation_time(n)
        .expect("a cell of the bed has drag");
    println!(
        "eps = {eps:.4}, u = {u:.4e} m/s: rho eps / K = {relaxation:.4e} s, law {expected:.4e} s"
    );
    assert!(
        (relaxation - expected).abs() < 1e-6 * expected,
        "{relaxation} s against {expected} s"
    );
}

fn ergun(eps: f64, superficial: f64) -> f64 {
    150.0 * MU * (1.0 - eps).powi(2) * superficial / (eps.powi(3) * D * D)
        + 1.75 * RHO * (1.0 - eps) * superficial.powi(2) / (eps.powi(3) * D)
}

#[test]
fn pressure_drop_matches_each_drag_law_and_ergun() {
    for (drag, acceleration) in [
        ("koch_hill", 20.0),
        ("koch_hill", 400.0),
        ("ergun_wen_yu", 20.0),
        ("ergun_wen_yu", 400.0),
        ("beetstra", 100.0),
        ("di_felice", 100.0),
    ] {
        let (eps, u) = steady_flow(drag, acceleration);
        let imposed = RHO * acceleration;
        let law = common::drag_model(drag);
        let predicted = law_prediction(law, eps, u);
        let error = (predicted - imposed) / imposed;
        println!(
            "{drag}: eps = {eps:.4}, u = {u:.4e} m/s, Re = {:.2}: -dp/dx = {imposed:.1} Pa/m, law {predicted:.1} Pa/m ({:+.2} %)",
            RHO * u * D / MU,
            100.0 * error
        );
        // Eight grains of volume (pi/6) D^3 in every (2 x 0.955 D)^3 cell, whatever the kernel.
        let exact = 1.0 - std::f64::consts::PI / 6.0 / 0.955_f64.powi(3);
        assert!(
            (eps - exact).abs() < 1e-9,
            "porosity {eps}, exactly {exact}"
        );
        assert!(error.abs() < 0.05, "{drag}: {:.2} %", 100.0 * error);
        if drag == "ergun_wen_yu" {
            let error = (ergun(eps, eps * u) - imposed) / imposed;
            println!(
                "  Ergun: {:.1} Pa/m ({:+.2} %)",
                ergun(eps, eps * u),
                100.0 * error
            );
            assert!(error.abs() < 0.05, "Ergun: {:.2} %", 100.0 * error);
        }
    }
}

/// The porosity of the faces next to a wall is that of the packing beside them. The lattice
/// fills the box from floor to lid, two lattice layers per cell, so with the trilinear kernel
/// every cell and every solved face holds exactly the lattice's solid fraction (0.601). The
/// first face inside a wall also takes the wall face's share, the grains of half a cell more:
/// counted over one cell it would hold 1.5 times the solid fraction, 0.90, and be clamped at
/// `min_porosity`; over its 1.5 cells (`coupling::face_cells`) it holds the packing's.
#[test]
fn the_faces_next_to_a_wall_hold_the_porosity_of_the_packing() {
    let spacing = 0.955 * D;
    let counts = [8, 4, 8];
    let file = lattice_file("wall-faces", spacing, counts);
    let size = counts.map(|c| c as f64 * spacing);
    let mut simulation = TestCase::periodic_box(size, [4, 2, 4], "free_slip", "no_slip")
        .fluid(RHO, MU)
        .grains_from(&file, D)
        .set("coupling.kernel_width", 0.0)
        .set("coupling.min_porosity", 0.1)
        .time(2e-4, 2e-4)
        .simulation();
    common::advance_to(&mut simulation, 2e-4);
    let exact = 1.0 - std::f64::consts::PI / 6.0 / 0.955_f64.powi(3);
    let model = &simulation.model.fluid;
    let grid = &model.grid;
    for k in 0..=grid.n[2] {
        for j in 1..=grid.n[1] {
            for i in 1..=grid.n[0] {
                let face = model.porosity_face[2][grid.idx(i, j, k)];
                // The floor's and the lid's faces carry clear water.
                let expected = if k == 0 || k == grid.n[2] { 1.0 } else { exact };
                assert!(
                    (face - expected).abs() < 1e-9,
                    "z-face {k}: porosity {face}, expected {expected}"
                );
            }
        }
    }
}
