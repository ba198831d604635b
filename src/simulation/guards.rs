//! The guards of a run: a step that makes the fluid NaN, breaks the CFL limit, shoots a grain
//! out of the domain or lets two grains overlap too far stops the run with a diagnosis, and the
//! last good state, kept in memory, becomes its checkpoint.

use std::time::Instant;

use super::{RunError, SNAPSHOT_OVERHEAD, Simulation, agreed_flag};
use crate::communicator::Communicator;
use crate::coupling::{CENTRED_STABLE_RELAXATION_TIMES, PorosityRate};
use crate::particles::DeepestOverlap;

pub use crate::particles::checks::MAX_OVERLAP;

/// A cell of lower porosity holds a packed bed (-), for the overlap guard's account of the
/// fluid there: a random loose packing of spheres has about 0.45, a fluidised bed more.
pub const PACKED_POROSITY: f64 = 0.5;

impl Simulation {
    /// Stop on a non-finite state or an advective Courant number above 1.
    pub(super) fn guard(&self, rate: f64, dt: f64) -> Result<(), RunError> {
        if !rate.is_finite() {
            let (field, [i, j, k]) = self
                .model
                .fluid
                .first_non_finite()
                .unwrap_or(("velocity", [0, 0, 0]));
            return Err(RunError::Unstable(format!(
                "the fluid {field} became NaN or infinite at t = {:.6} s (step {}), first in cell \
                 [{i}, {j}, {k}] (1-based; x, y, z); likely cause: a step dt = {dt:.3e} s too \
                 large for the flow (reduce time.dt or time.cfl) or a NaN from the grains (see \
                 max_overlap in series.csv)",
                self.model.fluid.time, self.model.fluid.steps
            )));
        }
        if rate * dt > 1.0 {
            return Err(RunError::Unstable(format!(
                "advective Courant number {:.2} > 1 at t = {:.6} s (step {}, dt = {dt:.3e} s); \
                 use time.dt = \"auto\" or a smaller step",
                rate * dt,
                self.model.fluid.time,
                self.model.fluid.steps
            )));
        }
        Ok(())
    }

    /// The grains' guards after a step whose DEM sub-step was `h` (s): none may have left the
    /// domain or become NaN, and no two may overlap by more than the case's overlap limit
    /// ([`crate::case::dem::overlap_limit`]).
    pub(super) fn guard_particles(&self, h: f64) -> Result<(), RunError> {
        let Some(dem) = &self.model.dem else {
            return Ok(());
        };
        let open_top = self
            .model
            .coupling
            .as_ref()
            .map(|_| self.model.fluid.grid.size[2]);
        if let Some((index, position)) = dem.escaped_grain(open_top) {
            let velocity = dem.particles.velocity[index];
            let what = if position.iter().all(|x| x.is_finite()) {
                "left the domain"
            } else {
                "got a NaN or infinite position"
            };
            return Err(RunError::Unstable(format!(
                "grain {} {what} at t = {:.6} s: position [{:.4e}, {:.4e}, {:.4e}] m, \
                 velocity [{:.3e}, {:.3e}, {:.3e}] m/s; a grain shot out like this means the DEM \
                 step {h:.3e} s is too large for the contact law (contact time {:.3e} s; use \
                 time.dem_dt = \"auto\" or a smaller time.dem_fraction) or the contacts too soft \
                 (raise contact.normal_stiffness)",
                dem.particles.id[index],
                self.model.fluid.time,
                position[0],
                position[1],
                position[2],
                velocity[0],
                velocity[1],
                velocity[2],
                self.contact_time
            )));
        }
        let overlap = dem.statistics.max_relative_overlap;
        if !overlap.is_finite() || overlap > self.overlap_limit {
            let which = match dem.deepest_overlap() {
                Some(deepest) => describe_overlap(&deepest),
                None => "grains".to_string(),
            };
            let fluid = if self.model.coupling.is_some() {
                self.describe_packed_fluid()
            } else {
                String::new()
            };
            return Err(RunError::Unstable(format!(
                "{which} overlap by {:.1} % of their diameter at t = {:.6} s (limit {:.0} %): the \
                 contact is too soft for the load (raise contact.normal_stiffness or lower \
                 contact.target_overlap, or raise contact.impact_speed for an impact) or the DEM \
                 step {h:.3e} s too large for the contact time {:.3e} s (time.dem_dt, \
                 time.dem_fraction){fluid}",
                100.0 * overlap,
                self.model.fluid.time,
                100.0 * self.overlap_limit,
                self.contact_time
            )));
        }
        Ok(())
    }

