//! Every integration test in one test binary: one crate to compile and link instead of one per file (CI's
//! build time), and the helpers of `common` (e.g. the stereo scene, rendered once) shared by all. Each file
//! is a module: `cargo test --release --test suite sequence_cli::` runs the tests of `tests/sequence_cli.rs`
//! (a filter is a substring of `module::test`: `refine::` matches `off_axis_refine::` too, so name the test,
//! e.g. `refine::error_table`).

mod common;

mod accuracy_cli;
mod cli;
mod detect;
mod effects;
mod effects_exhaustive;
mod effects_shaped;
mod effects_sphere_bits;
mod end_to_end;
mod figure4;
mod figure5;
mod figure7;
mod fuzz;
mod hard_cases;
mod locate_cli;
mod measured_outline;
mod off_axis_refine;
mod optics_agreement;
mod pendant_fit;
mod pendant_needle;
mod project_cli;
mod properties;
mod rainbow;
mod refine;
mod refine_cli;
mod render_cli;
mod sequence_cli;
mod shaped_radiometry;
mod shaped_undistort;
mod stereo_cli;
mod stereo_end_to_end;
mod stereo_experiment_cli;
mod stereo_shaped;
