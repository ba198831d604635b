//! The table-driven validation cases: any tunnel row of Kranenburg et al. (2013) Table 1 and any
//! mobile-bed row of Dohmen-Janssen et al. (2001) Table 2, by condition name.

use super::data::{Source, Table};
use super::metrics::Tolerance;
use super::recipe::{self, Column, Drive, Material};
use super::steady::{NU_WATER, QUARTZ, WATER};
use super::{Check, Kind, ValidationCase};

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

/// The tunnel rows of the development set (Kranenburg et al. 2013, Table 1, in the table's
/// order), as the source states them: the run reads the data file, and a test checks that both
/// agree. The table's other tunnel rows are a hold-out: `validate NAME` runs any of them, but the
/// set does not, so no choice of the model is made on them.
pub fn named_tunnel_rows() -> Vec<TunnelRow> {
    #[rustfmt::skip]
    let rows = [
        // condition, T (s), D50 (mm), z_match (mm), U0, u_on, u_off (m/s), theta_max,
        // measured, closed-tunnel 1DV, open 1DV (1e-6 m^2/s), source
        ("B7", 6.5, 0.21, 200.0, 0.048, 0.9, -0.55, 1.03, 12.4, 17.7, 9.6, "Ribberink and Al-Salem (1994)"),
        ("B8", 6.5, 0.21, 200.0, 0.038, 1.27, -0.74, 1.9, 38.9, 46.5, 31.6, "Ribberink and Al-Salem (1994)"),
        ("B10", 9.1, 0.21, 200.0, 0.02, 0.94, -0.55, 1.02, 18.6, 20.5, 12.0, "Ribberink and Al-Salem (1994)"),
        ("B11", 9.1, 0.21, 200.0, 0.022, 1.23, -0.71, 1.64, 44.8, 53.6, 36.2, "Ribberink and Al-Salem (1994)"),
        ("B15", 5.0, 0.21, 200.0, 0.03, 0.95, -0.57, 1.22, 15.2, 17.9, 11.5, "Ribberink and Al-Salem (1994)"),
        ("C11", 6.5, 0.21, 108.0, -0.023, 1.4, -0.84, 2.23, 51.5, 37.7, 30.6, "Ribberink and Al-Salem (1995)"),
        ("MA5010", 5.0, 0.27, 80.0, 0.03, 1.38, -0.91, 1.89, 53.0, 44.2, 29.0, "O'Donoghue and Wright (2004)"),
        ("D12", 6.5, 0.128, 250.0, 0.062, 1.54, -1.0, 3.9, -228.3, -107.5, -113.9, "Ribberink and Chen (1993)"),
        ("FA5010", 5.0, 0.13, 80.0, 0.03, 1.38, -0.91, 3.33, -128.0, -57.0, -71.4, "O'Donoghue and Wright (2004)"),
    ];
    rows.iter()
        .map(
            |&(
                condition,
                period,
                d50_mm,
                z_match_mm,
                mean_velocity,
                u_on,
                u_off,
                theta_max,
                measured,
                closed_1dv,
                open_1dv,
                publication,
            )| TunnelRow {
                condition: condition.into(),
                period,
                d50_mm,
                z_match_mm,
                mean_velocity,
                u_on,
                u_off,
                theta_max,
                measured,
                closed_1dv,
                open_1dv,
                publication: publication.into(),
            },
        )
        .collect()
}

/// The validation case of a tunnel row.
pub fn tunnel_case(row: &TunnelRow, quick: bool) -> ValidationCase {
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
                matching_height: Some(row.z_match_mm * 1e-3),
            },
            shields: row.theta_max,
            water_depth: None,
            log_law_start: false,
            end: 0.0,
            quick,
            plan_grains: None,
            size_spread: None,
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
pub fn erosion_case(row: &ErosionRow, quick: bool) -> ValidationCase {
    let mut checks = vec![Check {
        key: "erosion_depth",
        what: "erosion depth d_c: still-bed level at flow reversal minus at the crest (grains faster than 1 cm/s move)".into(),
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
                matching_height: None,
            },
            shields: row.theta_w,
            water_depth: None,
            log_law_start: false,
            end: 0.0,
            quick,
            plan_grains: None,
            size_spread: None,
        },
        kind: Kind::Erosion,
    }
}
