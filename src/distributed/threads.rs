//! Ranks as threads of one process ([`ThreadComm`]): the decomposition's tests run on any
//! machine, MPI or not, with the same collectives in rank order as on MPI.

use super::comm::Comm;
use std::sync::{Arc, Barrier, Mutex};

struct Shared {
    barrier: Barrier,
    /// slots[from][to]: what rank `from` sends rank `to` in the current collective.
    slots: Mutex<Vec<Vec<Vec<f64>>>>,
}

/// One rank of a group of threads made by [`ThreadComm::group`].
#[derive(Clone)]
pub struct ThreadComm {
    rank: usize,
    size: usize,
    shared: Arc<Shared>,
}

impl ThreadComm {
    /// The communicators of `size` ranks; hand one to each thread.
    pub fn group(size: usize) -> Vec<ThreadComm> {
        let shared = Arc::new(Shared { barrier: Barrier::new(size), slots: Mutex::new(vec![vec![Vec::new(); size]; size]) });
        (0..size).map(|rank| ThreadComm { rank, size, shared: shared.clone() }).collect()
    }

    /// Every rank posts `send[to]`, then takes what each rank posted for it.
    fn exchange(&self, send: Vec<Vec<f64>>) -> Vec<Vec<f64>> {
        self.shared.slots.lock().expect("slots")[self.rank] = send;
        self.shared.barrier.wait();
        let got = self.shared.slots.lock().expect("slots").iter().map(|row| row[self.rank].clone()).collect();
        // Nobody posts the next collective before everyone has read this one.
        self.shared.barrier.wait();
        got
    }
}

impl Comm for ThreadComm {
    fn rank(&self) -> usize {
        self.rank
    }
    fn size(&self) -> usize {
        self.size
    }
    fn all_gather(&self, local: &[f64]) -> Vec<Vec<f64>> {
        self.exchange(vec![local.to_vec(); self.size])
    }
    fn all_to_all(&self, send: &[Vec<f64>]) -> Vec<Vec<f64>> {
        assert_eq!(send.len(), self.size, "one send buffer per rank");
        self.exchange(send.to_vec())
    }
    fn broadcast(&self, data: &[f64]) -> Vec<f64> {
        self.exchange(vec![data.to_vec(); self.size]).swap_remove(0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::distributed::halo::HaloPlan;
    use crate::distributed::reduce;

    /// Three ranks: gathers and all-to-alls arrive in rank order; a halo plan sends each
    /// rank the particles it asked for, and the block sum over the ranks has the serial bits.
    #[test]
    fn collectives_over_threads_arrive_in_rank_order() {
        let values: Vec<f64> = (0..10_000).map(|i| 1.0 / (3.0 + i as f64)).collect();
        let serial = crate::simulation::deterministic_sum(&values);
        let ranges = vec![0..3000, 3000..3001, 3001..10_000];
        let handles: Vec<_> = ThreadComm::group(3)
            .into_iter()
            .map(|c| {
                let (values, ranges) = (values.clone(), ranges.clone());
                std::thread::spawn(move || {
                    let r = c.rank();
                    let all = c.all_gather(&[r as f64, 10.0 * r as f64]);
                    assert_eq!(all, vec![vec![0.0, 0.0], vec![1.0, 10.0], vec![2.0, 20.0]]);
                    let send: Vec<Vec<f64>> = (0..3).map(|to| vec![(10 * r + to) as f64]).collect();
                    assert_eq!(c.all_to_all(&send), (0..3).map(|from| vec![(10 * from + r) as f64]).collect::<Vec<_>>());
                    assert_eq!(c.broadcast(&[r as f64 + 7.0]), vec![7.0]);
                    // NaN payloads and a tail shorter than a value arrive as sent.
                    let nan = f64::from_bits(0x7ff4_0000_dead_beef).to_bits().to_le_bytes();
                    let bytes: Vec<u8> = nan.iter().copied().chain([r as u8, 9, 8]).collect();
                    assert_eq!(c.broadcast_bytes(&bytes), [&nan[..], &[0, 9, 8]].concat());
                    assert!(c.any(r == 2));
                    assert_eq!(c.min(5.0 - r as f64), 3.0);
                    // Each rank asks for the first particle past its range (the last asks rank 0).
                    let own = ranges[r].clone();
                    let want = if r == 2 { 0 } else { own.end as u32 };
                    let plan = HaloPlan::build(&c, vec![want], &ranges);
                    let got = plan.exchange(&c, 2, |i, out| out.extend([i as f64, values[i]]));
                    assert_eq!(got, vec![want as f64, values[want as usize]]);
                    let sum = reduce::global_sum(&c, own.start, &values[own]);
                    assert_eq!(sum.to_bits(), serial.to_bits());
                })
            })
            .collect();
        for h in handles {
            h.join().expect("a rank panicked");
        }
    }
}
