//! The byte layout of a checkpoint file: a fixed header (magic text, format version,
//! dimension), then little-endian primitives and length-prefixed arrays in the order
//! `checkpoint::write_body` puts them, then an FNV-1a 64 checksum of everything before it.
//!
//! Floats are stored as their IEEE-754 bits, so a state read back is bit for bit the state
//! written. Every read checks that the bytes are there (a cut file is "truncated", never a
//! panic) and every array length is checked against the bytes left before anything is
//! allocated (a corrupt length cannot ask for gigabytes).

use crate::math::{Matrix, SymTensor, Vector};

/// The first bytes of every checkpoint file.
pub const MAGIC: &[u8; 20] = b"SPHSOLID CHECKPOINT\n";

/// Layout version: raised whenever the order or meaning of the fields changes; a file of
/// another version is refused (not guessed at). 2: the run's output-time diagnostics (stress
/// roughness, volume error) after the outputs' positions. 3: the plastic points' failure flag
/// (bit 1 of the yielding word).
pub const FORMAT_VERSION: u32 = 3;

/// FNV-1a, 64 bits: the checksum of the file, the hash of the scene text and of the output
/// files' prefixes. Not cryptographic: it detects corruption and changes, not forgery.
pub fn fnv1a64(bytes: &[u8]) -> u64 {
    fnv1a64_from(FNV_OFFSET, bytes)
}

const FNV_OFFSET: u64 = 0xcbf2_9ce4_8422_2325;

