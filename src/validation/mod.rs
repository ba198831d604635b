//! Validation against measurements: `sheetflow validate`.
//!
//! Each [`ValidationCase`] names its reference, the data files it reads (at run time, from a
//! data directory; the measured files are third-party and never part of this repository), the
//! conditions, the headline values the sources state, and the checks with their tolerances.
//! Its case file is built by the one recipe of [`recipe`]; the run is an ordinary
//! `sheetflow run`, and [`report`] compares its outputs with the measurements.
//!
//! Families:
//! - steady sheet flow and turbulent bedload profiles (Revil-Baudard et al. 2015; the YADE
//!   fluid-DEM bedload profiles of SedFoam's `1DBedLoadTurb` and of Maurin et al. 2016):
//!   the Einstein number q*, the level where phi = 0.08 and phi(z);
//! - oscillatory-tunnel net transport: any tunnel row of Kranenburg et al. (2013) Table 1, by
//!   its condition name;
//! - erosion depth and sheet-flow thickness: any row of Dohmen-Janssen et al. (2001) Table 2;
//! - steady bedload into sheet flow: a sweep of the Shields number from 0.1 to 2 beside the
//!   Meyer-Peter & Mueller to Wong & Parker band (no data file).

pub mod data;
pub mod metrics;
pub mod profiles;
pub mod recipe;
pub mod report;

use data::{Source, Table};
use metrics::Tolerance;
use recipe::{Column, Drive, Material};

/// One comparison: what, its unit, the measured value and the tolerance.
#[derive(Clone, Debug, PartialEq)]
pub struct Check {
    /// Short key (`q_star`, `z_phi_008`, ...).
    pub key: &'static str,
    pub what: String,
    pub unit: &'static str,
    /// The measured value as the source states it.
    pub measured: f64,
    pub tolerance: Tolerance,
}

/// How the measured profile of a steady case is read.
#[derive(Clone, Debug, PartialEq)]
pub struct ProfileReference {
    /// The file with z and phi, and the names of those columns.
    pub source: Source,
    pub z: &'static str,
    pub phi: &'static str,
    /// Factor that turns the z column into metres.
    pub z_scale: f64,
    /// Velocity columns (file, z column, velocity column, label), in m/s; the first is the
    /// grain velocity that sets the still-bed level.
    pub velocities: Vec<(Source, &'static str, &'static str, &'static str)>,
    /// What the still-bed criterion (5 % of a largest speed) refers to.
    pub moving_reference: MovingReference,
}

/// The speed a still-bed criterion takes its fraction of.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum MovingReference {
    /// The largest grain velocity (a DEM reference profile).
    Grains,
    /// The largest velocity of a record that follows the grains in the sheet and the water above
    /// it (acoustic velocimetry); the model's counterpart is its largest fluid velocity.
    FluidAbove,
}

/// What a case compares.
#[derive(Clone, Debug, PartialEq)]
pub enum Kind {
    /// Time-averaged profiles and transport of a steady run.
    Steady(ProfileReference),
    /// Net transport per period of a tunnel row (1DV model values of the source beside it).
    Tunnel { closed_1dv: f64, open_1dv: f64 },
    /// Erosion depth and sheet-flow thickness.
    Erosion,
    /// Steady transport beside the band of two bedload formulae at the run's own Shields
    /// number: Wong & Parker (2006) below, Meyer-Peter & Mueller (1948) above.
    Band,
}

/// A validation case.
#[derive(Clone, Debug, PartialEq)]
pub struct ValidationCase {
    pub name: String,
    pub title: String,
    pub reference: String,
    pub sources: Vec<Source>,
    /// The conditions, one per line.
    pub conditions: Vec<String>,
    pub checks: Vec<Check>,
    /// The recipe's input.
    pub column: Column,
    pub kind: Kind,
}

