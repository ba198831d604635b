//! Conservation and rest with four-way coupling:
//! - in a box periodic in x and y with free-slip lids, the x and y momentum of fluid plus grains
//!   (plus the exchange impulse the fluid still owes, one step's worth) changes only by the
//!   driving force `rho a V_box`, to 1e-10 relative;
//! - a bed settled in still water stays at rest.

mod common;

use common::{COLLIDING_BOX, TestCase, colliding_grains_case, fluid_momentum};

use sheetflow::simulation::Simulation;

fn particle_momentum(simulation: &Simulation, axis: usize) -> f64 {
    simulation.model.dem.as_ref().unwrap().particles.momentum()[axis]
}

fn owed(simulation: &Simulation, axis: usize) -> f64 {
    simulation.model.coupling.as_ref().unwrap().owed_momentum()[axis]
}

#[test]
fn momentum_of_fluid_and_grains_changes_only_by_the_driving_force() {
    momentum_is_conserved(|case| case, "momentum");
}

/// The same with an eddy viscosity and turbulent dispersion, in a sheared start (a log law
/// between the free-slip walls, so no wall takes momentum): the drag's reaction, random
/// fluctuation included, goes to the fluid, so the balance still holds to round-off.
#[test]
fn momentum_is_conserved_with_turbulent_dispersion() {
    let simulation = momentum_is_conserved(
        |case| {
            case.set("fluid.turbulence", "smagorinsky")
                .set_toml(
                    "fluid.initial_velocity",
                    "{ log_law = { friction_velocity = 0.02, bed = 0.0, roughness = 1e-5 } }",
                )
                .set("coupling.turbulent_dispersion", true)
        },
        "dispersion",
    );
    let load = simulation
        .model
        .dem
        .as_ref()
        .unwrap()
        .fluid
        .as_ref()
        .unwrap();
    let largest = load
        .turbulent_velocity
        .iter()
        .map(|v| v[2].abs())
        .fold(0.0, f64::max);
    assert!(largest > 1e-4, "the walk never moved: {largest}");
}

/// The same with the fluid seen at each grain's centre (`coupling.seen_fluid = "local"`) under a
/// kernel wider than a cell: the drag, the added mass and the lift that the grains feel from
/// the one-cell interpolation reach the fluid through the exchange (the debt of the
/// semi-implicit drag included), so the balance holds to round-off.
#[test]
fn momentum_is_conserved_when_grains_see_the_fluid_at_their_centres() {
    momentum_is_conserved(
        |case| {
            case.set("coupling.kernel_width", 3.0)
                .set("coupling.seen_fluid", "local")
        },
        "local",
    );
}

/// The same with the vertical stresses stepped implicitly (`time.vertical_diffusion =
/// "implicit"`) under an eddy viscosity in a sheared start: the tridiagonal solve carries the
/// drag's implicit coefficient, and the drag the fluid took is taken again at the solved
/// velocity, so the balance still holds to round-off.
#[test]
fn momentum_is_conserved_with_implicit_vertical_stresses() {
    momentum_is_conserved(
        |case| {
            case.set("time.vertical_diffusion", "implicit")
                .set("fluid.turbulence", "smagorinsky")
                .set_toml(
                    "fluid.initial_velocity",
                    "{ log_law = { friction_velocity = 0.02, bed = 0.0, roughness = 1e-5 } }",
                )
        },
        "implicit",
    );
}

/// Run the colliding grains between free-slip walls under a body force, with `variant`'s keys
/// on top, and check the momentum balance of fluid plus grains.
fn momentum_is_conserved(variant: fn(TestCase) -> TestCase, name: &str) -> Simulation {
    let acceleration = 0.5;
    let case = colliding_grains_case(name, acceleration);
    let mut simulation = variant(case).simulation();
    let size = COLLIDING_BOX;
    let box_volume = size[0] * size[1] * size[2];
    let driving = simulation.model.fluid.parameters.density * acceleration * box_volume;
    let total = |s: &Simulation, axis| fluid_momentum(s, axis) + particle_momentum(s, axis);
    let start = [total(&simulation, 0), total(&simulation, 1)];
    let mut scale: f64 = 0.0;
    // Grain 0 (bottom layer, moving up) and grain 16 above it (moving down) must bounce.
    let index = |s: &Simulation, id: u64| {
        let ids = &s.model.dem.as_ref().unwrap().particles.id;
        ids.iter().position(|&i| i == id).unwrap()
    };
    let mut bounced = false;
    for step in 1..=40 {
        simulation.step_towards(0.02).unwrap();
        // Looked up by id at every step: the grains are re-sorted in memory now and then.
        let (lower, upper) = (index(&simulation, 0), index(&simulation, 16));
        let velocity = &simulation.model.dem.as_ref().unwrap().particles.velocity;
        bounced |= velocity[upper][2] > velocity[lower][2];
        let time = simulation.model.fluid.time;
        for (axis, start) in start.iter().enumerate() {
            let fluid = fluid_momentum(&simulation, axis);
            let particles = particle_momentum(&simulation, axis);
            scale = scale.max(fluid.abs()).max(particles.abs());
            let expected = start + if axis == 0 { driving * time } else { 0.0 };
            let measured = fluid + particles + owed(&simulation, axis);
            let error = (measured - expected).abs() / scale;
            assert!(
                error < 1e-10,
                "step {step}, axis {axis}: momentum off by {error:.3e} of {scale:.3e} kg m/s"
            );
        }
    }
    // The grains and the fluid really exchanged momentum.
    let particles = particle_momentum(&simulation, 0);
    assert!(particles.abs() > 1e-3 * scale, "{particles} vs {scale}");
    assert!(bounced, "the grains never collided");
    simulation
}

