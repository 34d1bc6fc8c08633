//! The scene file as written: serde structs that mirror the TOML tables one to one.
//!
//! Every struct rejects unknown keys (`deny_unknown_fields`), so a misspelt key is an error and
//! never silently ignored. Optional keys carry the defaults documented on each field (and in
//! `scenes/README.md`). Names that select a model (`kernel`, `hardening`, `type`, …) are kept
//! as strings here and checked against the allowed names in [`super::validate`], which also
//! does every range check and turns this raw form into the typed [`super::Scene`].
//!
//! Vectors are `Vec<f64>`: 2D scenes write two components (a third may be given), 3D scenes
//! exactly three; the validator checks the length against `dimension`. Units are SI.

use serde::de::{Deserializer, MapAccess, Visitor};
use serde::Deserialize;
use std::fmt;
use std::marker::PhantomData;

/// Default `run.cfl`.
pub const DEFAULT_CFL: f64 = 0.3;
/// Default `run.max_steps`.
pub const DEFAULT_MAX_STEPS: u64 = 100_000_000;
/// Default `sph.kernel`.
pub const DEFAULT_KERNEL: &str = "cubic_spline";
/// Default `sph.support_ratio` (h / dx).
pub const DEFAULT_SUPPORT_RATIO: f64 = 2.4;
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
pub const DEFAULT_CONTACT_MODEL: &str = "penalty";
/// Default `contact.stiffness` (penalty factor κ).
pub const DEFAULT_CONTACT_STIFFNESS: f64 = 1.0;
/// Default `plane` of 2D scenes.
pub const DEFAULT_PLANE: &str = "strain";
/// Default `materials.<name>.plasticity.integrator`.
pub const DEFAULT_INTEGRATOR: &str = "radial-return";
/// Default `boundaries[i].ramp.shape` when the ramp table is omitted.
pub const DEFAULT_RAMP: &str = "none";

/// The whole file.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneFile {
    /// Scene name; output goes to `out/<name>/`.
    pub name: String,
    /// 2 or 3.
    pub dimension: i64,
    /// 2D only: `"strain"` (default) or `"stress"`.
    pub plane: Option<String>,
    pub run: RunFile,
    /// Optional: every key has a default.
    #[serde(default)]
    pub sph: SphFile,
    /// Optional: every key has a default.
    #[serde(default)]
    pub contact: ContactFile,
    /// `[materials.<name>]` tables, in file order.
    pub materials: NamedTables<MaterialFile>,
    /// `[[bodies]]`, at least one.
    pub bodies: Vec<BodyFile>,
    #[serde(default)]
    pub boundaries: Vec<BoundaryFile>,
    #[serde(default)]
    pub symmetry: Vec<SymmetryFile>,
    #[serde(default)]
    pub probes: Vec<ProbeFile>,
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
}

/// `[sph]`: method settings.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SphFile {
    /// `"cubic_spline"` (default) or `"wendland_c2"`.
    #[serde(default = "default_kernel")]
    pub kernel: String,
    /// h / dx in [1.2, 4]; default [`DEFAULT_SUPPORT_RATIO`].
    #[serde(default = "default_support_ratio")]
    pub support_ratio: f64,
    /// Bonet–Lok gradient correction; default true.
    #[serde(default = "default_true")]
    pub gradient_correction: bool,
    /// Verlet skin as a fraction of h in [0, 1]; default [`DEFAULT_SKIN`].
    #[serde(default = "default_skin")]
    pub skin: f64,
    /// Present: Monaghan artificial viscosity on.
    pub artificial_viscosity: Option<ArtificialViscosityFile>,
    /// Present: Gray–Monaghan–Swift artificial stress on.
    pub artificial_stress: Option<ArtificialStressFile>,
    /// `"updated_lagrangian"` (default, the paper's) or `"total_lagrangian"`.
    #[serde(default = "default_formulation")]
    pub formulation: String,
    /// Hourglass-control coefficient α in [0, 100] (Ganzenmüller 2015), total-Lagrangian only;
    /// default 0.
    #[serde(default)]
    pub hourglass_control: f64,
    /// `"auto"` (default), `"off"` or `"always"`: when the particles are re-sorted into
    /// spatial order at a neighbour rebuild (see `scene::Reorder`).
    #[serde(default = "default_reorder")]
    pub reorder: String,
}