const RB_PHI: Source = Source {
    file: "data/revil-baudard-2015/Revil-Baudard2015_phi.txt",
    origin: "Revil-Baudard et al. (2015), J. Fluid Mech. 767, via SedFoam (github:SedFoam/sedfoam, tutorials/Py/DATA/)",
    columns: "zPhiExp (m), phiExp (-)",
};
const RB_VELOCITY: Source = Source {
    file: "data/revil-baudard-2015/Revil-Baudard2015_uRxz.txt",
    origin: "Revil-Baudard et al. (2015), J. Fluid Mech. 767, via SedFoam (github:SedFoam/sedfoam, tutorials/Py/DATA/)",
    columns: "zExp (m), uExp (m/s)",
};
const YADE_BEDLOAD: Source = Source {
    file: "data/bedload-turb-dem/BedloadTurbDEM.txt",
    origin: "the YADE fluid-DEM reference of SedFoam's 1DBedLoadTurb tutorial (Chassagne et al. 2023; coupling of Maurin et al. 2015), github:SedFoam/sedfoam tutorials/Py/DATA/",
    columns: "z (m above the floor), phi (-), vxP and vxF (m/s)",
};
const MAURIN_PROFILE: Source = Source {
    file: "validation/maurin-2016-dem-bedload-profile/Maurin2016_r2d6s2_DEM_profile.csv",
    origin: "Maurin, Chauchat & Frey (2016), J. Fluid Mech. 804, DEM profile r2d6s2 via github:LeDernier/bedload_simulation",
    columns: "z (grain diameters), phi (-), vx and vfx (m/s)",
};
/// Kranenburg et al. (2013) Table 1.
pub const TUNNEL_TABLE: Source = Source {
    file: "validation/kranenburg-2013-net-transport/kranenburg2013_table1.csv",
    origin: "Kranenburg, Ribberink, Schretlen & Uittenbogaard (2013), J. Geophys. Res. Earth Surf. 118, Table 1",
    columns: "condition, T_s, d50_mm, z_match_mm, U0_m_s, u_on_red_m_s, u_off_red_m_s, theta_max, qs_meas_1e-6_m2_s, qs_comp_closed_1e-6_m2_s, qs_comp_open_1e-6_m2_s, facility",
};
/// Dohmen-Janssen et al. (2001) Table 2.
pub const EROSION_TABLE: Source = Source {
    file: "validation/dohmen-janssen-2001-erosion-depth/dohmen-janssen2001_table2_conditions_erosion_depth.csv",
    origin: "Dohmen-Janssen, Hassan & Ribberink (2001), J. Geophys. Res. 106(C11), Table 2",
    columns: "condition, bed, D50_mm, T_s, u_a_m_s, u_m_m_s, theta_w, d_c_mm",
};
/// Dohmen-Janssen et al. (2001) Table 1, the sands.
pub const SANDS_TABLE: Source = Source {
    file: "validation/dohmen-janssen-2001-erosion-depth/dohmen-janssen2001_table1_sands.csv",
    origin: "Dohmen-Janssen, Hassan & Ribberink (2001), J. Geophys. Res. 106(C11), Table 1",
    columns: "D50_mm, ws_mm_s",
};
/// Dohmen-Janssen et al. (2001), sheet-flow thickness list of section 3.2.
pub const THICKNESS_TABLE: Source = Source {
    file: "validation/dohmen-janssen-2001-erosion-depth/dohmen-janssen2001_sheet_flow_thickness.csv",
    origin: "Dohmen-Janssen, Hassan & Ribberink (2001), J. Geophys. Res. 106(C11), section 3.2",
    columns: "condition, delta_s_mm",
};

const QUARTZ: f64 = 2650.0;
const WATER: f64 = 1000.0;
const NU_WATER: f64 = 1.0e-6;

