//! [`Comm`] on MPI's world communicator, through the rsmpi bindings (feature `mpi`). The
//! universe is initialised once per process ([`MpiComm::init`]) and finalised when the
//! returned value is dropped.

use super::comm::Comm;
use mpi::collective::CommunicatorCollectives;
use mpi::datatype::{Partition, PartitionMut};
use mpi::environment::Threading;
use mpi::topology::{Communicator, SimpleCommunicator};
use mpi::traits::Root;
use mpi::Count;

/// MPI's world; finalises MPI when dropped.
pub struct MpiComm {
    _universe: mpi::environment::Universe,
    world: SimpleCommunicator,
}

// SAFETY: MPI is initialised with `Threading::Serialized` (checked in `init`), under which any
// thread may call MPI as long as no two do at once; the run loop makes every call from the one
// thread that runs it, inside the passes' lock (`DistributedPasses`), never concurrently.
unsafe impl Send for MpiComm {}
unsafe impl Sync for MpiComm {}

impl MpiComm {
    /// Initialises MPI for calls from any one thread at a time (the run executes on a rayon
    /// worker, not necessarily the main thread).
    pub fn init() -> Result<Self, String> {
        let (universe, level) =
            mpi::initialize_with_threading(Threading::Serialized).ok_or_else(|| "MPI was initialised twice in this process".to_string())?;
        if level < Threading::Serialized {
            return Err(format!("this MPI offers thread level {level:?}; sphsolid needs Serialized (calls from a worker thread)"));
        }
        let world = universe.world();
        Ok(MpiComm { _universe: universe, world })
    }
}

/// Ends every rank's process with `code`: the way out when one rank cannot continue and the
/// others may be waiting in a collective for it.
pub fn abort(code: i32) -> ! {
    SimpleCommunicator::world().abort(code)
}

/// Displacements of consecutive parts of the given counts.
fn displacements(counts: &[Count]) -> Vec<Count> {
    counts
        .iter()
        .scan(0, |acc, &c| {
            let d = *acc;
            *acc += c;
            Some(d)
        })
        .collect()
}

fn split(buf: Vec<f64>, counts: &[Count]) -> Vec<Vec<f64>> {
    let mut out = Vec::with_capacity(counts.len());
    let mut rest = &buf[..];
    for &c in counts {
        let (a, b) = rest.split_at(c as usize);
        out.push(a.to_vec());
        rest = b;
    }
    out
}

fn count(n: usize) -> Count {
    Count::try_from(n).expect("a message of more than 2^31 values")
}

impl Comm for MpiComm {
    fn rank(&self) -> usize {
        self.world.rank() as usize
    }
    fn size(&self) -> usize {
        self.world.size() as usize
    }
    fn all_gather(&self, local: &[f64]) -> Vec<Vec<f64>> {
        let mut counts = vec![0 as Count; self.size()];
        self.world.all_gather_into(&count(local.len()), &mut counts[..]);
        let displs = displacements(&counts);
        let total: Count = counts.iter().sum();
        let mut buf = vec![0.0f64; total as usize];
        {
            let mut part = PartitionMut::new(&mut buf[..], &counts[..], &displs[..]);
            self.world.all_gather_varcount_into(local, &mut part);
        }
        split(buf, &counts)
    }
    fn all_to_all(&self, send: &[Vec<f64>]) -> Vec<Vec<f64>> {
        assert_eq!(send.len(), self.size(), "one send buffer per rank");
        let send_counts: Vec<Count> = send.iter().map(|s| count(s.len())).collect();
        let mut recv_counts = vec![0 as Count; self.size()];
        self.world.all_to_all_into(&send_counts[..], &mut recv_counts[..]);
        let flat: Vec<f64> = send.concat();
        let send_displs = displacements(&send_counts);
        let recv_displs = displacements(&recv_counts);
        let mut buf = vec![0.0f64; recv_counts.iter().sum::<Count>() as usize];
        {
            let s = Partition::new(&flat[..], &send_counts[..], &send_displs[..]);
            let mut r = PartitionMut::new(&mut buf[..], &recv_counts[..], &recv_displs[..]);
            self.world.all_to_all_varcount_into(&s, &mut r);
        }
        split(buf, &recv_counts)
    }
    fn broadcast(&self, data: &[f64]) -> Vec<f64> {
        let root = self.world.process_at_rank(0);
        let mut n = data.len() as u64;
        root.broadcast_into(&mut n);
        let mut buf = if self.rank() == 0 { data.to_vec() } else { vec![0.0; n as usize] };
        root.broadcast_into(&mut buf[..]);
        buf
    }
}
