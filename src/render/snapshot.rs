//! Reading a run's output folder back: `<name>.pvd` (the time series) and the
//! `snapshot_NNNNN.vtu` files it lists, exactly as [`crate::output`] writes them.
//!
//! This is not a general VTK reader. It understands the subset of VTK XML UnstructuredGrid that
//! [`crate::output::vtu`] produces: inline `<DataArray>`s of type Float64, Int64, UInt32 or UInt8,
//! `format="binary"` (base64 of a little-endian UInt64 byte count followed by the little-endian
//! data, encoded as one stream) or `format="ascii"` (whitespace-separated decimals). Point data
//! come before `<Points>`; `<Cells>` (one VTK_VERTEX per particle) is skipped. Anything else is a
//! [`Error::Render`] naming the file and what was not understood.

use crate::error::{Error, Result};
use std::path::{Path, PathBuf};

/// One snapshot listed in the `.pvd` file.
#[derive(Clone, Debug, PartialEq)]
pub struct SeriesEntry {
    /// The `NNNNN` of `snapshot_NNNNN.vtu` (its position in the series if the name has none).
    pub index: usize,
    /// Simulated time (s).
    pub time: f64,
    /// Path of the `.vtu` file.
    pub file: PathBuf,
}

/// A run's output folder: its name, dimension and snapshots in time order.
#[derive(Clone, Debug)]
pub struct Series {
    pub dir: PathBuf,
    /// The scene name (`summary.json`'s `scene`, else the `.pvd` file's stem).
    pub name: String,
    /// 2 or 3 (`summary.json`'s `dimension`), if the summary is there.
    pub dimension: Option<usize>,
    pub entries: Vec<SeriesEntry>,
}

impl Series {
    /// Reads `dir/<name>.pvd` (and `summary.json` if present). Refuses a folder that is missing,
    /// holds no `.pvd`, more than one, or a `.pvd` listing no snapshot.
    pub fn open(dir: &Path) -> Result<Series> {
        let what = dir.display().to_string();
        let listing = std::fs::read_dir(dir).map_err(|e| Error::render(&what, format!("cannot read the run's output folder: {e}")))?;
        let mut pvds: Vec<PathBuf> =
            listing.filter_map(|e| e.ok().map(|e| e.path())).filter(|p| p.extension().is_some_and(|x| x == "pvd")).collect();
        pvds.sort();
        let pvd = match pvds.as_slice() {
            [] => {
                return Err(Error::render(
                    &what,
                    "no snapshots: the folder holds no `.pvd` file (a run's output folder has <name>.pvd and snapshot_NNNNN.vtu)",
                ))
            }
            [one] => one.clone(),
            many => {
                let names: Vec<_> = many.iter().filter_map(|p| p.file_name()).map(|n| n.to_string_lossy().into_owned()).collect();
                return Err(Error::render(&what, format!("more than one `.pvd` file ({}): which run is meant?", names.join(", "))));
            }
        };
        let text = std::fs::read_to_string(&pvd).map_err(|e| Error::io(&pvd, e))?;
        let mut entries = Vec::new();
        for (k, tag) in tags(&text, "DataSet").enumerate() {
            let pvd_what = pvd.display().to_string();
            let time_text = attribute(tag, "timestep").ok_or_else(|| Error::render(&pvd_what, "a <DataSet> has no `timestep`"))?;
            let time: f64 = time_text.parse().map_err(|_| Error::render(&pvd_what, format!("timestep `{time_text}` is not a number")))?;
            let file = unescape(attribute(tag, "file").ok_or_else(|| Error::render(&pvd_what, "a <DataSet> has no `file`"))?);
            let index = file.strip_prefix("snapshot_").and_then(|s| s.strip_suffix(".vtu")).and_then(|s| s.parse().ok()).unwrap_or(k);
            entries.push(SeriesEntry { index, time, file: dir.join(file) });
        }
        if entries.is_empty() {
            return Err(Error::render(pvd.display().to_string(), "no snapshots: the time series lists none (did the run write any?)"));
        }
        entries.sort_by(|a, b| a.time.total_cmp(&b.time));
        let stem = pvd.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
        let summary: Option<serde_json::Value> =
            std::fs::read_to_string(dir.join("summary.json")).ok().and_then(|t| serde_json::from_str(&t).ok());
        let name = summary.as_ref().and_then(|s| s.get("scene")?.as_str().map(str::to_owned)).unwrap_or(stem);
        let dimension = summary.as_ref().and_then(|s| s.get("dimension")?.as_u64()).map(|d| d as usize);
        Ok(Series { dir: dir.to_path_buf(), name, dimension, entries })
    }

    /// Time range (s) of the series: first and last snapshot.
    pub fn time_range(&self) -> (f64, f64) {
        (self.entries[0].time, self.entries[self.entries.len() - 1].time)
    }

    /// The snapshot nearest in time to `t`.
    pub fn nearest(&self, t: f64) -> &SeriesEntry {
        self.entries.iter().min_by(|a, b| (a.time - t).abs().total_cmp(&(b.time - t).abs())).expect("a series is never empty")
    }
}