/// Revil-Baudard et al. (2015): steady turbulent sheet flow of 3 mm PMMA.
fn revil_baudard_2015(quick: bool) -> ValidationCase {
    let diameter = 3.0e-3;
    ValidationCase {
        name: "revil_baudard_2015".into(),
        title: "Steady turbulent sheet flow of 3 mm PMMA (Revil-Baudard et al. 2015)".into(),
        reference: "Revil-Baudard, T., Chauchat, J., Hurther, D., Barraud, P.-A. (2015). \
                    Investigation of sheet-flow processes based on novel acoustic high-resolution \
                    velocity and concentration measurements. J. Fluid Mech. 767, 1-30."
            .into(),
        sources: vec![RB_PHI, RB_VELOCITY],
        conditions: vec![
            "PMMA, D = 3.0 mm, rho_s = 1190 kg/m^3; water rho = 1000 kg/m^3, nu = 1e-6 m^2/s"
                .into(),
            "u* = 0.05 m/s, theta = 0.44, bulk velocity about 0.52 m/s".into(),
            "driven by rho g S = 18.639 Pa/m (S = 1.90e-3) over 0.134 m of water (u*^2 / (g S))"
                .into(),
            "the run starts at the log law of u* and averages over its second half (20-40 s)"
                .into(),
        ],
        checks: vec![
            Check {
                key: "q_star",
                what: "Einstein number q* = q_s / sqrt((s - 1) g D^3)".into(),
                unit: "",
                measured: 5.1,
                tolerance: Tolerance::Relative(0.3),
            },
            Check {
                key: "z_phi_008",
                what: "height of phi = 0.08 above the still bed".into(),
                unit: "mm",
                measured: 16.4,
                tolerance: Tolerance::Absolute(2.0 * diameter * 1e3),
            },
            Check {
                key: "phi_rms",
                what: "RMS of phi(z) - phi_measured(z) over the sheet layer".into(),
                unit: "",
                measured: 0.0,
                tolerance: Tolerance::Absolute(0.08),
            },
        ],
        column: Column {
            material: Material {
                diameter,
                grain_density: 1190.0,
                fluid_density: WATER,
                viscosity: WATER * NU_WATER,
                restitution: 0.9,
                friction: 0.4,
                settling_velocity: Some(0.0575),
            },
            drive: Drive::PressureGradient {
                acceleration: 0.018639,
            },
            shields: 0.44,
            water_depth: Some(0.134),
            log_law_start: true,
            end: if quick { 3.0 } else { 40.0 },
            quick,
        },
        kind: Kind::Steady(ProfileReference {
            source: RB_PHI,
            z: "zPhiExp",
            phi: "phiExp",
            z_scale: 1.0,
            velocities: vec![(RB_VELOCITY, "zExp", "uExp", "measured u (ACVP)")],
            moving_reference: MovingReference::FluidAbove,
        }),
    }
}

/// Turbulent bedload of 6 mm glass beads on a slope of 0.05: a coupled YADE fluid-DEM reference.
fn bedload_turb_dem(quick: bool) -> ValidationCase {
    ValidationCase {
        name: "bedload_turb_dem".into(),
        title: "Turbulent bedload of 6 mm glass beads on a 5 % slope (YADE fluid-DEM, code against code)".into(),
        reference: "The YADE DEM + 1-D RANS reference of SedFoam's 1DBedLoadTurb tutorial \
                    (Chassagne, Bonamy & Chauchat 2023, J. Fluid Mech. 964, A27; coupling of \
                    Maurin et al. 2015, Phys. Fluids 27, 113302)."
            .into(),
        sources: vec![YADE_BEDLOAD],
        conditions: vec![
            "glass spheres D = 6 mm, rho_s = 2500 kg/m^3, friction 0.4, restitution 0.7".into(),
            "slope S = 0.05 driving both phases by gravity; domain 0.183 m high, free surface".into(),
            "theta about 0.6 (depends on the bed level chosen); the run averages over 10-20 s".into(),
        ],
        checks: vec![Check {
            key: "q_star",
            what: "Einstein number q* = q_s / sqrt((s - 1) g D^3)".into(),
            unit: "",
            measured: 2.34,
            tolerance: Tolerance::Relative(0.3),
        }],
        column: Column {
            material: Material {
                diameter: 6.0e-3,
                grain_density: 2500.0,
                fluid_density: WATER,
                viscosity: WATER * NU_WATER,
                restitution: 0.7,
                friction: 0.4,
                settling_velocity: None,
            },
            drive: Drive::Slope { slope: 0.05 },
            shields: 0.6,
            // 0.183 m in all, less the rough layer and the 12.4 D bed of the reference.
            water_depth: Some(0.183 - 13.4 * 6.0e-3),
            log_law_start: true,
            end: if quick { 4.0 } else { 20.0 },
            quick,
        },
        kind: Kind::Steady(ProfileReference {
            source: YADE_BEDLOAD,
            z: "z",
            phi: "phi",
            z_scale: 1.0,
            velocities: vec![
                (YADE_BEDLOAD, "z", "vxP", "reference grains"),
                (YADE_BEDLOAD, "z", "vxF", "reference fluid"),
            ],
            moving_reference: MovingReference::Grains,
        }),
    }
}