    /// The fastest fluid in a packed cell (porosity below [`PACKED_POROSITY`]), in words; empty
    /// when no cell is packed. A packed bed's pore water moves with its grains, within the
    /// seepage speed, so water there far faster than the grains of the overlap points to an
    /// unstable coupling step rather than to the contacts. Where that cell's pore water relaxes
    /// to its grains faster than the case's porosity rate keeps stable (its drag relaxation
    /// time `rho eps / K`, [`crate::fluid::FluidModel::drag_relaxation_time`], against
    /// [`Simulation::describe_coupling_step`]'s bound), the words say so and name the fluid step
    /// and the settings that keep such a bed stable.
    fn describe_packed_fluid(&self) -> String {
        let fluid = &self.model.fluid;
        let grid = &fluid.grid;
        let mut fastest: Option<(f64, [f64; 3], usize, f64, usize)> = None;
        for k in 1..=grid.n[2] {
            for j in 1..=grid.n[1] {
                for i in 1..=grid.n[0] {
                    let n = grid.idx(i, j, k);
                    let porosity = fluid.porosity[n];
                    if porosity >= PACKED_POROSITY {
                        continue;
                    }
                    // Cell-centred velocity: the mean of each component's two faces.
                    let velocity: [f64; 3] = std::array::from_fn(|axis| {
                        let field = &fluid.velocity[axis];
                        0.5 * (field[n] + field[n - grid.stride[axis]])
                    });
                    let speed = velocity.iter().map(|u| u * u).sum::<f64>().sqrt();
                    if fastest.is_none_or(|(largest, ..)| speed > largest) {
                        fastest = Some((speed, velocity, k, porosity, n));
                    }
                }
            }
        }
        let Some((speed, [u, v, w], k, porosity, n)) = fastest else {
            return String::new();
        };
        let relaxation = match (fluid.drag_relaxation_time(n), self.model.previous_dt) {
            (Some(relaxation), Some(dt)) => self.describe_coupling_step(dt, relaxation),
            _ => String::new(),
        };
        format!(
            "; the fastest water in a packed cell (porosity below {PACKED_POROSITY}) moves at \
             {speed:.3} m/s (u, v, w = {u:.3}, {v:.3}, {w:.3} m/s) at z = {:.3e} m, porosity \
             {porosity:.3}: pore water far faster than the grains named points to an unstable \
             coupling step, not to the contacts{relaxation}",
            grid.z_centre(k)
        )
    }

    /// The fluid step `dt` (s) against the drag relaxation time `relaxation` (s) of the pore
    /// water found fast, in words, with the step (and the settings) that keep such a bed
    /// stable under the case's porosity rate; empty where the step is within that bound.
    fn describe_coupling_step(&self, dt: f64, relaxation: f64) -> String {
        let Some(coupling) = &self.model.coupling else {
            return String::new();
        };
        let ratio = dt / relaxation;
        let stable = coupling.parameters.porosity_rate.stable_relaxation_times();
        if ratio <= stable {
            return String::new();
        }
        let advice = match coupling.parameters.porosity_rate {
            PorosityRate::PreviousStep => {
                let added_mass = if coupling.parameters.added_mass > 0.0 {
                    " and switch the added mass off (coupling.added_mass = 0: on the pore \
                     water's acceleration, which grows as the step shrinks, it lets such a bed \
                     oscillate too)"
                } else {
                    ""
                };
                format!(
                    "the fluid takes d(eps)/dt one step late, which lets a packed bed's pore \
                     water oscillate (docs/theory.md §7): take the rate centred on the step \
                     (coupling.porosity_rate = \"centred\", whose automatic step keeps below \
                     {CENTRED_STABLE_RELAXATION_TIMES} of it), or hold the step below {stable} of \
                     it (time.max_dt = {:.1e}){added_mass}",
                    stable * relaxation
                )
            }
            PorosityRate::SameStep | PorosityRate::Centred => format!(
                "a packed crystal of fine sand stayed calm under this porosity rate to about \
                 twice {stable} of them (docs/theory.md §7): let the automatic step keep below \
                 {stable} of it (time.dt = \"auto\") or hold it there (time.max_dt = {:.1e})",
                stable * relaxation
            ),
        };
        format!(
            "; the fluid step {dt:.3e} s is {ratio:.1} times the drag relaxation time rho eps / \
             K = {relaxation:.3e} s of that pore water, and {advice}"
        )
    }

