//! A photo of drops (spheres, or shaped drops through `shaped`) in front of a world (planes at finite
//! distance, an environment at infinity), traced exactly.
//!
//! Each output pixel averages n × n sub-pixel rays at the centres of an n × n grid of strata. A ray that meets
//! no drop sees the world directly (or the given background photo); one that meets a drop carries
//! T·L(refracted) + R·L(specular) + Σ P_N·L(N internal reflections), each from the exact tracer, each exit ray
//! starting where it leaves the drop. With a thin lens every sub-pixel ray also gets a point on the aperture,
//! and with an exposure time a moment in it (drops move with their velocities): both stratified and shuffled
//! per pixel by a generator seeded from the pixel and the scene's seed, so the image is the same for any
//! thread count and any run with the same seed.

use crate::camera::Intrinsics;
use crate::image_buf::LinearImage;
use crate::optics::{internal_transfer, specular_transfer, trace, trace_paths, PathKind, Polarization, Ray, Sphere};
use crate::render::environment::EnvironmentMap;
use crate::render::lens::ThinLens;
use crate::render::random::{stratified_2d, Rng};
use crate::render::shaped::{needle_hit, shaped_radiance, shaped_seen_z, DropShape};
use crate::render::spectrum::{ior_at, SpectralSample};
use crate::render::tiles::TileBins;
use crate::render::world::World;
use crate::shape::ShapedDrop;
use glam::{DVec2, DVec3};
use rayon::prelude::*;

/// One drop: a sphere in the camera frame (millimetres) and its index.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DropSpec {
    /// The sphere.
    pub sphere: Sphere,
    /// Index of refraction μ.
    pub ior: f64,
}

/// A drop in a scene: where it is at mid-exposure, how it moves, whether its index depends on wavelength,
/// and its shape when it is not a sphere.
#[derive(Clone, Debug, PartialEq)]
pub struct RenderDrop {
    /// The sphere at mid-exposure and its index (at 589 nm when it disperses); for a shaped drop the centre
    /// is the volume centroid and the radius the equal-volume radius.
    pub spec: DropSpec,
    /// Velocity in the camera frame, mm/s (m/s × 1000).
    pub velocity_mm_s: DVec3,
    /// Whether its index follows water's dispersion ([`ior_at`]) when the render traces wavelengths.
    pub disperses: bool,
    /// The drop's shape; `None`: a sphere, traced by the sphere's tracer.
    pub shape: Option<DropShape>,
}

impl RenderDrop {
    /// A drop that stands still and disperses when the render traces wavelengths.
    #[must_use]
    pub fn still(spec: DropSpec) -> Self {
        Self { spec, velocity_mm_s: DVec3::ZERO, disperses: true, shape: None }
    }

    /// The shaped drop at time `t` seconds from mid-exposure (`None` for a sphere).
    #[must_use]
    pub fn shaped_at(&self, t: f64) -> Option<ShapedDrop> {
        self.shape.as_ref().map(|s| s.placed(self.sphere_at(t).center, self.spec.sphere.radius))
    }

    /// The radius of a sphere about the centre holding the drop (and its needle), mm.
    #[must_use]
    pub fn reach(&self) -> f64 {
        self.shape.as_ref().map_or(self.spec.sphere.radius, |s| s.reach(self.spec.sphere.radius))
    }

    /// What `ray` meets first of this drop at time `t`, and the ray parameter there.
    fn meet(&self, ray: &Ray, t: f64) -> Option<(Front, f64)> {
        let sphere = self.sphere_at(t);
        // Most rays a pixel traces miss most of its candidates: the exact tests would miss too, at more cost.
        passes_within(ray, sphere.center, self.reach()).then(|| self.meet_exactly(ray, sphere))?
    }

