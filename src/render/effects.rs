//! Which effects a scene calls for: a visibility estimate per effect, in 8-bit output code values, and the
//! choice `effects = "auto"` makes from them (or an explicit list), reported with reasons.
//!
//! The estimates come from a pilot: the exact tracer at 3 × 3 rays per pixel over every pixel of every drop
//! (a stride over the interior of drops larger than 4096 pixels), each path's contribution kept apart. They
//! are kept in two parts: the interior, pixels wholly inside the part of the drop the main job trusts
//! (where [`crate::radiometry::Correction`]'s default trust, with the default kernel, is above 0: for a
//! sphere the disc s ≤ s_trust; for a shaped drop every pixel all of whose rays' refraction paths are
//! trusted, by their own T and R and the map's own sampling density, as an undistorted view of it trusts
//! them), which decides; and the rim outside it, where T → 0 and the pixels mix the drop with what is
//! behind it, which is reported. (In front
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
    deflection_internal, deflection_refraction, internal_tail, internal_transfer, specular_transfer, trace_paths,
    PathKind, Polarization, Ray,
};
use crate::radiometry::srgb::linear_to_srgb;
use crate::render::drop_image::{RenderConfig, RenderDrop};
use crate::render::environment::{EnvironmentMap, SunLight};
use crate::render::pilot_shaped::{shaped_pilot_ray, PilotRay};
use crate::render::shaped_glints::{GlintSearch, ShapedGlint};
use crate::render::spectrum::{ior_at, visible_samples};
use crate::render::tiles::touches_image;
use crate::render::world::{PlaneTexture, World};
use crate::shape::model::ForwardMap;
use crate::shape::ShapedDrop;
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
    /// The pilot pixels traced in this part of the drops (every `stride`-th of a large drop's interior).
    pub pixels: usize,
    /// The brightest refracted pilot pixel.
    pub refraction: f64,
    /// Specular reflection.
    pub specular: f64,
    /// Internal reflection N = index + 1, each order alone (pilot pixels and sun glints).
    pub internal: Vec<f64>,
    /// What simulating only N = 1..=M leaves out, index M (0 ..= the orders estimated): everything the orders
    /// past M add, the estimated ones together and the closed-form tail past the last
    /// ([`crate::optics::internal_tail`] times the brightest radiance those paths can see), code values.
    pub internal_left_out: Vec<f64>,
    /// The sun glints of each order (summed into `internal_left_out` by [`PathEstimates::finish`]).
    glints: Vec<f64>,
    /// The bound on the sun glints past the last estimated order.
    glint_tail: f64,
    /// Dispersion; 0 when no drop disperses.
    pub dispersion: f64,
    /// Exact against scalar Fresnel transfer.
    pub polarization: f64,
}

impl PathEstimates {
    /// All zero, with `orders` internal orders.
    fn blank(orders: u32) -> Self {
        let n = orders as usize;
        Self { internal: vec![0.0; n], internal_left_out: vec![0.0; n + 1], glints: vec![0.0; n], ..Self::default() }
    }

    /// Adds the sun glints of the orders past each M to what the pilot pixels leave out (concavity of the
    /// code curve makes the sum of the separate changes a bound on the change of the sum).
    fn finish(&mut self) {
        for (m, left) in self.internal_left_out.iter_mut().enumerate() {
            *left += self.glints[m..].iter().sum::<f64>() + self.glint_tail;
        }
    }

    /// What simulating N = 1..=`m` leaves out (past the estimated orders: what the last one leaves out).
    #[must_use]
    pub fn left_out(&self, m: u32) -> f64 {
        let last = self.internal_left_out.len().saturating_sub(1);
        self.internal_left_out.get((m as usize).min(last)).copied().unwrap_or(0.0)
    }

