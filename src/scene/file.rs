//! The scene file format and its validation.
//!
//! Tables: `[camera]` (size, focal length, principal point, exposure time, thin lens), `[environment]` (an
//! equirectangular map or a constant radiance, at infinity), any number of `[[drop]]`, `[[plane]]` (emissive
//! rectangles at finite distance) and `[[light]]` (suns), `[render]` (samples, seed, effects, internal
//! reflections, the auto threshold), `[rain]` (a volume of Marshall–Palmer drops), and a top-level
//! `background = "photo.png"`. Every error names the file, line, column and key; unknown keys are refused.

use crate::camera::Intrinsics;
use crate::error::{Error, Result};
use crate::image_buf::LinearImage;
use crate::io::decode_image;
use crate::optics::{Material, Sphere};
use crate::render::effects::{Effect, EffectChoice};
use crate::render::rain::{sample_rain, terminal_velocity, RainConfig};
use crate::render::{DropSpec, EnvironmentMap, Plane, PlaneTexture, RenderDrop, SunLight, ThinLens, World};
use glam::{DVec2, DVec3};
use serde::Deserialize;
use std::path::{Path, PathBuf};
use toml::Spanned;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SceneFile {
    background: Option<Spanned<String>>,
    camera: Spanned<CameraTable>,
    environment: Option<Spanned<EnvironmentTable>>,
    #[serde(default, rename = "drop")]
    drops: Vec<Spanned<DropTable>>,
    #[serde(default, rename = "plane")]
    planes: Vec<Spanned<PlaneTable>>,
    #[serde(default, rename = "light")]
    lights: Vec<Spanned<LightTable>>,
    render: Option<RenderTable>,
    rain: Option<Spanned<RainTable>>,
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
    exposure_s: Option<Spanned<f64>>,
    f_number: Option<Spanned<f64>>,
    focus_mm: Option<Spanned<f64>>,
    sensor_width_mm: Option<Spanned<f64>>,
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
    #[serde(default)]
    dispersion: bool,
    velocity_m_s: Option<Spanned<[f64; 3]>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct PlaneTable {
    center_mm: [f64; 3],
    normal: [f64; 3],
    up: [f64; 3],
    size_mm: [f64; 2],
    image: Option<Spanned<String>>,
    radiance: Option<[f32; 3]>,
    scale: Option<f32>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RenderTable {
    samples: Option<Spanned<u32>>,
    seed: Option<u64>,
    effects: Option<Spanned<EffectsValue>>,
    max_internal: Option<Spanned<u32>>,
    auto_threshold: Option<Spanned<f64>>,
}

#[derive(Deserialize)]
#[serde(untagged)]
enum EffectsValue {
    Word(String),
    List(Vec<String>),
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RainTable {
    rate_mm_h: f64,
    region_mm: [[f64; 3]; 2],
    min_radius_mm: Option<f64>,
    max_radius_mm: Option<f64>,
    max_drops: Option<usize>,
}

/// Where a drop of a scene comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DropSource {
    /// The k-th `[[drop]]` table.
    Listed(usize),
    /// Sampled from the `[rain]` volume.
    Rain,
}

/// One drop of a scene.
#[derive(Clone, Debug)]
pub struct SceneDrop {
    /// The sphere at mid-exposure, its index, velocity and dispersion.
    pub drop: RenderDrop,
    /// Its table, or the rain.
    pub source: DropSource,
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
    /// Exposure time, s (0: an instant).
    pub exposure_s: f64,
    /// The thin lens, when the camera has an f-number and a focus distance.
    pub lens: Option<ThinLens>,
    /// Planes, and the environment (with its suns) at infinity.
    pub world: World,
    /// The photo the camera sees around the drops, linear, the size of the image.
    pub background: Option<LinearImage>,
    /// The drops: the listed ones, then the rain's.
    pub drops: Vec<SceneDrop>,
    /// Samples per pixel (a square number of stratified samples is used: the next one up).
    pub samples: u32,
    /// Seed of the per-pixel aperture and time samples and of the rain.
    pub seed: u64,
    /// Internal reflections that may be simulated, N = 1..=max_internal.
    pub max_internal: u32,
    /// How the effects are chosen.
    pub effects: EffectChoice,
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
    let non_negative = |v: &Option<Spanned<f64>>, key: &str| -> Result<f64> {
        match v {
            None => Ok(0.0),
            Some(v) if v.get_ref().is_finite() && *v.get_ref() >= 0.0 => Ok(*v.get_ref()),
            Some(v) => Err(at(v.span(), key, format!("must be a finite number ≥ 0 (got {})", v.get_ref()))),
        }
    };
    let exposure_s = non_negative(&cam.exposure_s, "camera.exposure_s")?;
    let f_number = non_negative(&cam.f_number, "camera.f_number")?;
    let focus_mm = non_negative(&cam.focus_mm, "camera.focus_mm")?;
    let sensor_width_mm = match &cam.sensor_width_mm {
        Some(v) => positive(v, "camera.sensor_width_mm")?,
        None => 36.0,
    };
    let lens = match (f_number > 0.0, focus_mm > 0.0) {
        (false, false) => None,
        (true, true) => ThinLens::new(camera.fx * sensor_width_mm / f64::from(width), f_number, focus_mm),
        _ => {
            return Err(at(
                file.camera.span(),
                "camera.f_number",
                "defocus needs both f_number and focus_mm (> 0), or neither".into(),
            ))
        }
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
    let mut drops: Vec<SceneDrop> = Vec::new();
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
        let velocity_m_s = match &t.velocity_m_s {
            Some(v) if v.get_ref().iter().all(|c| c.is_finite()) => DVec3::from_array(*v.get_ref()),
            Some(v) => return Err(at(v.span(), &key("velocity_m_s"), "must be three finite numbers (m/s)".into())),
            None => DVec3::new(0.0, terminal_velocity(radius * 1e-3), 0.0),
        };
        let drop = RenderDrop {
            spec: DropSpec { sphere: Sphere { center, radius }, ior },
            velocity_mm_s: velocity_m_s * 1e3,
            disperses: t.dispersion,
        };
        drops.push(SceneDrop { drop, source: DropSource::Listed(k) });
    }

    // Planes.
    let mut planes = Vec::new();
    for (k, p) in file.planes.iter().enumerate() {
        let t = p.get_ref();
        let key = format!("plane[{k}]");
        let scale = t.scale.unwrap_or(1.0);
        if !(scale.is_finite() && scale >= 0.0) {
            return Err(at(p.span(), &format!("{key}.scale"), format!("must be a finite number ≥ 0 (got {scale})")));
        }
        let texture = match (&t.image, t.radiance) {
            (Some(image), None) => {
                let image_path = resolve(path, image.get_ref());
                let decoded = decode_image(&image_path)
                    .map_err(|err| at(image.span(), &format!("{key}.image"), err.to_string()))?;
                PlaneTexture::Image { image: decoded.image, scale }
            }
            (None, Some(rgb)) if rgb.iter().all(|v| v.is_finite() && *v >= 0.0) => {
                PlaneTexture::Constant(rgb.map(|v| v * scale))
            }
            _ => {
                return Err(at(
                    p.span(),
                    &key,
                    "needs exactly one of image and radiance (three non-negative numbers)".into(),
                ))
            }
        };
        let plane = Plane::new(
            DVec3::from_array(t.center_mm),
            DVec3::from_array(t.normal),
            DVec3::from_array(t.up),
            t.size_mm,
            texture,
        )
        .ok_or_else(|| {
            at(
                p.span(),
                &key,
                "needs a finite centre, a non-zero normal, an up not parallel to it and a positive size".into(),
            )
        })?;
        planes.push(plane);
    }
    let world = World { environment, planes };

    // The photo around the drops.
    let background = match &file.background {
        None => None,
        Some(name) => {
            let decoded = decode_image(&resolve(path, name.get_ref()))
                .map_err(|err| at(name.span(), "background", err.to_string()))?;
            if (decoded.image.width, decoded.image.height) != (width, height) {
                return Err(at(
                    name.span(),
                    "background",
                    format!("is {}x{} but the camera is {width}x{height}", decoded.image.width, decoded.image.height),
                ));
            }
            Some(decoded.image)
        }
    };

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
    let seed = render.and_then(|r| r.seed).unwrap_or(1);
    let threshold = match render.and_then(|r| r.auto_threshold.as_ref()) {
        Some(t) if !(t.get_ref().is_finite() && *t.get_ref() >= 0.0) => {
            return Err(at(
                t.span(),
                "render.auto_threshold",
                format!("must be a finite number ≥ 0 (got {})", t.get_ref()),
            ));
        }
        Some(t) => *t.get_ref(),
        None => 0.5,
    };
    let effects = match render.and_then(|r| r.effects.as_ref()) {
        None => EffectChoice::Auto { threshold },
        Some(v) => match v.get_ref() {
            EffectsValue::Word(w) if w == "auto" => EffectChoice::Auto { threshold },
            EffectsValue::Word(w) => {
                return Err(at(
                    v.span(),
                    "render.effects",
                    format!("must be \"auto\" or a list of effects (got \"{w}\")"),
                ));
            }
            EffectsValue::List(names) => {
                let mut list = Vec::new();
                for name in names {
                    let effect = Effect::from_name(name).ok_or_else(|| {
                        let known: Vec<_> = Effect::ALL.iter().map(|e| e.name()).collect();
                        at(
                            v.span(),
                            "render.effects",
                            format!("unknown effect \"{name}\" (known: {})", known.join(", ")),
                        )
                    })?;
                    list.push(effect);
                }
                EffectChoice::List(list)
            }
        },
    };

    // Rain.
    if let Some(rain) = &file.rain {
        let r = rain.get_ref();
        let defaults = RainConfig::default();
        let config = RainConfig {
            rate_mm_h: r.rate_mm_h,
            region_mm: [DVec3::from_array(r.region_mm[0]), DVec3::from_array(r.region_mm[1])],
            min_radius_mm: r.min_radius_mm.unwrap_or(defaults.min_radius_mm),
            max_radius_mm: r.max_radius_mm.unwrap_or(defaults.max_radius_mm),
            seed,
            max_drops: r.max_drops.unwrap_or(100_000),
        };
        let sampled = sample_rain(&config).map_err(|e| at(rain.span(), "rain", e.to_string()))?;
        for d in sampled {
            let drop = RenderDrop {
                spec: DropSpec {
                    sphere: Sphere { center: d.center_mm, radius: d.radius_mm },
                    ior: Material::Water.ior(),
                },
                velocity_mm_s: d.velocity_m_s * 1e3,
                disperses: false,
            };
            // Drops around or behind the camera are not imaged.
            if d.center_mm.z > d.radius_mm && d.center_mm.length() > d.radius_mm {
                drops.push(SceneDrop { drop, source: DropSource::Rain });
            }
        }
    }
    Ok(Scene {
        camera,
        width,
        height,
        exposure_s,
        lens,
        world,
        background,
        drops,
        samples,
        seed,
        max_internal,
        effects,
    })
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
        assert_eq!((s.width, s.height, s.samples, s.max_internal, s.seed), (64, 48, 16, 2, 1));
        assert_eq!(s.effects, EffectChoice::Auto { threshold: 0.5 });
        assert!(s.lens.is_none() && s.exposure_s == 0.0 && s.background.is_none() && s.world.planes.is_empty());
        assert_eq!((s.camera.cx, s.camera.cy), (31.5, 23.5));
        assert_eq!(s.drops.len(), 1);
        assert_eq!(s.drops[0].drop.spec.ior, 1.333);
        // A 2-mm drop falls at the seed's terminal velocity (eq. 3), along +y, in mm/s.
        let v = s.drops[0].drop.velocity_mm_s;
        assert!((v.y - terminal_velocity(2e-3) * 1e3).abs() < 1e-9 && v.x == 0.0 && v.z == 0.0);
        assert!(!s.drops[0].drop.disperses);
    }

    #[test]
    fn lights_join_the_environment() {
        let text = GOOD.to_owned()
            + "\n[[light]]\ndirection = [0.0, 0.0, -2.0]\nangular_radius_deg = 0.27\nradiance = [5e4, 5e4, 5e4]\n";
        let s = parse(&text).unwrap();
        assert_eq!(s.world.environment.radiance(-DVec3::Z)[0], 5e4 + 1.0, "sun plus sky, straight back");
        assert_eq!(s.world.environment.radiance(DVec3::Z)[0], 1.0);
        let bad = text.replace("angular_radius_deg = 0.27", "angular_radius_deg = 0.0");
        assert!(parse(&bad).unwrap_err().to_string().contains("light[0]"));
    }

    #[test]
    fn the_full_format_parses() {
        let text = GOOD
            .replace("focal_px = 500.0", "focal_px = 500.0\nexposure_s = 0.002\nf_number = 2.0\nfocus_mm = 80.0")
            .replace("radius_mm = 2.0", "radius_mm = 2.0\ndispersion = true\nvelocity_m_s = [1.0, 0.0, 0.0]")
            + "\n[[plane]]\ncenter_mm = [0.0, 0.0, 300.0]\nnormal = [0.0, 0.0, -1.0]\nup = [0.0, -1.0, 0.0]\n"
            + "size_mm = [100.0, 50.0]\nradiance = [2.0, 2.0, 2.0]\nscale = 0.5\n"
            + "\n[render]\nsamples = 4\nseed = 9\neffects = [\"refraction\", \"defocus\"]\n"
            + "\n[rain]\nrate_mm_h = 25.0\nregion_mm = [[-100.0, -100.0, 200.0], [100.0, 100.0, 600.0]]\n";
        let s = parse(&text).unwrap();
        assert_eq!((s.exposure_s, s.seed), (0.002, 9));
        // 36-mm sensor over 64 px: the 500-px lens is 281.25 mm; f/2 gives a 70.3-mm pupil radius.
        let lens = s.lens.unwrap();
        assert!((lens.aperture_radius_mm - 500.0 * 36.0 / 64.0 / 4.0).abs() < 1e-9 && lens.focus_mm == 80.0);
        assert_eq!(s.drops[0].drop.velocity_mm_s, DVec3::new(1000.0, 0.0, 0.0));
        assert!(s.drops[0].drop.disperses);
        assert_eq!(s.world.planes.len(), 1);
        assert_eq!(s.world.planes[0].hit(DVec3::ZERO, DVec3::Z).unwrap().1, [1.0; 3], "radiance × scale");
        assert_eq!(s.effects, EffectChoice::List(vec![Effect::Refraction, Effect::Defocus]));
        // 25 mm/h over 0.016 m³ holds a few drops; all from the rain, all falling.
        assert!(s.drops.len() > 1 && s.drops[1..].iter().all(|d| d.source == DropSource::Rain));
        assert!(s.drops[1..].iter().all(|d| d.drop.velocity_mm_s.y > 0.0));
        let e = parse(&text.replace("\"defocus\"", "\"bloom\"")).unwrap_err().to_string();
        assert!(e.contains("render.effects") && e.contains("bloom") && e.contains("motion_blur"), "{e}");
        let e = parse(&text.replace("focus_mm = 80.0", "focus_mm = 0.0")).unwrap_err().to_string();
        assert!(e.contains("camera.f_number") && e.contains("both"), "{e}");
        let e = parse(&text.replace("normal = [0.0, 0.0, -1.0]", "normal = [0.0, -1.0, 0.0]")).unwrap_err().to_string();
        assert!(e.contains("plane[0]") && e.contains("up not parallel"), "{e}");
        let e = parse(&text.replace("rate_mm_h = 25.0", "rate_mm_h = -1.0")).unwrap_err().to_string();
        assert!(e.contains(": rain: ") && e.contains("rate_mm_h"), "{e}");
        let e = parse(&("background = \"missing.png\"\n".to_owned() + &text)).unwrap_err().to_string();
        assert!(e.starts_with("s.toml:1:") && e.contains("background"), "{e}");
    }

    #[test]
    fn errors_name_the_file_line_and_key() {
        let bad = GOOD.replace("radius_mm = 2.0", "radius_mm = -2.0");
        let e = parse(&bad).unwrap_err().to_string();
        assert!(e.starts_with("s.toml:11:13: drop[0].radius_mm"), "{e}");
        let e = parse(&GOOD.replace("focal_px = 500.0", "focal_px = 500.0\nlens = 3")).unwrap_err().to_string();
        assert!(e.contains("s.toml:5:") && e.contains("lens"), "{e}");
        let e = parse(&(GOOD.to_owned() + "\n[[plane]]\nsize_mm = [1.0, 2.0]\n")).unwrap_err().to_string();
        assert!(e.contains("s.toml:13:") && e.contains("center_mm"), "a plane without its centre: {e}");
        let e = parse(&GOOD.replace("radius_mm = 2.0", "radius_mm = 2.0\nior = 0.9")).unwrap_err().to_string();
        assert!(e.contains("drop[0].ior") && e.contains("0.9"), "{e}");
        let e = parse(&GOOD.replace("width = 64", "width = \"wide\"")).unwrap_err().to_string();
        assert!(e.starts_with("s.toml:2:"), "{e}");
        assert!(parse(&GOOD.replace("focal_px = 500.0", "")).unwrap_err().to_string().contains("focal_px"));
    }
}
