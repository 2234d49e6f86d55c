//! The main job: `drop-undistort photo.png [--center x,y --radius r] [options]`.
//!
//! Arguments are parsed and validated first, then the photo is decoded, the drop model and the views are
//! set up, every image is resampled and encoded in memory, and only then is anything written. Any error
//! before the last step writes nothing; a failure while writing removes what this run had written.

use super::args::{describe_camera, within_limits, ModelChoice, PanoramaKind, UndistortArgs, MAX_PIXELS, MAX_SIDE};
use super::output::{Coverage, EncodedImage, PendingFile, Writer};
use super::output_plan::{names_an_image_file, OutputPlan};
use super::report::{CameraReport, DropReport, GeometryReport, InputReport, Report, TileReport, Timings, ViewReport};
use super::sequence::Photos;
use crate::camera::{FocalSource, Intrinsics};
use crate::drop::{DropCircle, DropModel, OrthoModel, PerspectiveModel};
use crate::error::{Error, Result};
use crate::image_buf::LinearImage;
use crate::io::{decode_image, BitDepth, Compression, Decoded, OutputFormat, SourceInfo};
use crate::radiometry::Correction;
use crate::resample::{MapConfig, MapStats, WarpMap};
use crate::shape::Outline;
use crate::view::{EquirectView, FisheyeView, Orientation, PerspectiveView, View, ViewGrid};
use std::path::Path;
use std::time::Instant;

/// What the user asked for, validated into the library's types, before the photo is read: the one place
/// where the main job's arguments are checked.
pub(super) struct Request {
    pub(super) ior: f64,
    model: Option<ModelChoice>,
    shape: super::shape_args::ShapeArgs,
    views: Vec<Orientation>,
    fov: f64,
    size: Option<(u32, u32)>,
    grid: Option<(u32, u32)>,
    panoramas: Vec<PanoramaKind>,
    pub(super) map: MapConfig,
    format: Option<OutputFormat>,
    pub(super) compression: Compression,
}

/// One image to produce.
enum Output {
    View(Orientation),
    Grid(u32, u32),
    Panorama(PanoramaKind),
}

/// The photo, decoded, with what decoding and the drop's circle had to say.
#[derive(Clone)]
pub(super) struct Input {
    pub(super) photo: LinearImage,
    pub(super) info: SourceInfo,
    pub(super) notes: Vec<String>,
    pub(super) circle: DropCircle,
    pub(super) circle_source: super::locate::CircleSource,
    /// The fitted silhouette ellipse when the circle came from the drop's edge (refined or detected).
    pub(super) ellipse: Option<crate::detect::Ellipse>,
    /// The time finding or checking the circle took, ms.
    pub(super) locate_ms: f64,
}

/// Messages that wait until every input has been checked, so that bad input gets its one error line alone.
#[derive(Default)]
pub(super) struct Messages {
    pub(super) log: Vec<String>,
    pub(super) warnings: Vec<String>,
    /// How a measured profile (`--shape silhouette`, `--shape pendant`) fitted the outline, for the report.
    pub(super) shape_fit: Option<super::shape_args::ShapeFit>,
}

/// Everything that depends on the drop and the views but not on a photo's pixels, built once from the first
/// photo: the camera, the model, and each output image's maps.
pub(super) struct Job {
    pub(super) camera: Option<(Intrinsics, FocalSource)>,
    pub(super) model: DropModel,
    pub(super) outputs: Vec<PreparedOutput>,
    pub(super) messages: Messages,
    pub(super) timings: Timings,
}

/// One output image: its name, its views' maps and where each goes in it, and its report (without a file).
pub(super) struct PreparedOutput {
    pub(super) name: String,
    width: u32,
    height: u32,
    /// The views and their places, kept so that a moving drop's maps are rebuilt for the same views.
    planned: Planned,
    maps: Vec<(WarpMap, [u32; 4])>,
    pub(super) report: ViewReport,
}

