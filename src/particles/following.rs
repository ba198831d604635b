//! The turbulent walk's record of how far each grain follows its own fluctuation
//! (`coupling::dispersion` advances it; the grains carry it, migrate it and checkpoint it).

use serde::{Deserialize, Serialize};

/// How far a grain follows its own fluctuation, which scales its share of Thomson's drift.
///
/// The drift corrects the bias of a walk in which the grain carries its fluctuation `a` into
/// layers of other `sigma`: a grain displaced upward by an upward `a` samples `sigma` above.
/// The bias is `sigma' <a dz>` for the displacement `dz` over the past correlation time, so
/// it is that of a tracer times `<a dz> / (sigma T)`: 1 for a tracer, `T / (T + tau_p)` for a
/// free grain of drag response time `tau_p`, and 0 for a grain the walk does not move (held in
/// a packing by its contacts, or fixed), which sees the Eulerian statistics at its place, zero
/// mean. The full drift on such grains is a mean upward fluid velocity `sigma sigma' T` with
/// no flow behind it, a few mm/s in the lower part of a sheet: enough to fluidise a packed
/// bed of fine sand. Each grain measures its own coupling:
///
/// ```text
/// f        <- f e^(-dt/T) + (1 - e^(-dt/T)) w_p / sigma   (w_p: the grain's vertical velocity)
/// coupling <- coupling + dt / (N T) (2 a_z f - coupling)   (N = COUPLING_AVERAGING)
/// ```
///
/// For a tracer `<a_z f> = 1/2`, for a free grain `T / (2 (T + tau_p))`; the running mean
/// is unbiased (not clipped at 1, only bounded by `coupling::dispersion::MAX_COUPLING`), so tracers stay well mixed.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Following {
    /// The grain's vertical velocity over `sigma`, filtered over `T` (-), each term at most
    /// `coupling::dispersion::MAX_NORMALISED`.
    pub velocity: f64,
    /// `2 <a_z f>`, averaged over `coupling::dispersion::COUPLING_AVERAGING` correlation times (-); 0 at the start.
    pub coupling: f64,
}