    /// [`Self::meet`] by the exact intersections alone, the drop's sphere at the time being `sphere`.
    fn meet_exactly(&self, ray: &Ray, sphere: Sphere) -> Option<(Front, f64)> {
        let Some(shape) = &self.shape else {
            return sphere.intersect(ray).map(|hit| (Front::Sphere(sphere), hit.t));
        };
        let body = shape.placed(sphere.center, sphere.radius);
        let entry = body.intersect(ray);
        let needle = needle_hit(ray, shape, sphere.center, sphere.radius).filter(|&tn| entry.is_none_or(|e| tn < e.t));
        match (entry, needle) {
            (_, Some(tn)) => Some((Front::Needle, tn)),
            (Some(e), None) if e.surface.on_cap => Some((Front::Needle, e.t)),
            (Some(e), None) => Some((Front::Shaped(body), e.t)),
            (None, None) => None,
        }
    }

    /// The sphere at time `t` seconds from mid-exposure.
    #[must_use]
    pub fn sphere_at(&self, t: f64) -> Sphere {
        Sphere { center: self.spec.sphere.center + self.velocity_mm_s * t, radius: self.spec.sphere.radius }
    }
}

/// Whether the line of `ray` passes within `reach` of `center` (mm), with room for rounding (a millionth of
/// `reach` and 1e-12 of the distance, far above the error of the cross product): a cheap test that never
/// refuses a ray the exact intersections of the sphere or the shaped drop inside that sphere accept.
fn passes_within(ray: &Ray, center: DVec3, reach: f64) -> bool {
    let to_center = center - ray.origin;
    let slack = reach * 1e-6 + to_center.length() * 1e-12;
    let limit = reach + slack;
    ray.dir.cross(to_center).length_squared() <= limit * limit * ray.dir.length_squared()
}

/// The part of a drop a camera ray meets first.
enum Front {
    Sphere(Sphere),
    Shaped(ShapedDrop),
    /// A pendant drop's opaque needle (or its cap).
    Needle,
}

/// What to render and how finely.
#[derive(Clone, Debug)]
pub struct RenderConfig {
    /// The camera.
    pub camera: Intrinsics,
    /// Image width, pixels.
    pub width: u32,
    /// Image height, pixels.
    pub height: u32,
    /// Stratified samples per axis per pixel.
    pub samples_per_axis: u32,
    /// Include the refracted path.
    pub refraction: bool,
    /// Include the specular reflection.
    pub specular: bool,
    /// Internal reflections N = 1..=`max_internal` (0: none).
    pub max_internal: u32,
    /// Fresnel bookkeeping along multi-interface paths.
    pub polarization: Polarization,
    /// Dispersion: trace every ray once per wavelength, with a dispersing drop's index at that wavelength
    /// ([`crate::render::spectrum::ior_at`]) and the sample's colour weight; empty: one index for all colours.
    pub wavelengths: Vec<SpectralSample>,
    /// A thin lens (defocus); `None`: a pinhole.
    pub lens: Option<ThinLens>,
    /// Exposure time, seconds; drops move during it (motion blur). 0: an instant.
    pub exposure_s: f64,
    /// Seed of the per-pixel sequences for the aperture and the time samples.
    pub seed: u64,
}

impl RenderConfig {
    /// A `width` × `height` render through `camera` with every common path: 4 × 4 stratified samples per
    /// pixel, refraction, specular, N = 1, 2 internal reflections, exact polarization, no dispersion, a pinhole,
    /// an instant, seed 1.
    #[must_use]
    pub fn new(camera: Intrinsics, width: u32, height: u32) -> Self {
        Self {
            camera,
            width,
            height,
            samples_per_axis: 4,
            refraction: true,
            specular: true,
            max_internal: 2,
            polarization: Polarization::Exact,
            wavelengths: Vec::new(),
            lens: None,
            exposure_s: 0.0,
            seed: 1,
        }
    }
}

/// A rendered image and its depth.
#[derive(Clone, Debug)]
pub struct Rendered {
    /// Linear radiance, alpha 1.
    pub image: LinearImage,
    /// Per pixel, from its central ray through the pinhole at mid-exposure: R the z (mm) of the first surface
    /// it meets (a drop's front or a plane; 0 for the environment), G the z of the scene point it shows (through
    /// a drop: where the exact refracted exit ray meets a plane; 0 at infinity), B 1 + the index of the drop it
    /// meets (0: none), alpha 1.
    pub depth: LinearImage,
}

