//! Two-phase k–ε closure of a column run (`fluid.turbulence = "k_epsilon"`): the turbulent
//! kinetic energy k (m^2/s^2) and its dissipation rate ε (m^2/s^3) of the horizontally averaged
//! column, solved through the packed bed, the sheet and the clear water above, implicit in time
//! (one tridiagonal system per quantity and step). The eddy viscosity of every cell of a layer is
//! `nu_t = C_mu k^2 / ε` of that layer.
//!
//! Equations (Hsu, Jenkins & Liu 2004, Proc. R. Soc. A 460:2223; Chauchat et al. 2017, Geosci.
//! Model Dev. 10:4367, SedFoam's two-phase k–ε), per unit fluid mass, with c the solid fraction
//! of the layer and U, V its mean velocities:
//!
//! ```text
//! dk/dt = d/dz[(nu + nu_t/sigma_k) dk/dz] + P - ε - 2 (1 - t_mf) Γ k + B
//! dε/dt = d/dz[(nu + nu_t/sigma_ε) dε/dz] + (ε/k) (C_1 P - C_2 ε) - C_3ε 2 (1 - t_mf) Γ ε
//!         + C_4ε (ε/k) B
//! P     = nu_t ((dU/dz)^2 + (dV/dz)^2)                        shear production (on the
//!                                                             faces, `production`)
//! Γ     = K / (rho (1 - c))                                   the grains' drag coefficient per
//!                                                             unit fluid mass (1/s); K is the
//!                                                             fluid's drag coefficient per unit
//!                                                             volume (the coupling's, x faces)
//! t_mf  = exp(-B_t t_p / t_l),  t_p = s c / ((1 - c) Γ),  t_l = k / (6 ε)
//!                                                             how far the grains follow the
//!                                                             eddies (Danon et al. 1977)
//! B     = (s - 1) g (nu_t / sigma_c) (dc/dz) / (1 - c)        buoyancy of the suspended grains,
//!                                                             kept where stable (dc/dz < 0)
//! ```
//!
//! Constants, none of them a case setting: C_mu 0.09, C_1 1.44, C_2 1.92, sigma_k 1.0,
//! sigma_ε 1.3 (Launder & Spalding 1974, Comput. Methods Appl. Mech. Eng. 3:269), C_3ε 1.2
//! (Elghobashi & Abou-Arab 1983, Phys. Fluids 26:931; Hsu et al. 2004), B_t 0.25 (Danon et al.
//! 1977 as used by Hsu et al. 2004), C_4ε 1.0 and sigma_c 1.0 (Chauchat et al. 2017).
//!
//! Boundaries. At a no-slip floor the first layer takes the log law's local equilibrium (the
//! standard wall function): with u* from the stress the momentum equation applies at the floor,
//! `k_1 = u*^2 / sqrt(C_mu)` and `ε_1 = u*^3 / (kappa z_1)`, so that `nu_t = kappa u* z_1`
//! there; `kappa^2 = sigma_ε
//! sqrt(C_mu) (C_2 - C_1)` (0.433) is the von Karman constant these constants imply in the log
//! layer (Pope 2000, §10.4). A packed bed over the floor has no shear, so k and ε of its layers
//! are small, and the drag damping of its grains kills what diffuses in: k and ε decay through the
//! bed with no condition on its top. Under the lid (free slip or pressure) both have zero flux.
//! k and ε stay above [`MIN_K`] and [`MIN_DISSIPATION`].

use serde::{Deserialize, Serialize};

use super::{CellClosure, TurbulenceConstants, column_gradient};

/// The k–ε closure (`fluid.turbulence = "k_epsilon"`) in the cell pass: zero, for the column
/// closure sets `nu_t` layer by layer (`FluidModel`), not cell by cell.
pub struct KEpsilon;

impl CellClosure for KEpsilon {
    fn cell_viscosity(_: &TurbulenceConstants, _: &[[f64; 3]; 3], _: [f64; 3]) -> f64 {
        0.0
    }
}

/// The constants of the closure (see the module documentation for their sources).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KEpsilonConstants {
    /// C_mu (-): nu_t = C_mu k^2 / ε.
    pub c_mu: f64,
    /// C_1ε (-): production of ε.
    pub c_1: f64,
    /// C_2ε (-): destruction of ε; decaying turbulence follows k ~ t^(-1/(C_2 - 1)).
    pub c_2: f64,
    /// C_3ε (-): the grains' drag damping in the ε equation.
    pub c_3: f64,
    /// C_4ε (-): the buoyancy term in the ε equation.
    pub c_4: f64,
    /// sigma_k (-): turbulent Prandtl number of k.
    pub sigma_k: f64,
    /// sigma_ε (-): turbulent Prandtl number of ε.
    pub sigma_epsilon: f64,
    /// sigma_c (-): turbulent Schmidt number of the grains in the buoyancy term.
    pub sigma_c: f64,
    /// B_t (-): t_mf = exp(-B_t t_p / t_l).
    pub following: f64,
}

impl KEpsilonConstants {
    /// The standard values.
    pub const STANDARD: KEpsilonConstants = KEpsilonConstants {
        c_mu: 0.09,
        c_1: 1.44,
        c_2: 1.92,
        c_3: 1.2,
        c_4: 1.0,
        sigma_k: 1.0,
        sigma_epsilon: 1.3,
        sigma_c: 1.0,
        following: 0.25,
    };

    /// The von Karman constant of the log layer these constants give,
    /// `sqrt(sigma_ε sqrt(C_mu) (C_2 - C_1))` (-).
    pub fn von_karman(&self) -> f64 {
        (self.sigma_epsilon * self.c_mu.sqrt() * (self.c_2 - self.c_1)).sqrt()
    }
}

