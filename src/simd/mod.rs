//! The vectorised backend of the neighbour passes: which loops a simulation runs ([`Backend`],
//! an explicit setting of each `Simulation`, never a process-wide switch), the per-particle
//! records those loops read ([`Record`], owned by [`Scratch`]), and the constants they take
//! ([`KernelConsts`], [`ViscConsts`], converted from the solver's types by `From`).
//!
//! The AVX-512 blocks themselves are in [`avx512`] (x86-64 only): each particle's neighbour
//! list is processed in blocks of 8 (one 512-bit register of f64 per quantity). Neighbour data
//! are packed per particle in 64-byte records, so a block is 8 aligned loads and an 8×8
//! transpose instead of one gather per quantity: pass 1 reads one record per neighbour (x, v,
//! the continuity weight m — V under docs/theory.md (4.4b) — and V = m/ρ), pass 2 two (x, v, m, ρ with the current ρ, and the momentum factor X) plus, in
//! 3D, three gathers (the 9th entry of X, w, c); above [`Scratch::packed_x_max_particles`]
//! particles X is gathered instead of packed, to save its 64 bytes per particle.
//!
//! Both passes see the same positions, so pass 1 stores each active pair's kernel factor
//! ∂W/∂r / r beside the list (`NeighbourList::kernel_factor`, while that array fits in L2) and
//! pass 2 reads it instead of evaluating the square root and the kernel again — the same
//! values, so the same sums. Pass 1 skips the arithmetic of blocks that lie wholly in the skin
//! (the tail of a list partitioned at the previous step). The kernel is evaluated branch-free
//! (both cubic-spline pieces computed, one selected), the skin pairs (r ≥ h) and the padding of
//! the last block are masked out, and 1/r and the other reciprocals come from the 14-bit
//! hardware estimates refined by two Newton steps (no division or square root per pair).
//!
//! Pass 1 also partitions each list in place, neighbours inside the support first (in their
//! previous order, then the skin pairs in theirs), and returns how many there are; pass 2, at
//! the same positions, sums over that prefix only — the pairs it skips are exactly those it
//! would mask out, because both passes compute r² with the same operations.
//!
//! The lane sums are reduced by a fixed tree (eight sums at a time, `reduce8`), so the result
//! does not depend on the number of threads; it equals the plain loops beside each dispatch
//! (`kinematics`, `forces`, `formulation::total_lagrangian`) to round-off (tested in
//! `tests/integration/optimised_step.rs`; the primitives have unit tests in [`avx512`]).
//!
//! The total-Lagrangian sums have their own two loops here (`tl_deformation_rate_sums`,
//! `tl_force_sums`): their reference gradients are stored per pair, one array per component,
//! so a block loads them directly; the neighbours' data are gathered.
//!
//! [`avx2`] holds the same four pair loops and the search scan in blocks of 4 (one 256-bit register of f64; x86-64
//! with AVX2 and FMA, [`Backend::Avx2`], chosen only explicitly): the same records, kernel
//! constants and kernel, the same list partition (done by lane from the compare's bits, as AVX2
//! has no compress store) and kernel factors, reciprocal square roots from the f32 estimate with
//! three Newton steps, and a fixed-tree reduction four sums at a time (`reduce4`). Its sums equal
//! the plain loops' to round-off (the same tests); its search scan selects the same neighbours as
//! the scalar one, bit for bit.

#[cfg(target_arch = "x86_64")]
pub mod avx2;
#[cfg(target_arch = "x86_64")]
pub mod avx512;
#[cfg(all(test, target_arch = "x86_64"))]
mod scatter_check;

use crate::kernel::{Kernel, KernelKind, PairKernel};
use crate::neighbours::NeighbourList;