/// One point-data array: `components` values per particle, stored flat, as f64.
#[derive(Clone, Debug, PartialEq)]
pub struct PointArray {
    pub name: String,
    /// 1 (scalar), 3 (vector) or 9 (tensor, row-major).
    pub components: usize,
    pub values: Vec<f64>,
}

/// The particles of one snapshot: positions (m; z = 0 in 2D) and point data.
#[derive(Clone, Debug, PartialEq)]
pub struct Snapshot {
    pub points: Vec<[f64; 3]>,
    pub arrays: Vec<PointArray>,
}

impl Snapshot {
    /// Reads one `.vtu` file written by [`crate::output::vtu::write_vtu`].
    pub fn read(path: &Path) -> Result<Snapshot> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        let what = path.display().to_string();
        let bad = |m: String| Error::render(&what, m);
        let piece = tags(&text, "Piece").next().ok_or_else(|| bad("no <Piece>: not a VTK UnstructuredGrid".into()))?;
        let n: usize = attribute(piece, "NumberOfPoints")
            .and_then(|s| s.parse().ok())
            .ok_or_else(|| bad("<Piece> has no readable NumberOfPoints".into()))?;
        let points_at = text.find("<Points>").ok_or_else(|| bad("no <Points>".into()))?;
        let mut arrays = Vec::new();
        let mut points = None;
        let mut rest = &text[..];
        let mut offset = 0;
        while let Some(start) = rest.find("<DataArray") {
            let open_end = rest[start..].find('>').ok_or_else(|| bad("unterminated <DataArray>".into()))? + start;
            let tag = &rest[start..open_end];
            let close = rest[open_end..].find("</DataArray>").ok_or_else(|| bad("unterminated <DataArray>".into()))? + open_end;
            let body = &rest[open_end + 1..close];
            let name = unescape(attribute(tag, "Name").unwrap_or(""));
            let ty = attribute(tag, "type").unwrap_or("");
            let components: usize = attribute(tag, "NumberOfComponents").and_then(|s| s.parse().ok()).unwrap_or(1);
            let format = attribute(tag, "format").unwrap_or("");
            let at = offset + start;
            if at < points_at || name == "Points" {
                let values = decode(body, ty, format).map_err(|m| bad(format!("array `{name}`: {m}")))?;
                if values.len() != n * components {
                    return Err(bad(format!("array `{name}` has {} values for {n} points × {components} components", values.len())));
                }
                if at < points_at {
                    arrays.push(PointArray { name, components, values });
                } else {
                    if components != 3 {
                        return Err(bad(format!("<Points> has {components} components, expected 3")));
                    }
                    points = Some(values.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect());
                }
            }
            let consumed = close + "</DataArray>".len();
            offset += consumed;
            rest = &rest[consumed..];
        }
        let points = points.ok_or_else(|| bad("<Points> holds no array".into()))?;
        Ok(Snapshot { points, arrays })
    }

    pub fn array(&self, name: &str) -> Option<&PointArray> {
        self.arrays.iter().find(|a| a.name == name)
    }
}

/// The data of one array as f64, from either encoding.
fn decode(body: &str, ty: &str, format: &str) -> std::result::Result<Vec<f64>, String> {
    match format {
        "ascii" => body.split_ascii_whitespace().map(|w| w.parse::<f64>().map_err(|_| format!("`{w}` is not a number"))).collect(),
        "binary" => {
            let bytes = decode_base64(body)?;
            if bytes.len() < 8 {
                return Err("binary data shorter than its 8-byte header".into());
            }
            let count = u64::from_le_bytes(bytes[..8].try_into().expect("8 bytes")) as usize;
            let data = &bytes[8..];
            if data.len() < count {
                return Err(format!("header announces {count} bytes, {} present", data.len()));
            }
            let data = &data[..count];
            let width = match ty {
                "Float64" | "Int64" => 8,
                "UInt32" => 4,
                "UInt8" => 1,
                other => return Err(format!("type `{other}` is not one the solver writes (Float64, Int64, UInt32, UInt8)")),
            };
            if !count.is_multiple_of(width) {
                return Err(format!("{count} bytes is not a whole number of {ty} values"));
            }
            Ok(data
                .chunks_exact(width)
                .map(|c| match ty {
                    "Float64" => f64::from_le_bytes(c.try_into().expect("8 bytes")),
                    "Int64" => i64::from_le_bytes(c.try_into().expect("8 bytes")) as f64,
                    "UInt32" => f64::from(u32::from_le_bytes(c.try_into().expect("4 bytes"))),
                    _ => f64::from(c[0]),
                })
                .collect())
        }
        other => Err(format!("format `{other}` is not `binary` or `ascii`")),
    }
}