/// Floor of k (m^2/s^2).
pub const MIN_K: f64 = 1e-14;
/// Floor of ε (m^2/s^3).
pub const MIN_DISSIPATION: f64 = 1e-16;

/// The grains a column's turbulence feels beyond their drag.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GrainProperties {
    /// s = rho_s / rho (-).
    pub density_ratio: f64,
    /// Gravity g (m/s^2).
    pub gravity: f64,
}

/// The mean flow and grains of a column, layer by layer (bottom first), for one step.
pub struct ColumnFlow<'a> {
    /// Layer height dz (m).
    pub dz: f64,
    /// Kinematic viscosity nu (m^2/s).
    pub viscosity: f64,
    /// Mean velocity along x and y at the layer centres (m/s).
    pub velocity: [&'a [f64]; 2],
    /// Solid fraction c of each layer (-).
    pub solid_fraction: &'a [f64],
    /// The grains' drag coefficient per unit fluid mass Γ of each layer (1/s).
    pub drag_rate: &'a [f64],
    /// The grains' density and gravity; None without grains.
    pub grains: Option<GrainProperties>,
    /// The velocity (x, y) of the no-slip floor, where the bottom is one (the log-law condition
    /// on the first layer); None for another bottom.
    pub wall_below: Option<[f64; 2]>,
}

/// k and ε of each layer of the column, bottom first: the closure's state.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct KEpsilonColumn {
    /// Turbulent kinetic energy k (m^2/s^2).
    pub k: Vec<f64>,
    /// Dissipation rate ε (m^2/s^3).
    pub dissipation: Vec<f64>,
}

impl KEpsilonColumn {
    /// A start in local equilibrium with the eddy viscosities `nu_t` (m^2/s) under the shear
    /// rates `shear` (1/s) of each layer: `k = nu_t |S| / sqrt(C_mu)` (the equilibrium layer's
    /// stress nu_t |S| is sqrt(C_mu) k) and `ε = C_mu k^2 / nu_t`. Where the flow is at rest the
    /// seed is quiet: k = 1e-6 m^2/s^2 and nu_t the molecular `viscosity` (m^2/s), which shear
    /// then grows or which decays. A run's first step starts from the mixing length's nu_t, so
    /// that a strong flow does not meet an eddy viscosity 10^3 times too small and then one
    /// that explodes within a few steps (a steady sheet-flow row blew up at its fourth step
    /// from the quiet seed).
    pub fn equilibrium(
        nu_t: &[f64],
        shear: &[f64],
        viscosity: f64,
        constants: &KEpsilonConstants,
    ) -> KEpsilonColumn {
        let (k, dissipation) = nu_t
            .iter()
            .zip(shear)
            .map(|(nu_t, shear)| {
                let nu_t = nu_t.max(viscosity);
                let k = (nu_t * shear.abs() / constants.c_mu.sqrt()).max(1e-6);
                (k, constants.c_mu * k * k / nu_t)
            })
            .unzip();
        KEpsilonColumn { k, dissipation }
    }

    /// Eddy viscosity nu_t = C_mu k^2 / ε of each layer (m^2/s).
    pub fn eddy_viscosity(&self, constants: &KEpsilonConstants) -> Vec<f64> {
        self.k
            .iter()
            .zip(&self.dissipation)
            .map(|(k, e)| constants.c_mu * k * k / e)
            .collect()
    }

    /// Advance k and ε over `dt` (s) under `flow`: both equations implicit in their diffusion
    /// and sinks (Patankar's positive linearisation), their sources from the state at the start;
    /// with a `bed` limit the length scale is then held to the height above the bed
    /// (`KEpsilonColumn::limit_length`).
    pub fn step(
        &mut self,
        dt: f64,
        flow: &ColumnFlow,
        constants: &KEpsilonConstants,
        bed: Option<BedLimit>,
    ) {
        let layers = self.k.len();
        let nu_t = self.eddy_viscosity(constants);
        let production = production(flow, &nu_t);
        let buoyancy = buoyancy(flow, &nu_t, constants);
        let damping: Vec<f64> = (0..layers)
            .map(|n| self.drag_damping(n, flow, constants))
            .collect();
        let old_k = self.k.clone();
        let old_dissipation = self.dissipation.clone();
        // k: sinks ε/k, the drag damping and a stable buoyancy; sources P and an unstable one.
        let mut k_system = Diffusion::new(flow, &nu_t, constants.sigma_k, dt);
        for n in 0..layers {
            let per_k = old_dissipation[n] / old_k[n];
            k_system.diagonal[n] += per_k + damping[n] + (-buoyancy[n]).max(0.0) / old_k[n];
            k_system.rhs[n] = old_k[n] / dt + production[n];
        }
        let mut e_system = Diffusion::new(flow, &nu_t, constants.sigma_epsilon, dt);
        for n in 0..layers {
            let per_k = old_dissipation[n] / old_k[n];
            e_system.diagonal[n] += constants.c_2 * per_k
                + constants.c_3 * damping[n]
                + constants.c_4 * (-buoyancy[n]).max(0.0) / old_k[n];
            e_system.rhs[n] = old_dissipation[n] / dt + constants.c_1 * per_k * production[n];
        }
        if let Some(wall) = flow.wall_below {
            let kappa = constants.von_karman();
            let height = 0.5 * flow.dz;
            let friction_velocity = wall_friction_velocity(flow, &nu_t, wall);
            k_system.fix_first(friction_velocity.powi(2) / constants.c_mu.sqrt());
            e_system.fix_first(friction_velocity.powi(3) / (kappa * height));
        }
        self.k = k_system.solve();
        self.dissipation = e_system.solve();
        for (k, e) in self.k.iter_mut().zip(&mut self.dissipation) {
            *k = k.max(MIN_K);
            *e = e.max(MIN_DISSIPATION);
        }
        if let Some(bed) = bed {
            self.limit_length(flow, constants, bed);
        }
    }

