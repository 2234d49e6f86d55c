//! `drop-undistort render SCENE.toml -o out.exr [--truth truth.json]`: forward simulation of a scene file.
//!
//! Renders the scene's drops in front of its environment with the exact tracer, writes the image (.exr linear
//! float; .png/.tif sRGB after `--exposure`) and, with `--truth`, the ground truth the undistortion, stereo
//! and accuracy tests are built on: the camera, and per drop its circle fitted to the exact silhouette (in the
//! photo's pixel convention), centre, radius and index.

use super::output::{check_file, same_path, write_all_or_nothing, Coverage, EncodedImage, PendingFile};
use super::progress::Progress;
use crate::camera::Intrinsics;
use crate::drop::DropFrame;
use crate::error::{Error, Result};
use crate::io::{BitDepth, OutputFormat};
use crate::optics::Polarization;
use crate::render::effects::{EffectChoice, EffectReport};
use crate::render::lens::ThinLens;
use crate::render::shaped::silhouette_ellipse;
use crate::render::tiles::touches_image;
use crate::render::RenderConfig;
use crate::scene::{load_scene, DropSource, RenderPlan, Scene, SceneDrop};
use crate::shape::outline_check::predicted_extents;
use clap::Args;
use rayon::prelude::*;
use serde::Serialize;
use std::path::{Path, PathBuf};

/// Render drops in front of an environment from a scene file (see examples/scenes/).
#[derive(Debug, Args)]
#[command(args_override_self = true)]
pub struct RenderArgs {
    /// The scene file (TOML).
    pub scene: PathBuf,

    /// The image: .exr (linear float RGBA), .png (16-bit sRGB) or .tif (16-bit sRGB). Missing parent folders
    /// are created (and removed again if the run fails).
    #[arg(short, long, value_name = "PATH")]
    pub out: PathBuf,

    /// Ground truth JSON: the camera and each drop's circle, centre, radius and index.
    #[arg(long, value_name = "PATH")]
    pub truth: Option<PathBuf>,

    /// Depth image (.exr): R the z (mm) of the first surface each pixel's central ray meets, G the z of the
    /// scene point it shows (through a drop: where the exact refracted ray meets a plane), B 1 + the drop's
    /// index in the truth file; 0 means at infinity or none.
    #[arg(long, value_name = "PATH")]
    pub depth: Option<PathBuf>,

    /// Scale applied before sRGB encoding (.png, .tif); .exr keeps the radiance as rendered. The effect
    /// estimates are in code values at this exposure.
    #[arg(long, value_name = "E", default_value = "1", allow_hyphen_values = true, value_parser = super::args::positive)]
    pub exposure: f64,

    /// PNG compression of the .png image: fast (fdeflate, the Paeth filter), default (zlib 6, adaptive
    /// filters) or best (zlib 9, adaptive filters); the pixels are the same, only size and time differ.
    #[arg(long, value_name = "LEVEL", value_enum, default_value_t = crate::io::Compression::Fast)]
    pub compression: crate::io::Compression,

    /// Worker threads, 1 to 256 [default: all cores]; the image is the same for any number.
    #[arg(long, value_name = "N", value_parser = super::args::threads)]
    pub threads: Option<usize>,
}

/// The files a render writes, each with the flag that names it.
fn outputs(args: &RenderArgs) -> Vec<(&'static str, &Path)> {
    let mut files = vec![("--out", args.out.as_path())];
    files.extend(args.truth.as_deref().map(|p| ("--truth", p)));
    files.extend(args.depth.as_deref().map(|p| ("--depth", p)));
    files
}

/// The output paths, checked before anything is rendered: formats by extension, all distinct.
fn validate(args: &RenderArgs) -> Result<OutputFormat> {
    let format = OutputFormat::from_path(&args.out)?;
    if let Some(depth) = &args.depth {
        if !matches!(OutputFormat::from_path(depth), Ok(OutputFormat::Exr)) {
            return Err(Error::invalid("--depth", depth.display(), "must be an .exr file (depth is linear float)"));
        }
    }
    let outputs = outputs(args);
    for (i, &(flag, a)) in outputs.iter().enumerate() {
        if same_path(a, &args.scene) {
            return Err(Error::invalid(flag, a.display(), "would overwrite the scene file"));
        }
        if let Some((other, _)) = outputs[..i].iter().find(|(_, b)| same_path(a, b)) {
            return Err(Error::invalid(flag, a.display(), format!("is also the {other} output")));
        }
        check_file(flag, a)?;
    }
    Ok(format)
}