/// Renders `drops` (standing still) in front of `env`. Pixels are linear radiance with alpha 1.
#[must_use]
pub fn render_drops(config: &RenderConfig, drops: &[DropSpec], env: &EnvironmentMap) -> LinearImage {
    let drops: Vec<RenderDrop> = drops.iter().copied().map(RenderDrop::still).collect();
    render_scene(config, &drops, &World::at_infinity(env.clone()), None).image
}

/// Renders `drops` in `world`. With a `background` (linear, the size of the image) the camera sees it
/// wherever it does not see a drop; the drops still show the world. A drop whose index, radius, centre or
/// velocity is not finite, or whose index or radius is not positive, is not drawn (it has no optics; scene
/// files reject it with an error before this; tests/fuzz.rs found the NaN it made).
#[must_use]
pub fn render_scene(
    config: &RenderConfig,
    drops: &[RenderDrop],
    world: &World,
    background: Option<&LinearImage>,
) -> Rendered {
    render_scene_with_progress(config, drops, world, background, &|_| ())
}

/// [`render_scene`], calling `rows_done` with the number of image rows finished so far after each row (from
/// any thread; the count only grows). The image does not depend on it.
#[must_use]
pub fn render_scene_with_progress(
    config: &RenderConfig,
    drops: &[RenderDrop],
    world: &World,
    background: Option<&LinearImage>,
    rows_done: &(dyn Fn(usize) + Sync),
) -> Rendered {
    let finished = std::sync::atomic::AtomicUsize::new(0);
    let n = config.samples_per_axis.max(1);
    let n2 = n * n;
    let w = config.width as usize;
    let bins = TileBins::new(config, drops);
    let background = background.filter(|b| (b.width, b.height) == (config.width, config.height));
    let mut image = LinearImage::filled(config.width, config.height, [0.0, 0.0, 0.0, 1.0]);
    let mut depth = LinearImage::filled(config.width, config.height, [0.0, 0.0, 0.0, 1.0]);
    let shuffled = config.lens.is_some() || config.exposure_s > 0.0;
    image.pixels.par_chunks_mut(w).zip(depth.pixels.par_chunks_mut(w)).enumerate().for_each(|(y, (row, drow))| {
        let mut lens_order: Vec<u32> = (0..n2).collect();
        let mut time_order: Vec<u32> = (0..n2).collect();
        let mut candidates: Vec<u32> = Vec::new();
        for (x, (px, dpx)) in row.iter_mut().zip(drow.iter_mut()).enumerate() {
            let (xu, yu) = (x as u32, y as u32);
            bins.candidates_into(xu, yu, &mut candidates);
            let candidates = candidates.as_slice();
            let pixel = DVec2::new(x as f64, y as f64);
            let bg = background.map(|b| b.get(xu, yu));
            *dpx = depth_of_pixel(config, pixel, candidates, drops, world);
            if candidates.is_empty() && bg.is_some() {
                *px = bg.unwrap_or_default();
                continue;
            }
            let mut rng = Rng::for_pixel(xu, yu, config.seed);
            if shuffled {
                shuffle(&mut lens_order, &mut rng);
                shuffle(&mut time_order, &mut rng);
            }
            let mut sum = [0.0f64; 3];
            for k in 0..n2 {
                let offset = DVec2::new(
                    (f64::from(k % n) + 0.5) / f64::from(n) - 0.5,
                    (f64::from(k / n) + 0.5) / f64::from(n) - 0.5,
                );
                let pinhole_dir = config.camera.ray_of_pixel(pixel + offset);
                let ray = match &config.lens {
                    Some(lens) => lens.ray(pinhole_dir, stratified_2d(lens_order[k as usize], n, &mut rng)),
                    None => Ray { origin: DVec3::ZERO, dir: pinhole_dir },
                };
                let time = if config.exposure_s > 0.0 {
                    ((f64::from(time_order[k as usize]) + rng.next_f64()) / f64::from(n2) - 0.5) * config.exposure_s
                } else {
                    0.0
                };
                let l = radiance_along(&ray, time, config, candidates, drops, world, bg);
                for c in 0..3 {
                    sum[c] += l[c];
                }
            }
            let inv = 1.0 / f64::from(n2);
            *px = [(sum[0] * inv) as f32, (sum[1] * inv) as f32, (sum[2] * inv) as f32, 1.0];
        }
        rows_done(finished.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1);
    });
    Rendered { image, depth }
}

