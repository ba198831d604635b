//! The particle part of a case: validation of `[particles]`, `[contact]`, `[settle]` and the DEM
//! time step, and the DEM model they describe.

use std::path::Path;

use super::schema::{
    Case, ContactSpec, FaceCondition, Packing, ParticlesSpec, RoughBed, SettleSpec,
    SizeDistributionSpec, TimeStep,
};
use super::{CaseError, Checks};
use crate::particles::bed::{self, Random, SizeDistribution};
use crate::particles::checks;
use crate::particles::contact::{
    ContactLaw, ContactModel, ContactParameters, LAW_KEYS, LinearSpringDashpot,
    RegisteredContactLaw, WetCollisions, WetRestitution,
};
use crate::particles::{DemModel, ParticleBox, Particles, Sleep, SleepParameters, Wall};

/// Thesis table 4.1 normal stiffness (N/m), the default of the linear law.
const THESIS_NORMAL_STIFFNESS: f64 = 5000.0;

/// The median (or only) diameter of the grains (m).
pub fn median_diameter(spec: &ParticlesSpec) -> f64 {
    match (spec.diameter, &spec.size_distribution) {
        (Some(d), _) => d,
        (None, Some(SizeDistributionSpec::LogNormal { d50, .. }))
        | (None, Some(SizeDistributionSpec::RosinRammler { d50, .. })) => *d50,
        (None, Some(SizeDistributionSpec::List(_))) => size_distribution(spec).median(),
        (None, None) => f64::NAN,
    }
}

fn size_distribution(spec: &ParticlesSpec) -> SizeDistribution {
    match (spec.diameter, spec.size_distribution.as_ref()) {
        (Some(d), _) => SizeDistribution::Uniform(d),
        (None, Some(&SizeDistributionSpec::LogNormal { d50, sigma_g })) => {
            SizeDistribution::LogNormal { d50, sigma_g }
        }
        (None, Some(&SizeDistributionSpec::RosinRammler { d50, spread })) => {
            SizeDistribution::RosinRammler { d50, spread }
        }
        (None, Some(SizeDistributionSpec::List(list))) => SizeDistribution::list(list),
        (None, None) => SizeDistribution::Uniform(f64::NAN),
    }
}

/// Check the particle tables of a case whose other tables are valid.
pub(super) fn check(case: &Case, directory: &Path, checks: &mut Checks) {
    let Some(spec) = &case.particles else {
        for (present, key) in [
            (case.contact.is_some(), "[contact]"),
            (case.settle.is_some(), "[settle]"),
        ] {
            if present {
                checks.fail(format!("{key} is given but there is no [particles] table"));
            }
        }
        return;
    };
    check_sizes(spec, checks);
    checks.key("particles.density", spec.density);
    check_particle_boundaries(case, checks);
    checks.key("particles.lattice_spacing", spec.lattice_spacing);
    checks.key("particles.skin", spec.skin);
    checks.key("particles.sleep_speed", spec.sleep_speed);
    checks.key("particles.sleep_time", spec.sleep_time);
    checks.key("particles.wake_load", spec.wake_load);
    check_placement(case, spec, directory, checks);
    let diameter = median_diameter(spec);
    if !checks.messages.is_empty() || !diameter.is_finite() {
        return;
    }
    check_box_fits_grains(case, spec, checks);
    let contact = case.contact.clone().unwrap_or_else(default_contact);
    check_contact(&contact, checks);
    if let Some(settle) = &case.settle {
        check_settle(settle, checks);
    }
    checks.key("time.dem_fraction", case.time.dem_fraction);
    check_dem_step(case, checks);
}

/// The grain size: one diameter or a distribution.
fn check_sizes(spec: &ParticlesSpec, checks: &mut Checks) {
    match (spec.diameter, spec.size_distribution.clone()) {
        (Some(d), None) => checks.key("particles.diameter", d),
        (None, Some(SizeDistributionSpec::List(list))) => {
            if list.is_empty() {
                checks.fail(
                    "particles.size_distribution.list is empty: give [diameter, fraction] pairs"
                        .into(),
                );
            }
            for (n, [diameter, fraction]) in list.iter().enumerate() {
                checks.key_as(
                    &format!("particles.size_distribution.list[{n}] diameter"),
                    "particles.diameter",
                    *diameter,
                );
                checks.key_as(
                    &format!("particles.size_distribution.list[{n}] fraction"),
                    "particles.size_distribution.list",
                    *fraction,
                );
            }
        }
        (None, Some(SizeDistributionSpec::LogNormal { d50, sigma_g })) => {
            checks.key_as(
                "particles.size_distribution.log_normal.d50",
                "particles.diameter",
                d50,
            );
            checks.key("particles.size_distribution.log_normal.sigma_g", sigma_g);
        }
        (None, Some(SizeDistributionSpec::RosinRammler { d50, spread })) => {
            checks.key_as(
                "particles.size_distribution.rosin_rammler.d50",
                "particles.diameter",
                d50,
            );
            checks.key("particles.size_distribution.rosin_rammler.spread", spread);
        }
        (Some(_), Some(_)) => checks.fail(
            "particles.diameter and particles.size_distribution exclude each other: give one"
                .into(),
        ),
        (None, None) => checks.fail("[particles] needs a diameter or a size_distribution".into()),
    }
}