/// FNV-1a continued from the hash `h` of the bytes before.
fn fnv1a64_from(mut h: u64, bytes: &[u8]) -> u64 {
    for &b in bytes {
        h ^= b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// Writes values to a stream (a buffered file), hashing them on the way: nothing of the size of
/// the state is held in memory (a checkpoint of 1 M particles is about 0.8 GB). The first I/O
/// error is kept and returned by [`Writer::finish`].
pub struct Writer<W: std::io::Write> {
    out: W,
    hash: u64,
    error: Option<std::io::Error>,
}

impl<W: std::io::Write> Writer<W> {
    /// A writer that starts with the header for dimension `d`.
    pub fn with_header(out: W, d: usize) -> Self {
        let mut w = Writer { out, hash: FNV_OFFSET, error: None };
        w.bytes(MAGIC);
        w.u32(FORMAT_VERSION);
        w.u32(d as u32);
        w
    }
    fn bytes(&mut self, b: &[u8]) {
        self.hash = fnv1a64_from(self.hash, b);
        if self.error.is_none() {
            if let Err(e) = self.out.write_all(b) {
                self.error = Some(e);
            }
        }
    }
    pub fn u8(&mut self, v: u8) {
        self.bytes(&[v]);
    }
    pub fn bool(&mut self, v: bool) {
        self.u8(u8::from(v));
    }
    pub fn u32(&mut self, v: u32) {
        self.bytes(&v.to_le_bytes());
    }
    pub fn u64(&mut self, v: u64) {
        self.bytes(&v.to_le_bytes());
    }
    pub fn f64(&mut self, v: f64) {
        self.bytes(&v.to_bits().to_le_bytes());
    }
    pub fn len(&mut self, n: usize) {
        self.u64(n as u64);
    }
    pub fn str(&mut self, s: &str) {
        self.len(s.len());
        self.bytes(s.as_bytes());
    }
    pub fn f64s(&mut self, v: &[f64]) {
        self.len(v.len());
        v.iter().for_each(|&x| self.f64(x));
    }
    pub fn u32s(&mut self, v: &[u32]) {
        self.len(v.len());
        v.iter().for_each(|&x| self.u32(x));
    }
    pub fn usizes(&mut self, v: &[usize]) {
        self.len(v.len());
        v.iter().for_each(|&x| self.u64(x as u64));
    }
    pub fn vectors<const D: usize>(&mut self, v: &[Vector<D>]) {
        self.len(v.len());
        v.iter().flat_map(|x| x.iter()).for_each(|&x| self.f64(x));
    }
    pub fn matrices<const D: usize>(&mut self, v: &[Matrix<D>]) {
        self.len(v.len());
        v.iter().flat_map(|m| m.iter()).for_each(|&x| self.f64(x));
    }
    pub fn tensors(&mut self, v: &[SymTensor]) {
        self.len(v.len());
        v.iter().flat_map(|t| t.0.iter()).for_each(|&x| self.f64(x));
    }
    /// Appends the checksum and flushes; returns the stream, or the first I/O error.
    pub fn finish(mut self) -> std::io::Result<W> {
        let sum = self.hash;
        self.u64(sum);
        if let Some(e) = self.error {
            return Err(e);
        }
        self.out.flush()?;
        Ok(self.out)
    }
}

/// A read failure: what was being read and why (the caller names the file).
pub type ReadResult<T> = std::result::Result<T, String>;

/// Reads values back in the order they were written.
#[derive(Debug)]
pub struct Reader<'a> {
    buf: &'a [u8],
    pos: usize,
}

impl<'a> Reader<'a> {
    /// Checks the magic text, the checksum and the version; returns the reader (positioned
    /// after the header) and the file's dimension.
    pub fn open(bytes: &'a [u8]) -> ReadResult<(Self, usize)> {
        if bytes.len() < MAGIC.len() || &bytes[..MAGIC.len()] != MAGIC {
            return Err("not a sphsolid checkpoint (it does not start with the checkpoint header)".into());
        }
        if bytes.len() < MAGIC.len() + 16 {
            return Err("truncated checkpoint (shorter than its header)".into());
        }
        let version = u32::from_le_bytes(bytes[MAGIC.len()..MAGIC.len() + 4].try_into().unwrap());
        if version != FORMAT_VERSION {
            return Err(format!(
                "checkpoint format version {version}; this sphsolid reads version {FORMAT_VERSION} only (resume it with the sphsolid that wrote it, or rerun)"
            ));
        }
        let (body, sum) = bytes.split_at(bytes.len() - 8);
        if fnv1a64(body) != u64::from_le_bytes(sum.try_into().unwrap()) {
            return Err("corrupt checkpoint: its checksum does not match its content (the file was cut or changed)".into());
        }
        let mut r = Reader { buf: body, pos: MAGIC.len() + 4 };
        let d = r.u32()? as usize;
        Ok((r, d))
    }
    fn take(&mut self, n: usize) -> ReadResult<&'a [u8]> {
        if self.buf.len() - self.pos < n {
            return Err(format!("truncated checkpoint ({} bytes wanted at byte {}, {} left)", n, self.pos, self.buf.len() - self.pos));
        }
        let s = &self.buf[self.pos..self.pos + n];
        self.pos += n;
        Ok(s)
    }
    pub fn u8(&mut self) -> ReadResult<u8> {
        Ok(self.take(1)?[0])
    }
    pub fn bool(&mut self) -> ReadResult<bool> {
        match self.u8()? {
            0 => Ok(false),
            1 => Ok(true),
            b => Err(format!("corrupt checkpoint: {b} at byte {} is not a flag", self.pos - 1)),
        }
    }
    pub fn u32(&mut self) -> ReadResult<u32> {
        Ok(u32::from_le_bytes(self.take(4)?.try_into().unwrap()))
    }
    pub fn u64(&mut self) -> ReadResult<u64> {
        Ok(u64::from_le_bytes(self.take(8)?.try_into().unwrap()))
    }
    pub fn f64(&mut self) -> ReadResult<f64> {
        Ok(f64::from_bits(self.u64()?))
    }
    /// An array length whose `item_bytes`-byte items must still be in the file.
    pub fn len(&mut self, item_bytes: usize) -> ReadResult<usize> {
        let n = self.u64()?;
        let left = (self.buf.len() - self.pos) as u64;
        if n.saturating_mul(item_bytes.max(1) as u64) > left {
            return Err(format!("truncated checkpoint (an array of {n} items at byte {}, {left} bytes left)", self.pos - 8));
        }
        Ok(n as usize)
    }
    pub fn str(&mut self) -> ReadResult<String> {
        let n = self.len(1)?;
        String::from_utf8(self.take(n)?.to_vec()).map_err(|_| "corrupt checkpoint: a text field is not UTF-8".to_string())
    }
    pub fn f64s(&mut self) -> ReadResult<Vec<f64>> {
        let n = self.len(8)?;
        (0..n).map(|_| self.f64()).collect()
    }
    pub fn u32s(&mut self) -> ReadResult<Vec<u32>> {
        let n = self.len(4)?;
        (0..n).map(|_| self.u32()).collect()
    }
    pub fn usizes(&mut self) -> ReadResult<Vec<usize>> {
        let n = self.len(8)?;
        (0..n).map(|_| self.u64().map(|v| v as usize)).collect()
    }
    pub fn vectors<const D: usize>(&mut self) -> ReadResult<Vec<Vector<D>>> {
        let n = self.len(8 * D)?;
        (0..n).map(|_| Ok(Vector::<D>::from_iterator((0..D).map(|_| self.f64()).collect::<ReadResult<Vec<_>>>()?))).collect()
    }
    pub fn matrices<const D: usize>(&mut self) -> ReadResult<Vec<Matrix<D>>> {
        let n = self.len(8 * D * D)?;
        (0..n).map(|_| Ok(Matrix::<D>::from_iterator((0..D * D).map(|_| self.f64()).collect::<ReadResult<Vec<_>>>()?))).collect()
    }
    pub fn tensors(&mut self) -> ReadResult<Vec<SymTensor>> {
        let n = self.len(48)?;
        (0..n)
            .map(|_| {
                let mut t = [0.0; 6];
                for c in t.iter_mut() {
                    *c = self.f64()?;
                }
                Ok(SymTensor(t))
            })
            .collect()
    }
    /// Whether every byte before the checksum was read (a longer body is corrupt).
    pub fn at_end(&self) -> bool {
        self.pos == self.buf.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_round_trip_bit_for_bit_and_damage_is_named() {
        let mut w = Writer::with_header(Vec::new(), 2);
        w.f64(-0.0);
        w.f64(f64::NAN);
        w.f64s(&[1.0 / 3.0, 1e-300]);
        w.vectors(&[Vector::<2>::new(1.5, -2.5)]);
        w.matrices(&[Matrix::<2>::new(1.0, 2.0, 3.0, 4.0)]);
        w.str("blocks");
        w.bool(true);
        let bytes = w.finish().unwrap();
        let (mut r, d) = Reader::open(&bytes).unwrap();
        assert_eq!(d, 2);
        assert_eq!(r.f64().unwrap().to_bits(), (-0.0f64).to_bits());
        assert_eq!(r.f64().unwrap().to_bits(), f64::NAN.to_bits());
        assert_eq!(r.f64s().unwrap(), [1.0 / 3.0, 1e-300]);
        assert_eq!(r.vectors::<2>().unwrap(), [Vector::<2>::new(1.5, -2.5)]);
        assert_eq!(r.matrices::<2>().unwrap(), [Matrix::<2>::new(1.0, 2.0, 3.0, 4.0)]);
        assert_eq!(r.str().unwrap(), "blocks");
        assert!(r.bool().unwrap());
        assert!(r.at_end());

        let mut cut = bytes.clone();
        cut.truncate(bytes.len() - 3);
        assert!(Reader::open(&cut).unwrap_err().contains("checksum"));
        let mut flipped = bytes.clone();
        flipped[40] ^= 1;
        assert!(Reader::open(&flipped).unwrap_err().contains("checksum"));
        let mut other = bytes.clone();
        other[MAGIC.len()] = 9;
        assert!(Reader::open(&other).unwrap_err().contains("version 9"));
        assert!(Reader::open(b"hello").unwrap_err().contains("not a sphsolid checkpoint"));
    }
}
