//! Validation of the flow solver against exact solutions (docs/theory.md §6).

mod common;

use common::{TestCase, advance_to};
use sheetflow::diagnostics;
use sheetflow::simulation::StepPolicy;

/// Thesis eq. C.3: v_x/v0 at eta = distance from the moving plate / b and tau = nu t / b^2.
fn couette_exact(eta: f64, tau: f64) -> f64 {
    let mut phi = 1.0 - eta;
    for n in 1..=2000 {
        let n = n as f64;
        let term = 2.0 / (n * std::f64::consts::PI)
            * (-n * n * std::f64::consts::PI.powi(2) * tau).exp()
            * (n * std::f64::consts::PI * eta).sin();
        phi -= term;
    }
    phi
}

/// The thesis's Couette start-up: a lid moving at 0.05 m/s over 20 mm of still water.
fn couette_case(nx: u32, nz: u32, dt: f64) -> TestCase {
    TestCase::slice(
        [0.02, 0.0012, 0.02],
        [nx, 1, nz],
        "no_slip",
        "{ moving_wall = [0.05, 0.0, 0.0] }",
    )
    .time(400.0, dt)
}

/// Largest |u - exact| / v0 over the cell centres at the simulation's current time.
fn couette_error(simulation: &sheetflow::simulation::Simulation) -> f64 {
    let model = &simulation.model.fluid;
    let b = model.grid.size[2];
    let nu = model.parameters.kinematic_viscosity();
    let tau = nu * model.time / (b * b);
    diagnostics::velocity_profile(model)
        .iter()
        .enumerate()
        .map(|(k, u)| {
            let eta = (b - model.grid.z_centre(k + 1)) / b;
            (u / 0.05 - couette_exact(eta, tau)).abs()
        })
        .fold(0.0, f64::max)
}

#[test]
fn couette_startup_matches_the_series_on_the_thesis_grid() {
    // The thesis grid has 50 cells in z (and 50 identical columns in x: the flow does not depend
    // on x, so two columns give the same discrete solution at a 25th of the cost). dt = 1e-4 s
    // as in the thesis up to tau = 0.2, then 1e-3 s (nu dt / dz^2 = 0.006) up to tau = 1.
    let mut simulation = couette_case(2, 50, 1e-4).simulation();
    let b2_over_nu = 0.02 * 0.02 / simulation.model.fluid.parameters.kinematic_viscosity();
    for tau in [0.01, 0.05, 0.2, 1.0] {
        if tau == 1.0 {
            simulation.policy = StepPolicy::Fixed(1e-3);
        }
        advance_to(&mut simulation, tau * b2_over_nu);
        let error = couette_error(&simulation);
        println!("tau = {tau}: max error {:.3e} v0", error);
        assert!(error < 0.01, "tau = {tau}: error {error} v0");
    }
}

/// The thesis's Couette start-up with the vertical stresses stepped implicitly, under the
/// moving lid's wall condition, at steps of 0.2 s: 5.0 times the explicit viscous limit of the
/// grid (0.040 s, over x and z: the slice's one cell between free-slip walls leaves y uniform),
/// beyond which explicit stepping is unstable. From tau = 0.05 on the series holds to the
/// explicit test's 1 % of v0 (backward Euler's error, first order in the step, was 0.16 % at
/// tau = 0.05 and falls as the start-up decays; measured 2026-12-25).
#[test]
fn couette_startup_holds_with_implicit_vertical_stresses_beyond_the_explicit_limit() {
    let mut simulation = couette_case(2, 50, 0.2)
        .set("time.vertical_diffusion", "implicit")
        .simulation();
    let nu = simulation.model.fluid.parameters.kinematic_viscosity();
    let h = simulation.model.fluid.grid.h;
    let explicit_limit = 1.0 / (4.0 * nu * (1.0 / (h[0] * h[0]) + 1.0 / (h[2] * h[2])));
    assert!(0.2 > 4.9 * explicit_limit, "limit {explicit_limit} s");
    let b2_over_nu = 0.02 * 0.02 / nu;
    for tau in [0.05, 0.2, 1.0] {
        advance_to(&mut simulation, tau * b2_over_nu);
        let error = couette_error(&simulation);
        println!("tau = {tau}: max error {:.3e} v0", error);
        assert!(error < 0.01, "tau = {tau}: error {error} v0");
    }
}

