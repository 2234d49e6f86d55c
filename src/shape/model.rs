//! The mapping model of a shaped drop seen by a pinhole camera, both ways, for undistortion: a pixel's
//! scene direction is the exact tracer's refraction path; a direction's pixel comes from a natural-neighbour
//! bicubic Hermite grid of exact inverses over the chart of directions (`inverse_grid`), used alone in the
//! cells where it meets the exact tracer to [`GRID_TOLERANCE_PX`] and otherwise polished by Newton's method
//! on the exact tracer, from the grid's guess or a natural-neighbour interpolant of forward-traced samples
//! (denser towards the rim, where the map stretches), until the direction is met to [`POLISH_TOLERANCE_RAD`].
//!
//! Views are from the volume centroid: the drop frame's z_d runs from the camera through it.
//!
//! Every answer carries its refraction path's radiometry ([`PathRadiometry`]: the path's T, exact and
//! scalar, and the entry's R) from the last trace the answer made, so the radiometric correction divides by
//! the path's own transfer instead of a sphere's T(s); and the map's own sampling density there (the fewest
//! photo pixels per radian of scene direction over the most at the centroid's pixel, from d chart / d pixel:
//! the inverse of the Hermite interpolant's Jacobian where a certified cell answers, else differences of
//! the tracer at the answer's pixel), so the trust's density criterion is the map's and not a
//! sphere's at the entry's sin i. [`ForwardMap`] gives the same samples forward, without the inverse (the
//! effect pilot's trusted pixels). A pendant drop's needle ([`Needle`]) is opaque: a pixel whose camera ray
//! or exit ray meets it is [`Miss::Occluded`].

use super::fold::{MainSheet, Ring};
use super::inverse::{chart, pixels_per_radian, DirectionTable};
use super::inverse_grid::{GridGuess, InverseGrid, NodeSample};
use super::needle::Needle;
use super::surface::ShapedDrop;
use super::tracer::{refraction_path, RefractionPath};
use crate::camera::Intrinsics;
use crate::drop::{DropFrame, Miss, PixelSample, SceneSample};
use crate::error::{Error, Result};
use crate::optics::{reflectance_unpolarized, Ray};
use crate::radiometry::PathRadiometry;
use glam::{DMat2, DVec2, DVec3};
use rayon::prelude::*;
use std::sync::Arc;

/// The angle by which a polished direction may miss its target, radians. A direction whose polish does not
/// reach [`ACCEPT_TOLERANCE_RAD`] is reported as outside the field of view.
pub const POLISH_TOLERANCE_RAD: f64 = 1e-10;

/// The largest residual accepted when Newton stalls (at the very rim, where the map is singular), radians.
pub const ACCEPT_TOLERANCE_RAD: f64 = 1e-7;

/// The largest error of a grid-refined pixel, photo pixels, against the exact tracer at the middles of its
/// cell and edges (estimated as the Jacobian times the direction's residual); cells that miss it are polished.
pub const GRID_TOLERANCE_PX: f64 = 1e-7;

/// The largest error of a grid-refined sin i at the middles of its cell and edges.
pub const GRID_TOLERANCE_IMPACT: f64 = 1e-7;

/// Traces the polish may spend on a direction in the grid's outermost cells (those missing a node: the
/// field's edge, where the map is singular) from each of its two starts (the nearest node with its Jacobian,
/// then the natural-neighbour guess) before it reports the direction outside the field. Measured on the
/// `shaped_map` example's 512² view: 0.63 % of its pixels (all untrusted, at the field's edge) lose their
/// sample against an unbudgeted polish; the trusted pixels are the same.
pub const RIM_TRACES: usize = 16;

/// Newton steps of the polish at most.
const POLISH_ITERATIONS: usize = 24;

/// Traces the polish may spend on a direction beyond a fold (one the main sheet does not show) from each of
/// its two starts.
pub const BEYOND_TRACES: usize = 32;

/// Which part of a folded map a polish stays on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Sheet {
    /// Inside the first fold from the centroid's pixel.
    Main,
    /// Beyond it.
    Beyond,
}

/// The forward samples of a model: the main sheet's (chart position, pixel) and its rim's chart positions,
/// the sheet, and the samples beyond its folds.
struct Sampled {
    main: Vec<ForwardSample>,
    rim: Vec<DVec2>,
    sheet: MainSheet,
    beyond: Vec<ForwardSample>,
}

/// How densely the forward samples cover the drop's image.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SamplingConfig {
    /// Azimuths around the drop's image.
    pub azimuths: usize,
    /// Samples along each azimuth from the centre to the rim (spaced as sin(π/2 · k/n): denser at the rim).
    pub radial: usize,
    /// Nodes per side of the Hermite grid of exact inverses over the field (0: none; every direction is
    /// polished).
    pub grid_nodes: usize,
}

impl Default for SamplingConfig {
    fn default() -> Self {
        Self { azimuths: 256, radial: 48, grid_nodes: 97 }
    }
}

/// The mapping of one shaped drop photographed by `camera`.
#[derive(Clone, Debug)]
pub struct ShapedDropModel {
    /// The photo's camera.
    pub camera: Intrinsics,
    /// The drop in the camera frame (mm; the camera at the origin).
    pub drop: ShapedDrop,
    /// The drop frame: z_d from the camera through the centroid; β of the equal-volume sphere.
    pub frame: DropFrame,
    /// Index of refraction μ.
    pub ior: f64,
    /// The opaque needle standing on a pendant profile's cap, without end (it leaves the picture); `None`
    /// for a profile without a cap.
    pub needle: Option<Needle>,
    /// Largest angle from z_d of any sampled direction, radians.
    half_fov: f64,
    inverse: Arc<DirectionTable>,
    grid: Option<Arc<InverseGrid>>,
    /// The part of the image the inverse answers from first: up to the first fold from the centroid's pixel.
    sheet: Arc<MainSheet>,
    /// Forward samples beyond the first folds (`None` where the map does not fold): for the directions
    /// only the image beyond a fold shows.
    beyond: Option<Arc<DirectionTable>>,
    /// The most photo pixels per radian of scene direction at the centroid's pixel: what sampling densities
    /// are relative to.
    centre_density: f64,
}

