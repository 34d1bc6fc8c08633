//! The scene file as written: serde structs that mirror the TOML tables one to one.
//!
//! Every struct rejects unknown keys (`deny_unknown_fields`), so a misspelt key is an error and
//! never silently ignored. Optional keys carry the defaults documented on each field (and in
//! `scenes/README.md`). Names that select a model (`kernel`, `hardening`, `type`, …) are serde
//! enums (`rename_all`), so an unknown name is refused while the file is read, with the allowed
//! names; the shape tables, whose keys depend on their `type`, are read by [`shape`]. Range
//! checks and checks across fields are left to [`super::validate`], which turns this raw form
//! into the typed [`super::Scene`]; [`super::read`] reads the text into it.
//!
//! Vectors are `Vec<f64>`: 2D scenes write two components (a third may be given), 3D scenes
//! exactly three; the validator checks the length against `dimension`. Units are SI.

pub mod shape;

pub use shape::{BoxFile, CylinderFile, ShapeFile, ShapeKind, ShapeTable, ShellFile, SphereFile, TubeFile};

use super::{ContactModel, DensityRate, Formulation, HourglassScaling, PlaneMode, Reorder};
use indexmap::IndexMap;
use serde::Deserialize;

/// Default `run.cfl`.
pub const DEFAULT_CFL: f64 = 0.3;
/// Default `run.max_steps`.
pub const DEFAULT_MAX_STEPS: u64 = 100_000_000;
/// Default `sph.kernel`.
pub const DEFAULT_KERNEL: Kernel = Kernel::CubicSpline;
/// Default `sph.support_ratio` (h / dx).
pub const DEFAULT_SUPPORT_RATIO: f64 = 2.4;
/// Default `run.max_snapshots`: 10 000 snapshots, far above any shipped scene (≤ 61) and
/// below what fills a disk by mistake (an `output_interval` typed in the wrong unit).
pub const DEFAULT_MAX_SNAPSHOTS: u64 = 10_000;
/// Default `sph.max_neighbours`: the expected neighbours per particle above which a scene is
/// refused. A uniform lattice at the default support ratio and skin (search radius
/// 2.4 · 1.1 = 2.64 dx) has 20 in 2D and 80 in 3D; 500 is ~6× the 3D count, where a step costs
/// ~6× as much per particle: beyond it a scene is almost surely mixing spacings (h comes from
/// the coarsest body) rather than asking for it.
pub const DEFAULT_MAX_NEIGHBOURS: u64 = 500;
/// Default `sph.skin` (fraction of h).
pub const DEFAULT_SKIN: f64 = 0.1;
/// Default `sph.artificial_viscosity.alpha` (Monaghan's linear term).
pub const DEFAULT_AV_ALPHA: f64 = 1.0;
/// Default `sph.artificial_viscosity.beta` (Monaghan's quadratic term).
pub const DEFAULT_AV_BETA: f64 = 2.0;
/// Default `sph.artificial_stress.epsilon` (Gray–Monaghan–Swift 2001).
pub const DEFAULT_AS_EPSILON: f64 = 0.3;
/// Default `sph.artificial_stress.exponent`.
pub const DEFAULT_AS_EXPONENT: f64 = 4.0;
/// Default `contact.model`.
pub const DEFAULT_CONTACT_MODEL: ContactModel = ContactModel::Penalty;
/// Default `contact.stiffness` (penalty factor κ).
pub const DEFAULT_CONTACT_STIFFNESS: f64 = 1.0;
/// Default `plane` of 2D scenes.
pub const DEFAULT_PLANE: PlaneMode = PlaneMode::Strain;
/// Default `materials.<name>.plasticity.integrator`.
pub const DEFAULT_INTEGRATOR: Integrator = Integrator::RadialReturn;