#[test]
fn couette_converges_at_second_order() {
    let mut errors = Vec::new();
    for nz in [25, 50, 100] {
        let mut simulation = couette_case(1, nz, 5e-5).simulation();
        let b2_over_nu = 0.02 * 0.02 / simulation.model.fluid.parameters.kinematic_viscosity();
        advance_to(&mut simulation, 0.05 * b2_over_nu);
        errors.push(couette_error(&simulation));
    }
    let ratios = [errors[0] / errors[1], errors[1] / errors[2]];
    println!("errors {errors:?}, ratios {ratios:?}");
    for ratio in ratios {
        assert!(
            (3.5..4.5).contains(&ratio),
            "error ratio {ratio} (errors {errors:?})"
        );
    }
}

/// The Stokes layer under U0 = U cos(w t), T = 2 s (delta = sqrt(2 nu / w) = 0.80 mm), 16 delta
/// deep on `nz` layers, stepped at T / 4000 with `time.vertical_diffusion = vertical_diffusion`:
/// over the fourth period, the largest complex-amplitude error of u over 0 < z < 5 delta (in
/// U), the bed shear stress's lead over the free stream (degrees) and its amplitude over the
/// exact sqrt(2) rho nu U / delta.
fn stokes_layer(nz: u32, vertical_diffusion: &str) -> (f64, f64, f64) {
    let period = 2.0;
    let amplitude = 0.1;
    let nu = 1.0e-3 / 998.0;
    let omega = std::f64::consts::TAU / period;
    let delta = (2.0 * nu / omega).sqrt();
    let depth = 16.0 * delta;
    let mut simulation =
        TestCase::periodic_box([0.002, 0.002, depth], [1, 1, nz], "no_slip", "free_slip")
            .set("fluid.initial_velocity", "free_stream")
            .set("forcing.kind", "sinusoidal")
            .set("forcing.amplitude", amplitude)
            .set("forcing.period", period)
            .set("time.vertical_diffusion", vertical_diffusion)
            .time(8.0, period / 4000.0)
            .simulation();
    advance_to(&mut simulation, 3.0 * period);
    // Fourier coefficients over the fourth period (trapezoid rule over the steps).
    let nz = simulation.model.fluid.grid.n[2];
    let mut velocity_coefficient = vec![(0.0, 0.0); nz];
    let mut stress_coefficient = (0.0, 0.0);
    let steps = 4000;
    let dt = period / steps as f64;
    let mut accumulate = |simulation: &sheetflow::simulation::Simulation, weight: f64| {
        let phase = omega * simulation.model.fluid.time;
        let profile = diagnostics::velocity_profile(&simulation.model.fluid);
        for (coefficient, u) in velocity_coefficient.iter_mut().zip(&profile) {
            coefficient.0 += weight * u * phase.cos();
            coefficient.1 -= weight * u * phase.sin();
        }
        let tau = diagnostics::bottom_shear_stress(&simulation.model.fluid);
        stress_coefficient.0 += weight * tau * phase.cos();
        stress_coefficient.1 -= weight * tau * phase.sin();
    };
    for step in 0..=steps {
        let weight = if step == 0 || step == steps { 0.5 } else { 1.0 } * dt * 2.0 / period;
        accumulate(&simulation, weight);
        if step < steps {
            simulation
                .step_towards(3.0 * period + (step + 1) as f64 * dt)
                .unwrap();
        }
    }
    // Exact complex amplitude U (1 - exp(-(1 + i) z / delta)).
    let mut worst: f64 = 0.0;
    for (k, coefficient) in velocity_coefficient.iter().enumerate() {
        let z = simulation.model.fluid.grid.z_centre(k + 1);
        if z > 5.0 * delta {
            break;
        }
        let decay = (-z / delta).exp();
        let exact = (
            amplitude * (1.0 - decay * (z / delta).cos()),
            amplitude * decay * (z / delta).sin(),
        );
        let error = ((coefficient.0 - exact.0).powi(2) + (coefficient.1 - exact.1).powi(2)).sqrt();
        worst = worst.max(error / amplitude);
    }
    let lead = stress_coefficient
        .1
        .atan2(stress_coefficient.0)
        .to_degrees();
    let magnitude = stress_coefficient.0.hypot(stress_coefficient.1);
    let exact_magnitude = 2.0_f64.sqrt() * 998.0 * nu * amplitude / delta;
    let ratio = magnitude / exact_magnitude;
    println!(
        "{vertical_diffusion}, {nz} layers: largest complex-amplitude error over 0 < z < 5 delta \
         {worst:.3e} U; bed shear stress leads by {lead:.3} deg, amplitude ratio {ratio:.4}"
    );
    (worst, lead, ratio)
}

