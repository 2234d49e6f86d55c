//! `--track`: a drop that moves between the frames of a sequence. The reference frame's circle is refined
//! (given, it is the rough start; none, the detected drop's), then every later frame's from the previous
//! frame's refined circle, in frame order. A frame's maps are rebuilt (same views and sizes, the new drop)
//! only when its circle differs from the one the current maps were built from by more than
//! [`TRACK_TOLERANCE_PX`]; otherwise they are reused.
//!
//! The refinements run one after another on the calling thread (each is parallel inside); every frame's
//! images are rendered, encoded and written on the pool while the next frames are refined. The chain of
//! circles does not depend on the number of threads, so neither do the files. A frame where no drop edge is
//! found is skipped like a frame that does not decode, and the next is refined from the last circle found.

use super::{decode_frame, frame, FramePixels, FrameResult, TrackReport};
use crate::cli::args::UndistortArgs;
use crate::cli::locate::{difference_px, refine_config, CircleSource};
use crate::cli::output_plan::SequencePlan;
use crate::cli::progress::Progress;
use crate::cli::undistort::{self, Input, Job, Outcome, Request};
use crate::detect::{refine, RefineConfig};
use crate::drop::DropCircle;
use crate::error::Result;
use std::borrow::Cow;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};
use std::time::Instant;

/// A frame's maps are rebuilt when its refined circle differs from the maps' circle by more than this (centre
/// or radius, px). A view moves by about `Δ / r` radians of scene per pixel of circle error Δ; 0.05 px is a
/// quarter of refine's own error on sharp drops (0.18–0.22 px, README), and refining a frame again from its
/// own refined circle moves it by 0.001 px (the sample drop), so a still drop keeps its maps.
pub const TRACK_TOLERANCE_PX: f64 = 0.05;

/// The circle tracking has reached and the maps built for it.
struct Tracker {
    /// The maps of the latest frame that moved beyond the tolerance.
    job: Arc<Job>,
    /// The circle they were built from.
    map_circle: DropCircle,
    /// The previous frame's circle: the next frame's rough start.
    last: DropCircle,
    /// The reference frame's refinement settings, the report's circle source and size.
    config: RefineConfig,
    source: CircleSource,
    size: (u32, u32),
    /// The later frames' refinements, summed, ms.
    refine_ms: f64,
}

/// Runs the main job over `frames`, refining the drop on each.
pub(super) fn run(args: &UndistortArgs, request: &Request, frames: &[PathBuf]) -> Result<Outcome> {
    let t = Instant::now();
    let mut refined_args = args.clone();
    refined_args.drop.refine = args.drop.center.is_some();
    let mut failed_early = Vec::new();
    let (index, reference, messages) = super::reference_frame(&refined_args, frames, &mut failed_early)?;
    let (format, depth) = undistort::default_encoding(request, &reference.info);
    let names = undistort::output_names(request, false);
    let plan = SequencePlan::new(args.out.as_deref(), frames, &names, format, depth)?;
    super::check_report_path(args, frames)?;
    let job = undistort::prepare(args, request, &reference, false, messages)?;
    let mut tracker = Tracker {
        job: Arc::new(job),
        map_circle: reference.circle,
        last: reference.circle,
        config: refine_config(&args.camera, &reference.photo, &reference.info)?,
        source: reference.circle_source.clone(),
        size: (reference.info.width, reference.info.height),
        refine_ms: 0.0,
    };
    let first_job = Arc::clone(&tracker.job);

    let progress = Progress::new(frames.len() as u64, "frames");
    let results = Mutex::new(Vec::with_capacity(frames.len()));
    rayon::scope(|s| {
        for (i, path) in frames.iter().enumerate() {
            let step = match failed_early.iter().find(|(j, _)| *j == i) {
                Some((_, e)) => Err(e.clone()),
                None if i == index => Ok(Some(reference.clone())),
                None => Ok(None),
            };
            let tracked = step.and_then(|input| tracker.frame(request, path, input).map_err(|e| e.to_string()));
            let (results, progress, plan) = (&results, &progress, &plan);
            s.spawn(move |_| {
                let result = match tracked {
                    Ok((job, input, track)) => {
                        let pixels = FramePixels { photo: Cow::Owned(input.photo), notes: input.notes };
                        let mut result = frame(&job, request, plan, path, || Ok(pixels));
                        if result.report.status == "written" {
                            result.report.track = Some(track);
                        }
                        result
                    }
                    Err(e) => FrameResult::failed(path, e),
                };
                progress.inc(1);
                results.lock().map(|mut r| r.push((i, result))).ok();
            });
        }
    });
    drop(progress);
    let wall = undistort::ms(t);
    let mut results = results.into_inner().unwrap_or_default();
    results.sort_by_key(|(i, _)| *i);
    let results = results.into_iter().map(|(_, r)| r).collect();
    let mut report = super::sequence_report(&first_job, request, &reference, &frames[index], &plan, results, wall);
    report.track_tolerance_px = Some(TRACK_TOLERANCE_PX);
    report.timings_ms.locate += tracker.refine_ms;
    super::finish(args, &first_job.messages, &plan, report)
}

impl Tracker {
    /// Frame `path` (or the reference frame's `input`, refined already): decoded, its drop refined from the
    /// last circle, the maps rebuilt if it moved beyond the tolerance; the maps to view it through, the frame
    /// and what tracking found.
    fn frame(
        &mut self,
        request: &Request,
        path: &Path,
        reference: Option<Input>,
    ) -> Result<(Arc<Job>, Input, TrackReport)> {
        let input = match reference {
            Some(input) => input,
            None => {
                let decoded = decode_frame(path, self.size)?;
                let t = Instant::now();
                let fit = refine(&decoded.image, &self.last, &self.config)?;
                self.refine_ms += undistort::ms(t);
                Input {
                    photo: decoded.image,
                    info: decoded.info,
                    notes: decoded.notes,
                    circle: fit.circle,
                    circle_source: self.source.clone(),
                    ellipse: Some(fit.ellipse),
                    locate_ms: 0.0,
                }
            }
        };
        let circle = input.circle;
        let moved_px = difference_px(&self.last, &circle);
        let map_rebuilt = difference_px(&self.map_circle, &circle) > TRACK_TOLERANCE_PX;
        if map_rebuilt {
            self.job = Arc::new(self.job.rebuild(request, &input)?);
            self.map_circle = circle;
        }
        self.last = circle;
        let triple = |c: &DropCircle| [c.center.x, c.center.y, c.radius_px];
        let track =
            TrackReport { circle: triple(&circle), moved_px, map_rebuilt, map_circle: triple(&self.map_circle) };
        Ok((Arc::clone(&self.job), input, track))
    }
}