/// Runs the command: one photo, or an image sequence (`super::sequence`). Returns after writing everything
/// or having written nothing for one photo; a sequence skips the frames that fail.
pub fn run(args: &UndistortArgs) -> Result<Outcome> {
    let request = validate(args)?;
    match Photos::expand(&args.photos)? {
        Photos::One(path) if args.track => Err(Error::invalid(
            "--track",
            path.display(),
            "follows a drop over the frames of an image sequence: give several files, a folder or a pattern",
        )),
        Photos::One(path) => run_photo(args, &request, &path).map(|()| Outcome::default()),
        Photos::Sequence(frames) => super::sequence::run(args, &request, &frames),
    }
}

/// One photo: decode, prepare the maps, render, encode, then write all or nothing.
fn run_photo(args: &UndistortArgs, request: &Request, path: &Path) -> Result<()> {
    let mut messages = Messages::default();
    let t = Instant::now();
    let decoded = decode_photo(path, &mut messages)?;
    let single_file = args.out.as_deref().is_some_and(names_an_image_file);
    let plan = plan_files(args, request, path, &decoded.info, &output_names(request, single_file))?;
    let decode_ms = ms(t);
    let t = Instant::now();
    let input = locate_drop(args, decoded, &mut messages)?;
    let locate_ms = ms(t);
    let (mut job, rendered) = prepare_once(args, request, &input, single_file, messages)?;
    (job.timings.decode, job.timings.locate) = (decode_ms, locate_ms);
    let mut timings = job.timings.clone();
    let images = encode_all(&job, &rendered, &plan, request.compression, &mut timings)?;
    let report = Report {
        tool: tool_name(),
        input: InputReport::new(&path.display().to_string(), &input.info, &input.notes),
        geometry: geometry_report(&job, request, &input),
        views: images.iter().map(|(_, v)| v.clone()).collect(),
        timings_ms: timings,
        warnings: job.messages.warnings.clone(),
    };
    let report = write_outputs(args, &images, report)?;
    print_messages(&job.messages, &images, args.timing.then_some(&report.timings_ms));
    Ok(())
}

/// How a run ended when it did not fail as a whole.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Outcome {
    /// Frames of a sequence that failed and were skipped.
    pub frames_failed: usize,
}

impl Outcome {
    /// The exit code of a run that ended this way: 0, or [`FRAMES_FAILED_EXIT`] when frames were skipped.
    #[must_use]
    pub fn exit_code(self) -> u8 {
        if self.frames_failed == 0 {
            0
        } else {
            FRAMES_FAILED_EXIT
        }
    }
}

/// The exit code when some frames of a sequence failed and the others were written.
pub const FRAMES_FAILED_EXIT: u8 = 3;

/// `drop-undistort 0.1.0`.
pub(super) fn tool_name() -> String {
    format!("drop-undistort {}", env!("CARGO_PKG_VERSION"))
}

/// The camera, the model and the drop of `input` as the reports show them.
pub(super) fn geometry_report(job: &Job, request: &Request, input: &Input) -> GeometryReport {
    let (width, height) = (input.info.width, input.info.height);
    GeometryReport {
        camera: job.camera.as_ref().map(|(k, source)| CameraReport {
            intrinsics: *k,
            source: source.clone(),
            hfov_deg: k.hfov(width).to_degrees(),
        }),
        model: job.model.name().to_owned(),
        ior: request.ior,
        drop: drop_report(&job.model, &input.circle, width, height),
        circle_source: input.circle_source.clone(),
        resampling: request.map,
        shape_fit: job.messages.shape_fit.clone(),
    }
}

