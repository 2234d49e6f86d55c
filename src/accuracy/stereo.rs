//! The extension point for stereo rows of the accuracy measurement (the stereo work adds them).
//!
//! To add them: build a two-drop scene with [`crate::render`] and its ground-truth depths, run each stereo
//! option (dense against sparse matching, midpoint against optimal triangulation), time it with the same
//! median-of-repeats as the other rows (per output megapixel of the depth map), and return one [`Row`] per
//! option with `group` = `stereo_matching` or `stereo_triangulation`, the times, and `depth_rel` = the depth
//! error relative to the true depth (median, p95). The report, the CSV and the plots pick them up unchanged
//! (the plot draws rows with `depth_rel` on their own chart, `pareto_stereo.png`).

use super::{Row, Settings};
use crate::error::Result;

/// The stereo rows: none yet.
pub fn rows(_settings: &Settings) -> Result<Vec<Row>> {
    Ok(Vec::new())
}
