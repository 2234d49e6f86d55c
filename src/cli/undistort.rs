//! The main job: `drop-undistort photo.png --center x,y --radius r [options]`.
//!
//! Arguments are parsed and validated first, then the photo is decoded, the drop model and the views are
//! set up, every image is resampled and encoded in memory, and only then is anything written. Any error
//! before the last step writes nothing; a failure while writing removes what this run had written.

use super::args::{parse_dims, parse_list, parse_number, UndistortArgs};
use super::output::{OutputPlan, PendingFile};
use super::report::{CameraReport, DropReport, InputReport, Report, TileReport, Timings, ViewReport};
use crate::camera::{FocalSource, Intrinsics};
use crate::drop::{DropCircle, DropFrame, DropModel, InverseMethod, OrthoModel, PerspectiveModel};
use crate::error::{Error, Result};
use crate::image_buf::LinearImage;
use crate::io::{decode_image, encode_image_bytes, BitDepth, Decoded, ExifCamera, OutputFormat};
use crate::optics::{Material, Polarization};
use crate::radiometry::Correction;
use crate::resample::{Interpolation, MapConfig, MapStats, WarpMap};
use crate::view::{EquirectView, FisheyeView, Orientation, PerspectiveView, View, ViewGrid};
use glam::DVec2;
use std::time::Instant;

/// The largest output side accepted, pixels.
pub const MAX_SIDE: u32 = 16384;
/// The largest output image accepted, pixels.
pub const MAX_PIXELS: u64 = 1 << 26;

/// What the user asked for, validated, before the photo is read.
struct Request {
    center: DVec2,
    radius_px: f64,
    ior: f64,
    model: Option<String>,
    views: Vec<Orientation>,
    fov: f64,
    size: Option<(u32, u32)>,
    grid: Option<(u32, u32)>,
    panoramas: Vec<String>,
    map: MapConfig,
    format: Option<OutputFormat>,
}

/// One image to produce.
enum Output {
    View(Orientation),
    Grid(u32, u32),
    Panorama(String),
}