/// The faces grains can live with: periodic in x, periodic or free-slip (for the fluid) in y.
fn check_particle_boundaries(case: &Case, checks: &mut Checks) {
    if case.boundaries.x != FaceCondition::Periodic {
        checks.fail(
            "[particles] needs boundaries.x = \"periodic\": grains leave and re-enter through x"
                .into(),
        );
    }
    if !matches!(
        case.boundaries.y,
        FaceCondition::Periodic | FaceCondition::FreeSlip
    ) {
        checks.fail(
            "[particles] needs boundaries.y = \"periodic\" or \"free_slip\" (grains are periodic in y either way, \
             as in the thesis); side walls for grains are not available"
                .into(),
        );
    }
}

/// How the grains are placed: a count (random or lattice) or a particle file.
fn check_placement(case: &Case, spec: &ParticlesSpec, directory: &Path, checks: &mut Checks) {
    match (spec.count, &spec.file) {
        (Some(count), None) => {
            if count > 20_000_000 {
                checks.fail(format!(
                    "particles.count = {count} is out of range: allowed 0 to 2e7"
                ));
            }
        }
        (None, Some(file)) => {
            let limit = overlap_limit(case);
            if let Err(message) = read_file(directory, file, &particle_box(case), limit) {
                checks.fail(format!("particles.file = \"{file}\": {message}"));
            }
        }
        (Some(_), Some(_)) => {
            checks.fail("particles.count and particles.file exclude each other: give one".into())
        }
        (None, None) => checks.fail(
            "[particles] needs a count (grains to place) or a file (a bed to start from)".into(),
        ),
    }
    if spec.file.is_some() && spec.packing == Packing::Lattice {
        checks.fail(
            "particles.packing = \"lattice\" places grains; it does not apply with particles.file"
                .into(),
        );
    }
    if spec.packing == Packing::Lattice && spec.size_distribution.is_some() {
        checks.fail(
            "particles.packing = \"lattice\" needs monodisperse grains (particles.diameter)".into(),
        );
    }
    if let Some(d) = spec.rough_bed_diameter {
        checks.key("particles.rough_bed_diameter", d);
    }
}

/// The insertion slab lies in the box, and the box is wide and tall enough for the grains.
fn check_box_fits_grains(case: &Case, spec: &ParticlesSpec, checks: &mut Checks) {
    let largest = size_distribution(spec).max_diameter();
    let size = case.domain.size;
    if let Some([low, high]) = spec.insert_between
        && !(0.0 <= low && low < high && high <= size[2])
    {
        checks.fail(format!(
            "particles.insert_between = [{low}, {high}]: needs 0 <= z_low < z_high <= domain height {}",
            size[2]
        ));
    }
    for (axis, name) in [(0, "x"), (1, "y")] {
        if size[axis] < 3.0 * (largest * (1.0 + spec.skin)) {
            checks.fail(format!(
                "domain.size[{axis}] ({name}) = {} m is less than three of the largest grains ({largest} m): \
                 the periodic minimum image needs a wider box",
                size[axis]
            ));
        }
    }
    if size[2] < 2.0 * largest {
        checks.fail(format!(
            "domain.size[2] (z) = {} m cannot hold grains of {largest} m",
            size[2]
        ));
    }
}

fn check_settle(settle: &SettleSpec, checks: &mut Checks) {
    checks.key("settle.damping", settle.damping);
    checks.key("settle.tolerance", settle.tolerance);
    checks.key("settle.min_time", settle.min_time);
    checks.key("settle.max_time", settle.max_time);
    if settle.min_time > settle.max_time {
        checks.fail(format!(
            "settle.min_time = {} s is above settle.max_time = {} s: the settling stage would \
             stop before it may test for rest; give min_time <= max_time",
            settle.min_time, settle.max_time
        ));
    }
    if settle.output.is_empty() || settle.output.contains(['/', '\\']) {
        checks.fail(format!(
            "settle.output = \"{}\": a plain file name is expected",
            settle.output
        ));
    }
}

