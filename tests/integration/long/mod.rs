//! The full tier: modules that run long simulations (minutes each). `cargo test-fast` skips them
//! (`--skip long::`); the full `cargo test` runs them.

mod contact_friction;
mod failure;
mod lame;
mod oscillating_plate;
mod remedies;
mod study_convergence;
mod uniaxial_compression;
mod variable_resolution;
mod verification;