/// Runs the command; returns after writing everything or having written nothing.
pub fn run(args: &UndistortArgs) -> Result<()> {
    let mut warnings = Vec::new();
    let request = validate(args)?;
    let mut timings = Timings::default();

    // Decode.
    let t = Instant::now();
    let Decoded { image: photo, info, notes } = decode_image(&args.photo)?;
    timings.decode = ms(t);
    // Messages wait until every input has been checked, so that bad input gets its one error line alone.
    let mut log: Vec<String> = notes.iter().map(|n| format!("note: {n}")).collect();
    let (width, height) = (info.width, info.height);
    let inside_photo =
        |p: DVec2| p.x >= -0.5 && p.y >= -0.5 && p.x <= f64::from(width) - 0.5 && p.y <= f64::from(height) - 0.5;
    if !inside_photo(request.center) {
        return Err(Error::invalid(
            "--center",
            format!("{},{}", request.center.x, request.center.y),
            format!("must lie inside the {width}x{height} photo"),
        ));
    }
    let circle = DropCircle::new(request.center, request.radius_px).map_err(|_| radius_error(&args.radius))?;
    if !circle.is_inside(width, height) {
        warn(
            &mut warnings,
            "the drop's circle extends beyond the photo; views are invalid (alpha 0) where it is cut off".into(),
        );
    }

    // Camera and model.
    let camera = camera_from(args, width, height, &info.exif, info.orientation, &mut log)?;
    let model = build_model(&request, circle, camera.as_ref(), &mut log, &mut warnings)?;

    // Output plan: which images, where.
    let single_file = args.out.as_deref().is_some_and(super::output::names_an_image_file);
    let outputs = plan_outputs(&request, single_file);
    let default_format = request.format.unwrap_or(if info.linear { OutputFormat::Exr } else { OutputFormat::Png });
    let names: Vec<String> = outputs.iter().map(output_name).collect();
    let plan = OutputPlan::new(args.out.as_deref(), &args.photo, &names, default_format)?;
    if let Some(json) = &args.json {
        plan.check_report_path(json, &args.photo)?;
    }
    let depth = if info.bits_per_channel >= 16 { BitDepth::Sixteen } else { BitDepth::Eight };

    // Every size is checked before anything is computed.
    let planned = outputs.iter().map(|o| plan_output(o, &model, &request)).collect::<Result<Vec<_>>>()?;

    // Views: build each map, resample, encode in memory.
    let mut pending = Vec::new();
    let mut view_reports = Vec::new();
    for (planned, target) in planned.iter().zip(plan.files()) {
        let (image, report) = render_output(planned, &model, &request, &photo, &mut timings)?;
        let t = Instant::now();
        let bytes = encode_image_bytes(&image, target.format, depth)?;
        timings.encode += ms(t);
        view_reports.push(ViewReport { file: target.path.display().to_string(), ..report });
        pending.push(PendingFile { path: target.path.clone(), bytes });
    }

    // Write.
    let t = Instant::now();
    let report = Report {
        tool: format!("drop-undistort {}", env!("CARGO_PKG_VERSION")),
        input: InputReport::new(&args.photo.display().to_string(), &info, &notes),
        camera: camera.as_ref().map(|(k, source)| CameraReport {
            intrinsics: *k,
            source: source.clone(),
            hfov_deg: k.hfov(width).to_degrees(),
        }),
        model: model.name().to_owned(),
        ior: request.ior,
        drop: drop_report(&model, &circle, width, height),
        resampling: request.map,
        views: view_reports,
        timings_ms: timings,
        warnings,
    };
    let mut written = plan.write_all(pending)?;
    let mut report = report;
    report.timings_ms.encode += ms(t);
    if let Some(json) = &args.json {
        let text = serde_json::to_string_pretty(&report)
            .map_err(|e| Error::ImageWrite { path: json.clone(), reason: e.to_string() })?;
        if let Err(e) = super::output::write_new_file(json, text.as_bytes()) {
            written.roll_back();
            return Err(e);
        }
    }
    written.keep();
    for line in &log {
        eprintln!("{line}");
    }
    for w in &report.warnings {
        eprintln!("warning: {w}");
    }
    for v in &report.views {
        eprintln!("wrote {} ({}x{}, {:.0}% valid)", v.file, v.width, v.height, 100.0 * v.stats.valid_fraction);
    }
    if args.timing {
        let t = &report.timings_ms;
        eprintln!(
            "timing: decode {:.1} ms, map {:.1} ms, resample {:.1} ms, encode {:.1} ms",
            t.decode, t.map, t.resample, t.encode
        );
    }
    Ok(())
}

fn ms(t: Instant) -> f64 {
    t.elapsed().as_secs_f64() * 1e3
}

fn warn(warnings: &mut Vec<String>, text: String) {
    warnings.push(text);
}

fn radius_error(text: &str) -> Error {
    Error::invalid("--radius", text, format!("must be at least {} px", crate::drop::circle::MIN_RADIUS_PX))
}

