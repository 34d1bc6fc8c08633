//! The message layer a distributed run sees: a communicator of `size` ranks with the three
//! collectives the decomposition needs (all-gather, all-to-all, broadcast from rank 0), on
//! buffers of `f64` (ids and counts below 2^53 travel exactly). [`Serial`] is the one-rank
//! communicator of a plain run; `MpiComm` (feature `mpi`, `mpi_comm.rs`) is MPI's world.
//! Every collective returns its parts in rank order, which is what makes the reductions of
//! `reduce.rs` independent of the rank count.

/// A communicator. Every rank must call each collective in the same order (MPI's rule).
pub trait Comm {
    /// This rank, 0..size.
    fn rank(&self) -> usize;
    /// Number of ranks.
    fn size(&self) -> usize;
    /// Every rank's `local`, in rank order, on every rank.
    fn all_gather(&self, local: &[f64]) -> Vec<Vec<f64>>;
    /// Sends `send[r]` to rank r (`send.len() == size`); returns what each rank sent to this
    /// one, in rank order.
    fn all_to_all(&self, send: &[Vec<f64>]) -> Vec<Vec<f64>>;
    /// Rank 0's `data` on every rank (the other ranks' input is ignored).
    fn broadcast(&self, data: &[f64]) -> Vec<f64>;
    /// Whether `flag` holds on any rank (an instability, a refusal, a rebuild due).
    fn any(&self, flag: bool) -> bool {
        self.all_gather(&[if flag { 1.0 } else { 0.0 }]).iter().any(|v| v[0] != 0.0)
    }
    /// The smallest `x` over the ranks (exact: a minimum has no round-off).
    fn min(&self, x: f64) -> f64 {
        self.all_gather(&[x]).iter().map(|v| v[0]).fold(f64::INFINITY, f64::min)
    }
    /// Rank 0's `bytes` on every rank (a checkpoint file): eight to a value through
    /// `f64::from_bits`, which keeps every bit pattern, after the length.
    fn broadcast_bytes(&self, bytes: &[u8]) -> Vec<u8> {
        let mut words = Vec::with_capacity(1 + bytes.len().div_ceil(8));
        words.push(bytes.len() as f64);
        words.extend(bytes.chunks(8).map(|c| {
            let mut w = [0u8; 8];
            w[..c.len()].copy_from_slice(c);
            f64::from_bits(u64::from_le_bytes(w))
        }));
        let got = self.broadcast(&words);
        let n = got[0] as usize;
        let mut out: Vec<u8> = got[1..].iter().flat_map(|w| w.to_bits().to_le_bytes()).collect();
        out.truncate(n);
        out
    }
}

/// The communicator of a run on one rank: every collective is the identity.
#[derive(Clone, Copy, Debug, Default)]
pub struct Serial;

impl Comm for Serial {
    fn rank(&self) -> usize {
        0
    }
    fn size(&self) -> usize {
        1
    }
    fn all_gather(&self, local: &[f64]) -> Vec<Vec<f64>> {
        vec![local.to_vec()]
    }
    fn all_to_all(&self, send: &[Vec<f64>]) -> Vec<Vec<f64>> {
        assert_eq!(send.len(), 1, "one rank: one send buffer");
        send.to_vec()
    }
    fn broadcast(&self, data: &[f64]) -> Vec<f64> {
        data.to_vec()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_serial_communicator_is_the_identity() {
        let c = Serial;
        assert_eq!((c.rank(), c.size()), (0, 1));
        assert_eq!(c.all_gather(&[1.0, 2.0]), vec![vec![1.0, 2.0]]);
        assert_eq!(c.all_to_all(&[vec![3.0]]), vec![vec![3.0]]);
        assert_eq!(c.broadcast(&[4.0]), vec![4.0]);
        assert!(c.any(true) && !c.any(false));
        assert_eq!(c.min(-2.5), -2.5);
        let bytes: Vec<u8> = (0..=255u8).chain([0xff; 7]).collect();
        assert_eq!(c.broadcast_bytes(&bytes), bytes);
        assert_eq!(c.broadcast_bytes(&[]), Vec::<u8>::new());
    }
}
