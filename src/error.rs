//! The library's error type: every failure a user can cause or meet, with what to do about it.

use std::path::PathBuf;

pub type Result<T> = std::result::Result<T, Error>;

#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A scene file breaks a rule: names the file, the field and what is allowed.
    #[error("{file}: field `{field}`: {message}")]
    Scene { file: PathBuf, field: String, message: String },

    /// The scene fixes a time step above the stable limit.
    #[error("{file}: field `run.dt`: {dt:.4e} s is above the stable limit {limit:.4e} s (cfl · dx / max(c + |v|)); lower it or set `run.allow_unstable_dt = true`")]
    UnstableTimeStep { file: PathBuf, dt: f64, limit: f64 },

    /// The run went unstable; the last good output is kept.
    #[error("run stopped at step {step}, t = {time:.6e} s: {diagnosis}")]
    Unstable { step: u64, time: f64, diagnosis: String },

    /// A setting asks for something this machine cannot do (e.g. the AVX-512 backend on a CPU
    /// without it).
    #[error("{setting}: {message}")]
    Unsupported { setting: String, message: String },

    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },

    #[error("{0}")]
    Output(String),

    /// An output file could not be written (disk full, permission denied, …): names the file
    /// and the operating system's error. The files completed before it are kept.
    #[error("cannot write {path}: {source}")]
    Write {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },

    /// The output folder holds files that are not an earlier run of the same scene: names the
    /// folder and (the first few of) those files.
    #[error("output folder {dir}: {message}")]
    OutputFolder { dir: PathBuf, message: String },
    /// A checkpoint or resume refused: a missing, corrupt or foreign checkpoint, a changed
    /// scene, an output folder changed since the checkpoint. Names the file and the fault.
    #[error("{path}: {message}")]
    Checkpoint { path: PathBuf, message: String },

    /// `sphsolid render` refused its input: names the flag or file (`what`) and what is wrong or
    /// allowed.
    #[error("{what}: {message}")]
    Render { what: String, message: String },

    /// A `sphsolid study` request that cannot be run: names the flag and what is allowed.
    #[error("{flag}: {message}")]
    Study { flag: String, message: String },

    /// `sphsolid reduce` refused: names the flag, field or body (`what`) and what is allowed
    /// (the reducible planes, a free output file).
    #[error("{what}: {message}")]
    Symmetry { what: String, message: String },
}

impl Error {
    /// A scene refusal. Values the file gave that are echoed in the field or the message are
    /// cut to [`MAX_ECHOED_CHARS`] characters (a 10 MB name must not make a 10 MB message).
    pub fn scene(file: impl Into<PathBuf>, field: impl Into<String>, message: impl Into<String>) -> Self {
        let (field, message) = (field.into(), message.into());
        Error::Scene { file: file.into(), field: cap_field(&field), message: cap_quoted(&message) }
    }
    pub fn render(what: impl Into<String>, message: impl Into<String>) -> Self {
        Error::Render { what: what.into(), message: message.into() }
    }
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Io { path: path.into(), source }
    }
    /// A failed write of an output file.
    pub fn write(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Write { path: path.into(), source }
    }
}

/// The longest value (a quoted string, a key of a field path) echoed whole in a message; a
/// longer one is cut to this many characters and followed by "…(N characters)".
pub const MAX_ECHOED_CHARS: usize = 80;

fn cut(run: &str) -> String {
    let n = run.chars().count();
    if n <= MAX_ECHOED_CHARS {
        return run.to_string();
    }
    let head: String = run.chars().take(MAX_ECHOED_CHARS).collect();
    format!("{head}…({n} characters)")
}

/// `message` with the text between each pair of `"` or of `` ` `` cut by [`cut`].
fn cap_quoted(message: &str) -> String {
    if message.len() <= MAX_ECHOED_CHARS {
        return message.to_string();
    }
    let mut out = String::with_capacity(message.len().min(4096));
    let mut rest = message;
    while let Some(i) = rest.find(['"', '`']) {
        let quote = rest[i..].chars().next().unwrap_or('"');
        out.push_str(&rest[..=i]);
        let after = &rest[i + 1..];
        match after.find(quote) {
            Some(j) => {
                out.push_str(&cut(&after[..j]));
                out.push(quote);
                rest = &after[j + 1..];
            }
            None => {
                // An unmatched quote: cut what follows it.
                out.push_str(&cut(after));
                return out;
            }
        }
    }
    out.push_str(rest);
    out
}

/// A field path with each over-long key cut by [`cut`].
fn cap_field(field: &str) -> String {
    if field.len() <= MAX_ECHOED_CHARS {
        return field.to_string();
    }
    let mut out = String::new();
    let mut run = String::new();
    for c in field.chars() {
        if matches!(c, '.' | '[' | ']') {
            out.push_str(&cut(&run));
            run.clear();
            out.push(c);
        } else {
            run.push(c);
        }
    }
    out.push_str(&cut(&run));
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn long_values_are_cut() {
        let long = "x".repeat(10_000);
        let e = Error::scene("a.toml", format!("materials.{long}.density"), format!("got \"{long}\"; must be short; `{long}`"));
        let shown = e.to_string();
        assert!(shown.len() < 600, "{} characters", shown.len());
        assert_eq!(shown.matches("…(10000 characters)").count(), 3, "{shown}");
        assert!(shown.starts_with(&format!("a.toml: field `materials.{}…(10000 characters).density`", "x".repeat(80))), "{shown}");
        // Short values and the text around them are untouched.
        let e = Error::scene("a.toml", "name", "got \"ab\"; must be a non-empty name");
        assert_eq!(e.to_string(), "a.toml: field `name`: got \"ab\"; must be a non-empty name");
    }
}
