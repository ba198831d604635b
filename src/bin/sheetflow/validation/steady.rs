//! The steady validation cases: Revil-Baudard et al. (2015) sheet flow, the YADE and Maurin et al.
//! (2016) turbulent-bedload profiles, and the Shields sweep beside the bedload formulae.

use super::data::Source;
use super::metrics::Tolerance;
use super::recipe::{Column, Drive, Material};
use super::{Check, Kind, MovingReference, ProfileReference, ValidationCase};

/// Grain density of quartz (kg/m^3), where a source states none.
pub(super) const QUARTZ: f64 = 2650.0;
/// Water density (kg/m^3) and kinematic viscosity (m^2/s) of the sources.
pub(super) const WATER: f64 = 1000.0;
pub(super) const NU_WATER: f64 = 1.0e-6;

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

/// Revil-Baudard et al. (2015): steady turbulent sheet flow of 3 mm PMMA.
pub(super) fn revil_baudard_2015(quick: bool) -> ValidationCase {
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
            plan_grains: None,
            size_spread: None,
        },
        kind: Kind::Steady(ProfileReference {
            source: RB_PHI,
            z: "zPhiExp",
            phi: "phiExp",
            z_scale: 1.0,
            velocities: vec![(RB_VELOCITY, "zExp", "uExp", "measured u (ACVP)")],
            moving_reference: MovingReference::FluidAbove,
            reynolds_stress: Some((RB_VELOCITY, "zExp", "RxzExp")),
        }),
    }
}

/// Turbulent bedload of 6 mm glass beads on a slope of 0.05: a coupled YADE fluid-DEM reference.
pub(super) fn bedload_turb_dem(quick: bool) -> ValidationCase {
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
            plan_grains: None,
            size_spread: None,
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
            reynolds_stress: None,
        }),
    }
}

/// Maurin et al. (2016), DEM profile r2d6s2: the same beads, slope 0.05, 10 D bed.
pub(super) fn maurin_2016(quick: bool) -> ValidationCase {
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
            plan_grains: None,
            size_spread: None,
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
            reynolds_stress: None,
        }),
    }
}

/// Shields numbers of the steady sweep from bedload into sheet flow.
pub const SWEEP_SHIELDS: [f64; 4] = [0.1, 0.3, 1.0, 2.0];

/// Simulated time of a sweep point on the full plan (s), averaged over its second half.
pub const SWEEP_END: f64 = 10.0;

/// One point of the steady sweep: 0.25 mm quartz under 40 D of water, driven by the pressure
/// gradient that gives the bed the Shields number `theta` (rho a H = theta (rho_s - rho) g D).
pub fn sweep_case(theta: f64, quick: bool) -> ValidationCase {
    let diameter = 2.5e-4;
    let depth = 40.0 * diameter;
    let reduced = (QUARTZ - WATER) * sheetflow::forcing::GRAVITY * diameter;
    let acceleration = theta * reduced / (WATER * depth);
    let (wong_parker, mpm) = (
        sheetflow::formulae::steady::wong_parker(theta),
        sheetflow::formulae::steady::meyer_peter_muller(theta),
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
            "the band is evaluated at the run's own bed Shields number (tau_bed at the initial still bed), averaged over the second half of the run (5-10 s; --quick: 0.25-0.5 s)".into(),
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
            // 3 s was not enough near the threshold: theta and q_s still fell over its second
            // half (by 9 % and 19 % at theta = 0.1).
            end: if quick { 0.5 } else { SWEEP_END },
            quick,
            plan_grains: None,
            size_spread: None,
        },
        kind: Kind::Band,
    }
}