    /// Raises the estimates to what the pilot pixel `px` shows (dispersion only for a dispersing drop).
    fn add_pixel(&mut self, px: &PilotPixel, disperses: bool, exposure: f64) {
        self.pixels += 1;
        let base = px.refraction;
        self.refraction = self.refraction.max((0..3).map(|c| code(base[c], exposure)).fold(0.0, f64::max));
        self.specular = self.specular.max(change(base, add(base, px.specular), exposure));
        for (estimate, internal) in self.internal.iter_mut().zip(&px.internal) {
            *estimate = estimate.max(change(base, add(base, *internal), exposure));
        }
        let everything = add(px.internal.iter().fold(base, |a, b| add(a, *b)), px.tail);
        let mut kept = base;
        for (m, left) in self.internal_left_out.iter_mut().enumerate() {
            if let Some(order) = m.checked_sub(1).and_then(|k| px.internal.get(k)) {
                kept = add(kept, *order);
            }
            *left = left.max(change(kept, everything, exposure));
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
    /// The internal orders estimated.
    pub orders: OrderPlan,
}

/// The largest number of drops the pilot visits (the largest in the image); the rest are like them.
const MAX_PILOT_DROPS: usize = 256;
/// Pilot pixels per drop, at most (a stride keeps big drops cheap).
const MAX_PILOT_PIXELS: f64 = 4096.0;
/// The most internal orders estimated (the scene files' limit on `max_internal`).
pub const MAX_ORDERS: u32 = 50;
/// Orders are estimated until the bound on all higher ones is below this on every trusted pixel, code values
/// (a tenth of the default threshold).
const TAIL_TARGET: f64 = 0.05;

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
pub(crate) struct PilotPixel {
    pub(crate) refraction: [f64; 3],
    pub(crate) refraction_scalar: [f64; 3],
    pub(crate) specular: [f64; 3],
    pub(crate) internal: Vec<[f64; 3]>,
    pub(crate) internal_scalar: Vec<[f64; 3]>,
    /// Bound on the orders past the traced ones (their tail times the brightest radiance but suns).
    pub(crate) tail: [f64; 3],
    pub(crate) dispersed: [f64; 3],
    /// Shaped drops: how many of the pixel's rays met the drop, and how many of them the main job trusts.
    pub(crate) hits: u32,
    pub(crate) trusted: u32,
}

impl PilotPixel {
    fn all_exact(&self) -> [f64; 3] {
        self.internal.iter().fold(add(self.refraction, self.specular), |a, b| add(a, *b))
    }
    fn all_scalar(&self) -> [f64; 3] {
        self.internal_scalar.iter().fold(add(self.refraction_scalar, self.specular), |a, b| add(a, *b))
    }
}

/// Adds `k · l` into `dst`.
pub(crate) fn accumulate(dst: &mut [f64; 3], l: [f64; 3], k: f64) {
    for (d, v) in dst.iter_mut().zip(l) {
        *d += k * v;
    }
}

/// Traces one pilot ray through `drop` along every path up to `orders` internal reflections (and bounds the
/// rest by their tail times `brightest`), adding each contribution × `weight` into `acc`.
fn pilot_ray(
    ray: &Ray,
    drop: &RenderDrop,
    orders: u32,
    world: &World,
    brightest: [f64; 3],
    weight: f64,
    acc: &mut PilotPixel,
) {
    let sphere = drop.spec.sphere;
    let Some(hit) = sphere.intersect(ray) else { return };
    let (s, mu) = (hit.impact, drop.spec.ior);
    let seen = |p: &crate::optics::TracedPath| world.trace(p.exit, p.exit_dir).radiance.map(f64::from);
    trace_paths(ray, &sphere, &hit, mu, (true, true, orders), |path| {
        let l = seen(&path);
        let exact_and_scalar = |n| {
            (
                weight * internal_transfer(s, mu, n, Polarization::Exact),
                weight * internal_transfer(s, mu, n, Polarization::Scalar),
            )
        };
        match path.kind {
            PathKind::Specular => accumulate(&mut acc.specular, l, weight * specular_transfer(s, mu)),
            PathKind::Refraction => {
                let (exact, scalar) = exact_and_scalar(0);
                accumulate(&mut acc.refraction, l, exact);
                accumulate(&mut acc.refraction_scalar, l, scalar);
            }
            PathKind::Internal(n) => {
                let (exact, scalar) = exact_and_scalar(n);
                accumulate(&mut acc.internal[n as usize - 1], l, exact);
                accumulate(&mut acc.internal_scalar[n as usize - 1], l, scalar);
            }
        }
    });
    accumulate(&mut acc.tail, brightest, weight * internal_tail(s, mu, orders, Polarization::Exact));
    if drop.disperses {
        for w in visible_samples(8) {
            let ior = ior_at(mu, w.wavelength_nm);
            trace_paths(ray, &sphere, &hit, ior, (false, true, orders), |path| {
                let n = match path.kind {
                    PathKind::Internal(n) => n,
                    _ => 0,
                };
                let l = seen(&path);
                let t = weight * internal_transfer(s, ior, n, Polarization::Exact);
                for ((d, colour), v) in acc.dispersed.iter_mut().zip(w.rgb_weight).zip(l) {
                    *d += t * colour * v;
                }
            });
        }
    }
}

/// The brightest radiance anything but a sun shows, per channel: the largest of the environment's texels
/// (times its scale) and the planes' (suns are bounded separately, by their analytic glints).
#[must_use]
pub fn brightest_radiance(world: &World) -> [f64; 3] {
    let constant = |c: &[f32; 3]| c.map(f64::from);
    let image_max = |image: &LinearImage, scale: f32| {
        image.pixels.iter().fold([0.0; 3], |m, p| max3(m, [p[0], p[1], p[2]].map(|v| f64::from(v * scale))))
    };
    let environment = match environment_base(&world.environment) {
        EnvironmentMap::Constant(c) => constant(c),
        EnvironmentMap::Equirect { map, scale, .. } => image_max(map, *scale),
        EnvironmentMap::WithLights { .. } => [0.0; 3],
    };
    world.planes.iter().fold(environment, |m, p| {
        max3(
            m,
            match &p.texture {
                PlaneTexture::Constant(c) => constant(c),
                PlaneTexture::Image { image, scale } => image_max(image, *scale),
            },
        )
    })
}

fn max3(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0].max(b[0]), a[1].max(b[1]), a[2].max(b[2])]
}

/// What bounds the internal orders past n on a drop's trusted pixels.
#[derive(Clone, Debug)]
enum OrderTail {
    /// A sphere of this index trusted up to this impact: [`crate::optics::internal_tail`] over [0, s_trust].
    Sphere(f64, f64),
    /// A shaped drop: index n the largest over its trusted rays of what its traced paths carry out past n
    /// ([`GlintSearch::order_tails`], n = 0..=[`MAX_ORDERS`]).
    Traced(Vec<f64>),
}

