//! The fluid of a case: its checks (viscosity and density, the closure's boundaries, the
//! stratification, a prescribed porosity, the initial velocity) and the fluid parameters built
//! from it.

use super::*;

pub(super) fn check_fluid(case: &Case, checks: &mut Checks) {
    let fluid = &case.fluid;
    checks.key("fluid.density", fluid.density);
    checks.key("fluid.viscosity", fluid.viscosity);
    checks.key("fluid.smagorinsky_constant", fluid.smagorinsky_constant);
    checks.key("fluid.vreman_constant", fluid.vreman_constant);
    checks.key("fluid.von_karman_constant", fluid.von_karman_constant);
    check_closure_boundaries(case, checks);
    check_stratification(case, checks);
    check_bed_length_limit(case, checks);
    check_bed_wall_damping(case, checks);
    checks.key("fluid.pressure_tolerance", fluid.pressure_tolerance);
    check_porosity(&fluid.porosity, checks);
    check_initial_velocity(case, checks);
}

/// The column closures (mixing length, k–ε) run from a wall at the bottom to an open top.
pub(super) fn check_closure_boundaries(case: &Case, checks: &mut Checks) {
    let fluid = &case.fluid;
    let name = match fluid.turbulence {
        Turbulence::MixingLength => "mixing_length",
        Turbulence::KEpsilon => "k_epsilon",
        _ => return,
    };
    {
        let b = &case.boundaries;
        if !matches!(
            b.bottom,
            FaceCondition::NoSlip | FaceCondition::MovingWall(_) | FaceCondition::Inflow(_)
        ) || !matches!(b.top, FaceCondition::FreeSlip | FaceCondition::Pressure)
        {
            checks.fail(format!(
                "fluid.turbulence = \"{name}\" is a column closure from a wall at the bottom to \
                 an open top: it needs boundaries.bottom = \"no_slip\" (or a moving wall or \
                 inflow) and boundaries.top = \"free_slip\" or \"pressure\" (got bottom = {}, \
                 top = {})",
                describe(b.bottom),
                describe(b.top)
            ));
        }
    }
}

/// The stratification damping shortens the mixing length by the coupled grains' gradient.
pub(super) fn check_stratification(case: &Case, checks: &mut Checks) {
    if !case.fluid.stratification_damping {
        return;
    }
    if case.fluid.turbulence != Turbulence::MixingLength {
        checks.fail(
            "fluid.stratification_damping = true damps the mixing length: it needs \
             fluid.turbulence = \"mixing_length\""
                .into(),
        );
    }
    if case.particles.is_none() || case.coupling.is_none() {
        checks.fail(
            "fluid.stratification_damping = true needs grains coupled to the fluid (a \
             [particles] and a [coupling] table): their concentration sets the stratification"
                .into(),
        );
    }
}

/// The bed's wall damping refines the bed's length limit, and its roughness is the grains'.
pub(super) fn check_bed_wall_damping(case: &Case, checks: &mut Checks) {
    if !case.fluid.bed_wall_damping {
        return;
    }
    if !case.fluid.bed_length_limit {
        checks.fail(
            "fluid.bed_wall_damping = true damps the k–ε closure's length over the bed: it \
             needs fluid.bed_length_limit = true"
                .into(),
        );
    }
    if case.particles.is_none() || case.coupling.is_none() {
        checks.fail(
            "fluid.bed_wall_damping = true needs grains coupled to the fluid (a [particles] \
             and a [coupling] table): their size sets the bed's roughness"
                .into(),
        );
    }
}

/// The bed's length limit bounds the k–ε closure's length scale.
pub(super) fn check_bed_length_limit(case: &Case, checks: &mut Checks) {
    if case.fluid.bed_length_limit && case.fluid.turbulence != Turbulence::KEpsilon {
        checks.fail(
            "fluid.bed_length_limit = true bounds the k–ε closure's length scale: it needs \
             fluid.turbulence = \"k_epsilon\""
                .into(),
        );
    }
}

