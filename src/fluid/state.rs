//! The fluid's evolving state (`FluidState`, what a checkpoint keeps of it) and its moves
//! between one whole grid and the ranks' slabs of it.

use serde::{Deserialize, Serialize};

use super::k_epsilon::KEpsilonColumn;
use super::pressure::SolveReport;
use super::slab::{self, FluidSlabs, Ranks};
use super::{Exchange, FluidModel};
use crate::communicator::{Communicator, SingleProcess};
use crate::grid::Grid;

/// Everything of a [`FluidModel`] that evolves in time: with the grid and parameters (from the
/// case) it continues the run bit for bit (see `output::checkpoint`).
#[derive(Clone, Serialize, Deserialize)]
pub struct FluidState {
    velocity: [Vec<f64>; 3],
    pressure: Vec<f64>,
    porosity: Vec<f64>,
    porosity_face: [Vec<f64>; 3],
    porosity_rate: Vec<f64>,
    eddy_viscosity: Vec<f64>,
    time: f64,
    steps: u64,
    last_solve: SolveReport,
    exchange: Option<Exchange>,
    previous_tendency: [Vec<f64>; 3],
    previous_dt: Option<f64>,
    correction: Vec<f64>,
    turbulence_column: Option<KEpsilonColumn>,
}

impl FluidState {
    /// Simulated time of the state (s).
    pub fn time(&self) -> f64 {
        self.time
    }

    /// The padded fields of the state, in a fixed order.
    fn padded_fields_mut(&mut self) -> Vec<&mut Vec<f64>> {
        let mut fields: Vec<&mut Vec<f64>> = Vec::new();
        fields.extend(&mut self.velocity);
        fields.push(&mut self.pressure);
        fields.push(&mut self.porosity);
        fields.extend(&mut self.porosity_face);
        fields.push(&mut self.eddy_viscosity);
        fields.extend(&mut self.previous_tendency);
        fields.push(&mut self.correction);
        if let Some(exchange) = &mut self.exchange {
            fields.extend(&mut exchange.coefficient);
            fields.extend(&mut exchange.source);
            fields.extend(&mut exchange.applied);
        }
        fields
    }
}

impl FluidModel {
    /// A copy of the evolving state.
    pub fn state(&self) -> FluidState {
        FluidState {
            velocity: self.velocity.clone(),
            pressure: self.pressure.clone(),
            porosity: self.porosity.clone(),
            porosity_face: self.porosity_face.clone(),
            porosity_rate: self.porosity_rate.clone(),
            eddy_viscosity: self.eddy_viscosity.clone(),
            time: self.time,
            steps: self.steps,
            last_solve: self.last_solve,
            exchange: self.exchange.clone(),
            previous_tendency: self.previous_tendency.clone(),
            previous_dt: self.previous_dt,
            correction: self.correction.clone(),
            turbulence_column: self.turbulence_column.clone(),
        }
    }

    /// Continue from `state` (taken from a model on the same grid); an error names what does
    /// not fit.
    pub fn restore(&mut self, state: FluidState) -> Result<(), String> {
        self.restore_on(state, &SingleProcess)
    }

    /// [`FluidModel::restore`] on every rank together, each with the state of its own slab.
    pub fn restore_on(&mut self, state: FluidState, comm: &dyn Communicator) -> Result<(), String> {
        let (len, cells) = (self.grid.len(), self.grid.cell_count());
        let fits = state.velocity.iter().all(|v| v.len() == len)
            && state.porosity_face.iter().all(|v| v.len() == len)
            && state.previous_tendency.iter().all(|v| v.len() == len)
            && [
                &state.pressure,
                &state.porosity,
                &state.eddy_viscosity,
                &state.correction,
            ]
            .iter()
            .all(|v| v.len() == len)
            && state.porosity_rate.len() == cells
            && state
                .turbulence_column
                .as_ref()
                .is_none_or(|column| column.k.len() == self.grid.n[2]);
        if !fits {
            return Err(format!(
                "the fluid state does not fit the grid of {cells} cells"
            ));
        }
        self.velocity = state.velocity;
        self.pressure = state.pressure;
        self.porosity = state.porosity;
        self.porosity_face = state.porosity_face;
        self.porosity_rate = state.porosity_rate;
        self.eddy_viscosity = state.eddy_viscosity;
        self.time = state.time;
        self.steps = state.steps;
        self.last_solve = state.last_solve;
        self.exchange = state.exchange;
        self.previous_tendency = state.previous_tendency;
        self.previous_dt = state.previous_dt;
        self.correction = state.correction;
        self.turbulence_column = state.turbulence_column;
        self.solver.update_porosity(
            &self.grid,
            &self.porosity,
            &self.porosity_face,
            Ranks::of(&self.slabs, comm),
        );
        Ok(())
    }

