//! The fluid: volume-averaged incompressible Navier–Stokes on the staggered grid (docs/theory.md §1).
//!
//! ```text
//! d(eps)/dt + div(eps u) = 0
//! d(eps u)/dt + div(eps u u) = -(eps/rho) grad p' + (1/rho) div(eps tau) + eps a(t) e_x - S_p/rho
//! ```
//!
//! `p'` is the dynamic pressure, `p - p_hydrostatic`: with `-eps grad p_hydrostatic + eps rho g = 0`
//! gravity leaves the fluid equations exactly, so water at rest stays at rest (thesis fig. 5.4);
//! buoyancy reaches the grains through the hydrostatic gradient in the coupling.
//!
//! Time integration (one [`FluidModel::step`]): second-order Adams–Bashforth (variable step) for
//! advection and viscous stresses, the forcing at mid-step, the previous pressure gradient in the
//! predictor, and an incremental projection (Van Kan 1986):
//!
//! ```text
//! u*      = u^n + dt [ AB2(H)/eps - grad p^(n-1/2)/rho + a(t^n + dt/2) ]
//! div(eps grad phi) = (rho/dt) [ div(eps u*) + d(eps)/dt ]
//! u^(n+1) = u* - (dt/rho) grad phi,      p^(n+1/2) = p^(n-1/2) + phi
//! ```
//!
//! With particles the predictor also carries the momentum exchange of the coupling,
//! `rho eps (u* - u^n)/dt = ... - K u* + S` per face, with the drag coefficient K on the diagonal
//! (semi-implicit, docs/theory.md §7) and the explicit source S; see [`Exchange`]. When the porosity
//! changes, the face velocities are rescaled so that `eps u` — the fluid momentum per volume —
//! is unchanged: together with the conservative advection this is `d(eps u)/dt + div(eps u u)`.
//!
//! After the projection `div(eps u) + d(eps)/dt` vanishes to the accuracy of the Poisson solve
//! (round-off for the direct spectral solver).

use serde::{Deserialize, Serialize};

pub mod boundary;
pub mod column;
mod measures;
pub mod momentum;
pub mod pressure;
pub mod slab;
mod spectral;
mod state;
pub mod turbulence;

pub use turbulence::k_epsilon;

use rayon::prelude::*;

use boundary::{FieldKind, fill_ghosts};
use k_epsilon::{
    BedLimit, ColumnFlow, GrainProperties, KBudget, KEpsilonColumn, KEpsilonConstants,
};
use pressure::{PressureSolver, SolveFailure, SolveReport, SolverChoice};
use slab::{FluidSlabs, Ranks};
use turbulence::{Turbulence, TurbulenceConstants};

pub use state::FluidState;

use crate::communicator::{Communicator, SingleProcess};
use crate::grid::{BoundaryKind, Grid};

/// Physical and numerical parameters of the fluid.
#[derive(Clone, Debug)]
pub struct FluidParameters {
    /// Density rho (kg/m^3); water 998.
    pub density: f64,
    /// Dynamic viscosity mu (Pa s); water 1.0e-3.
    pub viscosity: f64,
    /// Sub-grid model and its constants.
    pub turbulence: Turbulence,
    pub turbulence_constants: TurbulenceConstants,
    /// Poisson solver choice.
    pub solver: SolverChoice,
    /// Relative residual at which the iterative pressure solve stops.
    pub pressure_tolerance: f64,
    /// How the vertical stresses are stepped; explicit by default.
    pub vertical_diffusion: VerticalDiffusion,
}

impl FluidParameters {
    /// Kinematic viscosity nu = mu / rho (m^2/s).
    pub fn kinematic_viscosity(&self) -> f64 {
        self.viscosity / self.density
    }
}

/// The larger of two values, NaN if either is NaN (`f64::max` drops NaN).
fn max_or_nan(a: f64, b: f64) -> f64 {
    if a.is_nan() || b.is_nan() {
        f64::NAN
    } else {
        a.max(b)
    }
}

/// How the vertical part of the viscous stresses is stepped (`time.vertical_diffusion`,
/// docs/theory.md §1, "The vertical stresses in time").
///
/// The fluid's stresses `div(eps nu_e grad u)` go with advection under second-order
/// Adams–Bashforth, whose step is bound by `1 / (4 nu_e sum_d 1/h_d^2)`. In a column run the
/// layers are thin (about one grain) and the eddy viscosity of the current above the wave
/// boundary layer large (1-3e-4 m^2/s in a tunnel's 200 mm column), so the vertical term alone
/// sets the step: 50 us on layers of 0.21 mm. Stepping the z-derivative part
/// `d/dz (eps nu_e d u_q / dz)` (twice that for w) by backward Euler, one tridiagonal system per
/// column and velocity component solved with the drag's implicit coefficient on its diagonal,
/// removes that bound; the horizontal parts and the cross terms stay explicit. This is
/// Oceananigans.jl's `VerticallyImplicitTimeDiscretization` (first order in time for that part).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum VerticalDiffusion {
    /// With the other stresses, explicit (the default).
    #[default]
    Explicit,
    /// Backward Euler in z (walls or a free-slip lid at the bottom and top only).
    Implicit,
}

