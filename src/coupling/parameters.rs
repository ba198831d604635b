//! The parameters of the coupling (`[coupling]` of a case file): which way the phases act, where
//! a grain takes the fluid it feels, where the fluid's continuity takes the porosity rate from,
//! and the drag, kernel, added mass and lift.

use super::drag::DragModel;

/// Which way the phases act on each other (`[coupling] mode` in a case file).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CouplingMode {
    /// "one_way": the fluid acts on the particles, not back (diagnosis).
    OneWay,
    /// "four_way": both ways, with the grains' volume in the fluid (default).
    FourWay,
}

/// How the fluid's velocity, pressure gradient and vorticity reach a grain (`coupling.seen_fluid`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SeenFluid {
    /// "kernel": averaged with the porosity kernel's weights, the same weights that build the
    /// porosity and spread the reaction (0.2.0 and before; the default).
    Kernel,
    /// "local": interpolated from the grid at the grain's centre (one-cell hats: trilinear
    /// between the nodes around it). The porosity kernel still builds the porosity and its
    /// rate and spreads the reaction. A grain just above the bed top then sees the velocity at
    /// its own height, not a kernel average reaching into the bed below.
    Local,
}

/// Where the fluid's continuity takes the porosity rate d(eps)/dt from (`coupling.porosity_rate`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PorosityRate {
    /// "previous_step": the change of the porosity over the previous fluid step, from the
    /// grains' positions then and now (0.2.0 and before; the default). Over a run the rates sum
    /// exactly to the porosity's change, but the water answers its grains one step late: in a
    /// packed bed whose pore water relaxes to its grains within a step the lag feeds back with
    /// a gain near (1 - eps) / eps, and that water oscillates unless the fluid step stays below
    /// [`PREVIOUS_STEP_STABLE_RELAXATION_TIMES`] drag relaxation times.
    PreviousStep,
    /// "same_step": the porosity's change over the coming step along the grains' velocities at
    /// its start, `(eps(x + dt v) - eps(x)) / dt`, at the time level of the drag's `U_s`. The
    /// rates sum to the porosity's change up to the displacement `dt (v_end - v_start) / 2` of
    /// the run's first and last steps (a trapezoid against a left sum): bounded, not growing.
    /// Stable to twice [`SAME_STEP_STABLE_RELAXATION_TIMES`] in a packed bed of
    /// fine sand, but not in a bed of light coarse beads (3 mm PMMA: unstable at every fluid
    /// step tried, the sooner the shorter the step; docs/theory.md §7): experimental.
    SameStep,
    /// "centred": the mean of the two, half the previous step's change and half the coming
    /// step's along the grains' velocities (the coming step's alone at a run's first step).
    /// Stable where each of the others failed: the fine-sand crystal under fixed steps of 20
    /// to 50 us (5.9 relaxation times) and the 3 mm PMMA bed, at rest and under its flow
    /// (docs/theory.md §7). The automatic step keeps below [`CENTRED_STABLE_RELAXATION_TIMES`].
    Centred,
}

impl PorosityRate {
    /// The longest fluid step, in drag relaxation times of the fastest-relaxing pore water,
    /// that keeps a packed bed stable under this rate with a margin: the bound the automatic
    /// step keeps to under "same_step" and "centred", and the advice of the overlap guard under
    /// every rate.
    pub fn stable_relaxation_times(self) -> f64 {
        match self {
            PorosityRate::PreviousStep => PREVIOUS_STEP_STABLE_RELAXATION_TIMES,
            PorosityRate::SameStep => SAME_STEP_STABLE_RELAXATION_TIMES,
            PorosityRate::Centred => CENTRED_STABLE_RELAXATION_TIMES,
        }
    }
}

/// The longest fluid step, in drag relaxation times `rho eps / K` of a packed bed's pore water,
/// that kept the FA5010 column's bed (0.13 mm sand, porosity 0.26-0.30) stable under
/// [`PorosityRate::PreviousStep`] in 0.1.0-dev.16: 0.3 and 0.4 were stable, 0.7 and 1 were
/// not (validation/cases/fa5010.md). A crystal of the same sand (porosity 0.26) was stable
/// under 0.4 only without added mass.
pub const PREVIOUS_STEP_STABLE_RELAXATION_TIMES: f64 = 0.4;

/// The longest fluid step, in drag relaxation times `rho eps / K` of the pore water, that the
/// automatic step takes under [`PorosityRate::SameStep`]: about half the largest step at which
/// a packed crystal stayed calm. The relaxation time is the automatic step's own measure, the
/// shortest `rho eps / K` over the faces ([`crate::fluid::FluidModel::max_drag_rate`]): 8.5 us in
/// a crystal of 0.13 mm sand (face-centred cubic, porosity 0.26, added mass on; the test
/// `a_packed_crystal_keeps_its_pore_water_slow_when_the_rate_is_taken_in_the_same_step`). Under
/// fixed steps of 20 us (2.3 of them) its pore water stayed at the forced flow's 1 cm/s, under
/// 25 us (2.9) it reached 0.14 m/s, under 30 us (3.5) it blew up (2026-12-24 and 2026-12-25).
/// Before 2026-12-25 the bound was 2, from the same runs counted in a cell's relaxation time
/// (5.1 us), which left a margin of 1.15, not two.
pub const SAME_STEP_STABLE_RELAXATION_TIMES: f64 = 1.2;

/// The longest fluid step, in drag relaxation times `rho eps / K` of the pore water (the
/// automatic step's measure, as for [`SAME_STEP_STABLE_RELAXATION_TIMES`]), that the automatic
/// step takes under [`PorosityRate::Centred`]: half the largest step at which the fine-sand
/// crystal stayed calm. Under fixed steps of 40 and 50 us (4.7 and 5.9 of its 8.5 us) its pore
/// water stayed at the forced flow's 1 cm/s over 0.03 s, under 60 us (7.1) it reached 1.7 cm/s,
/// under 70 us (8.3) it blew up within 0.004 s (2026-12-25; the test
/// `a_packed_crystal_keeps_its_pore_water_slow_under_the_centred_rate_at_long_steps`). Until
/// 2026-12-25 the centred rate's automatic step kept the same step's bound.
pub const CENTRED_STABLE_RELAXATION_TIMES: f64 = 2.9;

/// Parameters of the coupling (`[coupling]`).
#[derive(Clone, Debug, PartialEq)]
pub struct CouplingParameters {
    /// Drag law.
    pub drag: DragModel,
    /// One-way or four-way.
    pub mode: CouplingMode,
    /// Kernel half-width (m); at least one cell is always used.
    pub kernel_width: f64,
    /// Where a grain takes the fluid it feels: the kernel average or its own centre.
    pub seen_fluid: SeenFluid,
    /// Where the fluid's continuity takes d(eps)/dt from: the previous step or the coming one.
    pub porosity_rate: PorosityRate,
    /// Smallest porosity the fluid sees (-), (0, 1); default 0.25.
    pub min_porosity: f64,
    /// Added-mass coefficient C_M (-), 0 switches it off; default 0.5 (a sphere).
    pub added_mass: f64,
    /// Saffman–Mei shear lift on or off.
    pub lift: bool,
    /// Factor on the drag law's force (1 for spheres).
    pub drag_factor: f64,
    /// Seed of the turbulent dispersion's random walk, when it is on (`dispersion`).
    pub dispersion_seed: Option<u64>,
}
