//! The case file schema: every table and key as serde reads them. Each key's unit, default,
//! allowed range and meaning are in the key table (`case::keys::KEYS`), the one place that
//! states them; `docs/case-reference.md` is generated from it. Unknown keys are rejected by
//! serde (`deny_unknown_fields`); ranges and combinations are checked in `case::resolve`.

use serde::{Deserialize, Serialize};

use super::keys;

mod grains;
use crate::coupling::drag::DragModel;
use crate::coupling::{CouplingMode, PorosityRate, SeenFluid};
use crate::fluid::VerticalDiffusion;
use crate::fluid::pressure::SolverChoice;
use crate::fluid::turbulence::Turbulence;
pub use grains::{ContactSpec, Packing, ParticlesSpec, RoughBed, SettleSpec, SizeDistributionSpec};

/// A whole case file.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Case {
    pub domain: Domain,
    #[serde(default)]
    pub boundaries: Boundaries,
    #[serde(default)]
    pub fluid: Fluid,
    #[serde(default)]
    pub forcing: Forcing,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub particles: Option<ParticlesSpec>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub contact: Option<ContactSpec>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub settle: Option<SettleSpec>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub coupling: Option<CouplingSpec>,
    pub time: Time,
    #[serde(default)]
    pub output: Output,
}

/// `[domain]`: the box.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Domain {
    /// `domain.size` (unit, default, range and meaning: `case::keys::KEYS`).
    pub size: [f64; 3],
    /// `domain.cells` (unit, default, range and meaning: `case::keys::KEYS`).
    pub cells: [usize; 3],
}

/// Boundary condition of one face, as written in the case file.
#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq)]
#[serde(rename_all = "snake_case")]
pub enum FaceCondition {
    Periodic,
    FreeSlip,
    NoSlip,
    Pressure,
    /// A no-slip wall moving in its own plane with velocity [ux, uy, uz] (m/s).
    MovingWall([f64; 3]),
    /// Bottom only: a porous distributor plate through which water enters upward with this
    /// superficial velocity (m/s), no slip along it; grains see a flat wall. Needs a pressure top.
    Inflow(f64),
}

/// `[boundaries]`: x and y apply to both faces of the axis.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Boundaries {
    /// `boundaries.x` (unit, default, range and meaning: `case::keys::KEYS`).
    #[serde(default = "periodic")]
    pub x: FaceCondition,
    /// `boundaries.y` (unit, default, range and meaning: `case::keys::KEYS`).
    #[serde(default = "free_slip")]
    pub y: FaceCondition,
    /// `boundaries.bottom` (unit, default, range and meaning: `case::keys::KEYS`).
    #[serde(default = "no_slip")]
    pub bottom: FaceCondition,
    /// `boundaries.top` (unit, default, range and meaning: `case::keys::KEYS`).
    #[serde(default = "pressure")]
    pub top: FaceCondition,
}

fn periodic() -> FaceCondition {
    FaceCondition::Periodic
}
fn free_slip() -> FaceCondition {
    FaceCondition::FreeSlip
}
fn no_slip() -> FaceCondition {
    FaceCondition::NoSlip
}
fn pressure() -> FaceCondition {
    FaceCondition::Pressure
}

impl Default for Boundaries {
    fn default() -> Self {
        Boundaries {
            x: periodic(),
            y: free_slip(),
            bottom: no_slip(),
            top: pressure(),
        }
    }
}

