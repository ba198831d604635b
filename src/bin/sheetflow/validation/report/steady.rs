//! The checks and figures of a steady run: transport against its band or reference, the
//! solid-fraction and velocity profiles, the Reynolds stress of the closure.

use super::*;

/// The profile numbers of one side (model or measurement), from the same definitions: the
/// still-bed level of the grain velocity and the top of the sheet layer (phi = 0.08).
pub(super) struct ProfileNumbers {
    still_bed: f64,
    sheet_top: f64,
}

pub(super) fn profile_numbers(
    phi_z: &[f64],
    phi: &[f64],
    velocity_z: &[f64],
    velocity: &[f64],
    reference_speed: f64,
) -> ProfileNumbers {
    ProfileNumbers {
        still_bed: metrics::still_bed_level(velocity_z, velocity, reference_speed),
        sheet_top: metrics::highest_crossing(
            phi_z,
            phi,
            sheetflow::diagnostics::sediment::SHEET_TOP_CONCENTRATION,
        ),
    }
}

/// The measured profile of a steady case: heights (m, in the source's axis), solid fraction,
/// and its still-bed level and sheet top from the grains' velocities.
fn measured_profile(
    reference: &ProfileReference,
    data: &Path,
) -> Result<(Vec<f64>, Vec<f64>, ProfileNumbers), String> {
    let table = data::read(data, &reference.source)?;
    let measured_z: Vec<f64> = table
        .numbers(reference.z)?
        .iter()
        .map(|z| z * reference.z_scale)
        .collect();
    let measured_phi = table.numbers(reference.phi)?;
    let (grain_source, grain_z, grain_u, _) = &reference.velocities[0];
    let grains = data::read(data, grain_source)?;
    let grain_z: Vec<f64> = grains
        .numbers(grain_z)?
        .iter()
        .map(|z| z * reference.z_scale)
        .collect();
    let grain_u = grains.numbers(grain_u)?;
    let measured = profile_numbers(
        &measured_z,
        &measured_phi,
        &grain_z,
        &grain_u,
        metrics::largest(&grain_u),
    );
    Ok((measured_z, measured_phi, measured))
}

/// The model's grain-resolved profile of a steady case averaged over `window` (s), and its
/// still-bed level and sheet top.
fn model_profile(
    case: &ValidationCase,
    reference: &ProfileReference,
    run: &Run,
    window: [f64; 2],
) -> Result<(profiles::FineProfiles, ProfileNumbers), String> {
    let diameter = case.column.material.diameter;
    let size = run.case.domain.size;
    let fine = profiles::averaged_profiles(
        &run.directory,
        PROFILE_SLAB_GRAINS * diameter,
        size,
        window[0],
        window[1],
    )?;
    let model_speed = match reference.moving_reference {
        MovingReference::Grains => metrics::largest(&fine.grain_velocity),
        MovingReference::FluidAbove => metrics::largest(&run.mean_profile("u", window)?.1),
    };
    let model = profile_numbers(
        &fine.z,
        &fine.phi,
        &fine.z,
        &fine.grain_velocity,
        model_speed,
    );
    Ok((fine, model))
}

