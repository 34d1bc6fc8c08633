//! The quantities a study follows, named by a small grammar, and their histories read back
//! from a level's run outputs (the files `sphsolid run` writes: one source of truth).
//!
//! ```text
//! reaction:BOUNDARY:COMPONENT   force the boundary exerts on its body (reactions.csv), N (N/m in 2D)
//!                               BOUNDARY: index as in reactions.csv (0, 1, …) or its type
//!                               (fixed, velocity, traction) when only one boundary has it;
//!                               COMPONENT: x, y, z, -x, -y, -z (negated), magnitude
//! probe:NAME:COLUMN             any column of probes.csv for that probe (szz_Pa, uz_m, eqps, …)
//! energy:COLUMN                 any column of energy.csv (kinetic_J, plastic_dissipation_J, …)
//! plastic_fraction:BODY         volume fraction of the body with ε̄p > 0 (body name or index)
//! max_eqps[:BODY]               largest ε̄p, of one body or of all
//! ```
//!
//! Every quantity is read at every output time. The plastic fraction counts particles: the
//! particles of a body sit on one lattice and share one volume dx^D, so the count fraction is the
//! volume fraction. It and the max ε̄p are read from the VTU snapshots (`eqps`, `body`).

use crate::output::csv::{ENERGY_COLUMNS, PROBE_COLUMNS};
use crate::scene::{BoundaryKind, Scene};
use serde::Serialize;
use std::path::Path;

/// What a quantity reads.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum Source {
    /// `axis` None: the magnitude; `sign` −1 for the negated components.
    Reaction {
        boundary: usize,
        axis: Option<usize>,
        sign: f64,
    },
    Probe {
        probe: String,
        column: String,
    },
    Energy {
        column: String,
    },
    PlasticFraction {
        body: usize,
    },
    MaxEqps {
        body: Option<usize>,
    },
}

/// A parsed quantity: the text the user gave, what it reads, its unit.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Quantity {
    pub spec: String,
    pub source: Source,
    pub unit: String,
}

/// One quantity at the output times of one level.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct History {
    /// Output times (s).
    pub time: Vec<f64>,
    pub value: Vec<f64>,
}

/// The grammar, for `--help` and messages.
pub const GRAMMAR: &str =
    "reaction:BOUNDARY:{x,y,z,-x,-y,-z,magnitude} | probe:NAME:COLUMN | energy:COLUMN | plastic_fraction:BODY | max_eqps[:BODY]";

fn kind_name(k: &BoundaryKind) -> &'static str {
    match k {
        BoundaryKind::Fixed => "fixed",
        BoundaryKind::Velocity { .. } => "velocity",
        BoundaryKind::Traction { .. } => "traction",
        BoundaryKind::Pressure { .. } => "pressure",
    }
}

fn known_boundaries(scene: &Scene) -> String {
    let v: Vec<String> = scene
        .boundaries
        .iter()
        .enumerate()
        .map(|(i, b)| format!("{i} ({}, body `{}`)", kind_name(&b.kind), scene.bodies[b.body].name))
        .collect();
    if v.is_empty() {
        "none (the scene has no boundaries)".into()
    } else {
        v.join(", ")
    }
}

fn body_index(scene: &Scene, name: &str, spec: &str) -> Result<usize, String> {
    if let Some(i) = scene.bodies.iter().position(|b| b.name == name) {
        return Ok(i);
    }
    match name.parse::<usize>() {
        Ok(i) if i < scene.bodies.len() => Ok(i),
        _ => {
            let known: Vec<String> = scene.bodies.iter().enumerate().map(|(i, b)| format!("{i} `{}`", b.name)).collect();
            Err(format!("`{spec}`: no body `{name}`; known bodies: {}", known.join(", ")))
        }
    }
}