/// Parses and checks every argument that does not need the photo.
fn validate(args: &UndistortArgs) -> Result<Request> {
    let c = parse_list("--center", &args.center, 2, 2)?;
    let radius_px = parse_number("--radius", &args.radius)?;
    if radius_px < crate::drop::circle::MIN_RADIUS_PX {
        return Err(radius_error(&args.radius));
    }
    let ior = match (&args.ior, &args.material) {
        (Some(text), _) => {
            let mu = text.trim().parse::<f64>().unwrap_or(f64::NAN);
            if !(mu.is_finite() && mu > 1.0) {
                return Err(Error::invalid("--ior", text, "must be a finite number greater than 1"));
            }
            mu
        }
        (None, Some(name)) => Material::from_name(name)
            .ok_or_else(|| Error::invalid("--material", name, "must be water, acrylic or glass"))?
            .ior(),
        (None, None) => Material::Water.ior(),
    };
    if let Some(m) = &args.model {
        if m != "ortho" && m != "perspective" {
            return Err(Error::invalid("--model", m, "must be ortho or perspective"));
        }
    }
    let views = args
        .view
        .iter()
        .map(|v| {
            parse_list("--view", v, 2, 3)
                .map(|a| Orientation::from_degrees(a[0], a[1], a.get(2).copied().unwrap_or(0.0)))
        })
        .collect::<Result<Vec<_>>>()?;
    let fov = parse_number("--fov", &args.fov)?;
    if !(fov > 0.0 && fov < 180.0) {
        return Err(Error::invalid(
            "--fov",
            &args.fov,
            "a perspective view needs a field of view in (0, 180) degrees; use --panorama for wider views",
        ));
    }
    let size = args.size.as_deref().map(|s| parse_dims("--size", s)).transpose()?;
    if let Some((w, h)) = size {
        check_size("--size", w, h)?;
    }
    let grid = args.grid.as_deref().map(|g| parse_dims("--grid", g)).transpose()?;
    if let Some((c, r)) = grid {
        if c > 16 || r > 16 {
            return Err(Error::invalid("--grid", format!("{c}x{r}"), "must be at most 16x16"));
        }
    }
    for p in &args.panorama {
        if p != "equirect" && p != "fisheye" {
            return Err(Error::invalid("--panorama", p, "must be equirect or fisheye"));
        }
    }
    let interpolation = Interpolation::from_name(&args.interp)
        .ok_or_else(|| Error::invalid("--interp", &args.interp, "must be nearest, bilinear, bicubic or lanczos3"))?;
    let supersample = args.supersample.trim().parse::<u32>().ok().filter(|n| (1..=8).contains(n));
    let supersample = supersample
        .ok_or_else(|| Error::invalid("--supersample", &args.supersample, "must be a whole number from 1 to 8"))?;
    let polarization = match args.transmittance.as_str() {
        "exact" => Polarization::Exact,
        "scalar" => Polarization::Scalar,
        other => return Err(Error::invalid("--transmittance", other, "must be exact or scalar")),
    };
    let format = match args.format.as_deref() {
        None => None,
        Some("png") => Some(OutputFormat::Png),
        Some("tif" | "tiff") => Some(OutputFormat::Tiff),
        Some("exr") => Some(OutputFormat::Exr),
        Some(other) => return Err(Error::invalid("--format", other, "must be png, tif or exr")),
    };
    if let Some(n) = args.threads {
        if n == 0 {
            return Err(Error::invalid("--threads", n, "must be at least 1"));
        }
    }
    let correction =
        Correction { transmittance: (!args.no_radiometric).then_some(polarization), ..Correction::default() };
    Ok(Request {
        center: DVec2::new(c[0], c[1]),
        radius_px,
        ior,
        model: args.model.clone(),
        views,
        fov: fov.to_radians(),
        size,
        grid,
        panoramas: args.panorama.clone(),
        map: MapConfig {
            interpolation,
            supersample,
            max_supersample: supersample.max(8),
            correction,
            ..MapConfig::default()
        },
        format,
    })
}

fn check_size(flag: &str, w: u32, h: u32) -> Result<()> {
    if w > MAX_SIDE || h > MAX_SIDE || u64::from(w) * u64::from(h) > MAX_PIXELS {
        return Err(Error::invalid(
            flag,
            format!("{w}x{h}"),
            format!("exceeds the limit of {MAX_SIDE} px per side and {MAX_PIXELS} px in all"),
        ));
    }
    Ok(())
}