/// The Stokes layer's errors ([`stokes_layer`]) within 2 % of U, 2 degrees of the 45 degree lead
/// and 2 % of the stress's amplitude.
fn assert_exact_stokes_layer((worst, lead, ratio): (f64, f64, f64)) {
    assert!(worst < 0.02, "velocity amplitude/phase error {worst} U");
    assert!(
        (lead - 45.0).abs() < 2.0,
        "bed shear stress leads by {lead} deg"
    );
    assert!(
        (ratio - 1.0).abs() < 0.02,
        "bed shear stress amplitude ratio {ratio}"
    );
}

/// The Stokes layer's amplitude and phase against the exact solution, its bed stress's 45
/// degree lead and amplitude, on layers of delta / 10 (2 % and 2 degrees).
#[test]
fn stokes_oscillatory_layer_amplitude_phase_and_bed_shear_stress() {
    assert_exact_stokes_layer(stokes_layer(160, "explicit"));
}

/// The same Stokes layer with the vertical stresses stepped implicitly, on layers of delta / 40
/// whose explicit viscous limit, 1 / (4 nu sum_d 1/h_d^2) = 0.1 ms, is a fifth of the step of
/// T / 4000 = 0.5 ms (where explicit stepping is unstable): backward Euler's phase error at
/// w dt = 1.6e-3 is far below the tolerances, which are the explicit test's.
#[test]
fn implicit_vertical_stresses_hold_the_stokes_layer_at_five_times_the_explicit_limit() {
    let nz = 640;
    let nu = 1.0e-3 / 998.0;
    let delta = (2.0 * nu / (std::f64::consts::TAU / 2.0)).sqrt();
    let dz = 16.0 * delta / nz as f64;
    let explicit_limit = 1.0 / (4.0 * nu * (2.0 / 0.002_f64.powi(2) + 1.0 / (dz * dz)));
    assert!(
        2.0 / 4000.0 > 4.5 * explicit_limit,
        "limit {explicit_limit} s"
    );
    assert_exact_stokes_layer(stokes_layer(nz as u32, "implicit"));
}

/// A channel of 5 mm driven by a = 1e-3 m/s^2 through the porosity `porosity` (TOML text).
fn channel_case(top: &str, porosity: &str) -> TestCase {
    TestCase::periodic_box([0.005, 0.005, 0.005], [1, 1, 40], "no_slip", top)
        .set_toml("fluid.porosity", porosity)
        .constant_forcing(1.0e-3)
        .set("time.end", 150.0)
}

