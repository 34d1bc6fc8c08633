//! The halo of a rank: the real particles another rank owns that the lists of its own
//! particles reach (the search radius h(1 + skin), so the halo stays valid between
//! rebuilds, as the lists do: docs/theory.md (29.3)); and the plan of the exchange, made at
//! each rebuild: which of its particles each rank sends to which, in the receiver's order.
//! A mirror ghost in a list stands for its source: the source is fetched and the image made
//! on the receiving rank, so ghosts never travel.

use super::comm::Comm;
use super::partition::owner;
use std::ops::Range;

/// The real particles (global indices, sorted, without repeats) outside `owned` that the
/// lists `neighbours(i)` of the owned particles reach; an index ≥ `n_real` is a mirror ghost
/// and stands for `ghost_source[index − n_real]`.
pub fn needed<'a>(owned: Range<usize>, neighbours: impl Fn(usize) -> &'a [u32], n_real: usize, ghost_source: &[u32]) -> Vec<u32> {
    let mut need: Vec<u32> = Vec::new();
    let real = |j: u32| if (j as usize) < n_real { j } else { ghost_source[j as usize - n_real] };
    for i in owned.clone() {
        need.extend(neighbours(i).iter().map(|&j| real(j)).filter(|&j| !owned.contains(&(j as usize))));
    }
    // Ghosts of owned particles near a plane see the owned particles' own neighbours, which
    // are in the lists already; a ghost whose source is remote needs that source.
    need.sort_unstable();
    need.dedup();
    need
}

/// Who sends what at each exchange until the next rebuild.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct HaloPlan {
    /// The particles this rank receives (global indices), sorted: grouped by owner in rank
    /// order, since the owned ranges are contiguous and in rank order.
    pub recv: Vec<u32>,
    /// How many of them each rank sends.
    pub recv_counts: Vec<usize>,
    /// For each rank, the particles (global indices) this rank sends it, in its order.
    pub send: Vec<Vec<u32>>,
}

impl HaloPlan {
    /// The plan from every rank's [`needed`] list (this rank's is `need`): one all-to-all of
    /// the requests. `ranges` are the owned ranges of all ranks.
    pub fn build(comm: &dyn Comm, need: Vec<u32>, ranges: &[Range<usize>]) -> Self {
        let p = comm.size();
        let mut requests = vec![Vec::new(); p];
        let mut recv_counts = vec![0; p];
        for &j in &need {
            let r = owner(ranges, j as usize);
            assert!(r != comm.rank() && r < p, "particle {j} is owned here or by no rank");
            requests[r].push(j as f64);
            recv_counts[r] += 1;
        }
        let asked = comm.all_to_all(&requests);
        let send = asked.into_iter().map(|v| v.into_iter().map(|x| x as u32).collect()).collect();
        HaloPlan { recv: need, recv_counts, send }
    }

    /// Values exchanged: each rank packs `width` values of each particle it sends
    /// (`pack(global index, out)`), and gets back `width` values per particle of
    /// [`HaloPlan::recv`], in that order. Returns them flat.
    pub fn exchange(&self, comm: &dyn Comm, width: usize, mut pack: impl FnMut(usize, &mut Vec<f64>)) -> Vec<f64> {
        let send: Vec<Vec<f64>> = self
            .send
            .iter()
            .map(|list| {
                let mut out = Vec::with_capacity(list.len() * width);
                for &i in list {
                    pack(i as usize, &mut out);
                }
                debug_assert_eq!(out.len(), list.len() * width, "pack writes `width` values per particle");
                out
            })
            .collect();
        let got = comm.all_to_all(&send);
        for (r, g) in got.iter().enumerate() {
            assert_eq!(g.len(), self.recv_counts[r] * width, "rank {r} sent a halo of the wrong size");
        }
        got.concat()
    }

    /// Particles sent per exchange (the halo volume of the other ranks' requests).
    pub fn sent(&self) -> usize {
        self.send.iter().map(Vec::len).sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::distributed::comm::Serial;

    /// Particles on a line, each reaching its two neighbours each side: the halo of the middle
    /// range is the two particles beyond each of its ends; a ghost stands for its source.
    #[test]
    fn the_halo_is_what_the_owned_lists_reach_beyond_the_range() {
        let n = 10usize;
        let lists: Vec<Vec<u32>> =
            (0..n).map(|i| (i.saturating_sub(2)..(i + 3).min(n)).filter(|&j| j != i).map(|j| j as u32).collect()).collect();
        let need = needed(4..6, |i| &lists[i], n, &[]);
        assert_eq!(need, vec![2, 3, 6, 7]);
        // Particle 4 also sees a ghost (index 10) mirroring particle 9.
        let mut with_ghost = lists.clone();
        with_ghost[4].push(10);
        assert_eq!(needed(4..6, |i| &with_ghost[i], n, &[9]), vec![2, 3, 6, 7, 9]);
        // A ghost of an owned particle is no halo.
        with_ghost[4].push(11);
        assert_eq!(needed(4..6, |i| &with_ghost[i], n, &[9, 5]), vec![2, 3, 6, 7, 9]);
    }

    #[test]
    fn one_rank_has_no_halo_and_exchanges_nothing() {
        let whole = std::iter::once(0..5usize).collect::<Vec<_>>();
        let plan = HaloPlan::build(&Serial, Vec::new(), &whole);
        assert_eq!(plan.sent(), 0);
        let got = plan.exchange(&Serial, 3, |_, _| panic!("nothing to pack"));
        assert!(got.is_empty());
    }
}
