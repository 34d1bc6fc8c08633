//! Scenes: the TOML schema (`schema`), its reading from text with the field path of a refusal
//! (`read`), its validation into the typed [`Scene`] below with errors that name the file, the
//! field and the allowed range (`validate`), and the lattice fill of shapes and selection of
//! regions (`geometry`), the mirror planes of a scene and its reduced model (`symmetry`). See `scenes/README.md` for the file format.

pub mod geometry;
pub mod read;
pub mod refine;
pub mod schema;
pub mod symmetry;
pub mod validate;

use crate::kernel::KernelKind;
use crate::material::Material;
use serde::Deserialize;
use std::path::{Path, PathBuf};

pub use validate::{load, load_checked, parse, parse_bytes, parse_checked};

/// 2D kinematic assumption (ignored in 3D); `plane = "strain"` or `"stress"` in the file.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum PlaneMode {
    Strain,
    Stress,
}

/// Time ramp r(t) ∈ [0, 1] applied to prescribed velocities and tractions.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Ramp {
    /// r = 1 from t = 0.
    None,
    /// r = min(t / duration, 1).
    Linear { duration: f64 },
    /// r = smoothstep: 3τ² − 2τ³ with τ = min(t / duration, 1).
    Smooth { duration: f64 },
}

impl Ramp {
    pub fn value(&self, t: f64) -> f64 {
        match *self {
            Ramp::None => 1.0,
            Ramp::Linear { duration } => (t / duration).clamp(0.0, 1.0),
            Ramp::Smooth { duration } => {
                let tau = (t / duration).clamp(0.0, 1.0);
                tau * tau * (3.0 - 2.0 * tau)
            }
        }
    }
}

/// Axis-aligned box [min, max] (inclusive) in scene coordinates (m); only the first D
/// components are used in D dimensions.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Region {
    pub min: [f64; 3],
    pub max: [f64; 3],
}

impl Region {
    /// True if the first `dim` components of `p` lie in [min, max], inclusive with a relative
    /// tolerance of [`geometry::REGION_TOLERANCE`] (so a face written at a lattice coordinate,
    /// e.g. the top layer z = 9.5 mm of a 1 mm lattice, selects that layer despite round-off).
    pub fn contains(&self, p: &[f64], dim: usize) -> bool {
        (0..dim).all(|k| {
            let (lo, hi) = (self.min[k], self.max[k]);
            let tol = geometry::REGION_TOLERANCE * lo.abs().max(hi.abs()).max(hi - lo);
            p[k] >= lo - tol && p[k] <= hi + tol
        })
    }
}

/// A shape filled with particles on a cell-centred lattice. Vectors are 3-component; in 2D
/// the third component is ignored.
#[derive(Clone, Debug, PartialEq)]
pub enum Shape {
    Box {
        min: [f64; 3],
        max: [f64; 3],
    },
    /// 2D: a disc (axis and length ignored; the validator stores axis = 2, length = 0).
    /// 3D: a solid cylinder along `axis` (0, 1, 2) centred at `centre`, of total `length`.
    Cylinder {
        centre: [f64; 3],
        axis: usize,
        radius: f64,
        length: f64,
    },
    /// A pipe: as the cylinder, between `inner_radius` and `outer_radius` (2D: a ring, axis = 2,
    /// length = 0). `keep_positive[k]`: only the sites with x_k > centre_k (never the axis).
    Tube {
        centre: [f64; 3],
        axis: usize,
        inner_radius: f64,
        outer_radius: f64,
        length: f64,
        keep_positive: [bool; 3],
    },
    /// 2D: a disc; 3D: a ball.
    Sphere {
        centre: [f64; 3],
        radius: f64,
    },
    /// 3D: a hollow sphere between `inner_radius` and `outer_radius`; 2D: a ring.
    /// `keep_positive[k]`: only the sites with x_k > centre_k.
    Shell {
        centre: [f64; 3],
        inner_radius: f64,
        outer_radius: f64,
        keep_positive: [bool; 3],
    },
}

/// Initial velocity of a body.
#[derive(Clone, Debug, PartialEq)]
pub enum InitialVelocity {
    /// The same velocity for every particle (m/s).
    Uniform([f64; 3]),
    /// First cantilever mode of docs/theory.md (19.3) (oscillating plate): v_y(x) with kL = 1.875,
    /// zero for x < clamp_x; x measured from clamp_x.
    CantileverMode { amplitude: f64, clamp_x: f64, length: f64 },
}

