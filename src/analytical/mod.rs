//! Closed-form solutions used as references by the verification (no SPH, no FEM).
//!
//! - [`uniaxial`]: a single von Mises material point under monotonic uniaxial stress and
//!   uniaxial strain, and elastic unloading from it, for every [`Hardening`] law.
//!
//! [`Hardening`]: crate::material::Hardening

pub mod uniaxial;
