//! Which effects a scene calls for: a visibility estimate per effect, in 8-bit output code values, and the
//! choice `effects = "auto"` makes from them (or an explicit list), reported with reasons.
//!
//! The estimates come from a pilot: the exact tracer at 3 × 3 rays per pixel over every pixel of every drop
//! (a stride over the interior of drops larger than 4096 pixels), each path's contribution kept apart. They
//! are kept in two parts: the interior, pixels wholly inside the part of the drop the main job trusts
//! (T(s) ≥ 0.25, the default trust floor of [`crate::radiometry::Correction`]), which decides; and the rim
//! outside it, where T → 0 and the pixels mix the drop with what is behind it, which is reported. (In front
//! of a light box the specular reflection lights a ring under a pixel wide at the very rim: real, reported,
//! and no reason to simulate it for the drop's image.) An effect's estimate is
//! the largest change it makes to any pilot pixel, |code(with) − code(without)| with code(L) = 255·sRGB(E·L)
//! at the output exposure E. Suns are far smaller than a pilot's rays can find, so each sun is also solved for
//! analytically: for every path, the impact parameter s at which the path exits towards the sun (a 1D root of
//! the path's polar angle), its transfer there, and the fraction of a pixel its image covers,
//! Ω_sun · β² s / (sin g |dg/ds|) · f² (capped at 1: the rainbow caustic, where dg/ds = 0, fills a pixel).
//!
//! - specular, internal (per N): the contribution on top of the refracted image;
//! - polarization: exact against scalar transfer over all simulated paths;
//! - dispersion: 8 wavelengths against one index over refraction and internal paths; for a sun, the glint's
//!   estimate times the red–blue separation of its image in pixels (up to 1);
//! - defocus and motion blur: the blur b in pixels (the circle of confusion's diameter; the distance a drop
//!   moves during the exposure) times the contrast C of what it blurs, C·min(1, b/2) (a b-pixel blur moves an
//!   edge of contrast C by about C·b/2 in the pixel it crosses), and only when b ≥ 0.5 px (`docs/PHYSICS.md`
//!   section 8: below half a pixel there is no streak). C is the largest code difference across a drop's
//!   edge; for defocus also the largest between neighbouring texels of planes and of the environment map.
//!
//! Refraction is the drop's image and is always simulated under `auto`.

use crate::drop::DropFrame;
use crate::image_buf::LinearImage;
use crate::optics::{
    deflection_internal, deflection_refraction, internal_transfer, specular_transfer, trace, PathKind, Polarization,
    Ray,
};
use crate::radiometry::srgb::linear_to_srgb;
use crate::render::drop_image::{RenderConfig, RenderDrop};
use crate::render::environment::{EnvironmentMap, SunLight};
use crate::render::spectrum::{ior_at, visible_samples};
use crate::render::world::{PlaneTexture, World};
use glam::{DVec2, DVec3};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// An effect the renderer can simulate.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Effect {
    /// The refracted path: the drop's image of the scene.
    Refraction,
    /// The front-surface reflection.
    Specular,
    /// Internal reflections, N = 1..=max_internal.
    Internal,
    /// Water's wavelength-dependent index (drops with `dispersion = true`).
    Dispersion,
    /// Exact (polarized) Fresnel transfer instead of the scalar one.
    Polarization,
    /// The thin lens's circle of confusion.
    Defocus,
    /// Drops moving during the exposure.
    MotionBlur,
}

impl Effect {
    /// Every effect, in report order.
    pub const ALL: [Effect; 7] = [
        Effect::Refraction,
        Effect::Specular,
        Effect::Internal,
        Effect::Dispersion,
        Effect::Polarization,
        Effect::Defocus,
        Effect::MotionBlur,
    ];

    /// The scene file's name of the effect (serde's, `rename_all = "snake_case"`: a test holds them equal).
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Effect::Refraction => "refraction",
            Effect::Specular => "specular",
            Effect::Internal => "internal",
            Effect::Dispersion => "dispersion",
            Effect::Polarization => "polarization",
            Effect::Defocus => "defocus",
            Effect::MotionBlur => "motion_blur",
        }
    }
}

/// How the effects are chosen.
#[derive(Clone, Debug, PartialEq)]
pub enum EffectChoice {
    /// Simulate an effect when its estimate reaches `threshold` code values.
    Auto {
        /// 8-bit output code values.
        threshold: f64,
    },
    /// Simulate exactly these.
    List(Vec<Effect>),
}