/// Parses one `--quantity` against a scene. The message of a refusal names what is known.
pub fn parse(spec: &str, scene: &Scene) -> Result<Quantity, String> {
    let parts: Vec<&str> = spec.split(':').collect();
    let force_unit = if scene.dimension == 2 { "N/m" } else { "N" };
    let source = match parts.as_slice() {
        ["reaction", b, c] => {
            let boundary = match b.parse::<usize>() {
                Ok(i) if i < scene.boundaries.len() => i,
                Ok(_) => return Err(format!("`{spec}`: no boundary {b}; known boundaries: {}", known_boundaries(scene))),
                Err(_) => {
                    let of_kind: Vec<usize> = (0..scene.boundaries.len()).filter(|&i| kind_name(&scene.boundaries[i].kind) == *b).collect();
                    match of_kind.as_slice() {
                        [i] => *i,
                        [] => return Err(format!("`{spec}`: no boundary `{b}`; known boundaries: {}", known_boundaries(scene))),
                        _ => {
                            return Err(format!(
                                "`{spec}`: {} boundaries are `{b}`; name one by index: {}",
                                of_kind.len(),
                                known_boundaries(scene)
                            ))
                        }
                    }
                }
            };
            let (axis, sign) = match *c {
                "x" => (Some(0), 1.0),
                "y" => (Some(1), 1.0),
                "z" => (Some(2), 1.0),
                "-x" => (Some(0), -1.0),
                "-y" => (Some(1), -1.0),
                "-z" => (Some(2), -1.0),
                "magnitude" => (None, 1.0),
                _ => return Err(format!("`{spec}`: component `{c}`; allowed: x, y, z, -x, -y, -z, magnitude")),
            };
            if axis.is_some_and(|a| a >= scene.dimension) {
                return Err(format!("`{spec}`: component `{c}` in a {}D scene; allowed: x, y, -x, -y, magnitude", scene.dimension));
            }
            Source::Reaction { boundary, axis, sign }
        }
        ["probe", name, column] => {
            if !scene.probes.iter().any(|p| p.name == *name) {
                let known: Vec<&str> = scene.probes.iter().map(|p| p.name.as_str()).collect();
                return Err(format!(
                    "`{spec}`: no probe `{name}`; known probes: {}",
                    if known.is_empty() { "none (the scene has no probes)".to_string() } else { known.join(", ") }
                ));
            }
            let allowed: Vec<&str> = PROBE_COLUMNS.iter().copied().filter(|c| !matches!(*c, "time_s" | "probe")).collect();
            if !allowed.contains(column) {
                return Err(format!("`{spec}`: probes.csv has no column `{column}`; columns: {}", allowed.join(", ")));
            }
            Source::Probe { probe: name.to_string(), column: column.to_string() }
        }
        ["energy", column] => {
            let allowed = &ENERGY_COLUMNS[1..];
            if !allowed.contains(column) {
                return Err(format!("`{spec}`: energy.csv has no column `{column}`; columns: {}", allowed.join(", ")));
            }
            Source::Energy { column: column.to_string() }
        }
        ["plastic_fraction", body] => Source::PlasticFraction { body: body_index(scene, body, spec)? },
        ["max_eqps"] => Source::MaxEqps { body: None },
        ["max_eqps", body] => Source::MaxEqps { body: Some(body_index(scene, body, spec)?) },
        _ => return Err(format!("`{spec}` is no quantity; the grammar: {GRAMMAR}")),
    };
    let unit = match &source {
        Source::Reaction { .. } => force_unit.to_string(),
        Source::Probe { column, .. } => unit_of_column(column),
        Source::Energy { column } => unit_of_column(column).replace('J', if scene.dimension == 2 { "J/m" } else { "J" }),
        Source::PlasticFraction { .. } | Source::MaxEqps { .. } => "1".into(),
    };
    Ok(Quantity { spec: spec.to_string(), source, unit })
}

/// The unit a column name ends with (`szz_Pa` → Pa, `vx` → m/s, `exx` → 1).
fn unit_of_column(c: &str) -> String {
    match c.rsplit_once('_') {
        Some((_, u)) if ["Pa", "m", "J", "N"].contains(&u) => u.to_string(),
        _ if c.starts_with('v') && c.len() == 2 => "m/s".into(),
        _ => "1".into(),
    }
}

fn err(path: &Path, m: impl std::fmt::Display) -> String {
    format!("{}: {m}", path.display())
}

/// Reads a CSV with a header into (columns, rows of strings).
fn read_csv(path: &Path) -> Result<(Vec<String>, Vec<Vec<String>>), String> {
    let mut r = csv::Reader::from_path(path).map_err(|e| err(path, e))?;
    let header: Vec<String> = r.headers().map_err(|e| err(path, e))?.iter().map(str::to_string).collect();
    let mut rows = Vec::new();
    for rec in r.records() {
        rows.push(rec.map_err(|e| err(path, e))?.iter().map(str::to_string).collect());
    }
    Ok((header, rows))
}

fn col(header: &[String], name: &str, path: &Path) -> Result<usize, String> {
    header.iter().position(|h| h == name).ok_or_else(|| err(path, format!("no column `{name}`")))
}

fn num(s: &str, path: &Path) -> Result<f64, String> {
    s.parse::<f64>().map_err(|_| err(path, format!("`{s}` is not a number")))
}