/// The camera, the model and every output's maps, from the first photo (`single_file`: `--out` names one
/// image file, so only the forward view is made by default).
pub(super) fn prepare(
    args: &UndistortArgs,
    request: &Request,
    input: &Input,
    single_file: bool,
    messages: Messages,
) -> Result<Job> {
    let (camera, model, planned, messages) = plan_job(args, request, input, single_file, messages)?;
    let size = (input.info.width, input.info.height);
    let t = Instant::now();
    let outputs =
        planned.into_iter().map(|(name, planned)| prepare_output(name, planned, &model, request, size)).collect();
    let timings = Timings { map: ms(t), ..Timings::default() };
    Ok(Job { camera, model, outputs, messages, timings })
}

/// [`prepare`] for one photo, each output image rendered straight away in one pass per view
/// (`WarpMap::render_once`: each row's taps built and gathered at once, the maps not kept), with the
/// images. The pass has one wall time; the report splits it between `map` and `resample` in the ratio of
/// the rows' own build and gather times, so that map + resample is the pass's time.
fn prepare_once(
    args: &UndistortArgs,
    request: &Request,
    input: &Input,
    single_file: bool,
    messages: Messages,
) -> Result<(Job, Vec<LinearImage>)> {
    let (camera, model, planned, messages) = plan_job(args, request, input, single_file, messages)?;
    let mut timings = Timings::default();
    let mut render = |view: &View| -> Result<(LinearImage, MapStats)> {
        let t = Instant::now();
        let once = WarpMap::render_once(&model, view, &input.photo, &request.map)?;
        let wall = ms(t);
        timings.map += wall * once.build_share;
        timings.resample += wall * (1.0 - once.build_share);
        Ok((once.image, once.stats))
    };
    let (mut outputs, mut images) = (Vec::new(), Vec::new());
    for (name, planned) in planned {
        let (image, stats) = match planned.tiles.as_slice() {
            [(view, [0, 0, w, h])] if (*w, *h) == (planned.width, planned.height) => {
                let (image, stats) = render(view)?;
                (image, vec![stats])
            }
            tiles => {
                let mut sheet = LinearImage::filled(planned.width, planned.height, [0.0; 4]);
                let mut stats = Vec::new();
                for (view, rect) in tiles {
                    let (image, s) = render(view)?;
                    sheet.paste(&image, rect[0], rect[1]);
                    stats.push(s);
                }
                (sheet, stats)
            }
        };
        images.push(image);
        outputs.push(output_of(name, planned, Vec::new(), &stats));
    }
    Ok((Job { camera, model, outputs, messages, timings }, images))
}

/// The camera, the model and each output image's name and views, from the first photo.
#[allow(clippy::type_complexity)]
fn plan_job(
    args: &UndistortArgs,
    request: &Request,
    input: &Input,
    single_file: bool,
    mut messages: Messages,
) -> Result<(Option<(Intrinsics, FocalSource)>, DropModel, Vec<(String, Planned)>, Messages)> {
    let (width, height) = (input.info.width, input.info.height);
    let camera = args.camera.camera(width, height, Some((&input.info.exif, input.info.orientation)))?;
    if let Some((k, source)) = &camera {
        messages.log.push(describe_camera(k, source));
    }
    let model = build_model(request, input, camera.as_ref(), &mut messages)?;
    let planned = plan_outputs(request, single_file)
        .iter()
        .map(|o| Ok((output_name(o), plan_output(o, &model, request)?)))
        .collect::<Result<Vec<_>>>()?;
    Ok((camera, model, planned, messages))
}

impl Job {
    /// The same camera and views for the drop of `input` (a frame where it moved): a new model and new maps,
    /// each image keeping its size and views.
    pub(super) fn rebuild(&self, request: &Request, input: &Input) -> Result<Job> {
        let mut messages = Messages::default();
        let model = build_model(request, input, self.camera.as_ref(), &mut messages)?;
        let size = (input.info.width, input.info.height);
        let t = Instant::now();
        let outputs = self
            .outputs
            .iter()
            .map(|o| prepare_output(o.name.clone(), o.planned.clone(), &model, request, size))
            .collect();
        let timings = Timings { map: ms(t), ..Timings::default() };
        Ok(Job { camera: self.camera.clone(), model, outputs, messages, timings })
    }
}