/// One line of the effects report.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct EffectReport {
    /// The effect.
    pub effect: Effect,
    /// Whether the render simulates it.
    pub simulated: bool,
    /// Its visibility estimate, 8-bit output code values.
    pub estimate: f64,
    /// The physical size behind the estimate, where there is one (blur in pixels, per-N estimates, ...).
    pub detail: String,
    /// Why it is (not) simulated.
    pub reason: String,
}

/// The estimates of the light paths over one part of the drops, code values.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PathEstimates {
    /// The brightest refracted pilot pixel.
    pub refraction: f64,
    /// Specular reflection.
    pub specular: f64,
    /// Internal reflection N = index + 1.
    pub internal: Vec<f64>,
    /// Dispersion; 0 when no drop disperses.
    pub dispersion: f64,
    /// Exact against scalar Fresnel transfer.
    pub polarization: f64,
}

impl PathEstimates {
    /// All zero, with `max_internal` internal orders.
    fn blank(max_internal: u32) -> Self {
        Self { internal: vec![0.0; max_internal as usize], ..Self::default() }
    }

    /// Raises the estimates to what the pilot pixel `px` shows (dispersion only for a dispersing drop).
    fn add_pixel(&mut self, px: &PilotPixel, disperses: bool, exposure: f64) {
        let base = px.refraction;
        self.refraction = self.refraction.max((0..3).map(|c| code(base[c], exposure)).fold(0.0, f64::max));
        self.specular = self.specular.max(change(base, add(base, px.specular), exposure));
        for (estimate, internal) in self.internal.iter_mut().zip(&px.internal) {
            *estimate = estimate.max(change(base, add(base, *internal), exposure));
        }
        self.polarization = self.polarization.max(change(px.all_scalar(), px.all_exact(), exposure));
        if disperses {
            let plain = px.internal.iter().fold(px.refraction, |a, b| add(a, *b));
            self.dispersion = self.dispersion.max(change(plain, px.dispersed, exposure));
        }
    }
}

/// A blur's visibility estimate and its size.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BlurEstimate {
    /// Code values: the contrast it smears times min(1, size/2), 0 below half a pixel.
    pub estimate: f64,
    /// The largest blur, pixels (the circle of confusion's diameter; the longest streak).
    pub size_px: f64,
}

/// The visibility estimates of a scene (see the module documentation).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Estimates {
    /// Over the pixels wholly inside the part of each drop the main job trusts (T(s) ≥ 0.25): these decide.
    pub interior: PathEstimates,
    /// Over the rest of each drop's pixels: the rim, where T < 0.25 and the pixels mix the drop with what is
    /// behind it. Reported, not deciding.
    pub rim: PathEstimates,
    /// Defocus: the largest circle of confusion (0 without a lens).
    pub defocus: BlurEstimate,
    /// Motion blur: the longest streak (0 for an instant).
    pub motion_blur: BlurEstimate,
}

/// The largest number of drops the pilot visits (the largest in the image); the rest are like them.
const MAX_PILOT_DROPS: usize = 256;
/// Pilot pixels per drop, at most (a stride keeps big drops cheap).
const MAX_PILOT_PIXELS: f64 = 4096.0;

/// 8-bit code value of linear radiance `l` at exposure `exposure`.
fn code(l: f64, exposure: f64) -> f64 {
    255.0 * f64::from(linear_to_srgb((l * exposure).clamp(0.0, 1.0) as f32))
}

/// The largest per-channel code change from `base` to `with`.
fn change(base: [f64; 3], with: [f64; 3], exposure: f64) -> f64 {
    (0..3).map(|c| (code(with[c], exposure) - code(base[c], exposure)).abs()).fold(0.0, f64::max)
}