impl ShapedDropModel {
    /// The model of `drop` (index `ior`) photographed by `camera`, with its inverse sampled per `sampling`.
    pub fn new(camera: Intrinsics, drop: ShapedDrop, ior: f64, sampling: SamplingConfig) -> Result<Self> {
        crate::drop::model::validate_ior(ior)?;
        if drop.center.length() <= drop.bounding_radius() {
            return Err(Error::invalid("drop position", drop.center, "the camera must be outside the drop"));
        }
        let frame = DropFrame::from_sphere(drop.center, drop.radius)?;
        let forward = Forward { camera: &camera, drop: &drop, frame: &frame, ior };
        let sampled = forward.samples(sampling)?;
        let centre_density = forward.centre_density();
        let farthest = |samples: &[ForwardSample]| samples.iter().map(|(c, _)| c.length()).fold(0.0, f64::max);
        let (main_fov, half_fov) = (farthest(&sampled.main), farthest(&sampled.main).max(farthest(&sampled.beyond)));
        let inverse = DirectionTable::new(sampled.main, &sampled.rim)
            .ok_or_else(|| Error::invalid("drop shape", &drop.profile.name, "too few pixels see through the drop"))?;
        let beyond = DirectionTable::new(sampled.beyond, &[]).map(Arc::new);
        let needle = Needle::on(&drop, f64::INFINITY);
        let (inverse, sheet) = (Arc::new(inverse), Arc::new(sampled.sheet));
        let mut model =
            Self { camera, drop, frame, ior, needle, half_fov, inverse, grid: None, sheet, beyond, centre_density };
        if sampling.grid_nodes >= 2 {
            let grid = InverseGrid::build(sampling.grid_nodes, main_fov, |c| model.node(c), |c, g| model.meets(c, g));
            model.grid = Some(Arc::new(grid));
        }
        Ok(model)
    }

    /// The exact inverse at chart position `target` with its derivatives, for a node of the grid.
    fn node(&self, target: DVec2) -> Option<NodeSample> {
        let found = self.polished(target).ok()?;
        let (chart_from_pixel, impact2_from_pixel) = self.forward().central_jacobian(found.pixel)?;
        (chart_from_pixel.determinant().abs() > 0.0).then(|| {
            let pixel_from_chart = chart_from_pixel.inverse();
            NodeSample {
                pixel: found.pixel,
                impact2: found.impact * found.impact,
                pixel_from_chart,
                impact2_gradient: pixel_from_chart.transpose() * impact2_from_pixel,
            }
        })
    }

    /// The grid's guess at chart position `target` refined by one Newton step on the exact tracer, with the
    /// interpolant's Jacobian; sin² i carried along the step to first order, the path's T as traced at the
    /// guess: the step is the interpolant's error, and T there is within 1.25e-6 of a trace at the pixel
    /// (measured on a 4 mm raindrop, `tests/shaped_radiometry.rs`); d chart / d pixel the inverse of the
    /// interpolant's.
    fn refine(&self, target: DVec2, guess: &GridGuess) -> Option<Found> {
        let seen = self.sheet_chart_of(guess.pixel)?;
        let step = target - seen.chart;
        let impact2 = seen.impact * seen.impact + guess.impact2_gradient.dot(step);
        let jacobian = guess.pixel_from_chart;
        Some(Found {
            pixel: guess.pixel + jacobian * step,
            impact: impact2.max(0.0).sqrt().min(1.0),
            seen,
            chart_from_pixel: (jacobian.determinant() != 0.0).then(|| jacobian.inverse()),
        })
    }

    /// Whether the refined guess at `target` meets the exact tracer to the grid's tolerances.
    fn meets(&self, target: DVec2, guess: &GridGuess) -> bool {
        let Some(found) = self.refine(target, guess) else { return false };
        let Some(seen) = self.sheet_chart_of(found.pixel) else { return false };
        let error_px = (guess.pixel_from_chart * (target - seen.chart)).length();
        error_px <= GRID_TOLERANCE_PX && (seen.impact - found.impact).abs() <= GRID_TOLERANCE_IMPACT
    }