impl VerticalDiffusion {
    /// `sum_d 1/h_d^2` (1/m^2) over the axes whose stresses are stepped explicitly and along
    /// which the flow can vary (`varying`, [`Grid::varying_axes`]), for the viscous limit
    /// of the step on cells of sides `h` (m).
    pub fn explicit_inverse_h2(self, h: [f64; 3], varying: [bool; 3]) -> f64 {
        let axes = match self {
            VerticalDiffusion::Explicit => 3,
            VerticalDiffusion::Implicit => 2,
        };
        (0..axes)
            .filter(|&axis| varying[axis])
            .map(|axis| 1.0 / (h[axis] * h[axis]))
            .fold(0.0, |sum, term| sum + term)
    }
}

/// Which limit sets the automatic fluid step ([`automatic_step`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StepLimit {
    /// The advective Courant number `time.cfl`.
    Advective,
    /// 0.9 of the explicit viscous limit.
    Viscous,
    /// `time.max_dt`.
    MaxDt,
}

/// The automatic fluid step (`time.dt = "auto"`, docs/theory.md §1) and the limit that sets it:
/// the smallest of the advective limit `cfl / advective_rate` (the rate max sum_d |u_d| / h_d,
/// 1/s; none at rest), 0.9 of the explicit viscous limit `1 / (4 nu sum_d 1/h_d^2)` at the
/// largest (molecular plus turbulent) kinematic viscosity `viscosity` (m^2/s), where
/// `inverse_h2` (1/m^2) is `sum_d 1/h_d^2` over the explicitly stepped axes
/// ([`VerticalDiffusion::explicit_inverse_h2`]), and `max_dt` (s). `sheetflow check` takes it
/// from the case's velocity scale, a run from its flow at every step.
pub fn automatic_step(
    cfl: f64,
    advective_rate: f64,
    viscosity: f64,
    inverse_h2: f64,
    max_dt: f64,
) -> (f64, StepLimit) {
    let advective = if advective_rate > 0.0 {
        cfl / advective_rate
    } else {
        f64::INFINITY
    };
    let viscous = 0.9 / (4.0 * viscosity * inverse_h2);
    let dt = advective.min(viscous).min(max_dt);
    let limit = if dt == advective {
        StepLimit::Advective
    } else if dt == viscous {
        StepLimit::Viscous
    } else {
        StepLimit::MaxDt
    };
    (dt, limit)
}

/// Porosity on the faces: the average of the two neighbouring cell centres (padded layout).
pub fn face_porosity(grid: &Grid, eps: &[f64]) -> [Vec<f64>; 3] {
    std::array::from_fn(|axis| {
        let s = grid.stride[axis];
        (0..grid.len())
            .map(|n| {
                if n + s < eps.len() {
                    0.5 * (eps[n] + eps[n + s])
                } else {
                    eps[n]
                }
            })
            .collect()
    })
}

/// Momentum exchange with the particles, per face (padded arrays, one per velocity component).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Exchange {
    /// Implicit drag coefficient K (kg m^-3 s^-1): the force density is `-K u`.
    pub coefficient: [Vec<f64>; 3],
    /// Explicit force density S (N m^-3).
    pub source: [Vec<f64>; 3],
    /// The force density `S - K u*` the last step applied (N m^-3).
    pub applied: [Vec<f64>; 3],
}

impl Exchange {
    /// No exchange on `grid`.
    pub fn zero(grid: &Grid) -> Exchange {
        let zeros = || std::array::from_fn(|_| vec![0.0; grid.len()]);
        Exchange {
            coefficient: zeros(),
            source: zeros(),
            applied: zeros(),
        }
    }
}

/// The fluid model: grid, fields and the work arrays of the time step.
pub struct FluidModel {
    /// The grid of the fields: the whole box, or this rank's slab of it (`slabs`).
    pub grid: Grid,
    /// Where this rank's slab lies when the fluid is cut over several ranks
    /// ([`FluidModel::slab_on`]); None for the whole grid.
    pub slabs: Option<FluidSlabs>,
    pub parameters: FluidParameters,
    /// Face velocities u, v, w (m/s), padded.
    pub velocity: [Vec<f64>; 3],
    /// Dynamic pressure p' (Pa) at cell centres, padded.
    pub pressure: Vec<f64>,
    /// Porosity eps (-) at cell centres, padded.
    pub porosity: Vec<f64>,
    /// Porosity on the faces, padded.
    pub porosity_face: [Vec<f64>; 3],
    /// d(eps)/dt (1/s) at cell centres, compact (x fastest); set by whoever moves eps.
    pub porosity_rate: Vec<f64>,
    /// Sub-grid eddy viscosity nu_t (m^2/s) at cell centres, padded.
    pub eddy_viscosity: Vec<f64>,
    /// Simulated time (s).
    pub time: f64,
    /// Number of steps taken.
    pub steps: u64,
    /// Diagnostics of the last pressure solve.
    pub last_solve: SolveReport,
    /// Momentum exchange with particles; None for a particle-free fluid.
    pub exchange: Option<Exchange>,
    /// k and ε of the column closure (`fluid.turbulence = "k_epsilon"`), the whole column on
    /// every rank; None under the other closures and before the first step.
    pub turbulence_column: Option<KEpsilonColumn>,
    solver: PressureSolver,
    tendency: [Vec<f64>; 3],
    previous_tendency: [Vec<f64>; 3],
    previous_dt: Option<f64>,
    diffusivity: Vec<f64>,
    vertical_scratch: momentum::VerticalScratch,
    rhs: Vec<f64>,
    correction: Vec<f64>,
}