#[test]
fn body_force_channel_gives_poiseuille_and_half_parabola() {
    let a = 1.0e-3;
    for top in ["no_slip", "free_slip"] {
        let mut simulation = channel_case(top, "1.0").simulation();
        advance_to(&mut simulation, 150.0);
        let model = &simulation.model.fluid;
        let nu = model.parameters.kinematic_viscosity();
        let h = model.grid.size[2];
        let exact = |z: f64| match top {
            "no_slip" => a / (2.0 * nu) * z * (h - z),
            _ => a / nu * (h * z - 0.5 * z * z),
        };
        let peak = if top == "no_slip" {
            exact(0.5 * h)
        } else {
            exact(h)
        };
        let worst = diagnostics::velocity_profile(model)
            .iter()
            .enumerate()
            .map(|(k, u)| (u - exact(model.grid.z_centre(k + 1))).abs() / peak)
            .fold(0.0, f64::max);
        println!("{top}: largest error {worst:.3e} of the peak velocity");
        assert!(worst < 0.005, "{top}: error {worst}");
    }
}

#[test]
fn porosity_profile_channel_matches_the_one_dimensional_solution() {
    // eps(z) from a smooth bed profile, sampled finely for the case file.
    let h = 0.005;
    let eps = |z: f64| 0.7 + 0.3 * (0.5 * (1.0 + ((z - 0.4 * h) / (0.1 * h)).tanh()));
    let points: Vec<String> = (0..=200)
        .map(|n| {
            let z = h * n as f64 / 200.0;
            format!("[{z}, {}]", eps(z))
        })
        .collect();
    let porosity = format!("{{ profile = [{}] }}", points.join(", "));
    let mut simulation = channel_case("free_slip", &porosity).simulation();
    advance_to(&mut simulation, 150.0);
    let model = &simulation.model.fluid;
    let a = 1.0e-3;
    let nu = model.parameters.kinematic_viscosity();
    // Independent solution of d/dz(eps mu du/dz) = -eps rho a with u(0) = 0 and zero stress at
    // the top: du/dz = (a / nu) (1/eps(z)) int_z^H eps, integrated by the trapezoid rule.
    let samples = 100_000;
    let dz = h / samples as f64;
    let mut above = vec![0.0; samples + 1];
    for n in (0..samples).rev() {
        let z = n as f64 * dz;
        above[n] = above[n + 1] + 0.5 * dz * (eps(z) + eps(z + dz));
    }
    let gradient = |n: usize| a / nu * above[n] / eps(n as f64 * dz);
    let mut exact = vec![0.0; samples + 1];
    for n in 1..=samples {
        exact[n] = exact[n - 1] + 0.5 * dz * (gradient(n - 1) + gradient(n));
    }
    let peak = exact[samples];
    let worst = diagnostics::velocity_profile(model)
        .iter()
        .enumerate()
        .map(|(k, u)| {
            let z = model.grid.z_centre(k + 1);
            let reference = exact[(z / dz).round() as usize];
            (u - reference).abs() / peak
        })
        .fold(0.0, f64::max);
    println!("porosity channel: largest error {worst:.3e} of the peak velocity");
    assert!(worst < 0.005, "error {worst}");
}

#[test]
fn taylor_green_vortex_decays_at_the_exact_rate() {
    let length = 0.01;
    let mut simulation = TestCase::periodic_box(
        [length, length, 0.001],
        [32, 32, 1],
        "free_slip",
        "free_slip",
    )
    .set_toml("fluid.initial_velocity", "{ taylor_green = 1.0e-3 }")
    .set("time.end", 1.0)
    .simulation();
    let nu = simulation.model.fluid.parameters.kinematic_viscosity();
    let k = std::f64::consts::TAU / length;
    let initial = diagnostics::kinetic_energy(&simulation.model.fluid);
    let end = 1.0 / (4.0 * nu * k * k);
    advance_to(&mut simulation, end);
    let ratio = diagnostics::kinetic_energy(&simulation.model.fluid) / initial;
    let exact = (-4.0 * nu * k * k * end).exp();
    println!("Taylor-Green: E/E0 = {ratio:.6}, exact {exact:.6}");
    assert!((ratio / exact - 1.0).abs() < 0.01);
}

