//! The `[coupling]` table: validation and the coupling parameters of a case.

use super::Checks;
use super::dem::median_diameter;
use super::schema::Case;
use crate::coupling::CouplingParameters;
use crate::coupling::kernel::Kernel;
use crate::fluid::turbulence::Turbulence;
use crate::particles::Lubrication;

pub(super) fn check(case: &Case, checks: &mut Checks) {
    let Some(coupling) = &case.coupling else {
        return;
    };
    let Some(particles) = &case.particles else {
        checks.fail("[coupling] is given but there is no [particles] table".into());
        return;
    };
    checks.key("coupling.kernel_width", coupling.kernel_width);
    if coupling.turbulent_dispersion && case.fluid.turbulence == Turbulence::None {
        checks.fail(
            "coupling.turbulent_dispersion needs an eddy-viscosity closure: fluid.turbulence = \"mixing_length\", \"smagorinsky\" or \"vreman\"".into(),
        );
    }
    checks.key("coupling.drag_factor", coupling.drag_factor);
    checks.key("coupling.min_porosity", coupling.min_porosity);
    checks.key("coupling.added_mass", coupling.added_mass);
    checks.range(
        "coupling.lubrication_max_gap",
        coupling.lubrication_max_gap,
        0.0,
        particles.skin,
        true,
    );
    checks.range(
        "coupling.lubrication_min_gap",
        coupling.lubrication_min_gap,
        0.0,
        coupling.lubrication_max_gap,
        true,
    );
    let width = coupling.kernel_width * median_diameter(particles);
    let h = case.domain.size.iter().zip(&case.domain.cells);
    for (axis, (size, cells)) in h.enumerate() {
        let cell = size / *cells as f64;
        if width / cell > Kernel::max_half_width_cells() {
            checks.fail(format!(
                "coupling.kernel_width = {} diameters is {:.1} cells along axis {axis}: at most {} \
                 cells are supported; use coarser cells or a narrower kernel",
                coupling.kernel_width,
                width / cell,
                Kernel::max_half_width_cells()
            ));
        }
    }
}

/// The coupling parameters of a valid case, or None when it has no `[coupling]`.
pub fn coupling_parameters(case: &Case) -> Option<CouplingParameters> {
    let coupling = case.coupling.as_ref()?;
    let diameter = median_diameter(case.particles.as_ref()?);
    Some(CouplingParameters {
        drag: coupling.drag,
        mode: coupling.mode,
        kernel_width: coupling.kernel_width * diameter,
        seen_fluid: coupling.seen_fluid,
        porosity_rate: coupling.porosity_rate,
        min_porosity: coupling.min_porosity,
        added_mass: coupling.added_mass,
        lift: coupling.lift,
        drag_factor: coupling.drag_factor,
        dispersion_seed: coupling
            .turbulent_dispersion
            .then(|| case.particles.as_ref().map_or(1, |p| p.seed)),
    })
}

/// The lubrication force of a valid case, or None when it is off.
pub fn lubrication(case: &Case) -> Option<Lubrication> {
    let coupling = case
        .coupling
        .as_ref()
        .filter(|coupling| coupling.lubrication)?;
    let diameter = median_diameter(case.particles.as_ref()?);
    Some(Lubrication {
        viscosity: case.fluid.viscosity,
        min_gap: coupling.lubrication_min_gap * diameter,
        max_gap: coupling.lubrication_max_gap * diameter,
    })
}

/// Advice: cells finer than two diameters make the self-induced velocity error grow
/// (docs/theory.md §7). What counts is the volume a grain's force is spread over, so the size
/// compared is the side of a cube of one cell's volume (flat cells of 1 D x 4 D x 4 D are fine).
pub(super) fn warnings(case: &Case) -> Vec<String> {
    let (Some(_), Some(particles)) = (&case.coupling, &case.particles) else {
        return Vec::new();
    };
    let diameter = median_diameter(particles);
    let smallest = (0..3)
        .map(|d| case.domain.size[d] / case.domain.cells[d] as f64)
        .product::<f64>()
        .cbrt();
    if smallest < 2.0 * diameter {
        vec![format!(
            "cells of {smallest:.3e} m (cube root of the cell volume) are finer than 2 grain diameters ({:.3e} m): the fluid \
             velocity at a grain then contains much of its own disturbance and the drag is \
             underestimated; cells of 3-4 D are best",
            2.0 * diameter
        )]
    } else {
        Vec::new()
    }
}