/// The whole file.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneFile {
    /// Scene name; output goes to `out/<name>/`.
    pub name: String,
    /// 2 or 3.
    pub dimension: i64,
    /// 2D only: `"strain"` (default) or `"stress"`.
    pub plane: Option<PlaneMode>,
    pub run: RunFile,
    /// Optional: every key has a default.
    #[serde(default)]
    pub sph: SphFile,
    /// Optional: every key has a default.
    #[serde(default)]
    pub contact: ContactFile,
    /// `[materials.<name>]` tables, in file order.
    pub materials: IndexMap<String, MaterialFile>,
    /// `[[bodies]]`, at least one.
    pub bodies: Vec<BodyFile>,
    #[serde(default)]
    pub boundaries: Vec<BoundaryFile>,
    #[serde(default)]
    pub symmetry: Vec<SymmetryFile>,
    #[serde(default)]
    pub probes: Vec<ProbeFile>,
    /// `[[walls]]`: rigid planes with friction.
    #[serde(default)]
    pub walls: Vec<WallFile>,
    /// Optional: the instability detectors' bounds; every key has a default.
    #[serde(default)]
    pub stability: StabilityFile,
}

/// `[run]`: time control.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunFile {
    /// End time (s), > 0.
    pub end_time: f64,
    /// Output cadence (s), > 0.
    pub output_interval: f64,
    /// Courant number in (0, 1]; default [`DEFAULT_CFL`].
    #[serde(default = "default_cfl")]
    pub cfl: f64,
    /// Fixed time step (s), > 0; default: the stable step from `cfl`.
    pub dt: Option<f64>,
    /// Accept a fixed `dt` above the stable limit; default false.
    #[serde(default)]
    pub allow_unstable_dt: bool,
    /// Mass-proportional damping (1/s), ≥ 0; default 0.
    #[serde(default)]
    pub damping: f64,
    /// Safety limit on the number of steps, ≥ 1; default [`DEFAULT_MAX_STEPS`].
    #[serde(default = "default_max_steps")]
    pub max_steps: i64,
    /// Largest number of snapshots the run may write (end_time / output_interval + 1), ≥ 1;
    /// default [`DEFAULT_MAX_SNAPSHOTS`]. A validation limit only (not kept in the scene).
    #[serde(default = "default_max_snapshots")]
    pub max_snapshots: i64,
    /// Largest estimated output (bytes: snapshots and CSV rows), > 0; default
    /// [`crate::resources::DEFAULT_MAX_OUTPUT_BYTES`]. A validation limit only.
    #[serde(default = "default_max_output_bytes")]
    pub max_output_bytes: f64,
}

fn default_max_output_bytes() -> f64 {
    crate::resources::DEFAULT_MAX_OUTPUT_BYTES
}

/// `sph.kernel` (the file's names of [`crate::kernel::KernelKind`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Kernel {
    CubicSpline,
    WendlandC2,
}

