//! Message costs of this machine's MPI for the scaling model of BENCHMARKS.md ("Distributed
//! runs"; docs/theory.md (29.7)): the time of an all-gather and of an all-to-all of n doubles
//! per rank, n = 1 … 4 M, as the distributed passes use them. Run on 2 ranks:
//!
//! `mpirun -n 2 target/release/examples/message_costs` (build: `cargo build --release
//! --features mpi --example message_costs`). Rank 0 prints one line per size: n, bytes per
//! rank, seconds per all-gather and per all-to-all (median of the repetitions), and the
//! effective bandwidth. Then the gather a snapshot would need if the ranks did not each hold
//! the whole state: every rank's share of N particles × 29 values (the snapshot's fields:
//! points, velocity, displacement, stress, strain, seven scalars, the id) sent to rank 0 alone
//! (an all-to-all with empty messages elsewhere), N = 10⁶ or the first argument.

use sphsolid::distributed::mpi_comm::MpiComm;
use sphsolid::distributed::Comm;
use std::time::Instant;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let comm = MpiComm::init().expect("MPI");
    let p = comm.size();
    if comm.rank() == 0 {
        println!("ranks {p}");
        println!("{:>9} {:>12} {:>14} {:>14} {:>12}", "doubles", "bytes/rank", "all_gather_s", "all_to_all_s", "MB/s");
    }
    for exp in 0..=22u32 {
        let n = 1usize << exp;
        if exp % 2 == 1 && exp < 20 {
            continue;
        }
        let data: Vec<f64> = (0..n).map(|i| i as f64).collect();
        let per: Vec<Vec<f64>> = (0..p).map(|_| data[..n / p.max(1)].to_vec()).collect();
        let reps = if n < 1 << 16 { 200 } else { 10 };
        let (mut ag, mut aa) = (Vec::new(), Vec::new());
        for _ in 0..reps {
            let t = Instant::now();
            let got = comm.all_gather(&data);
            ag.push(t.elapsed().as_secs_f64());
            assert_eq!(got.len(), p);
            let t = Instant::now();
            let got = comm.all_to_all(&per);
            aa.push(t.elapsed().as_secs_f64());
            assert_eq!(got.len(), p);
        }
        let (ag, aa) = (median(ag), median(aa));
        if comm.rank() == 0 {
            let bytes = 8 * n;
            println!("{n:>9} {bytes:>12} {ag:>14.3e} {aa:>14.3e} {:>12.1}", bytes as f64 / ag / 1e6);
        }
    }
    let particles: usize = std::env::args().nth(1).map_or(1_000_000, |a| a.parse().expect("a particle count"));
    const FIELDS: usize = 29;
    let share = particles / p + usize::from(comm.rank() < particles % p);
    let mut send = vec![Vec::new(); p];
    send[0] = (0..share * FIELDS).map(|i| i as f64).collect();
    let mut times = Vec::new();
    for _ in 0..5 {
        let t = Instant::now();
        let got = comm.all_to_all(&send);
        times.push(t.elapsed().as_secs_f64());
        if comm.rank() == 0 {
            assert_eq!(got.iter().map(Vec::len).sum::<usize>(), particles * FIELDS);
        }
    }
    if comm.rank() == 0 {
        let t = median(times);
        let bytes = 8 * FIELDS * particles;
        println!(
            "snapshot gather to rank 0: {particles} particles × {FIELDS} values = {bytes} bytes in {t:.3e} s (median of 5), {:.1} MB/s",
            bytes as f64 / t / 1e6
        );
    }
}
