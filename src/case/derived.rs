//! Numbers derived from a case: cell sizes, time-step limits, Reynolds number, Stokes-layer
//! thickness. Printed by `sheetflow check` and used for the initial automatic time step.
//!
//! - advective limit: `dt_adv = CFL / (U / min h)` for the velocity scale U;
//! - viscous limit of the explicit Adams–Bashforth-2 stresses: `dt_visc = 1 / (4 nu sum_d 1/h_d^2)`
//!   (AB2 is stable for real negative eigenvalues down to -1/dt; the largest of the discrete
//!   Laplacian is `4 nu sum 1/h^2`);
//! - Reynolds number `Re = U H / nu` with the water depth H = Lz;
//! - Stokes-layer thickness `delta = sqrt(2 nu / omega)` for a periodic forcing.

use super::schema::{Case, FaceCondition, ForcingKind, InitialVelocity, TimeStep};
use crate::fluid::StepLimit;

/// Derived numbers of a case.
#[derive(Clone, Debug)]
pub struct Derived {
    /// Cell sizes (m).
    pub cell_size: [f64; 3],
    /// Number of cells.
    pub cell_count: usize,
    /// Velocity scale U (m/s) and where it comes from.
    pub velocity_scale: f64,
    pub velocity_source: String,
    /// Kinematic viscosity (m^2/s).
    pub nu: f64,
    /// Advective limit at the case's CFL (s), infinite for a fluid at rest.
    pub advective_dt: f64,
    /// Viscous stability limit (s).
    pub viscous_dt: f64,
    /// The (initial) time step (s) and what sets it.
    pub dt: f64,
    pub dt_reason: String,
    /// Reynolds number U Lz / nu.
    pub reynolds: f64,
    /// Stokes-layer thickness (m) for periodic forcing.
    pub stokes_layer: Option<f64>,
    /// Estimated memory of the fluid fields (bytes).
    pub memory_bytes: f64,
    /// Estimated number of fluid steps to the end time.
    pub estimated_steps: f64,
}

/// Compute the derived numbers of a case whose keys are valid.
pub fn derive(case: &Case) -> Derived {
    let size = case.domain.size;
    let cells = case.domain.cells;
    let h: [f64; 3] = std::array::from_fn(|d| size[d] / cells[d] as f64);
    let nu = case.fluid.viscosity / case.fluid.density;
    let (velocity_scale, velocity_source) = velocity_scale(case, nu);
    let min_h = h.iter().copied().fold(f64::INFINITY, f64::min);
    let advective_dt = if velocity_scale > 0.0 {
        case.time.cfl * min_h / velocity_scale
    } else {
        f64::INFINITY
    };
    let varying = super::grid(case).varying_axes();
    let inverse_h2 = case.time.vertical_diffusion.explicit_inverse_h2(h, varying);
    let viscous_dt = 1.0 / (4.0 * nu * inverse_h2);
    let max_dt = case
        .time
        .max_dt
        .unwrap_or_else(|| super::keys::default_for_end("time.max_dt", case.time.end));
    let (dt, dt_reason) = match case.time.dt {
        TimeStep::Fixed(dt) => (dt, "time.dt".to_string()),
        TimeStep::Auto(_) => {
            // The run's own rule, at the case's velocity scale.
            let (dt, limit) = crate::fluid::automatic_step(
                case.time.cfl,
                velocity_scale / min_h,
                nu,
                inverse_h2,
                max_dt,
            );
            let reason = match limit {
                StepLimit::Advective => {
                    format!("advective CFL {} (adapted during the run)", case.time.cfl)
                }
                StepLimit::Viscous => "viscous limit (0.9 x)".to_string(),
                StepLimit::MaxDt => "time.max_dt".to_string(),
            };
            (dt, reason)
        }
    };
    let stokes_layer = match case.forcing.kind {
        ForcingKind::Sinusoidal | ForcingKind::Stokes2 => case
            .forcing
            .period
            .map(|period| (2.0 * nu / (std::f64::consts::TAU / period)).sqrt()),
        _ => None,
    };
    let cell_count = cells.iter().product::<usize>();
    let padded: f64 = cells.iter().map(|&n| (n + 2) as f64).product();
    Derived {
        cell_size: h,
        cell_count,
        velocity_scale,
        velocity_source,
        nu,
        advective_dt,
        viscous_dt,
        dt,
        dt_reason,
        reynolds: velocity_scale * size[2] / nu,
        stokes_layer,
        memory_bytes: super::memory::FLUID_ARRAYS * 8.0 * padded,
        estimated_steps: (case.time.end / dt).ceil(),
    }
}

