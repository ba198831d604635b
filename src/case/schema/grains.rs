//! The grains' tables of the case file: `[particles]` (the grains and how the bed is made),
//! `[contact]` (the contact law and its parameters) and `[settle]` (the settling stage). Each
//! key's unit, default, range and meaning are in the key table (`case::keys::KEYS`).

use serde::{Deserialize, Serialize};

use crate::case::keys;
use crate::particles::contact::WetCollisions;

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
    /// `particles.diameter` (unit, default, range and meaning: `case::keys::KEYS`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub diameter: Option<f64>,
    /// `particles.size_distribution` (unit, default, range and meaning: `case::keys::KEYS`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub size_distribution: Option<SizeDistributionSpec>,
    /// `particles.density` (unit, default, range and meaning: `case::keys::KEYS`).
    #[serde(default = "quartz_density")]
    pub density: f64,
    /// `particles.count` (unit, default, range and meaning: `case::keys::KEYS`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub count: Option<usize>,
    /// `particles.file` (unit, default, range and meaning: `case::keys::KEYS`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub file: Option<String>,
    /// `particles.packing` (unit, default, range and meaning: `case::keys::KEYS`).
    #[serde(default = "random_packing")]
    pub packing: Packing,
    /// `particles.insert_between` (unit, default, range and meaning: `case::keys::KEYS`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub insert_between: Option<[f64; 2]>,
    /// `particles.lattice_spacing` (unit, default, range and meaning: `case::keys::KEYS`).
    #[serde(default = "lattice_spacing")]
    pub lattice_spacing: f64,
    /// `particles.rough_bed` (unit, default, range and meaning: `case::keys::KEYS`).
    #[serde(default = "no_rough_bed")]
    pub rough_bed: RoughBed,
    /// `particles.rough_bed_diameter` (unit, default, range and meaning: `case::keys::KEYS`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rough_bed_diameter: Option<f64>,
    /// `particles.seed` (unit, default, range and meaning: `case::keys::KEYS`).
    #[serde(default = "default_seed")]
    pub seed: u64,
    /// `particles.skin` (unit, default, range and meaning: `case::keys::KEYS`).
    #[serde(default = "default_skin")]
    pub skin: f64,
    /// `particles.sleep` (unit, default, range and meaning: `case::keys::KEYS`).
    #[serde(default)]
    pub sleep: bool,
    /// `particles.sleep_speed` (unit, default, range and meaning: `case::keys::KEYS`).
    #[serde(default = "default_sleep_speed")]
    pub sleep_speed: f64,
    /// `particles.sleep_time` (unit, default, range and meaning: `case::keys::KEYS`).
    #[serde(default = "default_sleep_time")]
    pub sleep_time: f64,
    /// `particles.wake_load` (unit, default, range and meaning: `case::keys::KEYS`).
    #[serde(default = "default_wake_load")]
    pub wake_load: f64,
}

fn quartz_density() -> f64 {
    keys::default_number("particles.density")
}
fn random_packing() -> Packing {
    Packing::Random
}
fn lattice_spacing() -> f64 {
    keys::default_number("particles.lattice_spacing")
}
fn no_rough_bed() -> RoughBed {
    RoughBed::None
}
fn default_seed() -> u64 {
    keys::default_number("particles.seed") as u64
}
fn default_skin() -> f64 {
    keys::default_number("particles.skin")
}
fn default_sleep_speed() -> f64 {
    keys::default_number("particles.sleep_speed")
}
fn default_sleep_time() -> f64 {
    keys::default_number("particles.sleep_time")
}
fn default_wake_load() -> f64 {
    keys::default_number("particles.wake_load")
}

/// `[contact]`: the contact law and its parameters.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ContactSpec {
    /// `contact.law` (unit, default, range and meaning: `case::keys::KEYS`).
    /// A name of `particles::contact::ContactModel::NAMES` (checked with the case).
    #[serde(default = "linear_law")]
    pub law: String,
    /// `contact.normal_stiffness` (unit, default, range and meaning: `case::keys::KEYS`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub normal_stiffness: Option<f64>,
    /// `contact.target_overlap` (unit, default, range and meaning: `case::keys::KEYS`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub target_overlap: Option<f64>,
    /// `contact.impact_speed` (unit, default, range and meaning: `case::keys::KEYS`).
    #[serde(default = "impact_speed")]
    pub impact_speed: f64,
    /// `contact.tangential_stiffness` (unit, default, range and meaning: `case::keys::KEYS`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tangential_stiffness: Option<f64>,
    /// `contact.young_modulus` (unit, default, range and meaning: `case::keys::KEYS`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub young_modulus: Option<f64>,
    /// `contact.poisson_ratio` (unit, default, range and meaning: `case::keys::KEYS`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub poisson_ratio: Option<f64>,
    /// `contact.restitution` (unit, default, range and meaning: `case::keys::KEYS`).
    #[serde(default = "thesis_restitution")]
    pub restitution: f64,
    /// `contact.tangential_restitution` (unit, default, range and meaning: `case::keys::KEYS`).
    #[serde(default = "thesis_tangential_restitution")]
    pub tangential_restitution: f64,
    /// `contact.friction` (unit, default, range and meaning: `case::keys::KEYS`).
    #[serde(default = "thesis_friction")]
    pub friction: f64,
    /// `contact.wall_friction` (unit, default, range and meaning: `case::keys::KEYS`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wall_friction: Option<f64>,
    /// `contact.rolling_friction` (unit, default, range and meaning: `case::keys::KEYS`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rolling_friction: Option<f64>,
    /// `contact.wet_collisions` (unit, default, range and meaning: `case::keys::KEYS`).
    #[serde(default)]
    pub wet_collisions: WetCollisions,
}

fn linear_law() -> String {
    use crate::particles::contact::{LinearSpringDashpot, RegisteredContactLaw};
    LinearSpringDashpot::NAME.to_string()
}
fn impact_speed() -> f64 {
    keys::default_number("contact.impact_speed")
}
fn thesis_restitution() -> f64 {
    keys::default_number("contact.restitution")
}
fn thesis_tangential_restitution() -> f64 {
    keys::default_number("contact.tangential_restitution")
}
fn thesis_friction() -> f64 {
    keys::default_number("contact.friction")
}

/// `[settle]`: an optional DEM-only stage before the run, in which the bed settles under gravity.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SettleSpec {
    /// `settle.damping` (unit, default, range and meaning: `case::keys::KEYS`).
    #[serde(default = "settle_damping")]
    pub damping: f64,
    /// `settle.tolerance` (unit, default, range and meaning: `case::keys::KEYS`).
    #[serde(default = "settle_tolerance")]
    pub tolerance: f64,
    /// `settle.min_time` (unit, default, range and meaning: `case::keys::KEYS`).
    #[serde(default = "settle_min_time")]
    pub min_time: f64,
    /// `settle.max_time` (unit, default, range and meaning: `case::keys::KEYS`).
    #[serde(default = "settle_max_time")]
    pub max_time: f64,
    /// `settle.output` (unit, default, range and meaning: `case::keys::KEYS`).
    #[serde(default = "settle_output")]
    pub output: String,
}

fn settle_damping() -> f64 {
    keys::default_number("settle.damping")
}
fn settle_tolerance() -> f64 {
    keys::default_number("settle.tolerance")
}
fn settle_min_time() -> f64 {
    keys::default_number("settle.min_time")
}
fn settle_max_time() -> f64 {
    keys::default_number("settle.max_time")
}
fn settle_output() -> String {
    "settled_bed.csv".into()
}