#[test]
fn still_water_stays_still_for_every_top_boundary() {
    for top in ["pressure", "free_slip", "no_slip"] {
        let mut simulation = TestCase::slice([0.01, 0.004, 0.01], [16, 4, 16], "no_slip", top)
            .set_toml(
                "fluid.porosity",
                "{ profile = [[0.0, 0.4], [0.004, 0.4], [0.005, 1.0]] }",
            )
            .time(1.0, 1.0e-3)
            .simulation();
        advance_to(&mut simulation, 0.2);
        let model = &simulation.model.fluid;
        let fastest = model
            .velocity
            .iter()
            .flat_map(|component| component.iter())
            .fold(0.0_f64, |m, v| m.max(v.abs()));
        assert!(fastest < 1e-12, "top {top}: |u| reached {fastest:e}");
    }
}

/// The thesis case file itself (50 x 1 x 50 cells, dt = 1e-4 s) to tau = 1: 4e6 steps, about
/// 40 minutes. Run with `cargo test --release -- --ignored`.
#[test]
#[ignore]
fn couette_thesis_case_file_to_tau_one() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/couette.toml");
    let loaded = sheetflow::case::load(&path, &["time.end=400.0".to_string()]).unwrap();
    let mut simulation = sheetflow::simulation::Simulation::from_case(&loaded, None).unwrap();
    let b2_over_nu = 0.02 * 0.02 / simulation.model.fluid.parameters.kinematic_viscosity();
    for tau in [0.01, 0.05, 0.2, 1.0] {
        advance_to(&mut simulation, tau * b2_over_nu);
        let error = couette_error(&simulation);
        println!("thesis case, tau = {tau}: max error {error:.3e} v0");
        assert!(error < 0.01, "tau = {tau}: error {error} v0");
    }
}

/// Depth (m) and driving acceleration (m/s^2) of the open channel of the closure tests.
const CHANNEL_DEPTH: f64 = 0.02;
const CHANNEL_ACCELERATION: f64 = 0.2;

/// The open channel (40 layers, no-slip floor, free-slip lid) under the column closure
/// `closure`, run 30 s to its steady state; asserts the momentum balance that holds whatever
/// the closure: the wall carries the driving force rho a h (within 1e-3).
fn open_channel_at_steady_state(closure: &str) -> sheetflow::simulation::Simulation {
    open_channel_case_at_steady_state(
        closure,
        TestCase::periodic_box(
            [0.002, 0.002, CHANNEL_DEPTH],
            [1, 1, 40],
            "no_slip",
            "free_slip",
        ),
    )
}

/// The open channel of `case` (a box of `CHANNEL_DEPTH`) under `closure`, run to steady state.
fn open_channel_case_at_steady_state(
    closure: &str,
    case: TestCase,
) -> sheetflow::simulation::Simulation {
    let (depth, acceleration) = (CHANNEL_DEPTH, CHANNEL_ACCELERATION);
    let mut simulation = case
        .set("fluid.turbulence", closure)
        .constant_forcing(acceleration)
        .set("time.end", 30.0)
        .simulation();
    advance_to(&mut simulation, 30.0);
    let model = &simulation.model.fluid;
    let wall = diagnostics::bottom_shear_stress(model);
    let driving = model.parameters.density * acceleration * depth;
    println!("{closure}: wall stress {wall:.5} Pa, driving force {driving:.5} Pa");
    assert!((wall / driving - 1.0).abs() < 1e-3, "wall stress {wall}");
    simulation
}

