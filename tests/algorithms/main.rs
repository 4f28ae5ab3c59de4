//! The integration tests of the crate's algorithms without the simulated
//! cell: vision, eigen, fuzzy, learn and the classical servo's moments, each
//! against its reference (OpenCV's masks, a dense SVD, SciPy, ViSP, value
//! iteration), and the robustness harnesses over the public API.
//!
//! One test binary for all of them: each file is a module, so a fresh
//! machine compiles and links the shared code once, not once per file.
//! Run one file with a filter, e.g. `cargo test --test algorithms eigen_pca`.

#[path = "../common/fuzz_cases.rs"]
mod fuzz_cases;
#[cfg(feature = "record")]
#[path = "../common/offline_fit.rs"]
mod offline_fit_check;
#[path = "../common/shapes.rs"]
mod shapes;
#[path = "../common/toy_cell.rs"]
mod toy_cell;

mod documented_defaults;
mod eigen_coding;
mod eigen_pca;
mod eigen_period;
mod engine_guards;
mod fuzz_public_api;
mod fuzz_saved_models;
mod fuzzy_fit;
mod fuzzy_positioning;
mod fuzzy_scipy;
mod ibvs_visp;
mod learn_gridworld;
mod learn_positioning;
#[cfg(feature = "record")]
mod offline_fit;
mod persist_legacy;
mod planar_cell;
mod regression_bad_input;
mod vision_errors;
mod vision_moments;
mod vision_pipeline;
mod vision_scene;