impl Job {
    /// Every output image of `photo`, resampled through the prepared maps.
    pub(super) fn render(&self, photo: &LinearImage, timings: &mut Timings) -> Result<Vec<LinearImage>> {
        let t = Instant::now();
        let images = self.outputs.iter().map(|o| o.render(photo)).collect::<Result<Vec<_>>>()?;
        timings.resample += ms(t);
        Ok(images)
    }
}

impl PreparedOutput {
    /// The image of `photo`: each map applied and pasted at its place.
    fn render(&self, photo: &LinearImage) -> Result<LinearImage> {
        if let [(map, [0, 0, w, h])] = self.maps.as_slice() {
            if (*w, *h) == (self.width, self.height) {
                return map.apply(photo);
            }
        }
        let mut sheet = LinearImage::filled(self.width, self.height, [0.0; 4]);
        for (map, rect) in &self.maps {
            sheet.paste(&map.apply(photo)?, rect[0], rect[1]);
        }
        Ok(sheet)
    }
}

/// The one place where the main job's format and bit depth follow the photo: EXR for linear photos, else PNG;
/// 16 bits for 16-bit photos, else 8.
pub(super) fn default_encoding(request: &Request, info: &SourceInfo) -> (OutputFormat, BitDepth) {
    let format = request.format.unwrap_or(if info.linear { OutputFormat::Exr } else { OutputFormat::Png });
    let depth = if info.bits_per_channel >= 16 { BitDepth::Sixteen } else { BitDepth::Eight };
    (format, depth)
}

/// Decodes the photo at `path` and finds the drop's circle on it (given and checked, refined, or detected).
pub(super) fn decode(args: &UndistortArgs, path: &Path, messages: &mut Messages) -> Result<Input> {
    let decoded = decode_photo(path, messages)?;
    locate_drop(args, decoded, messages)
}

/// Decodes the photo at `path`, its notes logged.
fn decode_photo(path: &Path, messages: &mut Messages) -> Result<Decoded> {
    let decoded = decode_image(path)?;
    messages.log.extend(decoded.notes.iter().map(|n| format!("note: {n}")));
    Ok(decoded)
}

/// Finds the drop's circle on a decoded photo (given and checked, refined, or detected).
fn locate_drop(args: &UndistortArgs, decoded: Decoded, messages: &mut Messages) -> Result<Input> {
    let Decoded { image: photo, info, notes } = decoded;
    let t = Instant::now();
    let located = super::locate::locate(&args.drop, &args.shape, &args.camera, &photo, &info)?;
    let locate_ms = ms(t);
    messages.log.extend(located.log);
    messages.warnings.extend(located.warnings);
    let (circle, circle_source, ellipse) = (located.circle, located.source, located.ellipse);
    Ok(Input { photo, info, notes, circle, circle_source, ellipse, locate_ms })
}

/// Where each image of `photo` goes (`names`, [`output_names`]), checked once the photo is decoded, before
/// its drop is located or anything rendered.
fn plan_files(
    args: &UndistortArgs,
    request: &Request,
    photo: &Path,
    info: &SourceInfo,
    names: &[String],
) -> Result<OutputPlan> {
    let (format, depth) = default_encoding(request, info);
    let plan = OutputPlan::new(args.out.as_deref(), photo, names, format, depth)?;
    if let Some(json) = &args.json {
        plan.check_report_path(json, photo)?;
    }
    Ok(plan)
}

/// Encodes each image in memory for its file in `plan`, with its report.
pub(super) fn encode_all(
    job: &Job,
    images: &[LinearImage],
    plan: &OutputPlan,
    compression: Compression,
    timings: &mut Timings,
) -> Result<Vec<(EncodedImage, ViewReport)>> {
    let t = Instant::now();
    let encoded = job
        .outputs
        .iter()
        .zip(images)
        .zip(plan.files())
        .map(|((output, image), target)| {
            let encoded = EncodedImage::encode_with(image, &target.path, target.format, plan.depth(), compression)?;
            let file = target.path.display().to_string();
            let report = ViewReport { file, coverage: encoded.coverage, ..output.report.clone() };
            Ok((encoded, report))
        })
        .collect::<Result<Vec<_>>>()?;
    timings.encode += ms(t);
    Ok(encoded)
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
    writer.commit()?;
    Ok(report)
}