impl Default for SphFile {
    fn default() -> Self {
        SphFile {
            kernel: default_kernel(),
            support_ratio: DEFAULT_SUPPORT_RATIO,
            gradient_correction: true,
            skin: DEFAULT_SKIN,
            artificial_viscosity: None,
            artificial_stress: None,
            formulation: default_formulation(),
            hourglass_control: 0.0,
            reorder: default_reorder(),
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
    pub model: String,
    /// Penalty factor κ > 0; default [`DEFAULT_CONTACT_STIFFNESS`]. Only used by `"penalty"`.
    #[serde(default = "default_contact_stiffness")]
    pub stiffness: f64,
}

impl Default for ContactFile {
    fn default() -> Self {
        ContactFile { model: default_contact_model(), stiffness: DEFAULT_CONTACT_STIFFNESS }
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

/// `[materials.<name>.plasticity]`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlasticityFile {
    /// Initial yield stress σy (Pa), > 0.
    pub yield_stress: f64,
    /// `"power"` | `"linear"` | `"perfect"`.
    pub hardening: String,
    /// Power law C > 0 (required by and only allowed with `"power"`).
    pub hardening_c: Option<f64>,
    /// Power law n ≥ 1 (required by and only allowed with `"power"`).
    pub hardening_n: Option<f64>,
    /// Linear H' ≥ 0 (Pa) (required by and only allowed with `"linear"`).
    pub hardening_modulus: Option<f64>,
    /// `"radial-return"` (default) | `"dp-matrix"`.
    pub integrator: Option<String>,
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
    pub shape: ShapeFile,
    /// Rigid body: moves with `velocity`, carries no stress; default false.
    #[serde(default)]
    pub rigid: bool,
    /// Uniform initial (rigid: prescribed) velocity (m/s); default 0.
    pub velocity: Option<Vec<f64>>,
    /// Non-uniform initial velocity (alternative to `velocity`).
    pub initial_velocity: Option<InitialVelocityFile>,
}

/// `[bodies.shape]`: one flat table; `type` decides which keys are required and allowed.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShapeFile {
    /// `"box"` | `"cylinder"` | `"tube"` | `"sphere"`.
    #[serde(rename = "type")]
    pub kind: String,
    /// box: lower corner (m).
    pub min: Option<Vec<f64>>,
    /// box: upper corner (m).
    pub max: Option<Vec<f64>>,
    /// cylinder, tube, sphere: centre (m).
    pub centre: Option<Vec<f64>>,
    /// cylinder, tube (3D only): `"x"` | `"y"` | `"z"`.
    pub axis: Option<String>,
    /// cylinder, sphere: radius (m), > 0.
    pub radius: Option<f64>,
    /// tube: inner radius (m), > 0.
    pub inner_radius: Option<f64>,
    /// tube: outer radius (m), > inner radius.
    pub outer_radius: Option<f64>,
    /// cylinder, tube (3D only): total length along the axis (m), > 0.
    pub length: Option<f64>,
}

/// `[bodies.initial_velocity]`: one flat table; `type` decides which keys are required.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InitialVelocityFile {
    /// `"cantilever_mode"`.
    #[serde(rename = "type")]
    pub kind: String,
    /// cantilever_mode: V_f (m/s).
    pub amplitude: Option<f64>,
    /// cantilever_mode: x of the clamped end (m).
    pub clamp_x: Option<f64>,
    /// cantilever_mode: free length L (m), > 0.
    pub length: Option<f64>,
}

/// `[[boundaries]]`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoundaryFile {
    /// `"fixed"` | `"velocity"` | `"traction"`.
    #[serde(rename = "type")]
    pub kind: String,
    /// Name of a body.
    pub body: String,
    pub region: RegionFile,
    /// velocity: prescribed velocity (m/s).
    pub velocity: Option<Vec<f64>>,
    /// velocity: which components are prescribed (`"x"`, `"y"`, `"z"`); default all.
    pub components: Option<Vec<String>>,
    /// traction: surface traction (Pa).
    pub traction: Option<Vec<f64>>,
    /// velocity, traction: time ramp; default none.
    pub ramp: Option<RampFile>,
}

/// `region = { min = [..], max = [..] }`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RegionFile {
    pub min: Vec<f64>,
    pub max: Vec<f64>,
}

/// `ramp = { shape = "..", duration = .. }`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RampFile {
    /// `"none"` | `"linear"` | `"smooth"`.
    pub shape: String,
    /// Ramp time (s): > 0 for linear and smooth; ignored (but ≥ 0) for none.
    pub duration: Option<f64>,
}