/// Initial fluid velocity.
#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq)]
#[serde(rename_all = "snake_case")]
pub enum InitialVelocity {
    /// u = 0.
    Rest,
    /// Linear from 0 at the bottom to the top moving wall's velocity (thesis 4.6.2).
    Linear,
    /// Uniform U0(0) of the forcing's free stream (avoids a spurious mean current).
    FreeStream,
    /// Uniform u along x (m/s).
    Uniform(f64),
    /// 2-D Taylor–Green vortex in the x-y plane with this amplitude (m/s): one vortex pair per box.
    TaylorGreen(f64),
    /// The rough-wall log law `u = (u* / kappa) ln((z - bed) / roughness)` above the height
    /// `bed` (m), 0 below `bed + roughness`: a driven flow that starts near its steady state.
    /// `friction_velocity` u* (m/s), [0, 10]; `roughness` z0 (m), (0, size z]; kappa is
    /// `fluid.von_karman_constant`.
    LogLaw {
        friction_velocity: f64,
        bed: f64,
        roughness: f64,
    },
}

/// Porosity eps while no particles set it: uniform, or a profile eps(z).
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(
    untagged,
    expecting = "a number in [0.05, 1] or { profile = [[z, eps], ...] } with z in m"
)]
pub enum Porosity {
    Uniform(f64),
    Profile { profile: Vec<[f64; 2]> },
}

/// `[fluid]`.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Fluid {
    /// `fluid.density` (unit, default, range and meaning: `case::keys::KEYS`).
    #[serde(default = "water_density")]
    pub density: f64,
    /// `fluid.viscosity` (unit, default, range and meaning: `case::keys::KEYS`).
    #[serde(default = "water_viscosity")]
    pub viscosity: f64,
    /// `fluid.turbulence` (unit, default, range and meaning: `case::keys::KEYS`).
    #[serde(default = "no_turbulence")]
    pub turbulence: Turbulence,
    /// `fluid.smagorinsky_constant` (unit, default, range and meaning: `case::keys::KEYS`).
    #[serde(default = "smagorinsky_constant")]
    pub smagorinsky_constant: f64,
    /// `fluid.vreman_constant` (unit, default, range and meaning: `case::keys::KEYS`).
    #[serde(default = "vreman_constant")]
    pub vreman_constant: f64,
    /// `fluid.von_karman_constant` (unit, default, range and meaning: `case::keys::KEYS`).
    #[serde(default = "von_karman_constant")]
    pub von_karman_constant: f64,
    /// `fluid.stratification_damping` (unit, default, range and meaning: `case::keys::KEYS`).
    #[serde(default)]
    pub stratification_damping: bool,
    /// `fluid.bed_length_limit` (unit, default, range and meaning: `case::keys::KEYS`).
    #[serde(default)]
    pub bed_length_limit: bool,
    /// `fluid.bed_wall_damping` (unit, default, range and meaning: `case::keys::KEYS`).
    #[serde(default)]
    pub bed_wall_damping: bool,
    /// `fluid.initial_velocity` (unit, default, range and meaning: `case::keys::KEYS`).
    #[serde(default = "rest")]
    pub initial_velocity: InitialVelocity,
    /// `fluid.porosity` (unit, default, range and meaning: `case::keys::KEYS`).
    #[serde(default = "clear_fluid")]
    pub porosity: Porosity,
    /// `fluid.pressure_solver` (unit, default, range and meaning: `case::keys::KEYS`).
    #[serde(default = "auto_solver")]
    pub pressure_solver: SolverChoice,
    /// `fluid.pressure_tolerance` (unit, default, range and meaning: `case::keys::KEYS`).
    #[serde(default = "pressure_tolerance")]
    pub pressure_tolerance: f64,
}

fn water_density() -> f64 {
    keys::default_number("fluid.density")
}
fn water_viscosity() -> f64 {
    keys::default_number("fluid.viscosity")
}
fn no_turbulence() -> Turbulence {
    Turbulence::None
}
fn smagorinsky_constant() -> f64 {
    keys::default_number("fluid.smagorinsky_constant")
}
fn vreman_constant() -> f64 {
    keys::default_number("fluid.vreman_constant")
}
fn von_karman_constant() -> f64 {
    keys::default_number("fluid.von_karman_constant")
}
fn rest() -> InitialVelocity {
    InitialVelocity::Rest
}
fn clear_fluid() -> Porosity {
    Porosity::Uniform(1.0)
}
fn auto_solver() -> SolverChoice {
    SolverChoice::Auto
}
fn pressure_tolerance() -> f64 {
    keys::default_number("fluid.pressure_tolerance")
}