impl FluidModel {
    /// A fluid at rest with uniform porosity 1.
    pub fn new(grid: Grid, parameters: FluidParameters) -> FluidModel {
        let len = grid.len();
        let cells = grid.cell_count();
        let zeros = || vec![0.0; len];
        let solver = PressureSolver::new(&grid, parameters.solver, parameters.pressure_tolerance);
        let mut model = FluidModel {
            velocity: [zeros(), zeros(), zeros()],
            pressure: zeros(),
            porosity: vec![1.0; len],
            porosity_face: [zeros(), zeros(), zeros()],
            porosity_rate: vec![0.0; cells],
            eddy_viscosity: zeros(),
            time: 0.0,
            steps: 0,
            last_solve: SolveReport::default(),
            exchange: None,
            turbulence_column: None,
            solver,
            tendency: [zeros(), zeros(), zeros()],
            previous_tendency: [zeros(), zeros(), zeros()],
            previous_dt: None,
            diffusivity: zeros(),
            vertical_scratch: momentum::VerticalScratch::default(),
            rhs: vec![0.0; cells],
            correction: zeros(),
            grid,
            slabs: None,
            parameters,
        };
        model.set_porosity(|_, _, _| 1.0);
        model
    }

    /// Set the porosity from a function of the cell-centre position (m) and rebuild the
    /// pressure solver's coefficients (on the whole grid).
    pub fn set_porosity(&mut self, eps: impl Fn(f64, f64, f64) -> f64) {
        assert!(
            self.slabs.is_none(),
            "the porosity is set on the whole grid"
        );
        let grid = &self.grid;
        for k in 1..=grid.n[2] {
            for j in 1..=grid.n[1] {
                for i in 1..=grid.n[0] {
                    self.porosity[grid.idx(i, j, k)] =
                        eps(grid.centre(0, i), grid.centre(1, j), grid.centre(2, k));
                }
            }
        }
        fill_ghosts(grid, &mut self.porosity, FieldKind::Scalar);
        self.porosity_face = face_porosity(grid, &self.porosity);
        self.solver
            .update_porosity(grid, &self.porosity, &self.porosity_face, Ranks::One);
    }

    /// Replace the porosity by `cell` (padded, ghosts filled) and `face` (padded), with the rate
    /// d(eps)/dt `rate` (compact), keeping the fluid momentum `eps u` of every face unknown.
    /// Every rank calls it together when the fluid is on slabs.
    pub fn update_porosity(
        &mut self,
        cell: &[f64],
        face: &[Vec<f64>; 3],
        rate: &[f64],
        comm: &dyn Communicator,
    ) {
        let grid = &self.grid;
        let ranks = Ranks::of(&self.slabs, comm);
        for (axis, new) in face.iter().enumerate() {
            let old = &self.porosity_face[axis];
            update_unknown_faces(grid, axis, &mut self.velocity[axis], |n, value| {
                *value *= old[n] / new[n];
            });
            ranks.fill(grid, &mut self.velocity[axis], FieldKind::Velocity(axis));
            self.porosity_face[axis].copy_from_slice(new);
        }
        self.porosity.copy_from_slice(cell);
        self.porosity_rate.copy_from_slice(rate);
        self.solver
            .update_porosity(grid, &self.porosity, &self.porosity_face, ranks);
    }

    /// Set every velocity component from a function of the face position (m) and fill ghosts
    /// (on the whole grid).
    pub fn set_velocity(
        &mut self,
        velocity: impl Fn(usize, [f64; 3]) -> f64,
    ) -> Result<(), SolveFailure> {
        assert!(
            self.slabs.is_none(),
            "the velocity is set on the whole grid"
        );
        let grid = self.grid.clone();
        for (component, field) in self.velocity.iter_mut().enumerate() {
            for k in 1..=grid.n[2] {
                for j in 1..=grid.n[1] {
                    for i in 1..=grid.n[0] {
                        let mut position =
                            [grid.centre(0, i), grid.centre(1, j), grid.centre(2, k)];
                        position[component] += 0.5 * grid.h[component];
                        field[grid.idx(i, j, k)] = velocity(component, position);
                    }
                }
            }
            fill_ghosts(&grid, field, FieldKind::Velocity(component));
        }
        self.project_initial_field()
    }

    /// Make an initial velocity field discretely divergence free (a projection with dt = 1 s).
    fn project_initial_field(&mut self) -> Result<(), SolveFailure> {
        self.compute_divergence_rhs(1.0);
        self.solve_pressure_correction(Ranks::One)?;
        self.correct_velocity(1.0, Ranks::One);
        self.correction.iter_mut().for_each(|value| *value = 0.0);
        Ok(())
    }