    /// Hold the length scale `l = C_mu^(3/4) k^(3/2) / ε` of every layer to `kappa zeta`, with
    /// `zeta` the layer's height above the bottom counted through the fluid part of the column
    /// (the mixing length's height, `turbulence::column_fluid_heights`): ε is raised to
    /// `C_mu^(3/4) k^(3/2) / (kappa zeta)` where it is below. A wall bounds the eddies near it
    /// to kappa times the distance from it (the log layer's l = kappa z, which the floor's
    /// wall function gives the first layer); a mobile bed has no wall function at its top, and
    /// without this bound the length scale there stays that of the flow above it, so nu_t is
    /// too large at the bed top and the shear, and the velocity over the bed, too small
    /// (validation/cases/revil_baudard_2015.md). In a log layer `l = kappa z` already, so the
    /// bound holds there and acts only where the length outgrows the distance to the bed.
    ///
    /// With the bed's `wall_roughness` k_s the eddy viscosity over the bed is also held to van
    /// Driest's mixing length over a wall of that roughness, `nu_t <= l^2 |S|`
    /// ([`bed_wall_length`], u* of the bed's top): ε is raised to `C_mu k^2 / nu_t,max` where
    /// it is below. In the log layer over a smooth bed l = kappa zeta and the bound is the
    /// limit above; near the bed's top it gives the wall's viscous and buffer layers, which an
    /// undamped length fills with eddies (so a bed of fine sand acted as a wall of k_s 12-17
    /// D: validation/cases/steady_sweep.md).
    fn limit_length(&mut self, flow: &ColumnFlow, constants: &KEpsilonConstants, bed: BedLimit) {
        let porosity: Vec<f64> = flow.solid_fraction.iter().map(|c| 1.0 - c).collect();
        let heights = super::column_fluid_heights(&porosity, flow.dz);
        let kappa = constants.von_karman();
        let scale = constants.c_mu.powf(0.75);
        let wall = bed.wall_roughness.map(|roughness| {
            let nu_t = self.eddy_viscosity(constants);
            let stress: Vec<f64> = layer_stress_squared(flow, &nu_t)
                .iter()
                .map(|squared| squared.sqrt())
                .collect();
            // The stress grows from the lid down and the bed's grains take it up, so its
            // largest value is the bed top's u*^2.
            let friction_velocity = stress.iter().copied().fold(0.0, f64::max).sqrt();
            let shear: Vec<f64> = stress
                .iter()
                .zip(&nu_t)
                .map(|(stress, nu_t)| stress / (flow.viscosity + nu_t))
                .collect();
            (roughness, shear, friction_velocity)
        });
        // A layer of packed bed (zeta = 0) is left to the drag damping of its grains.
        for (n, zeta) in heights.into_iter().enumerate() {
            if zeta <= 0.0 {
                continue;
            }
            let (k, e) = (self.k[n], &mut self.dissipation[n]);
            *e = e.max(scale * k.powf(1.5) / (kappa * zeta));
            if let Some((roughness, shear, friction_velocity)) = &wall {
                let length =
                    bed_wall_length(zeta, *roughness, *friction_velocity, flow.viscosity, kappa);
                let largest = length * length * shear[n];
                if largest > 0.0 {
                    *e = e.max(constants.c_mu * k * k / largest);
                }
            }
        }
    }

    /// The terms of the k equation of every layer at the present state under `flow`, as
    /// [`KEpsilonColumn::step`] takes them ([`KBudget`]).
    pub fn budget(&self, flow: &ColumnFlow, constants: &KEpsilonConstants) -> KBudget {
        let layers = self.k.len();
        let nu_t = self.eddy_viscosity(constants);
        let transport =
            Diffusion::new(flow, &nu_t, constants.sigma_k, f64::INFINITY).flux_divergence(&self.k);
        KBudget {
            production: production(flow, &nu_t),
            dissipation: self.dissipation.clone(),
            drag_damping: (0..layers)
                .map(|n| self.drag_damping(n, flow, constants) * self.k[n])
                .collect(),
            buoyancy: buoyancy(flow, &nu_t, constants),
            transport,
        }
    }

    /// The drag damping rate 2 (1 - t_mf) Γ of layer `n` (1/s).
    fn drag_damping(&self, n: usize, flow: &ColumnFlow, constants: &KEpsilonConstants) -> f64 {
        let rate = flow.drag_rate[n];
        let Some(grains) = flow.grains else {
            return 0.0;
        };
        if rate <= 0.0 {
            return 0.0;
        }
        let c = flow.solid_fraction[n];
        let response_time = grains.density_ratio * c / ((1.0 - c).max(1e-6) * rate);
        let eddy_time = self.k[n] / (6.0 * self.dissipation[n]);
        let following = (-constants.following * response_time / eddy_time).exp();
        2.0 * (1.0 - following) * rate
    }
}

