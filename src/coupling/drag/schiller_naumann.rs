//! The drag law of Schiller & Naumann (1933), a single sphere.

use super::{DragInput, DragLaw, schiller_naumann_cd_re};

/// A single sphere in an unbounded fluid, Schiller & Naumann (1933), `Re = rho |u - v| D / mu`;
/// the porosity is ignored (for settling tests and dilute suspensions).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SchillerNaumann;

impl DragLaw for SchillerNaumann {
    fn coefficient(&self, input: &DragInput) -> f64 {
        input.per_cd_re() * schiller_naumann_cd_re(input.reynolds())
    }
}
