//! What a run will cost, estimated from the scene before anything is allocated: memory, wall
//! time, snapshots and output bytes (docs/theory.md §24). `sphsolid check` and `sphsolid run`
//! print the estimate; validation refuses a scene whose memory estimate exceeds the machine's
//! available memory (a [`Budget`]) or whose output would exceed `run.max_output_bytes`.
//!
//! The constants are measurements on this project's reference machine (2-core AVX-512 KVM
//! guest, 15 Dec): `cargo run --release --example step_memory` (peak resident set per particle
//! at three neighbour counts per dimension and formulation, fitted by a line), whole runs under
//! `/usr/bin/time`, and the criterion step benchmarks (particle-steps per second); see README
//! "Resources". Ghost particles of symmetry planes are not counted (a few layers per plane).

/// Peak resident bytes per particle of `sphsolid run` (theory (24.1)): `[fixed, per expected
/// neighbour]`, indexed `[dimension - 2][0 updated-, 1 total-Lagrangian]`. The per-neighbour
/// slope and the stepping part of the fixed term are least-squares lines through
/// `examples/step_memory` at support ratios 1.6, 2.4, 3.2 (2D: the plate at dx = 0.16 mm,
/// 187 500 particles; 3D: bench_3d, 103 823; every point within 4.4 % of its line); the fixed
/// term adds what a run holds beside the step (the output buffers of a snapshot and the
/// in-memory last good state), measured by `/usr/bin/time` on whole runs: 260 B (2D) and 415 B
/// (3D) per particle.
pub const BYTES_PER_PARTICLE: [[[f64; 2]; 2]; 2] = [[[830.0, 3.8], [740.0, 30.3]], [[1170.0, 3.5], [1150.0, 30.2]]];

/// Memory of the process before any particle (B): code, the thread pool, buffers (measured
/// 9.2–9.4 MB before set-up).
pub const BASE_BYTES: f64 = 10.0e6;

/// Particle-steps per second of one thread at [`RATE_NEIGHBOURS`] expected neighbours, on this
/// project's reference machine unloaded (theory (24.2)): criterion `step`, 1 thread, 3D at
/// h = 2.4 dx: 1.02 / 0.96 / 1.34 × 10⁶ at 10 k / 100 k / 1 M particles (README "Benchmarks").
pub const STEPS_PER_SECOND_PER_THREAD: f64 = 1.0e6;

/// The expected-neighbour count at which [`STEPS_PER_SECOND_PER_THREAD`] holds.
pub const RATE_NEIGHBOURS: f64 = 80.0;

/// The cost of a particle-step is taken ∝ (this + expected neighbours): a line through
/// `examples/step_memory`'s 3D step times at 23, 77 and 183 neighbours in one sitting (1.69,
/// 2.52, 4.96 µs: intercept / slope = 53).
pub const RATE_OFFSET_NEIGHBOURS: f64 = 50.0;

/// Exponent of the thread speed-up t^e up to the core count (criterion at 2 threads: 1.6–1.95×,
/// the paper-size run 1.67×: 2^0.75 = 1.68).
pub const THREAD_EXPONENT: f64 = 0.75;

/// Bytes of one VTU snapshot per particle: the 12 point fields `run` writes (3 vectors, 2
/// 9-component tensors, 7 scalars as Float64, the UInt32 id) with points and cells, 293 raw
/// bytes, base64-encoded (× 4/3); and per snapshot, the XML around them (measured: 229 115 B
/// for 580 particles).
pub const SNAPSHOT_BYTES_PER_PARTICLE: f64 = 391.0;
pub const SNAPSHOT_BYTES_FIXED: f64 = 3000.0;
/// CSV bytes per output time: an energy row, a row per probe, a row per boundary (measured
/// rows of the shipped scenes, rounded up).
pub const ENERGY_ROW_BYTES: f64 = 160.0;
pub const PROBE_ROW_BYTES: f64 = 500.0;
pub const REACTION_ROW_BYTES: f64 = 100.0;

/// Default `run.max_output_bytes`: 10 GB, above every shipped scene (README "Resources").
pub const DEFAULT_MAX_OUTPUT_BYTES: f64 = 1.0e10;

/// How much memory a scene may take.
#[derive(Clone, Debug, PartialEq)]
pub struct Budget {
    /// Bytes the run may use; `None`: not checked.
    pub memory_bytes: Option<f64>,
    /// Where the figure comes from (for messages), or why it is not checked.
    pub source: String,
}

impl Budget {
    /// No memory check (library default: validation alone depends on the scene only).
    pub fn unchecked() -> Self {
        Budget { memory_bytes: None, source: "not checked".into() }
    }

    /// This machine's available memory (MemAvailable of /proc/meminfo); unchecked, with a note,
    /// where that cannot be read (other systems).
    pub fn machine() -> Self {
        match memory_available() {
            Some(b) => Budget { memory_bytes: Some(b), source: "MemAvailable in /proc/meminfo".into() },
            None => Budget { memory_bytes: None, source: "not checked: /proc/meminfo has no MemAvailable on this system".into() },
        }
    }
}

/// MemAvailable of /proc/meminfo (bytes), if readable.
pub fn memory_available() -> Option<f64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024.0)
}

/// Expected neighbours of a particle of spacing `dx` (m) in a search ball of radius
/// `radius` (m): number density × ball volume (theory (24.1)); a uniform lattice has about this.
pub fn expected_neighbours(radius: f64, dx: f64, dim: usize) -> f64 {
    use std::f64::consts::PI;
    let volume = if dim == 2 { PI * radius * radius } else { 4.0 / 3.0 * PI * radius.powi(3) };
    volume / dx.powi(dim as i32)
}

