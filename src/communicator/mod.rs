//! The messages between the ranks of a run: the ground floor that the fluid's slabs, the
//! coupling and the grains' domain decomposition (`crate::parallel`) all talk through.
//!
//! A [`Communicator`] carries the messages: [`SingleProcess`] (one rank, no messages),
//! [`threads::ThreadRanks`] (ranks as threads of one process, for tests) and, with the cargo
//! feature `mpi`, `mpi_ranks::MpiRanks` over the MPI library.

#[cfg(feature = "mpi")]
pub mod mpi_ranks;
pub mod threads;

/// The messages between the ranks of one run. Every rank calls the same collective operations
/// in the same order.
pub trait Communicator {
    /// This rank, `0..size()`.
    fn rank(&self) -> usize;
    /// Number of ranks.
    fn size(&self) -> usize;
    /// Send `messages[k]` to rank `peers[k]` and receive one message from each peer, in the
    /// order of `peers`. Every peer must name this rank among its own peers.
    fn exchange(&self, peers: &[usize], messages: &[Vec<f64>]) -> Vec<Vec<f64>>;
    /// Every rank's `values`, in rank order, on every rank.
    fn all_gather(&self, values: &[f64]) -> Vec<Vec<f64>>;

    /// Whether `flag` is set on any rank.
    fn any(&self, flag: bool) -> bool {
        self.all_gather(&[f64::from(u8::from(flag))])
            .iter()
            .any(|values| values[0] != 0.0)
    }

    /// The sum over ranks of `values`, element by element, added in rank order (the same
    /// bits on every rank).
    fn sum(&self, values: &mut [f64]) {
        let all = self.all_gather(values);
        for (k, value) in values.iter_mut().enumerate() {
            *value = all.iter().map(|rank| rank[k]).sum();
        }
    }

    /// The largest `value` over ranks.
    fn max(&self, value: f64) -> f64 {
        self.all_gather(&[value])
            .iter()
            .map(|values| values[0])
            .fold(f64::NEG_INFINITY, f64::max)
    }
}

/// One rank: nothing to send.
#[derive(Clone, Copy, Debug, Default)]
pub struct SingleProcess;

impl Communicator for SingleProcess {
    fn rank(&self) -> usize {
        0
    }

    fn size(&self) -> usize {
        1
    }

    fn exchange(&self, peers: &[usize], _messages: &[Vec<f64>]) -> Vec<Vec<f64>> {
        assert!(peers.is_empty(), "a single process has no peers");
        Vec::new()
    }

    fn all_gather(&self, values: &[f64]) -> Vec<Vec<f64>> {
        vec![values.to_vec()]
    }

    fn sum(&self, _values: &mut [f64]) {}
}
