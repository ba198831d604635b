//! The key table: every key of a case file with its unit, default, allowed interval and
//! meaning, in one place. Validation reads the intervals from it ([`interval`]), the schema's
//! numeric defaults come from it ([`default_number`]), `sheetflow check` annotates the resolved
//! case with it ([`annotate`]), and `docs/case-reference.md` is generated from it
//! ([`reference_markdown`]; a test fails when the file is stale).

use super::schema::Case;
use crate::fluid::turbulence::TurbulenceConstants;

/// Where a number key may lie: `(low, high]` when `low_open`, else `[low, high]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Interval {
    pub low: f64,
    pub high: f64,
    pub low_open: bool,
}

impl Interval {
    pub fn contains(&self, value: f64) -> bool {
        let above = if self.low_open {
            value > self.low
        } else {
            value >= self.low
        };
        value.is_finite() && above && value <= self.high
    }

    /// The interval as the reference and `sheetflow check` write it, e.g. `(0, 20000]` or
    /// `(0, 1e7]`.
    pub fn text(&self) -> String {
        let bracket = if self.low_open { "(" } else { "[" };
        format!("{bracket}{}, {}]", number(self.low), number(self.high))
    }
}

/// A number as people write it: plainly between 1e-3 and 1e5, else with an exponent.
fn number(value: f64) -> String {
    if value == 0.0 || (1e-3..1e5).contains(&value.abs()) {
        format!("{value}")
    } else {
        format!("{value:e}")
    }
}

/// A key's default.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum KeyDefault {
    /// The case must give it.
    Required,
    /// Absent unless given; the meaning says what happens then.
    Unset,
    /// This number, the one the schema fills in.
    Number(f64),
    /// `time.end` divided by this number (s), filled in when the case is checked
    /// ([`default_for_end`]).
    EndDividedBy(f64),
    /// A name, list or table the schema's code fills in; the reference shows it as the resolved
    /// case writes it.
    Code,
}

/// One key of a case file.
#[derive(Clone, Copy, Debug)]
pub struct Key {
    /// Dotted path, as `--set` takes it.
    pub path: &'static str,
    /// Unit ("-" for a pure number, "D" for grain diameters, "" for names and switches).
    pub unit: &'static str,
    pub default: KeyDefault,
    /// Where a number may lie; `None` where the key is not one number or its bounds depend on
    /// other keys (the meaning says so).
    pub interval: Option<Interval>,
    /// What the key means.
    pub meaning: &'static str,
}