/// The camera from the focal flags, else from EXIF; `None` when neither knows the focal length.
fn camera_from(
    args: &UndistortArgs,
    width: u32,
    height: u32,
    exif: &ExifCamera,
    orientation: u8,
    log: &mut Vec<String>,
) -> Result<Option<(Intrinsics, FocalSource)>> {
    let principal = match &args.principal {
        Some(p) => {
            let v = parse_list("--principal", p, 2, 2)?;
            Some(DVec2::new(v[0], v[1]))
        }
        None => None,
    };
    let positive = |flag: &str, text: &str| -> Result<f64> {
        let v = parse_number(flag, text)?;
        if v > 0.0 {
            Ok(v)
        } else {
            Err(Error::invalid(flag, text, "must be positive"))
        }
    };
    let camera = if let Some(f) = &args.focal_px {
        Some((Intrinsics::from_focal_px(positive("--focal-px", f)?, width, height, principal)?, FocalSource::FocalPx))
    } else if let Some(h) = &args.hfov {
        let deg = positive("--hfov", h)?;
        let k = Intrinsics::from_hfov(deg.to_radians(), width, height, principal)
            .map_err(|_| Error::invalid("--hfov", h, "must be in (0, 180) degrees"))?;
        Some((k, FocalSource::HorizontalFov))
    } else if let Some(f) = &args.focal_35mm {
        Some((
            Intrinsics::from_focal_35mm(positive("--focal-35mm", f)?, width, height, principal)?,
            FocalSource::Focal35mm,
        ))
    } else {
        exif_camera(exif, orientation, width, height, principal)?
    };
    if let Some((k, source)) = &camera {
        let from = match source {
            FocalSource::Exif(detail) => format!("EXIF ({detail})"),
            FocalSource::FocalPx => "--focal-px".into(),
            FocalSource::HorizontalFov => "--hfov".into(),
            FocalSource::Focal35mm => "--focal-35mm (diagonal-based)".into(),
            FocalSource::Given => "given".into(),
        };
        log.push(format!(
            "camera: fx {:.2} px, fy {:.2} px, principal point ({:.2}, {:.2}), from {from}",
            k.fx, k.fy, k.cx, k.cy
        ));
    }
    Ok(camera)
}

/// Largest relative disagreement between the focal-plane and 35 mm-equivalent focal lengths accepted before
/// the focal-plane one is distrusted (the 35 mm value is rounded to whole mm: ~2 % at 26 mm).
const EXIF_FOCAL_AGREEMENT: f64 = 0.05;

/// Focal length from EXIF: the focal-plane resolution if recorded (exact at the camera's own resolution),
/// else the 35 mm equivalent. The focal-plane resolution refers to the image as the camera wrote it, so a
/// resized photo makes it wrong; when the 35 mm equivalent (which does not depend on resolution) disagrees
/// by more than 5 %, that one is used instead.
fn exif_camera(
    exif: &ExifCamera,
    orientation: u8,
    width: u32,
    height: u32,
    principal: Option<DVec2>,
) -> Result<Option<(Intrinsics, FocalSource)>> {
    let from_35mm =
        exif.focal_length_35mm.map(|f35| Intrinsics::from_focal_35mm(f35, width, height, principal)).transpose()?;
    if let (Some(f_mm), Some((px_x, px_y))) = (exif.focal_length_mm, exif.focal_plane_px_per_mm) {
        // Orientations 5–8 turn the sensor by 90°: its x resolution now runs along the image's y.
        let (rx, ry) = if (5..=8).contains(&orientation) { (px_y, px_x) } else { (px_x, px_y) };
        let mut k = Intrinsics::from_focal_px(f_mm * rx, width, height, principal)?;
        k.fy = f_mm * ry;
        let agrees = from_35mm.is_none_or(|k35| (k.fx / k35.fx - 1.0).abs() <= EXIF_FOCAL_AGREEMENT);
        if agrees {
            let detail = format!("FocalLength {f_mm} mm × FocalPlaneResolution {rx:.2} px/mm");
            return Ok(Some((k, FocalSource::Exif(detail))));
        }
        if let (Some(k35), Some(f35)) = (from_35mm, exif.focal_length_35mm) {
            let detail = format!(
                "FocalLengthIn35mmFilm {f35} mm, diagonal-based; FocalLength × FocalPlaneResolution gives {:.0} px, \
                 {:.0} % off (a resized photo?), not used",
                k.fx,
                100.0 * (k.fx / k35.fx - 1.0)
            );
            return Ok(Some((k35, FocalSource::Exif(detail))));
        }
    }
    if let (Some(k), Some(f35)) = (from_35mm, exif.focal_length_35mm) {
        return Ok(Some((k, FocalSource::Exif(format!("FocalLengthIn35mmFilm {f35} mm, diagonal-based")))));
    }
    Ok(None)
}