/// Maurin et al. (2016), DEM profile r2d6s2: the same beads, slope 0.05, 10 D bed.
fn maurin_2016(quick: bool) -> ValidationCase {
    ValidationCase {
        name: "maurin_2016".into(),
        title: "Turbulent bedload, DEM profile r2d6s2 (Maurin et al. 2016, code against code)"
            .into(),
        reference: "Maurin, R., Chauchat, J., Frey, P. (2016). Dense granular flow rheology in \
                    turbulent bedload transport. J. Fluid Mech. 804, 490-512."
            .into(),
        sources: vec![MAURIN_PROFILE],
        conditions: vec![
            "spheres D = 6 mm, rho_s = 2500 kg/m^3, friction 0.4, restitution 0.5".into(),
            "slope 0.05, bed 10 D under 17.5 D of water; theta = 0.468 (max Reynolds stress)"
                .into(),
            "the run averages over 10-20 s".into(),
        ],
        checks: vec![Check {
            key: "q_star",
            what: "Einstein number q* = q_s / sqrt((s - 1) g D^3)".into(),
            unit: "",
            measured: 1.82,
            tolerance: Tolerance::Relative(0.3),
        }],
        column: Column {
            material: Material {
                diameter: 6.0e-3,
                grain_density: 2500.0,
                fluid_density: WATER,
                viscosity: WATER * NU_WATER,
                restitution: 0.5,
                friction: 0.4,
                settling_velocity: None,
            },
            drive: Drive::Slope { slope: 0.05 },
            shields: 0.468,
            water_depth: Some(17.5 * 6.0e-3),
            log_law_start: true,
            end: if quick { 4.0 } else { 20.0 },
            quick,
        },
        kind: Kind::Steady(ProfileReference {
            source: MAURIN_PROFILE,
            z: "z",
            phi: "phi",
            z_scale: 6.0e-3,
            velocities: vec![
                (MAURIN_PROFILE, "z", "vx", "reference grains"),
                (MAURIN_PROFILE, "z", "vfx", "reference fluid"),
            ],
            moving_reference: MovingReference::Grains,
        }),
    }
}

/// One tunnel condition of Kranenburg et al. (2013) Table 1.
#[derive(Clone, Debug, PartialEq)]
pub struct TunnelRow {
    pub condition: String,
    pub period: f64,
    pub d50_mm: f64,
    pub z_match_mm: f64,
    pub mean_velocity: f64,
    pub u_on: f64,
    pub u_off: f64,
    pub theta_max: f64,
    pub measured: f64,
    pub closed_1dv: f64,
    pub open_1dv: f64,
    pub publication: String,
}

impl TunnelRow {
    /// The tunnel row `condition` of the table; None when the table has no such tunnel row.
    pub fn from_table(table: &Table, condition: &str) -> Result<Option<TunnelRow>, String> {
        let Some(row) = table.row_where("condition", condition)? else {
            return Ok(None);
        };
        if row.text("facility")? != "tunnel" {
            return Ok(None);
        }
        Ok(Some(TunnelRow {
            condition: condition.to_string(),
            period: row.number("T_s")?,
            d50_mm: row.number("d50_mm")?,
            z_match_mm: row.number("z_match_mm")?,
            mean_velocity: row.number("U0_m_s")?,
            u_on: row.number("u_on_red_m_s")?,
            u_off: row.number("u_off_red_m_s")?,
            theta_max: row.number("theta_max")?,
            measured: row.number("qs_meas_1e-6_m2_s")?,
            closed_1dv: row.number("qs_comp_closed_1e-6_m2_s")?,
            open_1dv: row.number("qs_comp_open_1e-6_m2_s")?,
            publication: row.text("original_publication")?.to_string(),
        }))
    }
}

/// The tunnel rows in the validation set, as the source states them (the run reads the data
/// file; a test checks that both agree).
pub fn named_tunnel_rows() -> Vec<TunnelRow> {
    let row = |condition: &str,
               period,
               z_match_mm,
               mean_velocity,
               u_on,
               u_off,
               theta_max,
               measured,
               closed_1dv,
               open_1dv,
               publication: &str| TunnelRow {
        condition: condition.into(),
        period,
        d50_mm: 0.21,
        z_match_mm,
        mean_velocity,
        u_on,
        u_off,
        theta_max,
        measured,
        closed_1dv,
        open_1dv,
        publication: publication.into(),
    };
    vec![
        row(
            "B8",
            6.5,
            200.0,
            0.038,
            1.27,
            -0.74,
            1.90,
            38.9,
            46.5,
            31.6,
            "Ribberink and Al-Salem (1994)",
        ),
        row(
            "B11",
            9.1,
            200.0,
            0.022,
            1.23,
            -0.71,
            1.64,
            44.8,
            53.6,
            36.2,
            "Ribberink and Al-Salem (1994)",
        ),
        row(
            "C11",
            6.5,
            108.0,
            -0.023,
            1.40,
            -0.84,
            2.23,
            51.5,
            37.7,
            30.6,
            "Ribberink and Al-Salem (1995)",
        ),
    ]
}