fn add(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

fn scaled(a: [f32; 3], k: f64) -> [f64; 3] {
    a.map(|v| f64::from(v) * k)
}

/// Per-path radiance of one pilot pixel (averaged over its rays).
#[derive(Clone, Default)]
struct PilotPixel {
    refraction: [f64; 3],
    refraction_scalar: [f64; 3],
    specular: [f64; 3],
    internal: Vec<[f64; 3]>,
    internal_scalar: Vec<[f64; 3]>,
    dispersed: [f64; 3],
}

impl PilotPixel {
    fn all_exact(&self) -> [f64; 3] {
        self.internal.iter().fold(add(self.refraction, self.specular), |a, b| add(a, *b))
    }
    fn all_scalar(&self) -> [f64; 3] {
        self.internal_scalar.iter().fold(add(self.refraction_scalar, self.specular), |a, b| add(a, *b))
    }
}

/// Traces one pilot ray through `drop` along every path, adding each contribution × `weight` into `acc`.
fn pilot_ray(
    ray: &Ray,
    drop: &RenderDrop,
    max_internal: u32,
    dispersion: bool,
    world: &World,
    weight: f64,
    acc: &mut PilotPixel,
) {
    let sphere = drop.spec.sphere;
    let Some(hit) = sphere.intersect(ray) else { return };
    let (s, mu) = (hit.impact, drop.spec.ior);
    let seen = |kind: PathKind, ior: f64| -> [f64; 3] {
        trace(ray, &sphere, ior, kind).map_or([0.0; 3], |p| world.trace(p.exit, p.exit_dir).radiance.map(f64::from))
    };
    let acc_into = |dst: &mut [f64; 3], l: [f64; 3], k: f64| {
        for (d, v) in dst.iter_mut().zip(l) {
            *d += weight * k * v;
        }
    };
    let refr = seen(PathKind::Refraction, mu);
    acc_into(&mut acc.refraction, refr, internal_transfer(s, mu, 0, Polarization::Exact));
    acc_into(&mut acc.refraction_scalar, refr, internal_transfer(s, mu, 0, Polarization::Scalar));
    acc_into(&mut acc.specular, seen(PathKind::Specular, mu), specular_transfer(s, mu));
    for n in 1..=max_internal {
        let l = seen(PathKind::Internal(n), mu);
        acc_into(&mut acc.internal[n as usize - 1], l, internal_transfer(s, mu, n, Polarization::Exact));
        acc_into(&mut acc.internal_scalar[n as usize - 1], l, internal_transfer(s, mu, n, Polarization::Scalar));
    }
    if dispersion {
        for w in visible_samples(8) {
            let ior = ior_at(mu, w.wavelength_nm);
            for n in 0..=max_internal {
                let kind = if n == 0 { PathKind::Refraction } else { PathKind::Internal(n) };
                let l = seen(kind, ior);
                let t = internal_transfer(s, ior, n, Polarization::Exact);
                for ((d, colour), v) in acc.dispersed.iter_mut().zip(w.rgb_weight).zip(l) {
                    *d += weight * t * colour * v;
                }
            }
        }
    }
}

/// The impact parameter beyond which the refraction's transmittance T(s) falls below the main job's trust
/// floor (0.25, [`crate::radiometry::Correction`]): T decreases monotonically from the centre to 0 at the rim.
#[must_use]
pub fn trusted_impact(ior: f64) -> f64 {
    let floor = crate::radiometry::Correction::default().min_transmittance;
    let above_floor = |s: f64| Some(internal_transfer(s, ior, 0, Polarization::Exact) - floor);
    crate::numeric::bisect(above_floor, (0.0, 1.0), 1.0 - floor).0
}

/// A drop's image: centre and radius, pixels.
struct Disc {
    center: DVec2,
    radius_px: f64,
}

/// The drop's silhouette as a circle: the fitted one when the main job could measure it, else (drops under
/// its 2-px minimum, the rain's) the projected centre and f·tan β.
fn image_disc(frame: &DropFrame, camera: &crate::camera::Intrinsics) -> Option<Disc> {
    if let Some(c) = frame.silhouette_circle(camera) {
        return Some(Disc { center: c.center, radius_px: c.radius_px });
    }
    let c = frame.center * frame.radius;
    (c.z > 0.0).then(|| Disc {
        center: DVec2::new(camera.fx * c.x / c.z + camera.cx, camera.fy * c.y / c.z + camera.cy),
        radius_px: camera.fx.max(camera.fy) * frame.beta.tan(),
    })
}

/// The suns of an environment.
fn suns(env: &EnvironmentMap) -> &[SunLight] {
    match env {
        EnvironmentMap::WithLights { lights, .. } => lights,
        _ => &[],
    }
}

/// The polar angle g(s) ∈ [0, π] from the drop's axis of the scene direction `kind` samples at impact s.
fn polar_angle(kind: PathKind, s: f64, ior: f64) -> f64 {
    let d = match kind {
        PathKind::Specular => PI - 2.0 * s.clamp(0.0, 1.0).asin(),
        PathKind::Refraction => deflection_refraction(s, ior),
        PathKind::Internal(n) => deflection_internal(s, ior, n),
    };
    d.cos().clamp(-1.0, 1.0).acos()
}

/// Impact parameters s ∈ (0, 1) at which `kind` samples the polar angle `theta` (every root, by a scan and
/// bisection).
fn impacts_towards(kind: PathKind, theta: f64, ior: f64) -> Vec<f64> {
    const STEPS: usize = 2048;
    let grid = std::iter::once(1e-9).chain((1..=STEPS).map(|k| (k as f64 / STEPS as f64).min(1.0 - 1e-12)));
    crate::numeric::scan_roots(grid, |s| Some(polar_angle(kind, s, ior) - theta))
}

/// A sun's image through `kind` at impact s: the fraction of a pixel it covers.
fn glint_fraction(kind: PathKind, s: f64, ior: f64, beta: f64, sun: &SunLight, focal_px: f64) -> f64 {
    let h = 1e-7;
    let (a, b) = ((s - h).max(1e-9), (s + h).min(1.0 - 1e-12));
    let slope = ((polar_angle(kind, b, ior) - polar_angle(kind, a, ior)) / (b - a)).abs();
    let g = polar_angle(kind, s, ior);
    let spread = g.sin() * slope;
    let omega_sun = 2.0 * PI * (1.0 - sun.angular_radius.cos());
    let magnification = beta * beta * s.max(h) / spread;
    if !(magnification.is_finite()) {
        return 1.0;
    }
    (omega_sun * magnification * focal_px * focal_px).min(1.0)
}

/// The visibility estimates of `drops` in `world` rendered with (at most) `full` at output exposure
/// `exposure`; `background` is what the camera sees around the drops when given.
#[must_use]
pub fn estimate(
    full: &RenderConfig,
    drops: &[RenderDrop],
    world: &World,
    background: Option<&LinearImage>,
    exposure: f64,
) -> Estimates {
    let blank = PathEstimates::blank(full.max_internal);
    let mut est = Estimates { interior: blank.clone(), rim: blank, ..Estimates::default() };
    let mut edge_contrast: f64 = 0.0;
    for visit in pilot_visits(full, drops) {
        let pilot = DropPilot::new(&visit, &drops[visit.index], full, world);
        let base_mean = pilot.scan_pixels(exposure, &mut est);
        edge_contrast = edge_contrast.max(pilot.edge_contrast(background, exposure));
        pilot.sun_glints(base_mean, exposure, &mut est);
    }
    est.motion_blur = motion_blur(full, drops, edge_contrast);
    est.defocus = defocus(full, drops, world, edge_contrast, exposure);
    est
}

/// A drop the pilot visits: its index in the scene, its image and its frame.
struct PilotVisit {
    index: usize,
    disc: Disc,
    frame: DropFrame,
}

/// The drops whose image meets the frame, the largest in the image first, at most [`MAX_PILOT_DROPS`].
fn pilot_visits(full: &RenderConfig, drops: &[RenderDrop]) -> Vec<PilotVisit> {
    let camera = &full.camera;
    let mut visits: Vec<PilotVisit> = drops
        .iter()
        .enumerate()
        .filter_map(|(index, d)| {
            let frame = DropFrame::from_sphere(d.spec.sphere.center, d.spec.sphere.radius).ok()?;
            let disc = image_disc(&frame, camera)?;
            let inside = disc.center.x + disc.radius_px >= 0.0
                && disc.center.y + disc.radius_px >= 0.0
                && disc.center.x - disc.radius_px <= f64::from(full.width)
                && disc.center.y - disc.radius_px <= f64::from(full.height);
            inside.then_some(PilotVisit { index, disc, frame })
        })
        .collect();
    visits.sort_by(|a, b| b.disc.radius_px.total_cmp(&a.disc.radius_px));
    visits.truncate(MAX_PILOT_DROPS);
    visits
}

/// The pilot of one drop: what it needs to trace pilot pixels and to sort them into interior and rim.
struct DropPilot<'a> {
    drop: &'a RenderDrop,
    disc: &'a Disc,
    frame: &'a DropFrame,
    full: &'a RenderConfig,
    world: &'a World,
    /// Pixels whose footprint (half-diagonal 0.71 px) lies within s_trust · r of the centre are interior:
    /// T(s) ≥ 0.25 for s ≤ s_trust.
    interior_radius: f64,
    /// Only every `stride`-th interior pixel in x and y is traced (at most [`MAX_PILOT_PIXELS`] per drop).
    stride: i64,
}

