//! The case file schema (docs/design.md §3): every table and key, its unit, default and range.
//! Unknown keys are rejected by serde (`deny_unknown_fields`); ranges and combinations are
//! checked in `validate`.

use serde::{Deserialize, Serialize};

use crate::coupling::CouplingMode;
use crate::coupling::drag::DragModel;
use crate::fluid::pressure::SolverChoice;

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
    /// Bottom only: a porous distributor plate through which water enters upward with this
    /// superficial velocity (m/s), no slip along it; grains see a flat wall. Needs a pressure top.
    Inflow(f64),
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
    /// Bottom: "no_slip" (default), "free_slip", { moving_wall = [ux, uy, 0] } or
    /// { inflow = w } (a fluidised bed's distributor).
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
    MixingLength,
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
    /// Density (kg/m^3), (0, 20000]; default 998 (fresh water, thesis 4.5.1).
    #[serde(default = "water_density")]
    pub density: f64,
    /// Dynamic viscosity (Pa s), (0, 1000]; default 1.0e-3.
    #[serde(default = "water_viscosity")]
    pub viscosity: f64,
    /// "none" (default), "smagorinsky", "vreman" or "mixing_length" (a closure for columns too
    /// coarse to resolve eddies; needs a wall bottom and an open top).
    #[serde(default = "no_turbulence")]
    pub turbulence: TurbulenceName,
    /// Smagorinsky constant C_s, (0, 1]; default 0.17.
    #[serde(default = "smagorinsky_constant")]
    pub smagorinsky_constant: f64,
    /// Vreman constant c, (0, 1]; default 0.07 (about 2.5 C_s^2).
    #[serde(default = "vreman_constant")]
    pub vreman_constant: f64,
    /// Von Karman constant kappa of the mixing length, [0.2, 0.6]; default 0.41.
    #[serde(default = "von_karman_constant")]
    pub von_karman_constant: f64,
    /// Initial velocity; default "rest".
    #[serde(default = "rest")]
    pub initial_velocity: InitialVelocity,
    /// Porosity without particles; default 1.
    #[serde(default = "clear_fluid")]
    pub porosity: Porosity,
    /// "auto" (default) or "cg_jacobi".
    #[serde(default = "auto_solver")]
    pub pressure_solver: SolverChoice,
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
fn von_karman_constant() -> f64 {
    0.41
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
            von_karman_constant: von_karman_constant(),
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
    /// Bed slope S = sin(alpha), [-0.5, 0.5]; default 0. Tilts gravity to
    /// g (S, 0, -sqrt(1 - S^2)): the weight of fluid and grains drives the flow down the slope
    /// (an open channel on an incline). Unlike the pressure-gradient forcing above, which pushes
    /// every volume with rho a, the slope pulls each phase with its own density.
    #[serde(default)]
    pub slope: f64,
    /// A mean current U_c (m/s), [-10, 10], held by a controlled mean pressure gradient: the
    /// velocity of the top fluid layer less the free stream U0(t) is kept at this value (a
    /// tunnel's recirculation). Needs a free-slip or pressure top. Default: none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub current: Option<f64>,
    /// Response time of the current control (s), (0, 1e4]; default half the forcing's period,
    /// or 1 s without one.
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
    /// DEM step (s) or "auto" (default): `dem_fraction` of the contact time.
    #[serde(default = "auto_step")]
    pub dem_dt: TimeStep,
    /// Fraction of the contact time for the automatic DEM step, (0, 0.2]; default 0.05 (t_c/20).
    #[serde(default = "dem_fraction")]
    pub dem_fraction: f64,
}

fn dem_fraction() -> f64 {
    0.05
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
    /// Interval of series and profile output (s); default end / 100.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub every: Option<f64>,
    /// Writers; default ["series", "profiles", "plots", "checkpoint"].
    #[serde(default = "default_writers")]
    pub writers: Vec<Writer>,
    /// Interval of VTK output (s); default `every`. Needs "vtk" in writers.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub vtk_every: Option<f64>,
    /// Periodic forcing with particles: phase bins of `phase_averages.nc`, [2, 360]; default 12.
    #[serde(default = "phase_bins")]
    pub phase_bins: usize,
    /// Periods of spin-up before phase averaging starts, [0, 1000]; default 1.
    #[serde(default = "spin_up_periods")]
    pub spin_up_periods: f64,
    /// Interval of checkpoints in simulated time (s), (0, 1e7]; default none (wall-clock only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub checkpoint_every: Option<f64>,
    /// Interval of checkpoints in wall-clock minutes, (0, 1e5]; default 30.
    #[serde(default = "checkpoint_wall_minutes")]
    pub checkpoint_wall_minutes: f64,
}

fn checkpoint_wall_minutes() -> f64 {
    30.0
}

