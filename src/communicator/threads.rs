//! Ranks as threads of one process: the same messages as MPI ranks exchange, through
//! mailboxes in memory. It lets the tests run a decomposed model on 1, 2 or 4 ranks without an
//! MPI library, and it is what the MPI version is checked against.

use std::collections::VecDeque;
use std::sync::{Arc, Condvar, Mutex};

use super::Communicator;

/// How long a rank waits for one message before it calls the run broken.
const PATIENCE: std::time::Duration = std::time::Duration::from_secs(300);

/// Mailboxes between every ordered pair of ranks: `boxes[from * size + to]`, first in, first
/// out (as MPI orders the messages of one sender to one receiver).
struct Mailboxes {
    size: usize,
    boxes: Mutex<Vec<VecDeque<Vec<f64>>>>,
    arrived: Condvar,
}

/// One rank's end of the mailboxes.
pub struct ThreadRanks {
    rank: usize,
    mail: Arc<Mailboxes>,
}

impl ThreadRanks {
    /// Run `work` on `size` ranks, one thread each, and return their results in rank order.
    pub fn run<T: Send>(size: usize, work: impl Fn(&ThreadRanks) -> T + Sync) -> Vec<T> {
        let mail = Arc::new(Mailboxes {
            size,
            boxes: Mutex::new(vec![VecDeque::new(); size * size]),
            arrived: Condvar::new(),
        });
        std::thread::scope(|scope| {
            let handles: Vec<_> = (0..size)
                .map(|rank| {
                    let (mail, work) = (Arc::clone(&mail), &work);
                    scope.spawn(move || work(&ThreadRanks { rank, mail }))
                })
                .collect();
            handles
                .into_iter()
                .map(|handle| handle.join().expect("a rank thread panicked"))
                .collect()
        })
    }

    fn send(&self, to: usize, message: Vec<f64>) {
        let mut boxes = self.mail.boxes.lock().expect("mailboxes poisoned");
        boxes[self.rank * self.mail.size + to].push_back(message);
        self.mail.arrived.notify_all();
    }

    /// The next message from `from`. Ranks that called different collectives would wait for
    /// ever; after [`PATIENCE`] the rank gives up with that diagnosis.
    fn receive(&self, from: usize) -> Vec<f64> {
        let slot = from * self.mail.size + self.rank;
        let start = std::time::Instant::now();
        let mut boxes = self.mail.boxes.lock().expect("mailboxes poisoned");
        loop {
            if let Some(message) = boxes[slot].pop_front() {
                return message;
            }
            assert!(
                start.elapsed() < PATIENCE,
                "rank {} waited {PATIENCE:?} for rank {from}: the ranks did not call the same \
                 collectives",
                self.rank
            );
            (boxes, _) = self
                .mail
                .arrived
                .wait_timeout(boxes, std::time::Duration::from_secs(1))
                .expect("mailboxes poisoned");
        }
    }
}

impl Communicator for ThreadRanks {
    fn rank(&self) -> usize {
        self.rank
    }

    fn size(&self) -> usize {
        self.mail.size
    }

    fn exchange(&self, peers: &[usize], messages: &[Vec<f64>]) -> Vec<Vec<f64>> {
        for (&peer, message) in peers.iter().zip(messages) {
            self.send(peer, message.clone());
        }
        peers.iter().map(|&peer| self.receive(peer)).collect()
    }

    fn all_gather(&self, values: &[f64]) -> Vec<Vec<f64>> {
        for to in 0..self.size() {
            self.send(to, values.to_vec());
        }
        (0..self.size()).map(|from| self.receive(from)).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_reach_their_peers_in_order() {
        let received = ThreadRanks::run(3, |ranks| {
            let rank = ranks.rank();
            let peers: Vec<usize> = (0..3).filter(|&other| other != rank).collect();
            let first: Vec<Vec<f64>> = peers
                .iter()
                .map(|&p| vec![(10 * rank + p) as f64])
                .collect();
            let second: Vec<Vec<f64>> = peers
                .iter()
                .map(|&p| vec![(100 * rank + p) as f64])
                .collect();
            let a = ranks.exchange(&peers, &first);
            let b = ranks.exchange(&peers, &second);
            (peers, a, b)
        });
        for (rank, (peers, first, second)) in received.iter().enumerate() {
            for (k, &peer) in peers.iter().enumerate() {
                assert_eq!(first[k], vec![(10 * peer + rank) as f64]);
                assert_eq!(second[k], vec![(100 * peer + rank) as f64]);
            }
        }
    }

    #[test]
    fn reductions_agree_on_every_rank() {
        let results = ThreadRanks::run(4, |ranks| {
            let rank = ranks.rank() as f64;
            let mut values = [rank, 1.0];
            ranks.sum(&mut values);
            (
                values,
                ranks.max(rank),
                ranks.any(ranks.rank() == 2),
                ranks.any(false),
            )
        });
        for (values, max, any, none) in results {
            assert_eq!(values, [6.0, 4.0]);
            assert_eq!(max, 3.0);
            assert!(any);
            assert!(!none);
        }
    }
}
