//! Distributed runs (docs/theory.md §29): the real particles split among MPI ranks by
//! neighbour work along the solver's space-filling-curve order, each rank stepping its own and
//! reading the halo — the particles of other ranks within the search radius — from messages.
//!
//! - `comm.rs` — the message layer ([`Comm`]): all-gather, all-to-all, broadcast, in rank
//!   order; [`Serial`] for one rank, `MpiComm` on MPI (feature `mpi`, `mpi_comm.rs`);
//! - `partition.rs` — contiguous ranges of equal neighbour work (29.1), the rebalance bound (29.2);
//! - `halo.rs` — what each rank's lists reach on other ranks, and the exchange plan (29.3);
//! - `pack.rs` — particles as flat records: the one list of the state's fields, the halo lists;
//! - `reduce.rs` — global sums bit for bit those of one rank (29.4);
//! - `local.rs` — a rank's piece: its particles, its halo, its renumbered lists;
//! - `passes.rs` — [`DistributedPasses`], the one hook into the step: the pair passes split
//!   over the ranks, their results gathered (29.5);
//! - `threads.rs` — [`ThreadComm`], ranks as threads (the tests without MPI).
//!
//! Without the feature nothing here talks to MPI; [`launcher_ranks`] still tells a run that
//! it was started by `mpirun`, so it can say how to build the distributed binary.

pub mod comm;
pub mod halo;
pub mod local;
#[cfg(feature = "mpi")]
pub mod mpi_comm;
pub mod pack;
pub mod partition;
pub mod passes;
pub mod reduce;
pub mod threads;

pub use comm::{Comm, Serial};
pub use passes::{DistributedPasses, RankLoad, SharedComm};
pub use threads::ThreadComm;

/// The number of ranks an MPI launcher started this process among, from the environment it
/// sets (OpenMPI's `OMPI_COMM_WORLD_SIZE`, MPICH/Hydra and Slurm's `PMI_SIZE`); `None` when
/// not started by one.
pub fn launcher_ranks() -> Option<usize> {
    ["OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_SIZE"].iter().find_map(|k| std::env::var(k).ok()?.trim().parse::<usize>().ok())
}

/// This process's rank as the launcher numbered it (`OMPI_COMM_WORLD_RANK`, `PMI_RANK`).
pub fn launcher_rank() -> Option<usize> {
    ["OMPI_COMM_WORLD_RANK", "PMI_RANK", "PMIX_RANK"].iter().find_map(|k| std::env::var(k).ok()?.trim().parse::<usize>().ok())
}

/// What a binary built without the feature prints when started on several ranks.
pub const BUILD_WITH_MPI: &str = "this sphsolid was built without MPI, so every rank would run the whole scene alone; \
install an MPI (Debian: apt-get install libopenmpi-dev openmpi-bin libclang-dev) and build with \
`cargo build --release --features mpi`, then run `mpirun -n P target/release/sphsolid run SCENE.toml --out DIR`";

/// Whether this binary can run on several ranks.
pub const fn mpi_enabled() -> bool {
    cfg!(feature = "mpi")
}