/// No output may be a file the scene reads (its background, maps, plane images, profiles): checked once the
/// scene is loaded, before anything is rendered or written.
fn check_not_read(args: &RenderArgs, scene: &Scene) -> Result<()> {
    for (flag, out) in outputs(args) {
        if let Some(input) = scene.inputs.iter().find(|input| same_path(out, input)) {
            return Err(Error::invalid(
                flag,
                out.display(),
                format!("would overwrite '{}', which the scene reads", input.display()),
            ));
        }
    }
    Ok(())
}

/// Runs the command; writes everything or nothing.
pub fn run(args: &RenderArgs) -> Result<()> {
    let format = validate(args)?;
    let exposure = args.exposure as f32;
    let scene = load_scene(&args.scene)?;
    check_not_read(args, &scene)?;
    let RenderPlan { config, report, .. } = scene.plan(args.exposure);
    let progress = Progress::new(u64::from(config.height), "rows");
    let rendered = scene.render_with_progress(&config, &progress.callback());
    drop(progress);
    let mut image = rendered.image;
    if format != OutputFormat::Exr {
        for p in &mut image.pixels {
            p[..3].iter_mut().for_each(|c| *c *= exposure);
        }
    }
    let main = EncodedImage::encode_with(&image, &args.out, format, BitDepth::Sixteen, args.compression)?;
    let depth = match &args.depth {
        Some(path) => Some(EncodedImage::encode(&rendered.depth, path, OutputFormat::Exr, BitDepth::Sixteen)?),
        None => None,
    };
    let mut files = vec![main.file.clone()];
    files.extend(depth.iter().map(|d| d.file.clone()));
    if let Some(path) = &args.truth {
        let written_exposure = if format == OutputFormat::Exr { 1.0 } else { exposure };
        files.push(PendingFile::json(path, &truth(args, &scene, &config, &report, written_exposure, main.coverage))?);
    }
    write_all_or_nothing(&files)?;
    print_summary(args, &scene, &config, &report, &main, depth.as_ref());
    Ok(())
}

/// What was rendered and written, and the effects report.
fn print_summary(
    args: &RenderArgs,
    scene: &Scene,
    config: &RenderConfig,
    report: &[EffectReport],
    main: &EncodedImage,
    depth: Option<&EncodedImage>,
) {
    let n = config.samples_per_axis;
    eprintln!(
        "rendered {} ({}x{}, {} drop{}, {} sample{} per pixel): {}",
        args.out.display(),
        scene.width,
        scene.height,
        scene.drops.len(),
        if scene.drops.len() == 1 { "" } else { "s" },
        n * n,
        if n == 1 { "" } else { "s" },
        main.coverage.describe(),
    );
    if let Some(d) = depth {
        eprintln!("{}", d.wrote_line());
    }
    if let Some(t) = &args.truth {
        eprintln!("wrote {}", t.display());
    }
    let mode = match &scene.effects {
        EffectChoice::Auto { threshold } => format!("auto, threshold {threshold} code values"),
        EffectChoice::List(_) => "as listed".to_owned(),
    };
    eprintln!("effects ({mode}; estimates in 8-bit code values at exposure {}):", args.exposure);
    for r in report {
        let mark = if r.simulated { "simulated" } else { "skipped  " };
        let detail = if r.detail.is_empty() { String::new() } else { format!(" [{}]", r.detail) };
        eprintln!("  {:<13} {mark} estimate {:>10.3}: {}{detail}", r.effect.name(), r.estimate, r.reason);
    }
}

/// The ground truth file (`--truth`): what a test needs to check an undistortion or a reconstruction.
#[derive(Debug, Serialize)]
pub struct Truth {
    /// The scene file, as given.
    pub scene: String,
    /// The image written, as given.
    pub image: String,
    /// The depth image written, if any.
    pub depth: Option<String>,
    /// The image's alpha as written (the share with alpha > 0 and with alpha = 1).
    pub coverage: Coverage,
    /// The camera.
    pub camera: TruthCamera,
    /// Every drop, in the order of the depth image's drop index.
    pub drops: Vec<TruthDrop>,
    /// The textured planes.
    pub planes: Vec<TruthPlane>,
    /// Each effect: simulated or not, its estimate and why.
    pub effects: Vec<EffectReport>,
    /// How the image was rendered.
    pub render: TruthRender,
}