/// Which pair loops a simulation runs. [`Backend::Auto`] (the default) resolves, once, at
/// set-up, to [`Backend::Avx512`] on a CPU that has it, to [`Backend::Avx2`] on one with AVX2
/// and FMA only, and to [`Backend::Plain`] elsewhere.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Backend {
    /// The fastest loops this CPU can run.
    #[default]
    Auto,
    /// The plain pair loops: the reference implementation, on every CPU.
    Plain,
    /// The AVX-512 blocks of [`avx512`] (x86-64 with AVX-512F/VL, AVX2 and FMA); requesting it
    /// on another CPU is an error at set-up, never a silent fallback.
    Avx512,
    /// The AVX2 blocks of [`avx2`] (x86-64 with AVX2 and FMA): the two updated-Lagrangian
    /// passes, the total-Lagrangian loops and the neighbour search's scan. [`Backend::Auto`]
    /// takes it on a CPU with AVX2 and FMA but without AVX-512. Refused like `Avx512` on a CPU
    /// without AVX2 and FMA.
    Avx2,
}

impl Backend {
    /// Whether this CPU can run the AVX-512 loops.
    pub fn avx512_available() -> bool {
        #[cfg(target_arch = "x86_64")]
        {
            std::arch::is_x86_feature_detected!("avx512f")
                && std::arch::is_x86_feature_detected!("avx512vl")
                && std::arch::is_x86_feature_detected!("avx2")
                && std::arch::is_x86_feature_detected!("fma")
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            false
        }
    }

    /// Whether this CPU can run the AVX2 loops.
    pub fn avx2_available() -> bool {
        #[cfg(target_arch = "x86_64")]
        {
            std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            false
        }
    }

    /// The concrete backend (`Plain`, `Avx512` or `Avx2`), or `None` if `Avx512` or `Avx2` was
    /// asked for on a CPU without it.
    pub fn resolve(self) -> Option<Backend> {
        match self {
            Backend::Auto => Some(if Self::avx512_available() {
                Backend::Avx512
            } else if Self::avx2_available() {
                Backend::Avx2
            } else {
                Backend::Plain
            }),
            Backend::Plain => Some(Backend::Plain),
            Backend::Avx512 => Self::avx512_available().then_some(Backend::Avx512),
            Backend::Avx2 => Self::avx2_available().then_some(Backend::Avx2),
        }
    }

    /// What the CPU needs for this backend, for the refusal message of `resolve`'s `None`.
    pub fn requirement(self) -> &'static str {
        match self {
            Backend::Avx2 => "AVX2 and FMA",
            _ => "AVX-512F/VL, AVX2 and FMA",
        }
    }

    /// True for a resolved `Avx512` or `Avx2`: the pair passes (updated- and total-Lagrangian)
    /// and the neighbour search take their vectorised loops (D ≤ 3).
    #[inline]
    pub fn vectorised(self) -> bool {
        matches!(self, Backend::Avx512 | Backend::Avx2)
    }

    pub fn name(self) -> &'static str {
        match self {
            Backend::Auto => "auto",
            Backend::Plain => "plain",
            Backend::Avx512 => "avx512",
            Backend::Avx2 => "avx2",
        }
    }
}

/// Largest particle count (ghosts included) whose momentum factors X are packed in records
/// for the vectorised momentum loop, by default; above it the loop gathers them (64 bytes per
/// particle less, for the memory target at 1 M particles).
pub const PACKED_X_MAX_PARTICLES: usize = 1 << 19;

/// The backend's scratch: records rewritten by every pass (nothing in them outlives a pass),
/// and how many passes took which loops (so a test can tell that the fast path really ran).
#[derive(Clone, Debug)]
pub struct Scratch {
    /// Pass 1: x, v, m and V = m/ρ of every particle (ghosts included); pass 2: x, v, m, ρ.
    pub pass_records: Vec<Record>,
    /// Pass 2: the momentum factor X of every particle (then w and c in 2D).
    pub momentum_records: Vec<Record>,
    /// Pass 1's partition of the SPH lists and its kernel factors, for pass 2.
    pub active_pairs: ActivePairs,
    /// Under variable resolution, per real particle: every SPH neighbour has its support
    /// ([`own_support_only`]); rewritten at each neighbour rebuild, empty otherwise (then every
    /// particle takes the per-lane constants, which give the same sums).
    pub own_support_only: Vec<bool>,
    /// Largest particle count whose X is packed ([`PACKED_X_MAX_PARTICLES`] by default; 0:
    /// always gather, as `tests/integration/optimised_step.rs` does to check that loop too).
    pub packed_x_max_particles: usize,
    /// Passes run by the vectorised loops since set-up.
    pub vectorised_passes: u64,
    /// Passes run by the plain loops since set-up.
    pub plain_passes: u64,
}

