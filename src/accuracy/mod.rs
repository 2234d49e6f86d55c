//! What accuracy costs in time (`drop-undistort accuracy`): every option that trades one for the other,
//! timed on this machine and compared with the exact reference in one run.
//!
//! - Undistortion options (the command's fast path with f32 taps as the baseline and with f64 taps, then one change of
//!   it each: mapping model, inverse method, interpolation, supersampling) undistort one photo of a drop
//!   rendered by the exact tracer ([`scene`]) into one view. Time: map build + resampling per output
//!   megapixel, the median of repeats: the process's CPU time on one thread, the wall time on all. Errors:
//!   the mapping's angular error (the direction the exact tracer sees through the photo position the map
//!   samples against the view pixel's direction; max, p95, median, in degrees and, against the exact model's
//!   position, in input pixels) and the view's error against the reference view (exact model, Lanczos3, at
//!   least 4 × 4 samples per pixel): PSNR and max abs over the pixels the reference trusts.
//! - Renderer options (samples per pixel, paths on or off, max_internal) against a many-sample render with
//!   every path: PSNR and max abs over the drop's pixels.
//! - Stereo rows come from [`stereo::rows`]: dense against sparse matching, midpoint against optimal triangulation.
//!
//! [`write_report`] writes the Markdown table, the CSV and the Pareto plots.

pub mod cpu_time;
pub mod report;
pub mod scene;
pub mod stereo;

pub use report::{report_files, write_report};
pub use scene::{test_scene, TestScene};

use crate::drop::{DropModel, InverseMethod, OrthoModel, PerspectiveModel};
use crate::error::{Error, Result};
use crate::geometry::angle_between;
use crate::image_buf::LinearImage;
use crate::optics::{trace, PathKind, Ray};
use crate::render::{render_drops, DropSpec, RenderConfig};
use crate::resample::{Interpolation, MapConfig, Precision, WarpMap};
use crate::view::{Orientation, PerspectiveView, View};
use glam::{DVec2, DVec3};
use serde::Serialize;
use std::time::Instant;

/// How big and how often to measure.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Settings {
    /// Whether this is the quick run (`--quick`: smaller images, fewer repeats and table sizes).
    pub quick: bool,
    /// Timed repeats per option and thread count (the median is reported).
    pub repeats: usize,
    /// The drop's radius in the test photo, pixels.
    pub drop_radius_px: f64,
    /// The undistorted view's width and height, pixels (a 90° forward view; 4 × the drop's radius gives one
    /// output pixel per photo pixel at the drop's centre, the command line's default scale).
    pub view_size: u32,
    /// The rendered drop's radius for the renderer rows, pixels.
    pub render_radius_px: f64,
    /// Samples per axis of the renderer's reference.
    pub render_reference_samples_per_axis: u32,
}

impl Settings {
    /// The quick run: well under a minute on a 2-core machine.
    #[must_use]
    pub fn quick() -> Self {
        Self {
            quick: true,
            repeats: 2,
            drop_radius_px: 32.0,
            view_size: 128,
            render_radius_px: 16.0,
            render_reference_samples_per_axis: 8,
        }
    }

    /// The full run (the README's table).
    #[must_use]
    pub fn full() -> Self {
        Self {
            quick: false,
            repeats: 5,
            drop_radius_px: 128.0,
            view_size: 512,
            render_radius_px: 40.0,
            render_reference_samples_per_axis: 16,
        }
    }
}