#[derive(Clone, Debug, PartialEq)]
pub struct Body {
    pub name: String,
    /// Index into [`Scene::materials`].
    pub material: usize,
    /// Lattice spacing dx (m).
    pub spacing: f64,
    pub shape: Shape,
    /// Rigid: moves with `velocity` (prescribed, constant) and carries no stress.
    pub rigid: bool,
    pub initial_velocity: InitialVelocity,
    /// Refined zones (`[[bodies.refine]]`, docs/theory.md §27); empty: one lattice.
    pub refine: Vec<refine::Refine>,
}

impl Body {
    /// The body's initial particle positions: [`geometry::fill`] of its shape at its spacing
    /// (the same lattice the validator checked), x fastest, then y, then z; then the sites of
    /// its refined zones ([`refine::fill`]).
    pub fn particles(&self, dim: usize) -> Vec<[f64; 3]> {
        if self.refine.is_empty() {
            return geometry::fill(&self.shape, self.spacing, dim);
        }
        self.lattice(dim).0
    }

    /// The particle count of each of the body's lattices, `(spacing, count)`, from the volumes
    /// alone (before filling, for the resource estimate, docs/theory.md (24.1)): the body's own
    /// lattice first, then one entry per refined zone ([`refine::estimated_counts`]).
    pub fn estimated_counts(&self, dim: usize) -> Vec<(f64, f64)> {
        if self.refine.is_empty() {
            vec![(self.spacing, geometry::estimated_count(&self.shape, self.spacing, dim))]
        } else {
            refine::estimated_counts(&self.shape, self.spacing, &self.refine, dim)
        }
    }

    /// The particle positions of [`Self::particles`] and each one's lattice spacing (m).
    pub fn lattice(&self, dim: usize) -> (Vec<[f64; 3]>, Vec<f64>) {
        refine::fill(&self.shape, self.spacing, &self.refine, dim)
    }
}

#[derive(Clone, Debug, PartialEq)]
pub enum BoundaryKind {
    /// Velocity held at zero.
    Fixed,
    /// Velocity components `components` (mask over x, y, z) prescribed to ramp(t)·velocity.
    Velocity { velocity: [f64; 3], components: [bool; 3] },
    /// Surface traction ramp(t)·traction (Pa) on the selected surface particles, each taking a
    /// share dx^(D−1) of the surface.
    Traction { traction: [f64; 3] },
    /// Pressure ramp(t)·pressure (Pa) along the inward normal of the surface particles in the
    /// region, normal and area from the particle distribution (docs/theory.md (14.7)–(14.9)).
    Pressure { pressure: f64, within: Option<Within> },
}

/// A ball (or, with `axis`, a cylinder about the line through `centre`) that limits a
/// pressure boundary's region: the bore of a vessel is the part of a box region near its
/// centre.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Within {
    pub centre: [f64; 3],
    /// Radius (m).
    pub radius: f64,
    /// 0, 1, 2, or 3 for none (distance from the point).
    pub axis: usize,
}

