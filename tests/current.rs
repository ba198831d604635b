//! A held mean current (`forcing.current`): in a clear open channel with a mixing-length closure
//! the controller finds the mean pressure gradient that holds the velocity under the lid at its
//! target, and at the steady state that gradient carries the wall stress, rho a H = tau_wall
//! (the column's momentum balance).

mod common;

use common::TestCase;

#[test]
fn the_controller_holds_the_current_and_the_gradient_carries_the_wall_stress() {
    let depth = 0.02;
    let mut simulation =
        TestCase::periodic_box([0.01, 0.005, depth], [2, 1, 40], "no_slip", "free_slip")
            .set("fluid.turbulence", "mixing_length")
            .set("forcing.current", 0.3)
            .set("forcing.current_time_scale", 0.25)
            .set("time.end", 4.0)
            .set("time.dt", "auto")
            .set("time.max_dt", 2e-3)
            .simulation();
    common::advance_to(&mut simulation, 3.0);
    let impulse = simulation.model.current.as_ref().unwrap().impulse();
    common::advance_to(&mut simulation, 4.0);
    let acceleration = simulation.model.current.as_ref().unwrap().impulse() - impulse;
    let model = &simulation.model.fluid;
    let lid = sheetflow::diagnostics::plane_average(model, &model.velocity[0], model.grid.n[2]);
    let wall = sheetflow::diagnostics::bottom_shear_stress(model);
    let carried = model.parameters.density * acceleration * depth;
    println!("lid {lid:.5} m/s; rho a H = {carried:.5} Pa, wall stress {wall:.5} Pa");
    assert!((lid - 0.3).abs() < 1e-3 * 0.3, "lid velocity {lid}");
    assert!((carried / wall - 1.0).abs() < 0.01, "{carried} vs {wall}");
}
