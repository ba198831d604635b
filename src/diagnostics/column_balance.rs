//! The column's momentum balance and its sediment diagnostics for `series.csv` (docs/theory.md
//! §4): the transport rate and Einstein number, the stresses on the floor and at the initial
//! still-bed level from the change of the column's x momentum between outputs, the Shields
//! number, and the still-bed, sheet-top and erosion levels.

use serde::{Deserialize, Serialize};

use crate::coupling::Coupling;
use crate::fluid::FluidModel;
use crate::forcing::BodyForce;
use crate::particles::{DemModel, Particles};

use super::sediment;

/// The Einstein scale sqrt((s - 1) g D50^3) of the mobile grains (m^2/s).
pub fn transport_scale(model: &FluidModel, dem: &DemModel) -> f64 {
    let (d50, grain_density) = mobile_grain_size_and_density(&dem.particles);
    let rho = model.parameters.density;
    ((grain_density - rho) / rho * dem.gravity[2].abs() * d50.powi(3)).sqrt()
}

/// Median diameter (m) and mean density (kg/m^3) of the mobile grains.
pub fn mobile_grain_size_and_density(particles: &Particles) -> (f64, f64) {
    let (mass, volume) =
        (0..particles.len())
            .filter(|&i| !particles.fixed[i])
            .fold((0.0, 0.0), |(m, v), i| {
                (
                    m + particles.mass[i],
                    v + 4.0 / 3.0 * std::f64::consts::PI * particles.radius[i].powi(3),
                )
            });
    (mobile_diameter_percentile(particles, 0.5), mass / volume)
}

/// The diameter (m) below which the fraction `fraction` of the mobile grains lie, by count
/// (NaN without mobile grains).
pub fn mobile_diameter_percentile(particles: &Particles, fraction: f64) -> f64 {
    let mut diameters: Vec<f64> = (0..particles.len())
        .filter(|&i| !particles.fixed[i])
        .map(|i| 2.0 * particles.radius[i])
        .collect();
    diameters.sort_by(f64::total_cmp);
    let index =
        ((fraction * diameters.len() as f64) as usize).min(diameters.len().saturating_sub(1));
    diameters.get(index).copied().unwrap_or(f64::NAN)
}

/// What the sediment diagnostics keep between outputs.
#[derive(Clone, Copy, Debug, Default, Serialize, Deserialize)]
pub struct ColumnState {
    /// Time (s) and x momentum (kg m/s) at the last output: of fluid, mobile grains and owed
    /// exchange in the whole column, and of the part above the reference level; and the
    /// integrated acceleration of a held current (m/s).
    previous: Option<(f64, f64, f64, f64)>,
    /// Still-bed level at the first output (m): the reference of the erosion depth and the level
    /// at which `tau_bed` is taken.
    initial_still_bed: Option<f64>,
    /// Time (s) and integrated acceleration (m/s) of a held current at the last output.
    current_impulse: Option<(f64, f64)>,
}

/// Mean of the body-force acceleration over [start, end] (m/s^2), by the midpoint rule.
fn mean_acceleration(body_force: &BodyForce, start: f64, end: f64) -> f64 {
    let samples = 16;
    (0..samples)
        .map(|s| body_force.acceleration(start + (s as f64 + 0.5) / samples as f64 * (end - start)))
        .sum::<f64>()
        / samples as f64
}