/// A uniform porosity, or a profile eps(z) of increasing heights.
pub(super) fn check_porosity(porosity: &Porosity, checks: &mut Checks) {
    match porosity {
        Porosity::Uniform(eps) => checks.key("fluid.porosity", *eps),
        Porosity::Profile { profile } => {
            if profile.is_empty() {
                checks.fail(
                    "fluid.porosity.profile is empty: give at least one [z, eps] point".into(),
                );
            }
            for (n, [z, eps]) in profile.iter().enumerate() {
                checks.key_as(
                    &format!("fluid.porosity.profile[{n}] eps"),
                    "fluid.porosity",
                    *eps,
                );
                if !z.is_finite() {
                    checks.fail(format!(
                        "fluid.porosity.profile[{n}] z = {z}: not a finite height"
                    ));
                }
                if n > 0 && *z <= profile[n - 1][0] {
                    checks.fail(format!(
                        "fluid.porosity.profile[{n}] z = {z}: heights must increase (previous {})",
                        profile[n - 1][0]
                    ));
                }
            }
        }
    }
}

/// The initial velocity and what it needs of the boundaries.
pub(super) fn check_initial_velocity(case: &Case, checks: &mut Checks) {
    let fluid = &case.fluid;
    match fluid.initial_velocity {
        InitialVelocity::LogLaw {
            friction_velocity,
            bed,
            roughness,
        } => {
            let height = case.domain.size[2];
            checks.key(
                "fluid.initial_velocity.log_law.friction_velocity",
                friction_velocity,
            );
            checks.range(
                "fluid.initial_velocity.log_law.bed",
                bed,
                0.0,
                height,
                false,
            );
            checks.range(
                "fluid.initial_velocity.log_law.roughness",
                roughness,
                0.0,
                height,
                true,
            );
        }
        InitialVelocity::Linear => {
            if !matches!(case.boundaries.top, FaceCondition::MovingWall(_)) {
                checks.fail(
                    "fluid.initial_velocity = \"linear\" needs boundaries.top = { moving_wall = [...] }: \
                     the profile runs from 0 at the bottom to the wall velocity"
                        .into(),
                );
            }
        }
        InitialVelocity::Uniform(u) => {
            if !u.is_finite() || u.abs() > 100.0 {
                checks.fail(format!(
                    "fluid.initial_velocity.uniform = {u} is out of range: allowed [-100, 100] m/s"
                ));
            }
        }
        InitialVelocity::TaylorGreen(amplitude) => {
            if case.boundaries.x != FaceCondition::Periodic
                || case.boundaries.y != FaceCondition::Periodic
            {
                checks.fail(
                    "fluid.initial_velocity = { taylor_green = ... } needs boundaries.x and boundaries.y = \"periodic\""
                        .into(),
                );
            }
            checks.key("fluid.initial_velocity.taylor_green", amplitude);
        }
        InitialVelocity::FreeStream => {
            let has_free_stream = match case.forcing.kind {
                ForcingKind::Sinusoidal | ForcingKind::Stokes2 => true,
                ForcingKind::Table => case.forcing.column == Some(TableColumnName::Velocity),
                ForcingKind::None | ForcingKind::Constant => false,
            };
            if !has_free_stream {
                checks.fail(
                    "fluid.initial_velocity = \"free_stream\" needs a forcing with a free stream: \
                     kind = \"sinusoidal\", \"stokes2\" or a \"table\" with column = \"velocity\""
                        .into(),
                );
            }
        }
        InitialVelocity::Rest => {}
    }
}

/// The fluid parameters of a validated case.
pub fn fluid_parameters(case: &Case) -> FluidParameters {
    let fluid = &case.fluid;
    FluidParameters {
        density: fluid.density,
        viscosity: fluid.viscosity,
        turbulence: fluid.turbulence,
        turbulence_constants: TurbulenceConstants {
            smagorinsky: fluid.smagorinsky_constant,
            vreman: fluid.vreman_constant,
            von_karman: fluid.von_karman_constant,
            stratification: stratification(case),
            grains: coupled_grains(case),
            bed_length_limit: fluid.bed_length_limit,
            bed_wall_roughness: bed_wall_roughness(case),
        },
        solver: fluid.pressure_solver,
        pressure_tolerance: fluid.pressure_tolerance,
        vertical_diffusion: case.time.vertical_diffusion,
    }
}

