//! The stereo pipeline: two drop circles in one photo → rectified pair → matches → exact exit rays →
//! triangulated points with residuals and predicted uncertainties → mesh and dense depth.
//!
//! Every match (dense or sparse) becomes two exact exit rays: the rectified pixel's direction, the photo
//! pixel that sees it through the drop (central model, exact for directions), and that pixel's camera ray
//! traced through the sphere. The predicted uncertainty of a point is how far it moves when its right match
//! moves by the matching precision along the row: docs/PHYSICS.md section 5's δZ ≈ Z² (dθ/dρ) δρ / B, evaluated
//! through the exact geometry instead of at the drop centre (so it grows towards the rim).

use super::matching::{match_corners, match_dense, DisparityMap, Gray, Match, MatchConfig};
use super::mesh::{Mesh, MeshConfig};
use super::placement::{place_drop, DropScale, PlacedDrop};
use super::rectify::RectifiedPair;
use super::triangulation::{triangulate_midpoint, triangulate_optimal};
use crate::camera::Intrinsics;
use crate::drop::DropCircle;
use crate::error::{Error, Result};
use crate::image_buf::LinearImage;
use crate::resample::MapConfig;
use glam::{DVec2, DVec3};
use rayon::prelude::*;

/// The smallest drop radius the pipeline accepts, photo pixels: its rectified views are then about 37 px
/// wide at 60°, room for a few 7 × 7 matching windows.
pub const MIN_STEREO_RADIUS_PX: f64 = 16.0;

/// How the pipeline runs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StereoConfig {
    /// Horizontal field of view of the rectified views, radians (default 60°).
    pub hfov: f64,
    /// Matching precision assumed by the uncertainty model, rectified pixels (default 0.5).
    pub match_precision_px: f64,
    /// Nearest scene point searched for, in baselines from the drops (sets the largest disparity; default 2).
    pub min_range_baselines: f64,
    /// Matching settings (the disparity range is set from the geometry).
    pub matching: MatchConfig,
    /// Mesh culling.
    pub mesh: MeshConfig,
    /// Which matches become points (default both).
    pub matches: MatchKinds,
    /// How two exit rays become a point (default optimal).
    pub triangulation: TriangulationMethod,
}

/// Which matches the pipeline uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MatchKinds {
    /// The dense row matches and the corner matches.
    DenseAndSparse,
    /// Only the dense row matches.
    Dense,
    /// Only the corner matches (the dense matcher is not run).
    Sparse,
}

/// The two-ray triangulation.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TriangulationMethod {
    /// The point minimizing the angular error (Lee & Civera's L2 form).
    Optimal,
    /// The midpoint of the shortest segment between the rays.
    Midpoint,
}

impl Default for StereoConfig {
    fn default() -> Self {
        Self {
            hfov: 60f64.to_radians(),
            match_precision_px: 0.5,
            min_range_baselines: 2.0,
            matching: MatchConfig::default(),
            mesh: MeshConfig::default(),
            matches: MatchKinds::DenseAndSparse,
            triangulation: TriangulationMethod::Optimal,
        }
    }
}

/// A reconstructed point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StereoPoint {
    /// Camera-frame position, mm (units of the drop radius when not metric).
    pub point: DVec3,
    /// Position in the left rectified view, pixels.
    pub left_px: DVec2,
    /// Disparity x_left − x_right, rectified pixels.
    pub disparity: f64,
    /// RMS angular error of the two exit rays, radians.
    pub residual_rad: f64,
    /// Predicted uncertainty: how far the point moves for a right match off by the matching precision, mm.
    pub uncertainty_mm: f64,
    /// Linear RGB of the left view at the match.
    pub colour: [f32; 3],
    /// Match confidence in [0, 1].
    pub confidence: f64,
    /// From a corner match rather than the dense map.
    pub sparse: bool,
}