    fn forward(&self) -> Forward<'_> {
        Forward { camera: &self.camera, drop: &self.drop, frame: &self.frame, ior: self.ior }
    }

    /// The scene direction that `pixel` sees through the drop (the exact refraction path); `Occluded` where
    /// the needle blocks it.
    pub fn pixel_to_scene(&self, pixel: DVec2) -> Result<SceneSample, Miss> {
        let seen = self.chart_of(pixel).ok_or(Miss::OutsideDrop)?;
        self.check_needle(&seen)?;
        Ok(SceneSample { dir_cam: seen.path.exit_dir, impact: seen.impact })
    }

    /// The radiometry of `pixel`'s refraction path (its T exact and scalar, the entry's R, the map's
    /// sampling density there by differences of the tracer), traced.
    pub fn path_radiometry(&self, pixel: DVec2) -> Result<PathRadiometry, Miss> {
        let seen = self.chart_of(pixel).ok_or(Miss::OutsideDrop)?;
        self.check_needle(&seen)?;
        Ok(self.forward().radiometry(pixel, &seen, seen.impact, None, self.centre_density))
    }

    /// `Err(Occluded)` when the needle blocks the camera ray before the drop or the exit ray after it.
    fn check_needle(&self, seen: &Seen) -> Result<(), Miss> {
        let Some(needle) = &self.needle else { return Ok(()) };
        let camera_ray = Ray { origin: DVec3::ZERO, dir: seen.ray_dir };
        let before = needle.side_hit(&camera_ray).is_some_and(|t| t < seen.path.entry.length());
        let exit_ray = Ray { origin: seen.path.exit, dir: seen.path.exit_dir };
        if before || needle.blocks(&exit_ray, f64::INFINITY) {
            Err(Miss::Occluded)
        } else {
            Ok(())
        }
    }

    /// An inverse's answer as a sample: the needle's check and the path's radiometry.
    fn sample(&self, found: Found) -> Result<PixelSample, Miss> {
        self.check_needle(&found.seen)?;
        let (forward, centre) = (self.forward(), self.centre_density);
        let path = Some(forward.radiometry(found.pixel, &found.seen, found.impact, found.chart_from_pixel, centre));
        Ok(PixelSample { pixel: found.pixel, impact: found.impact, path })
    }

    /// The pixel that sees the camera-frame direction `dir_cam` (unit): the Hermite grid's guess refined by
    /// one Newton step where its cell is certified (within [`GRID_TOLERANCE_PX`]), else polished to
    /// [`POLISH_TOLERANCE_RAD`] (next to the field's edge within [`RIM_TRACES`] traces). Where the map folds
    /// (several pixels see a direction) the pixel inside the first fold from the centroid's (the main
    /// sheet, `shape::fold`), and for a direction that only the image beyond a fold shows, the pixel there
    /// (within [`BEYOND_TRACES`] traces).
    pub fn scene_to_pixel(&self, dir_cam: DVec3) -> Result<PixelSample, Miss> {
        let target = chart(self.frame.drop_from_cam() * dir_cam);
        self.inverse_at(target).or_else(|miss| self.beyond_fold(target).ok_or(miss)).and_then(|f| self.sample(f))
    }

    /// The pixel beyond a fold that sees chart position `target`: the natural-neighbour guess among the
    /// samples there (or the nearest), polished within [`BEYOND_TRACES`] traces.
    fn beyond_fold(&self, target: DVec2) -> Option<Found> {
        let table = self.beyond.as_ref().filter(|t| t.within_reach(target))?;
        let polish = |p: DVec2| self.polish_within(p, target, None, BEYOND_TRACES, Sheet::Beyond).ok();
        table.pixel(target).and_then(polish).or_else(|| table.nearest_pixel(target).and_then(polish))
    }

    /// [`Self::scene_to_pixel`] on the main sheet at chart position `target`, before the needle's check.
    fn inverse_at(&self, target: DVec2) -> Result<Found, Miss> {
        let Some(grid) = &self.grid else { return self.polished(target) };
        let Some(guess) = grid.lookup(target) else {
            // Next to the edge of the field: from the nearest exact node, with its Jacobian, within a budget.
            if !self.inverse.within_reach(target) {
                return Err(Miss::OutsideFieldOfView);
            }
            let near = grid.nearest_node(target);
            let guess = || self.inverse.pixel(target);
            return near
                .and_then(|(p, jac)| self.polish_within(p, target, Some(jac), RIM_TRACES, Sheet::Main).ok())
                .or_else(|| guess().and_then(|p| self.polish_within(p, target, None, RIM_TRACES, Sheet::Main).ok()))
                .ok_or(Miss::OutsideFieldOfView);
        };
        if guess.certified {
            if let Some(found) = self.refine(target, &guess) {
                return Ok(found);
            }
        }
        self.polish(guess.pixel, target, Some(guess.pixel_from_chart)).or_else(|_| self.polished(target))
    }

    /// The pixel that sees `dir_cam`, always polished against the tracer (the reference of the grid); the
    /// main sheet first, as [`Self::scene_to_pixel`].
    pub fn scene_to_pixel_polished(&self, dir_cam: DVec3) -> Result<PixelSample, Miss> {
        let target = chart(self.frame.drop_from_cam() * dir_cam);
        self.polished(target).or_else(|miss| self.beyond_fold(target).ok_or(miss)).and_then(|f| self.sample(f))
    }

    /// The natural-neighbour guess at chart position `target`, polished.
    fn polished(&self, target: DVec2) -> Result<Found, Miss> {
        let guess = self.inverse.pixel(target).ok_or(Miss::OutsideFieldOfView)?;
        // Where the interpolant spans a hole of the image (a pixel without a refraction path: total internal
        // reflection at a tilted flat base), start again from the nearest sample, which has one.
        self.polish(guess, target, None)
            .or_else(|miss| self.inverse.nearest_pixel(target).map_or(Err(miss), |p| self.polish(p, target, None)))
    }

    /// The share of the grid's cells (with four nodes) that the interpolant answers alone.
    #[must_use]
    pub fn grid_certified_fraction(&self) -> f64 {
        self.grid.as_ref().map_or(0.0, |g| g.certified_fraction())
    }

    /// The interpolated pixel alone, without the polish (for measuring the interpolant).
    #[must_use]
    pub fn interpolated_pixel(&self, dir_cam: DVec3) -> Option<DVec2> {
        self.inverse.pixel(chart(self.frame.drop_from_cam() * dir_cam))
    }

    fn chart_of(&self, pixel: DVec2) -> Option<Seen> {
        self.forward().seen(pixel)
    }

    /// [`Self::chart_of`] on the main sheet only (`None` beyond a fold): what the inverse answers from first.
    fn sheet_chart_of(&self, pixel: DVec2) -> Option<Seen> {
        self.chart_on(pixel, Sheet::Main)
    }

    /// [`Self::chart_of`] on `sheet` only.
    fn chart_on(&self, pixel: DVec2, sheet: Sheet) -> Option<Seen> {
        if self.sheet.folded_azimuths() > 0 {
            let ray_drop = self.frame.drop_from_cam() * self.camera.ray_of_pixel(pixel);
            let rho = ray_drop.x.hypot(ray_drop.y) / ray_drop.z;
            let main = ray_drop.z > 0.0 && self.sheet.contains(rho, ray_drop.y.atan2(ray_drop.x));
            if main != (sheet == Sheet::Main) {
                return None;
            }
        }
        self.chart_of(pixel)
    }

    /// The number of sampled azimuths along which the map folds (the inverse answers from the image inside
    /// the first fold).
    #[must_use]
    pub fn folded_azimuths(&self) -> usize {
        self.sheet.folded_azimuths()
    }

    /// Newton's method on the chart position with the inverse Jacobian `jacobian` (the grid's) or else a
    /// forward-difference one, kept while it reduces the residual (the chord method: one trace per step) and
    /// renewed when it does not; steps are halved when they leave the drop.
    fn polish(&self, pixel: DVec2, target: DVec2, jacobian: Option<DMat2>) -> Result<Found, Miss> {
        self.polish_within(pixel, target, jacobian, usize::MAX, Sheet::Main)
    }

    /// [`Self::polish`] on `sheet`, giving up after `traces` traces of the tracer.
    fn polish_within(
        &self,
        mut pixel: DVec2,
        target: DVec2,
        mut jacobian: Option<DMat2>,
        traces: usize,
        sheet: Sheet,
    ) -> Result<Found, Miss> {
        let budget = std::cell::Cell::new(traces);
        let chart_of = |p: DVec2| {
            budget.set(budget.get().checked_sub(1)?);
            self.chart_on(p, sheet)
        };
        let mut seen = chart_of(pixel).ok_or(Miss::OutsideFieldOfView)?;
        for _ in 0..POLISH_ITERATIONS {
            let residual = target - seen.chart;
            if residual.length() <= POLISH_TOLERANCE_RAD {
                return Ok(Found { pixel, impact: seen.impact, seen, chart_from_pixel: None });
            }
            let inverse = match jacobian {
                Some(j) => j,
                None => self.forward().inverse_jacobian(pixel, seen.chart).ok_or(Miss::OutsideFieldOfView)?,
            };
            let mut step = inverse * residual;
            let mut improved = false;
            for _ in 0..30 {
                if budget.get() == 0 {
                    break;
                }
                let next = chart_of(pixel + step).filter(|c| (target - c.chart).length() < residual.length());
                if let Some(c) = next {
                    (pixel, seen) = (pixel + step, c);
                    improved = true;
                    break;
                }
                step *= 0.5;
                if jacobian.is_some() {
                    break;
                }
            }
            // A stale Jacobian that did not help is renewed; a fresh one that did not help ends the polish.
            jacobian = match (improved, jacobian) {
                (true, _) => Some(inverse),
                (false, Some(_)) => None,
                (false, None) => break,
            };
        }
        if (target - seen.chart).length() <= ACCEPT_TOLERANCE_RAD {
            Ok(Found { pixel, impact: seen.impact, seen, chart_from_pixel: None })
        } else {
            Err(Miss::OutsideFieldOfView)
        }
    }

    /// The photo pixel of the drop's centroid.
    fn center_px(&self) -> DVec2 {
        self.forward().center_px()
    }

    /// Largest angle from z_d that any sampled pixel sees, radians.
    #[must_use]
    pub fn half_fov(&self) -> f64 {
        self.half_fov
    }

    /// The equal-volume sphere's radius in photo pixels, f·tan β.
    #[must_use]
    pub fn radius_px(&self) -> f64 {
        self.forward().radius_px()
    }

    /// Scene angle per photo pixel at the centroid's pixel, radians per pixel.
    #[must_use]
    pub fn center_resolution(&self) -> f64 {
        let c = self.center_px();
        match (self.pixel_to_scene(c), self.pixel_to_scene(c + DVec2::X)) {
            (Ok(a), Ok(b)) => crate::geometry::angle_between(a.dir_cam, b.dir_cam),
            _ => 2.0 * (1.0 - 1.0 / self.ior) / self.radius_px(),
        }
    }
}