/// `[sph]`: method settings.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SphFile {
    /// `"cubic_spline"` (default) or `"wendland_c2"`.
    #[serde(default = "default_kernel")]
    pub kernel: Kernel,
    /// h / dx in [1.2, 4]; default [`DEFAULT_SUPPORT_RATIO`].
    #[serde(default = "default_support_ratio")]
    pub support_ratio: f64,
    /// Bonet–Lok gradient correction; default true.
    #[serde(default = "default_true")]
    pub gradient_correction: bool,
    /// Verlet skin as a fraction of h in [0, 1]; default [`DEFAULT_SKIN`].
    #[serde(default = "default_skin")]
    pub skin: f64,
    /// Largest expected number of neighbours per particle, ≥ 1; default
    /// [`DEFAULT_MAX_NEIGHBOURS`]. A validation limit only (not kept in the scene).
    #[serde(default = "default_max_neighbours")]
    pub max_neighbours: i64,
    /// Present: Monaghan artificial viscosity on.
    pub artificial_viscosity: Option<ArtificialViscosityFile>,
    /// Present: Gray–Monaghan–Swift artificial stress on.
    pub artificial_stress: Option<ArtificialStressFile>,
    /// `"updated_lagrangian"` (default, the paper's) or `"total_lagrangian"`.
    #[serde(default)]
    pub formulation: Formulation,
    /// Hourglass-control coefficient α in [0, 100] (Ganzenmüller 2015), total-Lagrangian only;
    /// default 0.
    #[serde(default)]
    pub hourglass_control: f64,
    /// `"auto"` (default), `"off"` or `"always"`: when the particles are re-sorted into
    /// spatial order at a neighbour rebuild (see `scene::Reorder`).
    #[serde(default)]
    pub reorder: Reorder,
    /// `"elastic"` (default) or `"tangent"`: the hourglass modulus (total-Lagrangian only).
    #[serde(default)]
    pub hourglass_scaling: HourglassScaling,
    /// `"continuity"` (default) or `"strain_rate"`: how ρ is advanced (updated-Lagrangian only).
    #[serde(default)]
    pub density_rate: DensityRate,
    /// Present: Shepard smoothing of the stress on (updated-Lagrangian only).
    pub stress_smoothing: Option<StressSmoothingFile>,
    /// Present: hourglass control of the updated-Lagrangian sums on.
    pub ul_hourglass: Option<UlHourglassFile>,
    /// Refined zones: h graded to the coarser lattice near its interface (docs/theory.md
    /// (27.8)); default false.
    #[serde(default)]
    pub graded_support: bool,
    /// Present: the non-local plastic multiplier (23.8) on (updated-Lagrangian only).
    pub nonlocal_plasticity: Option<NonlocalPlasticityFile>,
}

/// `[sph.nonlocal_plasticity]`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NonlocalPlasticityFile {
    /// θ in (0, 1].
    pub weight: f64,
}

/// `[sph.ul_hourglass]`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UlHourglassFile {
    /// α in (0, 100].
    pub alpha: f64,
    /// `"tangent"` (default) or `"elastic"`.
    #[serde(default = "default_ul_hourglass_scaling")]
    pub scaling: HourglassScaling,
}

fn default_ul_hourglass_scaling() -> HourglassScaling {
    HourglassScaling::Tangent
}

/// `[sph.stress_smoothing]`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StressSmoothingFile {
    /// θ in (0, 1].
    pub weight: f64,
    /// Steps between smoothings, ≥ 1; default 1.
    #[serde(default = "default_smoothing_interval")]
    pub interval: i64,
}

fn default_smoothing_interval() -> i64 {
    1
}

impl Default for SphFile {
    fn default() -> Self {
        SphFile {
            kernel: DEFAULT_KERNEL,
            support_ratio: DEFAULT_SUPPORT_RATIO,
            gradient_correction: true,
            skin: DEFAULT_SKIN,
            max_neighbours: DEFAULT_MAX_NEIGHBOURS as i64,
            artificial_viscosity: None,
            artificial_stress: None,
            formulation: Formulation::default(),
            hourglass_control: 0.0,
            reorder: Reorder::default(),
            hourglass_scaling: HourglassScaling::default(),
            density_rate: DensityRate::default(),
            stress_smoothing: None,
            ul_hourglass: None,
            graded_support: false,
            nonlocal_plasticity: None,
        }
    }
}

/// Default `stability.energy_balance` (|balance error| (16.8) that stops a run).
pub const DEFAULT_ENERGY_BALANCE: f64 = 0.05;
/// Default `stability.negative_energy` (strain energy or plastic dissipation below −this·E_scale).
pub const DEFAULT_NEGATIVE_ENERGY: f64 = 0.01;
/// Default `stability.speed_factor` (speed limit = factor · largest set speed + wave speed).
pub const DEFAULT_SPEED_FACTOR: f64 = 10.0;
/// Default `stability.min_density_ratio` (ρ/ρ₀).
pub const DEFAULT_MIN_DENSITY_RATIO: f64 = 0.5;
/// Default `stability.max_density_ratio` (ρ/ρ₀).
pub const DEFAULT_MAX_DENSITY_RATIO: f64 = 2.0;
/// Default `stability.clump_distance` (fraction of dx).
pub const DEFAULT_CLUMP_DISTANCE: f64 = 0.5;
/// Default `stability.clump_fraction` (share of a body's particles).
pub const DEFAULT_CLUMP_FRACTION: f64 = 0.05;

