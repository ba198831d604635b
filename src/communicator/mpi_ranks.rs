//! Ranks as MPI processes (cargo feature `mpi`, the `mpi` crate over the system's MPI
//! library; `scripts/install-mpi.sh` installs OpenMPI and libclang on Debian and Ubuntu).
//! Only the main thread of a rank calls MPI (`MPI_THREAD_FUNNELED`); rayon's threads work
//! inside the rank.

use mpi::datatype::PartitionMut;
use mpi::environment::Universe;
use mpi::topology::Communicator as _;
use mpi::topology::SimpleCommunicator;
use mpi::traits::*;
use mpi::{Count, Threading};

use super::Communicator;

/// The world of an MPI run; MPI is finalised when it is dropped.
pub struct MpiRanks {
    world: SimpleCommunicator,
    _universe: Universe,
}

impl MpiRanks {
    /// Initialise MPI (None when it already was). A program started without `mpirun` is a
    /// world of one rank.
    pub fn initialize() -> Option<MpiRanks> {
        let (universe, _) = mpi::initialize_with_threading(Threading::Funneled)?;
        Some(MpiRanks {
            world: universe.world(),
            _universe: universe,
        })
    }
}

impl Communicator for MpiRanks {
    fn rank(&self) -> usize {
        self.world.rank() as usize
    }

    fn size(&self) -> usize {
        self.world.size() as usize
    }

    fn exchange(&self, peers: &[usize], messages: &[Vec<f64>]) -> Vec<Vec<f64>> {
        mpi::request::scope(|scope| {
            let sends: Vec<_> = peers
                .iter()
                .zip(messages)
                .map(|(&peer, message)| {
                    self.world
                        .process_at_rank(peer as i32)
                        .immediate_send(scope, &message[..])
                })
                .collect();
            let received = peers
                .iter()
                .map(|&peer| {
                    self.world
                        .process_at_rank(peer as i32)
                        .receive_vec::<f64>()
                        .0
                })
                .collect();
            for send in sends {
                send.wait();
            }
            received
        })
    }

    fn all_gather(&self, values: &[f64]) -> Vec<Vec<f64>> {
        let size = self.size();
        let mut counts: Vec<Count> = vec![0; size];
        self.world
            .all_gather_into(&(values.len() as Count), &mut counts[..]);
        let offsets: Vec<Count> = counts
            .iter()
            .scan(0, |sum, &count| {
                let offset = *sum;
                *sum += count;
                Some(offset)
            })
            .collect();
        let total: Count = counts.iter().sum();
        let mut all = vec![0.0; total as usize];
        {
            let mut partition = PartitionMut::new(&mut all[..], &counts[..], &offsets[..]);
            self.world.all_gather_varcount_into(values, &mut partition);
        }
        counts
            .iter()
            .zip(&offsets)
            .map(|(&count, &offset)| all[offset as usize..(offset + count) as usize].to_vec())
            .collect()
    }
}
