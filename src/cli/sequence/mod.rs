//! The main job over an image sequence (a video's frames, a burst): one map per output image, built once from
//! the first frame that decodes, then every frame through it, frames in parallel.
//!
//! Each frame's images go to `OUT/<image name>/<frame stem>.<ext>` ([`super::output_plan::SequencePlan`]),
//! written all or nothing per frame. A frame that fails (it does not decode, its size differs from the
//! reference frame's, or writing fails) is reported on stderr and skipped; the others are written, and the run
//! exits with [`super::undistort::FRAMES_FAILED_EXIT`]. Bad arguments still fail the whole run before any frame
//! is read, as for one photo. The camera (focal flags or the reference frame's EXIF), the drop's circle and
//! the output format and depth come from the reference frame.

mod photos;
mod report;
mod track;

pub use self::photos::Photos;
pub use self::report::{FrameReport, SequenceReport, SequenceTimings, TrackReport};
pub use self::track::TRACK_TOLERANCE_PX;

use super::args::UndistortArgs;
use super::output::{PendingFile, Writer};
use super::output_plan::SequencePlan;
use super::progress::Progress;
use super::report::Timings;
use super::undistort::{self, Input, Job, Messages, Outcome, Request};
use crate::error::{Error, Result};
use crate::image_buf::LinearImage;
use crate::io::decode_image;
use rayon::prelude::*;
use std::borrow::Cow;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Runs the main job over `frames`.
pub(super) fn run(args: &UndistortArgs, request: &Request, frames: &[PathBuf]) -> Result<Outcome> {
    if args.track {
        return track::run(args, request, frames);
    }
    let t = Instant::now();
    let mut failed_early = Vec::new();
    let (index, reference, messages) = reference_frame(args, frames, &mut failed_early)?;
    let (format, depth) = undistort::default_encoding(request, &reference.info);
    let names = undistort::output_names(request, false);
    let plan = SequencePlan::new(args.out.as_deref(), frames, &names, format, depth)?;
    check_report_path(args, frames)?;
    let job = undistort::prepare(args, request, &reference, false, messages)?;
    let size = (reference.info.width, reference.info.height);

    let progress = Progress::new(frames.len() as u64, "frames");
    let results: Vec<FrameResult> = frames
        .par_iter()
        .enumerate()
        .map(|(i, path)| {
            let result = match failed_early.iter().find(|(j, _)| *j == i) {
                Some((_, e)) => FrameResult::failed(path, e.clone()),
                None if i == index => {
                    let pixels = FramePixels { photo: Cow::Borrowed(&reference.photo), notes: reference.notes.clone() };
                    frame(&job, request, &plan, path, || Ok(pixels))
                }
                None => frame(&job, request, &plan, path, || {
                    decode_frame(path, size).map(|d| FramePixels { photo: Cow::Owned(d.image), notes: d.notes })
                }),
            };
            progress.inc(1);
            result
        })
        .collect();
    drop(progress);
    let wall = undistort::ms(t);
    let report = sequence_report(&job, request, &reference, &frames[index], &plan, results, wall);
    finish(args, &job.messages, &plan, report)
}

/// The first frame that decodes (and whose circle check passes) with its messages, noting the frames before
/// it that failed to decode; bad arguments (a centre outside the photo) fail the run.
fn reference_frame(
    args: &UndistortArgs,
    frames: &[PathBuf],
    failed: &mut Vec<(usize, String)>,
) -> Result<(usize, Input, Messages)> {
    for (i, path) in frames.iter().enumerate() {
        let mut messages = Messages::default();
        match undistort::decode(args, path, &mut messages) {
            Ok(input) => return Ok((i, input, messages)),
            Err(e @ Error::ImageRead { .. }) => failed.push((i, e.to_string())),
            Err(e) => return Err(e),
        }
    }
    Err(Error::invalid("PHOTO", frames.len(), format!("none of the {} frames could be decoded", frames.len())))
}

/// A frame's pixels and what decoding changed.
struct FramePixels<'a> {
    photo: Cow<'a, LinearImage>,
    notes: Vec<String>,
}

/// A frame decoded and checked against the reference frame's size.
fn decode_frame(path: &Path, size: (u32, u32)) -> Result<crate::io::Decoded> {
    let decoded = decode_image(path)?;
    let got = (decoded.info.width, decoded.info.height);
    if got != size {
        return Err(Error::invalid(
            "PHOTO",
            path.display(),
            format!("is {}x{}, not {}x{} like the first frame", got.0, got.1, size.0, size.1),
        ));
    }
    Ok(decoded)
}

/// What became of one frame.
struct FrameResult {
    report: FrameReport,
    timings: Timings,
}

impl FrameResult {
    fn failed(path: &Path, error: String) -> Self {
        let report = FrameReport {
            path: path.display().to_string(),
            status: "failed",
            error: Some(error),
            files: Vec::new(),
            coverage: Vec::new(),
            notes: Vec::new(),
            track: None,
        };
        Self { report, timings: Timings::default() }
    }
}

