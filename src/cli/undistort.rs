//! The main job: `drop-undistort photo.png --center x,y --radius r [options]`.
//!
//! Arguments are parsed and validated first, then the photo is decoded, the drop model and the views are
//! set up, every image is resampled and encoded in memory, and only then is anything written. Any error
//! before the last step writes nothing; a failure while writing removes what this run had written.

use super::args::{describe_camera, within_limits, ModelChoice, PanoramaKind, UndistortArgs, MAX_PIXELS, MAX_SIDE};
use super::output::{Coverage, EncodedImage, PendingFile, Writer};
use super::output_plan::{names_an_image_file, OutputPlan};
use super::report::{CameraReport, DropReport, InputReport, Report, TileReport, Timings, ViewReport};
use crate::camera::{FocalSource, Intrinsics};
use crate::drop::{DropCircle, DropModel, OrthoModel, PerspectiveModel};
use crate::error::{Error, Result};
use crate::image_buf::LinearImage;
use crate::io::{decode_image, BitDepth, Decoded, OutputFormat, SourceInfo};
use crate::radiometry::Correction;
use crate::resample::{MapConfig, MapStats, WarpMap};
use crate::view::{EquirectView, FisheyeView, Orientation, PerspectiveView, View, ViewGrid};
use glam::DVec2;
use std::time::Instant;

/// What the user asked for, validated into the library's types, before the photo is read: the one place
/// where the main job's arguments are checked.
struct Request {
    center: DVec2,
    radius_px: f64,
    ior: f64,
    model: Option<ModelChoice>,
    shape: super::shape_args::ShapeArgs,
    views: Vec<Orientation>,
    fov: f64,
    size: Option<(u32, u32)>,
    grid: Option<(u32, u32)>,
    panoramas: Vec<PanoramaKind>,
    map: MapConfig,
    format: Option<OutputFormat>,
}

/// One image to produce.
enum Output {
    View(Orientation),
    Grid(u32, u32),
    Panorama(PanoramaKind),
}

/// The photo, decoded, with what decoding and the drop's circle had to say.
struct Input {
    photo: LinearImage,
    info: SourceInfo,
    notes: Vec<String>,
    circle: DropCircle,
}

/// Messages that wait until every input has been checked, so that bad input gets its one error line alone.
#[derive(Default)]
struct Messages {
    log: Vec<String>,
    warnings: Vec<String>,
}

/// Runs the command; returns after writing everything or having written nothing.
pub fn run(args: &UndistortArgs) -> Result<()> {
    let request = validate(args)?;
    let mut timings = Timings::default();
    let mut messages = Messages::default();
    let t = Instant::now();
    let input = decode(args, &request, &mut messages)?;
    timings.decode = ms(t);
    let (width, height) = (input.info.width, input.info.height);
    let camera = args.camera.camera(width, height, Some((&input.info.exif, input.info.orientation)))?;
    if let Some((k, source)) = &camera {
        messages.log.push(describe_camera(k, source));
    }
    let model = build_model(&request, input.circle, camera.as_ref(), &mut messages)?;
    let (plan, planned) = plan_files(args, &request, &input.info, &model)?;
    let images = render_all(&planned, &plan, &model, &request, &input, &mut timings)?;
    let report = Report {
        tool: format!("drop-undistort {}", env!("CARGO_PKG_VERSION")),
        input: InputReport::new(&args.photo.display().to_string(), &input.info, &input.notes),
        camera: camera.as_ref().map(|(k, source)| CameraReport {
            intrinsics: *k,
            source: source.clone(),
            hfov_deg: k.hfov(width).to_degrees(),
        }),
        model: model.name().to_owned(),
        ior: request.ior,
        drop: drop_report(&model, &input.circle, width, height),
        resampling: request.map,
        views: images.iter().map(|(_, v)| v.clone()).collect(),
        timings_ms: timings,
        warnings: messages.warnings.clone(),
    };
    let report = write_outputs(args, &images, report)?;
    print_messages(&messages, &images, args.timing.then_some(&report.timings_ms));
    Ok(())
}

/// Decodes the photo and checks the drop's circle against it.
fn decode(args: &UndistortArgs, request: &Request, messages: &mut Messages) -> Result<Input> {
    let Decoded { image: photo, info, notes } = decode_image(&args.photo)?;
    messages.log.extend(notes.iter().map(|n| format!("note: {n}")));
    let (width, height) = (info.width, info.height);
    let c = request.center;
    let inside = c.x >= -0.5 && c.y >= -0.5 && c.x <= f64::from(width) - 0.5 && c.y <= f64::from(height) - 0.5;
    if !inside {
        return Err(Error::invalid(
            "--center",
            format!("{},{}", c.x, c.y),
            format!("must lie inside the {width}x{height} photo"),
        ));
    }
    let circle = DropCircle::new(request.center, request.radius_px)
        .map_err(|e| Error::invalid("--radius", request.radius_px, e.to_string()))?;
    if !circle.is_inside(width, height) {
        messages
            .warnings
            .push("the drop's circle extends beyond the photo; views are invalid (alpha 0) where it is cut off".into());
    }
    Ok(Input { photo, info, notes, circle })
}

