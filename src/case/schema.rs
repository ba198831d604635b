//! The case file schema (design.md §3): every table and key, its unit, default and range.
//! Unknown keys are rejected by serde (`deny_unknown_fields`); ranges and combinations are
//! checked in `validate`.

use serde::{Deserialize, Serialize};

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
    pub time: Time,
    #[serde(default)]
    pub output: Output,
}

/// `[domain]`: the box.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Domain {
    /// Box size [Lx, Ly, Lz] (m), each in (0, 1000].
    pub size: [f64; 3],
    /// Cells [nx, ny, nz], each >= 1; at most 2e8 in all.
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
}

/// `[boundaries]`: x and y apply to both faces of the axis.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Boundaries {
    /// x faces: "periodic" (default), "free_slip" or "no_slip".
    #[serde(default = "periodic")]
    pub x: FaceCondition,
    /// y faces: "periodic", "free_slip" (default) or "no_slip".
    #[serde(default = "free_slip")]
    pub y: FaceCondition,
    /// Bottom: "no_slip" (default), "free_slip" or { moving_wall = [ux, uy, 0] }.
    #[serde(default = "no_slip")]
    pub bottom: FaceCondition,
    /// Top: "pressure" (default), "free_slip", "no_slip" or { moving_wall = [ux, uy, 0] }.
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

/// Sub-grid model name.
#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum TurbulenceName {
    None,
    Smagorinsky,
    Vreman,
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

/// Pressure solver name.
#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum PressureSolverName {
    /// Spectral (FFT/DCT + tridiagonal) direct solve, PCG with it as preconditioner when eps varies.
    Auto,
    /// Jacobi-preconditioned conjugate gradients (fallback).
    CgJacobi,
}

/// `[fluid]`.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Fluid {
    /// Density (kg/m^3), (0, 20000]; default 998 (fresh water, thesis 4.5.1).
    #[serde(default = "water_density")]
    pub density: f64,
    /// Dynamic viscosity (Pa s), (0, 1000]; default 1.0e-3.
    #[serde(default = "water_viscosity")]
    pub viscosity: f64,
    /// "none" (default), "smagorinsky" or "vreman".
    #[serde(default = "no_turbulence")]
    pub turbulence: TurbulenceName,
    /// Smagorinsky constant C_s, (0, 1]; default 0.17.
    #[serde(default = "smagorinsky_constant")]
    pub smagorinsky_constant: f64,
    /// Vreman constant c, (0, 1]; default 0.07 (about 2.5 C_s^2).
    #[serde(default = "vreman_constant")]
    pub vreman_constant: f64,
    /// Initial velocity; default "rest".
    #[serde(default = "rest")]
    pub initial_velocity: InitialVelocity,
    /// Porosity without particles; default 1.
    #[serde(default = "clear_fluid")]
    pub porosity: Porosity,
    /// "auto" (default) or "cg_jacobi".
    #[serde(default = "auto_solver")]
    pub pressure_solver: PressureSolverName,
    /// Relative residual of the iterative pressure solve, [1e-15, 1e-3]; default 1e-10.
    #[serde(default = "pressure_tolerance")]
    pub pressure_tolerance: f64,
}

fn water_density() -> f64 {
    998.0
}
fn water_viscosity() -> f64 {
    1.0e-3
}
fn no_turbulence() -> TurbulenceName {
    TurbulenceName::None
}
fn smagorinsky_constant() -> f64 {
    0.17
}
fn vreman_constant() -> f64 {
    0.07
}
fn rest() -> InitialVelocity {
    InitialVelocity::Rest
}
fn clear_fluid() -> Porosity {
    Porosity::Uniform(1.0)
}
fn auto_solver() -> PressureSolverName {
    PressureSolverName::Auto
}
fn pressure_tolerance() -> f64 {
    1e-10
}

impl Default for Fluid {
    fn default() -> Self {
        Fluid {
            density: water_density(),
            viscosity: water_viscosity(),
            turbulence: no_turbulence(),
            smagorinsky_constant: smagorinsky_constant(),
            vreman_constant: vreman_constant(),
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
    /// "none" (default), "constant", "sinusoidal", "stokes2" or "table".
    #[serde(default = "no_forcing")]
    pub kind: ForcingKind,
    /// constant: a (m/s^2).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub acceleration: Option<f64>,
    /// sinusoidal: free-stream amplitude U1 (m/s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub amplitude: Option<f64>,
    /// stokes2: first-harmonic amplitude U1 (m/s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub u1: Option<f64>,
    /// stokes2: second-harmonic amplitude U2 (m/s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub u2: Option<f64>,
    /// sinusoidal, stokes2: period T (s), (0, 1e5].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub period: Option<f64>,
    /// sinusoidal, stokes2: phase of U0 at t = 0 (degrees); default 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub phase: Option<f64>,
    /// table: path of the two-column file, relative to the case file.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub file: Option<String>,
    /// table: "acceleration" (default) or "velocity".
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub column: Option<TableColumnName>,
    /// table: repeat the table periodically; default false.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub repeat: Option<bool>,
    /// Constant acceleration added to any kind, driving a mean current (m/s^2); default 0.
    #[serde(default)]
    pub mean_acceleration: f64,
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
    /// End time (s), (0, 1e7].
    pub end: f64,
    /// Fluid time step (s) or "auto" (default): the advective CFL and viscous limits.
    #[serde(default = "auto_step")]
    pub dt: TimeStep,
    /// Advective Courant number for "auto", (0, 1]; default 0.4.
    #[serde(default = "default_cfl")]
    pub cfl: f64,
    /// Upper bound of the automatic step (s); default end / 10.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_dt: Option<f64>,
}

fn auto_step() -> TimeStep {
    TimeStep::Auto(Auto::Auto)
}
fn default_cfl() -> f64 {
    0.4
}

/// Output writer names.
#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum Writer {
    Series,
    Profiles,
    Vtk,
}

/// `[output]`.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Output {
    /// Interval of series and profile output (s); default end / 100.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub every: Option<f64>,
    /// Writers; default ["series", "profiles"].
    #[serde(default = "default_writers")]
    pub writers: Vec<Writer>,
    /// Interval of VTK output (s); default `every`. Needs "vtk" in writers.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub vtk_every: Option<f64>,
}

fn default_writers() -> Vec<Writer> {
    vec![Writer::Series, Writer::Profiles]
}

impl Default for Output {
    fn default() -> Self {
        Output {
            every: None,
            writers: default_writers(),
            vtk_every: None,
        }
    }
}