impl Default for Fluid {
    fn default() -> Self {
        Fluid {
            density: water_density(),
            viscosity: water_viscosity(),
            turbulence: no_turbulence(),
            smagorinsky_constant: smagorinsky_constant(),
            vreman_constant: vreman_constant(),
            von_karman_constant: von_karman_constant(),
            stratification_damping: false,
            bed_length_limit: false,
            bed_wall_damping: false,
            initial_velocity: rest(),
            porosity: clear_fluid(),
            pressure_solver: auto_solver(),
            pressure_tolerance: pressure_tolerance(),
        }
    }
}

/// Forcing kind.
#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum ForcingKind {
    None,
    Constant,
    Sinusoidal,
    Stokes2,
    Table,
}

/// Column meaning of a forcing table.
#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum TableColumnName {
    Acceleration,
    Velocity,
}

/// `[forcing]`: which keys apply depends on `kind` (checked in validation).
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Forcing {
    /// `forcing.kind` (unit, default, range and meaning: `case::keys::KEYS`).
    #[serde(default = "no_forcing")]
    pub kind: ForcingKind,
    /// `forcing.acceleration` (unit, default, range and meaning: `case::keys::KEYS`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub acceleration: Option<f64>,
    /// `forcing.amplitude` (unit, default, range and meaning: `case::keys::KEYS`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub amplitude: Option<f64>,
    /// `forcing.u1` (unit, default, range and meaning: `case::keys::KEYS`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub u1: Option<f64>,
    /// `forcing.u2` (unit, default, range and meaning: `case::keys::KEYS`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub u2: Option<f64>,
    /// `forcing.period` (unit, default, range and meaning: `case::keys::KEYS`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub period: Option<f64>,
    /// `forcing.phase` (unit, default, range and meaning: `case::keys::KEYS`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub phase: Option<f64>,
    /// `forcing.file` (unit, default, range and meaning: `case::keys::KEYS`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub file: Option<String>,
    /// `forcing.column` (unit, default, range and meaning: `case::keys::KEYS`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub column: Option<TableColumnName>,
    /// `forcing.repeat` (unit, default, range and meaning: `case::keys::KEYS`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub repeat: Option<bool>,
    /// `forcing.mean_acceleration` (unit, default, range and meaning: `case::keys::KEYS`).
    #[serde(default)]
    pub mean_acceleration: f64,
    /// `forcing.slope` (unit, default, range and meaning: `case::keys::KEYS`).
    #[serde(default)]
    pub slope: f64,
    /// `forcing.current` (unit, default, range and meaning: `case::keys::KEYS`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub current: Option<f64>,
    /// `forcing.current_time_scale` (unit, default, range and meaning: `case::keys::KEYS`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub current_time_scale: Option<f64>,
}

fn no_forcing() -> ForcingKind {
    ForcingKind::None
}

impl Default for Forcing {
    fn default() -> Self {
        Forcing {
            kind: no_forcing(),
            acceleration: None,
            amplitude: None,
            u1: None,
            u2: None,
            period: None,
            phase: None,
            file: None,
            column: None,
            repeat: None,
            mean_acceleration: 0.0,
            slope: 0.0,
            current: None,
            current_time_scale: None,
        }
    }
}

/// The word "auto".
#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum Auto {
    Auto,
}

/// A time step: fixed seconds or "auto".
#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq)]
#[serde(untagged, expecting = "a time step in seconds or \"auto\"")]
pub enum TimeStep {
    Fixed(f64),
    Auto(Auto),
}