/// `[stability]`: bounds of the instability detectors (docs/theory.md §15, (15.4)–(15.9)).
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct StabilityFile {
    /// Largest |energy-balance error| (16.8), in (0, 1].
    pub energy_balance: f64,
    /// Tolerance on negative strain energy / plastic dissipation, fraction of E_scale, in (0, 1].
    pub negative_energy: f64,
    /// Speed limit factor on the largest initial or prescribed speed, > 0.
    pub speed_factor: f64,
    /// Smallest ρ/ρ₀, in (0, 1).
    pub min_density_ratio: f64,
    /// Largest ρ/ρ₀, > 1.
    pub max_density_ratio: f64,
    /// A same-body pair closer than this fraction of dx is clumped, in (0, 1].
    pub clump_distance: f64,
    /// Share of a body's particles clumped that stops the run, in (0, 1].
    pub clump_fraction: f64,
}

impl Default for StabilityFile {
    fn default() -> Self {
        let d = super::Stability::default();
        StabilityFile {
            energy_balance: d.energy_balance,
            negative_energy: d.negative_energy,
            speed_factor: d.speed_factor,
            min_density_ratio: d.min_density_ratio,
            max_density_ratio: d.max_density_ratio,
            clump_distance: d.clump_distance,
            clump_fraction: d.clump_fraction,
        }
    }
}

/// `[sph.artificial_viscosity]`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ArtificialViscosityFile {
    /// Linear coefficient, ≥ 0; default [`DEFAULT_AV_ALPHA`].
    #[serde(default = "default_av_alpha")]
    pub alpha: f64,
    /// Quadratic coefficient, ≥ 0; default [`DEFAULT_AV_BETA`].
    #[serde(default = "default_av_beta")]
    pub beta: f64,
}

/// `[sph.artificial_stress]`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ArtificialStressFile {
    /// ε in [0, 1]; default [`DEFAULT_AS_EPSILON`].
    #[serde(default = "default_as_epsilon")]
    pub epsilon: f64,
    /// Exponent n > 0; default [`DEFAULT_AS_EXPONENT`].
    #[serde(default = "default_as_exponent")]
    pub exponent: f64,
}

/// `[contact]`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ContactFile {
    /// `"penalty"` (default), `"sph"` or `"none"`.
    #[serde(default = "default_contact_model")]
    pub model: ContactModel,
    /// Penalty factor κ > 0; default [`DEFAULT_CONTACT_STIFFNESS`]. Only used by `"penalty"`.
    #[serde(default = "default_contact_stiffness")]
    pub stiffness: f64,
    /// Coulomb coefficient µ ≥ 0 (0: frictionless); given, the penalty contact acts along the
    /// surface normals (docs/theory.md (14.14)–(14.19)); absent, along each pair's direction
    /// (13.1). Only used by `"penalty"`.
    #[serde(default)]
    pub friction: Option<f64>,
}

impl Default for ContactFile {
    fn default() -> Self {
        ContactFile { model: DEFAULT_CONTACT_MODEL, stiffness: DEFAULT_CONTACT_STIFFNESS, friction: None }
    }
}

/// `[materials.<name>]`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MaterialFile {
    /// Reference density ρ0 (kg/m³), > 0.
    pub density: f64,
    /// E (Pa), > 0.
    pub youngs_modulus: f64,
    /// ν in (−1, 0.5).
    pub poisson_ratio: f64,
    /// Present: von Mises elastic-plastic; absent: elastic.
    pub plasticity: Option<PlasticityFile>,
}