/// The validation case of a tunnel row.
pub fn tunnel_case(row: &TunnelRow) -> ValidationCase {
    let (u1, u2) = recipe::stokes2_matched(row.u_on, row.u_off);
    ValidationCase {
        name: row.condition.to_lowercase(),
        title: format!(
            "Oscillatory tunnel, velocity-skewed flow, condition {} ({})",
            row.condition, row.publication
        ),
        reference: format!(
            "{}, as compiled in Kranenburg, W.M., Ribberink, J.S., Schretlen, J.J.L.M., \
             Uittenbogaard, R.E. (2013). J. Geophys. Res. Earth Surf. 118, 122-139, Table 1.",
            row.publication
        ),
        sources: vec![TUNNEL_TABLE],
        conditions: vec![
            format!(
                "quartz D50 = {} mm, rho_s = 2650 kg/m^3 (the table states none)",
                row.d50_mm
            ),
            format!(
                "T = {} s; at z = {} mm: u_on = {} m/s, u_off = {} m/s (reduced signal), U0 = {} m/s",
                row.period, row.z_match_mm, row.u_on, row.u_off, row.mean_velocity
            ),
            format!(
                "free stream U0 + U1 cos + U2 cos 2 with U1 = {u1:.4}, U2 = {u2:.4} m/s; theta_max = {}",
                row.theta_max
            ),
            format!(
                "1DV model of the source: {} (closed tunnel), {} (open) x 1e-6 m^2/s",
                row.closed_1dv, row.open_1dv
            ),
        ],
        checks: vec![Check {
            key: "net_transport",
            what: format!(
                "net transport <q_s> over {} periods after one of spin-up",
                recipe::PERIODS
            ),
            unit: "1e-6 m^2/s",
            measured: row.measured,
            tolerance: Tolerance::SignAndRelative(0.3),
        }],
        column: Column {
            material: Material {
                diameter: row.d50_mm * 1e-3,
                grain_density: QUARTZ,
                fluid_density: WATER,
                viscosity: WATER * NU_WATER,
                restitution: 0.9,
                friction: 0.4,
                settling_velocity: None,
            },
            drive: Drive::Oscillatory {
                u1,
                u2,
                period: row.period,
                current: row.mean_velocity,
            },
            shields: row.theta_max,
            water_depth: None,
            log_law_start: false,
            end: 0.0,
            quick: false,
        },
        kind: Kind::Tunnel {
            closed_1dv: row.closed_1dv,
            open_1dv: row.open_1dv,
        },
    }
}

/// One condition of Dohmen-Janssen et al. (2001) Table 2 with its sheet-flow thickness.
#[derive(Clone, Debug, PartialEq)]
pub struct ErosionRow {
    pub condition: String,
    pub d50_mm: f64,
    pub period: f64,
    pub amplitude: f64,
    pub current: f64,
    pub theta_w: f64,
    pub erosion_mm: f64,
    pub thickness_mm: Option<f64>,
    /// Measured settling velocity of the sand (m/s), from the source's sand table.
    pub settling_velocity: Option<f64>,
}

impl ErosionRow {
    /// The mobile-bed row `condition`; None when the table has none.
    pub fn from_tables(
        conditions: &Table,
        thickness: &Table,
        sands: &Table,
        condition: &str,
    ) -> Result<Option<ErosionRow>, String> {
        let Some(row) = conditions.row_where("condition", condition)? else {
            return Ok(None);
        };
        let Some(erosion_mm) = row.optional("d_c_mm")? else {
            return Ok(None);
        };
        let thickness_mm = match thickness.row_where("condition", condition)? {
            Some(row) => Some(row.number("delta_s_mm")?),
            None => None,
        };
        let d50 = row.text("D50_mm")?;
        let settling_velocity = match sands.row_where("D50_mm", d50)? {
            Some(sand) => Some(sand.number("ws_mm_s")? / 1000.0),
            None => None,
        };
        Ok(Some(ErosionRow {
            settling_velocity,
            condition: condition.to_string(),
            d50_mm: row.number("D50_mm")?,
            period: row.number("T_s")?,
            amplitude: row.number("u_a_m_s")?,
            current: row.number("u_m_m_s")?,
            theta_w: row.number("theta_w")?,
            erosion_mm,
            thickness_mm,
        }))
    }
}