/// A fixed DEM step must resolve the contact.
fn check_dem_step(case: &Case, checks: &mut Checks) {
    if checks.messages.is_empty()
        && let TimeStep::Fixed(dt) = case.time.dem_dt
    {
        let contact_time = contact_time(case);
        if !(dt > 0.0 && dt <= 0.2 * contact_time) {
            checks.fail(format!(
                "time.dem_dt = {dt} s is too large for this contact law: the contact time is {contact_time:.3e} s \
                 and a stable, accurate DEM step is at most t_c/5 (the automatic step is t_c/10); use \"auto\""
            ));
        }
        let steps = case.time.end / dt;
        if steps > super::MAX_STEPS {
            checks.fail(format!(
                "time.dem_dt = {dt} s takes {steps:.3e} DEM steps to time.end = {} s: at most \
                 {:.0e}; use \"auto\" or a larger step",
                case.time.end,
                super::MAX_STEPS
            ));
        }
    }
}

/// The thesis's contact parameters (table 4.1), used when a case has particles but no `[contact]`.
pub fn default_contact() -> ContactSpec {
    toml::from_str("").expect("an empty [contact] table takes every default")
}

fn check_contact(contact: &ContactSpec, checks: &mut Checks) {
    checks.key("contact.restitution", contact.restitution);
    checks.key(
        "contact.tangential_restitution",
        contact.tangential_restitution,
    );
    checks.key("contact.friction", contact.friction);
    checks.key("contact.impact_speed", contact.impact_speed);
    if let Some(mu) = contact.wall_friction {
        checks.key("contact.wall_friction", mu);
    }
    let Some((keys, required)) = ContactModel::keys_of(&contact.law) else {
        let names: Vec<String> = ContactModel::NAMES
            .iter()
            .map(|name| format!("\"{name}\""))
            .collect();
        checks.fail(format!(
            "contact.law = \"{}\" is not a contact law: one of {}",
            contact.law,
            names.join(", ")
        ));
        return;
    };
    let law = &contact.law;
    let given = law_keys_given(contact);
    for (key, value) in given {
        match value {
            Some(value) if keys.contains(&key) => checks.key(key, value),
            Some(_) => checks.fail(format!(
                "{key} does not apply to contact.law = \"{law}\" (it is read by {})",
                quoted_names(&ContactModel::readers_of(key))
            )),
            None => {}
        }
    }
    let missing: Vec<&str> = given
        .iter()
        .filter(|(key, value)| value.is_none() && required.contains(key))
        .map(|(key, _)| *key)
        .collect();
    if !missing.is_empty() {
        checks.fail(format!(
            "contact.law = \"{law}\" needs {}",
            missing.join(" and ")
        ));
    }
    if contact.wet_collisions == WetCollisions::Legendre && contact.restitution >= 1.0 {
        checks.fail(format!(
            "contact.wet_collisions = \"legendre\" scales the dashpot of a restitution below 1; \
             contact.restitution = {} has none: give the dry restitution of the grains, in (0, 1)",
            contact.restitution
        ));
    }
    if contact.normal_stiffness.is_some() && contact.target_overlap.is_some() {
        checks.fail(
            "contact.normal_stiffness and contact.target_overlap exclude each other: give one"
                .into(),
        );
    }
}