/// `materials.<name>.plasticity.hardening`: the law, whose parameters are separate keys.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum HardeningLaw {
    Power,
    Linear,
    Perfect,
}

/// `materials.<name>.plasticity.integrator` (the file's names of
/// [`crate::material::PlasticIntegrator`]); the snake-case spellings are accepted too.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Integrator {
    #[serde(alias = "radial_return")]
    RadialReturn,
    #[serde(alias = "dp_matrix")]
    DpMatrix,
}

/// `[materials.<name>.plasticity]`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlasticityFile {
    /// Initial yield stress σy (Pa), > 0.
    pub yield_stress: f64,
    /// `"power"` | `"linear"` | `"perfect"`.
    pub hardening: HardeningLaw,
    /// Power law C > 0 (required by and only allowed with `"power"`).
    pub hardening_c: Option<f64>,
    /// Power law n ≥ 1 (required by and only allowed with `"power"`).
    pub hardening_n: Option<f64>,
    /// Linear H' ≥ 0 (Pa) (required by and only allowed with `"linear"`).
    pub hardening_modulus: Option<f64>,
    /// `"radial-return"` (default) | `"dp-matrix"`.
    #[serde(default = "default_integrator")]
    pub integrator: Integrator,
    /// Equivalent plastic strain at failure ε̄f > 0 (docs/theory.md §26); absent: no failure.
    pub failure_strain: Option<f64>,
}

/// A coordinate axis named in the file: `"x"`, `"y"` or `"z"` (the validator refuses `"z"` in
/// 2D).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Axis {
    X,
    Y,
    Z,
}

impl Axis {
    /// 0, 1 or 2.
    pub fn index(self) -> usize {
        match self {
            Axis::X => 0,
            Axis::Y => 1,
            Axis::Z => 2,
        }
    }
}

/// `[[bodies]]`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BodyFile {
    /// Unique body name.
    pub name: String,
    /// Key of a `[materials.<name>]` table.
    pub material: String,
    /// Lattice spacing dx (m), > 0.
    pub spacing: f64,
    /// Read by [`ShapeTable::read`] once its `type` is known.
    pub shape: ShapeTable,
    /// Rigid body: moves with `velocity`, carries no stress; default false.
    #[serde(default)]
    pub rigid: bool,
    /// Uniform initial (rigid: prescribed) velocity (m/s); default 0.
    pub velocity: Option<Vec<f64>>,
    /// Non-uniform initial velocity (alternative to `velocity`).
    pub initial_velocity: Option<InitialVelocityFile>,
    /// `[[bodies.refine]]`: zones filled at a finer spacing (docs/theory.md §27); default none.
    #[serde(default)]
    pub refine: Vec<RefineFile>,
}

/// `[[bodies.refine]]`: `region = { min = [..], max = [..] }` filled at `spacing` (m).
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RefineFile {
    pub region: RegionFile,
    pub spacing: f64,
}

/// `bodies[i].initial_velocity.type`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum InitialVelocityKind {
    CantileverMode,
}

/// `[bodies.initial_velocity]`: one flat table; `type` decides which keys are required.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InitialVelocityFile {
    /// `"cantilever_mode"`.
    #[serde(rename = "type")]
    pub kind: InitialVelocityKind,
    /// cantilever_mode: V_f (m/s).
    pub amplitude: Option<f64>,
    /// cantilever_mode: x of the clamped end (m).
    pub clamp_x: Option<f64>,
    /// cantilever_mode: free length L (m), > 0.
    pub length: Option<f64>,
}

/// `boundaries[i].type`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum BoundaryType {
    Fixed,
    Velocity,
    Traction,
    Pressure,
}