    /// Advance by `dt` (s) with the body-force acceleration `acceleration` (m/s^2) along x,
    /// evaluated by the caller at mid-step.
    pub fn step(&mut self, dt: f64, acceleration: f64) -> Result<(), SolveFailure> {
        self.step_on(dt, acceleration, &SingleProcess)
    }

    /// [`FluidModel::step`] on every rank together when the fluid is on slabs.
    pub fn step_on(
        &mut self,
        dt: f64,
        acceleration: f64,
        comm: &dyn Communicator,
    ) -> Result<(), SolveFailure> {
        let slabs = self.slabs.take();
        let result = self.step_with(dt, acceleration, Ranks::of(&slabs, comm));
        self.slabs = slabs;
        result
    }

    fn step_with(&mut self, dt: f64, acceleration: f64, ranks: Ranks) -> Result<(), SolveFailure> {
        if self.parameters.turbulence == Turbulence::KEpsilon {
            self.update_turbulence_column(dt, &ranks);
            ranks.fill(&self.grid, &mut self.eddy_viscosity, FieldKind::Scalar);
        }
        let grid = &self.grid;
        let nu = self.parameters.kinematic_viscosity();
        if !matches!(
            self.parameters.turbulence,
            Turbulence::None | Turbulence::KEpsilon
        ) {
            turbulence::update_eddy_viscosity(
                grid,
                (
                    self.parameters.turbulence,
                    &self.parameters.turbulence_constants,
                ),
                &self.velocity,
                &self.porosity,
                &mut self.eddy_viscosity,
            );
            ranks.fill(grid, &mut self.eddy_viscosity, FieldKind::Scalar);
        }
        let plane = grid.plane_len();
        self.diffusivity
            .par_chunks_mut(plane)
            .zip(
                self.porosity
                    .par_chunks(plane)
                    .zip(self.eddy_viscosity.par_chunks(plane)),
            )
            .with_min_len(grid.min_len(1))
            .for_each(|(d, (eps, nu_t))| {
                for (d, (eps, nu_t)) in d.iter_mut().zip(eps.iter().zip(nu_t)) {
                    *d = eps * (nu + nu_t);
                }
            });
        let [tx, ty, tz] = &mut self.tendency;
        let (velocity, eps_face) = (&self.velocity, &self.porosity_face);
        let implicit = self.parameters.vertical_diffusion == VerticalDiffusion::Implicit;
        let vertical_stress = if implicit { 0.0 } else { 1.0 };
        let diffusivity = &self.diffusivity;
        momentum::tendency::<0>(grid, velocity, eps_face, diffusivity, vertical_stress, tx);
        momentum::tendency::<1>(grid, velocity, eps_face, diffusivity, vertical_stress, ty);
        momentum::tendency::<2>(grid, velocity, eps_face, diffusivity, vertical_stress, tz);
        let (current, previous) = match self.previous_dt {
            Some(previous_dt) => {
                let ratio = dt / previous_dt;
                (1.0 + 0.5 * ratio, -0.5 * ratio)
            }
            None => (1.0, 0.0),
        };
        let density = self.parameters.density;
        for axis in 0..3 {
            let body_force = if axis == 0 { acceleration } else { 0.0 };
            self.predict(axis, dt, current, previous, body_force, density);
        }
        if implicit {
            self.diffuse_vertically(dt);
        }
        self.fill_velocity(ranks);
        std::mem::swap(&mut self.tendency, &mut self.previous_tendency);
        self.previous_dt = Some(dt);
        self.compute_divergence_rhs(dt);
        let result = self.solve_pressure_correction(ranks);
        self.correct_velocity(dt, ranks);
        let plane = self.grid.plane_len();
        let nz = self.grid.n[2];
        self.pressure
            .par_chunks_mut(plane)
            .zip(self.correction.par_chunks(plane))
            .with_min_len(self.grid.min_len(1))
            .enumerate()
            .filter(|(k, _)| *k >= 1 && *k <= nz)
            .for_each(|(_, (p, phi))| p.iter_mut().zip(phi).for_each(|(p, phi)| *p += phi));
        ranks.fill(&self.grid, &mut self.pressure, FieldKind::Pressure);
        self.time += dt;
        self.steps += 1;
        result
    }

    /// The plane means of u, v, eps and the drag coefficient K (x faces) of every layer over
    /// the whole grid (every rank together), in that order, each `grid.n[2]` long.
    fn column_means(&self, ranks: &Ranks) -> Vec<f64> {
        let grid = &self.grid;
        let layers = grid.n[2];
        let mut sums = vec![0.0; 4 * layers];
        for k in 1..=layers {
            for j in 1..=grid.n[1] {
                for i in 1..=grid.n[0] {
                    let n = grid.idx(i, j, k);
                    sums[k - 1] += self.velocity[0][n];
                    sums[layers + k - 1] += self.velocity[1][n];
                    sums[2 * layers + k - 1] += self.porosity[n];
                    if let Some(exchange) = &self.exchange {
                        sums[3 * layers + k - 1] += exchange.coefficient[0][n];
                    }
                }
            }
        }
        ranks.sum_all(&mut sums);
        let whole = ranks.whole_grid(grid);
        let cells_per_layer = (whole.n[0] * whole.n[1]) as f64;
        sums.iter().map(|sum| sum / cells_per_layer).collect()
    }