/// One measured option. Error columns that do not apply to a row are `None` (empty in the CSV).
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct Row {
    /// What is varied: `fast path` (the command's map, f64 and f32 taps), `model`, `inverse`,
    /// `interpolation`, `supersample`, `render_spp`, `render_paths`, `render_max_internal`, `stereo_*`.
    pub group: String,
    /// The option's value, e.g. `table4096+polish` or `bicubic`.
    pub option: String,
    /// CPU milliseconds of the process per output megapixel on one thread (median of the repeats): what the
    /// work costs, whatever else the machine runs.
    pub ms_per_mp_1_thread: f64,
    /// Wall-clock milliseconds per output megapixel on all threads (median of the repeats).
    pub ms_per_mp_all_threads: f64,
    /// Mapping: angular error against the exact tracer, degrees (max, p95, median).
    pub angle_deg: Option<[f64; 3]>,
    /// Mapping: photo position error against the exact model, input pixels (max, p95, median).
    pub position_px: Option<[f64; 3]>,
    /// Image error against the reference: PSNR in dB (peak: the reference's largest value).
    pub psnr_db: Option<f64>,
    /// Image error against the reference: the largest absolute difference (linear radiance).
    pub max_abs: Option<f64>,
    /// Views: PSNR in dB against the baseline's view (the command's fast path: central model, angle profile,
    /// bicubic, f64 taps, 1 × 1), which isolates what the option itself changes.
    pub psnr_vs_default_db: Option<f64>,
    /// Stereo: depth error against ground truth relative to depth (median, p95); filled by [`stereo::rows`].
    pub depth_rel: Option<[f64; 2]>,
    /// What the row holds fixed or anything unusual (how many directions the option could not map).
    pub note: String,
}

/// The whole measurement.
#[derive(Clone, Debug, Serialize)]
pub struct Report {
    /// How it was measured.
    pub settings: Settings,
    /// Worker threads of the "all threads" column.
    pub threads: usize,
    /// The reference each group is compared with.
    pub references: Vec<(String, String)>,
    /// The rows, grouped.
    pub rows: Vec<Row>,
}

/// One undistortion option to measure.
struct Variant {
    group: &'static str,
    option: String,
    model: DropModel,
    config: MapConfig,
    /// Measure the mapping's angular error (for the options that change the mapping).
    mapping: bool,
    /// What the row is, against the baseline.
    note: String,
}

/// The baseline every other undistortion row changes one option of.
const BASELINE: &str = "fast path f32";

/// The command's fast path (the angle-profile map with f32 taps, the default, and f64 taps), then rows that
/// each change one option of its f32 row: the model, the inverse (per-pixel maps), the interpolation, the supersampling.
fn variants(
    settings: &Settings,
    scene: &TestScene,
    exact: &PerspectiveModel,
    fast: &DropModel,
) -> Result<Vec<Variant>> {
    let base = MapConfig::default();
    let changed = |what: &str| format!("{BASELINE} with {what}");
    let variant = |group, option: String, model: &DropModel, config, mapping, note| Variant {
        group,
        option,
        model: model.clone(),
        config,
        mapping,
        note,
    };
    let mut v = vec![
        variant(
            "fast path",
            "f32".into(),
            fast,
            base,
            false,
            "the baseline: the command's default map (f32 taps: the f64 row's positions rounded to f32)".into(),
        ),
        variant(
            "fast path",
            "f64".into(),
            fast,
            MapConfig { precision: Precision::F64, ..base },
            true,
            changed("f64 taps"),
        ),
    ];
    let ortho = DropModel::Ortho(OrthoModel::new(scene.circle, scene::IOR)?);
    v.push(variant("model", "ortho".into(), &ortho, base, true, changed("the orthographic model")));
    let sizes: &[u32] = if settings.quick { &[256, 4096] } else { &[256, 1024, 4096, 16384, 65536] };
    let mut methods = vec![InverseMethod::ClosedForm, InverseMethod::Newton];
    for &entries in sizes {
        methods.push(InverseMethod::Table { entries, polish: false });
        methods.push(InverseMethod::Table { entries, polish: true });
    }
    for method in methods {
        let model = DropModel::Perspective(exact.clone().with_inverse(method));
        let note = changed("this inverse per pixel (no profile)");
        v.push(variant("inverse", method.name(), &model, base, true, note));
    }
    for interpolation in [Interpolation::Nearest, Interpolation::Bilinear, Interpolation::Lanczos3] {
        let option = format!("{interpolation:?}").to_lowercase();
        let config = MapConfig { interpolation, ..base };
        v.push(variant("interpolation", option.clone(), fast, config, false, changed(&option)));
    }
    for supersample in [2, 4] {
        let option = format!("{supersample}x{supersample}");
        let config = MapConfig { supersample, ..base };
        v.push(variant("supersample", option.clone(), fast, config, false, changed(&format!("{option} samples"))));
    }
    Ok(v)
}

/// Runs the whole measurement.
pub fn measure(settings: &Settings) -> Result<Report> {
    measure_with_progress(settings, &|_| ())
}