/// `[[boundaries]]`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoundaryFile {
    /// `"fixed"` | `"velocity"` | `"traction"` | `"pressure"`.
    #[serde(rename = "type")]
    pub kind: BoundaryType,
    /// Name of a body.
    pub body: String,
    pub region: RegionFile,
    /// velocity: prescribed velocity (m/s).
    pub velocity: Option<Vec<f64>>,
    /// velocity: which components are prescribed (`"x"`, `"y"`, `"z"`); default all.
    pub components: Option<Vec<Axis>>,
    /// traction: surface traction (Pa).
    pub traction: Option<Vec<f64>>,
    /// pressure: pressure on the surface particles in the region, along their inward normal (Pa).
    pub pressure: Option<f64>,
    /// pressure: also limit the region to a ball (or, with `axis`, a cylinder) around `centre`;
    /// default none.
    pub within: Option<WithinFile>,
    /// velocity, traction, pressure: time ramp; default none.
    pub ramp: Option<RampFile>,
}

/// `region = { min = [..], max = [..] }`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RegionFile {
    pub min: Vec<f64>,
    pub max: Vec<f64>,
}

/// `within = { centre = [..], radius = .., axis = ".." }` of a pressure boundary.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WithinFile {
    /// Centre (m).
    pub centre: Vec<f64>,
    /// Radius (m), > 0.
    pub radius: f64,
    /// 3D: distance from the line through `centre` along this axis instead of from the point.
    pub axis: Option<Axis>,
}

/// `boundaries[i].ramp.shape`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum RampShape {
    None,
    Linear,
    Smooth,
}

/// `ramp = { shape = "..", duration = .. }`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RampFile {
    /// `"none"` | `"linear"` | `"smooth"`.
    pub shape: RampShape,
    /// Ramp time (s): > 0 for linear and smooth; ignored (but ≥ 0) for none.
    pub duration: Option<f64>,
}

/// `[[symmetry]]`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SymmetryFile {
    /// Plane normal: `"x"` | `"y"` | `"z"` (3D only).
    pub axis: Axis,
    /// Plane position along the axis (m).
    pub position: f64,
}

/// `[[walls]]`: a rigid plane that pushes particles back along its normal (docs/theory.md
/// (14.11)–(14.13)).
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WallFile {
    /// A point of the plane (m).
    pub point: Vec<f64>,
    /// Normal pointing to the side the bodies are on (any length > 0).
    pub normal: Vec<f64>,
    /// Coulomb friction coefficient µ ≥ 0; default 0 (frictionless).
    #[serde(default)]
    pub friction: f64,
}

/// `[[probes]]`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProbeFile {
    /// Unique probe name.
    pub name: String,
    /// Point (m).
    pub point: Vec<f64>,
}

fn default_cfl() -> f64 {
    DEFAULT_CFL
}
fn default_max_steps() -> i64 {
    DEFAULT_MAX_STEPS as i64
}
fn default_max_snapshots() -> i64 {
    DEFAULT_MAX_SNAPSHOTS as i64
}
fn default_max_neighbours() -> i64 {
    DEFAULT_MAX_NEIGHBOURS as i64
}
fn default_kernel() -> Kernel {
    DEFAULT_KERNEL
}
fn default_support_ratio() -> f64 {
    DEFAULT_SUPPORT_RATIO
}
fn default_true() -> bool {
    true
}
fn default_skin() -> f64 {
    DEFAULT_SKIN
}
fn default_av_alpha() -> f64 {
    DEFAULT_AV_ALPHA
}
fn default_av_beta() -> f64 {
    DEFAULT_AV_BETA
}
fn default_as_epsilon() -> f64 {
    DEFAULT_AS_EPSILON
}
fn default_as_exponent() -> f64 {
    DEFAULT_AS_EXPONENT
}
fn default_contact_model() -> ContactModel {
    DEFAULT_CONTACT_MODEL
}
fn default_contact_stiffness() -> f64 {
    DEFAULT_CONTACT_STIFFNESS
}
fn default_integrator() -> Integrator {
    DEFAULT_INTEGRATOR
}