/// Every key, table by table, in the order of the schema.
pub const KEYS: &[Key] = &[
    Key {
        path: "domain.size",
        unit: "m",
        default: KeyDefault::Required,
        interval: Some(Interval {
            low: 0.0,
            high: 1000.0,
            low_open: true,
        }),
        meaning: "Box size [Lx, Ly, Lz], each in the range here.",
    },
    Key {
        path: "domain.cells",
        unit: "-",
        default: KeyDefault::Required,
        interval: None,
        meaning: "Cells [nx, ny, nz], each >= 1; at most 2e8 in all.",
    },
    Key {
        path: "boundaries.x",
        unit: "",
        default: KeyDefault::Code,
        interval: None,
        meaning: "x faces: \"periodic\", \"free_slip\" or \"no_slip\".",
    },
    Key {
        path: "boundaries.y",
        unit: "",
        default: KeyDefault::Code,
        interval: None,
        meaning: "y faces: \"periodic\", \"free_slip\" or \"no_slip\" (grains are periodic in y whatever the fluid sees).",
    },
    Key {
        path: "boundaries.bottom",
        unit: "",
        default: KeyDefault::Code,
        interval: None,
        meaning: "Bottom: \"no_slip\", \"free_slip\", { moving_wall = [ux, uy, 0] } or { inflow = w } (a fluidised bed's distributor, w in [-100, 100] m/s).",
    },
    Key {
        path: "boundaries.bottom.inflow",
        unit: "m/s",
        default: KeyDefault::Unset,
        interval: Some(Interval {
            low: -100.0,
            high: 100.0,
            low_open: false,
        }),
        meaning: "The distributor's inflow velocity w of `bottom = { inflow = w }`.",
    },
    Key {
        path: "boundaries.top",
        unit: "",
        default: KeyDefault::Code,
        interval: None,
        meaning: "Top: \"pressure\", \"free_slip\", \"no_slip\" or { moving_wall = [ux, uy, 0] }.",
    },
    Key {
        path: "fluid.density",
        unit: "kg/m^3",
        default: KeyDefault::Number(998.0),
        interval: Some(Interval {
            low: 0.0,
            high: 20000.0,
            low_open: true,
        }),
        meaning: "Fluid density (fresh water: 998, thesis 4.5.1).",
    },
    Key {
        path: "fluid.viscosity",
        unit: "Pa s",
        default: KeyDefault::Number(1.0e-3),
        interval: Some(Interval {
            low: 0.0,
            high: 1000.0,
            low_open: true,
        }),
        meaning: "Dynamic viscosity.",
    },
    Key {
        path: "fluid.turbulence",
        unit: "",
        default: KeyDefault::Code,
        interval: None,
        meaning: "Sub-grid closure: \"none\", \"smagorinsky\", \"vreman\", or one of the column closures for columns too coarse to resolve eddies, which need a wall bottom and an open top: \"mixing_length\" or \"k_epsilon\" (two-phase k–ε of the horizontally averaged column, with the grains' drag damping and buoyancy; `fluid::turbulence::k_epsilon`, docs/theory.md §1).",
    },
    Key {
        path: "fluid.smagorinsky_constant",
        unit: "-",
        default: KeyDefault::Number(TurbulenceConstants::STANDARD.smagorinsky),
        interval: Some(Interval {
            low: 0.0,
            high: 1.0,
            low_open: true,
        }),
        meaning: "Smagorinsky constant C_s.",
    },
    Key {
        path: "fluid.vreman_constant",
        unit: "-",
        default: KeyDefault::Number(TurbulenceConstants::STANDARD.vreman),
        interval: Some(Interval {
            low: 0.0,
            high: 1.0,
            low_open: true,
        }),
        meaning: "Vreman constant c (about 2.5 C_s^2).",
    },
    Key {
        path: "fluid.von_karman_constant",
        unit: "-",
        default: KeyDefault::Number(TurbulenceConstants::STANDARD.von_karman),
        interval: Some(Interval {
            low: 0.2,
            high: 0.6,
            low_open: false,
        }),
        meaning: "Von Karman constant kappa of the mixing length.",
    },
    Key {
        path: "fluid.stratification_damping",
        unit: "",
        default: KeyDefault::Code,
        interval: None,
        meaning: "Damp the mixing length where suspended grains stratify the flow: nu_t (1 + 10 Ri)^-1/2 for a gradient Richardson number Ri > 0 of the grains' concentration (Munk & Anderson 1948; `fluid::turbulence::Stratification`); needs fluid.turbulence = \"mixing_length\" and coupled grains.",
    },
    Key {
        path: "fluid.bed_length_limit",
        unit: "",
        default: KeyDefault::Code,
        interval: None,
        meaning: "Hold the k–ε closure's length scale C_mu^(3/4) k^(3/2) / ε to kappa zeta, zeta the height above the bottom counted through the fluid part of the column (the mixing length's): a mobile bed's top bounds the eddies as a wall does (docs/theory.md §1, \"The length scale over a mobile bed\"); needs fluid.turbulence = \"k_epsilon\". Off by default (false).",
    },
    Key {
        path: "fluid.bed_wall_damping",
        unit: "",
        default: KeyDefault::Code,
        interval: None,
        meaning: "With fluid.bed_length_limit, also hold the k–ε eddy viscosity over the bed to van Driest's mixing length over a wall of the grains' roughness k_s = 2.5 D50, l^2 |dU/dz| with l = kappa (zeta + dz) (1 - exp(-(zeta + dz) u*/(26 nu))), u* of the bed's top and Cebeci & Chang's (1978) shift dz for k_s: the bed's top then has the viscous and buffer layers of a wall of its roughness (docs/theory.md §1, \"The bed's top as a wall\"); needs fluid.bed_length_limit = true and grains. Off by default (false).",
    },
    Key {
        path: "fluid.initial_velocity",
        unit: "",
        default: KeyDefault::Code,
        interval: None,
        meaning: "Initial velocity: \"rest\", \"linear\", \"free_stream\", { uniform = u }, { taylor_green = U } or { log_law = { friction_velocity, bed, roughness } }.",
    },
    Key {
        path: "fluid.initial_velocity.log_law.friction_velocity",
        unit: "m/s",
        default: KeyDefault::Unset,
        interval: Some(Interval {
            low: 0.0,
            high: 10.0,
            low_open: false,
        }),
        meaning: "log_law: friction velocity u* of u = (u* / kappa) ln((z - bed) / roughness); `bed` in [0, size z] and `roughness` in (0, size z] (m).",
    },
    Key {
        path: "fluid.initial_velocity.taylor_green",
        unit: "m/s",
        default: KeyDefault::Unset,
        interval: Some(Interval {
            low: -100.0,
            high: 100.0,
            low_open: false,
        }),
        meaning: "taylor_green: amplitude of the vortex pair (needs periodic x and y).",
    },
    Key {
        path: "fluid.porosity",
        unit: "-",
        default: KeyDefault::Code,
        interval: Some(Interval {
            low: 0.05,
            high: 1.0,
            low_open: false,
        }),
        meaning: "Porosity without particles: a number in [0.05, 1] or { profile = [[z, eps], ...] }.",
    },
    Key {
        path: "fluid.pressure_solver",
        unit: "",
        default: KeyDefault::Code,
        interval: None,
        meaning: "Pressure solver: \"auto\" (spectral, or spectral-preconditioned CG where eps varies) or \"cg_jacobi\".",
    },
    Key {
        path: "fluid.pressure_tolerance",
        unit: "-",
        default: KeyDefault::Number(1e-10),
        interval: Some(Interval {
            low: 1e-15,
            high: 1e-3,
            low_open: false,
        }),
        meaning: "Relative residual of the iterative pressure solve.",
    },
    Key {
        path: "forcing.kind",
        unit: "",
        default: KeyDefault::Code,
        interval: None,
        meaning: "Driving acceleration: \"none\", \"constant\", \"sinusoidal\", \"stokes2\" or \"table\".",
    },
    Key {
        path: "forcing.acceleration",
        unit: "m/s^2",
        default: KeyDefault::Unset,
        interval: Some(Interval {
            low: -1000.0,
            high: 1000.0,
            low_open: false,
        }),
        meaning: "constant: the acceleration a; required there.",
    },
    Key {
        path: "forcing.amplitude",
        unit: "m/s",
        default: KeyDefault::Unset,
        interval: Some(Interval {
            low: -100.0,
            high: 100.0,
            low_open: false,
        }),
        meaning: "sinusoidal: free-stream amplitude U1; required there.",
    },
    Key {
        path: "forcing.u1",
        unit: "m/s",
        default: KeyDefault::Unset,
        interval: Some(Interval {
            low: -100.0,
            high: 100.0,
            low_open: false,
        }),
        meaning: "stokes2: first-harmonic amplitude U1; required there.",
    },
    Key {
        path: "forcing.u2",
        unit: "m/s",
        default: KeyDefault::Unset,
        interval: Some(Interval {
            low: -100.0,
            high: 100.0,
            low_open: false,
        }),
        meaning: "stokes2: second-harmonic amplitude U2; required there.",
    },
    Key {
        path: "forcing.period",
        unit: "s",
        default: KeyDefault::Unset,
        interval: Some(Interval {
            low: 0.0,
            high: 1e5,
            low_open: true,
        }),
        meaning: "sinusoidal, stokes2: the period T; required there.",
    },
    Key {
        path: "forcing.phase",
        unit: "degree",
        default: KeyDefault::Unset,
        interval: Some(Interval {
            low: -360.0,
            high: 360.0,
            low_open: false,
        }),
        meaning: "sinusoidal, stokes2: phase of U0 at t = 0 (0 when unset).",
    },
    Key {
        path: "forcing.file",
        unit: "",
        default: KeyDefault::Unset,
        interval: None,
        meaning: "table: path of the two-column file, relative to the case file.",
    },
    Key {
        path: "forcing.column",
        unit: "",
        default: KeyDefault::Unset,
        interval: None,
        meaning: "table: \"acceleration\" or \"velocity\" (\"acceleration\" when unset).",
    },
    Key {
        path: "forcing.repeat",
        unit: "",
        default: KeyDefault::Unset,
        interval: None,
        meaning: "table: repeat the table periodically (false when unset).",
    },
    Key {
        path: "forcing.mean_acceleration",
        unit: "m/s^2",
        default: KeyDefault::Number(0.0),
        interval: Some(Interval {
            low: -1000.0,
            high: 1000.0,
            low_open: false,
        }),
        meaning: "Constant acceleration added to any kind, driving a mean current.",
    },
    Key {
        path: "forcing.slope",
        unit: "-",
        default: KeyDefault::Number(0.0),
        interval: Some(Interval {
            low: -0.5,
            high: 0.5,
            low_open: false,
        }),
        meaning: "Bed slope S = sin(alpha). Tilts gravity to g (S, 0, -sqrt(1 - S^2)): the weight of fluid and grains drives the flow down the slope (an open channel on an incline). Unlike the pressure-gradient forcing above, which pushes every volume with rho a, the slope pulls each phase with its own density.",
    },
    Key {
        path: "forcing.current",
        unit: "m/s",
        default: KeyDefault::Unset,
        interval: Some(Interval {
            low: -10.0,
            high: 10.0,
            low_open: false,
        }),
        meaning: "A mean current U_c, held by a controlled mean pressure gradient: the velocity of the top fluid layer less the free stream U0(t) is kept at this value (a tunnel's recirculation). Needs a free-slip or pressure top.",
    },
    Key {
        path: "forcing.current_time_scale",
        unit: "s",
        default: KeyDefault::Unset,
        interval: Some(Interval {
            low: 0.0,
            high: 1e4,
            low_open: true,
        }),
        meaning: "Response time of the current control (half the forcing's period when unset, or 1 s).",
    },
    Key {
        path: "time.end",
        unit: "s",
        default: KeyDefault::Required,
        interval: Some(Interval {
            low: 0.0,
            high: 1e7,
            low_open: true,
        }),
        meaning: "End time.",
    },
    Key {
        path: "time.dt",
        unit: "s",
        default: KeyDefault::Code,
        interval: None,
        meaning: "Fluid time step (s) or \"auto\": the advective CFL and viscous limits.",
    },
    Key {
        path: "time.cfl",
        unit: "-",
        default: KeyDefault::Number(0.4),
        interval: Some(Interval {
            low: 0.0,
            high: 1.0,
            low_open: true,
        }),
        meaning: "Advective Courant number for \"auto\".",
    },
    Key {
        path: "time.max_dt",
        unit: "s",
        default: KeyDefault::EndDividedBy(10.0),
        interval: Some(Interval {
            low: 0.0,
            high: 1e6,
            low_open: true,
        }),
        meaning: "Upper bound of the automatic step.",
    },
    Key {
        path: "time.vertical_diffusion",
        unit: "",
        default: KeyDefault::Code,
        interval: None,
        meaning: "How the vertical part of the fluid's viscous stresses, d/dz (eps nu_e du/dz), is stepped: \"explicit\" (default), with the other stresses, so that the automatic step keeps below the viscous limit 0.9 / (4 nu_e sum_d 1/h_d^2) over all three cell sides; \"implicit\", by backward Euler in z (one tridiagonal system per column and velocity component, with the drag's implicit coefficient), so that only the horizontal sides bound the step: in a column run, whose thin layers under a current's eddy viscosity set the step, a step two to five times longer. Needs walls (\"no_slip\", \"free_slip\" or a moving wall) at boundaries.bottom and boundaries.top (docs/theory.md §1, \"The vertical stresses in time\"). A restart may change it.",
    },
    Key {
        path: "time.dem_dt",
        unit: "s",
        default: KeyDefault::Code,
        interval: None,
        meaning: "DEM step (s) or \"auto\": `dem_fraction` of the contact time.",
    },
    Key {
        path: "time.dem_fraction",
        unit: "-",
        default: KeyDefault::Number(0.1),
        interval: Some(Interval {
            low: 0.0,
            high: 0.2,
            low_open: true,
        }),
        meaning: "Fraction of the contact time for the automatic DEM step (0.1: t_c/10, which keeps the linear law's restitution and contact time within 1 %; 0.05 before version 0.2.0).",
    },
    Key {
        path: "output.every",
        unit: "s",
        default: KeyDefault::EndDividedBy(100.0),
        interval: Some(Interval {
            low: 0.0,
            high: 1e7,
            low_open: true,
        }),
        meaning: "Interval of series and profile output (unless `every_steps` is given).",
    },
    Key {
        path: "output.every_steps",
        unit: "-",
        default: KeyDefault::Unset,
        interval: Some(Interval {
            low: 1.0,
            high: 1e12,
            low_open: false,
        }),
        meaning: "Series rows and profiles every this many fluid steps instead of every `output.every` seconds (to follow a run step by step); excludes `output.every`.",
    },
    Key {
        path: "output.writers",
        unit: "",
        default: KeyDefault::Code,
        interval: None,
        meaning: "Writers: any of \"series\", \"profiles\", \"vtk\", \"plots\", \"checkpoint\".",
    },
    Key {
        path: "output.vtk_every",
        unit: "s",
        default: KeyDefault::Unset,
        interval: Some(Interval {
            low: 0.0,
            high: 1e7,
            low_open: true,
        }),
        meaning: "Interval of VTK output (`every` when unset). Needs \"vtk\" in writers.",
    },
    Key {
        path: "output.phase_bins",
        unit: "-",
        default: KeyDefault::Number(12.0),
        interval: Some(Interval {
            low: 2.0,
            high: 360.0,
            low_open: false,
        }),
        meaning: "Periodic forcing with particles: phase bins of `phase_averages.nc`.",
    },
    Key {
        path: "output.spin_up_periods",
        unit: "-",
        default: KeyDefault::Number(1.0),
        interval: Some(Interval {
            low: 0.0,
            high: 1000.0,
            low_open: false,
        }),
        meaning: "Periods of spin-up before phase averaging starts.",
    },
    Key {
        path: "output.checkpoint_every",
        unit: "s",
        default: KeyDefault::EndDividedBy(20.0),
        interval: Some(Interval {
            low: 0.0,
            high: 1e7,
            low_open: true,
        }),
        meaning: "Interval of checkpoints in simulated time, with the \"checkpoint\" writer (since version 0.2.0; before it, wall-clock checkpoints only).",
    },
    Key {
        path: "output.checkpoint_wall_minutes",
        unit: "min",
        default: KeyDefault::Number(5.0),
        interval: Some(Interval {
            low: 0.0,
            high: 1e5,
            low_open: true,
        }),
        meaning: "Interval of checkpoints in wall-clock minutes (30 before version 0.2.0), beside those of `checkpoint_every`: a run killed without warning loses at most this much.",
    },
    Key {
        path: "particles.diameter",
        unit: "m",
        default: KeyDefault::Unset,
        interval: Some(Interval {
            low: 0.0,
            high: 0.1,
            low_open: true,
        }),
        meaning: "Diameter of monodisperse grains; or give `size_distribution`.",
    },
    Key {
        path: "particles.size_distribution",
        unit: "",
        default: KeyDefault::Unset,
        interval: None,
        meaning: "A size distribution instead of `diameter`.",
    },
    Key {
        path: "particles.size_distribution.list",
        unit: "-",
        default: KeyDefault::Unset,
        interval: Some(Interval {
            low: 0.0,
            high: 1e6,
            low_open: true,
        }),
        meaning: "list: [[diameter, fraction], ...], each diameter in the range of `particles.diameter`, each fraction (by number) in the range here.",
    },
    Key {
        path: "particles.size_distribution.log_normal.sigma_g",
        unit: "-",
        default: KeyDefault::Unset,
        interval: Some(Interval {
            low: 1.0,
            high: 3.0,
            low_open: false,
        }),
        meaning: "log_normal: { d50, sigma_g }, geometric standard deviation; d50 in the range of `particles.diameter`.",
    },
    Key {
        path: "particles.size_distribution.rosin_rammler.spread",
        unit: "-",
        default: KeyDefault::Unset,
        interval: Some(Interval {
            low: 0.5,
            high: 20.0,
            low_open: false,
        }),
        meaning: "rosin_rammler: { d50, spread }, the Rosin-Rammler spread exponent; d50 in the range of `particles.diameter`.",
    },
    Key {
        path: "particles.density",
        unit: "kg/m^3",
        default: KeyDefault::Number(2650.0),
        interval: Some(Interval {
            low: 0.0,
            high: 30000.0,
            low_open: true,
        }),
        meaning: "Grain density.",
    },
    Key {
        path: "particles.count",
        unit: "-",
        default: KeyDefault::Unset,
        interval: None,
        meaning: "Number of mobile grains to place; or give `file`.",
    },
    Key {
        path: "particles.file",
        unit: "",
        default: KeyDefault::Unset,
        interval: None,
        meaning: "Start from this particle file (relative to the case file) instead of placing grains.",
    },
    Key {
        path: "particles.packing",
        unit: "",
        default: KeyDefault::Code,
        interval: None,
        meaning: "Placement: \"random\" or \"lattice\" (the thesis's start, shifted and jittered so that no columns form).",
    },
    Key {
        path: "particles.insert_between",
        unit: "m",
        default: KeyDefault::Unset,
        interval: None,
        meaning: "Heights between which grain centres are placed [z_low, z_high] (from 0.75 D above the floor or rough layer to the top of the box when unset).",
    },
    Key {
        path: "particles.lattice_spacing",
        unit: "D",
        default: KeyDefault::Number(1.05),
        interval: Some(Interval {
            low: 1.0,
            high: 3.0,
            low_open: false,
        }),
        meaning: "Centre spacing of the lattice start.",
    },
    Key {
        path: "particles.rough_bed",
        unit: "",
        default: KeyDefault::Code,
        interval: None,
        meaning: "Fixed bottom layer: \"none\", \"hexagonal\" or \"random\".",
    },
    Key {
        path: "particles.rough_bed_diameter",
        unit: "m",
        default: KeyDefault::Unset,
        interval: Some(Interval {
            low: 0.0,
            high: 0.1,
            low_open: true,
        }),
        meaning: "Diameter of the fixed grains (the median grain diameter when unset).",
    },
    Key {
        path: "particles.seed",
        unit: "-",
        default: KeyDefault::Number(1.0),
        interval: None,
        meaning: "Seed of the random placement.",
    },
    Key {
        path: "particles.skin",
        unit: "D",
        default: KeyDefault::Number(0.1),
        interval: Some(Interval {
            low: 0.0,
            high: 2.0,
            low_open: true,
        }),
        meaning: "Verlet skin.",
    },
    Key {
        path: "particles.sleep",
        unit: "",
        default: KeyDefault::Code,
        interval: None,
        meaning: "Let calm grains sleep: a grain that, with every grain listed with it, has stayed slower than particles.sleep_speed for particles.sleep_time is held as a fixed grain (still in the porosity and the drag) until a moving neighbour reaches it or the mean flow's drag on it changes by particles.wake_load of its weight (docs/theory.md §2, \"Sleeping grains\"); runs in one process, not over MPI ranks. Off by default (false).",
    },
    Key {
        path: "particles.sleep_speed",
        unit: "m/s",
        default: KeyDefault::Number(1e-3),
        interval: Some(Interval {
            low: 0.0,
            high: 1.0,
            low_open: true,
        }),
        meaning: "Speed below which a grain is calm, for its velocity and its surface speed R |w| (particles.sleep).",
    },
    Key {
        path: "particles.sleep_time",
        unit: "s",
        default: KeyDefault::Number(0.1),
        interval: Some(Interval {
            low: 0.0,
            high: 100.0,
            low_open: true,
        }),
        meaning: "Time a grain and its listed neighbours stay calm before it sleeps (particles.sleep).",
    },
    Key {
        path: "particles.wake_load",
        unit: "-",
        default: KeyDefault::Number(0.1),
        interval: Some(Interval {
            low: 0.0,
            high: 10.0,
            low_open: true,
        }),
        meaning: "Change of the mean flow's drag K (u - u') on a sleeping grain since it fell asleep (the pressure's forces, the turbulent walk's draws, lift and added mass left out), in its weights m |g|, that wakes it; a grain whose turbulent walk swings its drag by more than this, K sigma > wake_load m |g|, stays awake (particles.sleep).",
    },
    Key {
        path: "contact.law",
        unit: "",
        default: KeyDefault::Code,
        interval: None,
        meaning: "Contact law: \"linear\", \"hertz_mindlin\" or \"linear_rolling\" (the linear law with a rolling-resistance torque).",
    },
    Key {
        path: "contact.normal_stiffness",
        unit: "N/m",
        default: KeyDefault::Unset,
        interval: Some(Interval {
            low: 0.0,
            high: 1e9,
            low_open: true,
        }),
        meaning: "linear, linear_rolling: normal stiffness k_n; or give `target_overlap` (the thesis's 5000 N/m when neither is given).",
    },
    Key {
        path: "contact.target_overlap",
        unit: "D",
        default: KeyDefault::Unset,
        interval: Some(Interval {
            low: 0.0,
            high: 0.1,
            low_open: true,
        }),
        meaning: "linear, linear_rolling: k_n from the largest overlap of a head-on impact at `impact_speed`: k_n = m_eff (impact_speed / (target_overlap D))^2.",
    },
    Key {
        path: "contact.impact_speed",
        unit: "m/s",
        default: KeyDefault::Number(0.5),
        interval: Some(Interval {
            low: 0.0,
            high: 100.0,
            low_open: true,
        }),
        meaning: "Impact speed for `target_overlap` and the Hertz contact time.",
    },
    Key {
        path: "contact.tangential_stiffness",
        unit: "N/m",
        default: KeyDefault::Unset,
        interval: Some(Interval {
            low: 0.0,
            high: 1e9,
            low_open: false,
        }),
        meaning: "linear, linear_rolling: tangential stiffness k_t (2/7 k_n when unset: equal normal and tangential periods).",
    },
    Key {
        path: "contact.young_modulus",
        unit: "Pa",
        default: KeyDefault::Unset,
        interval: Some(Interval {
            low: 0.0,
            high: 1e13,
            low_open: true,
        }),
        meaning: "hertz_mindlin: Young's modulus E; required there.",
    },
    Key {
        path: "contact.poisson_ratio",
        unit: "-",
        default: KeyDefault::Unset,
        interval: Some(Interval {
            low: 0.0,
            high: 0.5,
            low_open: false,
        }),
        meaning: "hertz_mindlin: Poisson's ratio nu; required there.",
    },
    Key {
        path: "contact.restitution",
        unit: "-",
        default: KeyDefault::Number(0.97),
        interval: Some(Interval {
            low: 0.0,
            high: 1.0,
            low_open: true,
        }),
        meaning: "Normal restitution e (thesis table 4.1: 0.97).",
    },
    Key {
        path: "contact.tangential_restitution",
        unit: "-",
        default: KeyDefault::Number(0.33),
        interval: Some(Interval {
            low: 0.0,
            high: 1.0,
            low_open: true,
        }),
        meaning: "Tangential restitution e_t (thesis table 4.1: 0.33).",
    },
    Key {
        path: "contact.friction",
        unit: "-",
        default: KeyDefault::Number(0.1),
        interval: Some(Interval {
            low: 0.0,
            high: 10.0,
            low_open: false,
        }),
        meaning: "Coulomb friction mu (thesis table 4.1: 0.1).",
    },
    Key {
        path: "contact.wall_friction",
        unit: "-",
        default: KeyDefault::Unset,
        interval: Some(Interval {
            low: 0.0,
            high: 10.0,
            low_open: false,
        }),
        meaning: "Friction against the flat walls (`friction` when unset).",
    },
    Key {
        path: "contact.rolling_friction",
        unit: "-",
        default: KeyDefault::Unset,
        interval: Some(Interval {
            low: 0.0,
            high: 1.0,
            low_open: false,
        }),
        meaning: "linear_rolling: coefficient of rolling friction mu_r; required there.",
    },
    Key {
        path: "contact.wet_collisions",
        unit: "",
        default: KeyDefault::Code,
        interval: None,
        meaning: "How collisions in the fluid rebound: \"dry\" (default), at `restitution` whatever the impact; \"legendre\", at `restitution` exp(-35/St), but not below 0.195 at the default DEM step (its stability in a packed bed; 0.001 from `time.dem_fraction` 0.05 down), with the Stokes number St = m* v_n / (6 pi mu R*^2) of the first touch, mu = `fluid.viscosity` (Legendre et al. 2006; docs/theory.md §2, \"Wet collisions\"); needs `restitution` below 1.",
    },
    Key {
        path: "settle.damping",
        unit: "1/s",
        default: KeyDefault::Number(100.0),
        interval: Some(Interval {
            low: 0.0,
            high: 1e5,
            low_open: false,
        }),
        meaning: "Linear drag rate standing in for the water while settling.",
    },
    Key {
        path: "settle.tolerance",
        unit: "m g D",
        default: KeyDefault::Number(1e-6),
        interval: Some(Interval {
            low: 0.0,
            high: 1.0,
            low_open: true,
        }),
        meaning: "Stop when the kinetic energy per grain is below this times m g D.",
    },
    Key {
        path: "settle.min_time",
        unit: "s",
        default: KeyDefault::Number(0.05),
        interval: Some(Interval {
            low: 0.0,
            high: 1e4,
            low_open: false,
        }),
        meaning: "Settle at least this long.",
    },
    Key {
        path: "settle.max_time",
        unit: "s",
        default: KeyDefault::Number(2.0),
        interval: Some(Interval {
            low: 0.0,
            high: 1e4,
            low_open: true,
        }),
        meaning: "Give up (with a warning) after this long.",
    },
    Key {
        path: "settle.output",
        unit: "",
        default: KeyDefault::Code,
        interval: None,
        meaning: "File name of the settled bed in the output directory.",
    },
    Key {
        path: "coupling.drag",
        unit: "",
        default: KeyDefault::Code,
        interval: None,
        meaning: "Drag law: \"koch_hill\", \"ergun_wen_yu\", \"di_felice\", \"beetstra\" or \"schiller_naumann\".",
    },
    Key {
        path: "coupling.mode",
        unit: "",
        default: KeyDefault::Code,
        interval: None,
        meaning: "\"four_way\" or \"one_way\".",
    },
    Key {
        path: "coupling.kernel_width",
        unit: "D",
        default: KeyDefault::Number(3.0),
        interval: Some(Interval {
            low: 0.0,
            high: 10.0,
            low_open: false,
        }),
        meaning: "Half-width of the porosity kernel; never narrower than one cell (trilinear).",
    },
    Key {
        path: "coupling.seen_fluid",
        unit: "",
        default: KeyDefault::Code,
        interval: None,
        meaning: "Where a grain takes the fluid velocity, pressure gradient and vorticity it feels: \"kernel\" (default), the porosity kernel's average around it; \"local\", interpolated from the grid at its own centre (trilinear), while the kernel still builds the porosity and spreads the reaction (docs/theory.md §3, \"The fluid a grain sees\").",
    },
    Key {
        path: "coupling.porosity_rate",
        unit: "",
        default: KeyDefault::Code,
        interval: None,
        meaning: "Where the fluid's continuity takes the porosity rate d(eps)/dt from: \"previous_step\" (default), the porosity's change over the previous fluid step, which sums exactly to the porosity's change but lets a packed bed's pore water oscillate under steps longer than 0.4 of its drag relaxation time rho eps / K; \"same_step\", the change over the coming step along the grains' velocities at its start, at the drag's time level, stable to about 2.3 relaxation times in a packed bed of fine sand (the automatic step keeps below 1.2 of them), but unstable in a bed of light coarse beads (3 mm PMMA, Revil-Baudard's row) at every fluid step tried, where \"previous_step\" is stable: experimental; \"centred\", the mean of the two, stable in both of those beds and in the fine-sand crystal to 5.9 relaxation times (the automatic step keeps below 2.9) (docs/theory.md §7, \"A packed bed's pore water\"). The relaxation times are the shortest rho eps / K over the faces, as the automatic step and the overlap guard take them.",
    },
    Key {
        path: "coupling.min_porosity",
        unit: "-",
        default: KeyDefault::Number(0.25),
        interval: Some(Interval {
            low: 0.0,
            high: 0.9,
            low_open: true,
        }),
        meaning: "Smallest porosity the fluid sees.",
    },
    Key {
        path: "coupling.added_mass",
        unit: "-",
        default: KeyDefault::Number(0.5),
        interval: Some(Interval {
            low: 0.0,
            high: 2.0,
            low_open: false,
        }),
        meaning: "Added-mass coefficient C_M; 0 switches it off (0.5: a sphere).",
    },
    Key {
        path: "coupling.lift",
        unit: "",
        default: KeyDefault::Code,
        interval: None,
        meaning: "Saffman–Mei shear lift.",
    },
    Key {
        path: "coupling.drag_factor",
        unit: "-",
        default: KeyDefault::Number(1.0),
        interval: Some(Interval {
            low: 0.0,
            high: 20.0,
            low_open: true,
        }),
        meaning: "Factor on the drag law's force. For non-spherical grains whose settling velocity is measured: the factor that makes a single grain settle at it (`sheetflow validate` derives it so where a source states w_s).",
    },
    Key {
        path: "coupling.turbulent_dispersion",
        unit: "",
        default: KeyDefault::Code,
        interval: None,
        meaning: "Turbulent dispersion: each grain's drag sees a well-mixed Langevin walk of the fluid velocity with the closure's Reynolds stress and eddy diffusivity (`coupling::dispersion`; draws seeded by `particles.seed`); needs a `fluid.turbulence` closure.",
    },
    Key {
        path: "coupling.lubrication",
        unit: "",
        default: KeyDefault::Code,
        interval: None,
        meaning: "Normal lubrication between close grains (squeeze film).",
    },
    Key {
        path: "coupling.lubrication_min_gap",
        unit: "D",
        default: KeyDefault::Number(0.001),
        interval: None,
        meaning: "Smallest gap of the lubrication force (surface roughness), in (0, lubrication_max_gap).",
    },
    Key {
        path: "coupling.lubrication_max_gap",
        unit: "D",
        default: KeyDefault::Number(0.05),
        interval: None,
        meaning: "Gap beyond which lubrication vanishes, in (0, particles.skin].",
    },
];