/// `[time]`.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Time {
    /// `time.end` (unit, default, range and meaning: `case::keys::KEYS`).
    pub end: f64,
    /// `time.dt` (unit, default, range and meaning: `case::keys::KEYS`).
    #[serde(default = "auto_step")]
    pub dt: TimeStep,
    /// `time.cfl` (unit, default, range and meaning: `case::keys::KEYS`).
    #[serde(default = "default_cfl")]
    pub cfl: f64,
    /// `time.max_dt` (unit, default, range and meaning: `case::keys::KEYS`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_dt: Option<f64>,
    /// `time.dem_dt` (unit, default, range and meaning: `case::keys::KEYS`).
    #[serde(default = "auto_step")]
    pub dem_dt: TimeStep,
    /// `time.dem_fraction` (unit, default, range and meaning: `case::keys::KEYS`).
    #[serde(default = "dem_fraction")]
    pub dem_fraction: f64,
    /// `time.vertical_diffusion` (unit, default, range and meaning: `case::keys::KEYS`).
    #[serde(default)]
    pub vertical_diffusion: VerticalDiffusion,
}

fn dem_fraction() -> f64 {
    keys::default_number("time.dem_fraction")
}

fn auto_step() -> TimeStep {
    TimeStep::Auto(Auto::Auto)
}
fn default_cfl() -> f64 {
    keys::default_number("time.cfl")
}

/// Output writer names.
#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum Writer {
    Series,
    Profiles,
    Vtk,
    /// PNG figures in `plots/` at the end of the run (see `sheetflow plot`).
    Plots,
    /// Restartable state in `checkpoint/`: every `checkpoint_every` simulated seconds and
    /// `checkpoint_wall_minutes` of wall time, at the end, on SIGINT/SIGTERM and, with the last
    /// good state, when a stability guard stops the run.
    Checkpoint,
}

/// `[output]`.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Output {
    /// `output.every` (unit, default, range and meaning: `case::keys::KEYS`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub every: Option<f64>,
    /// `output.every_steps` (unit, default, range and meaning: `case::keys::KEYS`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub every_steps: Option<u64>,
    /// `output.writers` (unit, default, range and meaning: `case::keys::KEYS`).
    #[serde(default = "default_writers")]
    pub writers: Vec<Writer>,
    /// `output.vtk_every` (unit, default, range and meaning: `case::keys::KEYS`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub vtk_every: Option<f64>,
    /// `output.phase_bins` (unit, default, range and meaning: `case::keys::KEYS`).
    #[serde(default = "phase_bins")]
    pub phase_bins: usize,
    /// `output.spin_up_periods` (unit, default, range and meaning: `case::keys::KEYS`).
    #[serde(default = "spin_up_periods")]
    pub spin_up_periods: f64,
    /// `output.checkpoint_every` (unit, default, range and meaning: `case::keys::KEYS`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub checkpoint_every: Option<f64>,
    /// `output.checkpoint_wall_minutes` (unit, default, range and meaning: `case::keys::KEYS`).
    #[serde(default = "checkpoint_wall_minutes")]
    pub checkpoint_wall_minutes: f64,
}

fn checkpoint_wall_minutes() -> f64 {
    keys::default_number("output.checkpoint_wall_minutes")
}

fn phase_bins() -> usize {
    keys::default_number("output.phase_bins") as usize
}
fn spin_up_periods() -> f64 {
    keys::default_number("output.spin_up_periods")
}

fn default_writers() -> Vec<Writer> {
    vec![
        Writer::Series,
        Writer::Profiles,
        Writer::Plots,
        Writer::Checkpoint,
    ]
}

impl Default for Output {
    fn default() -> Self {
        Output {
            every: None,
            every_steps: None,
            writers: default_writers(),
            vtk_every: None,
            phase_bins: phase_bins(),
            spin_up_periods: spin_up_periods(),
            checkpoint_every: None,
            checkpoint_wall_minutes: checkpoint_wall_minutes(),
        }
    }
}

