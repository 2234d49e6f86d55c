//! `drop-undistort render SCENE.toml -o out.exr [--truth truth.json]`: forward simulation of a scene file.
//!
//! Renders the scene's drops in front of its environment with the exact tracer, writes the image (.exr linear
//! float; .png/.tif sRGB after `--exposure`) and, with `--truth`, the ground truth the undistortion, stereo
//! and accuracy tests are built on: the camera, and per drop its circle fitted to the exact silhouette (in the
//! photo's pixel convention), centre, radius and index.

use crate::drop::DropFrame;
use crate::error::{Error, Result};
use crate::io::{encode_image_bytes, write_file_atomically, BitDepth, OutputFormat};
use crate::render::effects::{EffectChoice, EffectReport};
use crate::render::RenderConfig;
use crate::scene::{load_scene, DropSource, RenderPlan, Scene};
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

    /// Depth image (.exr): R the z (mm) of the first surface each pixel's central ray meets, G the z of the
    /// scene point it shows (through a drop: where the exact refracted ray meets a plane), B 1 + the drop's
    /// index in the truth file; 0 means at infinity or none.
    #[arg(long, value_name = "PATH")]
    pub depth: Option<PathBuf>,

    /// Scale applied before sRGB encoding (.png, .tif); .exr keeps the radiance as rendered. The effect
    /// estimates are in code values at this exposure.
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
    if let Some(depth) = &args.depth {
        if OutputFormat::from_path(depth)? != OutputFormat::Exr {
            return Err(Error::invalid("--depth", depth.display(), "must be an .exr file (depth is linear float)"));
        }
    }
    let outputs: Vec<&PathBuf> = std::iter::once(&args.out).chain(&args.truth).chain(&args.depth).collect();
    for (i, a) in outputs.iter().enumerate() {
        if **a == args.scene || outputs[..i].contains(a) {
            return Err(Error::invalid(
                "--out/--truth/--depth",
                a.display(),
                "must differ from each other and from the scene",
            ));
        }
    }
    let scene = load_scene(&args.scene)?;
    let RenderPlan { config, report, .. } = scene.plan(f64::from(exposure));
    let n = config.samples_per_axis;
    let rendered = scene.render(&config);
    let mut image = rendered.image;
    if format != OutputFormat::Exr {
        for p in &mut image.pixels {
            p[..3].iter_mut().for_each(|c| *c *= exposure);
        }
    }
    let bytes = encode_image_bytes(&image, format, BitDepth::Sixteen)?;
    let depth = match &args.depth {
        Some(path) => Some((path, encode_image_bytes(&rendered.depth, OutputFormat::Exr, BitDepth::Sixteen)?)),
        None => None,
    };
    let truth = args.truth.as_ref().map(|path| {
        let json = truth_json(args, &scene, &config, &report, if format == OutputFormat::Exr { 1.0 } else { exposure });
        (path.clone(), serde_json::to_string_pretty(&json).unwrap_or_default() + "\n")
    });
    let mut written: Vec<PathBuf> = Vec::new();
    let mut write = |path: &PathBuf, bytes: &[u8]| -> Result<()> {
        if let Err(e) = write_file_atomically(path, bytes) {
            for w in &written {
                let _ = std::fs::remove_file(w);
            }
            return Err(e);
        }
        written.push(path.clone());
        Ok(())
    };
    write(&args.out, &bytes)?;
    if let Some((path, bytes)) = &depth {
        write(path, bytes)?;
    }
    if let Some((path, text)) = &truth {
        write(path, text.as_bytes())?;
    }
    eprintln!(
        "rendered {} ({}x{}, {} drops, {} samples per pixel)",
        args.out.display(),
        scene.width,
        scene.height,
        scene.drops.len(),
        n * n,
    );
    let mode = match &scene.effects {
        EffectChoice::Auto { threshold } => format!("auto, threshold {threshold} code values"),
        EffectChoice::List(_) => "as listed".to_owned(),
    };
    eprintln!("effects ({mode}; estimates in 8-bit code values at exposure {exposure}):");
    for r in &report {
        let mark = if r.simulated { "simulated" } else { "skipped  " };
        let detail = if r.detail.is_empty() { String::new() } else { format!(" [{}]", r.detail) };
        eprintln!("  {:<13} {mark} estimate {:>10.3}: {}{detail}", r.effect.name(), r.estimate, r.reason);
    }
    Ok(())
}

/// The ground truth: camera, drops (circle fitted to the exact silhouette, centre, radius, index, motion),
/// planes, and what was simulated and why.
fn truth_json(
    args: &RenderArgs,
    scene: &Scene,
    config: &RenderConfig,
    report: &[EffectReport],
    exposure: f32,
) -> serde_json::Value {
    let drops: Vec<_> = scene
        .drops
        .iter()
        .map(|d| {
            let s = d.drop.spec.sphere;
            let circle = DropFrame::from_sphere(s.center, s.radius)
                .ok()
                .and_then(|f| f.silhouette_circle(&scene.camera))
                .map(|c| [c.center.x, c.center.y, c.radius_px]);
            serde_json::json!({
                "circle": circle,
                "center_mm": s.center.to_array(),
                "radius_mm": s.radius,
                "ior": d.drop.spec.ior,
                "velocity_m_s": (d.drop.velocity_mm_s * 1e-3).to_array(),
                "dispersion": d.drop.disperses,
                "source": match d.source { DropSource::Listed(k) => format!("drop[{k}]"), DropSource::Rain => "rain".to_owned() },
            })
        })
        .collect();
    let planes: Vec<_> = scene
        .world
        .planes
        .iter()
        .map(|p| {
            serde_json::json!({
                "center_mm": p.center.to_array(),
                "normal": p.normal.to_array(),
                "up": p.up.to_array(),
                "size_mm": p.size,
            })
        })
        .collect();
    serde_json::json!({
        "scene": args.scene.display().to_string(),
        "image": args.out.display().to_string(),
        "depth": args.depth.as_ref().map(|d| d.display().to_string()),
        "camera": {
            "width": scene.width,
            "height": scene.height,
            "intrinsics": scene.camera,
            "exposure_s": scene.exposure_s,
            "lens": scene.lens,
        },
        "drops": drops,
        "planes": planes,
        "effects": report,
        "render": {
            "samples_per_pixel": config.samples_per_axis * config.samples_per_axis,
            "seed": config.seed,
            "paths": paths(config),
            "polarization": config.polarization,
            "wavelengths": config.wavelengths.iter().map(|w| w.wavelength_nm).collect::<Vec<_>>(),
            "defocus": config.lens.is_some(),
            "motion_blur": config.exposure_s > 0.0,
            "exposure": exposure,
        },
    })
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