/// Peak memory (B) of a run of `particles` with `neighbours` expected per particle (24.1).
pub fn memory_bytes(dim: usize, total_lagrangian: bool, particles: f64, neighbours: f64) -> f64 {
    let [fixed, per] = BYTES_PER_PARTICLE[dim.clamp(2, 3) - 2][usize::from(total_lagrangian)];
    BASE_BYTES + particles * (fixed + per * neighbours)
}

/// Bytes written per output time: a snapshot and the CSV rows.
pub fn output_bytes_per_time(particles: f64, probes: usize, boundaries: usize) -> f64 {
    SNAPSHOT_BYTES_FIXED
        + SNAPSHOT_BYTES_PER_PARTICLE * particles
        + ENERGY_ROW_BYTES
        + PROBE_ROW_BYTES * probes as f64
        + REACTION_ROW_BYTES * boundaries as f64
}

/// A scene's estimated cost.
#[derive(Clone, Debug, PartialEq)]
pub struct Estimate {
    pub dimension: usize,
    pub particles: f64,
    /// Expected neighbours per particle, averaged over the particles.
    pub neighbours: f64,
    /// Peak memory (B).
    pub memory_bytes: f64,
    /// The time step (s): the fixed `run.dt`, or the initial stable step (the solver's varies).
    pub time_step: f64,
    pub fixed_time_step: bool,
    pub steps: f64,
    pub snapshots: f64,
    pub output_bytes: f64,
}

impl Estimate {
    /// Wall seconds of the stepping on `threads` threads of `cores` (24.2): particle-steps over
    /// the rate, scaled by the neighbour count and by threads^[`THREAD_EXPONENT`] (no gain past
    /// the cores).
    pub fn wall_seconds(&self, threads: usize, cores: usize) -> f64 {
        let cost = (RATE_OFFSET_NEIGHBOURS + self.neighbours) / (RATE_OFFSET_NEIGHBOURS + RATE_NEIGHBOURS);
        let speedup = (threads.min(cores).max(1) as f64).powf(THREAD_EXPONENT);
        self.particles * self.steps * cost / (STEPS_PER_SECOND_PER_THREAD * speedup)
    }

    /// Two lines for `check` and `run`: memory against the budget, then time and output.
    pub fn describe(&self, budget: &Budget, threads: usize, cores: usize) -> String {
        let of = match budget.memory_bytes {
            Some(b) => format!(" of {} available ({})", gigabytes(b), budget.source),
            None => format!(" (available memory {})", budget.source),
        };
        let dt = if self.fixed_time_step { "the fixed run.dt" } else { "the initial stable step; the solver's step varies" };
        format!(
            "estimate: memory ≈ {}{of}, from {:.0} particles × {:.0} B ({:.0} expected neighbours each)\n\
             estimate: ≈ {:.3e} steps of {:.3e} s ({dt}), wall time ≈ {} on {threads} thread{} \
             (at {:.2e} particle-steps/s per thread at {RATE_NEIGHBOURS} neighbours, this project's 2-core reference machine unloaded; an estimate, a shared or other machine differs); \
             {:.0} snapshots, ≈ {} of output",
            gigabytes(self.memory_bytes),
            self.particles,
            (self.memory_bytes - BASE_BYTES) / self.particles.max(1.0),
            self.neighbours,
            self.steps,
            self.time_step,
            duration(self.wall_seconds(threads, cores)),
            if threads == 1 { "" } else { "s" },
            STEPS_PER_SECOND_PER_THREAD,
            self.snapshots,
            gigabytes(self.output_bytes),
        )
    }
}

/// "1.23 GB", "45.6 MB".
pub fn gigabytes(b: f64) -> String {
    if b >= 1e9 {
        format!("{:.2} GB", b / 1e9)
    } else {
        format!("{:.1} MB", b / 1e6)
    }
}

/// "3.2 s", "12 min", "4.5 h", "3.1 days".
pub fn duration(s: f64) -> String {
    if s < 120.0 {
        format!("{s:.1} s")
    } else if s < 7200.0 {
        format!("{:.0} min", s / 60.0)
    } else if s < 3.0 * 86400.0 {
        format!("{:.1} h", s / 3600.0)
    } else {
        format!("{:.1} days", s / 86400.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_lattice_has_the_expected_neighbours() {
        // h = 2.4 dx, skin 0.1: the 2D and 3D counts the validator's docs quote (20, 80).
        let r = 2.4 * 1.1;
        assert!((expected_neighbours(r, 1.0, 2) - 21.9).abs() < 0.1);
        assert!((expected_neighbours(r, 1.0, 3) - 77.1).abs() < 0.1);
    }

    #[test]
    fn wall_time_scales_with_work_and_threads() {
        let e = Estimate {
            dimension: 3,
            particles: 1e6,
            neighbours: RATE_NEIGHBOURS,
            memory_bytes: 0.0,
            time_step: 1e-7,
            fixed_time_step: false,
            steps: 100.0,
            snapshots: 2.0,
            output_bytes: 0.0,
        };
        assert!((e.wall_seconds(1, 2) - 1e8 / STEPS_PER_SECOND_PER_THREAD).abs() < 1e-6);
        let double = Estimate { neighbours: 2.0 * RATE_NEIGHBOURS + RATE_OFFSET_NEIGHBOURS, ..e.clone() };
        assert!((double.wall_seconds(1, 2) / e.wall_seconds(1, 2) - 2.0).abs() < 1e-12);
        assert_eq!(e.wall_seconds(4, 2), e.wall_seconds(2, 2));
        assert!((e.wall_seconds(1, 2) / e.wall_seconds(2, 2) - 2f64.powf(THREAD_EXPONENT)).abs() < 1e-12);
    }
}