/// `[coupling]`: fluid-particle coupling (docs/theory.md §3). Without this table particles and fluid
/// do not interact.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct CouplingSpec {
    /// `coupling.drag` (unit, default, range and meaning: `case::keys::KEYS`).
    #[serde(default = "koch_hill")]
    pub drag: DragModel,
    /// `coupling.mode` (unit, default, range and meaning: `case::keys::KEYS`).
    #[serde(default = "four_way")]
    pub mode: CouplingMode,
    /// `coupling.kernel_width` (unit, default, range and meaning: `case::keys::KEYS`).
    #[serde(default = "kernel_width")]
    pub kernel_width: f64,
    /// `coupling.seen_fluid` (unit, default, range and meaning: `case::keys::KEYS`).
    #[serde(default = "seen_through_the_kernel")]
    pub seen_fluid: SeenFluid,
    /// `coupling.porosity_rate` (unit, default, range and meaning: `case::keys::KEYS`).
    #[serde(default = "rate_of_the_previous_step")]
    pub porosity_rate: PorosityRate,
    /// `coupling.min_porosity` (unit, default, range and meaning: `case::keys::KEYS`).
    #[serde(default = "min_porosity")]
    pub min_porosity: f64,
    /// `coupling.added_mass` (unit, default, range and meaning: `case::keys::KEYS`).
    #[serde(default = "added_mass")]
    pub added_mass: f64,
    /// `coupling.lift` (unit, default, range and meaning: `case::keys::KEYS`).
    #[serde(default)]
    pub lift: bool,
    /// `coupling.drag_factor` (unit, default, range and meaning: `case::keys::KEYS`).
    #[serde(default = "unit_factor")]
    pub drag_factor: f64,
    /// `coupling.turbulent_dispersion` (unit, default, range and meaning: `case::keys::KEYS`).
    #[serde(default)]
    pub turbulent_dispersion: bool,
    /// `coupling.lubrication` (unit, default, range and meaning: `case::keys::KEYS`).
    #[serde(default)]
    pub lubrication: bool,
    /// `coupling.lubrication_min_gap` (unit, default, range and meaning: `case::keys::KEYS`).
    #[serde(default = "lubrication_min_gap")]
    pub lubrication_min_gap: f64,
    /// `coupling.lubrication_max_gap` (unit, default, range and meaning: `case::keys::KEYS`).
    #[serde(default = "lubrication_max_gap")]
    pub lubrication_max_gap: f64,
}

impl Default for CouplingSpec {
    fn default() -> Self {
        CouplingSpec {
            drag: koch_hill(),
            mode: four_way(),
            kernel_width: kernel_width(),
            seen_fluid: seen_through_the_kernel(),
            porosity_rate: rate_of_the_previous_step(),
            min_porosity: min_porosity(),
            added_mass: added_mass(),
            lift: false,
            drag_factor: unit_factor(),
            turbulent_dispersion: false,
            lubrication: false,
            lubrication_min_gap: lubrication_min_gap(),
            lubrication_max_gap: lubrication_max_gap(),
        }
    }
}

fn koch_hill() -> DragModel {
    DragModel::KochHill
}
fn four_way() -> CouplingMode {
    CouplingMode::FourWay
}
fn seen_through_the_kernel() -> SeenFluid {
    SeenFluid::Kernel
}
fn rate_of_the_previous_step() -> PorosityRate {
    PorosityRate::PreviousStep
}
fn unit_factor() -> f64 {
    keys::default_number("coupling.drag_factor")
}
fn kernel_width() -> f64 {
    keys::default_number("coupling.kernel_width")
}
fn min_porosity() -> f64 {
    keys::default_number("coupling.min_porosity")
}
fn added_mass() -> f64 {
    keys::default_number("coupling.added_mass")
}
fn lubrication_min_gap() -> f64 {
    keys::default_number("coupling.lubrication_min_gap")
}
fn lubrication_max_gap() -> f64 {
    keys::default_number("coupling.lubrication_max_gap")
}