fn build_model(
    request: &Request,
    circle: DropCircle,
    camera: Option<&(Intrinsics, FocalSource)>,
    log: &mut Vec<String>,
    warnings: &mut Vec<String>,
) -> Result<DropModel> {
    let want = request.model.as_deref().unwrap_or(if camera.is_some() { "perspective" } else { "ortho" });
    if want == "ortho" {
        if camera.is_none() && request.model.is_none() {
            log.push("note: no focal length (--focal-px, --hfov, --focal-35mm or EXIF): using the orthographic model, whose directions err by up to the drop's angular radius".into());
        }
        return Ok(DropModel::Ortho(OrthoModel::new(circle, request.ior)?));
    }
    let Some((k, _)) = camera else {
        return Err(Error::invalid(
            "--model",
            "perspective",
            "needs the camera's focal length: give --focal-px, --hfov or --focal-35mm",
        ));
    };
    let frame = DropFrame::from_circle(&circle, k).map_err(|_| {
        Error::invalid(
            "--center/--radius",
            format!("{},{} r {}", circle.center.x, circle.center.y, circle.radius_px),
            format!(
                "with fx {:.6} px and principal point ({}, {}) this circle is not a drop in front of the camera",
                k.fx, k.cx, k.cy
            ),
        )
    })?;
    let model = PerspectiveModel::new(*k, frame, request.ior)?.with_inverse(CLI_INVERSE);
    if model.is_folded() {
        warn(warnings, format!(
            "the camera is only {:.2} drop radii from the drop: directions near its axis are seen twice, and views use the outer image",
            frame.distance_over_radius()
        ));
    }
    Ok(DropModel::Perspective(model))
}

/// How the command inverts the central model's radial map: a 4096-entry table and one Newton step, as exact
/// as bracketed Newton (position error ≤ 4.3e-13 px, views identical to f32 rounding) and 3.4 times
/// faster to build maps with (`drop-undistort accuracy`, README). Folded drops use bracketed Newton.
const CLI_INVERSE: InverseMethod = InverseMethod::Table { entries: 4096, polish: true };

/// The images asked for; with none asked, a forward view and a 3×3 grid (only the view when `--out` names
/// one file).
fn plan_outputs(request: &Request, single_file: bool) -> Vec<Output> {
    let mut outputs: Vec<Output> = request.views.iter().copied().map(Output::View).collect();
    if let Some((c, r)) = request.grid {
        outputs.push(Output::Grid(c, r));
    }
    outputs.extend(request.panoramas.iter().cloned().map(Output::Panorama));
    if outputs.is_empty() {
        outputs = vec![Output::View(Orientation::default())];
        if !single_file {
            outputs.push(Output::Grid(3, 3));
        }
    }
    outputs
}

fn output_name(output: &Output) -> String {
    let deg = |r: f64| {
        let d = (r.to_degrees() * 100.0).round() / 100.0;
        format!("{d}")
    };
    match output {
        Output::View(o) if o.roll == 0.0 => format!("view_yaw{}_pitch{}", deg(o.yaw), deg(o.pitch)),
        Output::View(o) => format!("view_yaw{}_pitch{}_roll{}", deg(o.yaw), deg(o.pitch), deg(o.roll)),
        Output::Grid(c, r) => format!("grid_{c}x{r}"),
        Output::Panorama(kind) => format!("panorama_{kind}"),
    }
}

/// The largest default side, pixels (larger only when asked for with `--size`).
const MAX_DEFAULT_SIDE: u32 = 2048;

/// The default view width for a horizontal field of view `hfov`: one output pixel per photo pixel at the
/// drop centre, within [32, `max_side`].
fn default_width(model: &DropModel, hfov: f64, max_side: u32) -> u32 {
    let focal = 1.0 / model.center_resolution();
    (2.0 * focal * (0.5 * hfov).tan()).round().clamp(32.0, f64::from(max_side.max(32))) as u32
}

/// One image to write: its views and where each goes in it.
struct Planned {
    kind: &'static str,
    width: u32,
    height: u32,
    tiles: Vec<(View, [u32; 4])>,
}