/// Fisher–Yates shuffle driven by `rng`.
fn shuffle(order: &mut [u32], rng: &mut Rng) {
    for i in (1..order.len()).rev() {
        let j = (rng.next_f64() * (i + 1) as f64) as usize;
        order.swap(i, j.min(i));
    }
}

/// The nearest of the candidate drops (at time `t`) that `ray` meets: its index, what it meets there and the
/// ray parameter.
fn nearest_drop(ray: &Ray, t: f64, candidates: &[u32], drops: &[RenderDrop]) -> Option<(usize, Front, f64)> {
    candidates
        .iter()
        .filter_map(|&i| drops[i as usize].meet(ray, t).map(|(front, t)| (i as usize, front, t)))
        .min_by(|a, b| a.2.total_cmp(&b.2))
}

/// The depth channels of one pixel (see [`Rendered::depth`]).
fn depth_of_pixel(
    config: &RenderConfig,
    pixel: DVec2,
    candidates: &[u32],
    drops: &[RenderDrop],
    world: &World,
) -> [f32; 4] {
    let ray = Ray { origin: DVec3::ZERO, dir: config.camera.ray_of_pixel(pixel) };
    let drop = nearest_drop(&ray, 0.0, candidates, drops);
    let plane = world.nearest_plane(ray.origin, ray.dir).map(|(t, _)| t);
    match drop {
        Some((i, body, t)) if plane.is_none_or(|p| t < p) => {
            let front = ray.dir.z * t;
            let ior = drops[i].spec.ior;
            let seen = match body {
                Front::Sphere(sphere) => trace(&ray, &sphere, ior, PathKind::Refraction)
                    .and_then(|p| world.trace(p.exit, p.exit_dir).point)
                    .map_or(0.0, |p| p.z),
                Front::Shaped(shaped) => shaped_seen_z(&ray, &shaped, ior, world),
                Front::Needle => front,
            };
            [front as f32, seen as f32, (i + 1) as f32, 1.0]
        }
        _ => {
            let z = plane.map_or(0.0, |t| ray.dir.z * t) as f32;
            [z, z, 0.0, 1.0]
        }
    }
}

/// Radiance arriving at the camera along `ray` at time `t`.
fn radiance_along(
    ray: &Ray,
    t: f64,
    config: &RenderConfig,
    candidates: &[u32],
    drops: &[RenderDrop],
    world: &World,
    background: Option<[f32; 4]>,
) -> [f64; 3] {
    let drop = nearest_drop(ray, t, candidates, drops);
    let direct = || -> [f64; 3] {
        match background {
            Some(b) => [f64::from(b[0]), f64::from(b[1]), f64::from(b[2])],
            None => world.trace(ray.origin, ray.dir).radiance.map(f64::from),
        }
    };
    let Some((i, body, t_drop)) = drop else {
        return direct();
    };
    if background.is_none() && world.nearest_plane(ray.origin, ray.dir).is_some_and(|(tp, _)| tp < t_drop) {
        return direct();
    }
    let drop = &drops[i];
    match body {
        Front::Sphere(sphere) => drop_radiance(ray, &sphere, drop.spec.ior, drop.disperses, config, world),
        Front::Shaped(shaped) => shaped_radiance(ray, &shaped, drop.spec.ior, drop.disperses, config, world),
        Front::Needle => drop.shape.as_ref().and_then(|s| s.needle).map_or([0.0; 3], |n| n.radiance),
    }
}