impl OrderTail {
    /// The largest tail past `orders` internal reflections over the drop's trusted pixels.
    fn at(&self, orders: u32) -> f64 {
        match self {
            Self::Sphere(mu, s_trust) => {
                let mut worst: f64 = 0.0;
                for k in 0..=64 {
                    worst = worst.max(internal_tail(s_trust * f64::from(k) / 64.0, *mu, orders, Polarization::Exact));
                }
                worst
            }
            Self::Traced(tails) => tails.get(orders as usize).or(tails.last()).copied().unwrap_or(0.0),
        }
    }
}

/// The largest tail past `orders` internal reflections over the trusted pixels of `drops`.
fn trusted_tail(drops: &[OrderTail], orders: u32) -> f64 {
    drops.iter().fold(0.0, |worst: f64, d| worst.max(d.at(orders)))
}

/// The fewest internal orders (at most [`MAX_ORDERS`]) past which light of radiance `radiance` leaves less
/// than [`TAIL_TARGET`] code values on the trusted pixels of `drops`, even on black.
fn orders_needed(drops: &[OrderTail], radiance: [f64; 3], exposure: f64) -> u32 {
    let bright = radiance.iter().copied().fold(0.0, f64::max);
    (1..=MAX_ORDERS).find(|&n| code(bright * trusted_tail(drops, n), exposure) < TAIL_TARGET).unwrap_or(MAX_ORDERS)
}

/// The impact parameter up to which the main job trusts a drop of index `ior` imaged `radius_px` pixels in
/// radius: the largest s where [`crate::radiometry::Correction::trust`] (the default correction and
/// interpolation kernel, the one definition the views' trust alpha uses) is above 0. Trust is non-increasing
/// in s, so the trusted part is the disc s ≤ s_trust.
#[must_use]
pub fn trusted_impact(ior: f64, radius_px: f64) -> f64 {
    let correction = crate::radiometry::Correction::default();
    let reach = crate::resample::Interpolation::default().support_radius() / radius_px;
    let trusted = |s: f64| Some(if correction.trust(s, ior, reach) > 0.0 { 1.0 } else { -1.0 });
    if !trusted(0.0).is_some_and(|t| t > 0.0) {
        return 0.0;
    }
    crate::numeric::bisect(trusted, (0.0, 1.0), 1.0).0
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
    let visits = pilot_visits(full, drops);
    let tails: Vec<OrderTail> = visits.iter().map(|v| order_tail(v, &drops[v.index], full)).collect();
    let orders = OrderPlan::new(&tails, world, exposure);
    let blank = PathEstimates::blank(orders.estimated());
    let mut est = Estimates { interior: blank.clone(), rim: blank, orders, ..Estimates::default() };
    let mut edge_contrast: f64 = 0.0;
    for (visit, tail) in visits.iter().zip(&tails) {
        let pilot = DropPilot::new(visit, &drops[visit.index], full, world, &orders, tail);
        let base_mean = pilot.scan_pixels(exposure, &mut est);
        edge_contrast = edge_contrast.max(pilot.edge_contrast(background, exposure));
        pilot.sun_glints(base_mean, exposure, &mut est);
    }
    est.interior.finish();
    est.rim.finish();
    est.motion_blur = motion_blur(full, drops, edge_contrast);
    est.defocus = defocus(full, drops, world, edge_contrast, exposure);
    est
}

/// How many internal orders the estimates look at, and the bound past them.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct OrderPlan {
    /// Orders the pilot traces: past them, the brightest radiance but the suns' leaves less than 0.05 code
    /// values through the tail on every trusted pixel (or [`MAX_ORDERS`]).
    pub pilot: u32,
    /// Orders of the analytic sun glints, chosen the same way for the brightest sun (0 without suns).
    pub glints: u32,
    /// The brightest radiance but the suns', per channel ([`brightest_radiance`]).
    pub brightest: [f64; 3],
}

impl OrderPlan {
    /// The orders for drops with these tails in `world`.
    fn new(iors: &[OrderTail], world: &World, exposure: f64) -> Self {
        let brightest = brightest_radiance(world);
        let sun = suns(&world.environment).iter().fold([0.0; 3], |m, s| max3(m, s.radiance.map(f64::from)));
        let glints = if sun == [0.0; 3] { 0 } else { orders_needed(iors, sun, exposure) };
        Self { pilot: orders_needed(iors, brightest, exposure), glints, brightest }
    }

    /// The orders estimated: the larger of the two.
    #[must_use]
    pub fn estimated(&self) -> u32 {
        self.pilot.max(self.glints)
    }
}

/// A drop the pilot visits: its index in the scene, its image, its frame and how far the main job trusts it.
struct PilotVisit {
    index: usize,
    disc: Disc,
    frame: DropFrame,
    trusted_impact: f64,
}