/// The k equation's terms of each layer of a column (m^2/s^3), bottom first, at one state:
///
/// ```text
/// dk/dt = transport + production - dissipation - drag_damping + buoyancy
/// ```
///
/// with `transport = d/dz[(nu + nu_t/sigma_k) dk/dz]` (zero flux at both ends of the column),
/// `production` P, `dissipation` ε, `drag_damping` 2 (1 - t_mf) Γ k (a sink, counted positive)
/// and `buoyancy` B (negative where the grains stratify the column stably), each as the step
/// takes it. In a steady column the terms cancel in every layer, except the first over a no-slip
/// floor (its k is the wall function's) and layers whose ε the bed's length limit raised.
#[derive(Clone, Debug, PartialEq)]
pub struct KBudget {
    /// Shear production P (m^2/s^3).
    pub production: Vec<f64>,
    /// Dissipation ε (m^2/s^3).
    pub dissipation: Vec<f64>,
    /// The grains' drag damping 2 (1 - t_mf) Γ k (m^2/s^3), a sink.
    pub drag_damping: Vec<f64>,
    /// The suspended grains' buoyancy term B (m^2/s^3).
    pub buoyancy: Vec<f64>,
    /// Turbulent and viscous transport d/dz[(nu + nu_t/sigma_k) dk/dz] (m^2/s^3).
    pub transport: Vec<f64>,
}

impl KBudget {
    /// The rate of change of k each layer's terms add up to (m^2/s^3).
    pub fn net(&self) -> Vec<f64> {
        (0..self.production.len())
            .map(|n| {
                self.transport[n] + self.production[n] - self.dissipation[n] - self.drag_damping[n]
                    + self.buoyancy[n]
            })
            .collect()
    }
}

/// The shear production P = nu_t S^2 of each layer (m^2/s^3) under the eddy viscosities
/// `nu_t`, with the layer's shear S = tau / (nu + nu_t) from its stress tau, the mean of the
/// stresses on its two faces as the momentum equation has them: `(nu + nu_t,f) (U_(n+1) - U_n)
/// / dz` with the faces' arithmetic mean nu_t,f, the floor's stress below the first layer and
/// none under the lid. In a log layer this is exactly u*^3 / (kappa z), where the layer's own
/// velocity difference would overstate the first layers' production by 12-46 %.
fn production(flow: &ColumnFlow, nu_t: &[f64]) -> Vec<f64> {
    layer_stress_squared(flow, nu_t)
        .iter()
        .zip(nu_t)
        .map(|(stress_squared, nu_t)| nu_t * stress_squared / (flow.viscosity + nu_t).powi(2))
        .collect()
}

/// The square of each layer's stress per unit density (m^4/s^4): of the mean of the stresses
/// on its two faces, `(nu + nu_t,f) (U_(n+1) - U_n) / dz` with the faces' arithmetic mean
/// nu_t,f, the floor's stress below the first layer and none under the lid.
fn layer_stress_squared(flow: &ColumnFlow, nu_t: &[f64]) -> Vec<f64> {
    let layers = nu_t.len();
    let wall = flow.wall_below;
    // The stress (per unit density, x and y) on face n, below layer n; face `layers` is the lid.
    let face_stress = |n: usize| -> [f64; 2] {
        if n == layers || (n == 0 && wall.is_none()) {
            return [0.0; 2];
        }
        std::array::from_fn(|axis| {
            let u = flow.velocity[axis];
            let (under, viscosity) = if n == 0 {
                (2.0 * wall.unwrap_or_default()[axis] - u[0], nu_t[0])
            } else {
                (u[n - 1], 0.5 * (nu_t[n - 1] + nu_t[n]))
            };
            (flow.viscosity + viscosity) * (u[n] - under) / flow.dz
        })
    };
    (0..layers)
        .map(|n| {
            let (below, above) = (face_stress(n), face_stress(n + 1));
            (0..2)
                .map(|a| (0.5 * (below[a] + above[a])).powi(2))
                .sum::<f64>()
        })
        .collect()
}

/// The friction velocity u* (m/s) of the no-slip floor moving at `wall` (m/s): the stress the
/// momentum equation applies there, `(nu + nu_t,1) 2 |U_1 - U_wall| / dz`, under the present
/// eddy viscosities.
fn wall_friction_velocity(flow: &ColumnFlow, nu_t: &[f64], wall: [f64; 2]) -> f64 {
    let slip = flow.velocity[0][0] - wall[0];
    let cross = flow.velocity[1][0] - wall[1];
    let stress = (flow.viscosity + nu_t[0]) * 2.0 * slip.hypot(cross) / flow.dz;
    stress.sqrt()
}

/// How [`KEpsilonColumn::step`] bounds the length scale over a mobile bed
/// (`fluid.bed_length_limit`): to kappa times the height above the bed, and with
/// `wall_roughness` also as near a wall of that roughness (`fluid.bed_wall_damping`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BedLimit {
    /// The bed's roughness k_s (m): 2.5 D50 (Nikuradse's flat bed of grains); None: the
    /// height bound alone.
    pub wall_roughness: Option<f64>,
}