impl Within {
    /// True if the first `dim` components of `p` lie within the radius (relative tolerance
    /// [`geometry::REGION_TOLERANCE`]).
    pub fn contains(&self, p: &[f64], dim: usize) -> bool {
        let d2: f64 = (0..dim).filter(|&k| k != self.axis).map(|k| (p[k] - self.centre[k]).powi(2)).sum();
        d2.sqrt() <= self.radius * (1.0 + geometry::REGION_TOLERANCE)
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct Boundary {
    pub kind: BoundaryKind,
    /// Index into [`Scene::bodies`].
    pub body: usize,
    pub region: Region,
    pub ramp: Ramp,
}

impl Boundary {
    /// Indices of the particles of its body (as returned by [`Body::particles`]) that the
    /// boundary acts on: [`geometry::select`] of its region.
    pub fn select(&self, body_particles: &[[f64; 3]], dim: usize) -> Vec<usize> {
        geometry::select(body_particles, &self.region, dim)
    }
}

/// Mirror plane x_axis = position; mirror ghost particles enforce symmetry.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SymmetryPlane {
    pub axis: usize,
    pub position: f64,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Probe {
    pub name: String,
    pub point: [f64; 3],
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ArtificialViscosity {
    pub alpha: f64,
    pub beta: f64,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ArtificialStress {
    /// ε of Gray–Monaghan–Swift (typically 0.3).
    pub epsilon: f64,
    /// Exponent n of f = (W(r)/W(dx))^n (typically 4).
    pub exponent: f64,
}

/// `contact.model = "penalty"`, `"sph"` or `"none"` in the file.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ContactModel {
    /// Penalty force between particles of different bodies closer than their spacing; only pushes.
    Penalty,
    /// The paper's: bodies see each other through the SPH sums (glues, transmits tension).
    Sph,
    /// Bodies do not interact.
    None,
}

#[derive(Clone, Debug, PartialEq)]
pub struct SphSettings {
    pub kernel: KernelKind,
    /// h / dx.
    pub support_ratio: f64,
    pub gradient_correction: bool,
    /// Verlet skin as a fraction of h.
    pub skin: f64,
    pub artificial_viscosity: Option<ArtificialViscosity>,
    pub artificial_stress: Option<ArtificialStress>,
    pub formulation: Formulation,
    /// Hourglass-control coefficient α (dimensionless; total-Lagrangian only).
    pub hourglass_control: f64,
    /// When the real particles are re-sorted into spatial order (cache locality).
    pub reorder: Reorder,
    /// Which modulus the hourglass force uses per particle (total-Lagrangian only).
    pub hourglass_scaling: HourglassScaling,
    /// How the density is advanced (updated-Lagrangian only).
    pub density_rate: DensityRate,
    /// Shepard smoothing of the stress (updated-Lagrangian only); `None`: off.
    pub stress_smoothing: Option<StressSmoothing>,
    /// Hourglass control of the updated-Lagrangian sums (docs/theory.md (23.4)–(23.7));
    /// `None`: off.
    pub ul_hourglass: Option<UlHourglass>,
    /// Refined zones: each fine particle's h graded to the coarser lattice's over one coarse
    /// support radius of the interface (docs/theory.md (27.8)); false: h = κ dx everywhere.
    pub graded_support: bool,
    /// Non-local plastic multiplier of the radial return (docs/theory.md (23.8)–(23.10));
    /// `None`: off (the local return).
    pub nonlocal_plasticity: Option<NonlocalPlasticity>,
}

/// `[sph.nonlocal_plasticity]`: the plastic multiplier of each particle's radial return blended
/// with the kernel average of its body's neighbourhood, Δγ ← (1 − θ) Δγ + θ ⟨Δγ⟩
/// (docs/theory.md (23.8)).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NonlocalPlasticity {
    /// θ in (0, 1] (dimensionless).
    pub weight: f64,
}

/// `[sph.ul_hourglass]`: the pair force (23.5) against the odd–even modes of the
/// updated-Lagrangian sums, with F integrated from the corrected L (23.4).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UlHourglass {
    /// α in (0, 100] (dimensionless).
    pub alpha: f64,
    /// α E, or α E_t (12.9) in yielded material.
    pub scaling: HourglassScaling,
}

/// `sph.hourglass_scaling`: the modulus of the hourglass force (docs/theory.md (12.7), (12.9)).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum HourglassScaling {
    /// α E everywhere (Ganzenmüller 2015).
    #[default]
    Elastic,
    /// α E_t in particles yielding now, E_t the uniaxial elastic-plastic tangent (12.9).
    Tangent,
}

/// `sph.density_rate`: how ρ is advanced under the updated-Lagrangian sums (docs/theory.md
/// (4.4), (4.5)).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DensityRate {
    /// The paper's SPH continuity sum (4.4).
    #[default]
    Continuity,
    /// dρ/dt = −ρ tr L with the (corrected) velocity gradient the stress update uses (4.5).
    StrainRate,
}

/// `[sph.stress_smoothing]`: σ ← (1 − θ) σ + θ ⟨σ⟩ every `interval` steps (docs/theory.md (23.2)).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StressSmoothing {
    /// θ in (0, 1].
    pub weight: f64,
    /// Steps between two smoothings, ≥ 1.
    pub interval: u64,
}