/// The sediment diagnostics of `series.csv`: q_s, Phi, tau_column, tau_bed, theta, still bed, sheet
/// top, delta_s, erosion depth (docs/theory.md §4). Both stresses come from momentum balances over
/// the interval since the last output, with P_x the x momentum of fluid, mobile grains and the
/// exchange still owed, and the driving pressure gradient `rho a` acting on fluid and grains
/// alike (model A):
/// - `tau_column = (rho a (V_box - V_fixed) - dP_x/dt) / A`: the stress the floor and the fixed
///   grains exert on everything that moves, which includes the driving gradient's push on the
///   grains of the resting bed;
/// - `tau_bed = rho a (L_z - z_b) - dP_x(z > z_b)/dt / A`, the total (fluid, granular and
///   Reynolds) shear stress at the initial still-bed level z_b: the bed shear stress of the
///   momentum-integral method of the tunnel experiments (Jensen et al. 1989; Dohmen-Janssen 1999),
///   and the one `theta` uses.
///
/// On a slope both add the along-slope weight of what lies above: `g S (rho V_fluid + M_grains)
/// / A`.
pub fn sediment_row(
    model: &FluidModel,
    dem: &DemModel,
    coupling: Option<&Coupling>,
    body_force: &BodyForce,
    current_impulse: f64,
    column: &mut ColumnState,
) -> SedimentRow {
    let grid = &model.grid;
    let particles = &dem.particles;
    let area = grid.size[0] * grid.size[1];
    let q_s = sediment::transport_rate(particles, area);
    let (d50, grain_density) = mobile_grain_size_and_density(particles);
    let fixed_volume: f64 = (0..particles.len())
        .filter(|&i| particles.fixed[i])
        .map(|i| 4.0 / 3.0 * std::f64::consts::PI * particles.radius[i].powi(3))
        .sum();
    let rho = model.parameters.density;
    let reduced_density = grain_density - rho;
    let gravity = dem.gravity[2].abs();
    let phi = q_s / transport_scale(model, dem);
    let heights: Vec<f64> = (1..=grid.n[2]).map(|k| grid.z_centre(k)).collect();
    let levels = sediment::sheet_levels(&heights, &sediment::grain_profiles(grid, particles));
    let reference = *column.initial_still_bed.get_or_insert(levels.still_bed);
    let momentum = super::fluid_momentum(model)
        + particles.momentum()[0]
        + coupling.map_or(0.0, |coupling| coupling.owed_momentum()[0]);
    let momentum_above = super::fluid_momentum_above(model, reference)
        + sediment::grain_momentum_above(particles, reference)
        + coupling.map_or(0.0, |coupling| {
            coupling.owed_momentum_above(grid, reference)
        });
    let time = model.time;
    let box_volume = area * grid.size[2];
    // Along a slope each phase is pulled by its own weight: fluid mass plus grain mass.
    let slope_gravity = dem.gravity[0];
    let mobile_mass: f64 = (0..particles.len())
        .filter(|&i| !particles.fixed[i])
        .map(|i| particles.mass[i])
        .sum();
    let mobile_volume = sediment::grain_mass_and_volume_above(particles, f64::NEG_INFINITY).1;
    let weight =
        slope_gravity * (rho * (box_volume - fixed_volume - mobile_volume) + mobile_mass) / area;
    let (mass_above, volume_above) = sediment::grain_mass_and_volume_above(particles, reference);
    let weight_above = slope_gravity
        * (rho * ((grid.size[2] - reference) * area - volume_above) + mass_above)
        / area;
    let (tau_column, tau_bed) = match column.previous {
        Some((start, previous, previous_above, previous_impulse)) if time > start => {
            let acceleration = mean_acceleration(body_force, start, time)
                + (current_impulse - previous_impulse) / (time - start);
            let interval = time - start;
            (
                (rho * acceleration * (box_volume - fixed_volume)
                    - (momentum - previous) / interval)
                    / area
                    + weight,
                rho * acceleration * (grid.size[2] - reference) + weight_above
                    - (momentum_above - previous_above) / interval / area,
            )
        }
        _ => (f64::NAN, f64::NAN),
    };
    column.previous = Some((time, momentum, momentum_above, current_impulse));
    SedimentRow {
        transport: q_s,
        einstein_number: phi,
        tau_column,
        tau_bed,
        shields: tau_bed / (reduced_density * gravity * d50),
        still_bed: levels.still_bed,
        sheet_top: levels.sheet_top,
        thickness: levels.thickness(),
        erosion_depth: reference - levels.still_bed,
    }
}

/// The sediment diagnostics of one output of `series.csv` (docs/theory.md §4).
pub struct SedimentRow {
    /// Volumetric transport rate q_s (m^2/s).
    pub transport: f64,
    /// Einstein number Phi = q_s / sqrt((s - 1) g D^3) (-).
    pub einstein_number: f64,
    /// Stress on the floor under everything that moves (Pa).
    pub tau_column: f64,
    /// Stress at the initial still-bed level (Pa).
    pub tau_bed: f64,
    /// Shields number from `tau_bed` (-).
    pub shields: f64,
    /// Still-bed level (m).
    pub still_bed: f64,
    /// Top of the sheet layer (m).
    pub sheet_top: f64,
    /// Sheet-layer thickness delta_s (m).
    pub thickness: f64,
    /// Erosion depth below the initial still bed (m).
    pub erosion_depth: f64,
}

impl ColumnState {
    /// Mean acceleration (m/s^2) of a held current since the last output (its latest value at
    /// the first one); books `impulse` at `time`.
    pub fn current_acceleration(&mut self, time: f64, impulse: f64) -> f64 {
        let mean = match self.current_impulse {
            Some((start, previous)) if time > start => (impulse - previous) / (time - start),
            _ => f64::NAN,
        };
        self.current_impulse = Some((time, impulse));
        mean
    }
}