    /// The column's mean flow and grains (`ColumnInputs`) over the whole grid (every rank
    /// together).
    fn column_inputs(&self, ranks: &Ranks) -> ColumnInputs {
        let grid = &self.grid;
        let layers = grid.n[2];
        let whole = ranks.whole_grid(grid);
        let mut means = self.column_means(ranks);
        let drag = means.split_off(3 * layers);
        let porosity = means.split_off(2 * layers);
        let v = means.split_off(layers);
        let density = self.parameters.density;
        let drag_rate = drag
            .iter()
            .zip(&porosity)
            .map(|(coefficient, eps)| coefficient / (density * eps.max(1e-6)))
            .collect();
        ColumnInputs {
            dz: grid.h[2],
            viscosity: self.parameters.kinematic_viscosity(),
            velocity: [means, v],
            solid_fraction: porosity.iter().map(|eps| 1.0 - eps).collect(),
            porosity,
            drag_rate,
            grains: self.parameters.turbulence_constants.grains,
            wall_below: match whole.faces[4] {
                BoundaryKind::NoSlip { wall_velocity } => {
                    Some([wall_velocity[0], wall_velocity[1]])
                }
                _ => None,
            },
        }
    }

    /// The terms of the k–ε column's k equation in every layer at the present state, from this
    /// fluid's own cells (the whole column of a single process) and the drag of its last step;
    /// None under the other closures and before the column's first step.
    pub fn turbulence_budget(&self) -> Option<KBudget> {
        let column = self.turbulence_column.as_ref()?;
        let inputs = self.column_inputs(&Ranks::One);
        Some(column.budget(&inputs.flow(), &KEpsilonConstants::STANDARD))
    }

    /// Advance the k–ε column over `dt` (s) from the plane averages of the whole grid (every rank
    /// together) and set `nu_t` of every cell of a layer to the layer's value. The first step
    /// starts the column in equilibrium with the mixing length (`KEpsilonColumn::equilibrium`).
    fn update_turbulence_column(&mut self, dt: f64, ranks: &Ranks) {
        let grid = &self.grid;
        let layers = grid.n[2];
        let inputs = self.column_inputs(ranks);
        let flow = inputs.flow();
        let constants = &KEpsilonConstants::STANDARD;
        let column = self.turbulence_column.get_or_insert_with(|| {
            let shear = turbulence::column_gradient(&inputs.velocity[0], grid.h[2]);
            let mixing = turbulence::column_eddy_viscosities(
                &inputs.porosity,
                &shear,
                grid.h[2],
                &self.parameters.turbulence_constants,
            );
            KEpsilonColumn::equilibrium(&mixing, &shear, flow.viscosity, constants)
        });
        let turbulence = &self.parameters.turbulence_constants;
        let bed = turbulence.bed_length_limit.then_some(BedLimit {
            wall_roughness: turbulence.bed_wall_roughness,
        });
        column.step(dt, &flow, constants, bed);
        // The explicit stresses of this step stay stable up to 1 / (4 dt sum 1/h^2) (see
        // `case::derived`): a transient beyond it is held there for the step. The automatic
        // step keeps 0.9 of that limit, so nu_t may still grow by a ninth per step where the
        // viscous limit sets the step, and the hold never binds in a settled flow.
        let inverse_h2 = self
            .parameters
            .vertical_diffusion
            .explicit_inverse_h2(grid.h, grid.varying_axes());
        let stable = 1.0 / (4.0 * dt * inverse_h2) - flow.viscosity;
        let nu_t: Vec<f64> = column
            .eddy_viscosity(constants)
            .into_iter()
            .map(|nu_t| nu_t.min(stable))
            .collect();
        let plane = grid.plane_len();
        self.eddy_viscosity
            .par_chunks_mut(plane)
            .enumerate()
            .filter(|(k, _)| *k >= 1 && *k <= layers)
            .for_each(|(k, values)| values.fill(nu_t[k - 1]));
    }

    /// u* on the unknown faces of component `axis`.
    fn predict(
        &mut self,
        axis: usize,
        dt: f64,
        current: f64,
        previous: f64,
        acceleration: f64,
        density: f64,
    ) {
        let grid = &self.grid;
        let stride = grid.stride[axis];
        let inv_h = 1.0 / grid.h[axis];
        let tendency = &self.tendency[axis];
        let previous_tendency = &self.previous_tendency[axis];
        let eps_face = &self.porosity_face[axis];
        let pressure = &self.pressure;
        let velocity = &mut self.velocity[axis];
        match &mut self.exchange {
            None => update_unknown_faces(grid, axis, velocity, |n, value| {
                let explicit =
                    (current * tendency[n] + previous * previous_tendency[n]) / eps_face[n];
                let pressure_gradient = (pressure[n + stride] - pressure[n]) * inv_h;
                *value += dt * (explicit - pressure_gradient / density + acceleration);
            }),
            Some(exchange) => {
                let (coefficient, source) = (&exchange.coefficient[axis], &exchange.source[axis]);
                update_unknown_faces(grid, axis, velocity, |n, value| {
                    let explicit =
                        (current * tendency[n] + previous * previous_tendency[n]) / eps_face[n];
                    let pressure_gradient = (pressure[n + stride] - pressure[n]) * inv_h;
                    let inertia = density * eps_face[n];
                    *value = (*value
                        + dt * (explicit - pressure_gradient / density
                            + acceleration
                            + source[n] / inertia))
                        / (1.0 + dt * coefficient[n] / inertia);
                });
                let velocity = &*velocity;
                update_unknown_faces(grid, axis, &mut exchange.applied[axis], |n, value| {
                    *value = source[n] - coefficient[n] * velocity[n];
                });
            }
        }
    }