/// A clear open channel (no-slip bottom, free-slip lid at h = 20 mm) driven by a = 0.2 m/s^2
/// with the mixing-length closure. At steady state the wall carries the driving force,
/// tau_b = rho a h (u* = 63 mm/s): a momentum balance that holds whatever the closure. What the
/// closure decides: its length kappa z sqrt(1 - z/h) under the stress tau = rho u*^2 (1 - z/h)
/// gives du/dz = u*/(kappa z), a profile logarithmic over the whole depth,
/// u(z2) - u(z1) = (u*/kappa) ln(z2/z1), and the parabolic eddy viscosity
/// nu_t = kappa u* z (1 - z/h).
#[test]
fn mixing_length_open_channel_gives_the_log_law_and_carries_the_driving_force() {
    let kappa = 0.41;
    let simulation = open_channel_at_steady_state("mixing_length");
    let model = &simulation.model.fluid;
    let depth = CHANNEL_DEPTH;
    let friction_velocity = (CHANNEL_ACCELERATION * depth).sqrt();
    let u = diagnostics::velocity_profile(model);
    let z = |k: usize| model.grid.z_centre(k + 1);
    // Log-law slope between pairs of heights from 4 cells up to the lid's last cells.
    let mut worst: f64 = 0.0;
    for (lower, upper) in [(4, 10), (10, 20), (20, 30), (4, 36)] {
        let expected = friction_velocity / kappa * (z(upper) / z(lower)).ln();
        let measured = u[upper] - u[lower];
        let error = measured / expected - 1.0;
        println!(
            "z {:.2} -> {:.2} mm: du {measured:.4} m/s, log law {expected:.4} m/s ({:+.2} %)",
            1e3 * z(lower),
            1e3 * z(upper),
            100.0 * error
        );
        worst = worst.max(error.abs());
    }
    // Measured 1.1 % at worst (the pair nearest the wall, where the cells are coarsest against
    // z); docs/testing.md states that figure.
    assert!(worst < 0.015, "log-law slope off by {worst}");
    let mut worst_viscosity: f64 = 0.0;
    for k in [8, 20, 32] {
        let zk = z(k);
        let expected = kappa * friction_velocity * zk * (1.0 - zk / depth);
        let measured = model.eddy_viscosity[model.grid.idx(1, 1, k + 1)];
        let error = measured / expected - 1.0;
        println!(
            "z {:.2} mm: nu_t {measured:.4e} m^2/s, parabola {expected:.4e} ({:+.2} %)",
            1e3 * zk,
            100.0 * error
        );
        worst_viscosity = worst_viscosity.max(error.abs());
    }
    // Measured 0.6 % at worst.
    assert!(
        worst_viscosity < 0.01,
        "eddy viscosity off the parabola by {worst_viscosity}"
    );
}

/// The same open channel under the two-phase k–ε column closure (clear water: no drag, no
/// buoyancy). The wall carries the driving force (momentum balance, 1e-3). Above the first
/// layers the closure reaches the standard k–ε's own solution of this channel, computed
/// independently on 400 stretched finite volumes by `scripts/k_epsilon_channel_reference.py`:
/// k at 0.955, 0.963 and 1.015 of the local equilibrium u*^2 (1 - z/h) / sqrt(C_mu) and nu_t at
/// 0.876, 0.823 and 0.843 of the parabola kappa u* z (1 - z/h) (kappa = 0.433, the closure's
/// log-layer constant) at 2.75, 5.25 and 10.25 mm. So the standard k–ε holds the log law only
/// near the floor; over the lower half its eddy viscosity lies 12-18 % under the parabola,
/// and du/dz that much above u*/(kappa z). Bounds: k within 2 %; nu_t within 8 %, what the
/// first layers' point sources cost on this uniform grid (`fluid::k_epsilon`'s log-layer test:
/// up to 6 %).
#[test]
fn k_epsilon_open_channel_carries_the_driving_force_and_matches_the_reference_solution() {
    check_k_epsilon_channel(open_channel_at_steady_state("k_epsilon"));
}