/// Radiance leaving a drop (sphere `sphere`, index `ior`) back along `ray`, over the paths `config` selects.
#[must_use]
pub fn drop_radiance(
    ray: &Ray,
    sphere: &Sphere,
    ior: f64,
    disperses: bool,
    config: &RenderConfig,
    world: &World,
) -> [f64; 3] {
    let Some(hit) = sphere.intersect(ray) else {
        return world.trace(ray.origin, ray.dir).radiance.map(f64::from);
    };
    let s = hit.impact;
    let mut total = [0.0f64; 3];
    let paths = (config.specular, config.refraction, config.max_internal);
    let pass = |ior: f64, colour: [f64; 3]| {
        trace_paths(ray, sphere, &hit, ior, paths, |path| {
            let weight = match path.kind {
                PathKind::Specular => specular_transfer(s, ior),
                PathKind::Refraction => internal_transfer(s, ior, 0, config.polarization),
                PathKind::Internal(n) => internal_transfer(s, ior, n, config.polarization),
            };
            if weight <= 0.0 {
                return;
            }
            let l = world.trace(path.exit, path.exit_dir).radiance;
            for c in 0..3 {
                total[c] += weight * colour[c] * f64::from(l[c]);
            }
        });
    };
    each_wavelength(config, ior, disperses, pass);
    total
}