/// The camera of a render.
#[derive(Debug, Serialize)]
pub struct TruthCamera {
    /// Image width, pixels.
    pub width: u32,
    /// Image height, pixels.
    pub height: u32,
    /// fx, fy, cx, cy.
    pub intrinsics: Intrinsics,
    /// Exposure time, seconds (0: no motion blur).
    pub exposure_s: f64,
    /// The thin lens, when the camera defocuses.
    pub lens: Option<ThinLens>,
}

/// One drop of a render.
#[derive(Debug, Serialize)]
pub struct TruthDrop {
    /// Whether any pixel of the render can see the drop (`render::tiles::touches_image`: its image over the
    /// exposure, through the lens, meets the frame). A drop out of view has no circle, place circle or ellipse.
    pub in_view: bool,
    /// The circle fitted to the exact silhouette, [x, y, r] in photo pixels (null when not seen).
    pub circle: Option<[f64; 3]>,
    /// What `--center/--radius` take for this drop, [x, y, r] in photo pixels: a sphere's `circle`; a shaped
    /// drop's the middle of its predicted outline along the axis and the outline's largest half-width across
    /// it, which `shape::place` inverts (null when not seen). Like `circle`, at any size: a radius under
    /// `--radius`'s 2-px minimum is reported as it is.
    pub place_circle: Option<[f64; 3]>,
    /// Centre at mid-exposure, camera frame, mm.
    pub center_mm: [f64; 3],
    /// Radius, mm.
    pub radius_mm: f64,
    /// Index of refraction at 589 nm.
    pub ior: f64,
    /// Velocity, m/s, camera frame.
    pub velocity_m_s: [f64; 3],
    /// Whether its index varies with wavelength in the render.
    pub dispersion: bool,
    /// `drop[K]` for the scene's K-th listed drop, `rain` for a generated one (in view or not).
    pub source: String,
    /// The drop's shape (`sphere`, or its profile's name, e.g. `raindrop:4`; a rain drop out of view: the
    /// shape it would take, not built); a shaped drop's centre is its volume centroid and its radius the
    /// equal-volume radius.
    pub shape: String,
    /// A shaped drop's unit symmetry axis, camera frame (null for a sphere).
    pub axis: Option<[f64; 3]>,
    /// A shaped drop's outline: the ellipse fitted to its predicted silhouette (null for a sphere or unseen).
    pub ellipse: Option<crate::detect::EllipseAxes>,
}

/// One textured plane of a render.
#[derive(Debug, Serialize)]
pub struct TruthPlane {
    /// Centre, camera frame, mm.
    pub center_mm: [f64; 3],
    /// Unit normal of the front face.
    pub normal: [f64; 3],
    /// Unit vector along the picture's up.
    pub up: [f64; 3],
    /// Width and height, mm.
    pub size_mm: [f64; 2],
}

/// How a render was made.
#[derive(Debug, Serialize)]
pub struct TruthRender {
    /// Samples per pixel.
    pub samples_per_pixel: u32,
    /// The random seed.
    pub seed: u64,
    /// The light paths simulated, by name (`refraction`, `specular`, `internal_K`).
    pub paths: Vec<String>,
    /// How polarization was treated.
    pub polarization: Polarization,
    /// The wavelengths sampled, nm.
    pub wavelengths: Vec<f64>,
    /// Whether the thin lens defocused.
    pub defocus: bool,
    /// Whether the exposure time blurred motion.
    pub motion_blur: bool,
    /// The exposure the written values are at (1 for .exr).
    pub exposure: f32,
}

/// The truth file of the render `args` asked for ([`scene_truth`] with its file names).
fn truth(
    args: &RenderArgs,
    scene: &Scene,
    config: &RenderConfig,
    report: &[EffectReport],
    exposure: f32,
    coverage: Coverage,
) -> Truth {
    let files = TruthFiles {
        scene: args.scene.display().to_string(),
        image: args.out.display().to_string(),
        depth: args.depth.as_ref().map(|d| d.display().to_string()),
    };
    scene_truth(files, scene, config, report, exposure, coverage)
}