/// The mixing length (m) at the height `zeta` (m) over a wall of roughness `roughness` k_s (m)
/// under the friction velocity u* (m/s) in a fluid of kinematic `viscosity` nu (m^2/s), by van
/// Driest's (1956) damping with the shift of Cebeci & Chang (1978) for a rough wall:
///
/// ```text
/// l = kappa (zeta + dz) (1 - exp(-(zeta + dz) u* / (26 nu))),   dz = dy+ nu / u*,
/// dy+ = 0.9 (sqrt(k_s+) - k_s+ exp(-k_s+ / 6))  for k_s+ = k_s u* / nu > 4.535, else 0.
/// ```
///
/// Integrated through the wall layer (tested) it gives the smooth wall's law with B = 5.3, and
/// over a rough one Nikuradse's `u+ = ln(z / k_s) / kappa + 8.5` (Cebeci & Chang 1978, AIAA J.
/// 16(7), 730-735).
pub fn bed_wall_length(
    zeta: f64,
    roughness: f64,
    friction_velocity: f64,
    viscosity: f64,
    kappa: f64,
) -> f64 {
    let roughness_plus = roughness * friction_velocity / viscosity;
    let shift_plus = if roughness_plus > 4.535 {
        0.9 * (roughness_plus.sqrt() - roughness_plus * (-roughness_plus / 6.0).exp())
    } else {
        0.0
    };
    let height_plus = zeta * friction_velocity / viscosity + shift_plus;
    let height = height_plus * viscosity / friction_velocity.max(f64::MIN_POSITIVE);
    kappa * height * (1.0 - (-height_plus / VAN_DRIEST_A).exp())
}

/// Van Driest's damping constant A+ (-).
const VAN_DRIEST_A: f64 = 26.0;

/// The buoyancy term B of each layer (m^2/s^3), negative where the grains stratify the column
/// stably and zero elsewhere.
fn buoyancy(flow: &ColumnFlow, nu_t: &[f64], constants: &KEpsilonConstants) -> Vec<f64> {
    let layers = flow.solid_fraction.len();
    let Some(grains) = flow.grains else {
        return vec![0.0; layers];
    };
    let c = flow.solid_fraction;
    let solid_gradient = column_gradient(c, flow.dz);
    (0..layers)
        .map(|n| {
            let gradient = solid_gradient[n];
            let term = (grains.density_ratio - 1.0) * grains.gravity * nu_t[n] / constants.sigma_c
                * gradient
                / (1.0 - c[n]).max(1e-6);
            term.min(0.0)
        })
        .collect()
}

/// The implicit diffusion of one quantity over the column: a tridiagonal system
/// `lower_n x_(n-1) + diagonal_n x_n + upper_n x_(n+1) = rhs_n`, zero flux at both ends.
struct Diffusion {
    lower: Vec<f64>,
    diagonal: Vec<f64>,
    upper: Vec<f64>,
    rhs: Vec<f64>,
}

impl Diffusion {
    /// `1/dt` on the diagonal and the face diffusivities between the layers: the harmonic mean
    /// of the two layers' `nu + nu_t / sigma` (Patankar 1980, §4.2.3). With nu_t = kappa u* z
    /// it makes the discrete flux of ε = u*^3 / (kappa z) exact, so the log layer holds down to
    /// the first layers above the floor; the arithmetic mean overstates that flux 1.33 times
    /// between the first two layers, and the error, self-similar in a log layer, lowered nu_t
    /// by 15-20 % through the whole column.
    fn new(flow: &ColumnFlow, nu_t: &[f64], sigma: f64, dt: f64) -> Diffusion {
        let layers = nu_t.len();
        let inverse_dz2 = 1.0 / (flow.dz * flow.dz);
        let mut system = Diffusion {
            lower: vec![0.0; layers],
            diagonal: vec![1.0 / dt; layers],
            upper: vec![0.0; layers],
            rhs: vec![0.0; layers],
        };
        let diffusivity: Vec<f64> = nu_t
            .iter()
            .map(|nu_t| flow.viscosity + nu_t / sigma)
            .collect();
        for n in 0..layers.saturating_sub(1) {
            let (below, above) = (diffusivity[n], diffusivity[n + 1]);
            let face = 2.0 * below * above / (below + above) * inverse_dz2;
            system.upper[n] = -face;
            system.lower[n + 1] = -face;
            system.diagonal[n] += face;
            system.diagonal[n + 1] += face;
        }
        system
    }

    /// The diffusive flux divergence `d/dz[D dx/dz]` of the profile `x` under the system's face
    /// diffusivities, for a system built with an infinite step (nothing else on its diagonal).
    fn flux_divergence(&self, x: &[f64]) -> Vec<f64> {
        (0..x.len())
            .map(|n| {
                let below = if n > 0 { self.lower[n] * x[n - 1] } else { 0.0 };
                let above = x.get(n + 1).map_or(0.0, |next| self.upper[n] * next);
                -(below + self.diagonal[n] * x[n] + above)
            })
            .collect()
    }

    /// Prescribe the first layer's value.
    fn fix_first(&mut self, value: f64) {
        self.diagonal[0] = 1.0;
        self.upper[0] = 0.0;
        self.rhs[0] = value;
    }

    /// Solve by the Thomas algorithm (the system is diagonally dominant).
    fn solve(self) -> Vec<f64> {
        let layers = self.diagonal.len();
        let mut upper = vec![0.0; layers];
        let mut solution = vec![0.0; layers];
        let mut previous_upper = 0.0;
        let mut previous_value = 0.0;
        for n in 0..layers {
            let pivot = self.diagonal[n] - self.lower[n] * previous_upper;
            upper[n] = self.upper[n] / pivot;
            solution[n] = (self.rhs[n] - self.lower[n] * previous_value) / pivot;
            previous_upper = upper[n];
            previous_value = solution[n];
        }
        for n in (0..layers.saturating_sub(1)).rev() {
            solution[n] -= upper[n] * solution[n + 1];
        }
        solution
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn still_column(layers: usize) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        (vec![0.0; layers], vec![0.0; layers], vec![0.0; layers])
    }

