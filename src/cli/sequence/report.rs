//! The `--json` report of an image sequence: one per run, the shared geometry once and one entry per frame.

use crate::cli::output::Coverage;
use crate::cli::report::{GeometryReport, ViewReport};
use serde::Serialize;

/// The whole report.
#[derive(Debug, Serialize)]
pub struct SequenceReport {
    /// Tool name and version.
    pub tool: String,
    /// The frame the camera, the circle check and the maps came from.
    pub reference_frame: String,
    /// The camera, the model, the drop and the resampling, as in a single photo's report.
    #[serde(flatten)]
    pub geometry: GeometryReport,
    /// With `--track`: a frame's maps are rebuilt when its circle moved more than this from theirs, px.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub track_tolerance_px: Option<f64>,
    /// The images made of every frame; `file` is the pattern `OUT/<name>/{frame}.<ext>`; `coverage` is
    /// zero here, each frame's is in `frames[].coverage`.
    pub views: Vec<ViewReport>,
    /// Frames given.
    pub frames_total: usize,
    /// Frames whose images were all written.
    pub frames_written: usize,
    /// Frames that failed and were skipped.
    pub frames_failed: usize,
    /// One entry per frame, in the order given.
    pub frames: Vec<FrameReport>,
    /// Times in milliseconds.
    pub timings_ms: SequenceTimings,
    /// Warnings printed on stderr.
    pub warnings: Vec<String>,
}

/// One frame.
#[derive(Debug, Serialize)]
pub struct FrameReport {
    /// Path as given or found.
    pub path: String,
    /// `written` or `failed`.
    pub status: &'static str,
    /// Why it failed.
    pub error: Option<String>,
    /// The images written, in the order of `views`.
    pub files: Vec<String>,
    /// What each image's alpha shows.
    pub coverage: Vec<Coverage>,
    /// What decoding changed.
    pub notes: Vec<String>,
    /// With `--track`: the drop's circle refined on this frame and the maps it was viewed through.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub track: Option<TrackReport>,
}

/// One frame of a tracked sequence (`--track`).
#[derive(Clone, Copy, Debug, Serialize)]
pub struct TrackReport {
    /// The circle refined on this frame from the previous frame's, [x, y, r] px.
    pub circle: [f64; 3],
    /// How far it moved from the previous frame's (largest difference in centre or radius), px.
    pub moved_px: f64,
    /// Whether this frame's maps were rebuilt: its circle differs from the one the current maps were built
    /// from by more than the tolerance (`track_tolerance_px`); otherwise the maps were reused.
    pub map_rebuilt: bool,
    /// The circle the maps this frame was viewed through were built from, [x, y, r] px.
    pub map_circle: [f64; 3],
}

/// Stage times of a sequence, milliseconds.
#[derive(Clone, Copy, Debug, Default, Serialize)]
pub struct SequenceTimings {
    /// Finding or checking the drop's circle on the reference frame, once (with `--track`, plus every later
    /// frame's refinement, summed).
    pub locate: f64,
    /// Building the maps, once.
    pub map: f64,
    /// Decoding, summed over frames (frames run in parallel, so the sums exceed the wall time).
    pub decode: f64,
    /// Resampling, summed over frames.
    pub resample: f64,
    /// Encoding and writing, summed over frames.
    pub encode: f64,
    /// The whole run, wall clock, from the first decode to the last write.
    pub wall: f64,
    /// Frames written per second of `wall`.
    pub frames_per_second: f64,
}