/// The key of `path`; a path missing from the table is a programming error.
pub fn key(path: &str) -> &'static Key {
    KEYS.iter()
        .find(|key| key.path == path)
        .unwrap_or_else(|| panic!("{path} is not in the key table"))
}

/// The allowed interval of a number key.
pub fn interval(path: &str) -> Interval {
    key(path)
        .interval
        .unwrap_or_else(|| panic!("{path} has no interval in the key table"))
}

/// The default of a number key, for the schema's serde defaults.
/// The default of a key that is a fraction of the end time, for a run ending at `end` (s).
pub fn default_for_end(path: &str, end: f64) -> f64 {
    match key(path).default {
        KeyDefault::EndDividedBy(divisor) => end / divisor,
        other => panic!("{path} has no default from the end time in the key table: {other:?}"),
    }
}

pub fn default_number(path: &str) -> f64 {
    match key(path).default {
        KeyDefault::Number(value) => value,
        other => panic!("{path} has no number default in the key table: {other:?}"),
    }
}

/// The resolved case `text` (TOML) with the unit and the allowed interval of each key written
/// after it as a comment, for `sheetflow check`.
pub fn annotate(text: &str) -> String {
    let mut table = String::new();
    let mut out = String::new();
    for line in text.lines() {
        let trimmed = line.trim();
        if let Some(name) = trimmed.strip_prefix('[').and_then(|t| t.strip_suffix(']')) {
            table = name.to_string();
        }
        let note = trimmed
            .split_once(" = ")
            .and_then(|(name, _)| {
                KEYS.iter()
                    .find(|key| key.path == format!("{table}.{name}"))
            })
            .map(note_of)
            .filter(|note| !note.is_empty());
        match note {
            Some(note) => out.push_str(&format!("{line}  # {note}\n")),
            None => out.push_str(&format!("{line}\n")),
        }
    }
    out
}