    /// Homogeneous decay: with no shear and no walls, dk/dt = -ε and dε/dt = -C_2 ε^2/k give
    /// k ~ t^(-n), n = 1/(C_2 - 1) = 1.087 (Pope 2000, §10.4.1); the implicit steps reach the
    /// exponent within 1 % once the start is forgotten.
    #[test]
    fn decaying_homogeneous_turbulence_follows_the_power_law() {
        let constants = KEpsilonConstants::STANDARD;
        let (u, v, zero) = still_column(4);
        let flow = ColumnFlow {
            dz: 0.01,
            viscosity: 1e-6,
            velocity: [&u, &v],
            solid_fraction: &zero,
            drag_rate: &zero,
            grains: None,
            wall_below: None,
        };
        let mut column = KEpsilonColumn {
            k: vec![1e-2; 4],
            dissipation: vec![1e-2; 4],
        };
        let dt = 1e-3;
        let mut time = 0.0;
        let mut samples = Vec::new();
        for step in 1..=200_000 {
            column.step(dt, &flow, &constants, None);
            time += dt;
            if step == 20_000 || step == 200_000 {
                // t measured from the virtual origin t_0 = k_0 / ((C_2 - 1) ε_0).
                samples.push((time + 1.0 / 0.92, column.k[2]));
            }
        }
        let exponent = -(samples[1].1 / samples[0].1).ln() / (samples[1].0 / samples[0].0).ln();
        let expected = 1.0 / (constants.c_2 - 1.0);
        println!("decay exponent {exponent:.4} against {expected:.4}");
        assert!((exponent / expected - 1.0).abs() < 0.01, "{exponent}");
        assert!(
            column
                .k
                .windows(2)
                .all(|pair| (pair[0] / pair[1] - 1.0).abs() < 1e-12)
        );
    }

    /// The drag of grains that do not follow the eddies removes k at 2 (1 - t_mf) Γ: against
    /// the same column without grains, k falls by exp(-2 (1 - t_mf) Γ t). Here Γ = 50/s and
    /// t_p = s c / ((1 - c) Γ) = 400 s against t_l = k / (6 ε) = 1.7-2 s, so t_mf < 1e-20. The
    /// bound: the grains' column also loses ε faster (C_3ε), so ε / k and the loss to ε fall
    /// by up to 5e-4 of k over the run, and the implicit steps err by 1e-4.
    #[test]
    fn grains_that_lag_the_eddies_damp_the_energy_at_twice_their_drag_rate() {
        let constants = KEpsilonConstants::STANDARD;
        let (u, v, clear) = still_column(3);
        let solid = vec![0.5; 3];
        let rate = vec![50.0; 3];
        let grains = GrainProperties {
            density_ratio: 20000.0,
            gravity: 9.81,
        };
        let run = |grains: Option<GrainProperties>, drag: &[f64]| {
            let flow = ColumnFlow {
                dz: 0.01,
                viscosity: 1e-6,
                velocity: [&u, &v],
                solid_fraction: &solid,
                drag_rate: drag,
                grains,
                wall_below: None,
            };
            let mut column = KEpsilonColumn {
                k: vec![1e-2; 3],
                dissipation: vec![1e-3; 3],
            };
            for _ in 0..5000 {
                column.step(2e-6, &flow, &constants, None);
            }
            column.k[1]
        };
        let ratio = run(Some(grains), &rate) / run(None, &clear);
        let expected = (-2.0_f64 * 50.0 * 0.01).exp();
        println!("k with / without grains {ratio:.6} against {expected:.6}");
        assert!((ratio / expected - 1.0).abs() < 1e-3, "{ratio}");
    }

    /// The budget closes: a sheared column of grains (drag damping, a stable stratification,
    /// zero flux at both ends) stepped to its steady state under a held velocity profile has
    /// terms that cancel in every layer, to 1e-9 of the largest (the implicit steps reach the
    /// steady state to roundoff). The transport moves energy and creates none: its column
    /// integral is zero.
    #[test]
    fn the_k_budget_of_a_steady_column_cancels_in_every_layer() {
        let constants = KEpsilonConstants::STANDARD;
        let (layers, dz) = (40, 1e-3);
        let z: Vec<f64> = (0..layers).map(|n| (n as f64 + 0.5) * dz).collect();
        let u: Vec<f64> = z.iter().map(|z| 0.5 * (z / 0.01).tanh()).collect();
        let v = vec![0.0; layers];
        let solid: Vec<f64> = z.iter().map(|z| 0.3 * (-z / 0.005).exp()).collect();
        let rate: Vec<f64> = solid.iter().map(|c| 400.0 * c).collect();
        let flow = ColumnFlow {
            dz,
            viscosity: 1e-6,
            velocity: [&u, &v],
            solid_fraction: &solid,
            drag_rate: &rate,
            grains: Some(GrainProperties {
                density_ratio: 2.65,
                gravity: 9.81,
            }),
            wall_below: None,
        };
        let mut column = KEpsilonColumn {
            k: vec![1e-3; layers],
            dissipation: vec![1e-3; layers],
        };
        for _ in 0..20000 {
            column.step(0.05, &flow, &constants, None);
        }
        let budget = column.budget(&flow, &constants);
        let largest = [
            &budget.production,
            &budget.dissipation,
            &budget.drag_damping,
            &budget.buoyancy,
            &budget.transport,
        ]
        .iter()
        .flat_map(|term| term.iter())
        .fold(0.0_f64, |a, b| a.max(b.abs()));
        let worst = budget.net().iter().fold(0.0_f64, |a, b| a.max(b.abs()));
        let stratified = budget.buoyancy.iter().filter(|b| **b < 0.0).count();
        let damped = budget.drag_damping.iter().filter(|d| **d > 0.0).count();
        let transported: f64 = budget.transport.iter().sum::<f64>() * dz;
        let transport_scale = budget.transport.iter().map(|t| t.abs()).sum::<f64>() * dz;
        println!(
            "largest term {largest:.3e}, worst net {worst:.3e}; {stratified} layers stratified, \
             {damped} damped; transport integral {transported:.3e} of {transport_scale:.3e}"
        );
        assert!(stratified > 10 && damped > 10);
        assert!(worst < 1e-9 * largest, "{worst} of {largest}");
        assert!(transported.abs() < 1e-12 * transport_scale);
    }