/// What the tracer shows at a pixel: the chart position of its direction, the entry's sin i (the sphere's
/// impact parameter, for the density and rim criteria of the trust), the camera ray and the path.
#[derive(Clone, Copy, Debug)]
struct Seen {
    chart: DVec2,
    impact: f64,
    ray_dir: DVec3,
    path: RefractionPath,
}

/// An inverse's answer: the pixel, its sin i, the trace it was found from (at the pixel, or at the grid's
/// guess one Newton step away), and d chart / d pixel there when the answer knows it (the grid's).
#[derive(Clone, Copy, Debug)]
struct Found {
    pixel: DVec2,
    impact: f64,
    seen: Seen,
    chart_from_pixel: Option<DMat2>,
}

/// A shaped drop's forward map alone, without the inverse (cheap to make): each photo position's refraction
/// path with the radiometry an inverse's sample of it carries, the sampling density by differences of the
/// tracer. The needle is not checked (a caller that traces every path sees it).
#[derive(Clone, Debug)]
pub struct ForwardMap {
    camera: Intrinsics,
    drop: ShapedDrop,
    frame: DropFrame,
    ior: f64,
    centre_density: f64,
}

impl ForwardMap {
    /// The forward map of `drop` (index `ior`) photographed by `camera`.
    pub fn new(camera: Intrinsics, drop: ShapedDrop, ior: f64) -> Result<Self> {
        crate::drop::model::validate_ior(ior)?;
        if drop.center.length() <= drop.bounding_radius() {
            return Err(Error::invalid("drop position", drop.center, "the camera must be outside the drop"));
        }
        let frame = DropFrame::from_sphere(drop.center, drop.radius)?;
        let centre_density = Forward { camera: &camera, drop: &drop, frame: &frame, ior }.centre_density();
        Ok(Self { camera, drop, frame, ior, centre_density })
    }