/// Sizes and views of `output`, checked against the limits before anything is computed.
fn plan_output(output: &Output, model: &DropModel, request: &Request) -> Result<Planned> {
    let single = |kind, view: View| {
        let (w, h) = view.size();
        Planned { kind, width: w, height: h, tiles: vec![(view, [0, 0, w, h])] }
    };
    let planned = match output {
        Output::View(orientation) => {
            let (w, h) = request.size.unwrap_or_else(|| {
                let w = default_width(model, request.fov, MAX_DEFAULT_SIDE);
                (w, ((f64::from(w) * 0.75).round() as u32).max(24))
            });
            single("perspective", View::Perspective(PerspectiveView::new(*orientation, request.fov, w, h)?))
        }
        Output::Grid(columns, rows) => {
            let (c, r) = (*columns, *rows);
            let (w, h) = match request.size {
                Some(size) => size,
                None => {
                    // Tiles that abut, with the whole sheet within the default limit.
                    let aspect = ViewGrid::tile_aspect(c, r, model.half_fov());
                    let probe = ViewGrid::new(c, r, model.half_fov(), 4, 3)?;
                    let max_w = (MAX_DEFAULT_SIDE / c).min((f64::from(MAX_DEFAULT_SIDE / r) / aspect) as u32);
                    let w = default_width(model, probe.views[0].hfov, max_w.max(8));
                    (w, ((f64::from(w) * aspect).round() as u32).max(6))
                }
            };
            let (sheet_w, sheet_h) = (c * w, r * h);
            if check_size("", sheet_w, sheet_h).is_err() {
                return Err(Error::invalid(
                    "--grid",
                    format!("{c}x{r} of {w}x{h} tiles"),
                    format!("makes a {sheet_w}x{sheet_h} sheet, above {MAX_SIDE} px a side or {MAX_PIXELS} px; give a smaller --size"),
                ));
            }
            let grid = ViewGrid::new(c, r, model.half_fov(), w, h)?;
            let tiles = grid
                .views
                .iter()
                .enumerate()
                .map(|(i, v)| {
                    let (col, row) = (i as u32 % c, i as u32 / c);
                    (View::Perspective(*v), [col * w, row * h, w, h])
                })
                .collect();
            Planned { kind: "grid", width: sheet_w, height: sheet_h, tiles }
        }
        Output::Panorama(kind) => {
            let focal = 1.0 / model.center_resolution();
            if kind == "equirect" {
                let (w, h) = request.size.unwrap_or_else(|| {
                    let w = ((std::f64::consts::TAU * focal).round() as u32).clamp(64, 2 * MAX_DEFAULT_SIDE) & !1;
                    (w, w / 2)
                });
                single("equirect", View::Equirect(EquirectView { width: w, height: h }))
            } else {
                let size = request.size.map_or_else(
                    || ((2.0 * model.half_fov() * focal).round() as u32).clamp(64, MAX_DEFAULT_SIDE),
                    |(w, h)| w.min(h),
                );
                single("fisheye", View::Fisheye(FisheyeView { size, half_fov: model.half_fov() }))
            }
        }
    };
    // Samples: at least n² per output pixel, within a budget that keeps the map under ~6 GiB.
    let n = u64::from(request.map.supersample);
    let pixels: u64 =
        planned.tiles.iter().map(|(v, _)| u64::from(v.size().0) * u64::from(v.size().1)).max().unwrap_or(0);
    if pixels * n * n > MAX_SAMPLES {
        return Err(Error::invalid(
            "--supersample",
            n,
            format!("{n}x{n} samples for each of {pixels} output pixels exceed the budget of {MAX_SAMPLES} samples"),
        ));
    }
    Ok(planned)
}

/// The most samples one view's map may hold (24 bytes each).
const MAX_SAMPLES: u64 = 1 << 28;