/// The stratification of a case's grains, when `fluid.stratification_damping` is on (a
/// validated case has grains then).
pub(super) fn stratification(case: &Case) -> Option<Stratification> {
    let particles = case.particles.as_ref()?;
    case.fluid.stratification_damping.then(|| Stratification {
        density_excess: particles.density / case.fluid.density - 1.0,
        gravity: crate::forcing::GRAVITY,
    })
}

/// The roughness k_s = 2.5 D50 (m) of the bed's grains (Nikuradse's flat bed of grains), when
/// `fluid.bed_wall_damping` is on (a validated case has grains then).
fn bed_wall_roughness(case: &Case) -> Option<f64> {
    let particles = case.particles.as_ref()?;
    case.fluid
        .bed_wall_damping
        .then(|| 2.5 * super::dem::median_diameter(particles))
}

/// The coupled grains' density ratio and gravity, which the k–ε closure's drag damping and
/// buoyancy need; None without grains coupled to the fluid.
pub(super) fn coupled_grains(case: &Case) -> Option<GrainProperties> {
    let particles = case.particles.as_ref()?;
    case.coupling.as_ref()?;
    Some(GrainProperties {
        density_ratio: particles.density / case.fluid.density,
        gravity: crate::forcing::GRAVITY,
    })
}

/// Porosity at height z (m) from the case's uniform value or piecewise-linear profile
/// (constant beyond its ends).
pub fn porosity_at(porosity: &Porosity, z: f64) -> f64 {
    match porosity {
        Porosity::Uniform(eps) => *eps,
        Porosity::Profile { profile } => {
            let upper = profile.partition_point(|point| point[0] <= z);
            if upper == 0 {
                return profile[0][1];
            }
            if upper == profile.len() {
                return profile[profile.len() - 1][1];
            }
            let [z0, e0] = profile[upper - 1];
            let [z1, e1] = profile[upper];
            e0 + (z - z0) / (z1 - z0) * (e1 - e0)
        }
    }
}

/// The initial fluid velocity of a case (`fluid.initial_velocity`) as component (0-2) and face
/// position (m) to velocity (m/s): at rest, linear up to a moving lid, the forcing's free stream
/// `free_stream` (m/s) or a uniform stream along x, the log law u*/kappa ln((z - bed)/z0) above
/// a bed, or a Taylor–Green vortex.
pub fn initial_velocity(case: &Case, free_stream: f64) -> impl Fn(usize, [f64; 3]) -> f64 {
    let size = case.domain.size;
    let initial = case.fluid.initial_velocity;
    let top_velocity = match case.boundaries.top {
        FaceCondition::MovingWall(v) => v,
        _ => [0.0; 3],
    };
    let kappa = case.fluid.von_karman_constant;
    move |component, [x, y, z]| match initial {
        InitialVelocity::Rest => 0.0,
        InitialVelocity::Linear => top_velocity[component] * z / size[2],
        InitialVelocity::FreeStream => {
            if component == 0 {
                free_stream
            } else {
                0.0
            }
        }
        InitialVelocity::Uniform(u) => {
            if component == 0 {
                u
            } else {
                0.0
            }
        }
        InitialVelocity::LogLaw {
            friction_velocity,
            bed,
            roughness,
        } => {
            if component == 0 && z - bed > roughness {
                friction_velocity / kappa * ((z - bed) / roughness).ln()
            } else {
                0.0
            }
        }
        InitialVelocity::TaylorGreen(amplitude) => {
            let kx = std::f64::consts::TAU / size[0];
            let ky = std::f64::consts::TAU / size[1];
            match component {
                0 => amplitude * (kx * x).sin() * (ky * y).cos(),
                1 => -amplitude * kx / ky * (kx * x).cos() * (ky * y).sin(),
                _ => 0.0,
            }
        }
    }
}