impl<'a> DropPilot<'a> {
    fn new(visit: &'a PilotVisit, drop: &'a RenderDrop, full: &'a RenderConfig, world: &'a World) -> Self {
        let r = visit.disc.radius_px;
        let interior_radius = trusted_impact(drop.spec.ior) * r - std::f64::consts::FRAC_1_SQRT_2;
        let stride = ((PI * r * r / MAX_PILOT_PIXELS).sqrt().ceil()).max(1.0) as i64;
        Self { drop, disc: &visit.disc, frame: &visit.frame, full, world, interior_radius, stride }
    }

    /// The pilot pixel at `p`: 3 × 3 rays, every path kept apart.
    fn pixel_at(&self, p: DVec2) -> PilotPixel {
        let n = self.full.max_internal as usize;
        let mut acc =
            PilotPixel { internal: vec![[0.0; 3]; n], internal_scalar: vec![[0.0; 3]; n], ..PilotPixel::default() };
        for j in 0..3 {
            for k in 0..3 {
                let offset = DVec2::new(f64::from(k) - 1.0, f64::from(j) - 1.0) / 3.0;
                let ray = Ray { origin: DVec3::ZERO, dir: self.full.camera.ray_of_pixel(p + offset) };
                pilot_ray(
                    &ray,
                    self.drop,
                    self.full.max_internal,
                    self.drop.disperses,
                    self.world,
                    1.0 / 9.0,
                    &mut acc,
                );
            }
        }
        acc
    }

