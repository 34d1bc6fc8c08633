//! # sphsolid
//!
//! Smoothed particle hydrodynamics for 2D and 3D elastic-plastic solids, after Song, Sakai &
//! Yamashita (2001): cubic spline kernel, the Libersky–Petschek momentum equation, strain rate
//! from the SPH velocity gradient, and von Mises plasticity by the FEM "Dp matrix" or by radial
//! return. `ARCHITECTURE.md` maps modules to the stages of one time step.
//!
//! The solver is generic over the dimension `D` (2 or 3); stresses are always full symmetric
//! 3×3 tensors so plane strain keeps σzz.

pub mod analytical;
pub mod boundary;
pub mod checkpoint;
pub mod distributed;
pub mod error;
pub mod figures;
pub mod forces;
pub mod formulation;
pub mod integrator;
pub mod kernel;
pub mod kinematics;
pub mod material;
pub mod math;
pub mod monitor;
pub mod neighbours;
pub mod output;
pub mod particles;
pub mod pressure;
pub mod render;
pub mod resources;
pub mod run;
pub mod scene;
pub mod simd;
pub mod simulation;
pub mod stability_map;
pub mod state;
pub mod study;
pub mod verification_report;
pub mod wall;
pub mod workspace;

pub use error::{Error, Result};
pub use simulation::Simulation;