/// [`measure`], calling `row_done` with each row's group and option as it is measured (the stereo rows
/// together, as "stereo").
pub fn measure_with_progress(settings: &Settings, row_done: &(dyn Fn(&str) + Sync)) -> Result<Report> {
    let threads = rayon::current_num_threads();
    let scene = test_scene(settings.drop_radius_px)?;
    let mut rows = undistortion_rows(settings, &scene, row_done)?;
    rows.extend(render_rows(settings, row_done)?);
    rows.extend(stereo::rows(settings)?);
    row_done("stereo");
    let references = vec![
        (
            "mapping".into(),
            "the exact vector ray trace through each photo position the map samples (the angle profile's where it \
             builds from it); positions against the exact model (bracketed Newton)"
                .into(),
        ),
        ("views".into(), "exact central model, bracketed Newton, f64, Lanczos3, ≥ 4 × 4 samples per pixel".into()),
        (
            "render".into(),
            format!(
                "{n} × {n} samples per pixel, refraction + specular + N ≤ 6 internal reflections",
                n = settings.render_reference_samples_per_axis
            ),
        ),
    ];
    Ok(Report { settings: *settings, threads, references, rows })
}

fn undistortion_rows(settings: &Settings, scene: &TestScene, row_done: &(dyn Fn(&str) + Sync)) -> Result<Vec<Row>> {
    let exact_model = PerspectiveModel::new(scene.camera, scene.frame, scene::IOR)?;
    let exact = DropModel::Perspective(exact_model.clone());
    let view = View::Perspective(PerspectiveView::new(
        Orientation::default(),
        90f64.to_radians(),
        settings.view_size,
        settings.view_size,
    )?);
    let input = (scene.photo.width, scene.photo.height);
    let base = MapConfig::default();
    let reference_config = MapConfig { interpolation: Interpolation::Lanczos3, supersample: 4, ..base };
    let reference = WarpMap::build(&exact, &view, input, &reference_config).apply(&scene.photo)?;
    let fast = DropModel::Perspective(exact_model.clone().with_inverse(InverseMethod::RECOMMENDED));
    let baseline_view = WarpMap::build(&fast, &view, input, &base).apply(&scene.photo)?;
    let variants = variants(settings, scene, &exact_model, &fast)?;
    let megapixels = f64::from(settings.view_size).powi(2) / 1e6;
    let mut rows = Vec::with_capacity(variants.len());
    for v in &variants {
        let run = || WarpMap::build(&v.model, &view, input, &v.config).apply(&scene.photo);
        let (t1, out) = on_threads(1, || timed_median(settings.repeats, run))?;
        let (tn, _) = timed_median(settings.repeats, run)?;
        let (psnr, max_abs) = image_error(&out, &reference, true);
        let (psnr_vs_default, _) = image_error(&out, &baseline_view, true);
        let mut row = Row {
            group: v.group.into(),
            option: v.option.clone(),
            ms_per_mp_1_thread: t1.cpu * 1e3 / megapixels,
            ms_per_mp_all_threads: tn.wall * 1e3 / megapixels,
            psnr_db: Some(psnr),
            max_abs: Some(max_abs),
            psnr_vs_default_db: Some(psnr_vs_default),
            ..Row::default()
        };
        row.note = v.note.clone();
        if v.mapping {
            let m = mapping_error(&v.model, &exact, &view, scene);
            row.angle_deg = Some(m.angle_deg);
            row.position_px = Some(m.position_px);
            if m.unmapped > 0 {
                row.note += &format!("; {} of {} directions not mapped", m.unmapped, m.total);
            }
        }
        rows.push(row);
        row_done(&format!("{} {}", v.group, v.option));
    }
    Ok(rows)
}

/// Angular and position errors of a model's inverse over the output pixel centres of a view.
struct MappingError {
    angle_deg: [f64; 3],
    position_px: [f64; 3],
    unmapped: usize,
    total: usize,
}