/// The same channel with the bed's length limit (`fluid.bed_length_limit`): over a clear
/// channel's floor the bed is the floor, where the log layer's length kappa z already holds,
/// so the limit leaves the closure's solution within the same bounds of the reference.
#[test]
fn the_bed_length_limit_leaves_the_clear_open_channel_as_it_was() {
    let case = TestCase::periodic_box(
        [0.002, 0.002, CHANNEL_DEPTH],
        [1, 1, 40],
        "no_slip",
        "free_slip",
    )
    .set("fluid.bed_length_limit", true);
    check_k_epsilon_channel(open_channel_case_at_steady_state("k_epsilon", case));
}

/// The k–ε channel's k and nu_t against the reference solution (see above).
fn check_k_epsilon_channel(simulation: sheetflow::simulation::Simulation) {
    let constants = sheetflow::fluid::k_epsilon::KEpsilonConstants::STANDARD;
    let kappa = constants.von_karman();
    let model = &simulation.model.fluid;
    let depth = CHANNEL_DEPTH;
    let friction_velocity = (CHANNEL_ACCELERATION * depth).sqrt();
    let z = |k: usize| model.grid.z_centre(k + 1);
    let column = model.turbulence_column.as_ref().unwrap();
    for (k, reference_k, reference_nu_t) in
        [(5, 0.955, 0.876), (10, 0.963, 0.823), (20, 1.015, 0.843)]
    {
        let shape = 1.0 - z(k) / depth;
        let equilibrium = friction_velocity.powi(2) * shape / constants.c_mu.sqrt();
        let parabola = kappa * friction_velocity * z(k) * shape;
        let k_ratio = column.k[k] / equilibrium;
        let nu_t_ratio = model.eddy_viscosity[model.grid.idx(1, 1, k + 1)] / parabola;
        println!(
            "z {:.2} mm: k / equilibrium {k_ratio:.3} (reference {reference_k}), \
             nu_t / parabola {nu_t_ratio:.3} (reference {reference_nu_t})",
            1e3 * z(k)
        );
        assert!((k_ratio / reference_k - 1.0).abs() < 0.02, "k at {}", z(k));
        assert!(
            (nu_t_ratio / reference_nu_t - 1.0).abs() < 0.08,
            "nu_t at {}",
            z(k)
        );
    }
}

/// A rough turbulent oscillatory boundary layer under the k–ε column closure: a free stream
/// U_0 cos(w t) of U_0 = 1 m/s and T = 5 s (excursion A = U_0 / w = 0.80 m) over the no-slip
/// floor, whose log-law condition makes it hydraulically rough with z_0 = z_1 / e (the first
/// layer's velocity is u*/kappa), k_s = 30 z_0 = 5.5 dz = 4 mm, so A / k_s = 200. After two
/// periods of spin-up the bed stress's amplitude gives the wave friction factor
/// f_w = 2 tau_max / (rho U_0^2), against Swart (1974), f_w = exp(5.213 (k_s/A)^0.194 - 5.977),
/// and Soulsby (1997), f_w = 1.39 (A/z_0)^-0.52; and the stress leads the free stream by less
/// than the laminar 45 degrees (10-20 degrees in the rough turbulent tunnel measurements of
/// Jensen et al. 1989). Bounds: f_w within 25 % of each formula, fits to measurements that
/// scatter by about that much about them (the two differ by 9 % here); the lead within
/// Jensen's range widened by 5 degrees each side.
#[test]
fn k_epsilon_oscillatory_boundary_layer_follows_the_wave_friction_factor() {
    let layer = oscillatory_boundary_layer(1.0, "explicit");
    println!(
        "f_w {:.4} (Swart {:.4}, Soulsby {:.4}); phase lead {:.1} deg",
        layer.friction_factor, layer.swart, layer.soulsby, layer.lead
    );
    // Measured 2026-12-24: f_w 0.0137 (Swart 0.0164, Soulsby 0.0151), lead 17.4 degrees.
    for formula in [layer.swart, layer.soulsby] {
        assert!(
            (layer.friction_factor / formula - 1.0).abs() < 0.25,
            "f_w {} against {formula}",
            layer.friction_factor
        );
    }
    assert!(
        (5.0..25.0).contains(&layer.lead),
        "phase lead {} degrees",
        layer.lead
    );
}