pub(super) fn steady(
    case: &ValidationCase,
    reference: &ProfileReference,
    run: &Run,
    data: &Path,
    evaluation: &mut Evaluation,
) -> Result<(), String> {
    let end = run.end();
    let window = [0.5 * case.column.end_time().min(end), end];
    evaluation.notes.push(format!(
        "averaged over t = {:.2} to {:.2} s",
        window[0], window[1]
    ));
    let times = run.column("time")?;
    let q_star = metrics::time_mean(&times, &run.column("phi")?, window);
    let theta = metrics::time_mean(&times, &run.column("theta")?, window);
    evaluation.notes.push(format!(
        "model: bed Shields number theta = {theta:.3} (tau_bed at the initial still bed), q* = {q_star:.3}"
    ));
    let (measured_z, measured_phi, measured) = measured_profile(reference, data)?;
    let (fine, model) = model_profile(case, reference, run, window)?;
    let model_height = (model.sheet_top - model.still_bed) * 1e3;
    let measured_height = (measured.sheet_top - measured.still_bed) * 1e3;
    evaluation.notes.push(format!(
        "still-bed level (where the grain velocity reaches {:.0} % of the largest {} velocity): model z = {:.2} mm, measured z = {:.2} mm in the source's axis; heights are compared from there up",
        100.0 * metrics::MOVING_FRACTION,
        match reference.moving_reference {
            MovingReference::Grains => "grain",
            MovingReference::FluidAbove => "fluid",
        },
        model.still_bed * 1e3,
        measured.still_bed * 1e3
    ));
    evaluation.notes.push(format!(
        "phi = 0.08 lies {model_height:.2} mm (model) and {measured_height:.2} mm (measured, same definition) above the still bed; {} snapshots averaged",
        fine.snapshots
    ));
    let shifted_model: Vec<f64> = fine.z.iter().map(|z| z - model.still_bed).collect();
    let shifted_measured: Vec<f64> = measured_z.iter().map(|z| z - measured.still_bed).collect();
    let (rms, count) = metrics::rms_difference(
        &shifted_measured,
        &measured_phi,
        &shifted_model,
        &fine.phi,
        [0.0, measured.sheet_top - measured.still_bed],
    );
    evaluation.notes.push(format!(
        "RMS of phi(z) - phi_measured(z) over the sheet layer: {rms:.4} at {count} measured heights"
    ));
    if let Some(check) = check(case, "q_star") {
        evaluation.checks.push(judge(check, check.measured, q_star));
    }
    if let Some(check) = check(case, "z_phi_008") {
        evaluation.notes.push(format!(
            "the source states z(phi = 0.08) = {} mm above its z = 0; the check uses the same still-bed definition on both profiles",
            check.measured
        ));
        evaluation
            .checks
            .push(judge(check, measured_height, model_height));
    }
    if let Some(check) = check(case, "phi_rms") {
        evaluation.checks.push(judge(check, 0.0, rms));
    }
    steady_figures(
        reference,
        data,
        run,
        &fine,
        [&measured, &model],
        window,
        evaluation,
    )
}

/// The measured velocity profiles of a steady case, on heights above the measured still bed
/// `still_bed` (m) in mm.
fn measured_velocities(
    reference: &ProfileReference,
    data: &Path,
    still_bed: f64,
) -> Result<Vec<Series>, String> {
    let mut series = Vec::new();
    for (source, z_column, u_column, label) in &reference.velocities {
        let table = data::read(data, source)?;
        let z = table.numbers(z_column)?;
        let u = table.numbers(u_column)?;
        series.push(Series {
            label: (*label).to_string(),
            points: z
                .iter()
                .zip(&u)
                .map(|(z, u)| (*u, (z * reference.z_scale - still_bed) * 1e3))
                // A DEM profile writes 0 where it has no grains: above the bed that is no datum.
                .filter(|(u, height)| *u != 0.0 || *height <= 0.0)
                .collect(),
        });
    }
    Ok(series)
}