    /// The vertical stresses of the three components by backward Euler over `dt` (s), from the
    /// predictor u* ([`momentum::diffuse_vertically`]), and the drag the step applied
    /// (`S - K u`) at the new velocity.
    fn diffuse_vertically(&mut self, dt: f64) {
        let grid = &self.grid;
        let density = self.parameters.density;
        for axis in 0..3 {
            let drag = self
                .exchange
                .as_ref()
                .map(|exchange| (exchange.coefficient[axis].as_slice(), density));
            let (velocity, eps_face) = (&mut self.velocity[axis], &self.porosity_face[axis]);
            let (diffusivity, scratch) = (&self.diffusivity, &mut self.vertical_scratch);
            momentum::diffuse_vertically(
                grid,
                (axis, velocity),
                eps_face,
                diffusivity,
                drag,
                dt,
                scratch,
            );
            if let Some(exchange) = &mut self.exchange {
                let (coefficient, source) = (&exchange.coefficient[axis], &exchange.source[axis]);
                let velocity = &self.velocity[axis];
                update_unknown_faces(grid, axis, &mut exchange.applied[axis], |n, value| {
                    *value = source[n] - coefficient[n] * velocity[n];
                });
            }
        }
    }

    /// Fill the ghosts of the three velocity components (one message per neighbour on slabs).
    fn fill_velocity(&mut self, ranks: Ranks) {
        let [u, v, w] = &mut self.velocity;
        ranks.fill_all(
            &self.grid,
            &mut [
                (u, FieldKind::Velocity(0)),
                (v, FieldKind::Velocity(1)),
                (w, FieldKind::Velocity(2)),
            ],
        );
    }

    /// rhs = (rho/dt) [ div(eps u) + d(eps)/dt ] (compact).
    fn compute_divergence_rhs(&mut self, dt: f64) {
        let scale = self.parameters.density / dt;
        let grid = &self.grid;
        let velocity = &self.velocity;
        let eps_face = &self.porosity_face;
        let rate = &self.porosity_rate;
        let [nx, ny, _] = grid.n;
        self.rhs
            .par_chunks_mut(nx * ny)
            .with_min_len(grid.min_len(1))
            .enumerate()
            .for_each(|(k0, plane)| {
                for j in 1..=ny {
                    for i in 1..=nx {
                        let n = grid.idx(i, j, k0 + 1);
                        let c = (i - 1) + nx * (j - 1);
                        let divergence = divergence_at(grid, velocity, eps_face, n);
                        plane[c] = scale * (divergence + rate[c + k0 * nx * ny]);
                    }
                }
            });
    }

    fn solve_pressure_correction(&mut self, ranks: Ranks) -> Result<(), SolveFailure> {
        let report = self.solver.solve(
            &self.grid,
            &self.porosity_face,
            &self.rhs,
            &mut self.correction,
            ranks,
        )?;
        ranks.fill(&self.grid, &mut self.correction, FieldKind::Pressure);
        self.last_solve = report;
        Ok(())
    }

    /// u -= (dt/rho) grad phi on the unknown faces; refill ghosts.
    fn correct_velocity(&mut self, dt: f64, ranks: Ranks) {
        let scale = dt / self.parameters.density;
        let grid = &self.grid;
        for axis in 0..3 {
            let stride = grid.stride[axis];
            let inv_h = 1.0 / grid.h[axis];
            let phi = &self.correction;
            update_unknown_faces(grid, axis, &mut self.velocity[axis], |n, value| {
                *value -= scale * (phi[n + stride] - phi[n]) * inv_h;
            });
        }
        self.fill_velocity(ranks);
    }
}

/// Apply `update(padded index, value)` to every face unknown of velocity component `axis`.
fn update_unknown_faces(
    grid: &Grid,
    axis: usize,
    field: &mut [f64],
    update: impl Fn(usize, &mut f64) + Sync,
) {
    let ranges = grid.unknown_ranges(axis);
    let plane = grid.plane_len();
    field
        .par_chunks_mut(plane)
        .with_min_len(grid.min_len(1))
        .enumerate()
        .filter(|(k, _)| *k >= ranges[2].0 && *k <= ranges[2].1)
        .for_each(|(k, values)| {
            for j in ranges[1].0..=ranges[1].1 {
                for i in ranges[0].0..=ranges[0].1 {
                    let n = grid.idx(i, j, k);
                    update(n, &mut values[n - k * plane]);
                }
            }
        });
}

