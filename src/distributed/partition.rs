//! The partition of the real particles among the ranks: contiguous ranges of the solver's
//! particle order, which in a distributed run is the Z-order (Morton) space-filling curve of
//! each body's particles (the re-sort of `crate::simulation::resort`), bodies one after the
//! other; each range is chosen so the ranks get equal neighbour work (docs/theory.md (29.1)).
//! A contiguous range of a space-filling curve is a compact piece of space, so its halo — the
//! particles within the search radius of it that another rank owns — is a thin shell.

use std::ops::Range;

/// Rebalance at a neighbour rebuild when the most loaded rank carries more than this factor of
/// the mean work (29.2): 10 % of idle time on the others is what one rebalance (a migration of
/// a few per cent of the particles) is worth.
pub const REBALANCE_IMBALANCE: f64 = 1.10;

/// The work of one particle in a step: its neighbour count plus one (the per-particle stages).
#[inline]
pub fn particle_work(neighbours: usize) -> u64 {
    neighbours as u64 + 1
}

/// Splits `0..work.len()` into `parts` contiguous ranges in order, the k-th ending at the
/// first index where the prefix work reaches k/parts of the total (29.1): each range's work is
/// within one particle's work of the mean. Empty ranges only when there are fewer particles
/// than parts. Integer sums: the split is exact and the same on every rank.
pub fn split_by_work(work: &[u64], parts: usize) -> Vec<Range<usize>> {
    assert!(parts > 0, "at least one part");
    let total: u128 = work.iter().map(|&w| w as u128).sum();
    let mut ranges = Vec::with_capacity(parts);
    let mut start = 0;
    let mut prefix: u128 = 0;
    let mut i = 0;
    for k in 1..=parts {
        let target = total * k as u128 / parts as u128;
        while i < work.len() && (prefix < target || k == parts) {
            prefix += work[i] as u128;
            i += 1;
        }
        ranges.push(start..i);
        start = i;
    }
    ranges
}

/// The largest part's work over the mean (1 = perfect balance), (29.2).
pub fn imbalance(work: &[u64], ranges: &[Range<usize>]) -> f64 {
    let loads: Vec<u128> = ranges.iter().map(|r| work[r.clone()].iter().map(|&w| w as u128).sum()).collect();
    let total: u128 = loads.iter().sum();
    if total == 0 {
        return 1.0;
    }
    let max = *loads.iter().max().unwrap_or(&0);
    max as f64 * ranges.len() as f64 / total as f64
}

/// The rank that owns particle `i` under `ranges` (sorted, covering).
pub fn owner(ranges: &[Range<usize>], i: usize) -> usize {
    ranges.partition_point(|r| r.end <= i)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn equal_work_splits_into_equal_ranges() {
        let work = vec![1u64; 100];
        let r = split_by_work(&work, 4);
        assert_eq!(r, vec![0..25, 25..50, 50..75, 75..100]);
        assert_eq!(imbalance(&work, &r), 1.0);
        assert_eq!(owner(&r, 0), 0);
        assert_eq!(owner(&r, 49), 1);
        assert_eq!(owner(&r, 50), 2);
        assert_eq!(owner(&r, 99), 3);
    }

    /// Heavier particles (more neighbours) get fewer per rank, and every rank's work is within
    /// one particle's work of the mean (the bound (29.1) promises).
    #[test]
    fn uneven_work_is_balanced_within_one_particle() {
        // A dense half (work 50) and a sparse half (work 10).
        let work: Vec<u64> = (0..1000).map(|i| if i < 500 { 50 } else { 10 }).collect();
        for parts in [2usize, 3, 7] {
            let r = split_by_work(&work, parts);
            assert_eq!(r.first().unwrap().start, 0);
            assert_eq!(r.last().unwrap().end, 1000);
            for w in r.windows(2) {
                assert_eq!(w[0].end, w[1].start);
            }
            let mean = work.iter().sum::<u64>() as f64 / parts as f64;
            for range in &r {
                let load: u64 = work[range.clone()].iter().sum();
                assert!((load as f64 - mean).abs() <= 50.0, "{parts} parts: load {load} against mean {mean}");
            }
            assert!(imbalance(&work, &r) < 1.0 + 50.0 / mean + 1e-12);
        }
        // Two parts: half the total work (15 000 units) is 300 dense particles.
        let r = split_by_work(&work, 2);
        assert_eq!(r[0], 0..300);
    }

    #[test]
    fn fewer_particles_than_parts_leaves_empty_ranges() {
        let r = split_by_work(&[1, 1], 4);
        assert_eq!(r.iter().map(|x| x.len()).sum::<usize>(), 2);
        assert_eq!(r.len(), 4);
        assert_eq!(r.last().unwrap().end, 2);
    }
}