pub(super) fn steady_figures(
    reference: &ProfileReference,
    data: &Path,
    run: &Run,
    fine: &FineProfiles,
    [measured, model]: [&ProfileNumbers; 2],
    window: [f64; 2],
    evaluation: &mut Evaluation,
) -> Result<(), String> {
    let table = data::read(data, &reference.source)?;
    let measured_z = table.numbers(reference.z)?;
    let measured_phi = table.numbers(reference.phi)?;
    let millimetres_above = |z: f64, top: f64| (z - top) * 1e3;
    let measured_z: Vec<f64> = measured_z.iter().map(|z| z * reference.z_scale).collect();
    let phi_plot = profile_plot(
        format!("{}: solid fraction", evaluation.name),
        "phi (-)",
        ("sheetflow", &fine.z, &fine.phi, model.still_bed),
        (&measured_z, &measured_phi, measured.still_bed),
    );
    let (fluid_z, fluid_u) = run.mean_profile("u", window)?;
    let velocity_measured = measured_velocities(reference, data, measured.still_bed)?;
    let velocity_plot = LinePlot {
        title: format!("{}: velocity", evaluation.name),
        x_label: "u (m/s)".into(),
        y_label: "z above the still bed (mm)".into(),
        series: vec![
            Series {
                label: "sheetflow fluid".into(),
                points: fluid_z
                    .iter()
                    .zip(&fluid_u)
                    .map(|(z, u)| (*u, millimetres_above(*z, model.still_bed)))
                    .collect(),
            },
            Series {
                label: "sheetflow grains".into(),
                points: fine
                    .z
                    .iter()
                    .zip(&fine.grain_velocity)
                    .filter(|(_, u)| u.is_finite())
                    .map(|(z, u)| (*u, millimetres_above(*z, model.still_bed)))
                    .collect(),
            },
        ],
        log_x: false,
        dots: false,
        measured: velocity_measured,
    };
    write_figure(&run.directory, "validation_phi.png", &phi_plot, evaluation)?;
    write_figure(
        &run.directory,
        "validation_velocity.png",
        &velocity_plot,
        evaluation,
    )?;
    if let Some(source) = &reference.reynolds_stress {
        let levels = [measured, model];
        stress_figure(
            source,
            reference.z_scale,
            data,
            run,
            levels,
            window,
            evaluation,
        )?;
    }
    Ok(())
}

/// A profile figure on heights above each profile's still bed (mm): the model's curve
/// `(label, z, value, still bed)` and the measured points `(z, value, still bed)`, heights in m.
pub(super) fn profile_plot(
    title: String,
    x_label: &str,
    (label, model_z, model_values, model_bed): (&str, &[f64], &[f64], f64),
    (measured_z, measured_values, measured_bed): (&[f64], &[f64], f64),
) -> LinePlot {
    let points = |z: &[f64], values: &[f64], bed: f64| {
        z.iter()
            .zip(values)
            .map(|(z, value)| (*value, (z - bed) * 1e3))
            .collect()
    };
    LinePlot {
        title,
        x_label: x_label.into(),
        y_label: "z above the still bed (mm)".into(),
        series: vec![Series {
            label: label.into(),
            points: points(model_z, model_values, model_bed),
        }],
        log_x: false,
        dots: false,
        measured: vec![Series {
            label: "measured".into(),
            points: points(measured_z, measured_values, measured_bed),
        }],
    }
}

/// The closure's Reynolds shear stress of the model's time-mean flow beside a measured
/// -<u'w'>(z), on heights above each profile's still bed; skipped (with a note) unless the run
/// uses the mixing length.
pub(super) fn stress_figure(
    (source, z_column, stress_column): &(data::Source, &'static str, &'static str),
    z_scale: f64,
    data: &Path,
    run: &Run,
    [measured, model]: [&ProfileNumbers; 2],
    window: [f64; 2],
    evaluation: &mut Evaluation,
) -> Result<(), String> {
    let fluid = &run.case.fluid;
    if fluid.turbulence != sheetflow::fluid::turbulence::Turbulence::MixingLength {
        evaluation
            .notes
            .push("no Reynolds stress figure: the run does not use the mixing length".into());
        return Ok(());
    }
    let table = data::read(data, source)?;
    let measured_z: Vec<f64> = table
        .numbers(z_column)?
        .iter()
        .map(|z| z * z_scale)
        .collect();
    let measured_stress = table.numbers(stress_column)?;
    let (z, u) = run.mean_profile("u", window)?;
    let (_, c) = run.mean_profile("c", window)?;
    let constants = sheetflow::case::fluid_parameters(&run.case).turbulence_constants;
    let model_stress = closure_reynolds_stress(&z, &u, &c, &constants);
    evaluation.notes.push(format!(
        "Reynolds shear stress: largest {:.2e} m^2/s^2 (model, the mixing length's l^2 (dU/dz)^2 of the mean flow), {:.2e} m^2/s^2 (measured)",
        metrics::largest(&model_stress),
        metrics::largest(&measured_stress)
    ));
    let plot = profile_plot(
        format!("{}: Reynolds shear stress", evaluation.name),
        "-<u'w'> (m^2/s^2)",
        (
            "sheetflow closure, mean flow",
            &z,
            &model_stress,
            model.still_bed,
        ),
        (&measured_z, &measured_stress, measured.still_bed),
    );
    write_figure(
        &run.directory,
        "validation_reynolds_stress.png",
        &plot,
        evaluation,
    )
}

