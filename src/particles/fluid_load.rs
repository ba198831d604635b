//! What the fluid leaves on the grains between its steps ([`FluidLoad`]): the forces the DEM
//! adds every sub-step, the drag that it integrates with the grain's velocity, and the state of
//! each grain's turbulent walk.

use serde::{Deserialize, Serialize};

use super::{Following, permute};

/// Forces of the fluid on the grains (docs/theory.md §3), set by the coupling once per fluid
/// step and held over its DEM sub-steps. The drag is re-evaluated at every force evaluation
/// with the grain's current velocity, `K_a (u_a - v_a)`; the rest is constant.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct FluidLoad {
    /// Forces whose reaction is not exchanged through the coupling (N): buoyancy, the driving
    /// pressure gradient and the dynamic pressure gradient (model A, docs/theory.md §7).
    pub external: Vec<[f64; 3]>,
    /// Velocity-independent exchange forces (N): shear lift, the fluid-acceleration part of the
    /// added mass.
    pub exchange: Vec<[f64; 3]>,
    /// Drag coefficient K_a (kg/s).
    pub drag_coefficient: Vec<f64>,
    /// Fluid velocity at the grain (m/s).
    pub fluid_velocity: Vec<[f64; 3]>,
    /// Added mass C_M rho V_a (kg), carried with the grain (zero when switched off).
    pub added_mass: Vec<f64>,
    /// Exchange force of the last evaluation, drag included (N).
    pub exchange_force: Vec<[f64; 3]>,
    /// Impulse of the exchange forces as the integrator delivered it since the last
    /// [`DemModel::take_exchange_impulse`](super::DemModel::take_exchange_impulse) (N s).
    pub exchange_impulse: Vec<[f64; 3]>,
    /// Turbulent fluctuation of the fluid velocity the grain's drag sees (m/s), its
    /// normalised state (standard deviations), how many draws its walk has made and how far
    /// the grain follows it (`coupling::dispersion`).
    pub turbulent_velocity: Vec<[f64; 3]>,
    pub walk_state: Vec<[f64; 3]>,
    pub walk_draws: Vec<u64>,
    pub walk_following: Vec<Following>,
}

impl FluidLoad {
    /// Put grain `order[new]`'s load at position `new` of every array.
    pub(super) fn permute(&mut self, order: &[usize]) {
        permute(&mut self.external, order);
        permute(&mut self.exchange, order);
        permute(&mut self.drag_coefficient, order);
        permute(&mut self.fluid_velocity, order);
        permute(&mut self.added_mass, order);
        permute(&mut self.exchange_force, order);
        permute(&mut self.exchange_impulse, order);
        permute(&mut self.turbulent_velocity, order);
        permute(&mut self.walk_state, order);
        permute(&mut self.walk_draws, order);
        permute(&mut self.walk_following, order);
    }

    /// A load of zero on `count` grains.
    pub fn zero(count: usize) -> FluidLoad {
        FluidLoad {
            external: vec![[0.0; 3]; count],
            exchange: vec![[0.0; 3]; count],
            drag_coefficient: vec![0.0; count],
            fluid_velocity: vec![[0.0; 3]; count],
            added_mass: vec![0.0; count],
            exchange_force: vec![[0.0; 3]; count],
            exchange_impulse: vec![[0.0; 3]; count],
            turbulent_velocity: vec![[0.0; 3]; count],
            walk_state: vec![[0.0; 3]; count],
            walk_draws: vec![0; count],
            walk_following: vec![Following::default(); count],
        }
    }
}