/// The erosion rows in the validation set, as the source states them.
pub fn named_erosion_rows() -> Vec<ErosionRow> {
    let row = |condition: &str, d50_mm, amplitude, current, theta_w, erosion_mm, thickness_mm| {
        ErosionRow {
            condition: String::from(condition),
            d50_mm,
            period: 7.2,
            amplitude,
            current,
            theta_w,
            erosion_mm,
            thickness_mm,
            settling_velocity: Some(if d50_mm == 0.32 { 0.0429 } else { 0.026 }),
        }
    };
    vec![
        row("I1", 0.32, 1.47, 0.26, 1.44, 2.0, Some(5.0)),
        row("I2", 0.32, 1.70, 0.25, 1.87, 2.5, None),
        row("E2", 0.21, 1.47, 0.23, 2.02, 2.0, Some(6.0)),
    ]
}

/// The validation case of an erosion row.
pub fn erosion_case(row: &ErosionRow) -> ValidationCase {
    let mut checks = vec![Check {
        key: "erosion_depth",
        what: "erosion depth d_c: still-bed level at flow reversal minus at the crest".into(),
        unit: "mm",
        measured: row.erosion_mm,
        tolerance: Tolerance::RelativeOrAbsolute {
            relative: 0.3,
            absolute: 0.5,
        },
    }];
    if let Some(thickness) = row.thickness_mm {
        checks.push(Check {
            key: "sheet_thickness",
            what: "sheet-flow thickness delta_s: still bed at the crest to c = 0.08 of the time-mean profile".into(),
            unit: "mm",
            measured: thickness,
            tolerance: Tolerance::Relative(0.3),
        });
    }
    ValidationCase {
        name: row.condition.to_lowercase(),
        title: format!(
            "Oscillatory sheet flow with a current, condition {} (Dohmen-Janssen et al. 2001)",
            row.condition
        ),
        reference: "Dohmen-Janssen, C.M., Hassan, W.N., Ribberink, J.S. (2001). Mobile-bed \
                    effects in oscillatory sheet flow. J. Geophys. Res. 106(C11), 27103-27115."
            .into(),
        sources: vec![EROSION_TABLE, THICKNESS_TABLE, SANDS_TABLE],
        conditions: vec![
            format!(
                "quartz D50 = {} mm, rho_s = 2650 kg/m^3, measured settling velocity {} m/s (the drag is scaled to it)",
                row.d50_mm,
                row.settling_velocity.map_or("-".into(), |w| w.to_string())
            ),
            format!(
                "sine u_a = {} m/s, T = {} s, plus a current u_m = {} m/s; theta_w = {}",
                row.amplitude, row.period, row.current, row.theta_w
            ),
        ],
        checks,
        column: Column {
            material: Material {
                diameter: row.d50_mm * 1e-3,
                grain_density: QUARTZ,
                fluid_density: WATER,
                viscosity: WATER * NU_WATER,
                restitution: 0.9,
                friction: 0.4,
                settling_velocity: row.settling_velocity,
            },
            drive: Drive::Oscillatory {
                u1: row.amplitude,
                u2: 0.0,
                period: row.period,
                current: row.current,
            },
            shields: row.theta_w,
            water_depth: None,
            log_law_start: false,
            end: 0.0,
            quick: false,
        },
        kind: Kind::Erosion,
    }
}

/// Shields numbers of the steady sweep from bedload into sheet flow.
pub const SWEEP_SHIELDS: [f64; 4] = [0.1, 0.3, 1.0, 2.0];

