//! The fluid a grain sees (`coupling.seen_fluid`, docs/theory.md §3): grains held at heights of
//! 0.5 to 3 D above a packed bed of fixed grains, under a rough-wall log law
//! `u = (u*/kappa) ln((z - z_d)/z0)` laid on the grid (zero-plane displacement z_d a quarter
//! diameter below the bed top, z0 = k_s/30 with k_s = 2.5 D; zero below z_d + z0).
//!
//! - `"local"`: each grain sees the profile's velocity at its own centre within 3 %. The grid
//!   holds the profile at its nodes, D/2 apart; linear interpolation between two nodes errs by
//!   at most h^2 |u''| / 8 = (h / (z - z_d))^2 / (8 ln((z - z_d)/z0)) of u, 2.5 % at the lowest
//!   grain (0.75 D above z_d), less higher up.
//! - `"kernel"` (the porosity kernel of half-width 1.5 D averages the profile with the still
//!   water of the bed below): the grain resting on the bed sees less than 0.9 of the velocity
//!   at its centre, so the test tells the two apart.
//! - Under "local" the momentum of fluid and grains is still conserved to round-off
//!   (`coupling_conservation.rs`): the pressure gradient that the grain feels beyond the
//!   kernel's average is exchanged with the fluid.

mod common;

use common::TestCase;
use sheetflow::communicator::SingleProcess;
use sheetflow::fluid::FluidModel;
use sheetflow::simulation::Simulation;

const D: f64 = 2.5e-4;
const SPACING: f64 = 0.955 * D;
const LAYERS: usize = 4;
const PLAN: [usize; 2] = [16, 8];
const KAPPA: f64 = 0.41;
const FRICTION_VELOCITY: f64 = 0.03;
/// Heights of the held grains' centres above the bed top, in diameters.
const HEIGHTS: [f64; 6] = [0.5, 0.75, 1.0, 1.5, 2.0, 3.0];

/// The highest point of the bed's grains (m).
fn bed_top() -> f64 {
    (LAYERS as f64 - 0.5) * SPACING + 0.5 * D
}

/// The log law over the bed (m/s at height z, m).
fn profile(z: f64) -> f64 {
    let displacement = bed_top() - 0.25 * D;
    let roughness = 2.5 * D / 30.0;
    let above = z - displacement;
    if above > roughness {
        FRICTION_VELOCITY / KAPPA * (above / roughness).ln()
    } else {
        0.0
    }
}

/// A cubic lattice of fixed grains and, over its hollows, one free grain per height.
fn bed_and_held_grains(name: &str) -> std::path::PathBuf {
    let directory = common::scratch("seen-fluid", name);
    let path = directory.join("grains.csv");
    let mut text = String::from("id,x,y,z,diameter,density,fixed,vx,vy,vz,wx,wy,wz\n");
    let mut id = 0;
    for k in 0..LAYERS {
        for j in 0..PLAN[1] {
            for i in 0..PLAN[0] {
                let [x, y, z] = [i, j, k].map(|c| (c as f64 + 0.5) * SPACING);
                text.push_str(&format!("{id},{x},{y},{z},{D},2650,1,0,0,0,0,0,0\n"));
                id += 1;
            }
        }
    }
    for (n, height) in HEIGHTS.iter().enumerate() {
        // Over the hollow between four bed grains, two lattice spacings apart from the next.
        let x = (2.0 * n as f64 + 1.0) * SPACING + 0.1 * SPACING;
        let y = 3.0 * SPACING;
        let z = bed_top() + height * D;
        text.push_str(&format!("{id},{x},{y},{z},{D},2650,0,0,0,0,0,0,0\n"));
        id += 1;
    }
    std::fs::write(&path, text).unwrap();
    path
}

/// The held grains' seen x velocity over the profile at their centres, lowest first, under
/// `seen_fluid`.
fn seen_over_profile(seen_fluid: &str) -> Vec<(f64, f64)> {
    let file = bed_and_held_grains(seen_fluid);
    let height = bed_top() + 12.0 * D;
    let size = [PLAN[0] as f64 * SPACING, PLAN[1] as f64 * SPACING, height];
    let layers = (height / (0.5 * D)).floor() as u32;
    let mut simulation = TestCase::periodic_box(size, [8, 4, layers], "no_slip", "free_slip")
        .grains_from(&file, D)
        .set("coupling.drag", "di_felice")
        .set("coupling.kernel_width", 1.5)
        .set("coupling.seen_fluid", seen_fluid)
        .time(0.001, 1e-4)
        .simulation();
    let Simulation { model, .. } = &mut simulation;
    let (fluid, dem) = (&mut model.fluid, model.dem.as_mut().unwrap());
    let coupling = model.coupling.as_mut().unwrap();
    let comm = SingleProcess;
    // The porosity first (it rescales the velocity to keep eps u), then the profile.
    coupling.before_fluid_step(fluid, dem, 1e-4, None, &comm);
    lay_the_profile(fluid);
    coupling.after_fluid_step(fluid, dem, 0.0, [0.0, 0.0, -9.81], 1e-4, &comm);
    let particles = &dem.particles;
    let load = dem.fluid.as_ref().unwrap();
    let mut held: Vec<(f64, f64)> = (0..particles.len())
        .filter(|&i| !particles.fixed[i])
        .map(|i| {
            let z = particles.position[i][2];
            let height = (z - bed_top()) / D;
            (height, load.fluid_velocity[i][0] / profile(z))
        })
        .collect();
    held.sort_by(|a, b| a.0.total_cmp(&b.0));
    assert_eq!(held.len(), HEIGHTS.len());
    held
}

/// The x velocity on every x face: the log law at the face's height (cell centres in z).
fn lay_the_profile(fluid: &mut FluidModel) {
    let grid = fluid.grid.clone();
    for k in 1..=grid.n[2] {
        let u = profile(grid.z_centre(k));
        for j in 1..=grid.n[1] {
            for i in 1..=grid.n[0] {
                fluid.velocity[0][grid.idx(i, j, k)] = u;
            }
        }
    }
}

#[test]
fn a_grain_over_the_bed_sees_the_velocity_at_its_own_height() {
    let local = seen_over_profile("local");
    let kernel = seen_over_profile("kernel");
    println!("height (D)  local/profile  kernel/profile");
    for ((height, local), (_, kernel)) in local.iter().zip(&kernel) {
        println!("{height:<11.2} {local:<14.4} {kernel:.4}");
    }
    for (height, ratio) in &local {
        assert!(
            (ratio - 1.0).abs() < 0.03,
            "at {height:.2} D above the bed the grain sees {ratio:.4} of the profile"
        );
    }
    let resting = kernel[0].1;
    assert!(
        resting < 0.9,
        "the kernel's average at 0.5 D above the bed gave {resting:.4} of the profile: the test \
         no longer tells the two apart"
    );
}