fn phase_bins() -> usize {
    12
}
fn spin_up_periods() -> f64 {
    1.0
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
            writers: default_writers(),
            vtk_every: None,
            phase_bins: phase_bins(),
            spin_up_periods: spin_up_periods(),
            checkpoint_every: None,
            checkpoint_wall_minutes: checkpoint_wall_minutes(),
        }
    }
}

/// Grain-size distribution in the case file.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(rename_all = "snake_case")]
pub enum SizeDistributionSpec {
    /// A list of [diameter (m), number fraction] pairs; the fractions are normalised.
    List(Vec<[f64; 2]>),
    /// Log-normal with median d50 (m) and geometric standard deviation sigma_g (>= 1).
    LogNormal { d50: f64, sigma_g: f64 },
    /// Rosin–Rammler with median d50 (m) and spread exponent n.
    RosinRammler { d50: f64, spread: f64 },
}

/// How mobile grains are placed.
#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum Packing {
    /// Random non-overlapping insertion.
    Random,
    /// The thesis's "neatly ordered" simple cubic lattice (fig. 5.6a), each layer shifted and
    /// each grain displaced at random so that no columns form (`particles::bed::lattice`).
    /// Monodisperse grains of low friction settle from it into a dense ordered packing (solid
    /// fraction about 0.70 for the thesis's grains); "random" gives a random packing.
    Lattice,
}

/// The layer of fixed grains on the bottom.
#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum RoughBed {
    None,
    Hexagonal,
    Random,
}

/// `[particles]`: the grains and how the bed is made.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ParticlesSpec {
    /// Diameter of monodisperse grains (m), (0, 0.1]; or give `size_distribution`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub diameter: Option<f64>,
    /// A size distribution instead of `diameter`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub size_distribution: Option<SizeDistributionSpec>,
    /// Grain density (kg/m^3), (0, 30000]; default 2650 (quartz).
    #[serde(default = "quartz_density")]
    pub density: f64,
    /// Number of mobile grains to place; or give `file`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub count: Option<usize>,
    /// Start from this particle file (relative to the case file) instead of placing grains.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub file: Option<String>,
    /// "random" (default) or "lattice".
    #[serde(default = "random_packing")]
    pub packing: Packing,
    /// Heights between which grain centres are placed [z_low, z_high] (m); default from 1.5 D
    /// above the floor (and rough layer) to the top of the box.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub insert_between: Option<[f64; 2]>,
    /// Centre spacing of the lattice start, in diameters, [1, 3]; default 1.05.
    #[serde(default = "lattice_spacing")]
    pub lattice_spacing: f64,
    /// Fixed bottom layer: "none" (default), "hexagonal" or "random".
    #[serde(default = "no_rough_bed")]
    pub rough_bed: RoughBed,
    /// Diameter of the fixed grains (m); default the (median) grain diameter.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rough_bed_diameter: Option<f64>,
    /// Seed of the random placement; default 1.
    #[serde(default = "default_seed")]
    pub seed: u64,
    /// Verlet skin in diameters, (0, 2]; default 0.1.
    #[serde(default = "default_skin")]
    pub skin: f64,
}

fn quartz_density() -> f64 {
    2650.0
}
fn random_packing() -> Packing {
    Packing::Random
}
fn lattice_spacing() -> f64 {
    1.05
}
fn no_rough_bed() -> RoughBed {
    RoughBed::None
}
fn default_seed() -> u64 {
    1
}
fn default_skin() -> f64 {
    0.1
}

/// Contact law name.
#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum ContactLawName {
    Linear,
    HertzMindlin,
    LinearRolling,
}

/// `[contact]`: the contact law and its parameters.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ContactSpec {
    /// "linear" (default), "hertz_mindlin", or "linear_rolling" (the linear law with a
    /// rolling-resistance torque, `rolling_friction`).
    #[serde(default = "linear_law")]
    pub law: ContactLawName,
    /// linear: normal stiffness k_n (N/m), (0, 1e9]; or give `target_overlap`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub normal_stiffness: Option<f64>,
    /// linear: k_n from the largest overlap (fraction of D, (0, 0.1]) of a head-on impact at
    /// `impact_speed`: k_n = m_eff (impact_speed / (target_overlap D))^2.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub target_overlap: Option<f64>,
    /// Impact speed for `target_overlap` (m/s), (0, 100]; default 0.5.
    #[serde(default = "impact_speed")]
    pub impact_speed: f64,
    /// linear: tangential stiffness k_t (N/m); default 2/7 k_n.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tangential_stiffness: Option<f64>,
    /// hertz_mindlin: Young's modulus (Pa) and Poisson's ratio.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub young_modulus: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub poisson_ratio: Option<f64>,
    /// Normal restitution e, (0, 1]; default 0.97 (thesis table 4.1).
    #[serde(default = "thesis_restitution")]
    pub restitution: f64,
    /// Tangential restitution e_t, (0, 1]; default 0.33 (thesis table 4.1).
    #[serde(default = "thesis_tangential_restitution")]
    pub tangential_restitution: f64,
    /// Coulomb friction mu, [0, 10]; default 0.1 (thesis table 4.1).
    #[serde(default = "thesis_friction")]
    pub friction: f64,
    /// Friction against the flat walls, [0, 10]; default `friction`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wall_friction: Option<f64>,
    /// linear_rolling: coefficient of rolling friction mu_r (-), [0, 1]; required there.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rolling_friction: Option<f64>,
}