    /// Traces the drop's pilot pixels into `est` (interior or rim) and returns the mean refracted radiance
    /// of the interior ones (what a glint adds to).
    fn scan_pixels(&self, exposure: f64, est: &mut Estimates) -> [f64; 3] {
        let (c, r) = (self.disc.center, self.disc.radius_px);
        let (w, h) = (f64::from(self.full.width), f64::from(self.full.height));
        let (x0, x1) = ((c.x - r - 1.0).floor().max(0.0) as i64, (c.x + r + 1.0).ceil().min(w - 1.0) as i64);
        let (y0, y1) = ((c.y - r - 1.0).floor().max(0.0) as i64, (c.y + r + 1.0).ceil().min(h - 1.0) as i64);
        let mut base_sum = [0.0; 3];
        let mut count = 0.0;
        for y in y0..=y1 {
            for x in x0..=x1 {
                let p = DVec2::new(x as f64, y as f64);
                let d = (p - c).length();
                if d - std::f64::consts::FRAC_1_SQRT_2 >= r {
                    continue; // off the drop
                }
                let interior = d <= self.interior_radius;
                if interior && (x % self.stride != 0 || y % self.stride != 0) {
                    continue;
                }
                let px = self.pixel_at(p);
                if interior {
                    base_sum = add(base_sum, px.refraction);
                    count += 1.0;
                }
                let bucket = if interior { &mut est.interior } else { &mut est.rim };
                bucket.add_pixel(&px, self.drop.disperses, exposure);
            }
        }
        if count > 0.0 {
            base_sum.map(|v| v / count)
        } else {
            [0.0; 3]
        }
    }

    /// The largest code change across the drop's silhouette: just inside against just outside, at 32
    /// points around it (outside: the background photo when given, else the world).
    fn edge_contrast(&self, background: Option<&LinearImage>, exposure: f64) -> f64 {
        let (c, r) = (self.disc.center, self.disc.radius_px);
        let mut contrast: f64 = 0.0;
        for k in 0..32 {
            let t = f64::from(k) / 32.0 * 2.0 * PI;
            let dir = DVec2::new(t.cos(), t.sin());
            let p_in = c + dir * (r - 1.0).max(0.0);
            let p_out = c + dir * (r + 1.5);
            let inside = self.pixel_at(p_in).all_exact();
            let outside = match background {
                Some(b) if p_out.x >= 0.0 && p_out.y >= 0.0 => {
                    let (x, y) =
                        ((p_out.x.round() as u32).min(b.width - 1), (p_out.y.round() as u32).min(b.height - 1));
                    let v = b.get(x, y);
                    [f64::from(v[0]), f64::from(v[1]), f64::from(v[2])]
                }
                _ => self.world.trace(DVec3::ZERO, self.full.camera.ray_of_pixel(p_out)).radiance.map(f64::from),
            };
            contrast = contrast.max(change(outside, inside, exposure));
        }
        contrast
    }

