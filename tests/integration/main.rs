//! The integration tests, one module per concept, built as one test binary: every file here once
//! linked its own copy of the library's generic code and of `common`, and the 40-odd binaries
//! took the build longer than this one binary does. `cargo test --test integration NAME::` runs
//! one module; the long ones are in `long/`, which `cargo test-fast` (.cargo/config.toml) skips.

mod common;

mod affine_velocity;
mod checkpoint;
mod cli;
mod cli_input;
mod cli_outputs;
mod cli_resources;
mod collision;
mod density_contrast;
mod distributed;
mod kernel;
mod long;
mod material_point;
mod neighbours;
mod optimised_step;
mod paper_figures;
mod pressure;
mod refine_input;
mod render;
mod reorder;
mod rigid_rotation;
mod scene_fuzz;
mod scene_limits;
mod scene_scaling;
mod scene_validation;
mod shipped_scenes;
mod stability;
mod stability_map;
mod study;
mod symmetry;
mod total_lagrangian;
mod traction_plane_stress;
mod verification_report;
mod walls;
mod wave_speed;