fn linear_law() -> ContactLawName {
    ContactLawName::Linear
}
fn impact_speed() -> f64 {
    0.5
}
fn thesis_restitution() -> f64 {
    0.97
}
fn thesis_tangential_restitution() -> f64 {
    0.33
}
fn thesis_friction() -> f64 {
    0.1
}

/// `[settle]`: an optional DEM-only stage before the run, in which the bed settles under gravity.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SettleSpec {
    /// Linear drag rate (1/s) standing in for the water while settling, [0, 1e5]; default 100.
    #[serde(default = "settle_damping")]
    pub damping: f64,
    /// Stop when the kinetic energy per grain is below this times m g D, (0, 1]; default 1e-6.
    #[serde(default = "settle_tolerance")]
    pub tolerance: f64,
    /// Settle at least this long (s); default 0.05.
    #[serde(default = "settle_min_time")]
    pub min_time: f64,
    /// Give up (with a warning) after this long (s); default 2.
    #[serde(default = "settle_max_time")]
    pub max_time: f64,
    /// File name of the settled bed in the output directory; default "settled_bed.csv".
    #[serde(default = "settle_output")]
    pub output: String,
}

fn settle_damping() -> f64 {
    100.0
}
fn settle_tolerance() -> f64 {
    1e-6
}
fn settle_min_time() -> f64 {
    0.05
}
fn settle_max_time() -> f64 {
    2.0
}
fn settle_output() -> String {
    "settled_bed.csv".into()
}

/// `[coupling]`: fluid-particle coupling (docs/theory.md §3). Without this table particles and fluid
/// do not interact.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct CouplingSpec {
    /// Drag law: "koch_hill" (default), "ergun_wen_yu", "di_felice", "beetstra", "schiller_naumann".
    #[serde(default = "koch_hill")]
    pub drag: DragModel,
    /// "four_way" (default) or "one_way".
    #[serde(default = "four_way")]
    pub mode: CouplingMode,
    /// Half-width of the porosity kernel in median grain diameters, [0, 10]; the kernel is never
    /// narrower than one cell (trilinear). Default 3.
    #[serde(default = "kernel_width")]
    pub kernel_width: f64,
    /// Smallest porosity the fluid sees, (0, 0.9]; default 0.25.
    #[serde(default = "min_porosity")]
    pub min_porosity: f64,
    /// Added-mass coefficient C_M, [0, 2]; 0 switches it off; default 0.5 (a sphere).
    #[serde(default = "added_mass")]
    pub added_mass: f64,
    /// Saffman–Mei shear lift; default false.
    #[serde(default)]
    pub lift: bool,
    /// Factor on the drag law's force, (0, 20]; default 1 (spheres). For non-spherical grains
    /// whose settling velocity is measured: the factor that makes a single grain settle at it
    /// (`sheetflow validate` derives it so where a source states w_s).
    #[serde(default = "unit_factor")]
    pub drag_factor: f64,
    /// Turbulent dispersion: each grain's drag sees a random walk of the fluid velocity with
    /// the closure's Reynolds stress and eddy diffusivity (`coupling::dispersion`; draws seeded
    /// by `particles.seed`); needs a `fluid.turbulence` closure; default false.
    #[serde(default)]
    pub turbulent_dispersion: bool,
    /// Normal lubrication between close grains (squeeze film); default false.
    #[serde(default)]
    pub lubrication: bool,
    /// Smallest gap of the lubrication force in median diameters (surface roughness),
    /// (0, lubrication_max_gap); default 0.001.
    #[serde(default = "lubrication_min_gap")]
    pub lubrication_min_gap: f64,
    /// Gap beyond which lubrication vanishes, in median diameters, (0, particles.skin];
    /// default 0.05.
    #[serde(default = "lubrication_max_gap")]
    pub lubrication_max_gap: f64,
}

impl Default for CouplingSpec {
    fn default() -> Self {
        CouplingSpec {
            drag: koch_hill(),
            mode: four_way(),
            kernel_width: kernel_width(),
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
fn unit_factor() -> f64 {
    1.0
}
fn kernel_width() -> f64 {
    3.0
}
fn min_porosity() -> f64 {
    0.25
}
fn added_mass() -> f64 {
    0.5
}
fn lubrication_min_gap() -> f64 {
    0.001
}
fn lubrication_max_gap() -> f64 {
    0.05
}