    /// The whole grid, of which `grid` is this rank's slab on slabs.
    pub fn whole_grid(&self) -> &Grid {
        self.slabs.as_ref().map_or(&self.grid, |slabs| &slabs.whole)
    }

    /// Cells of the whole grid (of every rank's slab together).
    pub fn whole_cells(&self) -> usize {
        self.whole_grid().cell_count()
    }

    /// Turn plane averages over this rank's slab into plane averages over the whole grid (the
    /// slabs' averages weighted by their cells, summed in rank order); every rank calls it
    /// together. Nothing to do for a whole fluid.
    pub fn whole_plane_averages(&self, averages: &mut [f64], comm: &dyn Communicator) {
        let Some(slabs) = &self.slabs else {
            return;
        };
        let share = self.grid.n[0] as f64 / slabs.whole.n[0] as f64;
        averages.iter_mut().for_each(|average| *average *= share);
        comm.sum(averages);
    }

    /// This rank's slab of the whole model `self`, which every rank holds alike: the fluid cut
    /// along x into `comm.size()` slabs (`fluid::slab`), to be stepped with
    /// [`FluidModel::step_on`] by every rank together. An error when there are fewer cells along
    /// x than ranks.
    pub fn slab_on(&self, comm: &dyn Communicator) -> Result<FluidModel, String> {
        assert!(self.slabs.is_none(), "a slab is cut from the whole fluid");
        let slabs = FluidSlabs::new(&self.grid, comm.size(), comm.rank())?;
        let mut state = self.state();
        for field in state.padded_fields_mut() {
            *field = slabs.cut_padded(field);
        }
        state.porosity_rate = slabs.cut_compact(&state.porosity_rate);
        let mut model = FluidModel::new(slabs.grid(), self.parameters.clone());
        model.slabs = Some(slabs);
        model.restore_on(state, comm)?;
        Ok(model)
    }

    /// The whole model on rank 0, put together from every rank's slab (every rank calls it;
    /// None on the others). A whole model returns a copy of itself.
    pub fn gather_on(&self, comm: &dyn Communicator) -> Option<FluidModel> {
        let whole_copy = || {
            let mut whole = FluidModel::new(self.grid.clone(), self.parameters.clone());
            whole
                .restore(self.state())
                .expect("a state fits its own grid");
            whole
        };
        let Some(slabs) = &self.slabs else {
            return Some(whole_copy());
        };
        let mut state = self.state();
        let mut message: Vec<f64> = Vec::new();
        for field in state.padded_fields_mut() {
            message.extend_from_slice(field);
        }
        message.extend_from_slice(&state.porosity_rate);
        let parts = slab::gather_to_first(&message, comm)?;
        let [_, ny, nz] = self.grid.n;
        let mut offsets: Vec<usize> = vec![0; parts.len()];
        let mut whole_state = state.clone();
        for field in whole_state.padded_fields_mut() {
            let pieces: Vec<&[f64]> = (0..parts.len())
                .map(|rank| {
                    let len = slabs.slab_grid(rank).len();
                    let piece = &parts[rank][offsets[rank]..offsets[rank] + len];
                    offsets[rank] += len;
                    piece
                })
                .collect();
            *field = slabs.assemble_padded(&pieces);
        }
        let pieces: Vec<&[f64]> = (0..parts.len())
            .map(|rank| &parts[rank][offsets[rank]..])
            .collect();
        debug_assert!(
            (0..parts.len()).all(|r| pieces[r].len() == slabs.slab_grid(r).n[0] * ny * nz)
        );
        whole_state.porosity_rate = slabs.assemble_compact(&pieces);
        let mut whole = FluidModel::new(slabs.whole.clone(), self.parameters.clone());
        whole
            .restore(whole_state)
            .expect("the gathered state fits the whole grid");
        Some(whole)
    }
}
