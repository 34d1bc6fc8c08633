//! Global sums that do not depend on the number of ranks (docs/theory.md (29.4)). The serial
//! solver sums a per-particle quantity in fixed blocks of [`BLOCK`] particles of its order
//! (`crate::simulation::energy::deterministic_sum`): each block from its first value to its
//! last, then the block sums in order. A rank owns a contiguous range of that order, so it
//! sends the sums of the blocks it holds whole and the raw values of the (at most two) blocks
//! its range cuts; the receiver completes the cut blocks in rank order and adds the block
//! sums in order — the same additions in the same order as one rank, so the same bits, for
//! a message of N/(4096 P) + 2 · 4096 values at most.

use super::comm::Comm;

/// The block of the serial sums (must match `crate::simulation::energy::deterministic_sum`).
pub const BLOCK: usize = 4096;

/// The message of one rank: for each block its range touches, in order,
/// `[block index, 1, sum]` when it holds the block whole, `[block index, 0, count, values…]`
/// when it holds only part of it. `start` is the global index of `values[0]`.
pub fn pieces(start: usize, values: &[f64]) -> Vec<f64> {
    let mut out = Vec::new();
    let mut i = 0;
    while i < values.len() {
        let g = start + i;
        let block = g / BLOCK;
        let end = ((block + 1) * BLOCK - start).min(values.len());
        let part = &values[i..end];
        out.push(block as f64);
        if g.is_multiple_of(BLOCK) && part.len() == BLOCK {
            out.push(1.0);
            out.push(part.iter().sum::<f64>());
        } else {
            out.push(0.0);
            out.push(part.len() as f64);
            out.extend_from_slice(part);
        }
        i = end;
    }
    out
}

/// The sum of all ranks' values from their [`pieces`] in rank order: bit for bit the serial
/// block sum of the concatenated values.
pub fn combine(messages: &[Vec<f64>]) -> f64 {
    let mut sums: Vec<f64> = Vec::new();
    let mut open: Option<(usize, Vec<f64>)> = None;
    let close = |open: &mut Option<(usize, Vec<f64>)>, sums: &mut Vec<f64>| {
        if let Some((_, v)) = open.take() {
            sums.push(v.iter().sum::<f64>());
        }
    };
    for m in messages {
        let mut k = 0;
        while k < m.len() {
            let block = m[k] as usize;
            if open.as_ref().is_some_and(|(b, _)| *b != block) {
                close(&mut open, &mut sums);
            }
            if m[k + 1] == 1.0 {
                sums.push(m[k + 2]);
                k += 3;
            } else {
                let n = m[k + 2] as usize;
                let values = &m[k + 3..k + 3 + n];
                match &mut open {
                    Some((_, v)) => v.extend_from_slice(values),
                    None => open = Some((block, values.to_vec())),
                }
                k += 3 + n;
            }
        }
    }
    close(&mut open, &mut sums);
    sums.iter().sum()
}

/// The global sum of a per-particle quantity, `values` this rank's (global indices from
/// `start`), the same on every rank and for any rank count.
pub fn global_sum(comm: &dyn Comm, start: usize, values: &[f64]) -> f64 {
    combine(&comm.all_gather(&pieces(start, values)))
}

/// Sums of a few per-rank scalars taken in rank order (a sum over constraint impulses, powers
/// of boundary particles): every rank gets the same value; for sums whose terms are per
/// particle in the serial code, use [`global_sum`].
pub fn rank_ordered_sums(comm: &dyn Comm, local: &[f64]) -> Vec<f64> {
    let all = comm.all_gather(local);
    let mut out = vec![0.0; local.len()];
    for part in &all {
        for (o, x) in out.iter_mut().zip(part) {
            *o += x;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::distributed::comm::Serial;

    fn serial_block_sum(v: &[f64]) -> f64 {
        let blocks: Vec<f64> = v.chunks(BLOCK).map(|c| c.iter().sum::<f64>()).collect();
        blocks.iter().sum()
    }

    /// Values of very different sizes (so the order of the additions shows in the bits),
    /// split at ranges that cut blocks, hold them whole, or fall inside one: the combined sum
    /// has the serial sum's bits.
    #[test]
    fn the_sum_over_ranks_has_the_serial_bits() {
        let n = 3 * BLOCK + 1234;
        let mut s = 0x9e3779b97f4a7c15u64;
        let values: Vec<f64> = (0..n)
            .map(|_| {
                s ^= s << 13;
                s ^= s >> 7;
                s ^= s << 17;
                ((s >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 10f64.powi((s % 17) as i32 - 8)
            })
            .collect();
        let serial = serial_block_sum(&values);
        // The plain left-to-right sum differs, so the test can tell the two orders apart.
        assert_ne!(serial.to_bits(), values.iter().sum::<f64>().to_bits());
        for cuts in [vec![], vec![1], vec![BLOCK], vec![100, 200, BLOCK + 5, 2 * BLOCK, n - 1], vec![n / 2, n / 2]] {
            let mut bounds = vec![0];
            bounds.extend(&cuts);
            bounds.push(n);
            let messages: Vec<Vec<f64>> = bounds.windows(2).map(|w| pieces(w[0], &values[w[0]..w[1]])).collect();
            assert_eq!(combine(&messages).to_bits(), serial.to_bits(), "cuts {cuts:?}");
        }
        assert_eq!(global_sum(&Serial, 0, &values).to_bits(), serial.to_bits());
        assert_eq!(global_sum(&Serial, 0, &[]), 0.0);
    }

    #[test]
    fn the_serial_reference_is_the_solvers_sum() {
        let values: Vec<f64> = (0..2 * BLOCK + 7).map(|i| 1.0 / (1.0 + i as f64)).collect();
        assert_eq!(serial_block_sum(&values).to_bits(), crate::simulation::deterministic_sum(&values).to_bits());
    }
}