/// Standard base64 (RFC 4648, `=` padding); whitespace is ignored.
fn decode_base64(text: &str) -> std::result::Result<Vec<u8>, String> {
    fn value(c: u8) -> Option<u32> {
        match c {
            b'A'..=b'Z' => Some(u32::from(c - b'A')),
            b'a'..=b'z' => Some(u32::from(c - b'a') + 26),
            b'0'..=b'9' => Some(u32::from(c - b'0') + 52),
            b'+' => Some(62),
            b'/' => Some(63),
            _ => None,
        }
    }
    let chars: Vec<u8> = text.bytes().filter(|c| !c.is_ascii_whitespace()).collect();
    if !chars.len().is_multiple_of(4) {
        return Err("base64 text length is not a multiple of 4".into());
    }
    let mut out = Vec::with_capacity(chars.len() / 4 * 3);
    for q in chars.chunks_exact(4) {
        let pad = q.iter().rev().take_while(|&&c| c == b'=').count();
        let mut v = 0u32;
        for &c in &q[..4 - pad] {
            v = (v << 6) | value(c).ok_or_else(|| format!("`{}` is not a base64 character", c as char))?;
        }
        v <<= 6 * pad as u32;
        out.extend_from_slice(&[(v >> 16) as u8, (v >> 8) as u8, v as u8][..3 - pad]);
    }
    Ok(out)
}

/// The opening tags `<NAME …>` in `text`, each without its `<` and `>`.
fn tags<'a>(text: &'a str, name: &str) -> impl Iterator<Item = &'a str> {
    let open = format!("<{name} ");
    let found: Vec<&'a str> =
        text.match_indices(open.as_str()).filter_map(|(i, _)| text[i..].find('>').map(|e| &text[i + 1..i + e])).collect();
    found.into_iter()
}

/// The value of `key="…"` in a tag (still escaped).
fn attribute<'a>(tag: &'a str, key: &str) -> Option<&'a str> {
    let pat = format!(" {key}=\"");
    let start = tag.find(&pat)? + pat.len();
    let len = tag[start..].find('"')?;
    Some(&tag[start..start + len])
}

/// Undoes [`crate::output::vtu`]'s escaping of the five XML special characters.
fn unescape(s: &str) -> String {
    s.replace("&lt;", "<").replace("&gt;", ">").replace("&quot;", "\"").replace("&apos;", "'").replace("&amp;", "&")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::SymTensor;
    use crate::output::{Field, OutputDir, VtuFormat};

    /// What the writer writes, the reader reads back exactly, in both encodings.
    #[test]
    fn reads_back_what_the_writer_wrote() {
        for format in [VtuFormat::Binary, VtuFormat::Ascii] {
            let dir = std::env::temp_dir().join(format!("sphsolid-render-read-{}-{format:?}", std::process::id()));
            let _ = std::fs::remove_dir_all(&dir);
            let mut out = OutputDir::create(&dir).unwrap().with_format(format);
            let pts = [[0.1, 0.2, 0.3], [1.0 / 3.0, -2.5e-7, 0.0]];
            let p = [1.5e8, -3.0];
            let v = [[1.0, 2.0, 3.0], [-4.0, 5.0, 6.0]];
            let s = [SymTensor::new(1.0, 2.0, 3.0, 4.0, 5.0, 6.0), SymTensor::ZERO];
            let ids = [7u32, 4_000_000_000];
            let fields = [Field::scalar("p<&>", &p), Field::vector("v", &v), Field::sym_tensor("s", &s), Field::uint32("id", &ids)];
            out.write_snapshot(0.0, &pts, &fields).unwrap();
            out.write_snapshot(2.5e-5, &pts, &fields).unwrap();
            let series = Series::open(&dir).unwrap();
            assert_eq!(series.entries.len(), 2);
            assert_eq!(series.entries[1].index, 1);
            assert_eq!(series.time_range(), (0.0, 2.5e-5));
            assert_eq!(series.nearest(2.0e-5).index, 1);
            let snap = Snapshot::read(&series.entries[1].file).unwrap();
            assert_eq!(snap.points, pts);
            assert_eq!(snap.array("p<&>").unwrap().values, p);
            assert_eq!(snap.array("v").unwrap().values, [1.0, 2.0, 3.0, -4.0, 5.0, 6.0]);
            let sv = &snap.array("s").unwrap().values;
            assert_eq!((sv[0], sv[1], sv[2], sv[4], sv[5], sv[8]), (1.0, 6.0, 5.0, 2.0, 4.0, 3.0));
            assert_eq!(snap.array("id").unwrap().values, [7.0, 4.0e9]);
            std::fs::remove_dir_all(&dir).ok();
        }
    }

    #[test]
    fn base64_decodes_rfc4648_vectors_and_refuses_garbage() {
        for (plain, coded) in [("", ""), ("f", "Zg=="), ("fo", "Zm8="), ("foo", "Zm9v"), ("foob", "Zm9vYg=="), ("foobar", "Zm9vYmFy")] {
            assert_eq!(decode_base64(coded).unwrap(), plain.as_bytes());
        }
        assert!(decode_base64("Zm9").is_err());
        assert!(decode_base64("Zm!v").is_err());
    }
}