/// `[[symmetry]]`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SymmetryFile {
    /// Plane normal: `"x"` | `"y"` | `"z"` (3D only).
    pub axis: String,
    /// Plane position along the axis (m).
    pub position: f64,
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

/// A TOML table of named sub-tables (`[materials.<name>]`) in file order.
#[derive(Clone, Debug)]
pub struct NamedTables<T>(pub Vec<(String, T)>);

impl<'de, T: Deserialize<'de>> Deserialize<'de> for NamedTables<T> {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct V<T>(PhantomData<T>);
        impl<'de, T: Deserialize<'de>> Visitor<'de> for V<T> {
            type Value = NamedTables<T>;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a table of named tables")
            }
            fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Self::Value, A::Error> {
                let mut out: Vec<(String, T)> = Vec::new();
                while let Some(key) = map.next_key::<String>()? {
                    if out.iter().any(|(k, _)| *k == key) {
                        return Err(serde::de::Error::custom(format!("duplicate name `{key}`")));
                    }
                    let value = map.next_value::<T>()?;
                    out.push((key, value));
                }
                Ok(NamedTables(out))
            }
        }
        deserializer.deserialize_map(V(PhantomData))
    }
}

fn default_cfl() -> f64 {
    DEFAULT_CFL
}
fn default_max_steps() -> i64 {
    DEFAULT_MAX_STEPS as i64
}
fn default_kernel() -> String {
    DEFAULT_KERNEL.to_string()
}
fn default_support_ratio() -> f64 {
    DEFAULT_SUPPORT_RATIO
}
fn default_formulation() -> String {
    "updated_lagrangian".to_string()
}

fn default_reorder() -> String {
    "auto".to_string()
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
fn default_contact_model() -> String {
    DEFAULT_CONTACT_MODEL.to_string()
}
fn default_contact_stiffness() -> f64 {
    DEFAULT_CONTACT_STIFFNESS
}

/// Why the text did not deserialize into a [`SceneFile`].
#[derive(Clone, Debug, PartialEq)]
pub struct SchemaError {
    /// Dotted path of the offending key (`bodies[1].spacing`); empty for TOML syntax errors.
    pub path: String,
    /// What is wrong, as serde / the TOML parser says it.
    pub message: String,
    /// 1-based line and column of the problem in the text, when known.
    pub location: Option<(usize, usize)>,
    /// True for a TOML syntax error (the file is not valid TOML at all).
    pub syntax: bool,
}

/// Parses `text` into the raw schema, tracking the dotted path of the key being read so that a
/// missing field, an unknown key or a value of the wrong type is reported with its path.
pub fn from_str(text: &str) -> Result<SceneFile, SchemaError> {
    // Syntax first: a file that is not TOML has no meaningful path.
    if let Err(e) = text.parse::<toml::Table>() {
        return Err(SchemaError {
            path: String::new(),
            message: e.message().trim().to_string(),
            location: e.span().map(|s| line_column(text, s.start)),
            syntax: true,
        });
    }
    let state = track::State::default();
    let de = toml::Deserializer::new(text);
    match SceneFile::deserialize(track::Wrap { de, state: &state }) {
        Ok(file) => Ok(file),
        Err(e) => {
            let message = e.message().trim().to_string();
            let mut path = state.error_path();
            // serde reports a missing field from the enclosing struct: name the field itself.
            if let Some(field) = backquoted_after(&message, "missing field ") {
                path = join(&path, &field);
            }
            Err(SchemaError { path, message, location: e.span().map(|s| line_column(text, s.start)), syntax: false })
        }
    }
}

/// A table key as written in a dotted path: bare if it is a bare TOML key (letters, digits,
/// `_`, `-`), else quoted (`materials."mild steel".density`).
pub fn key_segment(name: &str) -> String {
    if !name.is_empty() && name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-') {
        name.to_string()
    } else {
        format!("\"{}\"", name.replace('\\', "\\\\").replace('"', "\\\""))
    }
}

fn join(path: &str, key: &str) -> String {
    if path.is_empty() {
        key.to_string()
    } else {
        format!("{path}.{key}")
    }
}

/// The text between the first pair of backquotes following `prefix` in `message`.
fn backquoted_after(message: &str, prefix: &str) -> Option<String> {
    let rest = &message[message.find(prefix)? + prefix.len()..];
    let rest = rest.strip_prefix('`')?;
    Some(rest[..rest.find('`')?].to_string())
}