/// One point of the steady sweep: 0.25 mm quartz under 40 D of water, driven by the pressure
/// gradient that gives the bed the Shields number `theta` (rho a H = theta (rho_s - rho) g D).
pub fn sweep_case(theta: f64, quick: bool) -> ValidationCase {
    let diameter = 2.5e-4;
    let depth = 40.0 * diameter;
    let reduced = (QUARTZ - WATER) * crate::forcing::GRAVITY * diameter;
    let acceleration = theta * reduced / (WATER * depth);
    let (wong_parker, mpm) = (
        crate::formulae::steady::wong_parker(theta),
        crate::formulae::steady::meyer_peter_muller(theta),
    );
    ValidationCase {
        name: format!("shields_{}", format!("{theta:.1}").replace('.', "_")),
        title: format!(
            "Steady bedload into sheet flow, 0.25 mm quartz at theta = {theta} (the Meyer-Peter & Mueller to Wong & Parker band)"
        ),
        reference: "Meyer-Peter, E., Mueller, R. (1948), Proc. 2nd IAHR Congress, Stockholm;                     Wong, M., Parker, G. (2006), J. Hydraul. Eng. 132(11), 1159-1168."
            .into(),
        sources: Vec::new(),
        conditions: vec![
            format!("quartz D = 0.25 mm under 40 D = 10 mm of water, driven at a = {acceleration:.4} m/s^2"),
            "the band is evaluated at the run's own bed Shields number (tau_bed at the initial still bed), averaged over the second half of the run (1.5-3 s; --quick: 0.25-0.5 s)".into(),
        ],
        checks: vec![Check {
            key: "phi_band",
            what: "Einstein number Phi = q_s / sqrt((s - 1) g D^3) in the Wong & Parker to Meyer-Peter & Mueller band".into(),
            unit: "",
            measured: (wong_parker * mpm).sqrt(),
            tolerance: Tolerance::Band {
                low: wong_parker,
                high: mpm,
                margin: 0.3,
            },
        }],
        column: Column {
            material: Material {
                diameter,
                grain_density: QUARTZ,
                fluid_density: WATER,
                viscosity: WATER * NU_WATER,
                restitution: 0.9,
                friction: 0.4,
                settling_velocity: None,
            },
            drive: Drive::PressureGradient { acceleration },
            shields: theta,
            water_depth: Some(depth),
            log_law_start: true,
            end: if quick { 0.5 } else { 3.0 },
            quick,
        },
        kind: Kind::Band,
    }
}

/// Every case of the validation set (`--quick`: the small versions of the steady ones).
pub fn registry(quick: bool) -> Vec<ValidationCase> {
    let mut cases = vec![
        revil_baudard_2015(quick),
        bedload_turb_dem(quick),
        maurin_2016(quick),
    ];
    cases.extend(SWEEP_SHIELDS.iter().map(|&theta| sweep_case(theta, quick)));
    cases.extend(named_tunnel_rows().iter().map(tunnel_case));
    cases.extend(named_erosion_rows().iter().map(erosion_case));
    cases
}