/// Calls `pass(ior, colour weight)` once per traced wavelength when the drop `disperses` and the render
/// traces wavelengths (water's index at each), else once with `ior` and white.
pub(crate) fn each_wavelength(config: &RenderConfig, ior: f64, disperses: bool, mut pass: impl FnMut(f64, [f64; 3])) {
    if disperses && !config.wavelengths.is_empty() {
        for w in &config.wavelengths {
            pass(ior_at(ior, w.wavelength_nm), w.rgb_weight);
        }
    } else {
        pass(ior, [1.0; 3]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::world::{Plane, PlaneTexture};

    #[test]
    fn a_white_world_makes_a_drop_as_bright_as_its_path_shares() {
        // In a constant environment every path carries its transfer factor; with all paths the drop is
        // exactly as bright as the world (energy conservation), without internal paths it is darker.
        let camera = Intrinsics::from_focal_px(2000.0, 64, 64, None).unwrap();
        let drop = DropSpec { sphere: Sphere { center: DVec3::new(0.0, 0.0, 100.0), radius: 1.5 }, ior: 1.333 };
        let env = EnvironmentMap::Constant([1.0, 1.0, 1.0]);
        let mut config = RenderConfig { samples_per_axis: 2, max_internal: 40, ..RenderConfig::new(camera, 64, 64) };
        let img = render_drops(&config, &[drop], &env);
        assert!(img.pixels.iter().all(|p| (p[0] - 1.0).abs() < 1e-4), "all paths: brightness 1");
        config.max_internal = 0;
        config.specular = false;
        let img = render_drops(&config, &[drop], &env);
        let centre = img.get(32, 32)[0];
        assert!((f64::from(centre) - 0.95967).abs() < 1e-3, "refraction only at the centre: T(0) = {centre}");
        assert_eq!(img.get(0, 0)[0], 1.0, "background");
    }

    fn lit_board_scene() -> (RenderConfig, Vec<RenderDrop>, World) {
        let camera = Intrinsics::from_focal_px(1000.0, 48, 48, None).unwrap();
        let config = RenderConfig { samples_per_axis: 2, ..RenderConfig::new(camera, 48, 48) };
        let drop = DropSpec { sphere: Sphere { center: DVec3::new(0.0, 0.0, 50.0), radius: 1.0 }, ior: 1.333 };
        let board = Plane::new(
            DVec3::new(0.0, 0.0, 80.0),
            -DVec3::Z,
            -DVec3::Y,
            [200.0, 200.0],
            PlaneTexture::Constant([2.0; 3]),
        );
        let world = World { environment: EnvironmentMap::Constant([0.0; 3]), planes: vec![board.unwrap()] };
        (config, vec![RenderDrop::still(drop)], world)
    }

    #[test]
    fn depth_gives_the_drop_front_and_the_plane_it_shows() {
        let (config, drops, world) = lit_board_scene();
        let r = render_scene(&config, &drops, &world, None);
        let centre = r.depth.get(24, 24);
        // The central ray (pixel 24 is 0.5 px off the principal point 23.5) meets the drop's front near z = 49.
        assert!((f64::from(centre[0]) - 49.0).abs() < 1e-3, "{centre:?}");
        assert!((f64::from(centre[1]) - 80.0).abs() < 1e-3, "through the drop: the board");
        assert_eq!(centre[2], 1.0, "drop 0");
        assert_eq!(r.depth.get(0, 0)[..3], [80.0, 80.0, 0.0], "the board directly");
        // The board is twice as bright as a unit world: the drop's centre shows 2·T(0).
        assert!((f64::from(r.image.get(24, 24)[0]) - 2.0 * 0.95967).abs() < 0.05, "{:?}", r.image.get(24, 24));
    }

    #[test]
    fn a_background_photo_is_seen_around_the_drops() {
        let (config, drops, world) = lit_board_scene();
        let bg = LinearImage::filled(48, 48, [0.25, 0.5, 0.75, 1.0]);
        let r = render_scene(&config, &drops, &world, Some(&bg));
        assert_eq!(r.image.get(0, 0), [0.25, 0.5, 0.75, 1.0]);
        assert!(r.image.get(24, 24)[0] > 1.5, "the drop still shows the board");
    }

    #[test]
    fn motion_blur_smears_a_drop_along_its_velocity_and_is_seeded() {
        let (_, mut drops, world) = lit_board_scene();
        let camera = Intrinsics::from_focal_px(1000.0, 96, 48, None).unwrap();
        let mut config = RenderConfig { samples_per_axis: 4, ..RenderConfig::new(camera, 96, 48) };
        let black = LinearImage::filled(96, 48, [0.0, 0.0, 0.0, 1.0]);
        drops[0].velocity_mm_s = DVec3::new(1000.0, 0.0, 0.0); // 1 m/s to the right
        config.exposure_s = 0.001; // ±0.5 mm at 50 mm: ±10 px through a 1000-px lens
        let render = |c: &RenderConfig| render_scene(c, &drops, &world, Some(&black)).image;
        let still = render(&RenderConfig { exposure_s: 0.0, ..config.clone() });
        let moving = render(&config);
        let at = |img: &LinearImage, x: u32| img.get(x, 24)[0];
        // Still, the drop (radius 20 px) covers x ≈ 27.5..67.5 and shows the board; moving, it also covers
        // 72 for part of the exposure and 80 never; the centre is covered throughout.
        assert_eq!(at(&still, 72), 0.0);
        assert!(at(&moving, 72) > 0.2 && at(&moving, 72) < 1.5, "{}", at(&moving, 72));
        assert_eq!(at(&moving, 80), 0.0);
        assert!((at(&moving, 47) - at(&still, 47)).abs() < 0.05);
        let again = render(&config);
        assert_eq!(moving.pixels, again.pixels, "same seed, same image");
        let pool = |n: usize| rayon::ThreadPoolBuilder::new().num_threads(n).build().unwrap();
        let lens = Some(ThinLens::new(50.0, 8.0, 60.0).unwrap());
        let blurred = RenderConfig { lens, ..config.clone() };
        let one = pool(1).install(|| render(&blurred));
        let three = pool(3).install(|| render(&blurred));
        assert_eq!(one.pixels, three.pixels, "the same image for any thread count, with lens and motion");
        let other = render(&RenderConfig { seed: 7, ..config });
        assert_ne!(moving.pixels, other.pixels, "another seed, other samples");
    }

    #[test]
    fn a_pixel_keeps_every_drop_its_rays_can_meet() {
        // A pixel traces only the drops whose pixel bound holds it (`TileBins::candidates_into`) and each ray
        // first passes the bounding-sphere test (`passes_within`): neither may change what a ray meets. Rain
        // of moving spheres and Chuang–Beard drops, some crossing the image's edges, one close to the lens,
        // through a thin lens: at every pixel, rays at the corners and centre of the pixel, at both ends and
        // the middle of the exposure, from the centre and the rim of the aperture, meet the same drop at the
        // same distance among the candidates as all drops' exact intersections say.
        let camera = Intrinsics::from_focal_px(300.0, 48, 40, None).unwrap();
        let lens = ThinLens::new(20.0, 4.0, 400.0);
        let config = RenderConfig { exposure_s: 0.004, lens, ..RenderConfig::new(camera, 48, 40) };
        let mut rng = Rng::new(3);
        let drops: Vec<RenderDrop> = (0..60)
            .map(|k| {
                let z = 150.0 + 600.0 * rng.next_f64();
                let xy = (DVec2::new(rng.next_f64(), rng.next_f64()) - 0.5) * 1.3 * z / 300.0 * DVec2::new(48.0, 40.0);
                let radius = if k == 0 { 4.0 } else { 0.5 + 2.0 * rng.next_f64() };
                let center = if k == 0 { DVec3::new(3.0, -2.0, 9.0) } else { DVec3::new(xy.x, xy.y, z) };
                let spec = DropSpec { sphere: Sphere { center, radius }, ior: 1.333 };
                let velocity_mm_s = DVec3::new(300.0 * (rng.next_f64() - 0.5), 6000.0 * rng.next_f64(), 0.0);
                let shape = (k % 2 == 1).then(|| {
                    let profile = crate::shape::Shape::Raindrop { diameter_mm: Some(2.0 * radius) }.profile(radius);
                    let axis = (-velocity_mm_s).normalize();
                    DropShape { profile: std::sync::Arc::new(profile.unwrap()), axis, needle: None }
                });
                RenderDrop { velocity_mm_s, shape, ..RenderDrop::still(spec) }
            })
            .collect();
        let bins = TileBins::new(&config, &drops);
        let all: Vec<u32> = (0..drops.len() as u32).collect();
        let (mut candidates, mut met, mut kept) = (Vec::new(), 0, 0);
        let half = config.exposure_s / 2.0;
        for y in 0..config.height {
            for x in 0..config.width {
                bins.candidates_into(x, y, &mut candidates);
                kept += candidates.len();
                for (dx, dy, t) in [-0.5, 0.0, 0.5]
                    .into_iter()
                    .flat_map(|d| [(d, -0.5), (d, 0.0), (d, 0.5)])
                    .flat_map(|(dx, dy)| [-half, 0.0, half].map(|t| (dx, dy, t)))
                {
                    let dir = camera.ray_of_pixel(DVec2::new(f64::from(x) + dx, f64::from(y) + dy));
                    for aperture in [(0.5, 0.5), (0.0, 0.5), (0.999, 0.999), (0.25, 0.0)] {
                        let ray = lens.map_or(Ray { origin: DVec3::ZERO, dir }, |l| l.ray(dir, aperture));
                        let exact = |&i: &u32| drops[i as usize].meet_exactly(&ray, drops[i as usize].sphere_at(t));
                        let want = all
                            .iter()
                            .filter_map(|i| exact(i).map(|(_, t)| (*i as usize, t)))
                            .min_by(|a, b| a.1.total_cmp(&b.1));
                        let got = nearest_drop(&ray, t, &candidates, &drops).map(|(i, _, t)| (i, t));
                        assert_eq!(got, want, "pixel ({x}, {y}) + ({dx}, {dy}) at {t} s, aperture {aperture:?}");
                        met += usize::from(want.is_some());
                    }
                }
            }
        }
        // Most rays meet a drop (the near one covers much of the image), and most pixels skip most drops.
        let pixels = (config.width * config.height) as usize;
        assert!(met > pixels * 36 / 4, "{met} rays met drops");
        assert!(kept < pixels * drops.len() / 4, "{kept} candidates for {pixels} pixels and {} drops", drops.len());
    }
}