/// The keys of [`LAW_KEYS`] with the value the case gives each (None where absent).
fn law_keys_given(contact: &ContactSpec) -> [(&'static str, Option<f64>); 6] {
    let values = [
        contact.normal_stiffness,
        contact.target_overlap,
        contact.tangential_stiffness,
        contact.young_modulus,
        contact.poisson_ratio,
        contact.rolling_friction,
    ];
    std::array::from_fn(|n| (LAW_KEYS[n], values[n]))
}

/// `"a"`, `"a" or "b"`, for a message.
fn quoted_names(names: &[&str]) -> String {
    let quoted: Vec<String> = names.iter().map(|name| format!("\"{name}\"")).collect();
    quoted.join(" or ")
}

/// The grains of the particle file `file` (in `directory`), each checked against `domain`
/// and the overlap guard of the case's contacts.
fn read_file(
    directory: &Path,
    file: &str,
    domain: &ParticleBox,
    overlap_limit: f64,
) -> Result<Particles, String> {
    let path = directory.join(file);
    let text = std::fs::read_to_string(&path)
        .map_err(|error| format!("cannot read {}: {error}", path.display()))?;
    let (particles, lines) = bed::read_particle_file_with_lines(&text)?;
    match checks::first_misfit(&particles, &lines, domain, overlap_limit) {
        Some(misfit) => Err(misfit),
        None => Ok(particles),
    }
}

/// Mass of a grain of the median diameter (kg).
fn median_mass(spec: &ParticlesSpec) -> f64 {
    spec.density * std::f64::consts::PI / 6.0 * median_diameter(spec).powi(3)
}

/// The linear normal stiffness of a case (N/m): given, from the target overlap, or the thesis's.
fn normal_stiffness(contact: &ContactSpec, spec: &ParticlesSpec) -> f64 {
    match (contact.normal_stiffness, contact.target_overlap) {
        (Some(k), _) => k,
        (None, Some(overlap)) => {
            let effective_mass = 0.5 * median_mass(spec);
            effective_mass * (contact.impact_speed / (overlap * median_diameter(spec))).powi(2)
        }
        (None, None) => THESIS_NORMAL_STIFFNESS,
    }
}

/// The normal stiffness k_n (N/m) of the particle contacts of a case with a linear law
/// (`linear` or `linear_rolling`); None for Hertz–Mindlin or without particles.
pub fn linear_normal_stiffness(case: &Case) -> Option<f64> {
    let spec = case.particles.as_ref()?;
    let contact = case.contact.clone().unwrap_or_else(default_contact);
    ContactModel::keys_of(&contact.law)
        .is_some_and(|(keys, _)| keys.contains(&"contact.normal_stiffness"))
        .then(|| normal_stiffness(&contact, spec))
}

/// The contact laws (particles, walls) of a valid case with particles.
pub fn contact_models(case: &Case) -> (ContactModel, ContactModel) {
    let spec = case.particles.as_ref().expect("a case with particles");
    let contact = case.contact.clone().unwrap_or_else(default_contact);
    let parameters = ContactParameters {
        normal_stiffness: normal_stiffness(&contact, spec),
        tangential_stiffness: contact.tangential_stiffness,
        restitution: contact.restitution,
        tangential_restitution: contact.tangential_restitution,
        friction: contact.friction,
        young_modulus: contact.young_modulus,
        poisson_ratio: contact.poisson_ratio,
        rolling_friction: contact.rolling_friction,
    };
    let walls = ContactParameters {
        friction: contact.wall_friction.unwrap_or(contact.friction),
        ..parameters
    };
    let law = |parameters: &ContactParameters| {
        ContactModel::build(&contact.law, parameters)
            .expect("a checked case names a registered law")
    };
    (law(&parameters), law(&walls))
}

/// The wet restitution of a case with `contact.wet_collisions = "legendre"`: the contacts'
/// dry restitution in the fluid's viscosity, its floor set by the case's DEM step.
pub fn wet_restitution(case: &Case) -> Option<WetRestitution> {
    let contact = case.contact.clone().unwrap_or_else(default_contact);
    (contact.wet_collisions == WetCollisions::Legendre).then(|| {
        let step_fraction = dem_dt(case) / contact_time(case);
        WetRestitution::new(contact.restitution, case.fluid.viscosity, step_fraction)
    })
}

/// Contact time of two median grains at the case's impact speed (s).
pub fn contact_time(case: &Case) -> f64 {
    let spec = case.particles.as_ref().expect("a case with particles");
    let (law, _) = contact_models(case);
    let speed = case.contact.as_ref().map_or(0.5, |c| c.impact_speed);
    law.contact_time(0.5 * median_mass(spec), 0.25 * median_diameter(spec), speed)
}

/// The DEM step of a valid case with particles (s).
pub fn dem_dt(case: &Case) -> f64 {
    match case.time.dem_dt {
        TimeStep::Fixed(dt) => dt,
        TimeStep::Auto(_) => case.time.dem_fraction * contact_time(case),
    }
}

/// Largest overlap of a head-on impact of two median grains at the impact speed, over D
/// (linear law: v sqrt(m_eff / k_n) without damping).
pub fn expected_overlap(case: &Case) -> Option<f64> {
    let spec = case.particles.as_ref()?;
    let contact = case.contact.clone().unwrap_or_else(default_contact);
    if contact.law != LinearSpringDashpot::NAME {
        return None;
    }
    let kn = normal_stiffness(&contact, spec);
    Some(contact.impact_speed * (0.5 * median_mass(spec) / kn).sqrt() / median_diameter(spec))
}

/// The particle box of a case: periodic in x and y (also behind a free-slip fluid side, as in
/// the thesis 4.4.1), flat walls at the bottom and at a closed top.
pub fn particle_box(case: &Case) -> ParticleBox {
    let wall = |condition: FaceCondition, height: f64| match condition {
        FaceCondition::NoSlip | FaceCondition::FreeSlip | FaceCondition::Inflow(_) => Some(Wall {
            height,
            velocity: [0.0; 3],
        }),
        FaceCondition::MovingWall(velocity) => Some(Wall { height, velocity }),
        FaceCondition::Pressure | FaceCondition::Periodic => None,
    };
    ParticleBox {
        size: case.domain.size,
        periodic: [true, true],
        bottom: wall(case.boundaries.bottom, 0.0),
        top: wall(case.boundaries.top, case.domain.size[2]),
    }
}

/// The deepest overlap of two grains the case's runs allow, as a fraction of D
/// ([`checks::overlap_limit`] of its `contact.target_overlap`).
pub fn overlap_limit(case: &Case) -> f64 {
    checks::overlap_limit(
        case.contact
            .as_ref()
            .and_then(|contact| contact.target_overlap),
    )
}

/// Insert the case's `particles.count` grains (if any) above the floor at height `floor` (m)
/// into `particles`, at random or on a lattice.
fn insert_grains(
    case: &Case,
    spec: &ParticlesSpec,
    (domain, floor): (&ParticleBox, f64),
    particles: &mut Particles,
    random: &mut Random,
) -> Result<(), String> {
    let Some(count) = spec.count else {
        return Ok(());
    };
    let diameter = median_diameter(spec);
    let largest = size_distribution(spec).max_diameter();
    let [low, high] = spec
        .insert_between
        .unwrap_or([floor + 0.75 * largest, case.domain.size[2] - 0.55 * largest]);
    match spec.packing {
        Packing::Random => bed::random_insertion(
            particles,
            domain,
            &size_distribution(spec),
            spec.density,
            count,
            [low, high],
            random,
        ),
        Packing::Lattice => bed::lattice(
            particles,
            domain,
            &bed::LatticeStart {
                diameter,
                density: spec.density,
                count,
                spacing: spec.lattice_spacing * diameter,
                z_low: low - 0.5 * diameter,
            },
            random,
        ),
    }
}

/// The grains' sleep of `particles.sleep` and its keys, when switched on.
fn sleep(spec: &ParticlesSpec) -> Option<Sleep> {
    spec.sleep.then(|| {
        Sleep::new(SleepParameters {
            speed: spec.sleep_speed,
            time: spec.sleep_time,
            wake_load: spec.wake_load,
        })
    })
}

/// The DEM model of a valid case, or None without particles.
pub fn dem_model(case: &Case, directory: &Path) -> Result<Option<DemModel>, CaseError> {
    let Some(spec) = &case.particles else {
        return Ok(None);
    };
    let domain = particle_box(case);
    let diameter = median_diameter(spec);
    let fail = |message: String| CaseError {
        messages: vec![message],
    };
    let mut particles = match &spec.file {
        Some(file) => read_file(directory, file, &domain, overlap_limit(case))
            .map_err(|message| fail(format!("particles.file = \"{file}\": {message}")))?,
        None => Particles::default(),
    };
    let mut random = Random::new(spec.seed);
    let floor = if spec.rough_bed != RoughBed::None {
        let rough_diameter = spec.rough_bed_diameter.unwrap_or(diameter);
        bed::rough_layer(
            &mut particles,
            &domain,
            rough_diameter,
            spec.density,
            spec.rough_bed == RoughBed::Hexagonal,
            &mut random,
        );
        rough_diameter
    } else {
        0.0
    };
    insert_grains(case, spec, (&domain, floor), &mut particles, &mut random)
        .map_err(|message| fail(format!("[particles]: {message}")))?;
    if particles.is_empty() {
        return Err(fail(format!(
            "[particles] holds no grain (particles.count = {:?}, particles.file = {:?}, \
             particles.rough_bed = none): give particles.count or a file with grains, or leave \
             [particles] out for a run of the fluid alone",
            spec.count, spec.file
        )));
    }
    particles.sort_spatially(2.0 * diameter);
    let (law, wall_law) = contact_models(case);
    let mut model = DemModel::new(particles, domain, law, spec.skin * diameter);
    model.wall_law = wall_law;
    model.wet_restitution = wet_restitution(case);
    model.sleep = sleep(spec);
    model.gravity = crate::forcing::tilted_gravity(case.forcing.slope);
    Ok(Some(model))
}