/// When the solver re-sorts the particles into spatial order at a neighbour rebuild
/// (`sph.reorder`). A re-sort changes only the order of the floating-point sums, so results
/// agree to round-off whatever the choice; the outputs name particles by their id.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Reorder {
    /// When the neighbours have drifted far apart in memory (`Simulation`'s locality trigger):
    /// never in a small-deformation run, whose set-up order is already spatial.
    #[default]
    Auto,
    /// Never: the set-up order is kept (bit-for-bit the results of a solver without re-sort).
    Off,
    /// At every neighbour rebuild (tests, and scenes known to mix).
    Always,
}

/// Which configuration the SPH sums are taken in (`sph.formulation = "updated_lagrangian"` or
/// `"total_lagrangian"`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Formulation {
    /// The paper's: kernels and neighbours in the current configuration (`forces`, `kinematics`).
    #[default]
    UpdatedLagrangian,
    /// Kernels and neighbours in the initial configuration (`total_lagrangian`).
    TotalLagrangian,
}

#[derive(Clone, Debug, PartialEq)]
pub struct RunControl {
    pub end_time: f64,
    pub output_interval: f64,
    pub cfl: f64,
    pub dt: Option<f64>,
    pub allow_unstable_dt: bool,
    /// Mass-proportional damping coefficient (1/s).
    pub damping: f64,
    pub max_steps: u64,
}

/// Bounds of the instability detectors (`[stability]`; docs/theory.md §15, (15.4)–(15.9)).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Stability {
    /// Largest |energy-balance error| (16.8) (dimensionless).
    pub energy_balance: f64,
    /// Strain energy or plastic dissipation below −this · E_scale is an instability.
    pub negative_energy: f64,
    /// Speed limit = this · (largest initial or prescribed speed) + largest wave speed.
    pub speed_factor: f64,
    /// Bounds on ρ/ρ₀ (total-Lagrangian: 1/det F).
    pub min_density_ratio: f64,
    pub max_density_ratio: f64,
    /// A same-body pair closer than this · dx is clumped.
    pub clump_distance: f64,
    /// Share of a body's particles clumped that stops the run.
    pub clump_fraction: f64,
}

impl Default for Stability {
    /// The documented defaults (`scene::schema::DEFAULT_*`).
    fn default() -> Self {
        use schema::*;
        Stability {
            energy_balance: DEFAULT_ENERGY_BALANCE,
            negative_energy: DEFAULT_NEGATIVE_ENERGY,
            speed_factor: DEFAULT_SPEED_FACTOR,
            min_density_ratio: DEFAULT_MIN_DENSITY_RATIO,
            max_density_ratio: DEFAULT_MAX_DENSITY_RATIO,
            clump_distance: DEFAULT_CLUMP_DISTANCE,
            clump_fraction: DEFAULT_CLUMP_FRACTION,
        }
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct Contact {
    pub model: ContactModel,
    /// Penalty factor κ.
    pub stiffness: f64,
    /// Coulomb coefficient µ ≥ 0 of the surface-normal penalty contact (docs/theory.md
    /// (14.14)–(14.19)); `None`: the pair-direction contact of (13.1).
    pub friction: Option<f64>,
}

/// A validated scene: every number is in range and every name resolved.
#[derive(Clone, Debug, PartialEq)]
pub struct Scene {
    /// The file it came from (for messages).
    pub file: PathBuf,
    pub name: String,
    pub dimension: usize,
    pub plane: PlaneMode,
    pub run: RunControl,
    pub sph: SphSettings,
    pub contact: Contact,
    /// Materials by name, in file order.
    pub material_names: Vec<String>,
    pub materials: Vec<Material>,
    pub bodies: Vec<Body>,
    pub boundaries: Vec<Boundary>,
    pub symmetry: Vec<SymmetryPlane>,
    pub probes: Vec<Probe>,
    pub stability: Stability,
    /// Rigid walls (`[[walls]]`), in file order.
    pub walls: Vec<Wall>,
}

/// A rigid plane through `point` with unit `normal` towards the bodies, Coulomb coefficient µ.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Wall {
    pub point: [f64; 3],
    pub normal: [f64; 3],
    pub friction: f64,
}

impl Scene {
    pub fn file(&self) -> &Path {
        &self.file
    }
}