    /// Keep an in-memory copy of the state as the last good one, as often as costs at most
    /// [`SNAPSHOT_OVERHEAD`] of the wall time. On ranks every rank keeps its own part of the
    /// state, at the times rank 0 chooses.
    pub(super) fn keep_last_good_on(&mut self, comm: &dyn Communicator) {
        let due = self.checkpoints_enabled()
            && self
                .last_snapshot
                .is_none_or(|taken| taken.elapsed() >= self.snapshot_interval);
        if !(if comm.size() > 1 {
            agreed_flag(comm, due)
        } else {
            due
        }) {
            return;
        }
        let start = Instant::now();
        self.last_good = Some(Box::new(self.state()));
        self.last_good_slabs = self.model.slabs.clone();
        let cost = start.elapsed();
        self.snapshot_interval = cost.mul_f64(1.0 / SNAPSHOT_OVERHEAD);
        self.last_snapshot = Some(Instant::now());
    }

    /// The error of a run that stopped: with checkpoints on, the last good state is written
    /// (the current one for an output failure, whose state is fine) and the message says where.
    pub(super) fn fail(&mut self, error: RunError) -> RunError {
        if !self.checkpoints_enabled() {
            return error;
        }
        let state = match (&error, self.last_good.take()) {
            (RunError::Output(_), _) | (_, None) => self.state(),
            (_, Some(state)) => *state,
        };
        let time = state.time();
        let note = match self.write_state(&state) {
            Ok(path) => format!(
                "\nthe last good state (t = {time:.6} s) is checkpointed in {}: fix the cause and \
                 continue with `sheetflow run CASE --restart DIR` (time-step settings may change)",
                path.display()
            ),
            Err(write_error) => format!("\nno checkpoint could be written either: {write_error}"),
        };
        error.with_note(&note)
    }
}

impl RunError {
    /// The error with `note` (where its checkpoint went) added to its message; a failed
    /// pressure solve becomes an instability.
    pub(super) fn with_note(self, note: &str) -> RunError {
        match self {
            RunError::Pressure(failure) => {
                RunError::Unstable(format!("{}{note}", RunError::Pressure(failure)))
            }
            RunError::Unstable(message) => RunError::Unstable(format!("{message}{note}")),
            RunError::Output(message) => RunError::Output(format!("{message}{note}")),
            interrupted @ RunError::Interrupted { .. } => interrupted,
        }
    }
}

/// The two sides of the deepest contact, in words: ids, heights, speeds, which are fixed, and
/// the closing speed, so that a user tells an impact from a crushed packing.
fn describe_overlap(deepest: &DeepestOverlap) -> String {
    let side = |index: usize| {
        let fixed = if deepest.fixed[index] { ", fixed" } else { "" };
        format!(
            "z = {:.3e} m, speed {:.3} m/s{fixed}",
            deepest.heights[index], deepest.speeds[index]
        )
    };
    let second = match deepest.second {
        Some(id) => format!("grain {id} ({})", side(1)),
        None => format!("a wall (z = {:.3e} m)", deepest.heights[1]),
    };
    format!(
        "grain {} ({}) and {second}, closing at {:.3} m/s,",
        deepest.first,
        side(0),
        deepest.closing_speed
    )
}