/// The history of a quantity in a level's output folder `dir` (written by `run::run`).
pub fn read(q: &Quantity, dir: &Path, scene: &Scene) -> Result<History, String> {
    let mut h = History::default();
    match &q.source {
        Source::Reaction { boundary, axis, sign } => {
            let path = dir.join("reactions.csv");
            let (hd, rows) = read_csv(&path)?;
            let (t, b) = (col(&hd, "time_s", &path)?, col(&hd, "boundary", &path)?);
            let f = [col(&hd, "fx_N", &path)?, col(&hd, "fy_N", &path)?, col(&hd, "fz_N", &path)?];
            for r in rows.iter().filter(|r| r[b] == boundary.to_string()) {
                h.time.push(num(&r[t], &path)?);
                let comp: Vec<f64> = f.iter().map(|&k| num(&r[k], &path)).collect::<Result<_, _>>()?;
                h.value.push(match axis {
                    Some(a) => sign * comp[*a],
                    None => comp[..scene.dimension].iter().map(|v| v * v).sum::<f64>().sqrt(),
                });
            }
        }
        Source::Probe { probe, column } => {
            let path = dir.join("probes.csv");
            let (hd, rows) = read_csv(&path)?;
            let (t, p, c) = (col(&hd, "time_s", &path)?, col(&hd, "probe", &path)?, col(&hd, column, &path)?);
            for r in rows.iter().filter(|r| &r[p] == probe) {
                h.time.push(num(&r[t], &path)?);
                h.value.push(num(&r[c], &path)?);
            }
        }
        Source::Energy { column } => {
            let path = dir.join("energy.csv");
            let (hd, rows) = read_csv(&path)?;
            let (t, c) = (col(&hd, "time_s", &path)?, col(&hd, column, &path)?);
            for r in &rows {
                h.time.push(num(&r[t], &path)?);
                h.value.push(num(&r[c], &path)?);
            }
        }
        Source::PlasticFraction { body } | Source::MaxEqps { body: Some(body) } => {
            let fraction = matches!(q.source, Source::PlasticFraction { .. });
            for (t, file) in snapshots(dir, scene)? {
                let path = dir.join(&file);
                let text = std::fs::read_to_string(&path).map_err(|e| err(&path, e))?;
                let eqps = vtu_array(&text, "eqps").map_err(|m| err(&path, m))?;
                let ids = vtu_array(&text, "body").map_err(|m| err(&path, m))?;
                let mine: Vec<f64> = eqps.iter().zip(&ids).filter(|(_, b)| **b as usize == *body).map(|(e, _)| *e).collect();
                h.time.push(t);
                h.value.push(if fraction {
                    mine.iter().filter(|e| **e > 0.0).count() as f64 / mine.len().max(1) as f64
                } else {
                    mine.iter().copied().fold(0.0, f64::max)
                });
            }
        }
        Source::MaxEqps { body: None } => {
            for (t, file) in snapshots(dir, scene)? {
                let path = dir.join(&file);
                let text = std::fs::read_to_string(&path).map_err(|e| err(&path, e))?;
                let eqps = vtu_array(&text, "eqps").map_err(|m| err(&path, m))?;
                h.time.push(t);
                h.value.push(eqps.iter().copied().fold(0.0, f64::max));
            }
        }
    }
    if h.time.is_empty() {
        return Err(format!("{}: no values of `{}`", dir.display(), q.spec));
    }
    Ok(h)
}

/// (time, file) of every snapshot of the level, from its `.pvd`.
fn snapshots(dir: &Path, scene: &Scene) -> Result<Vec<(f64, String)>, String> {
    let path = dir.join(format!("{}.pvd", scene.name));
    let text = std::fs::read_to_string(&path).map_err(|e| err(&path, e))?;
    let attr = |line: &str, key: &str| -> Option<String> {
        let start = line.find(&format!("{key}=\""))? + key.len() + 2;
        Some(line[start..].split('"').next()?.to_string())
    };
    let mut out = Vec::new();
    for line in text.lines().filter(|l| l.contains("<DataSet")) {
        let (Some(t), Some(f)) = (attr(line, "timestep"), attr(line, "file")) else { return Err(err(&path, "malformed DataSet line")) };
        out.push((num(&t, &path)?, f));
    }
    Ok(out)
}