/// A velocity scale for the time-step estimate and the Reynolds number: the largest of the
/// case's velocities (the first of equal ones), and what it is.
fn velocity_scale(case: &Case, nu: f64) -> (f64, String) {
    let mut scale = 0.0_f64;
    let mut source = "fluid at rest".to_string();
    let candidates = [
        wall_velocities(case),
        initial_velocity(case),
        free_stream_velocities(case),
        driven_layer_velocity(case, nu),
    ];
    for (value, what) in candidates.into_iter().flatten() {
        if value.abs() > scale {
            scale = value.abs();
            source = what;
        }
    }
    (scale, source)
}

/// The velocities of moving walls and inflows at the bottom and the top.
fn wall_velocities(case: &Case) -> Vec<(f64, String)> {
    let mut velocities = Vec::new();
    for (name, condition) in [
        ("bottom", case.boundaries.bottom),
        ("top", case.boundaries.top),
    ] {
        if let FaceCondition::MovingWall(v) = condition {
            velocities.push((v[0].hypot(v[1]), format!("{name} wall velocity")));
        }
        if let FaceCondition::Inflow(w) = condition {
            velocities.push((w.abs(), format!("{name} inflow velocity")));
        }
    }
    velocities
}

/// The scale of the initial velocity field, where it has one.
fn initial_velocity(case: &Case) -> Vec<(f64, String)> {
    match case.fluid.initial_velocity {
        InitialVelocity::Uniform(u) => vec![(u, "initial velocity".into())],
        InitialVelocity::TaylorGreen(u) => vec![(u, "Taylor-Green amplitude".into())],
        InitialVelocity::LogLaw {
            friction_velocity,
            bed,
            roughness,
        } => vec![(
            friction_velocity / case.fluid.von_karman_constant
                * ((case.domain.size[2] - bed).max(roughness) / roughness).ln(),
            "log-law velocity at the top".into(),
        )],
        _ => Vec::new(),
    }
}

/// The free stream's amplitude of an oscillatory forcing, and with a held current their sum.
fn free_stream_velocities(case: &Case) -> Vec<(f64, String)> {
    let forcing = &case.forcing;
    let mut velocities = Vec::new();
    match forcing.kind {
        ForcingKind::Sinusoidal => velocities.push((
            forcing.amplitude.unwrap_or(0.0),
            "free-stream amplitude".into(),
        )),
        ForcingKind::Stokes2 => velocities.push((
            forcing.u1.unwrap_or(0.0).abs() + forcing.u2.unwrap_or(0.0).abs(),
            "free-stream amplitude U1 + U2".into(),
        )),
        _ => {}
    }
    if let Some(current) = forcing.current {
        let amplitude = match forcing.kind {
            ForcingKind::Sinusoidal => forcing.amplitude.unwrap_or(0.0).abs(),
            ForcingKind::Stokes2 => {
                forcing.u1.unwrap_or(0.0).abs() + forcing.u2.unwrap_or(0.0).abs()
            }
            _ => 0.0,
        };
        velocities.push((
            current.abs() + amplitude,
            "held current plus the free-stream amplitude".into(),
        ));
    }
    velocities
}

/// The velocity of a layer driven by a steady body force (constant, mean or slope): its
/// laminar centreline velocity, capped by a turbulent estimate of 20 friction velocities
/// u* = sqrt(a H).
fn driven_layer_velocity(case: &Case, nu: f64) -> Vec<(f64, String)> {
    let forcing = &case.forcing;
    let steady = forcing.mean_acceleration
        + crate::forcing::tilted_gravity(forcing.slope)[0]
        + if forcing.kind == ForcingKind::Constant {
            forcing.acceleration.unwrap_or(0.0)
        } else {
            0.0
        };
    if steady == 0.0 {
        return Vec::new();
    }
    let depth = case.domain.size[2];
    let closed_top = matches!(
        case.boundaries.top,
        FaceCondition::NoSlip | FaceCondition::MovingWall(_)
    );
    let laminar = if closed_top {
        steady.abs() * depth * depth / (8.0 * nu)
    } else {
        steady.abs() * depth * depth / (2.0 * nu)
    };
    let turbulent = 20.0 * (steady.abs() * depth).sqrt();
    if laminar <= turbulent {
        vec![(
            laminar,
            "laminar velocity of the body-force driven layer".into(),
        )]
    } else {
        vec![(
            turbulent,
            "20 u* of the body-force driven layer, u* = sqrt(a H)".into(),
        )]
    }
}