impl Default for Scratch {
    fn default() -> Self {
        Scratch {
            pass_records: Vec::new(),
            momentum_records: Vec::new(),
            active_pairs: ActivePairs::default(),
            own_support_only: Vec::new(),
            packed_x_max_particles: PACKED_X_MAX_PARTICLES,
            vectorised_passes: 0,
            plain_passes: 0,
        }
    }
}

impl Scratch {
    /// Counts one pass by the loops it took.
    #[inline]
    pub fn count_pass(&mut self, vectorised: bool) {
        if vectorised {
            self.vectorised_passes += 1;
        } else {
            self.plain_passes += 1;
        }
    }
}

/// Kernel constants for the vectorised loops: ∂W/∂r / r = `inner`·(12 S − 8) for S ≤ ½ and
/// `outer`·(1 − S)²/r beyond (cubic spline), or `inner`·(1 − S)³ (Wendland C2), S = r/h.
#[derive(Clone, Copy, Debug, Default)]
pub struct KernelConsts {
    pub inv_h: f64,
    pub h2: f64,
    pub inner: f64,
    pub outer: f64,
}

impl<const D: usize> From<&Kernel<D>> for KernelConsts {
    fn from(k: &Kernel<D>) -> Self {
        let h = k.support_radius;
        let inv_h = 1.0 / h;
        // dW/dr = C/h · d(shape)/dS.
        let nh = k.normalisation() * inv_h;
        match k.kind {
            KernelKind::CubicSpline => KernelConsts { inv_h, h2: h * h, inner: nh * inv_h, outer: -4.0 * nh },
            KernelKind::WendlandC2 => KernelConsts { inv_h, h2: h * h, inner: -20.0 * nh * inv_h, outer: 0.0 },
        }
    }
}

/// Per-particle support radii under variable resolution (docs/theory.md §27): `support` holds
/// h_I of every particle (ghosts included, `Particles::support`); `unit` the kernel
/// constants of h = 1 m (`KernelConsts::from` of a unit kernel), which scale as
/// inner ∝ h^−(D+2), outer ∝ h^−(D+1); `viscous` whether Monaghan's ℓ applies.
#[derive(Clone, Copy, Debug)]
pub struct PairSpacing<'a> {
    pub support: &'a [f64],
    pub unit: KernelConsts,
    pub viscous: bool,
    /// Per particle (may be empty or short): true when every SPH neighbour has the particle's own
    /// support, so its blocks take one set of constants (`Scratch::own_support_only`).
    pub own_support_only: &'a [bool],
}

impl PairSpacing<'_> {
    /// Whether every neighbour of particle i has h_J = h_I (false when not recorded).
    #[inline]
    pub fn own_support_only(&self, i: usize) -> bool {
        self.own_support_only.get(i).copied().unwrap_or(false)
    }
}

/// The supports of the pairs' h_IJ for the vectorised loops under variable resolution (docs/theory.md
/// (27.1)), None for one support radius; `viscous` whether Monaghan's ℓ = ½h_IJ is wanted;
/// `own_support_only` as [`Scratch::own_support_only`].
pub fn pair_spacing<'a, const D: usize>(pairs: &PairKernel<'a, D>, viscous: bool, own_support_only: &'a [bool]) -> Option<PairSpacing<'a>> {
    pairs.variable_support().map(|support| PairSpacing {
        support,
        unit: KernelConsts::from(&Kernel::<D>::new(pairs.kernel.kind, 1.0)),
        viscous,
        own_support_only,
    })
}

/// Per particle of `lists`: whether all its neighbours have its own support radius (`support`,
/// ghosts included). Such a particle's pairs all have h_IJ = h_I, so the vectorised loops form
/// the constants of that h once per particle instead of once per block — by the per-lane
/// operations with h_J = h_I, so the sums are the same bit for bit.
pub fn own_support_only(lists: &NeighbourList, support: &[f64]) -> Vec<bool> {
    (0..lists.offsets.len().saturating_sub(1)).map(|i| lists.of(i).iter().all(|&j| support[j as usize] == support[i])).collect()
}