/// The mixing length's Reynolds shear stress `nu_t dU/dz` (m^2/s^2) of a mean profile `u(z)`
/// (m/s) on cell centres `z` (m, a uniform column from a wall at z = 0) with the solid
/// fraction `c(z)`: `nu_t` as the closure forms it (`column_eddy_viscosities`, with the
/// run's `constants`), `dU/dz` by central differences (one-sided at the ends).
pub(super) fn closure_reynolds_stress(
    z: &[f64],
    u: &[f64],
    c: &[f64],
    constants: &TurbulenceConstants,
) -> Vec<f64> {
    if z.len() < 2 {
        return vec![0.0; z.len()];
    }
    let dz = z[1] - z[0];
    let porosity: Vec<f64> = c.iter().map(|c| 1.0 - c).collect();
    let last = z.len() - 1;
    let shear: Vec<f64> = (0..z.len())
        .map(|k| {
            let (below, above) = (k.saturating_sub(1), (k + 1).min(last));
            (u[above] - u[below]) / (z[above] - z[below])
        })
        .collect();
    let rates: Vec<f64> = shear.iter().map(|s| s.abs()).collect();
    column_eddy_viscosities(&porosity, &rates, dz, constants)
        .iter()
        .zip(&shear)
        .map(|(nu_t, shear)| nu_t * shear)
        .collect()
}

pub(super) fn write_figure(
    run: &Path,
    name: &str,
    plot: &LinePlot,
    evaluation: &mut Evaluation,
) -> Result<(), String> {
    let relative = format!("plots/{name}");
    let path = run.join(&relative);
    let image = plot
        .render()
        .map_err(|error| format!("cannot draw {}: {error}", path.display()))?;
    write_atomic(&path, &image)
        .map_err(|error| format!("cannot write {}: {error}", path.display()))?;
    evaluation.figures.push(relative);
    Ok(())
}

/// Phi beside the Wong & Parker to Meyer-Peter & Mueller band at the run's mean Shields number.
pub(super) fn band(
    case: &ValidationCase,
    run: &Run,
    evaluation: &mut Evaluation,
) -> Result<(), String> {
    let end = run.end();
    let window = [0.5 * case.column.end_time().min(end), end];
    let times = run.column("time")?;
    let phi = metrics::time_mean(&times, &run.column("phi")?, window);
    let theta = metrics::time_mean(&times, &run.column("theta")?, window);
    let (low, high) = (
        sheetflow::formulae::steady::wong_parker(theta),
        sheetflow::formulae::steady::meyer_peter_muller(theta),
    );
    evaluation.notes.push(format!(
        "averaged over t = {:.2} to {:.2} s: theta = {theta:.3} (target {}), Phi = {phi:.3}; Wong & Parker {low:.3}, Meyer-Peter & Mueller {high:.3} at that theta",
        window[0], window[1], case.column.shields
    ));
    let check = case.checks.first().ok_or("a band case has its check")?;
    let at_theta = super::Check {
        measured: (low * high).sqrt(),
        tolerance: metrics::Tolerance::Band {
            low,
            high,
            margin: 0.3,
        },
        ..check.clone()
    };
    evaluation
        .checks
        .push(judge(&at_theta, at_theta.measured, phi));
    Ok(())
}