#[test]
fn a_bed_settled_in_still_water_stays_at_rest() {
    let mut simulation =
        TestCase::periodic_box([8e-3, 8e-3, 1.6e-2], [4, 4, 8], "no_slip", "pressure")
            .set("particles.diameter", 5e-4)
            .set("particles.count", 200)
            .set("particles.insert_between", vec![4e-4, 6e-3])
            .set("particles.rough_bed", "hexagonal")
            .set("settle.damping", 200.0)
            .set("settle.tolerance", 1e-8)
            .set("settle.min_time", 0.03)
            .set("settle.max_time", 0.5)
            .section("coupling")
            .time(0.05, 1e-3)
            .simulation();
    simulation.settle().unwrap();
    let by_id = |particles: &sheetflow::particles::Particles| {
        let mut positions: Vec<(u64, [f64; 3])> = particles
            .id
            .iter()
            .copied()
            .zip(particles.position.iter().copied())
            .collect();
        positions.sort_by_key(|(id, _)| *id);
        positions
    };
    let settled = by_id(&simulation.model.dem.as_ref().unwrap().particles);
    common::advance_to(&mut simulation, 0.05);
    let model = &simulation.model.fluid;
    let fastest_fluid = model
        .velocity
        .iter()
        .flatten()
        .fold(0.0f64, |max, u| max.max(u.abs()));
    let dem = simulation.model.dem.as_ref().unwrap();
    let largest_drift = by_id(&dem.particles)
        .iter()
        .zip(&settled)
        .map(|((_, p), (_, q))| (0..3).map(|d| (p[d] - q[d]).powi(2)).sum::<f64>().sqrt())
        .fold(0.0f64, f64::max);
    println!("fluid speed {fastest_fluid:.3e} m/s, largest grain drift {largest_drift:.3e} m");
    assert!(fastest_fluid < 1e-6, "fluid speed {fastest_fluid:.3e} m/s");
    assert!(
        largest_drift < 1e-3 * 5e-4,
        "grain drift {largest_drift:.3e} m"
    );
}

/// 2500 grains of 0.3 mm on a lattice 1.02 D apart near the floor of a 9.6 mm box, each with a
/// random velocity of up to 0.05 m/s along every axis: they collide within the first step.
fn colliding_grains_file() -> std::path::PathBuf {
    let diameter = 3e-4;
    let spacing = 1.02 * diameter;
    let per_row = (9.6e-3 / spacing) as usize;
    let mut state: u64 = 12345;
    let mut uniform = move || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut text = String::from("id,x,y,z,diameter,density,fixed,vx,vy,vz,wx,wy,wz\n");
    for id in 0..2500 {
        let (i, j, k) = (
            id % per_row,
            (id / per_row) % per_row,
            id / (per_row * per_row),
        );
        let [x, y] = [i, j].map(|c| (c as f64 + 0.5) * spacing);
        let z = 1.6e-4 + k as f64 * spacing;
        let [vx, vy, vz] = [(); 3].map(|_| 0.1 * uniform() - 0.05);
        text.push_str(&format!(
            "{id},{x},{y},{z},{diameter},2650,0,{vx},{vy},{vz},0,0,0\n"
        ));
    }
    let path = common::scratch("threads", "grains").join("grains.csv");
    std::fs::write(&path, text).unwrap();
    path
}

/// A coupled run gives bit-identical grains and fluid on 1 and 2 threads (the spreading is
/// serial and in grain order, interpolation is per grain, the DEM and the fluid reductions are
/// ordered; the random walk's draws hash the grain's id). 2500 colliding grains and
/// 32 x 32 x 16 cells: large enough for the parallel paths, with about 50 contacts at the end
/// of each fluid step.
#[test]
fn coupled_results_do_not_depend_on_the_thread_count() {
    let grains = colliding_grains_file();
    let case = TestCase::periodic_box(
        [9.6e-3, 9.6e-3, 4.8e-3],
        [32, 32, 16],
        "no_slip",
        "pressure",
    )
    .set("fluid.turbulence", "smagorinsky")
    .constant_forcing(0.5)
    .grains_from(&grains, 3e-4)
    .set("coupling.lift", true)
    .set("coupling.lubrication", true)
    .set("coupling.turbulent_dispersion", true)
    .time(5e-4, 1e-4);
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let mut simulation = case.simulation();
            let mut contacts = 0;
            while simulation.model.fluid.time < 5e-4 - 1e-12 {
                simulation.step_towards(5e-4).expect("step succeeds");
                contacts += simulation
                    .model
                    .dem
                    .as_ref()
                    .unwrap()
                    .statistics
                    .pair_contacts;
            }
            let dem = simulation.model.dem.unwrap();
            (
                dem.particles.position,
                simulation.model.fluid.velocity,
                contacts,
            )
        })
    };
    let (one, two) = (run(1), run(2));
    println!("pair contacts summed over the fluid steps: {}", one.2);
    assert!(one.0.len() > sheetflow::particles::SERIAL_PARTICLES);
    assert!(one.2 > 100, "only {} contacts", one.2);
    assert!(one == two, "1 and 2 threads differ");
}