    /// Every sun's glint along every path, analytically, on top of `base_mean`, into `est`.
    fn sun_glints(&self, base_mean: [f64; 3], exposure: f64, est: &mut Estimates) {
        let r = self.disc.radius_px;
        let axis = self.frame.axis();
        let s_interior = if r > 0.0 { self.interior_radius / r } else { 0.0 };
        for sun in suns(&self.world.environment) {
            let theta = crate::geometry::angle_between(axis, sun.direction);
            let mut paths = vec![(PathKind::Refraction, 0u32)];
            paths.push((PathKind::Specular, 0));
            paths.extend((1..=self.full.max_internal).map(|n| (PathKind::Internal(n), n)));
            for (kind, n) in paths {
                for s in impacts_towards(kind, theta, self.drop.spec.ior) {
                    let bucket = if s <= s_interior { &mut est.interior } else { &mut est.rim };
                    self.add_glint(Glint { sun, kind, n, s, theta }, base_mean, exposure, bucket);
                }
            }
        }
    }

    /// One glint's estimates: its path's, polarization's and dispersion's.
    fn add_glint(&self, g: Glint<'_>, base_mean: [f64; 3], exposure: f64, bucket: &mut PathEstimates) {
        let (mu, s, kind) = (self.drop.spec.ior, g.s, g.kind);
        let beta = self.frame.sin_beta.asin();
        let focal_px = self.full.camera.fx.max(self.full.camera.fy);
        let transfer = match kind {
            PathKind::Specular => specular_transfer(s, mu),
            _ => internal_transfer(s, mu, g.n, Polarization::Exact),
        };
        let frac = glint_fraction(kind, s, mu, beta, g.sun, focal_px);
        let glint = scaled(g.sun.radiance, transfer * frac);
        let visible = change(base_mean, add(base_mean, glint), exposure);
        match kind {
            PathKind::Specular => bucket.specular = bucket.specular.max(visible),
            PathKind::Internal(n) => {
                bucket.internal[n as usize - 1] = bucket.internal[n as usize - 1].max(visible);
            }
            PathKind::Refraction => bucket.refraction = bucket.refraction.max(visible),
        }
        if kind == PathKind::Specular {
            return;
        }
        let scalar = scaled(g.sun.radiance, internal_transfer(s, mu, g.n, Polarization::Scalar) * frac);
        bucket.polarization = bucket.polarization.max(change(add(base_mean, scalar), add(base_mean, glint), exposure));
        if self.drop.disperses {
            let red = impacts_towards(kind, g.theta, ior_at(mu, 650.0));
            let blue = impacts_towards(kind, g.theta, ior_at(mu, 450.0));
            let separation =
                red.iter().flat_map(|a| blue.iter().map(move |b| (a - b).abs())).fold(f64::INFINITY, f64::min)
                    * self.disc.radius_px;
            bucket.dispersion = bucket.dispersion.max(visible * separation.min(1.0));
        }
    }
}

/// A sun's image through one path of a drop: where the path exits towards it.
#[derive(Clone, Copy)]
struct Glint<'a> {
    sun: &'a SunLight,
    kind: PathKind,
    /// Internal reflections of the path (0 for refraction and specular).
    n: u32,
    /// The impact parameter where the path exits towards the sun.
    s: f64,
    /// The sun's angle from the drop's axis, radians.
    theta: f64,
}

/// Blur of an edge of contrast `contrast` (code values) by `blur_px` pixels: C·min(1, b/2), 0 below half a
/// pixel.
fn blur_estimate(contrast: f64, blur_px: f64) -> f64 {
    if blur_px >= 0.5 {
        contrast * (blur_px / 2.0).min(1.0)
    } else {
        0.0
    }
}

