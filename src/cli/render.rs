//! `drop-undistort render SCENE.toml -o out.exr [--truth truth.json]`: forward simulation of a scene file.
//!
//! Renders the scene's drops in front of its environment with the exact tracer, writes the image (.exr linear
//! float; .png/.tif sRGB after `--exposure`) and, with `--truth`, the ground truth the undistortion, stereo
//! and accuracy tests are built on: the camera, and per drop its circle fitted to the exact silhouette (in the
//! photo's pixel convention), centre, radius and index.

use crate::drop::DropFrame;
use crate::error::{Error, Result};
use crate::io::{encode_image_bytes, write_file_atomically, BitDepth, OutputFormat};
use crate::render::{render_drops, visible_samples, RenderConfig};
use crate::scene::load_scene;
use clap::Parser;
use std::path::PathBuf;

/// Render drops in front of an environment from a scene file (see examples/scenes/).
#[derive(Debug, Parser)]
#[command(name = "drop-undistort render", version, args_override_self = true)]
pub struct RenderArgs {
    /// The scene file (TOML).
    pub scene: PathBuf,

    /// The image: .exr (linear float RGBA), .png (16-bit sRGB) or .tif (16-bit sRGB).
    #[arg(short, long, value_name = "PATH")]
    pub out: PathBuf,

    /// Ground truth JSON: the camera and each drop's circle, centre, radius and index.
    #[arg(long, value_name = "PATH")]
    pub truth: Option<PathBuf>,

    /// Scale applied before sRGB encoding (.png, .tif); .exr keeps the radiance as rendered.
    #[arg(long, value_name = "E", default_value = "1", allow_hyphen_values = true)]
    pub exposure: String,

    /// Worker threads [default: all cores]; the image is the same for any number.
    #[arg(long, value_name = "N")]
    pub threads: Option<usize>,
}

/// Runs the command; writes everything or nothing.
pub fn run(args: &RenderArgs) -> Result<()> {
    let exposure = args.exposure.trim().parse::<f32>().ok().filter(|e| e.is_finite() && *e > 0.0);
    let exposure = exposure.ok_or_else(|| Error::invalid("--exposure", &args.exposure, "must be a positive number"))?;
    let format = OutputFormat::from_path(&args.out)?;
    if args.out == args.scene || args.truth.as_ref().is_some_and(|t| *t == args.out || *t == args.scene) {
        return Err(Error::invalid(
            "--out/--truth",
            args.out.display(),
            "must differ from each other and from the scene",
        ));
    }
    let scene = load_scene(&args.scene)?;
    let n = (f64::from(scene.samples).sqrt().ceil() as u32).max(1);
    let config = RenderConfig {
        samples_per_axis: n,
        specular: scene.specular,
        max_internal: scene.max_internal,
        wavelengths: if scene.dispersion { visible_samples(8) } else { Vec::new() },
        ..RenderConfig::new(scene.camera, scene.width, scene.height)
    };
    let specs: Vec<_> = scene.drops.iter().map(|d| d.spec).collect();
    let mut image = render_drops(&config, &specs, &scene.environment);
    if format != OutputFormat::Exr {
        for p in &mut image.pixels {
            p[..3].iter_mut().for_each(|c| *c *= exposure);
        }
    }
    let bytes = encode_image_bytes(&image, format, BitDepth::Sixteen)?;
    let truth = args.truth.as_ref().map(|path| {
        let drops: Vec<_> = specs
            .iter()
            .map(|d| {
                let circle = DropFrame::from_sphere(d.sphere.center, d.sphere.radius)
                    .ok()
                    .and_then(|f| f.silhouette_circle(&scene.camera))
                    .map(|c| [c.center.x, c.center.y, c.radius_px]);
                serde_json::json!({
                    "circle": circle,
                    "center_mm": d.sphere.center.to_array(),
                    "radius_mm": d.sphere.radius,
                    "ior": d.ior,
                })
            })
            .collect();
        let json = serde_json::json!({
            "scene": args.scene.display().to_string(),
            "image": args.out.display().to_string(),
            "camera": { "width": scene.width, "height": scene.height, "intrinsics": scene.camera },
            "drops": drops,
            "render": {
                "samples_per_pixel": n * n,
                "paths": paths(&config),
                "polarization": "exact",
                "wavelengths": config.wavelengths.iter().map(|w| w.wavelength_nm).collect::<Vec<_>>(),
                "exposure": if format == OutputFormat::Exr { 1.0 } else { exposure },
            },
        });
        (path.clone(), serde_json::to_string_pretty(&json).unwrap_or_default() + "\n")
    });
    write_file_atomically(&args.out, &bytes)?;
    if let Some((path, text)) = truth {
        if let Err(e) = write_file_atomically(&path, text.as_bytes()) {
            let _ = std::fs::remove_file(&args.out);
            return Err(e);
        }
    }
    eprintln!(
        "rendered {} ({}x{}, {} drops, {} samples per pixel, paths: {})",
        args.out.display(),
        scene.width,
        scene.height,
        specs.len(),
        n * n,
        paths(&config).join(", ")
    );
    Ok(())
}

/// The light paths a render simulates, by name.
fn paths(config: &RenderConfig) -> Vec<String> {
    let mut p = vec!["refraction".to_owned()];
    if config.specular {
        p.push("specular".into());
    }
    p.extend((1..=config.max_internal).map(|k| format!("internal_{k}")));
    p
}