/// "unit, interval" of a key, as much as it has.
fn note_of(key: &Key) -> String {
    let parts: Vec<String> = [
        (!key.unit.is_empty() && key.unit != "-").then(|| key.unit.to_string()),
        key.interval.map(|interval| interval.text()),
    ]
    .into_iter()
    .flatten()
    .collect();
    parts.join(", ")
}

/// A case with every table present and every default filled in, to show the defaults the
/// schema's code fills in.
fn default_case() -> toml::Table {
    let text = r#"
        [domain]
        size = [1.0, 1.0, 1.0]
        cells = [1, 1, 1]
        [particles]
        [contact]
        [settle]
        [coupling]
        [time]
        end = 1.0
    "#;
    let case: Case = toml::from_str(text).expect("the default case parses");
    toml::Table::try_from(&case).expect("a case serialises")
}

/// The default of a key as the reference shows it.
fn shown_default(key: &Key, defaults: &toml::Table) -> String {
    match key.default {
        KeyDefault::Required => "required".into(),
        KeyDefault::Unset => "unset".into(),
        KeyDefault::EndDividedBy(divisor) => format!("`time.end` / {}", number(divisor)),
        KeyDefault::Number(value) => number(value),
        KeyDefault::Code => {
            let (table, name) = key.path.split_once('.').expect("a dotted path");
            defaults
                .get(table)
                .and_then(|table| table.get(name))
                .map(|value| format!("`{}`", value.to_string().replace('|', "\\|")))
                .unwrap_or_else(|| panic!("{} has no default in the schema", key.path))
        }
    }
}