/// Viscosity constants (Monaghan): α, β, ℓ, 0.01 ℓ²; all zero without viscosity (the
/// `forces` module converts its `MonaghanViscosity` into these).
#[derive(Clone, Copy, Debug, Default)]
pub struct ViscConsts {
    pub alpha: f64,
    pub beta: f64,
    pub l: f64,
    pub eps_l2: f64,
}

/// The arrays the momentum pass reads (the backends' `momentum_sums_packed`; what each must
/// hold is in their safety contracts): the kernel factors pass 1 stored (`cache`, or null),
/// the records x, v, m, ρ (`rec`) and X (`xrec`), X, w, c per particle (`factor`, D² values
/// column-major; `weight`; `sound`), R of the artificial stress (`art_r`, D² values, or null
/// without it) and the body of each particle (`body`: the artificial stress acts within a body).
#[derive(Clone, Copy, Debug)]
pub struct MomentumArrays {
    pub cache: *const f64,
    pub rec: *const Record,
    pub xrec: *const Record,
    pub factor: *const f64,
    pub weight: *const f64,
    pub sound: *const f64,
    pub art_r: *const f64,
    pub body: *const u32,
}

/// The artificial stress's pair weight in the momentum pass (docs/theory.md (7.2)–(7.3)), one
/// support radius: fⁿ with f = C·shape(r/h) / W(Δp) — the plain loop's `kernel.w(r) ·
/// inv_w_spacing` — and n a whole number, raised by square-and-multiply as `f64::powi` does.
/// Unused (zero) without artificial stress.
#[derive(Clone, Copy, Debug, Default)]
pub struct ArtConsts {
    /// The kernel's C (1/m^D).
    pub norm: f64,
    /// 1/W(Δp) (m^D).
    pub inv_w: f64,
    /// n, from 1 to 16.
    pub exponent: u32,
}

/// One particle's data for a pass, packed in a 64-byte cache line so that a block of 8
/// neighbours is 8 aligned loads and an 8×8 transpose instead of one gather per quantity.
/// Pass 1: x (D), v (D), the continuity weight (m, or V under (4.4b)), V = m/ρ; pass 2: x (D), v (D), m, ρ and a second record with X
/// (D², column-major; the first 8 in 3D), then in 2D w and c.
#[repr(C, align(64))]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Record(pub [f64; 8]);

/// What the vectorised pass 1 records of the SPH lists it partitions in place (the neighbours
/// inside the kernel support moved to the front of each list): how many there are, and their
/// kernel factors, valid for the positions of that pass — the momentum pass of the same step
/// sums over that prefix only. Empty (no partition: whole lists) after the plain pass 1 and
/// after every neighbour rebuild.
#[derive(Clone, Debug, Default)]
pub struct ActivePairs {
    /// Number of neighbours inside the support at the front of each list, or empty.
    pub active: Vec<u32>,
    /// ∂W/∂r / r (1/m^(D+2)) of every pair of the active prefixes, at the same positions as the
    /// list's indices; empty when not stored (the plain loops, or lists too long for the array
    /// to stay in cache: `kinematics::KERNEL_FACTOR_CACHE_BYTES`).
    pub kernel_factor: Vec<f64>,
}

impl ActivePairs {
    /// Forgets the partition (the lists were rebuilt), freeing its memory.
    pub fn reset(&mut self) {
        *self = ActivePairs::default();
    }
    /// The neighbours of i that were inside the support at the last partition of `list` (the
    /// whole list when it is not partitioned).
    #[inline]
    pub fn of<'a>(&self, list: &'a NeighbourList, i: usize) -> &'a [u32] {
        let start = list.offsets[i];
        match self.active.get(i) {
            Some(&n) => &list.indices[start..start + n as usize],
            None => &list.indices[start..list.offsets[i + 1]],
        }
    }
    /// The kernel factors stored with [`ActivePairs::of`]`(list, i)`, if pass 1 stored them.
    #[inline]
    pub fn kernel_factors_of(&self, list: &NeighbourList, i: usize) -> Option<&[f64]> {
        let start = list.offsets[i];
        match self.active.get(i) {
            Some(&n) if !self.kernel_factor.is_empty() => Some(&self.kernel_factor[start..start + n as usize]),
            _ => None,
        }
    }
}
