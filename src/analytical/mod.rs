//! Closed-form solutions shared by the tests and the reports.

pub mod cantilever;
pub mod lame;
pub mod uniaxial;