/// The files a truth names: the scene file, the image and the depth image written.
#[derive(Debug)]
pub struct TruthFiles {
    /// The scene file, as given.
    pub scene: String,
    /// The image written, as given.
    pub image: String,
    /// The depth image written, if any.
    pub depth: Option<String>,
}

/// The ground truth of `scene` rendered with `config` (also Python's `render`): camera, drops (whether in
/// view; circle fitted to the exact silhouette, centre, radius, index, motion), planes, the image's alpha
/// coverage, and what was simulated and why. The drops' outlines are found in parallel, only for drops in
/// view.
pub fn scene_truth(
    files: TruthFiles,
    scene: &Scene,
    config: &RenderConfig,
    report: &[EffectReport],
    exposure: f32,
    coverage: Coverage,
) -> Truth {
    let drops = scene.drops.par_iter().map(truth_drop(scene, config)).collect();
    let planes = scene
        .world
        .planes
        .iter()
        .map(|p| TruthPlane {
            center_mm: p.center.to_array(),
            normal: p.normal.to_array(),
            up: p.up.to_array(),
            size_mm: p.size,
        })
        .collect();
    Truth {
        scene: files.scene,
        image: files.image,
        depth: files.depth,
        coverage,
        camera: TruthCamera {
            width: scene.width,
            height: scene.height,
            intrinsics: scene.camera,
            exposure_s: scene.exposure_s,
            lens: scene.lens,
        },
        drops,
        planes,
        effects: report.to_vec(),
        render: TruthRender {
            samples_per_pixel: config.samples_per_axis * config.samples_per_axis,
            seed: config.seed,
            paths: paths(config),
            polarization: config.polarization,
            wavelengths: config.wavelengths.iter().map(|w| w.wavelength_nm).collect(),
            defocus: config.lens.is_some(),
            motion_blur: config.exposure_s > 0.0,
            exposure,
        },
    }
}

/// One drop's truth in a render with `config`.
fn truth_drop<'a>(scene: &'a Scene, config: &'a RenderConfig) -> impl Fn(&SceneDrop) -> TruthDrop + Sync + 'a {
    |d| {
        let s = d.drop.spec.sphere;
        let in_view = touches_image(config, &d.drop);
        let shaped = d.drop.shaped_at(0.0).filter(|_| in_view);
        let ellipse = shaped.as_ref().and_then(|shaped| silhouette_ellipse(&scene.camera, shaped));
        // A shaped drop's circle: the ellipse's mean circle (the equal-volume sphere's when it has none).
        let circle = match ellipse.map(|e| e.mean_circle()) {
            Some((c, r)) => Some([c.x, c.y, r]),
            None if !in_view => None,
            None => DropFrame::from_sphere(s.center, s.radius)
                .ok()
                .and_then(|f| f.silhouette_circle(&scene.camera))
                .map(|c| [c.center.x, c.center.y, c.radius_px]),
        };
        // What --center/--radius take: a sphere's circle; a shaped drop's outline middle and half-width, at
        // any size, as a sphere's (not through `DropCircle`, which refuses radii under 2 px: every rain drop
        // in view at 320 × 180 was null).
        let place_circle = match &shaped {
            Some(shaped) => predicted_extents(shaped, &scene.camera)
                .map(|e| [e.middle.x, e.middle.y, e.half_across])
                .filter(|c| c.iter().all(|v| v.is_finite()) && c[2] > 0.0),
            None => circle,
        };
        TruthDrop {
            in_view,
            circle,
            place_circle,
            center_mm: s.center.to_array(),
            radius_mm: s.radius,
            ior: d.drop.spec.ior,
            velocity_m_s: (d.drop.velocity_mm_s * 1e-3).to_array(),
            dispersion: d.drop.disperses,
            source: match d.source {
                DropSource::Listed(k) => format!("drop[{k}]"),
                DropSource::Rain | DropSource::RainOutOfView => "rain".to_owned(),
            },
            shape: d.shape_name(),
            axis: d.shape_axis().map(|a| a.to_array()),
            ellipse: ellipse.map(|e| e.report()),
        }
    }
}

/// The light paths a render simulates, by name.
fn paths(config: &RenderConfig) -> Vec<String> {
    let mut p = Vec::new();
    if config.refraction {
        p.push("refraction".to_owned());
    }
    if config.specular {
        p.push("specular".into());
    }
    p.extend((1..=config.max_internal).map(|k| format!("internal_{k}")));
    p
}