fn render_output(
    planned: &Planned,
    model: &DropModel,
    request: &Request,
    photo: &LinearImage,
    timings: &mut Timings,
) -> Result<(LinearImage, ViewReport)> {
    let input_size = (photo.width, photo.height);
    let mut sheet = LinearImage::filled(planned.width, planned.height, [0.0; 4]);
    let mut tiles = Vec::new();
    let mut sums = [0.0f64; 3];
    let mut max_ss = 1;
    for (view, rect) in &planned.tiles {
        let t = Instant::now();
        let map = WarpMap::build(model, view, input_size, &request.map);
        timings.map += ms(t);
        let t = Instant::now();
        let image = map.apply(photo)?;
        timings.resample += ms(t);
        sheet.paste(&image, rect[0], rect[1]);
        let stats = map.stats();
        sums[0] += stats.valid_fraction;
        sums[1] += stats.trusted_fraction;
        sums[2] += stats.mean_samples;
        max_ss = max_ss.max(stats.max_supersample);
        if let View::Perspective(v) = view {
            tiles.push(TileReport {
                yaw_deg: v.orientation.yaw.to_degrees(),
                pitch_deg: v.orientation.pitch.to_degrees(),
                roll_deg: v.orientation.roll.to_degrees(),
                hfov_deg: v.hfov.to_degrees(),
                rect: *rect,
            });
        }
    }
    let n = planned.tiles.len().max(1) as f64;
    let stats = MapStats {
        valid_fraction: sums[0] / n,
        trusted_fraction: sums[1] / n,
        mean_samples: sums[2] / n,
        max_supersample: max_ss,
    };
    let half_fov_deg = match planned.tiles.first() {
        Some((View::Fisheye(f), _)) => Some(f.half_fov.to_degrees()),
        _ => None,
    };
    let report = ViewReport {
        kind: planned.kind.into(),
        file: String::new(),
        width: sheet.width,
        height: sheet.height,
        tiles,
        half_fov_deg,
        stats,
    };
    Ok((sheet, report))
}

fn drop_report(model: &DropModel, circle: &DropCircle, width: u32, height: u32) -> DropReport {
    let frame = model.frame();
    let v = |a: glam::DVec3| [a.x, a.y, a.z];
    let ortho = matches!(model, DropModel::Ortho(_));
    DropReport {
        circle: [circle.center.x, circle.center.y, circle.radius_px],
        circle_inside_photo: circle.is_inside(width, height),
        axis: v(frame.axis()),
        x_axis: v(frame.cam_from_drop.x_axis),
        y_axis: v(frame.cam_from_drop.y_axis),
        beta_deg: frame.beta.to_degrees(),
        distance_over_radius: (!ortho).then(|| frame.distance_over_radius()),
        fov_deg: 2.0 * model.half_fov().to_degrees(),
        center_resolution_deg_per_px: model.center_resolution().to_degrees(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn exif(focal_plane: Option<f64>, f35: Option<f64>) -> ExifCamera {
        ExifCamera {
            focal_length_mm: Some(5.0),
            focal_length_35mm: f35,
            focal_plane_px_per_mm: focal_plane.map(|r| (r, r)),
            ..ExifCamera::default()
        }
    }

    #[test]
    fn exif_prefers_the_focal_plane_unless_a_resize_made_it_disagree() {
        // 640 × 480 (diagonal 800 px); 5 mm × 640 px/mm = 3200 px, and 173 mm-equivalent ≈ 3198.8 px.
        let (k, source) = exif_camera(&exif(Some(640.0), Some(173.0)), 1, 640, 480, None).unwrap().unwrap();
        assert_eq!(k.fx, 3200.0);
        assert!(matches!(source, FocalSource::Exif(d) if d.starts_with("FocalLength 5 mm")));
        // The same camera's EXIF on a photo resized to half: the focal-plane route says 3200 px, wrongly.
        let (k, source) = exif_camera(&exif(Some(640.0), Some(173.0)), 1, 320, 240, None).unwrap().unwrap();
        assert!((k.fx - 1599.4).abs() < 0.1, "{}", k.fx);
        assert!(matches!(source, FocalSource::Exif(d) if d.contains("resized")));
        // Orientation 6 swaps the sensor's axes.
        let e = ExifCamera { focal_plane_px_per_mm: Some((640.0, 600.0)), ..exif(None, None) };
        let (k, _) = exif_camera(&e, 6, 480, 640, None).unwrap().unwrap();
        assert_eq!((k.fx, k.fy), (3000.0, 3200.0));
        assert!(exif_camera(&ExifCamera::default(), 1, 640, 480, None).unwrap().is_none());
    }
}