/// Everything the pipeline produces.
#[derive(Debug)]
pub struct StereoResult {
    /// The drops as given, placed in 3D.
    pub drops: [PlacedDrop; 2],
    /// The rectified pair.
    pub pair: RectifiedPair,
    /// Left and right rectified views (alpha: trust).
    pub views: [LinearImage; 2],
    /// Dense disparity of the left view.
    pub disparity: DisparityMap,
    /// The points (dense, then sparse).
    pub points: Vec<StereoPoint>,
    /// Matches whose rays gave no point or a point behind the camera.
    pub rejected: usize,
    /// The mesh over `points` in the left view.
    pub mesh: Mesh,
    /// Camera-frame depth z (mm) per left view pixel, alpha 1 where the mesh covers it.
    pub depth: LinearImage,
    /// Vertical disparities (left row − right row) that non-central rays leave, at a sample of the points.
    pub vertical_disparity: Vec<f64>,
}

/// Validates the drops and places them.
pub fn place_pair(
    circles: &[DropCircle],
    photo_size: (u32, u32),
    camera: &Intrinsics,
    scales: &[DropScale],
) -> Result<[PlacedDrop; 2]> {
    check_circles(circles, photo_size)?;
    if scales.len() != 2 {
        return Err(Error::invalid("--drop-radius-mm", scales.len(), "give one value or one per drop"));
    }
    Ok([place_drop(&circles[0], camera, scales[0])?, place_drop(&circles[1], camera, scales[1])?])
}

/// Checks that there are two circles, each large enough to match, inside the photo, and apart.
pub fn check_circles(circles: &[DropCircle], photo_size: (u32, u32)) -> Result<()> {
    if circles.len() != 2 {
        return Err(Error::invalid("--drop", circles.len(), "stereo needs exactly two drops"));
    }
    for c in circles {
        if !(c.radius_px >= MIN_STEREO_RADIUS_PX) {
            return Err(Error::invalid(
                "--drop",
                format!("{},{},{}", c.center.x, c.center.y, c.radius_px),
                format!("too small to match: the smallest supported radius is {MIN_STEREO_RADIUS_PX} px"),
            ));
        }
        if !c.is_inside(photo_size.0, photo_size.1) {
            return Err(Error::invalid(
                "--drop",
                format!("{},{},{}", c.center.x, c.center.y, c.radius_px),
                format!("the circle must lie inside the {}x{} photo", photo_size.0, photo_size.1),
            ));
        }
    }
    let gap = (circles[0].center - circles[1].center).length();
    if !(gap > circles[0].radius_px + circles[1].radius_px) {
        return Err(Error::invalid(
            "--drop",
            format!("centres {gap:.1} px apart"),
            "the two circles overlap: give two separate drops",
        ));
    }
    Ok(())
}

/// Runs the pipeline on `photo` (linear light) with the two drops `circles`.
pub fn run_stereo(
    photo: &LinearImage,
    circles: &[DropCircle],
    camera: &Intrinsics,
    scales: &[DropScale],
    ior: f64,
    config: &StereoConfig,
) -> Result<StereoResult> {
    let drops = place_pair(circles, (photo.width, photo.height), camera, scales)?;
    run_stereo_placed(photo, drops, camera, ior, config)
}