fn mapping_error(model: &DropModel, exact: &DropModel, view: &View, scene: &TestScene) -> MappingError {
    let frame = *exact.frame();
    let (w, h) = view.size();
    let (mut angles, mut positions) = (Vec::new(), Vec::new());
    let (mut unmapped, mut total) = (0, 0);
    for y in 0..h {
        for x in 0..w {
            let Some(dir) = view.dir_cam(DVec2::new(f64::from(x), f64::from(y)), &frame) else { continue };
            let Ok(truth) = exact.scene_to_pixel(dir) else { continue };
            total += 1;
            let Some(pixel) = mapped_pixel(model, dir) else {
                unmapped += 1;
                continue;
            };
            positions.push((pixel - truth.pixel).length());
            let ray = Ray { origin: DVec3::ZERO, dir: scene.camera.ray_of_pixel(pixel) };
            // A position beyond the rim sees past the drop: the direction is missed by its whole deflection.
            let seen = trace(&ray, &scene.sphere, scene::IOR, PathKind::Refraction).map_or(ray.dir, |p| p.exit_dir);
            angles.push(angle_between(seen, dir).to_degrees());
        }
    }
    MappingError {
        angle_deg: max_p95_median(&mut angles),
        position_px: max_p95_median(&mut positions),
        unmapped,
        total,
    }
}

/// The photo position a map built from `model` samples for `dir`: the angle profile's lookup where the map
/// uses the profile (`WarpMap::build` chooses it for a central model that has one), else the model's inverse.
fn mapped_pixel(model: &DropModel, dir: DVec3) -> Option<DVec2> {
    match model {
        DropModel::Perspective(m) if m.angle_profile().is_some() => m.angle_profile()?.locate(dir).map(|h| h.pixel),
        _ => model.scene_to_pixel(dir).ok().map(|h| h.pixel),
    }
}

/// (max, p95, median) of `values`; zeros when empty.
fn max_p95_median(values: &mut [f64]) -> [f64; 3] {
    if values.is_empty() {
        return [0.0; 3];
    }
    values.sort_by(f64::total_cmp);
    [1.0, 0.95, 0.5].map(|q| crate::numeric::percentile_of_sorted(values, q).unwrap_or(0.0))
}

/// PSNR (dB, peak = the reference's largest colour value) and max abs of `image` against `reference` over
/// the pixels the reference fully trusts (`trusted_only`, alpha ≥ 0.999) or all pixels.
fn image_error(image: &LinearImage, reference: &LinearImage, trusted_only: bool) -> (f64, f64) {
    let (mut sum_sq, mut n, mut max_abs, mut peak) = (0.0f64, 0usize, 0.0f64, 0.0f64);
    for (p, r) in image.pixels.iter().zip(&reference.pixels) {
        if trusted_only && r[3] < 0.999 {
            continue;
        }
        for c in 0..3 {
            let d = f64::from(p[c]) - f64::from(r[c]);
            sum_sq += d * d;
            max_abs = max_abs.max(d.abs());
            peak = peak.max(f64::from(r[c]));
        }
        n += 3;
    }
    if n == 0 {
        return (0.0, 0.0);
    }
    let rms = (sum_sq / n as f64).sqrt();
    // A bit-identical result has no finite PSNR; report the f32 limit instead (~145 dB for peak 1).
    let psnr = 20.0 * (peak.max(f64::MIN_POSITIVE) / rms.max(peak * f64::from(f32::EPSILON) * 1e-1)).log10();
    (psnr, max_abs)
}

