//! Domain decomposition over processes (docs/parallel.md): the grains of a box split into
//! slabs along x (or y), one slab per rank, each rank with its own threads inside.
//!
//! - Each rank owns the grains whose centre lies in its slab at the last list build.
//! - **Ghosts**: a rank also holds copies of the other ranks' grains that lie within the list
//!   cut-off `2 R_max + skin` of its slab (measured with the box's minimum image, so the
//!   periodic wrap is the same mechanism as the halo). Their position, velocity and spin are
//!   refreshed after every drift, before the forces.
//! - **Pairs across a face** are evaluated on both ranks from the same inputs, bit for bit, and
//!   each rank keeps the force on its own grain ("newton off" in LAMMPS's terms): no forces
//!   travel back, and both ranks hold the same tangential history of the pair.
//! - **Migration**: at a list build, taken by all ranks together when the rebuild test fails on
//!   any of them or a grain lies a halo outside its slab, grains that left the slab move to
//!   their new owner with their whole state and the histories of their pairs, keyed by the
//!   pair of ids; then ghosts are chosen afresh.
//!
//! The ranks talk through a [`Communicator`](crate::communicator::Communicator).

pub mod decomposition;
pub mod dem;

pub use decomposition::Decomposition;
pub use dem::{DecomposedDem, Slabs};