/// The case `name`: a case of the set, or any tunnel row of Kranenburg et al. (2013) or row of
/// Dohmen-Janssen et al. (2001) by its condition name (read from the data directory).
pub fn find(name: &str, quick: bool, data: &std::path::Path) -> Result<ValidationCase, String> {
    let lower = name.to_lowercase();
    let steady = registry(quick)
        .into_iter()
        .find(|case| case.name == lower && matches!(case.kind, Kind::Steady(_) | Kind::Band));
    if let Some(case) = steady {
        return Ok(case);
    }
    let tunnel = data::read(data, &TUNNEL_TABLE)?;
    let upper = name.to_uppercase();
    let condition = tunnel
        .texts("condition")?
        .into_iter()
        .find(|c| c.to_uppercase() == upper);
    if let Some(condition) = &condition
        && let Some(row) = TunnelRow::from_table(&tunnel, condition)?
    {
        return Ok(tunnel_case(&row));
    }
    let erosion = data::read(data, &EROSION_TABLE)?;
    let thickness = data::read(data, &THICKNESS_TABLE)?;
    let sands = data::read(data, &SANDS_TABLE)?;
    let condition = erosion
        .texts("condition")?
        .into_iter()
        .find(|c| c.to_uppercase() == upper);
    if let Some(condition) = &condition
        && let Some(row) = ErosionRow::from_tables(&erosion, &thickness, &sands, condition)?
    {
        return Ok(erosion_case(&row));
    }
    Err(format!(
        "no validation case `{name}`: the set is {}, and any tunnel row of {} or mobile-bed row \
         of {} runs by its condition name (`sheetflow validate --list`)",
        registry(false)
            .iter()
            .map(|case| case.name.as_str())
            .collect::<Vec<_>>()
            .join(", "),
        TUNNEL_TABLE.file,
        EROSION_TABLE.file
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_case_builds_a_valid_case_file() {
        for quick in [false, true] {
            for case in registry(quick) {
                let text = case.column.case_text(&case.title);
                let parsed = crate::case::parse(&text, &[], &case.name)
                    .unwrap_or_else(|error| panic!("{}: {:?}\n{text}", case.name, error.messages));
                crate::case::resolve(parsed, std::path::Path::new("."))
                    .unwrap_or_else(|error| panic!("{}: {:?}\n{text}", case.name, error.messages));
            }
        }
    }

    #[test]
    fn a_tunnel_row_becomes_its_case() {
        let b8 = named_tunnel_rows().remove(0);
        let case = tunnel_case(&b8);
        let Drive::Oscillatory {
            u1,
            u2,
            period,
            current,
        } = case.column.drive
        else {
            panic!("a tunnel case is oscillatory");
        };
        assert_eq!((period, current), (6.5, 0.038));
        assert!((u1 + u2 - 1.27).abs() < 1e-9);
        assert_eq!(case.column.material.diameter, 2.1e-4);
        assert_eq!(case.column.material.grain_density, 2650.0);
        let text = case.column.case_text(&case.title);
        let parsed = crate::case::parse(&text, &[], "b8").unwrap();
        let resolved = crate::case::resolve(parsed, std::path::Path::new(".")).unwrap();
        // 16 x 8 grains in plan, 4 D cells, a 31.65 D bed at packing 0.6, 4 periods.
        assert!((resolved.domain.size[0] - 16.0 * 2.1e-4).abs() < 1e-15);
        assert_eq!(&resolved.domain.cells[..2], &[4, 2]);
        let count = resolved.particles.as_ref().unwrap().count.unwrap();
        assert_eq!(
            count,
            recipe::grain_count(2.1e-4, 31.65 * 2.1e-4, 16.0 * 8.0 * 2.1e-4 * 2.1e-4)
        );
        assert_eq!(resolved.time.end, 26.0);
        let body = crate::case::body_force(&resolved, std::path::Path::new(".")).unwrap();
        let free_stream: Vec<f64> = (0..6500)
            .map(|k| body.free_stream(k as f64 * 1e-3).unwrap())
            .collect();
        let max = free_stream.iter().copied().fold(f64::MIN, f64::max);
        let min = free_stream.iter().copied().fold(f64::MAX, f64::min);
        assert!(
            (max - 1.27).abs() < 1e-4 && (min + 0.74).abs() < 1e-4,
            "{max} {min}"
        );
        assert!(
            free_stream[0].abs() < 1e-12,
            "the run starts at a zero up-crossing"
        );
    }

    #[test]
    fn an_erosion_row_becomes_a_sine_with_its_current() {
        let i1 = named_erosion_rows().remove(0);
        let case = erosion_case(&i1);
        assert_eq!(case.checks.len(), 2);
        let Drive::Oscillatory {
            u1,
            u2,
            period,
            current,
        } = case.column.drive
        else {
            panic!("an erosion case is oscillatory");
        };
        assert_eq!((u1, u2, period, current), (1.47, 0.0, 7.2, 0.26));
        assert_eq!(erosion_case(&named_erosion_rows()[1]).checks.len(), 1);
    }

    /// The headline values kept in this repository agree with the data files, where these are
    /// at hand (`../shared`; skipped with a note otherwise).
    #[test]
    fn the_named_rows_agree_with_the_data_files() {
        let data = data::data_directory(None);
        let Ok(tunnel) = data::read(&data, &TUNNEL_TABLE) else {
            eprintln!("skipped: no validation data in {}", data.display());
            return;
        };
        for row in named_tunnel_rows() {
            assert_eq!(
                TunnelRow::from_table(&tunnel, &row.condition).unwrap(),
                Some(row)
            );
        }
        let erosion = data::read(&data, &EROSION_TABLE).unwrap();
        let thickness = data::read(&data, &THICKNESS_TABLE).unwrap();
        let sands = data::read(&data, &SANDS_TABLE).unwrap();
        for row in named_erosion_rows() {
            let read =
                ErosionRow::from_tables(&erosion, &thickness, &sands, &row.condition).unwrap();
            assert_eq!(read, Some(row));
        }
        assert!(
            TunnelRow::from_table(&tunnel, "1265m").unwrap().is_none(),
            "a flume row"
        );
        assert!(find("MA5010", false, &data).is_ok());
        assert!(find("h6", false, &data).is_ok());
        assert!(
            find("G4", false, &data).is_err(),
            "the fixed-bed test has no erosion depth"
        );
    }
}
