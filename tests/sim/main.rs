//! The integration tests on the simulated cell: kinematics against the
//! URDF, the renderer (geometry, golden images, look, errors), grasps,
//! fine-positioning under every servo (supervised, reinforcement learning,
//! the six-DOF cascades, the classical image-based servo), appearances,
//! picks in clutter, batches across threads, recording, and the fuzz
//! harness of the cell.
//!
//! One test binary for all of them: each file is a module, so a fresh
//! machine compiles and links the renderer, the physics and the shared
//! code once, not once per file, and the long simulated runs of different
//! files share the test threads. Run one file with a filter, e.g.
//! `cargo test --release --test sim six_dof_reinforce`.

#[path = "../../examples/support/appearances.rs"]
mod appearances;
#[path = "../../examples/support/user_parts.rs"]
mod example_parts;
#[path = "../common/fuzz_cases.rs"]
mod fuzz_cases;
#[cfg(feature = "record")]
#[path = "../common/offline_fit.rs"]
mod offline_fit_check;
#[path = "../render_scene/mod.rs"]
mod render_scene;

mod appearance;
mod batch;
mod border;
mod coarse_start;
mod fine_positioning;
mod fuzz;
mod grasp;
mod grasp_place;
mod grasp_verdict;
mod honesty;
mod ibvs;
mod kinematics;
mod mount;
#[cfg(feature = "record")]
mod offline_fit;
mod pick;
#[cfg(feature = "record")]
mod record_mcap;
mod reinforce;
mod render_appearance_options;
mod render_errors;
mod render_geometry;
mod render_golden;
mod render_look;
mod six_dof;
mod six_dof_reinforce;
mod six_dof_starts;
mod tables;
mod user_parts;