/// 1-based (line, column) of byte `offset` in `text`.
fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let offset = offset.min(text.len());
    let before = &text[..offset];
    let line = before.matches('\n').count() + 1;
    let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, column)
}

/// A deserializer wrapper that records which key / array element is being deserialized, so the
/// first error can be reported with its dotted path. Forwards everything else unchanged.
mod track {
    use serde::de::{self, DeserializeSeed, Deserializer, EnumAccess, MapAccess, SeqAccess, Visitor};
    use std::cell::RefCell;
    use std::fmt;

    #[derive(Clone, Debug)]
    enum Segment {
        Key(String),
        Index(usize),
    }

    /// The path being read and, once an error happened, the path where it happened.
    #[derive(Default)]
    pub struct State {
        stack: RefCell<Vec<Segment>>,
        failed_at: RefCell<Option<Vec<Segment>>>,
        last_key: RefCell<Option<String>>,
    }

    impl State {
        fn push(&self, s: Segment) {
            self.stack.borrow_mut().push(s);
        }
        fn pop(&self) {
            self.stack.borrow_mut().pop();
        }
        /// Records the current path (plus `extra`) as the error location, unless an inner
        /// level already did.
        fn fail(&self, extra: Option<Segment>) {
            let mut failed = self.failed_at.borrow_mut();
            if failed.is_none() {
                let mut p = self.stack.borrow().clone();
                p.extend(extra);
                *failed = Some(p);
            }
        }
        /// Dotted path of the first error (`bodies[1].shape.radius`).
        pub fn error_path(&self) -> String {
            let failed = self.failed_at.borrow();
            let mut out = String::new();
            for s in failed.as_deref().unwrap_or(&[]) {
                match s {
                    Segment::Key(k) => {
                        if !out.is_empty() {
                            out.push('.');
                        }
                        out.push_str(&super::key_segment(k));
                    }
                    Segment::Index(i) => out.push_str(&format!("[{i}]")),
                }
            }
            out
        }
    }