/// A Float64 point array of a VTU file written by `output::vtu` (binary or ASCII).
fn vtu_array(text: &str, name: &str) -> Result<Vec<f64>, String> {
    let key = format!("Name=\"{name}\"");
    let start = text.find(&key).ok_or_else(|| format!("no array `{name}`"))?;
    let tag_end = start + text[start..].find('>').ok_or("unterminated DataArray")?;
    let tag = &text[..tag_end];
    let tag = &tag[tag.rfind("<DataArray").ok_or("malformed DataArray")?..];
    let body_end = tag_end + text[tag_end..].find("</DataArray>").ok_or("unterminated DataArray")?;
    let body = text[tag_end + 1..body_end].trim();
    if tag.contains("format=\"ascii\"") {
        return body.split_whitespace().map(|s| s.parse::<f64>().map_err(|_| format!("`{s}` in `{name}` is not a number"))).collect();
    }
    let bytes = base64_decode(body).ok_or_else(|| format!("array `{name}` is not valid base64"))?;
    if bytes.len() < 8 {
        return Err(format!("array `{name}` is too short"));
    }
    let n = u64::from_le_bytes(bytes[..8].try_into().unwrap()) as usize;
    if bytes.len() < 8 + n || !n.is_multiple_of(8) {
        return Err(format!("array `{name}`: header says {n} bytes, {} present", bytes.len() - 8));
    }
    Ok(bytes[8..8 + n].chunks_exact(8).map(|c| f64::from_le_bytes(c.try_into().unwrap())).collect())
}

/// Standard base64 (RFC 4648 alphabet, `=` padding, whitespace ignored).
fn base64_decode(s: &str) -> Option<Vec<u8>> {
    let val = |c: u8| -> Option<u32> {
        Some(match c {
            b'A'..=b'Z' => c - b'A',
            b'a'..=b'z' => c - b'a' + 26,
            b'0'..=b'9' => c - b'0' + 52,
            b'+' => 62,
            b'/' => 63,
            _ => return None,
        } as u32)
    };
    let chars: Vec<u8> = s.bytes().filter(|c| !c.is_ascii_whitespace()).collect();
    let mut out = Vec::with_capacity(chars.len() / 4 * 3);
    for chunk in chars.chunks(4) {
        let pad = chunk.iter().filter(|&&c| c == b'=').count();
        let mut acc = 0u32;
        for (i, &c) in chunk.iter().enumerate() {
            let v = if c == b'=' { 0 } else { val(c)? };
            acc |= v << (18 - 6 * i);
        }
        let b = acc.to_be_bytes();
        out.extend_from_slice(&b[1..4 - pad.min(2)]);
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn punch() -> Scene {
        crate::scene::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/punch_centred_quarter.toml")).unwrap()
    }

    #[test]
    fn grammar_accepts_and_refuses() {
        let s = punch();
        let q = parse("reaction:1:z", &s).unwrap();
        assert_eq!(q.source, Source::Reaction { boundary: 1, axis: Some(2), sign: 1.0 });
        assert_eq!(q.unit, "N");
        assert_eq!(parse("reaction:velocity:-z", &s).unwrap().source, Source::Reaction { boundary: 1, axis: Some(2), sign: -1.0 });
        assert_eq!(parse("reaction:fixed:magnitude", &s).unwrap().source, Source::Reaction { boundary: 0, axis: None, sign: 1.0 });
        assert_eq!(parse("plastic_fraction:block", &s).unwrap().source, Source::PlasticFraction { body: 0 });
        assert_eq!(parse("max_eqps", &s).unwrap().source, Source::MaxEqps { body: None });
        assert_eq!(parse("energy:plastic_dissipation_J", &s).unwrap().unit, "J");
        let e = parse("reaction:2:z", &s).unwrap_err();
        assert!(e.contains("0 (fixed, body `block`)") && e.contains("1 (velocity"), "{e}");
        assert!(parse("reaction:1:w", &s).unwrap_err().contains("magnitude"));
        assert!(parse("probe:P1:szz_Pa", &s).unwrap_err().contains("no probes"));
        assert!(parse("plastic_fraction:blok", &s).unwrap_err().contains("`block`"));
        assert!(parse("energy:heat", &s).unwrap_err().contains("kinetic_J"));
        assert!(parse("force", &s).unwrap_err().contains("reaction:BOUNDARY"));
    }

    #[test]
    fn base64_round_trip() {
        assert_eq!(base64_decode("TWFu").unwrap(), b"Man");
        assert_eq!(base64_decode("TWE=").unwrap(), b"Ma");
        assert_eq!(base64_decode("TQ==").unwrap(), b"M");
        assert!(base64_decode("T!==").is_none());
    }
}