    /// Under a log-law profile of constant stress u*^2 (the discrete one the momentum equation
    /// holds), the closure keeps the log layer's equilibrium k = u*^2 / sqrt(C_mu),
    /// ε = u*^3 / (kappa z), nu_t = kappa u* z, kappa = 0.433, from the third layer up: within
    /// 5 % after 2 s (300 turnover times of the lower 30 mm). The first layers fall short by
    /// up to 6 %: their sources are point values where the fluxes give cell averages, which
    /// differ by 12 % in the second layer and 4 % in the third for ε ~ 1/z. (Held longer, the
    /// zero-flux top of this column, where a log layer cannot end, creeps down.)
    #[test]
    fn a_log_law_profile_holds_the_log_layer_equilibrium() {
        let constants = KEpsilonConstants::STANDARD;
        let kappa = constants.von_karman();
        let (layers, dz, friction_velocity) = (300, 1e-3, 0.05);
        let z: Vec<f64> = (0..layers).map(|n| (n as f64 + 0.5) * dz).collect();
        // The discrete log law of constant stress u*^2 as the momentum equation has it: the
        // floor's stress (nu_t,1) 2 U_1 / dz = u*^2 gives U_1 = u*/kappa, and each face n (at
        // height n dz, with the faces' mean nu_t = kappa u* n dz) steps U by u* / (kappa n).
        let mut u = vec![friction_velocity / kappa; layers];
        for n in 1..layers {
            u[n] = u[n - 1] + friction_velocity / (kappa * n as f64);
        }
        let (v, zero) = (vec![0.0; layers], vec![0.0; layers]);
        let flow = ColumnFlow {
            dz,
            viscosity: 0.0,
            velocity: [&u, &v],
            solid_fraction: &zero,
            drag_rate: &zero,
            grains: None,
            wall_below: Some([0.0; 2]),
        };
        let mut column = KEpsilonColumn {
            k: vec![friction_velocity.powi(2) / constants.c_mu.sqrt(); layers],
            dissipation: z
                .iter()
                .map(|z| friction_velocity.powi(3) / (kappa * z))
                .collect(),
        };
        for _ in 0..2000 {
            column.step(1e-3, &flow, &constants, None);
        }
        let nu_t = column.eddy_viscosity(&constants);
        for n in 2..30 {
            let ratio = nu_t[n] / (kappa * friction_velocity * z[n]);
            let k_ratio = column.k[n] * constants.c_mu.sqrt() / friction_velocity.powi(2);
            println!(
                "z {:.1} mm: nu_t / (kappa u* z) = {ratio:.4}, k / equilibrium = {k_ratio:.4}",
                1e3 * z[n]
            );
            assert!((ratio - 1.0).abs() < 0.05 && (k_ratio - 1.0).abs() < 0.05);
        }
    }