/// Where each image goes and what it holds, every size checked before anything is computed.
fn plan_files(
    args: &UndistortArgs,
    request: &Request,
    info: &SourceInfo,
    model: &DropModel,
) -> Result<(OutputPlan, Vec<Planned>)> {
    let single_file = args.out.as_deref().is_some_and(names_an_image_file);
    let outputs = plan_outputs(request, single_file);
    let default_format = request.format.unwrap_or(if info.linear { OutputFormat::Exr } else { OutputFormat::Png });
    let names: Vec<String> = outputs.iter().map(output_name).collect();
    let depth = if info.bits_per_channel >= 16 { BitDepth::Sixteen } else { BitDepth::Eight };
    let plan = OutputPlan::new(args.out.as_deref(), &args.photo, &names, default_format, depth)?;
    if let Some(json) = &args.json {
        plan.check_report_path(json, &args.photo)?;
    }
    let planned = outputs.iter().map(|o| plan_output(o, model, request)).collect::<Result<Vec<_>>>()?;
    Ok((plan, planned))
}

/// Builds each map, resamples and encodes each image in memory.
fn render_all(
    planned: &[Planned],
    plan: &OutputPlan,
    model: &DropModel,
    request: &Request,
    input: &Input,
    timings: &mut Timings,
) -> Result<Vec<(EncodedImage, ViewReport)>> {
    let mut images = Vec::new();
    for (planned, target) in planned.iter().zip(plan.files()) {
        let (image, report) = render_output(planned, model, request, &input.photo, timings)?;
        let t = Instant::now();
        let encoded = EncodedImage::encode(&image, &target.path, target.format, plan.depth())?;
        timings.encode += ms(t);
        let report = ViewReport { file: target.path.display().to_string(), coverage: encoded.coverage, ..report };
        images.push((encoded, report));
    }
    Ok(images)
}

/// Writes the images, then the report (with the time the writes took), all or nothing.
fn write_outputs(args: &UndistortArgs, images: &[(EncodedImage, ViewReport)], mut report: Report) -> Result<Report> {
    let t = Instant::now();
    let mut writer = Writer::new();
    writer.write_all(images.iter().map(|(e, _)| &e.file))?;
    report.timings_ms.encode += ms(t);
    if let Some(json) = &args.json {
        writer.write(&PendingFile::json(json, &report)?)?;
    }
    writer.commit();
    Ok(report)
}

/// The log, the warnings, one line per image written (with its coverage) and the stage times.
fn print_messages(messages: &Messages, images: &[(EncodedImage, ViewReport)], timings: Option<&Timings>) {
    for line in &messages.log {
        eprintln!("{line}");
    }
    for w in &messages.warnings {
        eprintln!("warning: {w}");
    }
    for (image, _) in images {
        eprintln!("{}", image.wrote_line());
    }
    if let Some(t) = timings {
        eprintln!(
            "timing: decode {:.1} ms, map {:.1} ms, resample {:.1} ms, encode {:.1} ms",
            t.decode, t.map, t.resample, t.encode
        );
    }
}

fn ms(t: Instant) -> f64 {
    t.elapsed().as_secs_f64() * 1e3
}

/// Turns the parsed arguments into a [`Request`]; every check that does not need the photo.
fn validate(args: &UndistortArgs) -> Result<Request> {
    let ior = args.camera.ior()?;
    let correction =
        Correction { transmittance: (!args.no_radiometric).then_some(args.transmittance), ..Correction::default() };
    let supersample = args.supersample;
    Ok(Request {
        center: args.drop.center,
        radius_px: args.drop.radius,
        ior,
        model: args.model,
        shape: args.shape.clone(),
        views: args.view.clone(),
        fov: args.fov.to_radians(),
        size: args.size.map(|d| (d.width, d.height)),
        grid: args.grid.map(|d| (d.width, d.height)),
        panoramas: args.panorama.clone(),
        map: MapConfig {
            interpolation: args.interp,
            supersample,
            max_supersample: supersample.max(8),
            correction,
            ..MapConfig::default()
        },
        format: args.format,
    })
}

