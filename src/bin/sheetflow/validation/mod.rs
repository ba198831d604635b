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
pub mod steady;
pub mod summary;
pub mod tables;
pub mod variants;

use data::Source;
use metrics::Tolerance;
use recipe::Column;
pub use steady::{SWEEP_SHIELDS, sweep_case};
pub use tables::{
    EROSION_TABLE, ErosionRow, SANDS_TABLE, THICKNESS_TABLE, TUNNEL_TABLE, TunnelRow, erosion_case,
    named_erosion_rows, named_tunnel_rows, tunnel_case,
};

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
    /// A measured Reynolds shear stress -<u'w'> (file, z column, stress column in m^2/s^2),
    /// drawn beside the closure's stress of the model's mean flow.
    pub reynolds_stress: Option<(Source, &'static str, &'static str)>,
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

/// Every case of the validation set (`--quick`: the small versions, on the quick plan).
pub fn registry(quick: bool) -> Vec<ValidationCase> {
    let mut cases = vec![
        steady::revil_baudard_2015(quick),
        steady::bedload_turb_dem(quick),
        steady::maurin_2016(quick),
    ];
    cases.extend(SWEEP_SHIELDS.iter().map(|&theta| sweep_case(theta, quick)));
    cases.extend(
        named_tunnel_rows()
            .iter()
            .map(|row| tunnel_case(row, quick)),
    );
    cases.extend(
        named_erosion_rows()
            .iter()
            .map(|row| erosion_case(row, quick)),
    );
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
        return Ok(tunnel_case(&row, quick));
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
        return Ok(erosion_case(&row, quick));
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

/// The recipe's input of the quick case `name` of the set (for tests).
#[cfg(test)]
pub(crate) fn quick_column(name: &str) -> recipe::Column {
    registry(true)
        .into_iter()
        .find(|case| case.name == name)
        .expect("a case of the set")
        .column
}

#[cfg(test)]
mod tests {
    use super::recipe::{self, Drive};
    use super::*;

    #[test]
    fn every_case_builds_a_valid_case_file() {
        for quick in [false, true] {
            for case in registry(quick) {
                let text = case.column.case_text(&case.title);
                let parsed = sheetflow::case::parse(&text, &[], &case.name)
                    .unwrap_or_else(|error| panic!("{}: {:?}\n{text}", case.name, error.messages));
                sheetflow::case::resolve(parsed, std::path::Path::new("."))
                    .unwrap_or_else(|error| panic!("{}: {:?}\n{text}", case.name, error.messages));
            }
        }
    }

    #[test]
    fn a_tunnel_row_becomes_its_case() {
        let b8 = named_tunnel_rows()
            .into_iter()
            .find(|row| row.condition == "B8")
            .unwrap();
        let case = tunnel_case(&b8, false);
        let Drive::Oscillatory {
            u1,
            u2,
            period,
            current,
            ..
        } = case.column.drive
        else {
            panic!("a tunnel case is oscillatory");
        };
        assert_eq!((period, current), (6.5, 0.038));
        assert!((u1 + u2 - 1.27).abs() < 1e-9);
        assert_eq!(case.column.material.diameter, 2.1e-4);
        assert_eq!(case.column.material.grain_density, 2650.0);
        let text = case.column.case_text(&case.title);
        let parsed = sheetflow::case::parse(&text, &[], "b8").unwrap();
        let resolved = sheetflow::case::resolve(parsed, std::path::Path::new(".")).unwrap();
        // 16 x 8 grains in plan, 4 D cells, a 31.65 D bed at packing 0.6, 4 periods.
        assert!((resolved.domain.size[0] - 16.0 * 2.1e-4).abs() < 1e-15);
        assert_eq!(&resolved.domain.cells[..2], &[4, 2]);
        let count = resolved.particles.as_ref().unwrap().count.unwrap();
        assert_eq!(
            count,
            recipe::grain_count(2.1e-4, 31.65 * 2.1e-4, 16.0 * 8.0 * 2.1e-4 * 2.1e-4)
        );
        assert_eq!(resolved.time.end, 26.0);
        let body = sheetflow::case::body_force(&resolved, std::path::Path::new(".")).unwrap();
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
        // The lid stands at the source's z_match (200 mm) over the bed's top, rounded up to
        // whole layers of 2 D, over the rough layer (D) and the mobile bed.
        let bed_top = 2.1e-4 + recipe::bed_depth(2.1e-4, b8.theta_max);
        let water = resolved.domain.size[2] - bed_top;
        assert!(
            (0.2 - 1e-12..0.2 + 2.0 * 2.1e-4).contains(&water),
            "{water}"
        );
        let table: toml::Table = toml::from_str(&text).unwrap();
        for (section, key, value) in [
            ("fluid", "turbulence", "k_epsilon"),
            ("coupling", "seen_fluid", "local"),
            ("coupling", "porosity_rate", "centred"),
            ("contact", "wet_collisions", "legendre"),
            ("time", "vertical_diffusion", "implicit"),
        ] {
            assert_eq!(table[section][key].as_str(), Some(value), "{section}.{key}");
        }
        assert_eq!(table["particles"]["sleep"].as_bool(), Some(true));
        assert_eq!(table["time"]["max_dt"].as_float(), Some(1e-3));
    }

    #[test]
    fn an_erosion_row_becomes_a_sine_with_its_current() {
        let i1 = named_erosion_rows().remove(0);
        let case = erosion_case(&i1, false);
        assert_eq!(case.checks.len(), 2);
        let Drive::Oscillatory {
            u1,
            u2,
            period,
            current,
            ..
        } = case.column.drive
        else {
            panic!("an erosion case is oscillatory");
        };
        assert_eq!((u1, u2, period, current), (1.47, 0.0, 7.2, 0.26));
        // Its source states no height for the free stream: the lid stays at twice the wave
        // boundary layer of the orbital amplitude U1 T / 2 pi over k_s = 2.5 D (0.32 mm).
        let excursion = 1.47 * 7.2 / std::f64::consts::TAU;
        let expected = 2.0 * recipe::wave_boundary_layer(excursion, 3.2e-4);
        assert!(expected > 0.02 && (case.column.water() - expected).abs() < 1e-15);
        assert_eq!(
            erosion_case(&named_erosion_rows()[1], false).checks.len(),
            1
        );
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
