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

    /// A `sphsolid study` request that cannot be run: names the flag and what is allowed.
    #[error("{flag}: {message}")]
    Study { flag: String, message: String },
}

impl Error {
    pub fn scene(file: impl Into<PathBuf>, field: impl Into<String>, message: impl Into<String>) -> Self {
        Error::Scene { file: file.into(), field: field.into(), message: message.into() }
    }
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Io { path: path.into(), source }
    }
}