    /// The entry's sin i and the radiometry of the refraction path that photo position `pixel` sees
    /// through the drop; `None` where it sees none.
    #[must_use]
    pub fn sample(&self, pixel: DVec2) -> Option<(f64, PathRadiometry)> {
        let forward = Forward { camera: &self.camera, drop: &self.drop, frame: &self.frame, ior: self.ior };
        let seen = forward.seen(pixel)?;
        Some((seen.impact, forward.radiometry(pixel, &seen, seen.impact, None, self.centre_density)))
    }

    /// The equal-volume sphere's radius in photo pixels, f·tan β (what a map's kernel reach is measured in).
    #[must_use]
    pub fn radius_px(&self) -> f64 {
        self.camera.fx * self.frame.beta.tan()
    }
}

/// A forward sample: (chart position, pixel).
type ForwardSample = (DVec2, DVec2);

/// What the forward map needs: the camera, the drop, its frame and index.
struct Forward<'a> {
    camera: &'a Intrinsics,
    drop: &'a ShapedDrop,
    frame: &'a DropFrame,
    ior: f64,
}

impl Forward<'_> {
    /// The equal-volume sphere's radius in photo pixels, f·tan β.
    fn radius_px(&self) -> f64 {
        self.camera.fx * self.frame.beta.tan()
    }

    /// The photo pixel of the drop's centroid.
    fn center_px(&self) -> DVec2 {
        self.camera.pixel_of_ray(self.drop.center).unwrap_or(DVec2::new(self.camera.cx, self.camera.cy))
    }

    /// d chart / d pixel and d sin² i / d pixel at `pixel` by central differences of the tracer (steps of
    /// 1e-5 drop radii: truncation and rounding both near 1e-9 relative).
    fn central_jacobian(&self, pixel: DVec2) -> Option<(DMat2, DVec2)> {
        let h = 1e-5 * self.radius_px().max(1.0);
        let diff = |d: DVec2| -> Option<(DVec2, f64)> {
            let (a, b) = (self.seen(pixel + d)?, self.seen(pixel - d)?);
            Some(((a.chart - b.chart) / (2.0 * h), (a.impact * a.impact - b.impact * b.impact) / (2.0 * h)))
        };
        let (cx, sx) = diff(DVec2::new(h, 0.0))?;
        let (cy, sy) = diff(DVec2::new(0.0, h))?;
        Some((DMat2::from_cols(cx, cy), DVec2::new(sx, sy)))
    }

    /// d chart / d pixel at `pixel` (whose chart position is `at`) by forward differences taken towards the
    /// drop's centre (which stays on the drop near the rim).
    fn chart_jacobian(&self, pixel: DVec2, at: DVec2) -> Option<DMat2> {
        let h = 1e-5 * self.radius_px().max(1.0);
        let centre = self.center_px();
        let inward = |d: DVec2| if (pixel + d - centre).length() < (pixel - centre).length() { d } else { -d };
        let (dx, dy) = (inward(DVec2::new(h, 0.0)), inward(DVec2::new(0.0, h)));
        let (cx, cy) = (self.seen(pixel + dx)?.chart, self.seen(pixel + dy)?.chart);
        Some(DMat2::from_cols((cx - at) / dx.x, (cy - at) / dy.y))
    }

    /// The inverse of [`Self::chart_jacobian`] (d pixel / d chart), where it has one.
    fn inverse_jacobian(&self, pixel: DVec2, at: DVec2) -> Option<DMat2> {
        let jacobian = self.chart_jacobian(pixel, at)?;
        (jacobian.determinant().abs() > 0.0).then(|| jacobian.inverse())
    }

    /// The most photo pixels per radian of scene direction at the centroid's pixel (central differences);
    /// where the tracer cannot tell, the equal-volume sphere's at its centre, f tan β / (2(1 − 1/μ)).
    fn centre_density(&self) -> f64 {
        let c = self.center_px();
        let at = self.seen(c).map(|seen| seen.chart);
        let most = at.zip(self.central_jacobian(c)).map(|(at, (jacobian, _))| pixels_per_radian(at, jacobian).1);
        most.filter(|d| d.is_finite() && *d > 0.0).unwrap_or(self.radius_px() / (2.0 * (1.0 - 1.0 / self.ior)))
    }

    /// The radiometry of the trace `seen` of photo position `pixel`: its T both ways, the front surface's R
    /// at sin i `impact`, and the map's sampling density there relative to `centre` (most pixels per radian
    /// at the centroid's pixel) from d chart / d pixel `chart_from_pixel`, or else differences of the tracer
    /// (central, or forward towards the centre next to the rim); 0 where it cannot be told (not trusted).
    fn radiometry(
        &self,
        pixel: DVec2,
        seen: &Seen,
        impact: f64,
        chart_from_pixel: Option<DMat2>,
        centre: f64,
    ) -> PathRadiometry {
        let jacobian = chart_from_pixel
            .or_else(|| self.central_jacobian(pixel).map(|(j, _)| j))
            .or_else(|| self.chart_jacobian(pixel, seen.chart));
        let least = jacobian.map_or(0.0, |j| pixels_per_radian(seen.chart, j).0);
        let relative = least / centre;
        let (transmittance, transmittance_scalar) = seen.path.transfer(self.ior);
        PathRadiometry {
            transmittance,
            transmittance_scalar,
            reflectance: reflectance_unpolarized(impact, self.ior),
            relative_density: if relative.is_finite() { relative.clamp(0.0, 1.0) } else { 0.0 },
        }
    }

    /// The exact refraction path of `pixel` (the needle ignored: the map's geometry stays smooth across it),
    /// its geometry alone: the transfer is computed only for an answer's radiometry.
    fn seen(&self, pixel: DVec2) -> Option<Seen> {
        let ray = Ray { origin: DVec3::ZERO, dir: self.camera.ray_of_pixel(pixel) };
        let path = refraction_path(&ray, self.drop, self.ior)?;
        let impact = ray.dir.cross(path.entry_normal).length().min(1.0);
        Some(Seen { chart: chart(self.frame.drop_from_cam() * path.exit_dir), impact, ray_dir: ray.dir, path })
    }

    /// Forward samples (chart position, pixel) on rays about z_d: along each azimuth the rim is found by a
    /// scan and bisection, then samples are spaced as sin(π/2 · k/n) of the rim's distance, plus two just inside
    /// it; the rim's chart positions (the last sample of each azimuth); and the main sheet. Where the map folds
    /// the azimuth is sampled again up to its first fold, which stands for its rim.
    fn samples(&self, sampling: SamplingConfig) -> Result<Sampled> {
        let m = self.frame.cam_from_drop;
        let reach = (self.drop.bounding_radius() / self.drop.center.length()).asin().tan() * 1.01;
        let pixel_at = |rho: f64, t: f64| {
            let ray = m * DVec3::new(rho * t.cos(), rho * t.sin(), 1.0);
            self.camera.pixel_of_ray(ray.normalize())
        };
        let sees = |rho: f64, t: f64| pixel_at(rho, t).and_then(|p| self.seen(p).map(|c| (c.chart, p)));
        if sees(0.0, 0.0).is_none() {
            return Err(Error::invalid(
                "drop shape",
                &self.drop.profile.name,
                "the ray through the centroid does not see through the drop",
            ));
        }
        let azimuth = |a: usize| a as f64 / sampling.azimuths as f64 * std::f64::consts::TAU;
        // The outermost ρ that sees through: scanned inwards first, since a tilted, flattened drop can refuse
        // a refraction path (total internal reflection) inside its image too.
        let rim_of = |t: f64| -> Option<f64> {
            let scan = 64;
            let k = (0..scan).rev().find(|&k| sees(reach * k as f64 / scan as f64, t).is_some())?;
            let (mut lo, mut hi) = (reach * k as f64 / scan as f64, reach * (k + 1) as f64 / scan as f64);
            for _ in 0..40 {
                let mid = 0.5 * (lo + hi);
                if sees(mid, t).is_some() {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            Some(lo)
        };
        let n = sampling.radial.max(2);
        let spacing: Vec<f64> = (1..n)
            .map(|k| (std::f64::consts::FRAC_PI_2 * k as f64 / n as f64).sin())
            .chain([1.0 - 1e-5, 1.0 - 1e-8, 1.0])
            .collect();
        let ring = |t: f64, rim: f64| -> Vec<Option<(f64, DVec2, DVec2)>> {
            spacing.iter().map(|u| sees(rim * u, t).map(|(c, p)| (rim * u, c, p))).collect()
        };
        // The azimuths in parallel, collected in order: the samples do not depend on the thread count.
        let rings: Vec<(f64, f64, Vec<_>)> = (0..sampling.azimuths)
            .into_par_iter()
            .map(|a| {
                let t = azimuth(a);
                rim_of(t).map_or((t, 0.0, Vec::new()), |rim| (t, rim, ring(t, rim)))
            })
            .collect();
        let charts: Vec<Ring> = rings
            .iter()
            .map(|(t, rim, points)| Ring {
                azimuth: *t,
                rim: *rim,
                points: points.iter().map(|p| p.map(|(rho, c, _)| (rho, c))).collect(),
            })
            .collect();
        let sheet = MainSheet::find(&charts, |rho, t| sees(rho, t).map(|(c, _)| c));
        let pairs = |points: Vec<Option<(f64, DVec2, DVec2)>>| -> Vec<ForwardSample> {
            points.into_iter().flatten().map(|(_, c, p)| (c, p)).collect()
        };
        let (rings, beyond): (Vec<_>, Vec<_>) = rings
            .into_par_iter()
            .enumerate()
            .map(|(a, (t, _, points))| match sheet.fold(a) {
                Some(fold) => {
                    let outside = points.into_iter().filter(|p| p.is_some_and(|(rho, _, _)| rho > fold)).collect();
                    (pairs(ring(t, fold)), pairs(outside))
                }
                None => (pairs(points), Vec::new()),
            })
            .unzip();
        let mut main = vec![sees(0.0, 0.0).unwrap_or_default()];
        let rim = rings.iter().filter_map(|ring| ring.last().map(|(c, _)| *c)).collect();
        main.extend(rings.into_iter().flatten());
        Ok(Sampled { main, rim, sheet, beyond: beyond.into_iter().flatten().collect() })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::drop::PerspectiveModel;
    use crate::shape::Shape;
    use crate::view::PerspectiveView;

    const CAMERA: Intrinsics = Intrinsics { fx: 2000.0, fy: 2000.0, cx: 255.5, cy: 255.5 };

    fn model(shape: Shape, center: DVec3, axis: DVec3) -> ShapedDropModel {
        let profile = Arc::new(shape.profile(2.0).unwrap());
        let drop = ShapedDrop { profile, center, axis: axis.normalize(), radius: 2.0 };
        ShapedDropModel::new(CAMERA, drop, 1.333, SamplingConfig::default()).unwrap()
    }

    /// Pixels over the drop's image around `centre`, `radius` px: a sunflower pattern.
    fn pixels(centre: DVec2, radius: f64, n: usize) -> impl Iterator<Item = DVec2> {
        (0..n).map(move |k| {
            let (r, t) = (radius * ((k as f64 + 0.5) / n as f64).sqrt(), k as f64 * 2.399_963);
            centre + r * DVec2::new(t.cos(), t.sin())
        })
    }

    #[test]
    fn a_sphere_maps_as_the_exact_central_model() {
        let center = DVec3::new(3.0, -2.0, 40.0);
        let shaped = model(Shape::Sphere, center, -DVec3::Y);
        let exact = PerspectiveModel::new(CAMERA, DropFrame::from_sphere(center, 2.0).unwrap(), 1.333).unwrap();
        let c = CAMERA.pixel_of_ray(center).unwrap();
        for p in pixels(c, 0.999 * shaped.radius_px(), 300) {
            let (a, b) = (shaped.pixel_to_scene(p).unwrap(), exact.pixel_to_scene(p).unwrap());
            assert!(crate::geometry::angle_between(a.dir_cam, b.dir_cam) < 1e-12, "pixel {p}");
            assert!((a.impact - b.impact).abs() < 1e-9);
            let back = shaped.scene_to_pixel(b.dir_cam).unwrap();
            let want = exact.scene_to_pixel(b.dir_cam).unwrap();
            assert!((back.pixel - want.pixel).length() < 1e-6, "inverse at {p}: {} vs {}", back.pixel, want.pixel);
        }
    }

    #[test]
    fn raindrop_seen_from_the_side_round_trips_and_the_interpolant_is_close() {
        let center = DVec3::new(0.0, 0.0, 40.0);
        let m = model(Shape::Raindrop { diameter_mm: Some(4.0) }, center, -DVec3::Y);
        let c = CAMERA.pixel_of_ray(center).unwrap();
        let (mut worst, mut guess_errors) = (0.0f64, Vec::new());
        let mut count = 0;
        for p in pixels(c, 1.2 * m.radius_px(), 2000) {
            let Ok(s) = m.pixel_to_scene(p) else { continue };
            if s.impact > 0.99 {
                continue; // the outermost 1 % of sin i: a pixel there moves directions by degrees
            }
            let back = m.scene_to_pixel(s.dir_cam).unwrap_or_else(|e| panic!("{e:?} at {p} (sin i {})", s.impact));
            worst = worst.max((back.pixel - p).length());
            guess_errors.push((m.interpolated_pixel(s.dir_cam).unwrap() - p).length());
            count += 1;
        }
        guess_errors.sort_by(f64::total_cmp);
        let median = guess_errors[guess_errors.len() / 2];
        eprintln!(
            "{count} pixels: polished worst {worst:.2e} px; interpolant median {median:.2e}, max {:.2e} px",
            guess_errors.last().unwrap()
        );
        assert!(count > 1000, "{count} pixels on the drop");
        assert!(worst < 1e-6, "polished round trip off by {worst} px");
        assert!(median < 0.05, "interpolant's median error {median} px");
    }

    /// The grid's answers (one Newton step from the Hermite interpolant in certified cells) against the pixel
    /// each direction came from: within the bound the cells were certified to at their middles (where a
    /// cubic Hermite's error peaks), doubled for the Jacobian's estimate of the pixel error; sin i likewise.
    #[test]
    fn the_grid_inverse_is_within_its_certified_bound_of_the_exact_tracer() {
        let center = DVec3::new(0.0, 0.0, 40.0);
        let m = model(Shape::Raindrop { diameter_mm: Some(4.0) }, center, -DVec3::Y);
        let c = CAMERA.pixel_of_ray(center).unwrap();
        let (mut worst_px, mut worst_s, mut count) = (0.0f64, 0.0f64, 0);
        for p in pixels(c, 1.2 * m.radius_px(), 4000) {
            let Ok(s) = m.pixel_to_scene(p) else { continue };
            if s.impact > 0.99 {
                continue;
            }
            let back = m.scene_to_pixel(s.dir_cam).unwrap_or_else(|e| panic!("{e:?} at {p} (sin i {})", s.impact));
            worst_px = worst_px.max((back.pixel - p).length());
            worst_s = worst_s.max((back.impact - s.impact).abs());
            count += 1;
        }
        eprintln!(
            "{count} directions: worst {worst_px:.2e} px, sin i {worst_s:.2e}; {:.1} % of cells certified",
            100.0 * m.grid_certified_fraction()
        );
        assert!(count > 2000, "{count}");
        assert!(m.grid_certified_fraction() > 0.9, "{}", m.grid_certified_fraction());
        assert!(worst_px <= 2.0 * GRID_TOLERANCE_PX, "{worst_px} px");
        assert!(worst_s <= 2.0 * GRID_TOLERANCE_IMPACT, "sin i off by {worst_s}");
    }

    #[test]
    fn tilted_and_hanging_drops_round_trip() {
        let cases = [
            // A 6 mm drop tilted towards the camera: its flat base reflects totally inside part of its image
            // (holes without a refraction path). Measured: none of the 187 (6 mm), 313 (pendant) and 303
            // (spheroid) directions fail to invert (1 of the 6 mm drop's before the inverse took the main
            // sheet first and the image beyond its folds after, `shape::fold`; over 20000 pixels each: 6 mm
            // 80 → 24, pendant 44 → 9, a tilted spheroid:0.6 22 → 19).
            (Shape::Raindrop { diameter_mm: Some(6.0) }, DVec3::new(0.5, -1.0, -0.4), 3),
            (Shape::Pendant { bond: 0.3, needle: Some(0.5) }, -DVec3::Y, 3),
            (Shape::Spheroid { q: 1.4 }, DVec3::new(1.0, 0.2, 0.3), 3),
        ];
        for (shape, axis, max_failed) in cases {
            let center = DVec3::new(1.0, -0.5, 40.0);
            let m = model(shape, center, axis);
            let c = CAMERA.pixel_of_ray(center).unwrap();
            let (mut count, mut failed) = (0, 0);
            for p in pixels(c, 1.4 * m.radius_px(), 600) {
                let Ok(s) = m.pixel_to_scene(p) else { continue };
                if s.impact > 0.99 {
                    continue;
                }
                // Where the map folds (a concave base, a neck) another pixel may see the same direction.
                count += 1;
                let Ok(back) = m.scene_to_pixel(s.dir_cam) else {
                    failed += 1;
                    continue;
                };
                let seen = m.pixel_to_scene(back.pixel).unwrap().dir_cam;
                assert!(
                    crate::geometry::angle_between(seen, s.dir_cam) <= ACCEPT_TOLERANCE_RAD,
                    "{} at {p}",
                    m.drop.profile.name
                );
            }
            eprintln!("{}: {failed} of {count} directions not inverted", m.drop.profile.name);
            assert!(count > 150, "{count} pixels of {}", m.drop.profile.name);
            assert!(failed <= max_failed, "{failed} of {count} directions of {} not inverted", m.drop.profile.name);
        }
    }

    /// Figure 9(c)'s drop (`pendant:0.3:0.4`) as the command places it from the circle of a 240² render
    /// (`examples/scenes/figure9c.toml` at 240 × 240), and the photo's camera.
    fn figure9c_pendant() -> (ShapedDropModel, Intrinsics) {
        use crate::shape::{place, Outline, Placement, Shape};
        let camera = Intrinsics::from_focal_px(2500.0, 240, 240, None).unwrap();
        let placement = Placement {
            shape: Shape::Pendant { bond: 0.3, needle: Some(0.4) },
            axis_cam: None,
            radius_mm: None,
            ior: 1.333,
        };
        let circle = crate::drop::DropCircle::new(DVec2::new(119.5, 98.527), 54.539).unwrap();
        (place(&placement, &Outline::Circle(circle), &camera).unwrap().0, camera)
    }

    /// The sign of det d chart / d pixel at `pixel` by central differences of the tracer (`None` where a
    /// difference leaves the drop).
    fn orientation(m: &ShapedDropModel, pixel: DVec2) -> Option<f64> {
        let at = |d: DVec2| m.pixel_to_scene(pixel + d).ok().map(|s| chart(m.frame.drop_from_cam() * s.dir_cam));
        let h = 1e-5;
        let (x, y) = (at(DVec2::X * h)? - at(-DVec2::X * h)?, at(DVec2::Y * h)? - at(-DVec2::Y * h)?);
        Some(x.perp_dot(y).signum())
    }

    /// The map of a pendant drop folds at its neck: the neck shows a second, mirrored image of directions
    /// the body shows too. Its 90° forward view (the rows 90–139 of a 160² view, where the neck's directions
    /// lie) took either image pixel by pixel and left holes where neither polish converged (measured over the
    /// whole view before: 6 directions unanswered among at least 6 of 8 answered neighbours, 301 answers from
    /// the neck). Every answer must agree with the tracer, and inside the body's image there
    /// must be neither holes nor neck answers (at the field's edge, where only the neck's polish converges
    /// within its budget, a neck answer sees the same direction).
    #[test]
    fn a_pendant_drops_view_takes_the_bodys_image_without_holes() {
        let (m, _) = figure9c_pendant();
        let main = orientation(&m, m.center_px()).unwrap();
        let view =
            PerspectiveView::new(crate::view::Orientation::from_degrees(0.0, 0.0, 0.0), 90f64.to_radians(), 160, 160)
                .unwrap();
        let (rows, width) = (90..140, 160usize);
        // Per view pixel: `None` unanswered, else whether the answer has the body's orientation.
        let answers: Vec<Vec<Option<bool>>> = rows
            .map(|y| {
                (0..width)
                    .map(|x| {
                        let dir = m.frame.cam_from_drop * view.dir_drop(DVec2::new(x as f64, f64::from(y)));
                        let found = m.scene_to_pixel(dir).ok()?;
                        let seen = m.pixel_to_scene(found.pixel).unwrap().dir_cam;
                        assert!(crate::geometry::angle_between(seen, dir) <= ACCEPT_TOLERANCE_RAD, "({x}, {y})");
                        Some(orientation(&m, found.pixel) != Some(-main))
                    })
                    .collect()
            })
            .collect();
        let (mut holes, mut neck, mut answered) = (0, 0, 0);
        for (j, row) in answers.iter().enumerate() {
            for (i, answer) in row.iter().enumerate() {
                let body_neighbours = (j.saturating_sub(1)..(j + 2).min(answers.len()))
                    .flat_map(|b| (i.saturating_sub(1)..(i + 2).min(width)).map(move |a| (a, b)))
                    .filter(|&(a, b)| (a, b) != (i, j) && answers[b][a] == Some(true))
                    .count();
                answered += usize::from(answer.is_some());
                holes += usize::from(answer.is_none() && body_neighbours >= 6);
                neck += usize::from(*answer == Some(false) && body_neighbours >= 6);
            }
        }
        eprintln!("{answered} directions answered; inside the body's image {holes} holes, {neck} neck answers");
        assert!(answered > 6000, "{answered}");
        assert_eq!((holes, neck), (0, 0), "holes and neck answers inside the body's image");
        assert!(m.folded_azimuths() > 0, "the neck folds the map");
    }

    #[test]
    fn the_camera_inside_the_drop_is_an_error() {
        let profile = Arc::new(Shape::Spheroid { q: 0.5 }.profile(2.0).unwrap());
        let drop = ShapedDrop { profile, center: DVec3::new(0.0, 0.0, 1.5), axis: -DVec3::Y, radius: 2.0 };
        assert!(ShapedDropModel::new(CAMERA, drop, 1.333, SamplingConfig::default()).is_err());
    }
}