/// Motion blur: the longest streak of any drop over the exposure, against the drops' edge contrast.
fn motion_blur(full: &RenderConfig, drops: &[RenderDrop], edge_contrast: f64) -> BlurEstimate {
    if !(full.exposure_s > 0.0) {
        return BlurEstimate::default();
    }
    let camera = &full.camera;
    let project = |p: DVec3| DVec2::new(camera.fx * p.x / p.z + camera.cx, camera.fy * p.y / p.z + camera.cy);
    let streak = drops
        .iter()
        .filter_map(|d| {
            let (a, b) = (d.sphere_at(-full.exposure_s / 2.0).center, d.sphere_at(full.exposure_s / 2.0).center);
            (a.z > 0.0 && b.z > 0.0).then(|| (project(a) - project(b)).length())
        })
        .fold(0.0, f64::max);
    BlurEstimate { estimate: blur_estimate(edge_contrast, streak), size_px: streak }
}

/// Defocus: drops (their edge contrast), planes and the environment map (their texel contrast) through the
/// lens, the worst of each.
fn defocus(
    full: &RenderConfig,
    drops: &[RenderDrop],
    world: &World,
    edge_contrast: f64,
    exposure: f64,
) -> BlurEstimate {
    let Some(lens) = full.lens else { return BlurEstimate::default() };
    let f = full.camera.fx.max(full.camera.fy);
    let mut worst = BlurEstimate::default();
    let mut consider = |contrast: f64, blur: f64| {
        worst = BlurEstimate {
            estimate: worst.estimate.max(blur_estimate(contrast, blur)),
            size_px: worst.size_px.max(blur),
        };
    };
    for d in drops {
        consider(edge_contrast, lens.blur_diameter_px(f, d.spec.sphere.center.z));
    }
    for p in &world.planes {
        let blur = p.corners().iter().map(|c| lens.blur_diameter_px(f, c.z.max(1e-9))).fold(0.0, f64::max);
        let contrast = match &p.texture {
            PlaneTexture::Constant(c) => {
                change(world.environment.radiance(p.center.normalize()).map(f64::from), scaled(*c, 1.0), exposure)
            }
            PlaneTexture::Image { image, scale } => texel_contrast(image, f64::from(*scale), exposure),
        };
        consider(contrast, blur);
    }
    if let EnvironmentMap::Equirect { map, scale, .. } = environment_base(&world.environment) {
        consider(texel_contrast(map, f64::from(*scale), exposure), lens.blur_diameter_px(f, f64::INFINITY));
    }
    worst
}

fn environment_base(env: &EnvironmentMap) -> &EnvironmentMap {
    match env {
        EnvironmentMap::WithLights { base, .. } => environment_base(base),
        other => other,
    }
}

/// The largest code difference between horizontally or vertically neighbouring texels (on a grid of at most
/// 256 × 256 probes).
fn texel_contrast(image: &LinearImage, scale: f64, exposure: f64) -> f64 {
    let (w, h) = (image.width, image.height);
    let (sx, sy) = ((w / 256).max(1), (h / 256).max(1));
    let rgb = |x: u32, y: u32| {
        let p = image.get(x, y);
        [f64::from(p[0]) * scale, f64::from(p[1]) * scale, f64::from(p[2]) * scale]
    };
    let mut worst: f64 = 0.0;
    for y in (0..h).step_by(sy as usize) {
        for x in (0..w).step_by(sx as usize) {
            if x + 1 < w {
                worst = worst.max(change(rgb(x, y), rgb(x + 1, y), exposure));
            }
            if y + 1 < h {
                worst = worst.max(change(rgb(x, y), rgb(x, y + 1), exposure));
            }
        }
    }
    worst
}

