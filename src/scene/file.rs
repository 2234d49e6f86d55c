//! The scene file format and its validation.
//!
//! Tables: `[camera]` (size, focal length, principal point, exposure time, thin lens), `[environment]` (an
//! equirectangular map or a constant radiance, at infinity), any number of `[[drop]]`, `[[plane]]` (emissive
//! rectangles at finite distance) and `[[light]]` (suns), `[render]` (samples, seed, effects, internal
//! reflections, the auto threshold), `[rain]` (a volume of Marshall–Palmer drops), and a top-level
//! `background = "photo.png"`. serde reads the tables and checks single values (`scene::values`); one
//! function per table checks what spans several keys and builds the scene. Every error names the file, line,
//! column and key; unknown keys are refused.

use super::shape::{
    drop_shape, rain_shapes, raindrop_kind, raindrop_shape, takes_raindrop_shape, ShapeKeys, RAINDROP_REACH,
};
use super::values::{Count, FieldOfViewDeg, Finite3, InFront, Index, NonNegative, Positive, Radiance};
use crate::camera::Intrinsics;
use crate::error::{Error, Result};
use crate::image_buf::LinearImage;
use crate::io::decode_image;
use crate::optics::{Material, Sphere};
use crate::render::effects::{Effect, EffectChoice};
use crate::render::rain::{sample_rain, terminal_velocity, RainConfig, RainDrop, VelocityLaw};
use crate::render::rain_spacing::{closest_approach, Body, Spacing};
use crate::render::tiles::touches_image;
use crate::render::{
    DropSpec, EnvironmentMap, Plane, PlaneTexture, RenderConfig, RenderDrop, SunLight, ThinLens, World,
};
use glam::{DVec2, DVec3};
use rayon::prelude::*;
use serde::de::IntoDeserializer;
use serde::Deserialize;
use std::ops::Range;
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
    radiance: Radiance,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct CameraTable {
    width: Count<1, 16384>,
    height: Count<1, 16384>,
    focal_px: Option<Positive>,
    hfov_deg: Option<FieldOfViewDeg>,
    principal: Option<[f64; 2]>,
    #[serde(default)]
    exposure_s: NonNegative,
    #[serde(default)]
    f_number: NonNegative,
    #[serde(default)]
    focus_mm: NonNegative,
    sensor_width_mm: Option<Positive>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct EnvironmentTable {
    map: Option<Spanned<String>>,
    radiance: Option<Radiance>,
    #[serde(default)]
    yaw_deg: f64,
    scale: Option<f32>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct DropTable {
    center_mm: Spanned<InFront>,
    radius_mm: Option<Positive>,
    shape: Option<Spanned<String>>,
    axis: Option<Spanned<Finite3>>,
    needle_mm: Option<Spanned<Positive>>,
    needle_radiance: Option<Radiance>,
    ior: Option<Spanned<Index>>,
    material: Option<Spanned<String>>,
    #[serde(default)]
    dispersion: bool,
    velocity_m_s: Option<Finite3>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct PlaneTable {
    center_mm: [f64; 3],
    normal: [f64; 3],
    up: [f64; 3],
    size_mm: [f64; 2],
    image: Option<Spanned<String>>,
    radiance: Option<Radiance>,
    scale: Option<NonNegative>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RenderTable {
    samples: Option<Count<1, 4096>>,
    seed: Option<u64>,
    effects: Option<Spanned<EffectsValue>>,
    max_internal: Option<Count<0, 50>>,
    auto_threshold: Option<NonNegative>,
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
    terminal_velocity: Option<VelocityLaw>,
    shapes: Option<Spanned<String>>,
}

/// Where a drop of a scene comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DropSource {
    /// The k-th `[[drop]]` table.
    Listed(usize),
    /// Sampled from the `[rain]` volume.
    Rain,
    /// Sampled from the `[rain]` volume, a drop that would take its Chuang–Beard shape but whose image cannot
    /// touch the frame of the scene's camera over the exposure, through the lens (`render::tiles::touches_image`
    /// of its shape's bounding sphere): its profile is not built, and it stays the sphere of its equal-volume
    /// radius, which no pixel sees either. It keeps its place in the list (the depth image's drop index).
    RainOutOfView,
}

/// One drop of a scene.
#[derive(Clone, Debug)]
pub struct SceneDrop {
    /// The sphere at mid-exposure, its index, velocity and dispersion.
    pub drop: RenderDrop,
    /// Its table, or the rain.
    pub source: DropSource,
}

impl SceneDrop {
    /// The drop's shape by name (`sphere`, or its profile's, e.g. `raindrop:4`): for a rain drop out of view
    /// the Chuang–Beard shape it would take.
    #[must_use]
    pub fn shape_name(&self) -> String {
        match (&self.drop.shape, self.source) {
            (Some(shape), _) => shape.profile.name.clone(),
            (None, DropSource::RainOutOfView) => raindrop_kind(self.drop.spec.sphere.radius, DVec3::ZERO).0.name(0.0),
            (None, _) => "sphere".to_owned(),
        }
    }

    /// A shaped drop's unit symmetry axis, camera frame (for a rain drop out of view the one its shape would
    /// have); `None` for a sphere.
    #[must_use]
    pub fn shape_axis(&self) -> Option<DVec3> {
        match (&self.drop.shape, self.source) {
            (Some(shape), _) => Some(shape.axis),
            (None, DropSource::RainOutOfView) => {
                Some(raindrop_kind(self.drop.spec.sphere.radius, self.drop.velocity_mm_s).1)
            }
            (None, _) => None,
        }
    }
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
    /// `max_internal`: the most internal reflections simulated, N = 1..=max_internal. `None`: under `auto`
    /// the scene's own estimates choose, with a list 2 ([`Scene::full_config`]).
    pub max_internal: Option<u32>,
    /// How the effects are chosen.
    pub effects: EffectChoice,
    /// The files the scene reads (maps, images, profiles), as resolved against its folder: an output must be
    /// none of them.
    pub inputs: Vec<PathBuf>,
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
    let src = Source { text, path, read: std::cell::RefCell::default() };
    let file: SceneFile = toml::from_str(text).map_err(|e| src.toml_error(&e))?;
    let cam = camera(&src, &file.camera)?;
    let environment = with_lights(environment(&src, file.environment.as_ref())?, lights(&src, &file.lights)?);
    let mut drops = listed_drops(&src, &file.drops)?;
    refuse_overlaps(&src, &file.drops, &drops, cam.exposure_s)?;
    let world = World { environment, planes: planes(&src, &file.planes)? };
    let background = background(&src, file.background.as_ref(), (cam.width, cam.height))?;
    let settings = render_settings(&src, file.render.as_ref())?;
    if let Some(table) = &file.rain {
        let rain = rain_drops(&src, table, settings.seed, &cam, &drops)?;
        drops.extend(rain);
    }
    Ok(Scene {
        camera: cam.camera,
        width: cam.width,
        height: cam.height,
        exposure_s: cam.exposure_s,
        lens: cam.lens,
        world,
        background,
        drops,
        samples: settings.samples,
        seed: settings.seed,
        max_internal: settings.max_internal,
        effects: settings.effects,
        inputs: src.read.into_inner(),
    })
}

/// The scene text and its file: turns spans into file:line:column and keys, and resolves relative paths.
pub(super) struct Source<'a> {
    text: &'a str,
    path: &'a Path,
    /// The files resolved so far.
    read: std::cell::RefCell<Vec<PathBuf>>,
}

impl Source<'_> {
    /// `shape` text with a `profile:FILE` made relative to the scene's folder.
    pub(super) fn resolve_profile(&self, shape: &str) -> String {
        match shape.split_once(':') {
            Some(("profile", file)) if !file.is_empty() => {
                let resolved = resolve(self.path, file);
                self.read.borrow_mut().push(resolved.clone());
                format!("profile:{}", resolved.display())
            }
            _ => shape.to_owned(),
        }
    }

    /// The error at `span` for `key`.
    pub(super) fn error(&self, span: Range<usize>, key: &str, message: impl Into<String>) -> Error {
        let (line, col) = line_col(self.text, span.start);
        Error::Scene {
            location: format!("{}:{line}:{col}", self.path.display()),
            key: key.to_owned(),
            message: message.into(),
        }
    }

    /// A TOML or value error (`scene::values`), named by the key at its span.
    fn toml_error(&self, e: &toml::de::Error) -> Error {
        let span = e.span().unwrap_or(0..0);
        self.error(span.clone(), &key_at(self.text, span.start), e.message().trim())
    }

    /// The image named by `name` (relative to the scene's folder), decoded; errors name `key`.
    fn image(&self, name: &Spanned<String>, key: &str) -> Result<LinearImage> {
        let path = resolve(self.path, name.get_ref());
        let decoded = decode_image(&path);
        self.read.borrow_mut().push(path);
        Ok(decoded.map_err(|err| self.error(name.span(), key, err.to_string()))?.image)
    }
}

/// What `[camera]` sets.
struct CameraSetup {
    camera: Intrinsics,
    width: u32,
    height: u32,
    exposure_s: f64,
    lens: Option<ThinLens>,
}

/// `[camera]`: intrinsics from focal_px or hfov_deg, the exposure, and the thin lens when both f_number
/// and focus_mm are given.
fn camera(src: &Source<'_>, table: &Spanned<CameraTable>) -> Result<CameraSetup> {
    let cam = table.get_ref();
    let (width, height) = (cam.width.0, cam.height.0);
    let principal = cam.principal.map(|p| DVec2::new(p[0], p[1]));
    let camera = match (cam.focal_px, cam.hfov_deg) {
        (Some(Positive(f)), None) => Intrinsics::from_focal_px(f, width, height, principal)?,
        (None, Some(FieldOfViewDeg(deg))) => Intrinsics::from_hfov(deg.to_radians(), width, height, principal)?,
        _ => return Err(src.error(table.span(), "camera", "needs exactly one of focal_px and hfov_deg")),
    };
    let sensor_width_mm = cam.sensor_width_mm.map_or(36.0, |Positive(w)| w);
    let (f_number, focus_mm) = (cam.f_number.0, cam.focus_mm.0);
    let lens = match (f_number > 0.0, focus_mm > 0.0) {
        (false, false) => None,
        (true, true) => ThinLens::new(camera.fx * sensor_width_mm / f64::from(width), f_number, focus_mm),
        _ => {
            let message = "defocus needs both f_number and focus_mm (> 0), or neither";
            return Err(src.error(table.span(), "camera.f_number", message));
        }
    };
    Ok(CameraSetup { camera, width, height, exposure_s: cam.exposure_s.0, lens })
}

/// `[environment]`: a map or a constant radiance (black without the table).
fn environment(src: &Source<'_>, table: Option<&Spanned<EnvironmentTable>>) -> Result<EnvironmentMap> {
    let Some(env) = table else { return Ok(EnvironmentMap::Constant([0.0; 3])) };
    let e = env.get_ref();
    let scale = e.scale.unwrap_or(1.0);
    match (&e.map, e.radiance) {
        (Some(map), None) => {
            Ok(EnvironmentMap::Equirect { map: src.image(map, "environment.map")?, yaw: e.yaw_deg.to_radians(), scale })
        }
        (None, Some(Radiance(rgb))) => Ok(EnvironmentMap::Constant(rgb.map(|v| v * scale))),
        _ => Err(src.error(
            env.span(),
            "environment",
            "needs exactly one of map and radiance (three non-negative numbers)",
        )),
    }
}

/// `[[light]]`: suns at infinity.
fn lights(src: &Source<'_>, tables: &[Spanned<LightTable>]) -> Result<Vec<SunLight>> {
    let light = |(k, l): (usize, &Spanned<LightTable>)| {
        let t = l.get_ref();
        let ok = t.angular_radius_deg > 0.0 && t.angular_radius_deg < 90.0;
        let direction = DVec3::from_array(t.direction).try_normalize().filter(|_| ok).ok_or_else(|| {
            let message = "needs a non-zero direction, angular_radius_deg in (0, 90) and a non-negative radiance";
            src.error(l.span(), &format!("light[{k}]"), message)
        })?;
        Ok(SunLight { direction, angular_radius: t.angular_radius_deg.to_radians(), radiance: t.radiance.0 })
    };
    tables.iter().enumerate().map(light).collect()
}

/// The environment with its suns, if any.
fn with_lights(environment: EnvironmentMap, lights: Vec<SunLight>) -> EnvironmentMap {
    if lights.is_empty() {
        environment
    } else {
        EnvironmentMap::WithLights { base: Box::new(environment), lights }
    }
}

/// `[[drop]]`: drops with an index (or a material), a velocity (default: the terminal velocity,
/// falling along +y), dispersion, and a shape (`scene::shape`).
fn listed_drops(src: &Source<'_>, tables: &[Spanned<DropTable>]) -> Result<Vec<SceneDrop>> {
    let drop = |(k, d): (usize, &Spanned<DropTable>)| {
        let t = d.get_ref();
        let key = |field: &str| format!("drop[{k}].{field}");
        let keys = ShapeKeys {
            shape: t.shape.as_ref(),
            axis: t.axis.as_ref(),
            needle_mm: t.needle_mm.as_ref(),
            needle_radiance: t.needle_radiance,
        };
        let (shape, radius) = drop_shape(src, k, &keys, t.radius_mm.map(|r| r.0), d.span())?;
        let center = DVec3::from_array(t.center_mm.get_ref().0);
        let reach = shape.as_ref().map_or(radius, |s| s.reach(radius));
        if center.length() <= reach {
            return Err(src.error(t.center_mm.span(), &key("center_mm"), "puts the camera inside the drop"));
        }
        let ior = match (&t.ior, &t.material) {
            (Some(mu), None) => mu.get_ref().0,
            (None, Some(name)) => Material::from_name(name.get_ref())
                .ok_or_else(|| src.error(name.span(), &key("material"), "must be water, acrylic or glass"))?
                .ior(),
            (None, None) => Material::Water.ior(),
            (Some(mu), Some(_)) => return Err(src.error(mu.span(), &key("ior"), "give ior or material, not both")),
        };
        let velocity_m_s =
            t.velocity_m_s.map_or(DVec3::new(0.0, terminal_velocity(radius * 1e-3), 0.0), |v| DVec3::from_array(v.0));
        let drop = RenderDrop {
            spec: DropSpec { sphere: Sphere { center, radius }, ior },
            velocity_mm_s: velocity_m_s * 1e3,
            disperses: t.dispersion,
            shape,
        };
        Ok(SceneDrop { drop, source: DropSource::Listed(k) })
    };
    tables.iter().enumerate().map(drop).collect()
}

/// Two listed drops that intersect at some moment of the exposure of `exposure_s` seconds (each moving at its
/// velocity, as the rain is kept apart: `render::rain_spacing::meet`) are refused, naming both: spheres when
/// their centres come closer than their radii's sum; a shaped drop by the sphere its surface reaches (as the
/// camera check does).
fn refuse_overlaps(
    src: &Source<'_>,
    tables: &[Spanned<DropTable>],
    drops: &[SceneDrop],
    exposure_s: f64,
) -> Result<()> {
    let body =
        |d: &RenderDrop| Body { center_mm: d.spec.sphere.center, velocity_mm_s: d.velocity_mm_s, reach_mm: d.reach() };
    let half = exposure_s.max(0.0) / 2.0;
    for (j, b) in drops.iter().enumerate() {
        for (i, a) in drops[..j].iter().enumerate() {
            let (a, b) = (body(&a.drop), body(&b.drop));
            let (t, gap) = closest_approach(&a, &b, half);
            let sum = a.reach_mm + b.reach_mm;
            if gap < sum {
                let when = if t == 0.0 {
                    "their centres are".to_owned()
                } else {
                    format!("moving at their velocities, {:+.3} ms from mid-exposure their centres are", t * 1e3)
                };
                return Err(src.error(
                    tables[j].get_ref().center_mm.span(),
                    &format!("drop[{j}].center_mm"),
                    format!(
                        "drop[{i}] and drop[{j}] overlap: {when} {gap:.3} mm apart, under their radii's sum \
                         {sum:.3} mm; move them apart"
                    ),
                ));
            }
        }
    }
    Ok(())
}

/// `[[plane]]`: emissive rectangles, a picture or a constant radiance, times scale.
fn planes(src: &Source<'_>, tables: &[Spanned<PlaneTable>]) -> Result<Vec<Plane>> {
    let plane = |(k, p): (usize, &Spanned<PlaneTable>)| {
        let t = p.get_ref();
        let key = format!("plane[{k}]");
        let scale = t.scale.map_or(1.0, |s| s.0 as f32);
        let texture = match (&t.image, t.radiance) {
            (Some(image), None) => PlaneTexture::Image { image: src.image(image, &format!("{key}.image"))?, scale },
            (None, Some(Radiance(rgb))) => PlaneTexture::Constant(rgb.map(|v| v * scale)),
            _ => {
                let message = "needs exactly one of image and radiance (three non-negative numbers)";
                return Err(src.error(p.span(), &key, message));
            }
        };
        let [center, normal, up] = [t.center_mm, t.normal, t.up].map(DVec3::from_array);
        Plane::new(center, normal, up, t.size_mm, texture).ok_or_else(|| {
            let message = "needs a finite centre, a non-zero normal, an up not parallel to it and a positive size";
            src.error(p.span(), &key, message)
        })
    };
    tables.iter().enumerate().map(plane).collect()
}

/// `background`: the photo around the drops, the camera's size.
fn background(
    src: &Source<'_>,
    name: Option<&Spanned<String>>,
    (width, height): (u32, u32),
) -> Result<Option<LinearImage>> {
    let Some(name) = name else { return Ok(None) };
    let image = src.image(name, "background")?;
    if (image.width, image.height) != (width, height) {
        let message = format!("is {}x{} but the camera is {width}x{height}", image.width, image.height);
        return Err(src.error(name.span(), "background", message));
    }
    Ok(Some(image))
}

/// What `[render]` sets.
struct RenderSettings {
    samples: u32,
    seed: u64,
    max_internal: Option<u32>,
    effects: EffectChoice,
}

/// `[render]`, with its defaults: 16 samples, seed 1, no cap on the internal orders, `auto` at 0.5 code values.
fn render_settings(src: &Source<'_>, table: Option<&RenderTable>) -> Result<RenderSettings> {
    let threshold = table.and_then(|r| r.auto_threshold).map_or(0.5, |t| t.0);
    let effects = match table.and_then(|r| r.effects.as_ref()) {
        None => EffectChoice::Auto { threshold },
        Some(v) => effect_choice(src, v, threshold)?,
    };
    Ok(RenderSettings {
        samples: table.and_then(|r| r.samples).map_or(16, |s| s.0),
        seed: table.and_then(|r| r.seed).unwrap_or(1),
        max_internal: table.and_then(|r| r.max_internal).map(|m| m.0),
        effects,
    })
}

/// `render.effects`: "auto" or a list of effect names (serde's names of [`Effect`]).
fn effect_choice(src: &Source<'_>, value: &Spanned<EffectsValue>, threshold: f64) -> Result<EffectChoice> {
    match value.get_ref() {
        EffectsValue::Word(w) if w == "auto" => Ok(EffectChoice::Auto { threshold }),
        EffectsValue::Word(w) => Err(src.error(
            value.span(),
            "render.effects",
            format!("must be \"auto\" or a list of effects (got \"{w}\")"),
        )),
        EffectsValue::List(names) => {
            let effect = |name: &String| {
                Effect::deserialize(name.as_str().into_deserializer())
                    .map_err(|e: serde::de::value::Error| src.error(value.span(), "render.effects", e.to_string()))
            };
            Ok(EffectChoice::List(names.iter().map(effect).collect::<Result<_>>()?))
        }
    }
}

/// `[rain]`: Marshall–Palmer drops in a volume, kept apart from each other and from the `listed` drops over
/// the exposure (`render::rain_spacing`), the ones in front of the camera, each with its Chuang–Beard shape
/// by size and axis against its velocity (`shapes = "chuang-beard"`, the default) or a sphere. A shape is
/// built only for a drop whose image can touch the frame ([`DropSource::RainOutOfView`]), in parallel.
fn rain_drops(
    src: &Source<'_>,
    table: &Spanned<RainTable>,
    seed: u64,
    cam: &CameraSetup,
    listed: &[SceneDrop],
) -> Result<Vec<SceneDrop>> {
    let r = table.get_ref();
    let defaults = RainConfig::default();
    let config = RainConfig {
        rate_mm_h: r.rate_mm_h,
        region_mm: r.region_mm.map(DVec3::from_array),
        min_radius_mm: r.min_radius_mm.unwrap_or(defaults.min_radius_mm),
        max_radius_mm: r.max_radius_mm.unwrap_or(defaults.max_radius_mm),
        seed,
        max_drops: r.max_drops.unwrap_or(100_000),
        velocity_law: r.terminal_velocity.unwrap_or_default(),
    };
    let shaped = rain_shapes(src, r.shapes.as_ref(), config.max_radius_mm)?;
    let mut sampled = sample_rain(&config).map_err(|e| src.error(table.span(), "rain", e.to_string()))?;
    let fixed: Vec<Body> = listed
        .iter()
        .map(|d| Body {
            center_mm: d.drop.spec.sphere.center,
            velocity_mm_s: d.drop.velocity_mm_s,
            reach_mm: d.drop.reach(),
        })
        .collect();
    let spacing = Spacing { region_mm: config.region_mm, exposure_s: cam.exposure_s, seed, fixed: &fixed };
    spacing
        .keep_apart(&mut sampled, |radius| rain_reach(shaped, radius))
        .map_err(|e| src.error(table.span(), "rain", e.to_string()))?;
    // Drops around or behind the camera are not imaged.
    let imaged: Vec<RainDrop> =
        sampled.into_iter().filter(|d| d.center_mm.z > d.radius_mm && d.center_mm.length() > d.radius_mm).collect();
    let view = RenderConfig {
        exposure_s: cam.exposure_s,
        lens: cam.lens,
        ..RenderConfig::new(cam.camera, cam.width, cam.height)
    };
    let built: Result<Vec<SceneDrop>> = imaged.par_iter().map(|d| rain_scene_drop(d, shaped, &view)).collect();
    built.map_err(|e| src.error(table.span(), "rain", e.to_string()))
}

/// A rain drop's reach before its shape is built: a bound for a drop that takes a Chuang–Beard shape, its
/// radius for a sphere (mm).
fn rain_reach(shaped: bool, radius_mm: f64) -> f64 {
    if shaped && takes_raindrop_shape(radius_mm) {
        RAINDROP_REACH * radius_mm
    } else {
        radius_mm
    }
}

/// The scene drop of rain drop `d`: its Chuang–Beard shape when `shaped` and it takes one, built only when
/// the sphere of its reach bound can touch the image of `view` ([`DropSource::RainOutOfView`] else).
fn rain_scene_drop(d: &RainDrop, shaped: bool, view: &RenderConfig) -> Result<SceneDrop> {
    let sphere = |radius: f64| RenderDrop {
        spec: DropSpec { sphere: Sphere { center: d.center_mm, radius }, ior: Material::Water.ior() },
        velocity_mm_s: d.velocity_m_s * 1e3,
        disperses: false,
        shape: None,
    };
    let drop = sphere(d.radius_mm);
    if !(shaped && takes_raindrop_shape(d.radius_mm)) {
        return Ok(SceneDrop { drop, source: DropSource::Rain });
    }
    if !touches_image(view, &sphere(rain_reach(shaped, d.radius_mm))) {
        return Ok(SceneDrop { drop, source: DropSource::RainOutOfView });
    }
    let shape = raindrop_shape(d.radius_mm, d.velocity_m_s)?;
    Ok(SceneDrop { drop: RenderDrop { shape, ..drop }, source: DropSource::Rain })
}

/// 1-based line and column of byte `offset` in `text`.
fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let col = before.rfind('\n').map_or(before.chars().count(), |i| before[i + 1..].chars().count()) + 1;
    (line, col)
}