    /// A sheared column over a packed bed (20 layers at c = 0.6, their drag killing the
    /// eddies): above the bed top the velocity follows the log law of u* = 0.05 m/s over
    /// zeta, the height above the bed (z_0 = 0.1 mm), and the closure starts with eddies of 20
    /// mm everywhere. Nothing at the bed top tells the closure it is a wall, so without the
    /// limit the length scale just above the bed stays several times the distance to it (the
    /// defect of docs/theory.md §1, "The length scale over a mobile bed"); with it, the length
    /// is at most kappa zeta in every layer over the bed, and the eddy viscosity a few layers up
    /// comes near the log layer's kappa u* zeta (within 35 %: the velocity profile is held
    /// fixed, not the stress, so the layers are not in exact equilibrium).
    #[test]
    fn the_bed_length_limit_holds_the_length_scale_to_the_height_above_the_bed() {
        let constants = KEpsilonConstants::STANDARD;
        let kappa = constants.von_karman();
        let (layers, bed, dz, friction_velocity) = (60, 20, 1e-3, 0.05);
        let zeta = |n: usize| (n as f64 - bed as f64 + 0.5) * dz;
        let u: Vec<f64> = (0..layers)
            .map(|n| {
                if n < bed {
                    0.0
                } else {
                    friction_velocity / kappa * (zeta(n) / 1e-4).ln()
                }
            })
            .collect();
        let solid: Vec<f64> = (0..layers)
            .map(|n| if n < bed { 0.6 } else { 0.0 })
            .collect();
        let drag: Vec<f64> = solid
            .iter()
            .map(|c| if *c > 0.0 { 1e3 } else { 0.0 })
            .collect();
        let v = vec![0.0; layers];
        let flow = ColumnFlow {
            dz,
            viscosity: 1e-6,
            velocity: [&u, &v],
            solid_fraction: &solid,
            drag_rate: &drag,
            grains: Some(GrainProperties {
                density_ratio: 2.65,
                gravity: 9.81,
            }),
            wall_below: None,
        };
        let start = KEpsilonColumn {
            k: vec![friction_velocity.powi(2) / constants.c_mu.sqrt(); layers],
            dissipation: vec![friction_velocity.powi(3) / (kappa * 0.02); layers],
        };
        let scale = constants.c_mu.powf(0.75);
        let run = |flow: &ColumnFlow, bed: Option<BedLimit>| {
            let mut column = start.clone();
            for _ in 0..3000 {
                column.step(1e-3, flow, &constants, bed);
            }
            let length: Vec<f64> = (0..layers)
                .map(|n| scale * column.k[n].powf(1.5) / column.dissipation[n])
                .collect();
            (length, column.eddy_viscosity(&constants))
        };
        let limit = BedLimit {
            wall_roughness: None,
        };
        let (free, _) = run(&flow, None);
        let (limited, nu_t) = run(&flow, Some(limit));
        for n in bed..bed + 6 {
            println!(
                "zeta {:.1} mm: length {:.2} mm free, {:.2} mm limited, kappa zeta {:.2} mm; \
                 nu_t / (kappa u* zeta) {:.3}",
                1e3 * zeta(n),
                1e3 * free[n],
                1e3 * limited[n],
                1e3 * kappa * zeta(n),
                nu_t[n] / (kappa * friction_velocity * zeta(n))
            );
        }
        assert!(free[bed] > 3.0 * kappa * zeta(bed), "{}", free[bed]);
        for (n, length) in limited.iter().enumerate().skip(bed) {
            assert!(*length <= kappa * zeta(n) * (1.0 + 1e-9), "layer {n}");
        }
        for (n, nu_t) in nu_t.iter().enumerate().take(bed + 10).skip(bed + 3) {
            let ratio = nu_t / (kappa * friction_velocity * zeta(n));
            assert!((ratio - 1.0).abs() < 0.35, "zeta {}: {ratio}", zeta(n));
        }
        // With the wall damping over a smooth bed (k_s = 1 um) of a fluid with nu = 1e-5
        // m^2/s, the first layer lies at y+ = 2.5, in the viscous layer, where van Driest's
        // length is 0.09 kappa zeta and nu_t at most a hundredth of the log layer's; 30 mm
        // up (y+ = 150, a damping of 0.997) nu_t is the length limit's.
        let viscous = ColumnFlow {
            viscosity: 1e-5,
            ..flow
        };
        let (_, limited) = run(&viscous, Some(limit));
        let (_, damped) = run(
            &viscous,
            Some(BedLimit {
                wall_roughness: Some(1e-6),
            }),
        );
        let log_layer = |n: usize| kappa * friction_velocity * zeta(n);
        assert!(
            damped[bed] < 0.05 * log_layer(bed),
            "nu_t / (kappa u* zeta) at y+ 2.5: {}",
            damped[bed] / log_layer(bed)
        );
        let far = bed + 30;
        assert!(
            (damped[far] / limited[far] - 1.0).abs() < 0.05,
            "{} against {}",
            damped[far],
            limited[far]
        );
    }
    /// u+ at y+ over a wall whose mixing length is `bed_wall_length` (u* = 1, nu = 1, so
    /// lengths are in wall units): the wall layer's `du+/dy+ = 2 / (1 + sqrt(1 + 4 l+^2))`
    /// (total stress u*^2 = (1 + l+^2 du+/dy+) du+/dy+) integrated from the wall by the
    /// trapezoid rule on a logarithmic grid.
    fn law_of_the_wall(roughness_plus: f64, top: f64) -> f64 {
        let points = 200_000;
        let (low, high) = (1e-5_f64.ln(), top.ln());
        let slope = |y: f64| {
            let l = bed_wall_length(y, roughness_plus, 1.0, 1.0, 0.41);
            2.0 / (1.0 + (1.0 + 4.0 * l * l).sqrt())
        };
        let mut u = 0.0;
        let mut previous = (0.0, slope(0.0));
        for i in 0..=points {
            let y = (low + (high - low) * i as f64 / points as f64).exp();
            let here = (y, slope(y));
            u += 0.5 * (here.1 + previous.1) * (here.0 - previous.0);
            previous = here;
        }
        u
    }

    /// The bed's wall length reproduces the law of the wall: over a smooth wall (k_s+ below
    /// 4.535) u+ = ln(y+) / kappa + B with B = 5.0-5.5 (Coles 1956; van Driest's own 5.3 for
    /// kappa = 0.41), and over fully rough walls Nikuradse's (1933) u+ = ln(y / k_s) / kappa +
    /// 8.5, within 0.5 (the scatter of Nikuradse's points about his line and Cebeci & Chang's
    /// fit to them), for k_s+ from 70 to 500; the transitional wall lies between.
    #[test]
    fn the_bed_wall_length_gives_the_smooth_and_the_rough_law_of_the_wall() {
        let (kappa, top) = (0.41, 5000.0_f64);
        let smooth = law_of_the_wall(2.0, top) - top.ln() / kappa;
        assert!((5.0..5.5).contains(&smooth), "smooth B = {smooth}");
        for roughness_plus in [70.0, 100.0, 200.0, 500.0] {
            let rough = law_of_the_wall(roughness_plus, top) - (top / roughness_plus).ln() / kappa;
            assert!((rough - 8.5).abs() < 0.5, "k_s+ {roughness_plus}: {rough}");
        }
        let transitional = law_of_the_wall(12.8, top) - top.ln() / kappa;
        let rough_law = 8.5 - 12.8_f64.ln() / kappa;
        assert!(
            (rough_law..smooth).contains(&transitional),
            "k_s+ 12.8 lies between the smooth wall and the rough law's {rough_law:.2}: {transitional}"
        );
        // In wall units the length tends to kappa y far from a smooth wall.
        let far = bed_wall_length(1000.0, 1.0, 1.0, 1.0, 0.41);
        assert!((far / (0.41 * 1000.0) - 1.0).abs() < 1e-12);
    }
}
