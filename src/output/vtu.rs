//! VTK XML UnstructuredGrid (`.vtu`) writer for particles, hand-written.
//!
//! Each particle is one `VTK_VERTEX` cell (type 1), so ParaView shows particles without a
//! "Glyph" or "Point Gaussian" filter and every cell filter (threshold, extract selection)
//! works per particle. The layout is
//!
//! ```text
//! <VTKFile type="UnstructuredGrid" version="1.0" byte_order="LittleEndian" header_type="UInt64">
//!   <UnstructuredGrid><Piece NumberOfPoints="N" NumberOfCells="N">
//!     <PointData> one <DataArray type="Float64" Name=… NumberOfComponents=1|3|9> per field
//!                 (type="UInt32" for integer fields: the particle ids) </PointData>
//!     <Points> Float64 × 3 </Points>
//!     <Cells> connectivity Int64 [0, 1, …, N−1], offsets Int64 [1, 2, …, N], types UInt8 [1; N] </Cells>
//!   </Piece></UnstructuredGrid>
//! </VTKFile>
//! ```
//!
//! **Encodings.** [`VtuFormat::Binary`] (the default) writes every array inline as
//! `format="binary"`: base64 of *one* byte stream made of a little-endian UInt64 header holding
//! the number of data bytes, followed by the little-endian data. Header and data are encoded
//! together (not as two separately padded base64 blocks — that split is only used by VTK for
//! compressed arrays). Binary is exact (no decimal round-trip) and keeps NaN/Inf, so the last
//! snapshot of an unstable run still opens. [`VtuFormat::Ascii`] writes `{:e}` decimal text
//! (shortest round-trip digits); it is for reading by eye and diffing. VTK's ASCII parser may
//! not read `NaN`/`inf`, so use Binary for production runs.
//!
//! **Tensors** are written as 9-component arrays in row-major order
//! (xx, xy, xz, yx, yy, yz, zx, zy, zz). ParaView and meshio take 9-component arrays as full
//! tensors in every version; 6-component "symmetric tensor" arrays are understood only by
//! recent ParaView and use VTK's order (xx, yy, zz, xy, yz, xz), which differs from our Voigt
//! order (xx, yy, zz, yz, zx, xy) and would invite mistakes. The price is 3 extra doubles per
//! particle per tensor.
//!
//! **Why not vtkio.** vtkio 0.6.3 depends on nom 3.2.1, which rustc reports as containing code
//! that a future Rust will reject (future-incompatibility warning), and vtkio 0.7 is only a
//! release candidate. Writing this subset of the format is ~200 lines with no dependency, so
//! vtkio was removed from Cargo.toml.
//!
//! Files are written to `<name>.tmp` and renamed into place, so a reader (or an interrupted run)
//! never sees a half-written snapshot.

use super::{Field, FieldData};
use crate::error::{Error, Result};
use std::io::Write;
use std::path::Path;

/// How array data is written inside the `.vtu` file.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum VtuFormat {
    /// Inline base64 of (UInt64 byte count ‖ little-endian data). Exact and compact.
    #[default]
    Binary,
    /// Decimal text, for inspection and diffs.
    Ascii,
}

impl VtuFormat {
    fn attribute(self) -> &'static str {
        match self {
            VtuFormat::Binary => "binary",
            VtuFormat::Ascii => "ascii",
        }
    }
}

/// VTK cell type of a single point.
const VTK_VERTEX: u8 = 1;

