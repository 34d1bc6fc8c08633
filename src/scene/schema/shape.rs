//! `[bodies.shape]`: a table whose `type` decides its other keys.
//!
//! The table is read in two steps: as it stands (with its place in the file), then, once its
//! `type` is known, into the struct of that type, which refuses the keys the type does not take.
//! serde's own internally tagged enums (`tag = "type"`) would do the second step on a private
//! copy of the table that the field-path tracker cannot see into, so a refusal inside a shape
//! (`bodies[1].shape.min[1]`) would only name `bodies[1].shape`; reading the type first keeps
//! the path. The keys that depend on the dimension (a 2D cylinder takes no `axis`) are checked
//! by the validator.

use super::Axis;
use serde::de::IgnoredAny;
use serde::Deserialize;

/// `bodies[i].shape.type`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ShapeKind {
    Box,
    Cylinder,
    Tube,
    Sphere,
    Shell,
}

impl ShapeKind {
    /// The name written in the file.
    pub fn name(self) -> &'static str {
        match self {
            ShapeKind::Box => "box",
            ShapeKind::Cylinder => "cylinder",
            ShapeKind::Tube => "tube",
            ShapeKind::Sphere => "sphere",
            ShapeKind::Shell => "shell",
        }
    }
}

/// A shape table as written, not yet read into its type; see [`ShapeTable::read`].
#[derive(Clone, Debug, Deserialize)]
pub struct ShapeTable(toml::Spanned<toml::Table>);

/// Why a shape table did not read: the path inside the table and what serde says, with the
/// shape's type once it was read.
#[derive(Debug)]
pub struct ShapeError {
    pub kind: Option<ShapeKind>,
    pub error: Box<serde_path_to_error::Error<toml::de::Error>>,
}

/// A shape by its `type`.
#[derive(Clone, Debug, PartialEq)]
pub enum ShapeFile {
    Box(BoxFile),
    Cylinder(CylinderFile),
    Tube(TubeFile),
    Sphere(SphereFile),
    Shell(ShellFile),
}

impl ShapeFile {
    pub fn kind(&self) -> ShapeKind {
        match self {
            ShapeFile::Box(_) => ShapeKind::Box,
            ShapeFile::Cylinder(_) => ShapeKind::Cylinder,
            ShapeFile::Tube(_) => ShapeKind::Tube,
            ShapeFile::Sphere(_) => ShapeKind::Sphere,
            ShapeFile::Shell(_) => ShapeKind::Shell,
        }
    }
}

/// `type = "box"`.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoxFile {
    #[serde(rename = "type")]
    _kind: IgnoredAny,
    /// Lower corner (m).
    pub min: Vec<f64>,
    /// Upper corner (m).
    pub max: Vec<f64>,
}

/// `type = "cylinder"`: 3D a solid cylinder, 2D a disc.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CylinderFile {
    #[serde(rename = "type")]
    _kind: IgnoredAny,
    /// Centre (m).
    pub centre: Vec<f64>,
    /// 3D only (and required there): `"x"` | `"y"` | `"z"`.
    pub axis: Option<Axis>,
    /// Radius (m), > 0.
    pub radius: f64,
    /// 3D only (and required there): total length along the axis (m), > 0.
    pub length: Option<f64>,
}

/// `type = "tube"`: 3D a pipe, 2D a ring.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TubeFile {
    #[serde(rename = "type")]
    _kind: IgnoredAny,
    /// Centre (m).
    pub centre: Vec<f64>,
    /// 3D only (and required there): `"x"` | `"y"` | `"z"`.
    pub axis: Option<Axis>,
    /// Inner radius (m), > 0.
    pub inner_radius: f64,
    /// Outer radius (m), > inner radius.
    pub outer_radius: f64,
    /// 3D only (and required there): total length along the axis (m), > 0.
    pub length: Option<f64>,
    /// Keep only the part on the positive side of `centre` along each listed axis (across
    /// the section only), for a model cut by symmetry planes through the centre; default none.
    pub keep_positive: Option<Vec<Axis>>,
}

/// `type = "sphere"`: 3D a ball, 2D a disc.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SphereFile {
    #[serde(rename = "type")]
    _kind: IgnoredAny,
    /// Centre (m).
    pub centre: Vec<f64>,
    /// Radius (m), > 0.
    pub radius: f64,
}

/// `type = "shell"`: 3D a hollow sphere, 2D a ring.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShellFile {
    #[serde(rename = "type")]
    _kind: IgnoredAny,
    /// Centre (m).
    pub centre: Vec<f64>,
    /// Inner radius (m), > 0.
    pub inner_radius: f64,
    /// Outer radius (m), > inner radius.
    pub outer_radius: f64,
    /// As for the tube: keep only the part with x_k > centre_k for each listed axis.
    pub keep_positive: Option<Vec<Axis>>,
}

/// The `type` key alone (the other keys are left for the shape's struct).
#[derive(Deserialize)]
struct Tag {
    #[serde(rename = "type")]
    kind: ShapeKind,
}

impl ShapeTable {
    /// Byte offset of the table in the file.
    pub fn offset(&self) -> usize {
        self.0.span().start
    }

    /// The table read into the struct of its `type`.
    pub fn read(&self) -> Result<ShapeFile, ShapeError> {
        let table = || toml::Value::Table(self.0.get_ref().clone());
        let kind =
            serde_path_to_error::deserialize::<_, Tag>(table()).map_err(|error| ShapeError { kind: None, error: Box::new(error) })?.kind;
        let fail = |error| ShapeError { kind: Some(kind), error: Box::new(error) };
        Ok(match kind {
            ShapeKind::Box => ShapeFile::Box(serde_path_to_error::deserialize(table()).map_err(fail)?),
            ShapeKind::Cylinder => ShapeFile::Cylinder(serde_path_to_error::deserialize(table()).map_err(fail)?),
            ShapeKind::Tube => ShapeFile::Tube(serde_path_to_error::deserialize(table()).map_err(fail)?),
            ShapeKind::Sphere => ShapeFile::Sphere(serde_path_to_error::deserialize(table()).map_err(fail)?),
            ShapeKind::Shell => ShapeFile::Shell(serde_path_to_error::deserialize(table()).map_err(fail)?),
        })
    }
}