/// The log, the warnings, one line per image written (with its coverage) and the stage times.
pub(super) fn print_messages(messages: &Messages, images: &[(EncodedImage, ViewReport)], timings: Option<&Timings>) {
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
            "timing: decode {:.1} ms, locate {:.1} ms, map {:.1} ms, resample {:.1} ms, encode {:.1} ms",
            t.decode, t.locate, t.map, t.resample, t.encode
        );
    }
}

pub(super) fn ms(t: Instant) -> f64 {
    t.elapsed().as_secs_f64() * 1e3
}

/// Turns the parsed arguments into a [`Request`]; every check that does not need the photo.
pub(super) fn validate(args: &UndistortArgs) -> Result<Request> {
    let ior = args.camera.ior()?;
    let correction =
        Correction { transmittance: (!args.no_radiometric).then_some(args.transmittance), ..Correction::default() };
    let supersample = args.supersample;
    Ok(Request {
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
            precision: args.taps,
        },
        format: args.format,
        compression: args.compression,
    })
}

/// The drop model asked for (or the default for what is known about the camera).
fn build_model(
    request: &Request,
    input: &Input,
    camera: Option<&(Intrinsics, FocalSource)>,
    messages: &mut Messages,
) -> Result<DropModel> {
    if request.shape.is_shaped() {
        if request.model == Some(ModelChoice::Ortho) {
            return Err(Error::invalid("--model", "ortho", "is for spheres; a --shape needs the exact model"));
        }
        let outline = input.ellipse.map_or(Outline::Circle(input.circle), Outline::Ellipse);
        let (model, warnings, line, fit) =
            request.shape.model(&outline, &input.photo, camera.map(|(k, _)| k), request.ior)?;
        messages.log.push(line);
        messages.shape_fit = fit;
        messages.warnings.extend(warnings);
        return Ok(model);
    }
    let circle = input.circle;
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

/// The names of the images asked for, in order (`view_yaw0_pitch0`, `grid_3x3`, ...): the request's alone.
pub(super) fn output_names(request: &Request, single_file: bool) -> Vec<String> {
    plan_outputs(request, single_file).iter().map(output_name).collect()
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
#[derive(Clone)]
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

/// The maps of one output image and its report (without a file): built once, applied to every photo.
fn prepare_output(
    name: String,
    planned: Planned,
    model: &DropModel,
    request: &Request,
    input_size: (u32, u32),
) -> PreparedOutput {
    let maps: Vec<(WarpMap, [u32; 4])> = planned
        .tiles
        .iter()
        .map(|(view, rect)| (WarpMap::build(model, view, input_size, &request.map), *rect))
        .collect();
    let stats: Vec<MapStats> = maps.iter().map(|(map, _)| map.stats()).collect();
    output_of(name, planned, maps, &stats)
}

/// An output image with its maps (none when it was rendered in one pass) and its report from its tiles'
/// map figures `tile_stats`.
fn output_of(
    name: String,
    planned: Planned,
    maps: Vec<(WarpMap, [u32; 4])>,
    tile_stats: &[MapStats],
) -> PreparedOutput {
    let mut tiles = Vec::new();
    let mut sums = [0.0f64; 3];
    let mut max_ss = 1;
    for ((view, rect), stats) in planned.tiles.iter().zip(tile_stats) {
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
        width: planned.width,
        height: planned.height,
        tiles,
        half_fov_deg,
        stats,
        coverage: Coverage::default(),
    };
    PreparedOutput { name, width: planned.width, height: planned.height, planned, maps, report }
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