/// Writes one `.vtu` file at `path` (via a temporary file renamed into place).
///
/// `points` are the particle positions (2D padded with z = 0); every field must have one entry
/// per point, otherwise [`Error::Output`] names the field and both lengths.
pub fn write_vtu(path: &Path, points: &[[f64; 3]], fields: &[Field<'_>], format: VtuFormat) -> Result<()> {
    let n = points.len();
    for f in fields {
        if f.data.len() != n {
            return Err(Error::Output(format!("{}: field `{}` has {} values for {} particles", path.display(), f.name, f.data.len(), n)));
        }
    }
    super::atomic::write_replace(path, |w| write_body(w, points, fields, format))
}

fn write_body<W: Write>(w: &mut W, points: &[[f64; 3]], fields: &[Field<'_>], format: VtuFormat) -> std::io::Result<()> {
    let n = points.len();
    writeln!(w, r#"<?xml version="1.0"?>"#)?;
    writeln!(w, r#"<VTKFile type="UnstructuredGrid" version="1.0" byte_order="LittleEndian" header_type="UInt64">"#)?;
    writeln!(w, "  <UnstructuredGrid>")?;
    writeln!(w, r#"    <Piece NumberOfPoints="{n}" NumberOfCells="{n}">"#)?;

    // Active attributes: the first real-valued field of each kind, so ParaView colours by
    // something sensible (not by the ids).
    let mut active = String::new();
    for (attr, pick) in [("Scalars", 1usize), ("Vectors", 3), ("Tensors", 9)] {
        if let Some(f) = fields.iter().find(|f| f.data.components() == pick && !matches!(f.data, FieldData::UInt32(_))) {
            active.push_str(&format!(r#" {attr}="{}""#, xml_escape(f.name)));
        }
    }
    writeln!(w, "      <PointData{active}>")?;
    for f in fields {
        let comps = f.data.components();
        let ty = if matches!(f.data, FieldData::UInt32(_)) { "UInt32" } else { "Float64" };
        open_array(w, ty, Some(f.name), comps, format)?;
        match f.data {
            FieldData::UInt32(v) => match format {
                VtuFormat::Binary => {
                    let mut b = Base64::new(&mut *w);
                    b.push(&((4 * n) as u64).to_le_bytes())?;
                    for x in v {
                        b.push(&x.to_le_bytes())?;
                    }
                    b.finish()?;
                }
                VtuFormat::Ascii => write_ascii(w, v.iter())?,
            },
            FieldData::Scalar(v) => write_f64s(w, format, n, v.iter().copied())?,
            FieldData::Vector(v) => write_f64s(w, format, 3 * n, v.iter().flatten().copied())?,
            FieldData::SymTensor(v) => write_f64s(w, format, 9 * n, v.iter().flat_map(|t| (0..9).map(move |k| t.get(k / 3, k % 3))))?,
        }
        close_array(w)?;
    }
    writeln!(w, "      </PointData>")?;

    writeln!(w, "      <Points>")?;
    open_array(w, "Float64", Some("Points"), 3, format)?;
    write_f64s(w, format, 3 * n, points.iter().flatten().copied())?;
    close_array(w)?;
    writeln!(w, "      </Points>")?;

    writeln!(w, "      <Cells>")?;
    open_array(w, "Int64", Some("connectivity"), 1, format)?;
    write_i64s(w, format, n, 0..n as i64)?;
    close_array(w)?;
    open_array(w, "Int64", Some("offsets"), 1, format)?;
    write_i64s(w, format, n, 1..=n as i64)?;
    close_array(w)?;
    open_array(w, "UInt8", Some("types"), 1, format)?;
    match format {
        VtuFormat::Binary => {
            let mut b = Base64::new(&mut *w);
            b.push(&(n as u64).to_le_bytes())?;
            for _ in 0..n {
                b.push(&[VTK_VERTEX])?;
            }
            b.finish()?;
        }
        VtuFormat::Ascii => write_ascii(w, (0..n).map(|_| VTK_VERTEX))?,
    }
    close_array(w)?;
    writeln!(w, "      </Cells>")?;

    writeln!(w, "    </Piece>")?;
    writeln!(w, "  </UnstructuredGrid>")?;
    writeln!(w, "</VTKFile>")
}

fn open_array<W: Write>(w: &mut W, ty: &str, name: Option<&str>, comps: usize, format: VtuFormat) -> std::io::Result<()> {
    write!(w, r#"        <DataArray type="{ty}""#)?;
    if let Some(name) = name {
        write!(w, r#" Name="{}""#, xml_escape(name))?;
    }
    write!(w, r#" NumberOfComponents="{comps}" format="{}">"#, format.attribute())?;
    writeln!(w)?;
    write!(w, "          ")
}

fn close_array<W: Write>(w: &mut W) -> std::io::Result<()> {
    writeln!(w)?;
    writeln!(w, "        </DataArray>")
}

/// `count` doubles from `values`, in the given encoding.
fn write_f64s<W: Write>(w: &mut W, format: VtuFormat, count: usize, values: impl Iterator<Item = f64>) -> std::io::Result<()> {
    match format {
        VtuFormat::Binary => write_base64_words(w, count, values.map(f64::to_le_bytes)),
        VtuFormat::Ascii => write_ascii(w, values.map(Sci)),
    }
}

fn write_i64s<W: Write>(w: &mut W, format: VtuFormat, count: usize, values: impl Iterator<Item = i64>) -> std::io::Result<()> {
    match format {
        VtuFormat::Binary => write_base64_words(w, count, values.map(i64::to_le_bytes)),
        VtuFormat::Ascii => write_ascii(w, values),
    }
}

/// A binary DataArray of `count` 8-byte words: the byte-count header, then the words, base64.
fn write_base64_words<W: Write>(w: &mut W, count: usize, words: impl Iterator<Item = [u8; 8]>) -> std::io::Result<()> {
    let mut b = Base64::new(w);
    b.push(&((count * 8) as u64).to_le_bytes())?;
    for word in words {
        b.push(&word)?;
    }
    b.finish()
}

/// f64 in shortest round-trip scientific notation.
struct Sci(f64);
impl std::fmt::Display for Sci {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{:e}", self.0)
    }
}

fn write_ascii<W: Write, T: std::fmt::Display>(w: &mut W, values: impl Iterator<Item = T>) -> std::io::Result<()> {
    for (k, v) in values.enumerate() {
        if k > 0 {
            if k % 9 == 0 {
                write!(w, "\n          ")?;
            } else {
                write!(w, " ")?;
            }
        }
        write!(w, "{v}")?;
    }
    Ok(())
}

/// Escapes the five XML special characters for use inside an attribute value.
pub(crate) fn xml_escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            c => out.push(c),
        }
    }
    out
}

const B64: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";

/// Streaming base64 encoder (RFC 4648, standard alphabet, `=` padding, no line breaks).
struct Base64<W: Write> {
    out: W,
    pending: [u8; 3],
    n: usize,
    buf: Vec<u8>,
}

impl<W: Write> Base64<W> {
    fn new(out: W) -> Self {
        Base64 { out, pending: [0; 3], n: 0, buf: Vec::with_capacity(8192) }
    }

    #[inline]
    fn push(&mut self, mut bytes: &[u8]) -> std::io::Result<()> {
        // Complete a pending group, then encode whole 3-byte groups straight from `bytes`.
        if self.n > 0 {
            while self.n < 3 {
                match bytes.split_first() {
                    Some((&b, rest)) => {
                        self.pending[self.n] = b;
                        self.n += 1;
                        bytes = rest;
                    }
                    None => return Ok(()),
                }
            }
            let [a, b, c] = self.pending;
            self.quad(a, b, c);
            self.n = 0;
        }
        let mut groups = bytes.chunks_exact(3);
        for g in &mut groups {
            self.quad(g[0], g[1], g[2]);
        }
        let rest = groups.remainder();
        self.pending[..rest.len()].copy_from_slice(rest);
        self.n = rest.len();
        if self.buf.len() >= 8188 {
            self.out.write_all(&self.buf)?;
            self.buf.clear();
        }
        Ok(())
    }

    /// Encodes 3 bytes as 4 characters.
    #[inline(always)]
    fn quad(&mut self, a: u8, b: u8, c: u8) {
        let v = (u32::from(a) << 16) | (u32::from(b) << 8) | u32::from(c);
        self.buf.extend_from_slice(&[
            B64[(v >> 18) as usize & 63],
            B64[(v >> 12) as usize & 63],
            B64[(v >> 6) as usize & 63],
            B64[v as usize & 63],
        ]);
    }

    /// Encodes the first `k` (1..=3) pending bytes as 4 characters, padding with `=`.
    #[inline]
    fn emit(&mut self, k: usize) {
        let [a, b, c] = self.pending;
        let (b, c) = (if k > 1 { b } else { 0 }, if k > 2 { c } else { 0 });
        let v = (u32::from(a) << 16) | (u32::from(b) << 8) | u32::from(c);
        self.buf.push(B64[(v >> 18) as usize & 63]);
        self.buf.push(B64[(v >> 12) as usize & 63]);
        self.buf.push(if k > 1 { B64[(v >> 6) as usize & 63] } else { b'=' });
        self.buf.push(if k > 2 { B64[v as usize & 63] } else { b'=' });
    }

    fn finish(mut self) -> std::io::Result<()> {
        if self.n > 0 {
            self.emit(self.n);
        }
        self.out.write_all(&self.buf)
    }
}

/// Decodes standard base64 (test helper for reading our own files back).
#[cfg(test)]
pub(crate) fn decode_base64(text: &str) -> Vec<u8> {
    let mut val = [0u8; 256];
    for (i, &c) in B64.iter().enumerate() {
        val[c as usize] = i as u8;
    }
    let chars: Vec<u8> = text.bytes().filter(|c| !c.is_ascii_whitespace()).collect();
    assert_eq!(chars.len() % 4, 0, "base64 length not a multiple of 4");
    let mut out = Vec::with_capacity(chars.len() / 4 * 3);
    for q in chars.chunks(4) {
        let pad = q.iter().filter(|&&c| c == b'=').count();
        let v = q.iter().fold(0u32, |acc, &c| (acc << 6) | if c == b'=' { 0 } else { u32::from(val[c as usize]) });
        let bytes = [(v >> 16) as u8, (v >> 8) as u8, v as u8];
        out.extend_from_slice(&bytes[..3 - pad]);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::SymTensor;

    #[test]
    fn base64_matches_rfc4648_vectors() {
        for (plain, coded) in
            [("", ""), ("f", "Zg=="), ("fo", "Zm8="), ("foo", "Zm9v"), ("foob", "Zm9vYg=="), ("fooba", "Zm9vYmE="), ("foobar", "Zm9vYmFy")]
        {
            let mut out = Vec::new();
            let mut b = Base64::new(&mut out);
            b.push(plain.as_bytes()).unwrap();
            b.finish().unwrap();
            assert_eq!(std::str::from_utf8(&out).unwrap(), coded);
            assert_eq!(decode_base64(coded), plain.as_bytes());
        }
    }

    #[test]
    fn field_length_mismatch_is_an_error() {
        let dir = std::env::temp_dir().join(format!("sphsolid-vtu-len-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let pts = [[0.0; 3]; 2];
        let bad = [1.0];
        let err = write_vtu(&dir.join("a.vtu"), &pts, &[Field::scalar("p", &bad)], VtuFormat::Binary).unwrap_err();
        assert!(err.to_string().contains("field `p` has 1 values for 2 particles"), "{err}");
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn ascii_and_binary_carry_the_same_numbers() {
        let dir = std::env::temp_dir().join(format!("sphsolid-vtu-ascii-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let pts = [[0.1, 0.2, 0.0], [1.0 / 3.0, -2.5e-7, 0.0]];
        let s = [SymTensor::new(1.0, 2.0, 3.0, 4.0, 5.0, 6.0), SymTensor::ZERO];
        let fields = [Field::sym_tensor("stress", &s)];
        write_vtu(&dir.join("a.vtu"), &pts, &fields, VtuFormat::Ascii).unwrap();
        let text = std::fs::read_to_string(dir.join("a.vtu")).unwrap();
        // Row-major 9 components: xx xy xz / yx yy yz / zx zy zz.
        assert!(text.contains("1e0 6e0 5e0 6e0 2e0 4e0 5e0 4e0 3e0"), "{text}");
        assert!(text.contains("3.333333333333333e-1 -2.5e-7 0e0"), "{text}");
        assert!(!dir.join("a.vtu.tmp").exists());
        std::fs::remove_dir_all(&dir).ok();
    }

    /// Ids go out as exact UInt32 (4 bytes each after the UInt64 byte count), not as the
    /// active scalars.
    #[test]
    fn uint32_fields_are_written_as_uint32() {
        let dir = std::env::temp_dir().join(format!("sphsolid-vtu-u32-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let pts = [[0.0; 3]; 3];
        let ids = [7u32, 0, u32::MAX];
        let p = [1.0, 2.0, 3.0];
        let fields = [Field::uint32("particle_id", &ids), Field::scalar("pressure", &p)];
        write_vtu(&dir.join("a.vtu"), &pts, &fields, VtuFormat::Ascii).unwrap();
        let text = std::fs::read_to_string(dir.join("a.vtu")).unwrap();
        assert!(text.contains(r#"<DataArray type="UInt32" Name="particle_id" NumberOfComponents="1" format="ascii">"#), "{text}");
        assert!(text.contains("7 0 4294967295"), "{text}");
        assert!(text.contains(r#"Scalars="pressure""#), "{text}");
        write_vtu(&dir.join("b.vtu"), &pts, &fields, VtuFormat::Binary).unwrap();
        let text = std::fs::read_to_string(dir.join("b.vtu")).unwrap();
        let start = text.find(r#"Name="particle_id""#).unwrap();
        let body = &text[start..];
        let data = body[body.find('>').unwrap() + 1..body.find("</DataArray>").unwrap()].trim();
        let bytes = decode_base64(data);
        let mut expect = 12u64.to_le_bytes().to_vec();
        for x in ids {
            expect.extend_from_slice(&x.to_le_bytes());
        }
        assert_eq!(bytes, expect);
        std::fs::remove_dir_all(&dir).ok();
    }
}