/// The drop model asked for (or the default for what is known about the camera).
fn build_model(
    request: &Request,
    circle: DropCircle,
    camera: Option<&(Intrinsics, FocalSource)>,
    messages: &mut Messages,
) -> Result<DropModel> {
    if request.shape.is_shaped() {
        if request.model == Some(ModelChoice::Ortho) {
            return Err(Error::invalid("--model", "ortho", "is for spheres; a --shape needs the exact model"));
        }
        let (model, warnings) = request.shape.model(circle, camera.map(|(k, _)| k), request.ior)?;
        messages.warnings.extend(warnings);
        return Ok(model);
    }
    messages.warnings.extend(request.shape.sphere_warnings());
    let default = if camera.is_some() { ModelChoice::Perspective } else { ModelChoice::Ortho };
    if request.model.unwrap_or(default) == ModelChoice::Ortho {
        if camera.is_none() && request.model.is_none() {
            messages.log.push("note: no focal length (--focal-px, --hfov, --focal-35mm or EXIF): using the orthographic model, whose directions err by up to the drop's angular radius".into());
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
    let model = PerspectiveModel::from_circle(&circle, *k, request.ior, "--center/--radius")?;
    messages.warnings.extend(model.fold_warning());
    Ok(DropModel::Perspective(model))
}

/// The images asked for; with none asked, a forward view and a 3×3 grid (only the view when `--out` names
/// one file).
fn plan_outputs(request: &Request, single_file: bool) -> Vec<Output> {
    let mut outputs: Vec<Output> = request.views.iter().copied().map(Output::View).collect();
    if let Some((c, r)) = request.grid {
        outputs.push(Output::Grid(c, r));
    }
    outputs.extend(request.panoramas.iter().copied().map(Output::Panorama));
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
        Output::Panorama(kind) => format!("panorama_{}", kind.name()),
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
    let planned = match output {
        Output::View(orientation) => plan_view(*orientation, model, request)?,
        Output::Grid(columns, rows) => plan_grid(*columns, *rows, model, request)?,
        Output::Panorama(kind) => plan_panorama(*kind, model, request),
    };
    check_samples(&planned, request.map.supersample)?;
    Ok(planned)
}

/// An image of one view.
fn single(kind: &'static str, view: View) -> Planned {
    let (w, h) = view.size();
    Planned { kind, width: w, height: h, tiles: vec![(view, [0, 0, w, h])] }
}

/// One perspective view: `--size`, or one output pixel per photo pixel at the drop centre, 4:3.
fn plan_view(orientation: Orientation, model: &DropModel, request: &Request) -> Result<Planned> {
    let (w, h) = request.size.unwrap_or_else(|| {
        let w = default_width(model, request.fov, MAX_DEFAULT_SIDE);
        (w, ((f64::from(w) * 0.75).round() as u32).max(24))
    });
    Ok(single("perspective", View::Perspective(PerspectiveView::new(orientation, request.fov, w, h)?)))
}

/// A `c` × `r` grid of views spanning the drop's field, tiles of `--size` or sized so that the whole sheet
/// stays within the default limit.
fn plan_grid(c: u32, r: u32, model: &DropModel, request: &Request) -> Result<Planned> {
    let (w, h) = match request.size {
        Some(size) => size,
        None => {
            let aspect = ViewGrid::tile_aspect(c, r, model.half_fov());
            let probe = ViewGrid::new(c, r, model.half_fov(), 4, 3)?;
            // Tiles that abut, with the whole sheet within the default limit.
            let max_w = (MAX_DEFAULT_SIDE / c).min((f64::from(MAX_DEFAULT_SIDE / r) / aspect) as u32);
            let w = default_width(model, probe.views[0].hfov, max_w.max(8));
            (w, ((f64::from(w) * aspect).round() as u32).max(6))
        }
    };
    let (sheet_w, sheet_h) = (c * w, r * h);
    if within_limits(sheet_w, sheet_h).is_err() {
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
    Ok(Planned { kind: "grid", width: sheet_w, height: sheet_h, tiles })
}

/// A panorama of the whole field, at the drop centre's resolution unless `--size` is given.
fn plan_panorama(kind: PanoramaKind, model: &DropModel, request: &Request) -> Planned {
    let focal = 1.0 / model.center_resolution();
    match kind {
        PanoramaKind::Equirect => {
            let (w, h) = request.size.unwrap_or_else(|| {
                let w = ((std::f64::consts::TAU * focal).round() as u32).clamp(64, 2 * MAX_DEFAULT_SIDE) & !1;
                (w, w / 2)
            });
            single("equirect", View::Equirect(EquirectView { width: w, height: h }))
        }
        PanoramaKind::Fisheye => {
            let size = request.size.map_or_else(
                || ((2.0 * model.half_fov() * focal).round() as u32).clamp(64, MAX_DEFAULT_SIDE),
                |(w, h)| w.min(h),
            );
            single("fisheye", View::Fisheye(FisheyeView { size, half_fov: model.half_fov() }))
        }
    }
}

/// Samples: at least n² per output pixel, within a budget that keeps the map under ~6 GiB.
fn check_samples(planned: &Planned, supersample: u32) -> Result<()> {
    let n = u64::from(supersample);
    let pixels: u64 =
        planned.tiles.iter().map(|(v, _)| u64::from(v.size().0) * u64::from(v.size().1)).max().unwrap_or(0);
    if pixels * n * n > MAX_SAMPLES {
        return Err(Error::invalid(
            "--supersample",
            n,
            format!("{n}x{n} samples for each of {pixels} output pixels exceed the budget of {MAX_SAMPLES} samples"),
        ));
    }
    Ok(())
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
        coverage: Coverage::default(),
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