/// The drops whose image meets the frame at mid-exposure, the largest in the image first, at most
/// [`MAX_PILOT_DROPS`]; drops the renderer cannot draw ([`touches_image`]) are not looked at.
fn pilot_visits(full: &RenderConfig, drops: &[RenderDrop]) -> Vec<PilotVisit> {
    let camera = &full.camera;
    let mut visits: Vec<PilotVisit> = drops
        .iter()
        .enumerate()
        .filter(|(_, d)| touches_image(full, d))
        .filter_map(|(index, d)| {
            let frame = DropFrame::from_sphere(d.spec.sphere.center, d.spec.sphere.radius).ok()?;
            // A shaped drop's pixels lie in the image of its bounding sphere.
            let reach = DropFrame::from_sphere(d.spec.sphere.center, d.reach()).ok()?;
            let disc = image_disc(&reach, camera)?;
            let inside = disc.center.x + disc.radius_px >= 0.0
                && disc.center.y + disc.radius_px >= 0.0
                && disc.center.x - disc.radius_px <= f64::from(full.width)
                && disc.center.y - disc.radius_px <= f64::from(full.height);
            let sphere_px = if d.shape.is_some() { image_disc(&frame, camera)?.radius_px } else { disc.radius_px };
            let trusted_impact = trusted_impact(d.spec.ior, sphere_px);
            inside.then_some(PilotVisit { index, disc, frame, trusted_impact })
        })
        .collect();
    visits.sort_by(|a, b| b.disc.radius_px.total_cmp(&a.disc.radius_px));
    visits.truncate(MAX_PILOT_DROPS);
    visits
}

/// Sample rays across a shaped drop's image, per axis, for its order tail (at least a pixel apart).
const TAIL_RAYS: f64 = 48.0;

/// What bounds a visited drop's internal orders: a sphere's closed form over its trusted impacts, a shaped
/// drop's traced paths (to [`MAX_ORDERS`]) through a grid of its trusted photo positions.
fn order_tail(visit: &PilotVisit, drop: &RenderDrop, full: &RenderConfig) -> OrderTail {
    let (Some(shaped), ior) = (drop.shaped_at(0.0), drop.spec.ior) else {
        return OrderTail::Sphere(drop.spec.ior, visit.trusted_impact);
    };
    let Some(trust) = ShapedTrust::new(&shaped, full.camera, ior) else { return OrderTail::Traced(Vec::new()) };
    let search = GlintSearch { camera: &full.camera, drop: &shaped, ior };
    let (c, r) = (visit.disc.center, visit.disc.radius_px);
    let h = (2.0 * r / TAIL_RAYS).max(1.0);
    let steps = (r / h).ceil() as i64;
    let mut worst: Vec<f64> = Vec::new();
    for j in -steps..=steps {
        for i in -steps..=steps {
            let p = c + DVec2::new(i as f64, j as f64) * h;
            if !trust.trusts(p) {
                continue;
            }
            let Some(tails) = search.order_tails(p, MAX_ORDERS) else { continue };
            worst.resize(tails.len(), 0.0);
            for (w, t) in worst.iter_mut().zip(tails) {
                *w = w.max(t);
            }
        }
    }
    OrderTail::Traced(worst)
}

/// The pilot of one drop: what it needs to trace pilot pixels and to sort them into interior and rim.
struct DropPilot<'a> {
    drop: &'a RenderDrop,
    disc: &'a Disc,
    frame: &'a DropFrame,
    full: &'a RenderConfig,
    world: &'a World,
    /// Pixels whose footprint (half-diagonal 0.71 px) lies within s_trust · r of the centre are interior:
    /// the main job trusts them ([`trusted_impact`]).
    interior_radius: f64,
    /// Only every `stride`-th interior pixel in x and y is traced (at most [`MAX_PILOT_PIXELS`] per drop).
    stride: i64,
    /// The internal orders estimated.
    orders: &'a OrderPlan,
    /// What bounds the orders past them.
    tail: &'a OrderTail,
    /// A shaped drop's surface (traced by the shaped tracer; its interior is where the main job trusts all
    /// of a pixel's rays, [`ShapedTrust`]).
    shaped: Option<ShapedDrop>,
    trust: Option<ShapedTrust>,
}

/// Whether the main job trusts a shaped drop's refraction path: [`crate::radiometry::Correction`]'s default
/// trust along it (its T and R, the map's sampling density there, the default kernel's reach against the
/// entry's sin i) above 0, as [`crate::resample::WarpMap`] weighs the samples of an undistorted view.
struct ShapedTrust {
    forward: ForwardMap,
    correction: crate::radiometry::Correction,
    reach: f64,
}

impl ShapedTrust {
    fn new(drop: &ShapedDrop, camera: crate::camera::Intrinsics, ior: f64) -> Option<Self> {
        let forward = ForwardMap::new(camera, drop.clone(), ior).ok()?;
        let reach = crate::resample::Interpolation::default().support_radius() / forward.radius_px();
        Some(Self { forward, correction: crate::radiometry::Correction::default(), reach })
    }

    /// Whether the ray through photo position `pixel` refracts along a trusted path.
    fn trusts(&self, pixel: DVec2) -> bool {
        self.forward
            .sample(pixel)
            .is_some_and(|(impact, path)| self.correction.path_trust(&path, impact, self.reach) > 0.0)
    }
}