    /// Wrapped deserializer, visitor, seed and accessors.
    pub struct Wrap<'s, T> {
        pub de: T,
        pub state: &'s State,
    }

    /// Wraps a key deserializer so the key's text is remembered (for unknown-key errors).
    struct KeyCapture<'s, T> {
        inner: T,
        state: &'s State,
    }

    macro_rules! forward_deserialize {
        ($wrap:ident; $($method:ident $(($($arg:ident : $ty:ty),*))?),* $(,)?) => {
            $(
                fn $method<V: Visitor<'de>>(self, $($($arg: $ty,)*)? visitor: V) -> Result<V::Value, Self::Error> {
                    self.de.$method($($($arg,)*)? $wrap { de: visitor, state: self.state })
                }
            )*
        };
    }

    impl<'de, 's, D: Deserializer<'de>> Deserializer<'de> for Wrap<'s, D> {
        type Error = D::Error;
        forward_deserialize!(Wrap;
            deserialize_any, deserialize_bool, deserialize_i8, deserialize_i16, deserialize_i32,
            deserialize_i64, deserialize_i128, deserialize_u8, deserialize_u16, deserialize_u32,
            deserialize_u64, deserialize_u128, deserialize_f32, deserialize_f64, deserialize_char,
            deserialize_str, deserialize_string, deserialize_bytes, deserialize_byte_buf,
            deserialize_option, deserialize_unit, deserialize_unit_struct(name: &'static str),
            deserialize_newtype_struct(name: &'static str), deserialize_seq,
            deserialize_tuple(len: usize), deserialize_tuple_struct(name: &'static str, len: usize),
            deserialize_map, deserialize_struct(name: &'static str, fields: &'static [&'static str]),
            deserialize_enum(name: &'static str, variants: &'static [&'static str]),
            deserialize_identifier, deserialize_ignored_any,
        );
        fn is_human_readable(&self) -> bool {
            self.de.is_human_readable()
        }
    }

    macro_rules! forward_visit {
        ($($method:ident($ty:ty)),* $(,)?) => {
            $(
                fn $method<E: de::Error>(self, v: $ty) -> Result<Self::Value, E> {
                    self.de.$method(v)
                }
            )*
        };
    }

    impl<'de, 's, V: Visitor<'de>> Visitor<'de> for Wrap<'s, V> {
        type Value = V::Value;
        fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
            self.de.expecting(f)
        }
        forward_visit!(
            visit_bool(bool),
            visit_i8(i8),
            visit_i16(i16),
            visit_i32(i32),
            visit_i64(i64),
            visit_i128(i128),
            visit_u8(u8),
            visit_u16(u16),
            visit_u32(u32),
            visit_u64(u64),
            visit_u128(u128),
            visit_f32(f32),
            visit_f64(f64),
            visit_char(char),
            visit_str(&str),
            visit_borrowed_str(&'de str),
            visit_string(String),
            visit_bytes(&[u8]),
            visit_borrowed_bytes(&'de [u8]),
            visit_byte_buf(Vec<u8>),
        );
        fn visit_none<E: de::Error>(self) -> Result<Self::Value, E> {
            self.de.visit_none()
        }
        fn visit_unit<E: de::Error>(self) -> Result<Self::Value, E> {
            self.de.visit_unit()
        }
        fn visit_some<D: Deserializer<'de>>(self, d: D) -> Result<Self::Value, D::Error> {
            self.de.visit_some(Wrap { de: d, state: self.state })
        }
        fn visit_newtype_struct<D: Deserializer<'de>>(self, d: D) -> Result<Self::Value, D::Error> {
            self.de.visit_newtype_struct(Wrap { de: d, state: self.state })
        }
        fn visit_seq<A: SeqAccess<'de>>(self, seq: A) -> Result<Self::Value, A::Error> {
            let state = self.state;
            self.de.visit_seq(SeqWrap { inner: seq, state, index: 0 })
        }
        fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<Self::Value, A::Error> {
            let state = self.state;
            self.de.visit_map(MapWrap { inner: map, state, key: None })
        }
        fn visit_enum<A: EnumAccess<'de>>(self, data: A) -> Result<Self::Value, A::Error> {
            // The schema has no data-carrying enums; paths inside enum variants are not tracked.
            self.de.visit_enum(data)
        }
    }

    impl<'de, 's, S: DeserializeSeed<'de>> DeserializeSeed<'de> for Wrap<'s, S> {
        type Value = S::Value;
        fn deserialize<D: Deserializer<'de>>(self, d: D) -> Result<Self::Value, D::Error> {
            self.de.deserialize(Wrap { de: d, state: self.state })
        }
    }

    struct SeqWrap<'s, A> {
        inner: A,
        state: &'s State,
        index: usize,
    }

    impl<'de, 's, A: SeqAccess<'de>> SeqAccess<'de> for SeqWrap<'s, A> {
        type Error = A::Error;
        fn next_element_seed<T: DeserializeSeed<'de>>(&mut self, seed: T) -> Result<Option<T::Value>, A::Error> {
            self.state.push(Segment::Index(self.index));
            let r = self.inner.next_element_seed(Wrap { de: seed, state: self.state });
            if r.is_err() {
                self.state.fail(None);
            }
            self.state.pop();
            self.index += 1;
            r
        }
        fn size_hint(&self) -> Option<usize> {
            self.inner.size_hint()
        }
    }

    struct MapWrap<'s, A> {
        inner: A,
        state: &'s State,
        key: Option<String>,
    }

    impl<'de, 's, A: MapAccess<'de>> MapAccess<'de> for MapWrap<'s, A> {
        type Error = A::Error;
        fn next_key_seed<K: DeserializeSeed<'de>>(&mut self, seed: K) -> Result<Option<K::Value>, A::Error> {
            *self.state.last_key.borrow_mut() = None;
            let r = self.inner.next_key_seed(KeyCapture { inner: seed, state: self.state });
            self.key = self.state.last_key.borrow_mut().take();
            if r.is_err() {
                // An unknown key: name it.
                self.state.fail(self.key.clone().map(Segment::Key));
            }
            r
        }
        fn next_value_seed<V: DeserializeSeed<'de>>(&mut self, seed: V) -> Result<V::Value, A::Error> {
            let key = self.key.take().unwrap_or_else(|| "?".to_string());
            self.state.push(Segment::Key(key));
            let r = self.inner.next_value_seed(Wrap { de: seed, state: self.state });
            if r.is_err() {
                self.state.fail(None);
            }
            self.state.pop();
            r
        }
        fn size_hint(&self) -> Option<usize> {
            self.inner.size_hint()
        }
    }

    impl<'de, 's, S: DeserializeSeed<'de>> DeserializeSeed<'de> for KeyCapture<'s, S> {
        type Value = S::Value;
        fn deserialize<D: Deserializer<'de>>(self, d: D) -> Result<Self::Value, D::Error> {
            self.inner.deserialize(KeyCapture { inner: d, state: self.state })
        }
    }

    macro_rules! forward_key_deserialize {
        ($($method:ident $(($($arg:ident : $ty:ty),*))?),* $(,)?) => {
            $(
                fn $method<V: Visitor<'de>>(self, $($($arg: $ty,)*)? visitor: V) -> Result<V::Value, Self::Error> {
                    self.inner.$method($($($arg,)*)? KeyVisitor { inner: visitor, state: self.state })
                }
            )*
        };
    }

    impl<'de, 's, D: Deserializer<'de>> Deserializer<'de> for KeyCapture<'s, D> {
        type Error = D::Error;
        forward_key_deserialize!(
            deserialize_any, deserialize_bool, deserialize_i8, deserialize_i16, deserialize_i32,
            deserialize_i64, deserialize_i128, deserialize_u8, deserialize_u16, deserialize_u32,
            deserialize_u64, deserialize_u128, deserialize_f32, deserialize_f64, deserialize_char,
            deserialize_str, deserialize_string, deserialize_bytes, deserialize_byte_buf,
            deserialize_option, deserialize_unit, deserialize_unit_struct(name: &'static str),
            deserialize_newtype_struct(name: &'static str), deserialize_seq,
            deserialize_tuple(len: usize), deserialize_tuple_struct(name: &'static str, len: usize),
            deserialize_map, deserialize_struct(name: &'static str, fields: &'static [&'static str]),
            deserialize_enum(name: &'static str, variants: &'static [&'static str]),
            deserialize_identifier, deserialize_ignored_any,
        );
        fn is_human_readable(&self) -> bool {
            self.inner.is_human_readable()
        }
    }

    /// Remembers a string key, then hands it on.
    struct KeyVisitor<'s, V> {
        inner: V,
        state: &'s State,
    }

    macro_rules! forward_key_visit {
        ($($method:ident($ty:ty)),* $(,)?) => {
            $(
                fn $method<E: de::Error>(self, v: $ty) -> Result<Self::Value, E> {
                    self.inner.$method(v)
                }
            )*
        };
    }

    impl<'de, 's, V: Visitor<'de>> Visitor<'de> for KeyVisitor<'s, V> {
        type Value = V::Value;
        fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
            self.inner.expecting(f)
        }
        forward_key_visit!(
            visit_bool(bool),
            visit_i8(i8),
            visit_i16(i16),
            visit_i32(i32),
            visit_i64(i64),
            visit_i128(i128),
            visit_u8(u8),
            visit_u16(u16),
            visit_u32(u32),
            visit_u64(u64),
            visit_u128(u128),
            visit_f32(f32),
            visit_f64(f64),
            visit_char(char),
            visit_bytes(&[u8]),
            visit_borrowed_bytes(&'de [u8]),
            visit_byte_buf(Vec<u8>),
        );
        fn visit_str<E: de::Error>(self, v: &str) -> Result<Self::Value, E> {
            *self.state.last_key.borrow_mut() = Some(v.to_string());
            self.inner.visit_str(v)
        }
        fn visit_borrowed_str<E: de::Error>(self, v: &'de str) -> Result<Self::Value, E> {
            *self.state.last_key.borrow_mut() = Some(v.to_string());
            self.inner.visit_borrowed_str(v)
        }
        fn visit_string<E: de::Error>(self, v: String) -> Result<Self::Value, E> {
            *self.state.last_key.borrow_mut() = Some(v.clone());
            self.inner.visit_string(v)
        }
        fn visit_none<E: de::Error>(self) -> Result<Self::Value, E> {
            self.inner.visit_none()
        }
        fn visit_unit<E: de::Error>(self) -> Result<Self::Value, E> {
            self.inner.visit_unit()
        }
        fn visit_some<D: Deserializer<'de>>(self, d: D) -> Result<Self::Value, D::Error> {
            self.inner.visit_some(d)
        }
        fn visit_newtype_struct<D: Deserializer<'de>>(self, d: D) -> Result<Self::Value, D::Error> {
            self.inner.visit_newtype_struct(d)
        }
        fn visit_seq<A: SeqAccess<'de>>(self, seq: A) -> Result<Self::Value, A::Error> {
            self.inner.visit_seq(seq)
        }
        fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<Self::Value, A::Error> {
            self.inner.visit_map(map)
        }
        fn visit_enum<A: EnumAccess<'de>>(self, data: A) -> Result<Self::Value, A::Error> {
            self.inner.visit_enum(data)
        }
    }
}