/// The renderer's options against a many-sample render with every path.
fn render_rows(settings: &Settings, row_done: &(dyn Fn(&str) + Sync)) -> Result<Vec<Row>> {
    let r = settings.render_radius_px;
    let size = (2.2 * r).ceil() as u32;
    let sphere = crate::optics::Sphere { center: DVec3::new(0.0, 0.0, 40.0), radius: 2.0 };
    let focal = r / (sphere.radius / sphere.center.length()).asin().tan();
    let camera = crate::camera::Intrinsics::from_focal_px(focal, size, size, None)?;
    let environment = scene::environment(512);
    let drops = [DropSpec { sphere, ior: scene::IOR }];
    let full = RenderConfig { max_internal: 6, ..RenderConfig::new(camera, size, size) };
    let reference = render_drops(
        &RenderConfig { samples_per_axis: settings.render_reference_samples_per_axis, ..full.clone() },
        &drops,
        &environment,
    );
    let mut variants: Vec<(&str, String, RenderConfig)> = Vec::new();
    for n in [1u32, 2, 4] {
        variants.push(("render_spp", format!("{} spp", n * n), RenderConfig { samples_per_axis: n, ..full.clone() }));
    }
    let four = RenderConfig { samples_per_axis: 2, ..full.clone() };
    variants.push((
        "render_paths",
        "refraction only".into(),
        RenderConfig { specular: false, max_internal: 0, ..four.clone() },
    ));
    variants.push(("render_paths", "+ specular".into(), RenderConfig { max_internal: 0, ..four.clone() }));
    for m in [1u32, 2, 3, 6] {
        variants.push(("render_max_internal", format!("N ≤ {m}"), RenderConfig { max_internal: m, ..four.clone() }));
    }
    let megapixels = f64::from(size * size) / 1e6;
    let mut rows = Vec::new();
    for (group, option, config) in variants {
        let run = || Ok::<_, Error>(render_drops(&config, &drops, &environment));
        let (t1, image) = on_threads(1, || timed_median(settings.repeats, run))?;
        let (tn, _) = timed_median(settings.repeats, run)?;
        let (psnr, max_abs) = image_error(&image, &reference, false);
        rows.push(Row {
            group: group.into(),
            option,
            ms_per_mp_1_thread: t1.cpu * 1e3 / megapixels,
            ms_per_mp_all_threads: tn.wall * 1e3 / megapixels,
            psnr_db: Some(psnr),
            max_abs: Some(max_abs),
            note: match group {
                "render_spp" => "all paths, N ≤ 6".into(),
                _ => "4 spp".into(),
            },
            ..Row::default()
        });
        row_done(group);
    }
    Ok(rows)
}

/// The median CPU time of the process and the median wall time of a job, seconds.
#[derive(Clone, Copy, Debug)]
struct Timing {
    cpu: f64,
    wall: f64,
}

/// The medians of `repeats` runs of `job` after one untimed warm-up run, and the last result. The CPU time
/// is the whole process's (every thread's), so on a one-thread pool it is the job's work; where the CPU
/// clock is missing it falls back to the wall time.
fn timed_median<T>(repeats: usize, job: impl Fn() -> Result<T>) -> Result<(Timing, T)> {
    job()?;
    let (mut cpu, mut wall) = (Vec::with_capacity(repeats.max(1)), Vec::with_capacity(repeats.max(1)));
    let mut last = None;
    for _ in 0..repeats.max(1) {
        let (start, cpu_start) = (Instant::now(), cpu_time::process_cpu_seconds());
        let value = job()?;
        let elapsed = start.elapsed().as_secs_f64();
        wall.push(elapsed);
        cpu.push(cpu_start.zip(cpu_time::process_cpu_seconds()).map_or(elapsed, |(a, b)| b - a));
        last = Some(value);
    }
    let value = last.ok_or_else(|| Error::invalid("repeats", repeats, "must be at least 1"))?;
    let median = |mut v: Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    Ok((Timing { cpu: median(cpu), wall: median(wall) }, value))
}

/// Runs `job` on a pool of `n` threads.
fn on_threads<T: Send>(n: usize, job: impl FnOnce() -> Result<T> + Send) -> Result<T> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(n)
        .build()
        .map_err(|e| Error::invalid("threads", n, e.to_string()))?
        .install(job)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentiles_and_image_error_behave() {
        let mut v = vec![3.0, 1.0, 2.0, 5.0, 4.0];
        // Linear interpolation between order statistics (numeric::percentile): p95 of 1..5 is 4.8.
        let [max, p95, median] = max_p95_median(&mut v);
        assert_eq!((max, median), (5.0, 3.0));
        assert!((p95 - 4.8).abs() < 1e-15, "{p95}");
        assert_eq!(max_p95_median(&mut []), [0.0; 3]);
        let a = LinearImage::filled(4, 4, [0.5, 0.5, 0.5, 1.0]);
        let mut b = a.clone();
        b.pixels[0][0] = 0.6;
        let (psnr, max_abs) = image_error(&b, &a, true);
        // RMS = 0.1 / sqrt(48), peak 0.5: 20 log10(0.5 · sqrt(48) / 0.1) = 30.79 dB.
        assert!((psnr - 30.79).abs() < 0.01 && (max_abs - 0.1).abs() < 1e-6, "{psnr} {max_abs}");
        let (same, zero) = image_error(&a, &a, true);
        assert!(same.is_finite() && same > 100.0 && zero == 0.0);
    }
}