/// The same boundary layer in a column ten layers wide, where the vertical stresses alone set
/// the explicit step, with them stepped implicitly: the step grows to the advective limit
/// (7.5 times fewer steps, measured 2026-12-25: 37 322 and 4978; the explicit run took 38 069
/// while its limit also counted the column's uniform x and y), and the friction factor and
/// the phase lead stay those of the explicit run to 1 % and 1 degree (measured 0.07 % and 0.12
/// degrees; the implicit run's steps are 0.29 degrees apart).
#[test]
fn k_epsilon_oscillatory_boundary_layer_keeps_its_friction_with_implicit_vertical_stresses() {
    let explicit = oscillatory_boundary_layer(10.0, "explicit");
    let implicit = oscillatory_boundary_layer(10.0, "implicit");
    println!("explicit {explicit:?}\nimplicit {implicit:?}");
    assert!(
        implicit.steps * 5 < explicit.steps,
        "steps {} implicit, {} explicit",
        implicit.steps,
        explicit.steps
    );
    let ratio = implicit.friction_factor / explicit.friction_factor;
    assert!((ratio - 1.0).abs() < 0.01, "f_w ratio {ratio}");
    assert!(
        (implicit.lead - explicit.lead).abs() < 1.0,
        "leads {implicit:?} {explicit:?}"
    );
}

/// The wave friction factor of a k–ε oscillatory boundary layer, the formulae's and the bed
/// stress's lead, with the number of steps the run took.
#[derive(Debug)]
struct OscillatoryLayer {
    friction_factor: f64,
    swart: f64,
    soulsby: f64,
    lead: f64,
    steps: u64,
}

/// The rough turbulent oscillatory boundary layer described above, in a column `width` layers
/// wide along x and y, under `time.vertical_diffusion = vertical_diffusion`.
fn oscillatory_boundary_layer(width: f64, vertical_diffusion: &str) -> OscillatoryLayer {
    let (amplitude, period, dz, cells) = (1.0_f64, 5.0_f64, 7.25e-4, 110);
    let omega = 2.0 * std::f64::consts::PI / period;
    let excursion = amplitude / omega;
    let roughness_length = 0.5 * dz / std::f64::consts::E;
    let roughness = 30.0 * roughness_length;
    let mut simulation = TestCase::periodic_box(
        [width * dz, width * dz, dz * cells as f64],
        [1, 1, cells as u32],
        "no_slip",
        "free_slip",
    )
    .set("fluid.turbulence", "k_epsilon")
    .set("forcing.kind", "sinusoidal")
    .set("forcing.amplitude", amplitude)
    .set("forcing.period", period)
    .set("fluid.initial_velocity", "free_stream")
    .set("time.vertical_diffusion", vertical_diffusion)
    .set("time.end", 4.0 * period)
    .simulation();
    let mut samples = Vec::new();
    while simulation.model.fluid.time < 4.0 * period - 1e-9 {
        simulation.step_towards(4.0 * period).unwrap();
        let model = &simulation.model.fluid;
        if model.time > 3.0 * period {
            samples.push((model.time, diagnostics::bottom_shear_stress(model)));
        }
    }
    let density = simulation.model.fluid.parameters.density;
    let (peak_time, peak) = samples
        .iter()
        .copied()
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .unwrap();
    OscillatoryLayer {
        friction_factor: 2.0 * peak / (density * amplitude * amplitude),
        swart: (5.213 * (roughness / excursion).powf(0.194) - 5.977).exp(),
        soulsby: 1.39 * (excursion / roughness_length).powf(-0.52),
        // The free stream peaks at t = 4 T (cos); the stress before it leads.
        lead: (4.0 * period - peak_time) / period * 360.0,
        steps: simulation.model.fluid.steps,
    }
}