/// The key at byte `offset` of scene text, as errors name it: `table.key`, `table[k].key` for the k-th of
/// an array of tables, the table alone where the offset is not after a key (its header, a missing key).
fn key_at(text: &str, offset: usize) -> String {
    let offset = offset.min(text.len());
    let mut table = String::new();
    let mut counts: std::collections::HashMap<String, usize> = std::collections::HashMap::new();
    let mut key = String::new();
    let mut start = 0;
    for line in text.split_inclusive('\n') {
        if start > offset {
            break;
        }
        let trimmed = line.trim();
        if let Some(name) = trimmed.strip_prefix("[[").and_then(|t| t.split("]]").next()) {
            let k = counts.entry(name.trim().to_owned()).or_insert(0);
            table = format!("{}[{k}]", name.trim());
            *k += 1;
            key.clear();
        } else if let Some(name) = trimmed.strip_prefix('[').and_then(|t| t.split(']').next()) {
            table = name.trim().to_owned();
            key.clear();
        } else if offset < start + line.len() || offset == text.len() {
            let before = &line[..(offset - start).min(line.len())];
            key = before.split_once('=').map_or(String::new(), |(k, _)| k.trim().to_owned());
        }
        start += line.len();
    }
    match (table.is_empty(), key.is_empty()) {
        (_, true) => table,
        (true, false) => key,
        (false, false) => format!("{table}.{key}"),
    }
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
        assert_eq!((s.width, s.height, s.samples, s.max_internal, s.seed), (64, 48, 16, None, 1));
        assert_eq!(s.effects, EffectChoice::Auto { threshold: 0.5 });
        assert!(s.lens.is_none() && s.exposure_s == 0.0 && s.background.is_none() && s.world.planes.is_empty());
        assert_eq!((s.camera.cx, s.camera.cy), (31.5, 23.5));
        assert_eq!(s.drops.len(), 1);
        assert_eq!(s.drops[0].drop.spec.ior, 1.333);
        // A 2-mm drop falls at the terminal velocity (Atlas et al., docs/PHYSICS.md section 8), along +y, in mm/s.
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
        let speed = |s: &Scene| s.drops[1].drop.velocity_mm_s.y * 1e-3;
        let radius = s.drops[1].drop.spec.sphere.radius * 1e-3;
        assert_eq!(speed(&s), terminal_velocity(radius), "rain falls by the default law");
        let seed_law = parse(&text.replace("rate_mm_h = 25.0", "rate_mm_h = 25.0\nterminal_velocity = \"seed\""));
        let seed_law = seed_law.unwrap();
        assert_eq!(speed(&seed_law), crate::render::rain::terminal_velocity_seed(radius), "the seed's, by name");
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
    fn listed_drops_that_meet_during_the_exposure_are_refused_naming_both() {
        // A 2-mm drop falling at its terminal velocity (8.72 m/s) 30 mm above a still 1-mm drop: 27 mm clear at
        // mid-exposure, through it 3.44 ms later, inside a 1/100-s exposure (mid-exposure was all that was
        // checked: the scene loaded and rendered the falling drop through the still one).
        let still = "\n[[drop]]\ncenter_mm = [0.0, 30.0, 100.0]\nradius_mm = 1.0\nvelocity_m_s = [0.0, 0.0, 0.0]\n";
        let text = GOOD.to_owned() + still;
        assert!(parse(&text).is_ok(), "apart at an instant");
        let moving = text.replace("focal_px = 500.0", "focal_px = 500.0\nexposure_s = 0.01");
        let e = parse(&moving).unwrap_err().to_string();
        assert_eq!(e.lines().count(), 1, "{e}");
        assert!(e.contains("drop[1].center_mm") && e.contains("drop[0] and drop[1] overlap"), "{e}");
        assert!(e.contains("+3.") && e.contains("ms from mid-exposure") && e.contains("3.000 mm"), "{e}");
        // Half that exposure ends before the drops meet (at 2.5 ms 8.2 mm apart).
        assert!(parse(&moving.replace("exposure_s = 0.01", "exposure_s = 0.005")).is_ok());
        // Two drops side by side falling together never meet, however long the exposure.
        let beside = GOOD.to_owned() + "\n[[drop]]\ncenter_mm = [4.5, 0.0, 100.0]\nradius_mm = 2.0\n";
        assert!(parse(&beside.replace("focal_px = 500.0", "focal_px = 500.0\nexposure_s = 1.0")).is_ok());
    }

    #[test]
    fn keys_are_named_from_their_span() {
        let text = "background = 1\n[camera]\nwidth = 3\n[[drop]]\nr = 1\n[[drop]]\nradius_mm = [\n  1.0]\n";
        let at = |needle: &str| key_at(text, text.find(needle).unwrap());
        assert_eq!(at("1\n[camera]"), "background");
        assert_eq!(at("3"), "camera.width");
        assert_eq!(at("width"), "camera", "an unknown key's span starts at the key itself");
        assert_eq!(at("r = 1"), "drop[0]");
        assert_eq!(at("[\n"), "drop[1].radius_mm");
        assert_eq!(at("1.0]"), "drop[1]", "a continuation line names its table");
        assert_eq!(key_at(text, usize::MAX), "drop[1]");
        assert_eq!(key_at("", 0), "");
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