impl<'a> DropPilot<'a> {
    fn new(
        visit: &'a PilotVisit,
        drop: &'a RenderDrop,
        full: &'a RenderConfig,
        world: &'a World,
        orders: &'a OrderPlan,
        tail: &'a OrderTail,
    ) -> Self {
        let r = visit.disc.radius_px;
        let interior_radius = visit.trusted_impact * r - std::f64::consts::FRAC_1_SQRT_2;
        let stride = ((PI * r * r / MAX_PILOT_PIXELS).sqrt().ceil()).max(1.0) as i64;
        let shaped = drop.shaped_at(0.0);
        let trust = shaped.as_ref().and_then(|s| ShapedTrust::new(s, full.camera, drop.spec.ior));
        let (disc, frame) = (&visit.disc, &visit.frame);
        Self { drop, disc, frame, full, world, interior_radius, stride, orders, tail, shaped, trust }
    }

    /// The pilot pixel at `p`: 3 × 3 rays, every path kept apart.
    fn pixel_at(&self, p: DVec2) -> PilotPixel {
        let n = self.orders.pilot as usize;
        let mut acc =
            PilotPixel { internal: vec![[0.0; 3]; n], internal_scalar: vec![[0.0; 3]; n], ..PilotPixel::default() };
        let (orders, brightest) = (self.orders.pilot, self.orders.brightest);
        let shaped_ray = PilotRay { orders, world: self.world, brightest, weight: 1.0 / 9.0 };
        for j in 0..3 {
            for k in 0..3 {
                let offset = DVec2::new(f64::from(k) - 1.0, f64::from(j) - 1.0) / 3.0;
                let ray = Ray { origin: DVec3::ZERO, dir: self.full.camera.ray_of_pixel(p + offset) };
                match &self.shaped {
                    Some(s) => {
                        shaped_pilot_ray(&ray, s, self.drop.spec.ior, self.drop.disperses, &shaped_ray, &mut acc);
                        acc.trusted += u32::from(self.trust.as_ref().is_some_and(|t| t.trusts(p + offset)));
                    }
                    None => pilot_ray(&ray, self.drop, orders, self.world, brightest, 1.0 / 9.0, &mut acc),
                }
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
                let Some((px, interior)) = self.classified_pixel(p, d, (x, y)) else { continue };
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

    /// The pilot pixel at `p` (`d` from the disc's centre, at `xy`) and whether it is interior; `None` when
    /// the stride skips it or (shaped drops) no ray of it meets the drop. A sphere's interior is the disc of
    /// trusted impacts (decided before tracing, so the stride applies to it only); a shaped drop's is where
    /// the main job trusts every ray's refraction path ([`ShapedTrust`]; the stride applies everywhere).
    fn classified_pixel(&self, p: DVec2, d: f64, (x, y): (i64, i64)) -> Option<(PilotPixel, bool)> {
        let skipped = x % self.stride != 0 || y % self.stride != 0;
        if self.shaped.is_some() {
            if skipped {
                return None;
            }
            let px = self.pixel_at(p);
            let interior = px.hits == 9 && px.trusted == 9;
            return (px.hits > 0).then_some((px, interior));
        }
        let interior = d <= self.interior_radius;
        (!(interior && skipped)).then(|| (self.pixel_at(p), interior))
    }

    /// Where the silhouette crosses the ray from the disc's centre along `dir`: the radius in pixels (the
    /// disc's for a sphere; a shaped drop's by half-pixel steps of the central rays out to the first miss).
    fn silhouette_radius(&self, dir: DVec2) -> f64 {
        let (c, r) = (self.disc.center, self.disc.radius_px);
        let Some(shaped) = &self.shaped else { return r };
        let meets = |t: f64| {
            let ray = Ray { origin: DVec3::ZERO, dir: self.full.camera.ray_of_pixel(c + dir * t) };
            shaped.intersect(&ray).is_some()
        };
        let steps = (2.0 * r).ceil() as u32;
        (0..=steps).map(|k| f64::from(k) * 0.5).take_while(|&t| meets(t)).last().unwrap_or(0.0)
    }

    /// The largest code change across the drop's silhouette: just inside against just outside, at 32
    /// points around it (outside: the background photo when given, else the world).
    fn edge_contrast(&self, background: Option<&LinearImage>, exposure: f64) -> f64 {
        let c = self.disc.center;
        let mut contrast: f64 = 0.0;
        for k in 0..32 {
            let t = f64::from(k) / 32.0 * 2.0 * PI;
            let dir = DVec2::new(t.cos(), t.sin());
            let edge = self.silhouette_radius(dir);
            let p_in = c + dir * (edge - 1.0).max(0.0);
            let p_out = c + dir * (edge + 1.5);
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

    /// Every sun's glint along every path on top of `base_mean`, into `est`: a sphere's analytically, a
    /// shaped drop's through its own traced paths ([`GlintSearch`]).
    fn sun_glints(&self, base_mean: [f64; 3], exposure: f64, est: &mut Estimates) {
        if let Some(shaped) = &self.shaped {
            self.shaped_sun_glints(shaped, base_mean, exposure, est);
            return;
        }
        let r = self.disc.radius_px;
        let axis = self.frame.axis();
        let s_interior = if r > 0.0 { self.interior_radius / r } else { 0.0 };
        let mu = self.drop.spec.ior;
        let beta = self.frame.sin_beta.asin();
        let focal_px = self.full.camera.fx.max(self.full.camera.fy);
        for sun in suns(&self.world.environment) {
            let theta = crate::geometry::angle_between(axis, sun.direction);
            let mut paths = vec![(PathKind::Refraction, 0u32)];
            paths.push((PathKind::Specular, 0));
            let orders = self.orders.estimated();
            paths.extend((1..=orders).map(|n| (PathKind::Internal(n), n)));
            for (kind, n) in paths {
                for s in impacts_towards(kind, theta, mu) {
                    let bucket = if s <= s_interior { &mut est.interior } else { &mut est.rim };
                    let light = GlintLight {
                        kind,
                        transfer: match kind {
                            PathKind::Specular => specular_transfer(s, mu),
                            _ => internal_transfer(s, mu, n, Polarization::Exact),
                        },
                        transfer_scalar: internal_transfer(s, mu, n, Polarization::Scalar),
                        fraction: glint_fraction(kind, s, mu, beta, sun, focal_px),
                    };
                    let separation = || {
                        let red = impacts_towards(kind, theta, ior_at(mu, 650.0));
                        let blue = impacts_towards(kind, theta, ior_at(mu, 450.0));
                        red.iter().flat_map(|a| blue.iter().map(move |b| (a - b).abs())).fold(f64::INFINITY, f64::min)
                            * r
                    };
                    self.add_glint(sun, &light, separation, base_mean, exposure, bucket);
                }
            }
            // Past the last order: the tail at the worst trusted impact, the sun filling the pixel.
            let tail = trusted_tail(&[OrderTail::Sphere(mu, s_interior.max(0.0))], orders);
            let bound = change(base_mean, add(base_mean, scaled(sun.radiance, tail)), exposure);
            est.interior.glint_tail = est.interior.glint_tail.max(bound);
        }
    }

    /// A shaped drop's glints: found on its image by the shaped tracer, interior when the main job trusts
    /// every ray of the pixel they land in; past the last order, the tail its trusted paths carry out
    /// ([`OrderTail::Traced`]) with the sun filling the pixel.
    fn shaped_sun_glints(&self, shaped: &ShapedDrop, base_mean: [f64; 3], exposure: f64, est: &mut Estimates) {
        let mu = self.drop.spec.ior;
        let search = GlintSearch { camera: &self.full.camera, drop: shaped, ior: mu };
        let half = self.disc.radius_px + 1.0;
        let orders = self.orders.estimated();
        for sun in suns(&self.world.environment) {
            for g in search.glints(sun, orders, self.disc.center, half) {
                let ShapedGlint { kind, pixel, transfer, transfer_scalar, fraction } = g;
                let bucket = if self.pixel_trusted(pixel.round()) { &mut est.interior } else { &mut est.rim };
                let separation = || {
                    let h = 2.0 * half / 64.0;
                    let red = search.moved(sun, kind, ior_at(mu, 650.0), pixel, h);
                    let blue = search.moved(sun, kind, ior_at(mu, 450.0), pixel, h);
                    red.zip(blue).map_or(1.0, |(a, b)| (a - b).length())
                };
                let light = GlintLight { kind, transfer, transfer_scalar, fraction };
                self.add_glint(sun, &light, separation, base_mean, exposure, bucket);
            }
            let bound = change(base_mean, add(base_mean, scaled(sun.radiance, self.tail.at(orders))), exposure);
            est.interior.glint_tail = est.interior.glint_tail.max(bound);
        }
    }

    /// Whether the main job trusts all 9 pilot rays of the shaped drop's pixel `p` (its interior rule).
    fn pixel_trusted(&self, p: DVec2) -> bool {
        let Some(trust) = &self.trust else { return false };
        (0..9).all(|k| trust.trusts(p + DVec2::new(f64::from(k % 3) - 1.0, f64::from(k / 3) - 1.0) / 3.0))
    }

    /// One glint's estimates: its path's, polarization's and dispersion's (`separation`: the red–blue
    /// separation of its image, pixels).
    fn add_glint(
        &self,
        sun: &SunLight,
        g: &GlintLight,
        separation: impl FnOnce() -> f64,
        base_mean: [f64; 3],
        exposure: f64,
        bucket: &mut PathEstimates,
    ) {
        let (kind, frac) = (g.kind, g.fraction);
        let glint = scaled(sun.radiance, g.transfer * frac);
        let visible = change(base_mean, add(base_mean, glint), exposure);
        match kind {
            PathKind::Specular => bucket.specular = bucket.specular.max(visible),
            PathKind::Internal(n) => {
                let k = n as usize - 1;
                bucket.internal[k] = bucket.internal[k].max(visible);
                bucket.glints[k] = bucket.glints[k].max(visible);
            }
            PathKind::Refraction => bucket.refraction = bucket.refraction.max(visible),
        }
        if kind == PathKind::Specular {
            return;
        }
        let scalar = scaled(sun.radiance, g.transfer_scalar * frac);
        bucket.polarization = bucket.polarization.max(change(add(base_mean, scalar), add(base_mean, glint), exposure));
        if self.drop.disperses {
            bucket.dispersion = bucket.dispersion.max(visible * separation().min(1.0));
        }
    }
}

/// A sun's image through one path of a drop: the path, its transfer (polarized and scalar Fresnel
/// bookkeeping) and the fraction of a pixel the image covers.
struct GlintLight {
    kind: PathKind,
    transfer: f64,
    transfer_scalar: f64,
    fraction: f64,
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

/// Motion blur: the longest streak over the exposure of any drop the render can see ([`touches_image`]),
/// against the drops' edge contrast.
fn motion_blur(full: &RenderConfig, drops: &[RenderDrop], edge_contrast: f64) -> BlurEstimate {
    if !(full.exposure_s > 0.0) {
        return BlurEstimate::default();
    }
    let camera = &full.camera;
    let project = |p: DVec3| DVec2::new(camera.fx * p.x / p.z + camera.cx, camera.fy * p.y / p.z + camera.cy);
    let streak = drops
        .iter()
        .filter(|d| touches_image(full, d))
        .filter_map(|d| {
            let (a, b) = (d.sphere_at(-full.exposure_s / 2.0).center, d.sphere_at(full.exposure_s / 2.0).center);
            (a.z > 0.0 && b.z > 0.0).then(|| (project(a) - project(b)).length())
        })
        .fold(0.0, f64::max);
    BlurEstimate { estimate: blur_estimate(edge_contrast, streak), size_px: streak }
}

/// Defocus: drops the render can see ([`touches_image`]: their edge contrast), planes and the environment
/// map (their texel contrast) through the lens, the worst of each.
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
    for d in drops.iter().filter(|d| touches_image(full, d)) {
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
    for effect in Effect::ALL {
        let (estimate, detail, possible) = effect_estimate(effect, full, est, any_dispersing);
        let (simulated, reason) = if effect == Effect::Internal {
            let (orders, reason) = internal_orders(full.max_internal, est, choice);
            config.max_internal = orders;
            (orders > 0, reason)
        } else {
            decide(effect, choice, possible, estimate, est)
        };
        match effect {
            Effect::Refraction => config.refraction = simulated,
            Effect::Specular => config.specular = simulated,
            Effect::Internal => {}
            Effect::Dispersion => config.wavelengths = if simulated { visible_samples(8) } else { Vec::new() },
            Effect::Polarization => {
                config.polarization = if simulated { Polarization::Exact } else { Polarization::Scalar };
            }
            Effect::Defocus => config.lens = if simulated { full.lens } else { None },
            Effect::MotionBlur => config.exposure_s = if simulated { full.exposure_s } else { 0.0 },
        }
        reports.push(EffectReport { effect, simulated, estimate, detail, reason });
    }
    (config, reports)
}

fn fmt_estimate(e: f64) -> String {
    format!("{e:.3}")
}

/// An effect's estimate (code values), the physical size behind it, and whether the scene has it at all.
fn effect_estimate(
    effect: Effect,
    full: &RenderConfig,
    est: &Estimates,
    any_dispersing: bool,
) -> (f64, String, Result<(), &'static str>) {
    let rim = |e: f64| format!("rim {}", fmt_estimate(e));
    match effect {
        Effect::Refraction => {
            (est.interior.refraction, format!("brightest refracted pixel; {}", rim(est.rim.refraction)), Ok(()))
        }
        Effect::Specular => (est.interior.specular, rim(est.rim.specular), Ok(())),
        Effect::Internal => (est.interior.left_out(0), internal_detail(est), Ok(())),
        Effect::Dispersion => (
            est.interior.dispersion,
            rim(est.rim.dispersion),
            if any_dispersing { Ok(()) } else { Err("no drop has dispersion = true") },
        ),
        Effect::Polarization => (
            est.interior.polarization,
            format!("exact against scalar Fresnel transfer; {}", rim(est.rim.polarization)),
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
    }
}

/// The internal orders' report detail: each order alone, and what each cut leaves out.
fn internal_detail(est: &Estimates) -> String {
    let alone = est.interior.internal.iter().enumerate().map(|(n, e)| format!("N={}: {}", n + 1, fmt_estimate(*e)));
    let o = &est.orders;
    format!(
        "each order alone {}; orders estimated: pilot N ≤ {}, sun glints N ≤ {}, past them a bound; rim: all \
         internal light {}",
        alone.collect::<Vec<_>>().join(", "),
        o.pilot,
        o.glints,
        fmt_estimate(est.rim.left_out(0))
    )
}

/// The internal orders to simulate, N = 1..=M, and why: under `auto` the fewest whose cut leaves out less
/// than the threshold, capped by `cap` (the scene's `max_internal`); a list simulates `cap` when it names
/// `internal`. Every reason says what the orders past M leave out.
fn internal_orders(cap: u32, est: &Estimates, choice: &EffectChoice) -> (u32, String) {
    let left = |m: u32| fmt_estimate(est.interior.left_out(m));
    match choice {
        EffectChoice::List(list) if list.contains(&Effect::Internal) => {
            (cap, format!("listed: N = 1..{cap}; N > {cap} leaves out {}", left(cap)))
        }
        EffectChoice::List(_) => (0, format!("not listed: leaves out {}", left(0))),
        EffectChoice::Auto { threshold } => {
            let estimated = est.orders.estimated();
            let needed = (0..=estimated).find(|&m| est.interior.left_out(m) < *threshold).unwrap_or(estimated);
            let m = needed.min(cap);
            let reach =
                if est.interior.left_out(needed) < *threshold { "<" } else { "≥ (the most orders estimated)" };
            let why = match (m, m < needed) {
                (0, false) => format!("all internal light {} < threshold {threshold}", left(0)),
                (_, false) => format!("N = 1..{m}: N > {m} leaves out {} {reach} threshold {threshold}", left(m)),
                (_, true) => format!(
                    "capped by max_internal = {cap}: N > {cap} leaves out {} (N = 1..{needed} would leave out {})",
                    left(m),
                    left(needed)
                ),
            };
            (m, why)
        }
    }
}

/// Whether an effect other than the internal orders is simulated, and why (a skipped one with its estimate).
fn decide(
    effect: Effect,
    choice: &EffectChoice,
    possible: Result<(), &'static str>,
    estimate: f64,
    est: &Estimates,
) -> (bool, String) {
    let e = fmt_estimate(estimate);
    match (choice, possible) {
        (_, Err(why)) => (false, format!("nothing to simulate: {why}")),
        (EffectChoice::List(list), Ok(())) => {
            let on = list.contains(&effect);
            (on, if on { "listed".to_owned() } else { format!("not listed: leaves out {e}") })
        }
        (EffectChoice::Auto { .. }, Ok(())) if effect == Effect::Refraction => {
            (true, "the drop's image: always simulated".to_owned())
        }
        (EffectChoice::Auto { threshold }, Ok(())) => {
            let blur = match effect {
                Effect::Defocus => Some(est.defocus.size_px),
                Effect::MotionBlur => Some(est.motion_blur.size_px),
                _ => None,
            };
            match blur {
                Some(b) if b < 0.5 => (false, format!("blur {b:.3} px, below half a pixel: leaves out {e}")),
                _ if estimate >= *threshold => (true, format!("estimate {e} ≥ threshold {threshold}")),
                _ => (false, format!("estimate {e} < threshold {threshold}: leaves out {e}")),
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn blur_estimates_look_only_at_drops_the_render_can_see() {
        // A 64 × 48 view through a 500-px lens at 1/60 s with a thin lens: a slow drop in view, a fast one
        // far off to the side, both 0.5 m away (its streak f·v·T/Z = 500 · 20 m/s · 16.7 ms / 500 mm = 333 px,
        // the drop in view's 500 · 2 · 16.7 / 500 = 33.3 px; its circle of confusion at 100 mm is larger too).
        let camera = crate::camera::Intrinsics::from_focal_px(500.0, 64, 48, None).expect("camera");
        let full = RenderConfig {
            exposure_s: 1.0 / 60.0,
            lens: crate::render::ThinLens::new(10.0, 2.0, 1000.0),
            ..RenderConfig::new(camera, 64, 48)
        };
        let drop = |x: f64, z: f64, speed_mm_s: f64| RenderDrop {
            velocity_mm_s: DVec3::new(0.0, speed_mm_s, 0.0),
            ..RenderDrop::still(crate::render::DropSpec {
                sphere: crate::optics::Sphere { center: DVec3::new(x, 0.0, z), radius: 1.0 },
                ior: 1.333,
            })
        };
        let (seen, unseen) = (drop(0.0, 500.0, 2000.0), drop(5000.0, 100.0, 20_000.0));
        assert!(touches_image(&full, &seen) && !touches_image(&full, &unseen));
        let world = World::at_infinity(EnvironmentMap::Constant([0.5; 3]));
        let alone = estimate(&full, std::slice::from_ref(&seen), &world, None, 1.0);
        let both = estimate(&full, &[seen.clone(), unseen], &world, None, 1.0);
        assert!((alone.motion_blur.size_px - 2000.0 * 500.0 / 60.0 / 500.0).abs() < 1e-9, "{:?}", alone.motion_blur);
        assert_eq!(both.motion_blur, alone.motion_blur, "the drop off the image streaks nowhere in it");
        assert!(alone.defocus.size_px > 0.0);
        assert_eq!(both.defocus, alone.defocus, "nor is it blurred in it");
    }

    #[test]
    fn effect_names_are_serdes_and_read_back() {
        for e in Effect::ALL {
            assert_eq!(serde_json::to_value(e).unwrap(), serde_json::Value::from(e.name()), "{e:?}");
            assert_eq!(serde_json::from_value::<Effect>(e.name().into()).unwrap(), e);
        }
        assert!(serde_json::from_value::<Effect>("bloom".into()).is_err());
    }

    #[test]
    fn the_trusted_impact_is_where_the_main_jobs_trust_ends() {
        let c = crate::radiometry::Correction::default();
        let support = crate::resample::Interpolation::default().support_radius();
        for (ior, radius_px) in [(1.333, 40.0), (1.49, 60.0), (2.0, 200.0), (1.333, 5.0)] {
            let s = trusted_impact(ior, radius_px);
            let reach = support / radius_px;
            assert!(c.trust(s, ior, reach) > 0.0, "μ {ior}, r {radius_px}: trusted at {s}");
            assert_eq!(c.trust(s + 1e-9, ior, reach), 0.0, "μ {ior}, r {radius_px}: {s} is the edge");
        }
        // Water, large drop: the density floor 1/8 ends trust near s = 0.945 (radiometry::correction).
        let s = trusted_impact(1.333, 1e6);
        assert!(s > 0.944 && s < 0.946, "{s}");
        assert_eq!(trusted_impact(1.333, 1.0), 0.0, "a 1-px drop: the kernel reaches past its rim everywhere");
    }
}
