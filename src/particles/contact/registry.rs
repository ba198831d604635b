//! The contact laws by name, as LAMMPS registers its granular sub-models: each law is one file
//! that declares its name in `contact.law`, the `[contact]` keys it reads and needs, and how it
//! builds itself from the case's numbers ([`RegisteredContactLaw`]); the one line per law in
//! the `contact_laws!` invocation below makes the rest: the [`ContactModel`] enum, its
//! [`ContactModel::NAMES`], [`ContactModel::build`] by name, and the static dispatch
//! ([`ContactModel::dispatch`]) through which the force loop compiles its pair kernel for the
//! law's own type.
//!
//! A new law: its file with its [`ContactLaw`] and [`RegisteredContactLaw`] impls, its
//! `mod` line in `contact/mod.rs`, its line in `contact_laws!`, and its keys in the key table
//! (`case/keys.rs`, which documents them; a test checks that every registered name is there).

use serde::{Deserialize, Serialize};

use super::{
    ContactForce, ContactGeometry, ContactLaw, HertzMindlin, LinearRolling, LinearSpringDashpot,
};

/// The numbers of a case's `[contact]` table, resolved: what every law builds itself from
/// (each takes the ones it reads).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactParameters {
    /// Linear normal stiffness k_n (N/m): given, from the target overlap, or the thesis's.
    pub normal_stiffness: f64,
    /// Linear tangential stiffness k_t (N/m), where given (the laws' default: 2/7 k_n).
    pub tangential_stiffness: Option<f64>,
    /// Normal and tangential restitution (-), in (0, 1].
    pub restitution: f64,
    pub tangential_restitution: f64,
    /// Coulomb friction coefficient (-): the grains' or, for the walls' law, the walls'.
    pub friction: f64,
    /// Young's modulus (Pa) and Poisson's ratio (-), where given.
    pub young_modulus: Option<f64>,
    pub poisson_ratio: Option<f64>,
    /// Coefficient of rolling friction (-), where given.
    pub rolling_friction: Option<f64>,
}

/// What a contact law declares to be chosen by name.
pub trait RegisteredContactLaw: ContactLaw + Copy {
    /// Its name in `contact.law`.
    const NAME: &'static str;
    /// The keys of `[contact]` it reads, of those that not every law reads
    /// ([`LAW_KEYS`]); a case that gives it another of those is refused.
    const KEYS: &'static [&'static str];
    /// Of [`RegisteredContactLaw::KEYS`], those a case must give.
    const REQUIRED: &'static [&'static str];
    /// The law of a case's numbers.
    fn from_parameters(parameters: &ContactParameters) -> Self;
}

/// The keys of `[contact]` that only some laws read (every law reads the restitutions, the
/// frictions, the impact speed and the wet collisions).
pub const LAW_KEYS: [&str; 6] = [
    "contact.normal_stiffness",
    "contact.target_overlap",
    "contact.tangential_stiffness",
    "contact.young_modulus",
    "contact.poisson_ratio",
    "contact.rolling_friction",
];

/// Work to run with a contact law by its own type ([`ContactModel::dispatch`]): the force loop
/// implements it, so that its pair kernel is compiled for each law.
pub trait ContactLawVisitor {
    type Output;
    fn visit<L: ContactLaw>(self, law: &L) -> Self::Output;
}