/// The configuration to render and the report: `full` cut down to the effects `choice` calls for.
#[must_use]
pub fn choose(
    full: &RenderConfig,
    est: &Estimates,
    choice: &EffectChoice,
    any_dispersing: bool,
) -> (RenderConfig, Vec<EffectReport>) {
    let mut config = full.clone();
    let mut reports = Vec::new();
    let fmt_estimate = |e: f64| format!("{e:.3}");
    for effect in Effect::ALL {
        let (estimate, detail, possible) = match effect {
            Effect::Refraction => (
                est.interior.refraction,
                format!("brightest refracted pixel; rim {}", fmt_estimate(est.rim.refraction)),
                Ok(()),
            ),
            Effect::Specular => (est.interior.specular, format!("rim {}", fmt_estimate(est.rim.specular)), Ok(())),
            Effect::Internal => (
                est.interior.internal.iter().copied().fold(0.0, f64::max),
                est.interior
                    .internal
                    .iter()
                    .zip(&est.rim.internal)
                    .enumerate()
                    .map(|(n, (e, rim))| format!("N={}: {} (rim {})", n + 1, fmt_estimate(*e), fmt_estimate(*rim)))
                    .collect::<Vec<_>>()
                    .join(", "),
                if full.max_internal == 0 { Err("max_internal = 0") } else { Ok(()) },
            ),
            Effect::Dispersion => (
                est.interior.dispersion,
                format!("rim {}", fmt_estimate(est.rim.dispersion)),
                if any_dispersing { Ok(()) } else { Err("no drop has dispersion = true") },
            ),
            Effect::Polarization => (
                est.interior.polarization,
                format!("exact against scalar Fresnel transfer; rim {}", fmt_estimate(est.rim.polarization)),
                Ok(()),
            ),
            Effect::Defocus => (
                est.defocus.estimate,
                format!("circle of confusion up to {:.3} px", est.defocus.size_px),
                if full.lens.is_some() { Ok(()) } else { Err("the camera has no f_number and focus_mm") },
            ),
            Effect::MotionBlur => (
                est.motion_blur.estimate,
                format!("streaks up to {:.3} px", est.motion_blur.size_px),
                if full.exposure_s > 0.0 { Ok(()) } else { Err("the camera's exposure_s is 0") },
            ),
        };
        let (simulated, reason) = match (choice, possible) {
            (_, Err(why)) => (false, format!("nothing to simulate: {why}")),
            (EffectChoice::List(list), Ok(())) => {
                let on = list.contains(&effect);
                (on, if on { "listed".to_owned() } else { "not listed".to_owned() })
            }
            (EffectChoice::Auto { .. }, Ok(())) if effect == Effect::Refraction => {
                (true, "the drop's image: always simulated".to_owned())
            }
            (EffectChoice::Auto { threshold }, Ok(())) => {
                let blur_too_small = match effect {
                    Effect::Defocus => est.defocus.size_px < 0.5,
                    Effect::MotionBlur => est.motion_blur.size_px < 0.5,
                    _ => false,
                };
                if blur_too_small {
                    (false, "blur below half a pixel".to_owned())
                } else if estimate >= *threshold {
                    (true, format!("estimate {} ≥ threshold {threshold}", fmt_estimate(estimate)))
                } else {
                    (false, format!("estimate {} < threshold {threshold}", fmt_estimate(estimate)))
                }
            }
        };
        match effect {
            Effect::Refraction => config.refraction = simulated,
            Effect::Specular => config.specular = simulated,
            Effect::Internal => {
                config.max_internal = match (simulated, choice) {
                    (false, _) => 0,
                    (true, EffectChoice::Auto { threshold }) => {
                        est.interior.internal.iter().rposition(|e| e >= threshold).map_or(0, |i| i as u32 + 1)
                    }
                    (true, EffectChoice::List(_)) => full.max_internal,
                };
            }
            Effect::Dispersion => config.wavelengths = if simulated { visible_samples(8) } else { Vec::new() },
            Effect::Polarization => {
                config.polarization = if simulated { Polarization::Exact } else { Polarization::Scalar };
            }
            Effect::Defocus => config.lens = if simulated { full.lens } else { None },
            Effect::MotionBlur => config.exposure_s = if simulated { full.exposure_s } else { 0.0 },
        }
        let detail = if effect == Effect::Internal && simulated {
            format!("{detail}; simulated N = 1..{}", config.max_internal)
        } else {
            detail
        };
        reports.push(EffectReport { effect, simulated, estimate, detail, reason });
    }
    (config, reports)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn effect_names_are_serdes_and_read_back() {
        for e in Effect::ALL {
            assert_eq!(serde_json::to_value(e).unwrap(), serde_json::Value::from(e.name()), "{e:?}");
            assert_eq!(serde_json::from_value::<Effect>(e.name().into()).unwrap(), e);
        }
        assert!(serde_json::from_value::<Effect>("bloom".into()).is_err());
    }

    #[test]
    fn the_trusted_impact_is_where_t_meets_the_floor() {
        let floor = crate::radiometry::Correction::default().min_transmittance;
        for ior in [1.333, 1.49, 2.0] {
            let s = trusted_impact(ior);
            assert!(internal_transfer(s, ior, 0, Polarization::Exact) >= floor, "μ {ior}");
            let next = s + 4.0 * f64::EPSILON;
            assert!(internal_transfer(next, ior, 0, Polarization::Exact) < floor, "μ {ior}: {s} is the edge");
        }
    }
}