/// Renders, encodes and writes one frame's images, all or nothing.
fn frame<'a>(
    job: &Job,
    request: &Request,
    plan: &SequencePlan,
    path: &Path,
    decode: impl FnOnce() -> Result<FramePixels<'a>>,
) -> FrameResult {
    let mut timings = Timings::default();
    let t = Instant::now();
    let input = decode();
    timings.decode = undistort::ms(t);
    let written = input.and_then(|input| {
        let files = plan.frame(path);
        let images = undistort::encode_all(
            job,
            &job.render(&input.photo, &mut timings)?,
            &files,
            request.compression,
            &mut timings,
        )?;
        let t = Instant::now();
        let mut writer = Writer::new();
        writer.write_all(images.iter().map(|(e, _)| &e.file))?;
        // Flushed to disk with every other frame's files at the end of the run.
        let _ = writer.keep();
        timings.encode += undistort::ms(t);
        Ok((input.notes, images))
    });
    match written {
        Ok((notes, images)) => {
            let report = FrameReport {
                path: path.display().to_string(),
                status: "written",
                error: None,
                files: images.iter().map(|(e, _)| e.file.path.display().to_string()).collect(),
                coverage: images.iter().map(|(e, _)| e.coverage).collect(),
                notes,
                track: None,
            };
            FrameResult { report, timings }
        }
        Err(e) => FrameResult::failed(path, e.to_string()),
    }
}

/// The JSON report may not overwrite a frame, and its folder must be creatable.
fn check_report_path(args: &UndistortArgs, frames: &[PathBuf]) -> Result<()> {
    let Some(json) = &args.json else { return Ok(()) };
    if frames.iter().any(|f| f.exists() && super::output::same_path(json, f)) {
        return Err(Error::invalid("--json", json.display(), "would overwrite an input frame"));
    }
    super::output::check_file("--json", json)
}

fn sequence_report(
    job: &Job,
    request: &Request,
    reference: &Input,
    reference_path: &Path,
    plan: &SequencePlan,
    results: Vec<FrameResult>,
    wall: f64,
) -> SequenceReport {
    let mut timings =
        SequenceTimings { locate: reference.locate_ms, map: job.timings.map, wall, ..SequenceTimings::default() };
    for r in &results {
        timings.decode += r.timings.decode;
        timings.resample += r.timings.resample;
        timings.encode += r.timings.encode;
    }
    let frames: Vec<FrameReport> = results.into_iter().map(|r| r.report).collect();
    let written = frames.iter().filter(|f| f.status == "written").count();
    timings.frames_per_second = written as f64 / (wall / 1e3).max(1e-9);
    let ext = plan.frame(reference_path).files().first().map_or("png", |f| f.format.extension());
    let views = job
        .outputs
        .iter()
        .map(|o| {
            let file = plan.root().join(&o.name).join(format!("{{frame}}.{ext}")).display().to_string();
            super::report::ViewReport { file, ..o.report.clone() }
        })
        .collect();
    SequenceReport {
        tool: undistort::tool_name(),
        reference_frame: reference_path.display().to_string(),
        geometry: undistort::geometry_report(job, request, reference),
        track_tolerance_px: None,
        views,
        frames_total: frames.len(),
        frames_written: written,
        frames_failed: frames.len() - written,
        frames,
        timings_ms: timings,
        warnings: job.messages.warnings.clone(),
    }
}

/// Writes the report, flushes every file written to disk (once for the run), prints the log, each failed
/// frame, the summary and the times; the outcome counts the failed frames.
fn finish(args: &UndistortArgs, messages: &Messages, plan: &SequencePlan, report: SequenceReport) -> Result<Outcome> {
    let mut written: Vec<PathBuf> = report.frames.iter().flat_map(|f| f.files.iter().map(PathBuf::from)).collect();
    if let Some(json) = &args.json {
        let mut writer = Writer::new();
        writer.write(&PendingFile::json(json, &report)?)?;
        written.extend(writer.keep());
    }
    let t = Instant::now();
    crate::io::sync_files(&written)?;
    let flush = undistort::ms(t);
    undistort::print_messages(messages, &[], None);
    for f in report.frames.iter().filter(|f| f.status == "failed") {
        eprintln!("warning: skipped frame '{}': {}", f.path, f.error.as_deref().unwrap_or("failed"));
    }
    let names: Vec<String> = report.views.iter().map(|v| v.file.clone()).collect();
    eprintln!(
        "wrote {} of {} frames into {}: {}",
        report.frames_written,
        report.frames_total,
        plan.root().display(),
        names.join(", ")
    );
    if args.timing {
        let t = &report.timings_ms;
        eprintln!(
            "timing: locate {:.1} ms, map {:.1} ms once; per frame (summed) decode {:.1} ms, resample {:.1} ms, encode {:.1} ms; wall {:.1} ms, {:.1} frames/s; then the flush to disk {flush:.1} ms",
            t.locate, t.map, t.decode, t.resample, t.encode, t.wall, t.frames_per_second
        );
    }
    if report.frames_failed > 0 {
        eprintln!(
            "drop-undistort: error: {} of {} frames failed and were skipped (exit code {})",
            report.frames_failed,
            report.frames_total,
            undistort::FRAMES_FAILED_EXIT
        );
    }
    Ok(Outcome { frames_failed: report.frames_failed })
}