/// `docs/case-reference.md`, made from the key table.
pub fn reference_markdown() -> String {
    let defaults = default_case();
    let mut text = String::from(
        "# Case-file reference\n\n\
         Every key of a case file, table by table, with its unit, default and allowed range.\n\
         Generated from the key table in `src/case/keys.rs` by\n\
         `SHEETFLOW_REGENERATE_DOCS=1 cargo test --release --test case_reference`; a test fails\n\
         when this file and the table differ. Units: \"-\" a pure number, \"D\" grain diameters.\n\
         Ranges written (a, b] exclude a. Override any key on the command line with\n\
         `--set table.key=value`.\n",
    );
    let mut table = "";
    for key in KEYS {
        let (name, _) = key.path.split_once('.').expect("a dotted path");
        if name != table {
            table = name;
            text.push_str(&format!(
                "\n## [{name}]\n\n| key | unit | default | allowed | meaning |\n|---|---|---|---|---|\n"
            ));
        }
        let allowed = key
            .interval
            .map_or(String::new(), |interval| interval.text());
        text.push_str(&format!(
            "| `{}` | {} | {} | {} | {} |\n",
            key.path,
            key.unit,
            shown_default(key, &defaults),
            allowed,
            key.meaning.replace('|', "\\|"),
        ));
    }
    text
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The meanings of `contact.law`, `coupling.drag` and `fluid.turbulence` name every law and
    /// closure of the registries (`particles::contact::registry`, `coupling::drag`,
    /// `fluid::turbulence`), so that the reference lists a new one with its registration.
    #[test]
    fn the_law_keys_name_every_registered_law() {
        let contact = key("contact.law").meaning;
        for name in crate::particles::contact::ContactModel::NAMES {
            assert!(
                contact.contains(&format!("\"{name}\"")),
                "{name}: {contact}"
            );
        }
        let drag = key("coupling.drag").meaning;
        for law in crate::coupling::drag::DragModel::ALL {
            let name = toml::Value::try_from(law).unwrap();
            let name = name.as_str().unwrap();
            assert!(drag.contains(&format!("\"{name}\"")), "{name}: {drag}");
        }
        let turbulence = key("fluid.turbulence").meaning;
        for closure in crate::fluid::turbulence::Turbulence::ALL {
            let name = toml::Value::try_from(closure).unwrap();
            let name = name.as_str().unwrap();
            assert!(
                turbulence.contains(&format!("\"{name}\"")),
                "{name}: {turbulence}"
            );
        }
    }

    #[test]
    fn every_key_is_listed_once_and_every_number_default_lies_in_its_interval() {
        for (n, key) in KEYS.iter().enumerate() {
            assert!(
                KEYS[n + 1..].iter().all(|other| other.path != key.path),
                "{} twice",
                key.path
            );
            if let (KeyDefault::Number(value), Some(interval)) = (key.default, key.interval) {
                assert!(interval.contains(value), "{}: default {value}", key.path);
            }
        }
    }

    #[test]
    fn every_key_of_a_full_default_case_is_in_the_table() {
        let defaults = default_case();
        for (table, values) in &defaults {
            for name in values.as_table().expect("a table").keys() {
                let path = format!("{table}.{name}");
                assert!(KEYS.iter().any(|key| key.path == path), "{path} missing");
            }
        }
    }

    #[test]
    fn the_schema_fills_in_the_number_defaults_of_the_table() {
        let defaults = default_case();
        for key in KEYS {
            let KeyDefault::Number(expected) = key.default else {
                continue;
            };
            let (table, name) = key.path.split_once('.').unwrap();
            let Some(value) = defaults.get(table).and_then(|table| table.get(name)) else {
                continue;
            };
            let value = value
                .as_float()
                .or_else(|| value.as_integer().map(|i| i as f64))
                .unwrap_or(f64::NAN);
            assert_eq!(value, expected, "{}", key.path);
        }
    }

    #[test]
    fn check_notes_give_unit_and_interval() {
        let text = "[fluid]\ndensity = 998.0\nturbulence = \"none\"\n";
        let annotated = annotate(text);
        assert!(
            annotated.contains("density = 998.0  # kg/m^3, (0, 20000]"),
            "{annotated}"
        );
        assert!(annotated.contains("turbulence = \"none\"\n"), "{annotated}");
    }
}
