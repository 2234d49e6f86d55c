//! The scene file format and its validation.
//!
//! Supported so far: `[camera]`, `[environment]` (an equirectangular map or a constant radiance), any number
//! of `[[drop]]` and `[[light]]` (suns: bright discs at infinity), and `[render]` with the paths to simulate.
//! The other tables of the format (planes, rain, defocus, motion blur) are refused by name until the renderer
//! simulates them.

use crate::camera::Intrinsics;
use crate::error::{Error, Result};
use crate::io::decode_image;
use crate::optics::{Material, Sphere};
use crate::render::{DropSpec, EnvironmentMap, SunLight};
use glam::{DVec2, DVec3};
use serde::Deserialize;
use std::path::{Path, PathBuf};
use toml::Spanned;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SceneFile {
    camera: Spanned<CameraTable>,
    environment: Option<Spanned<EnvironmentTable>>,
    #[serde(default, rename = "drop")]
    drops: Vec<Spanned<DropTable>>,
    #[serde(default, rename = "light")]
    lights: Vec<Spanned<LightTable>>,
    render: Option<RenderTable>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct LightTable {
    direction: [f64; 3],
    angular_radius_deg: f64,
    radiance: [f32; 3],
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct CameraTable {
    width: Spanned<u32>,
    height: Spanned<u32>,
    focal_px: Option<Spanned<f64>>,
    hfov_deg: Option<Spanned<f64>>,
    principal: Option<[f64; 2]>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct EnvironmentTable {
    map: Option<Spanned<String>>,
    radiance: Option<[f32; 3]>,
    #[serde(default)]
    yaw_deg: f64,
    scale: Option<f32>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct DropTable {
    center_mm: Spanned<[f64; 3]>,
    radius_mm: Spanned<f64>,
    ior: Option<Spanned<f64>>,
    material: Option<Spanned<String>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RenderTable {
    samples: Option<Spanned<u32>>,
    max_internal: Option<Spanned<u32>>,
    specular: Option<bool>,
    dispersion: Option<bool>,
}

/// One drop of a scene.
#[derive(Clone, Debug)]
pub struct SceneDrop {
    /// The sphere and its index.
    pub spec: DropSpec,
}

/// A validated scene.
#[derive(Clone, Debug)]
pub struct Scene {
    /// The camera.
    pub camera: Intrinsics,
    /// Image width, pixels.
    pub width: u32,
    /// Image height, pixels.
    pub height: u32,
    /// What surrounds everything, at infinity.
    pub environment: EnvironmentMap,
    /// The drops.
    pub drops: Vec<SceneDrop>,
    /// Samples per pixel (a square number of stratified samples is used: the next one up).
    pub samples: u32,
    /// Internal reflections simulated, N = 1..=max_internal.
    pub max_internal: u32,
    /// Whether the front-surface reflection is simulated.
    pub specular: bool,
    /// Whether rays are traced per wavelength (8 across the visible band) with the drops' dispersion.
    pub dispersion: bool,
}

/// Reads and validates the scene file at `path`; relative map paths are relative to its folder.
pub fn load_scene(path: &Path) -> Result<Scene> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::Scene {
        location: path.display().to_string(),
        key: String::new(),
        message: format!("cannot be read: {e}"),
    })?;
    parse_scene(&text, path)
}

/// Parses and validates scene text; `path` names it in errors and anchors relative map paths.
pub fn parse_scene(text: &str, path: &Path) -> Result<Scene> {
    let at = |span: std::ops::Range<usize>, key: &str, message: String| {
        let (line, col) = line_col(text, span.start);
        Error::Scene { location: format!("{}:{line}:{col}", path.display()), key: key.to_owned(), message }
    };
    let file: SceneFile = toml::from_str(text).map_err(|e| {
        let span = e.span().unwrap_or(0..0);
        at(span, "", e.message().trim().to_owned())
    })?;
    let positive = |v: &Spanned<f64>, key: &str| -> Result<f64> {
        let x = *v.get_ref();
        if x.is_finite() && x > 0.0 {
            Ok(x)
        } else {
            Err(at(v.span(), key, format!("must be a positive number (got {x})")))
        }
    };

    // Camera.
    let cam = file.camera.get_ref();
    let (width, height) = (*cam.width.get_ref(), *cam.height.get_ref());
    for (v, key) in [(&cam.width, "camera.width"), (&cam.height, "camera.height")] {
        if !(1..=16384).contains(v.get_ref()) {
            return Err(at(v.span(), key, format!("must be from 1 to 16384 px (got {})", v.get_ref())));
        }
    }
    let principal = cam.principal.map(|p| DVec2::new(p[0], p[1]));
    let camera = match (&cam.focal_px, &cam.hfov_deg) {
        (Some(f), None) => Intrinsics::from_focal_px(positive(f, "camera.focal_px")?, width, height, principal)?,
        (None, Some(h)) => {
            let deg = positive(h, "camera.hfov_deg")?;
            if deg >= 180.0 {
                return Err(at(h.span(), "camera.hfov_deg", format!("must be below 180 (got {deg})")));
            }
            Intrinsics::from_hfov(deg.to_radians(), width, height, principal)?
        }
        _ => return Err(at(file.camera.span(), "camera", "needs exactly one of focal_px and hfov_deg".into())),
    };

    // Environment.
    let environment = match &file.environment {
        None => EnvironmentMap::Constant([0.0; 3]),
        Some(env) => {
            let e = env.get_ref();
            let scale = e.scale.unwrap_or(1.0);
            match (&e.map, e.radiance) {
                (Some(map), None) => {
                    let map_path = resolve(path, map.get_ref());
                    let decoded =
                        decode_image(&map_path).map_err(|err| at(map.span(), "environment.map", err.to_string()))?;
                    EnvironmentMap::Equirect { map: decoded.image, yaw: e.yaw_deg.to_radians(), scale }
                }
                (None, Some(rgb)) if rgb.iter().all(|v| v.is_finite() && *v >= 0.0) => {
                    EnvironmentMap::Constant(rgb.map(|v| v * scale))
                }
                _ => {
                    return Err(at(
                        env.span(),
                        "environment",
                        "needs exactly one of map and radiance (three non-negative numbers)".into(),
                    ))
                }
            }
        }
    };

    // Suns, added to the environment.
    let mut lights = Vec::new();
    for (k, l) in file.lights.iter().enumerate() {
        let t = l.get_ref();
        let direction = DVec3::from_array(t.direction).try_normalize();
        let ok = direction.is_some()
            && t.angular_radius_deg > 0.0
            && t.angular_radius_deg < 90.0
            && t.radiance.iter().all(|v| v.is_finite() && *v >= 0.0);
        let Some(direction) = direction.filter(|_| ok) else {
            return Err(at(
                l.span(),
                &format!("light[{k}]"),
                "needs a non-zero direction, angular_radius_deg in (0, 90) and a non-negative radiance".into(),
            ));
        };
        lights.push(SunLight { direction, angular_radius: t.angular_radius_deg.to_radians(), radiance: t.radiance });
    }
    let environment = if lights.is_empty() {
        environment
    } else {
        EnvironmentMap::WithLights { base: Box::new(environment), lights }
    };

    // Drops.
    let mut drops = Vec::new();
    for (k, d) in file.drops.iter().enumerate() {
        let t = d.get_ref();
        let key = |field: &str| format!("drop[{k}].{field}");
        let c = *t.center_mm.get_ref();
        if !c.iter().all(|v| v.is_finite()) || c[2] <= 0.0 {
            return Err(at(
                t.center_mm.span(),
                &key("center_mm"),
                "must be finite and in front of the camera (z > 0)".into(),
            ));
        }
        let radius = positive(&t.radius_mm, &key("radius_mm"))?;
        let center = DVec3::from_array(c);
        if center.length() <= radius {
            return Err(at(t.center_mm.span(), &key("center_mm"), "puts the camera inside the drop".into()));
        }
        let ior = match (&t.ior, &t.material) {
            (Some(mu), None) => {
                let v = *mu.get_ref();
                if !(v.is_finite() && v > 1.0) {
                    return Err(at(
                        mu.span(),
                        &key("ior"),
                        format!("must be a finite number greater than 1 (got {v})"),
                    ));
                }
                v
            }
            (None, Some(name)) => Material::from_name(name.get_ref())
                .ok_or_else(|| at(name.span(), &key("material"), "must be water, acrylic or glass".into()))?
                .ior(),
            (None, None) => Material::Water.ior(),
            (Some(mu), Some(_)) => return Err(at(mu.span(), &key("ior"), "give ior or material, not both".into())),
        };
        drops.push(SceneDrop { spec: DropSpec { sphere: Sphere { center, radius }, ior } });
    }

    // Render settings.
    let render = file.render.as_ref();
    let samples = match render.and_then(|r| r.samples.as_ref()) {
        Some(s) if !(1..=4096).contains(s.get_ref()) => {
            return Err(at(s.span(), "render.samples", format!("must be from 1 to 4096 (got {})", s.get_ref())));
        }
        Some(s) => *s.get_ref(),
        None => 16,
    };
    let max_internal = match render.and_then(|r| r.max_internal.as_ref()) {
        Some(m) if *m.get_ref() > 50 => {
            return Err(at(m.span(), "render.max_internal", format!("must be at most 50 (got {})", m.get_ref())));
        }
        Some(m) => *m.get_ref(),
        None => 2,
    };
    let specular = render.and_then(|r| r.specular).unwrap_or(true);
    let dispersion = render.and_then(|r| r.dispersion).unwrap_or(false);
    Ok(Scene { camera, width, height, environment, drops, samples, max_internal, specular, dispersion })
}

/// 1-based line and column of byte `offset` in `text`.
fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let col = before.rfind('\n').map_or(before.chars().count(), |i| before[i + 1..].chars().count()) + 1;
    (line, col)
}

/// `relative` resolved against the folder of the scene file `scene`.
fn resolve(scene: &Path, relative: &str) -> PathBuf {
    let p = Path::new(relative);
    if p.is_absolute() {
        p.to_path_buf()
    } else {
        scene.parent().unwrap_or(Path::new(".")).join(p)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<Scene> {
        parse_scene(text, Path::new("s.toml"))
    }

    const GOOD: &str = "[camera]\nwidth = 64\nheight = 48\nfocal_px = 500.0\n\n[environment]\nradiance = [1.0, 0.5, 0.25]\n\n[[drop]]\ncenter_mm = [0.0, 0.0, 100.0]\nradius_mm = 2.0\n";

    #[test]
    fn a_minimal_scene_parses_with_its_defaults() {
        let s = parse(GOOD).unwrap();
        assert_eq!((s.width, s.height, s.samples, s.max_internal, s.specular), (64, 48, 16, 2, true));
        assert_eq!((s.camera.cx, s.camera.cy), (31.5, 23.5));
        assert_eq!(s.drops.len(), 1);
        assert_eq!(s.drops[0].spec.ior, 1.333);
    }

    #[test]
    fn lights_join_the_environment() {
        let text = GOOD.to_owned()
            + "\n[[light]]\ndirection = [0.0, 0.0, -2.0]\nangular_radius_deg = 0.27\nradiance = [5e4, 5e4, 5e4]\n";
        let s = parse(&text).unwrap();
        assert_eq!(s.environment.radiance(-DVec3::Z)[0], 5e4 + 1.0, "sun plus sky, straight back");
        assert_eq!(s.environment.radiance(DVec3::Z)[0], 1.0);
        let bad = text.replace("angular_radius_deg = 0.27", "angular_radius_deg = 0.0");
        assert!(parse(&bad).unwrap_err().to_string().contains("light[0]"));
    }

    #[test]
    fn errors_name_the_file_line_and_key() {
        let bad = GOOD.replace("radius_mm = 2.0", "radius_mm = -2.0");
        let e = parse(&bad).unwrap_err().to_string();
        assert!(e.starts_with("s.toml:11:13: drop[0].radius_mm"), "{e}");
        let e = parse(&GOOD.replace("focal_px = 500.0", "focal_px = 500.0\nlens = 3")).unwrap_err().to_string();
        assert!(e.contains("s.toml:5:") && e.contains("lens"), "{e}");
        let e = parse(&(GOOD.to_owned() + "\n[[plane]]\nsize_mm = [1.0, 2.0]\n")).unwrap_err().to_string();
        assert!(e.contains("plane"), "not supported yet, by name: {e}");
        let e = parse(&GOOD.replace("radius_mm = 2.0", "radius_mm = 2.0\nior = 0.9")).unwrap_err().to_string();
        assert!(e.contains("drop[0].ior") && e.contains("0.9"), "{e}");
        let e = parse(&GOOD.replace("width = 64", "width = \"wide\"")).unwrap_err().to_string();
        assert!(e.starts_with("s.toml:2:"), "{e}");
        assert!(parse(&GOOD.replace("focal_px = 500.0", "")).unwrap_err().to_string().contains("focal_px"));
    }
}