/// The registry: one line per law, `Variant(Type)`.
macro_rules! contact_laws {
    ($($variant:ident($law:ty)),+ $(,)?) => {
        /// The contact laws available by name (`contact.law`); see the module's doc.
        #[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
        pub enum ContactModel {
            $($variant($law)),+
        }

        impl ContactModel {
            /// The name of every law, in the registry's order.
            pub const NAMES: &'static [&'static str] =
                &[$(<$law as RegisteredContactLaw>::NAME),+];

            /// The law `name` built from `parameters`; None for a name not registered.
            pub fn build(name: &str, parameters: &ContactParameters) -> Option<ContactModel> {
                $(
                    if name == <$law as RegisteredContactLaw>::NAME {
                        return Some(ContactModel::$variant(
                            <$law as RegisteredContactLaw>::from_parameters(parameters),
                        ));
                    }
                )+
                None
            }

            /// The keys the law `name` reads and needs, of [`LAW_KEYS`]; None for a name not
            /// registered.
            pub fn keys_of(name: &str) -> Option<(&'static [&'static str], &'static [&'static str])> {
                $(
                    if name == <$law as RegisteredContactLaw>::NAME {
                        return Some((
                            <$law as RegisteredContactLaw>::KEYS,
                            <$law as RegisteredContactLaw>::REQUIRED,
                        ));
                    }
                )+
                None
            }

            /// Its name in `contact.law`.
            pub fn name(&self) -> &'static str {
                match self {
                    $(ContactModel::$variant(_) => <$law as RegisteredContactLaw>::NAME),+
                }
            }

            /// The law itself, behind the trait (for the few contacts with walls).
            pub fn law(&self) -> &dyn ContactLaw {
                match self {
                    $(ContactModel::$variant(law) => law),+
                }
            }

            /// Run `visitor` with the law by its own type.
            pub fn dispatch<V: ContactLawVisitor>(&self, visitor: V) -> V::Output {
                match self {
                    $(ContactModel::$variant(law) => visitor.visit(law)),+
                }
            }
        }
    };
}

contact_laws! {
    Linear(LinearSpringDashpot),
    HertzMindlin(HertzMindlin),
    LinearRolling(LinearRolling),
}

impl ContactModel {
    /// The laws that read `key` (of [`LAW_KEYS`]), for a message.
    pub fn readers_of(key: &str) -> Vec<&'static str> {
        ContactModel::NAMES
            .iter()
            .copied()
            .filter(|name| ContactModel::keys_of(name).is_some_and(|(keys, _)| keys.contains(&key)))
            .collect()
    }
}

impl ContactLaw for ContactModel {
    fn force(&self, contact: &ContactGeometry, history: &mut [f64; 3], dt: f64) -> ContactForce {
        self.law().force(contact, history, dt)
    }

    fn contact_time(&self, effective_mass: f64, effective_radius: f64, impact_speed: f64) -> f64 {
        self.law()
            .contact_time(effective_mass, effective_radius, impact_speed)
    }

    fn resists_rolling(&self) -> bool {
        self.law().resists_rolling()
    }

    fn rolling_torque(
        &self,
        normal: [f64; 3],
        normal_force: f64,
        effective_radius: f64,
        relative_spin: [f64; 3],
    ) -> [f64; 3] {
        self.law()
            .rolling_torque(normal, normal_force, effective_radius, relative_spin)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parameters() -> ContactParameters {
        ContactParameters {
            normal_stiffness: 10.0,
            tangential_stiffness: None,
            restitution: 0.9,
            tangential_restitution: 0.9,
            friction: 0.4,
            young_modulus: Some(5e6),
            poisson_ratio: Some(0.3),
            rolling_friction: Some(0.1),
        }
    }

    /// Every registered law is built by its name and says it back; its keys are of the
    /// law-specific ones, and those it needs are among those it reads.
    #[test]
    fn every_law_is_built_by_its_name_and_declares_keys_it_reads() {
        assert_eq!(
            ContactModel::NAMES,
            ["linear", "hertz_mindlin", "linear_rolling"]
        );
        for name in ContactModel::NAMES {
            let law = ContactModel::build(name, &parameters()).unwrap();
            assert_eq!(law.name(), *name);
            let (keys, required) = ContactModel::keys_of(name).unwrap();
            assert!(keys.iter().all(|key| LAW_KEYS.contains(key)), "{name}");
            assert!(required.iter().all(|key| keys.contains(key)), "{name}");
        }
        assert!(ContactModel::build("hooke", &parameters()).is_none());
        // The tangential stiffness defaults to 2/7 of the normal one.
        assert_eq!(
            ContactModel::build("linear", &parameters()),
            Some(ContactModel::Linear(LinearSpringDashpot::new(
                10.0,
                2.0 / 7.0 * 10.0,
                0.9,
                0.9,
                0.4
            )))
        );
        assert_eq!(
            ContactModel::readers_of("contact.rolling_friction"),
            ["linear_rolling"]
        );
    }
}