/// div(eps u) at the centre of padded cell n (1/s).
fn divergence_at(grid: &Grid, velocity: &[Vec<f64>; 3], eps_face: &[Vec<f64>; 3], n: usize) -> f64 {
    let mut divergence = 0.0;
    for d in 0..3 {
        let s = grid.stride[d];
        divergence +=
            (eps_face[d][n] * velocity[d][n] - eps_face[d][n - s] * velocity[d][n - s]) / grid.h[d];
    }
    divergence
}

/// The owned inputs of a [`ColumnFlow`]: the plane means of one step.
struct ColumnInputs {
    dz: f64,
    viscosity: f64,
    velocity: [Vec<f64>; 2],
    porosity: Vec<f64>,
    solid_fraction: Vec<f64>,
    drag_rate: Vec<f64>,
    grains: Option<GrainProperties>,
    wall_below: Option<[f64; 2]>,
}

impl ColumnInputs {
    fn flow(&self) -> ColumnFlow<'_> {
        ColumnFlow {
            dz: self.dz,
            viscosity: self.viscosity,
            velocity: [&self.velocity[0], &self.velocity[1]],
            solid_fraction: &self.solid_fraction,
            drag_rate: &self.drag_rate,
            grains: self.grains,
            wall_below: self.wall_below,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fluid::pressure::SolverChoice;
    use crate::fluid::turbulence::TurbulenceConstants;

    /// A fluid of 1000 kg/m^3 and 1 Pa s (nu = 1e-3 m^2/s) without turbulence, its pressure
    /// solved to 1e-12, under `vertical_diffusion`.
    fn viscous_parameters(vertical_diffusion: VerticalDiffusion) -> FluidParameters {
        FluidParameters {
            density: 1000.0,
            viscosity: 1.0,
            turbulence: Turbulence::None,
            turbulence_constants: TurbulenceConstants::STANDARD,
            solver: SolverChoice::Auto,
            pressure_tolerance: 1e-12,
            vertical_diffusion,
        }
    }

    /// With the vertical stresses stepped implicitly, one step's change of the fluid's x
    /// momentum between free-slip walls is the drag it applied, `S - K u` at the solved
    /// velocity, to round-off: the tridiagonal's fluxes telescope and its drag term is the
    /// same `K u` the exchange books. A sheared flow of nu = 1e-3 m^2/s on layers of 1 mm under
    /// steps of 1 ms (nu dt / dz^2 = 1) with a drag of K = 2e4 kg m^-3 s^-1 towards 0.3 m/s in
    /// the lower half: a drag booked at the predictor's velocity instead misses by 2.5 % of it
    /// (tried 2026-12-25).
    #[test]
    fn an_implicit_vertical_step_books_the_drag_it_applied() {
        let faces = [
            BoundaryKind::Periodic,
            BoundaryKind::Periodic,
            BoundaryKind::Periodic,
            BoundaryKind::Periodic,
            BoundaryKind::FreeSlip,
            BoundaryKind::FreeSlip,
        ];
        let (height, layers) = (0.016, 16);
        let grid = Grid::new([0.002, 0.002, height], [2, 2, layers], faces);
        let mut model = FluidModel::new(grid, viscous_parameters(VerticalDiffusion::Implicit));
        model.set_porosity(|_, _, z| 0.45 + 0.5 * z / height);
        model
            .set_velocity(|axis, position| {
                let shape = (std::f64::consts::PI * position[2] / height).cos();
                if axis == 0 { 0.5 + 0.4 * shape } else { 0.0 }
            })
            .unwrap();
        let mut exchange = Exchange::zero(&model.grid);
        for (n, (coefficient, source)) in exchange.coefficient[0]
            .iter_mut()
            .zip(&mut exchange.source[0])
            .enumerate()
        {
            let k = n / model.grid.plane_len();
            if (1..=layers / 2).contains(&k) {
                (*coefficient, *source) = (2e4, 2e4 * 0.3);
            }
        }
        model.exchange = Some(exchange);
        let momentum = |model: &FluidModel| {
            let grid = &model.grid;
            let mut sum = 0.0;
            for k in 1..=grid.n[2] {
                for j in 1..=grid.n[1] {
                    for i in 1..=grid.n[0] {
                        let n = grid.idx(i, j, k);
                        sum += model.porosity_face[0][n] * model.velocity[0][n];
                    }
                }
            }
            sum * model.parameters.density * grid.cell_volume()
        };
        let before = momentum(&model);
        let dt = 1e-3;
        model.step(dt, 0.0).unwrap();
        let grid = &model.grid;
        let exchange = model.exchange.as_ref().unwrap();
        let mut applied = 0.0;
        for k in 1..=grid.n[2] {
            for j in 1..=grid.n[1] {
                for i in 1..=grid.n[0] {
                    applied += exchange.applied[0][grid.idx(i, j, k)];
                }
            }
        }
        let booked = dt * applied * grid.cell_volume();
        let change = momentum(&model) - before;
        println!("change {change:.6e}, booked {booked:.6e} kg m/s");
        assert!(
            (change - booked).abs() < 1e-12 * booked.abs(),
            "momentum change {change:e} against the drag booked {booked:e}"
        );
    }

    /// A velocity across x alternating along x on a grid of two cells periodic in x (+-0.1
    /// m/s, uniform along the other axes, so divergence free and without advection) is the
    /// explicit stresses' fastest mode: its rate is 4 nu / h_x^2, and an axis of one cell
    /// between periodic or free-slip faces adds nothing. Under Adams–Bashforth it decays at 0.9
    /// of the viscous limit that counts x alone (the step the automatic rule takes there,
    /// amplification 0.87 per step) and grows at 1.1 of it (1.13 per step), so that limit is the
    /// scheme's own; a sum over every axis would have halved the step or less. Two layouts: a
    /// column run's (y one periodic cell, z four layers between free-slip walls stepped
    /// implicitly, the mode in v) and a slice's (y one cell between free-slip walls, z one
    /// periodic cell stepped explicitly, the mode in w).
    #[test]
    fn the_viscous_limit_counts_only_the_axes_along_which_the_flow_varies() {
        use BoundaryKind::{FreeSlip, Periodic};
        let column = [Periodic, Periodic, Periodic, Periodic, FreeSlip, FreeSlip];
        assert_viscous_limit_of_x_alone(column, 4, VerticalDiffusion::Implicit, 1);
        let slice = [Periodic, Periodic, FreeSlip, FreeSlip, Periodic, Periodic];
        assert_viscous_limit_of_x_alone(slice, 1, VerticalDiffusion::Explicit, 2);
    }

    /// The mode of the test above in velocity `component` on a 2 x 1 x `layers` grid of cubes
    /// of 1 mm with `faces`.
    fn assert_viscous_limit_of_x_alone(
        faces: [BoundaryKind; 6],
        layers: usize,
        vertical_diffusion: VerticalDiffusion,
        component: usize,
    ) {
        let h = 1e-3;
        let grid = Grid::new([2.0 * h, h, layers as f64 * h], [2, 1, layers], faces);
        assert_eq!(grid.varying_axes(), [true, false, layers > 1]);
        let parameters = viscous_parameters(vertical_diffusion);
        let nu = parameters.kinematic_viscosity();
        let inverse_h2 = vertical_diffusion.explicit_inverse_h2(grid.h, grid.varying_axes());
        assert!((inverse_h2 - 1.0 / (h * h)).abs() < 1e-9 / (h * h));
        let limit = 1.0 / (4.0 * nu * inverse_h2);
        let amplitude_after = |fraction: f64| {
            let mut model = FluidModel::new(grid.clone(), parameters.clone());
            model
                .set_velocity(|axis, position| {
                    let sign = if position[0] < h { 1.0 } else { -1.0 };
                    if axis == component { 0.1 * sign } else { 0.0 }
                })
                .unwrap();
            for _ in 0..100 {
                model.step(fraction * limit, 0.0).unwrap();
            }
            let grid = &model.grid;
            (1..=grid.n[2])
                .flat_map(|k| (1..=grid.n[0]).map(move |i| (i, k)))
                .map(|(i, k)| model.velocity[component][grid.idx(i, 1, k)].abs())
                .fold(0.0, f64::max)
        };
        let below = amplitude_after(0.9);
        let above = amplitude_after(1.1);
        println!(
            "{faces:?}: after 100 steps {below:.3e} m/s at 0.9 of the limit, {above:.3e} at 1.1"
        );
        assert!(below < 1e-3, "{faces:?}: decays below the limit: {below}");
        assert!(above > 10.0, "{faces:?}: grows beyond it: {above}");
    }

    /// Each limit binds where it is the smallest: water (nu = 1e-6 m^2/s) in cells of 1 mm,
    /// whose viscous limit is 0.9 / (4 nu 3 / h^2) = 0.075 s.
    #[test]
    fn the_automatic_step_is_the_smallest_limit() {
        let (h, nu) = ([1e-3; 3], 1e-6);
        let inverse_h2 = VerticalDiffusion::Explicit.explicit_inverse_h2(h, [true; 3]);
        let (dt, limit) = automatic_step(0.5, 100.0, nu, inverse_h2, 1.0);
        assert_eq!((dt, limit), (0.005, StepLimit::Advective));
        let (dt, limit) = automatic_step(0.5, 1.0, nu, inverse_h2, 1.0);
        assert!((dt - 0.075).abs() < 1e-15 && limit == StepLimit::Viscous);
        assert_eq!(
            automatic_step(0.5, 0.0, nu, inverse_h2, 0.01),
            (0.01, StepLimit::MaxDt)
        );
        // Stepped implicitly in z the vertical side leaves the limit: 0.9 / (4 nu 2 / h^2).
        let implicit = VerticalDiffusion::Implicit.explicit_inverse_h2(h, [true; 3]);
        let (dt, limit) = automatic_step(0.5, 1.0, nu, implicit, 1.0);
        assert!((dt - 0.1125).abs() < 1e-15 && limit == StepLimit::Viscous);
    }
}