/// Runs the pipeline on `photo` (linear light) with the two drops placed already (spheres by
/// [`place_pair`], shaped drops by [`super::placement::place_shaped`]; their circles checked by
/// [`check_circles`]).
pub fn run_stereo_placed(
    photo: &LinearImage,
    drops: [PlacedDrop; 2],
    camera: &Intrinsics,
    ior: f64,
    config: &StereoConfig,
) -> Result<StereoResult> {
    let circles = [drops[0].circle, drops[1].circle];
    if !(config.match_precision_px > 0.0 && config.hfov > 0.0 && config.hfov < 2.5) {
        return Err(Error::invalid("stereo config", format!("{config:?}"), "precision and field of view out of range"));
    }
    // One rectified pixel per photo pixel at the centre of the smaller drop.
    let radius_px = circles[0].radius_px.min(circles[1].radius_px);
    let focal = radius_px / (2.0 * (1.0 - 1.0 / ior));
    let width = (2.0 * focal * (0.5 * config.hfov).tan()).round().max(8.0) as u32;
    let height = (f64::from(width) * 0.75).round() as u32;
    let pair = RectifiedPair::new([&drops[0], &drops[1]], camera, ior, config.hfov, (width, height))?;
    let views = pair.resample(photo, &MapConfig::default())?;
    let (gl, gr) = (Gray::from_linear(&views[0]), Gray::from_linear(&views[1]));
    let max_disparity = (pair.focal_px() / config.min_range_baselines).ceil() as i32 + 2;
    let matching = MatchConfig { max_disparity: max_disparity.min(width as i32 / 2), ..config.matching };
    let disparity = if config.matches == MatchKinds::Sparse {
        let n = (width * height) as usize;
        DisparityMap {
            width: width as usize,
            height: height as usize,
            disparity: vec![None; n],
            confidence: vec![0.0; n],
        }
    } else {
        match_dense(&gl, &gr, &matching)
    };
    let mut matches: Vec<Match> = Vec::new();
    for y in 0..disparity.height {
        for x in 0..disparity.width {
            let i = y * disparity.width + x;
            if let Some(d) = disparity.disparity[i] {
                let (x, y) = (x as f64, y as f64);
                let confidence = disparity.confidence[i];
                matches.push(Match { x_left: x, x_right: x - d, y, confidence, sparse: false });
            }
        }
    }
    if config.matches != MatchKinds::Dense {
        matches.extend(match_corners(&gl, &gr, &views[0], &matching));
    }
    let triangulated: Vec<Option<StereoPoint>> = matches
        .par_iter()
        .map(|m| point_of_match(&pair, &views[0], m, config.match_precision_px, config.triangulation))
        .collect();
    let rejected = triangulated.iter().filter(|p| p.is_none()).count();
    let points: Vec<StereoPoint> = triangulated.into_iter().flatten().collect();
    let vertices: Vec<(f64, f64, f64)> = points.iter().map(|p| (p.left_px.x, p.left_px.y, p.point.z)).collect();
    let mesh = Mesh::build(&vertices, &config.mesh);
    let mut depth = LinearImage::filled(width, height, [0.0; 4]);
    for y in 0..height {
        for x in 0..width {
            if let Some(z) = mesh.depth_at(f64::from(x), f64::from(y)) {
                depth.set(x, y, [z as f32, z as f32, z as f32, 1.0]);
            }
        }
    }
    let step = (points.len() / 400).max(1);
    let vertical_disparity: Vec<f64> =
        points.par_iter().step_by(step).filter_map(|p| pair.vertical_disparity(p.point)).collect();
    Ok(StereoResult { drops, pair, views, disparity, points, rejected, mesh, depth, vertical_disparity })
}

/// A match's two exact exit rays, triangulated; `None` for rays that give no point or one behind the camera.
fn point_of_match(
    pair: &RectifiedPair,
    left: &LinearImage,
    m: &Match,
    precision_px: f64,
    method: TriangulationMethod,
) -> Option<StereoPoint> {
    let triangulate = match method {
        TriangulationMethod::Optimal => triangulate_optimal,
        TriangulationMethod::Midpoint => triangulate_midpoint,
    };
    let (pl, pr) = (DVec2::new(m.x_left, m.y), DVec2::new(m.x_right, m.y));
    let ray_l = pair.exit_ray(0, pl)?;
    let t = triangulate(&ray_l, &pair.exit_ray(1, pr)?)?;
    if !(t.point.z > 0.0) {
        return None;
    }
    let moved = triangulate(&ray_l, &pair.exit_ray(1, pr - DVec2::X * precision_px)?)?;
    let (x, y) = (m.x_left.round() as u32, m.y.round() as u32);
    let c = left.get(x.min(left.width - 1), y.min(left.height - 1));
    Some(StereoPoint {
        point: t.point,
        left_px: pl,
        disparity: m.x_left - m.x_right,
        residual_rad: t.residual(),
        uncertainty_mm: (moved.point - t.point).length(),
        colour: [c[0], c[1], c[2]],
        confidence: m.confidence,
        sparse: m.sparse,
    })
}

pub use crate::numeric::{median, percentile};
