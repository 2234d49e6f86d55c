//! Stereo experiments: a two-drop scene rendered by the renderer, run through the pipeline, and compared with
//! the renderer's ground-truth depth, one parameter changed at a time.
//!
//! Parameters ([`Parameter`]): the baseline (the drops moved apart symmetrically along the line joining
//! them), the drops' radius in photo pixels (their physical radius scaled at fixed centres until their
//! silhouette circles have it), the scene depth
//! (every plane moved along z so that the first one's centre is at the value), image noise (Gaussian, σ in
//! linear light, seeded per pixel), and the drops' distance (their centres scaled along their lines of sight,
//! radius fixed). Truth: the renderer's depth image (G, the z of the scene point a pixel shows through a
//! drop, from the exact exit ray), bilinear at the photo pixel behind each left match.

use super::pipeline::{median, percentile, run_stereo, StereoConfig, StereoPoint, StereoResult};
use super::DropScale;
use crate::drop::{DropCircle, DropFrame};
use crate::error::{Error, Result};
use crate::image_buf::LinearImage;
use crate::render::random::Rng;
use crate::render::DropSpec;
use crate::scene::Scene;
use glam::{DVec2, DVec3};

/// What a sweep varies.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Parameter {
    /// Distance between the drop centres, mm.
    BaselineMm,
    /// The drops' radius in photo pixels.
    DropRadiusPx,
    /// z of the first plane's centre, mm (all planes move together).
    SceneDepthMm,
    /// Standard deviation of additive Gaussian noise, linear light.
    Noise,
    /// Mean distance of the drops from the camera, mm.
    DropDistanceMm,
}

impl Parameter {
    /// The parameter named `name` (`baseline`, `drop_radius_px`, `scene_depth`, `noise`, `drop_distance`).
    pub fn parse(name: &str) -> Result<Self> {
        Ok(match name {
            "baseline" => Self::BaselineMm,
            "drop_radius_px" => Self::DropRadiusPx,
            "scene_depth" => Self::SceneDepthMm,
            "noise" => Self::Noise,
            "drop_distance" => Self::DropDistanceMm,
            other => {
                return Err(Error::invalid(
                    "--sweep",
                    other,
                    "the parameter must be baseline, drop_radius_px, scene_depth, noise or drop_distance",
                ))
            }
        })
    }

    /// The name `parse` takes.
    #[must_use]
    pub fn name(&self) -> &'static str {
        match self {
            Self::BaselineMm => "baseline",
            Self::DropRadiusPx => "drop_radius_px",
            Self::SceneDepthMm => "scene_depth",
            Self::Noise => "noise",
            Self::DropDistanceMm => "drop_distance",
        }
    }

    /// Axis label with units.
    #[must_use]
    pub fn label(&self) -> &'static str {
        match self {
            Self::BaselineMm => "baseline (mm)",
            Self::DropRadiusPx => "drop radius (photo px)",
            Self::SceneDepthMm => "scene depth: first plane's z (mm)",
            Self::Noise => "image noise σ (linear light)",
            Self::DropDistanceMm => "drop distance from the camera (mm)",
        }
    }
}

/// One trial's figures.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Trial {
    /// Baseline, mm.
    pub baseline_mm: f64,
    /// Smaller drop radius, photo pixels.
    pub drop_radius_px: f64,
    /// Mean drop distance, mm.
    pub drop_distance_mm: f64,
    /// First plane's z, mm (0 without planes).
    pub scene_depth_mm: f64,
    /// Noise σ.
    pub noise: f64,
    /// Points with a ground truth.
    pub points: usize,
    /// Share of the left rectified view with a point whose truth is known.
    pub coverage: f64,
    /// Median |z − z_true|, mm (none without points).
    pub median_error_mm: Option<f64>,
    /// 90th percentile of |z − z_true|, mm (none without points).
    pub p90_error_mm: Option<f64>,
    /// Median predicted uncertainty, mm (none without points).
    pub median_predicted_mm: Option<f64>,
}

/// The scene with `parameter` set to `value` (noise is applied to the photo, not the scene).
pub fn vary(scene: &Scene, parameter: Parameter, value: f64) -> Result<Scene> {
    if scene.drops.len() != 2 {
        return Err(Error::invalid("scene", scene.drops.len(), "a stereo experiment needs exactly two drops"));
    }
    if !value.is_finite() || (value <= 0.0 && parameter != Parameter::Noise) || value < 0.0 {
        return Err(Error::invalid(format!("--sweep {}", parameter.name()), value, "out of range"));
    }
    let mut s = scene.clone();
    let centres = [s.drops[0].drop.spec.sphere.center, s.drops[1].drop.spec.sphere.center];
    match parameter {
        Parameter::BaselineMm => {
            let mid = 0.5 * (centres[0] + centres[1]);
            let dir = (centres[1] - centres[0]).try_normalize().unwrap_or(DVec3::X);
            s.drops[0].drop.spec.sphere.center = mid - 0.5 * value * dir;
            s.drops[1].drop.spec.sphere.center = mid + 0.5 * value * dir;
        }
        Parameter::DropRadiusPx => {
            for d in &mut s.drops {
                let sphere = &mut d.drop.spec.sphere;
                // Start on-axis (a = Z sin atan(r/f)), then rescale until the silhouette circle (wider off
                // axis) has the radius asked for.
                sphere.radius = sphere.center.length() * (value / s.camera.fx).atan().sin();
                for _ in 0..20 {
                    let Some(seen) = DropFrame::from_sphere(sphere.center, sphere.radius)
                        .ok()
                        .and_then(|f| f.silhouette_circle(&s.camera))
                    else {
                        break;
                    };
                    if (seen.radius_px - value).abs() < 1e-9 * value {
                        break;
                    }
                    sphere.radius *= value / seen.radius_px;
                }
            }
        }
        Parameter::SceneDepthMm => {
            let Some(first) = s.world.planes.first().map(|p| p.center.z) else {
                return Err(Error::invalid("--sweep scene_depth", value, "the scene has no [[plane]]"));
            };
            for p in &mut s.world.planes {
                p.center.z += value - first;
            }
            let nearest = s.world.planes.iter().map(|p| p.center.z).fold(f64::INFINITY, f64::min);
            let farthest_drop =
                s.drops.iter().map(|d| d.drop.spec.sphere.center.z + d.drop.spec.sphere.radius).fold(0.0, f64::max);
            if nearest <= farthest_drop {
                return Err(Error::invalid(
                    "--sweep scene_depth",
                    value,
                    format!(
                        "puts a plane at z {nearest:.1} mm, not beyond the drops (which reach z {farthest_drop:.1} mm)"
                    ),
                ));
            }
        }
        Parameter::Noise => {}
        Parameter::DropDistanceMm => {
            let mean = 0.5 * (centres[0].length() + centres[1].length());
            for (d, c) in s.drops.iter_mut().zip(centres) {
                d.drop.spec.sphere.center = c * (value / mean);
            }
        }
    }
    // Both drops must stay inside the photo.
    for d in &s.drops {
        let sphere = d.drop.spec.sphere;
        let inside = DropFrame::from_sphere(sphere.center, sphere.radius)
            .ok()
            .and_then(|f| f.silhouette_circle(&s.camera))
            .is_some_and(|c| c.is_inside(s.width, s.height));
        if !inside {
            return Err(Error::invalid(
                format!("--sweep {}", parameter.name()),
                value,
                format!(
                    "moves a drop (now at {:.1} mm, radius {:.3} mm) out of the photo",
                    sphere.center, sphere.radius
                ),
            ));
        }
    }
    Ok(s)
}

/// Adds Gaussian noise of standard deviation `sigma` (Box–Muller, seeded per pixel) to RGB.
pub fn add_noise(image: &mut LinearImage, sigma: f64, seed: u64) {
    if sigma <= 0.0 {
        return;
    }
    let w = image.width;
    for (i, p) in image.pixels.iter_mut().enumerate() {
        let mut rng = Rng::for_pixel(i as u32 % w, i as u32 / w, seed ^ 0x5eed);
        for c in p.iter_mut().take(3) {
            let (u1, u2) = (1.0 - rng.next_f64(), rng.next_f64());
            let g = (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos();
            *c = (f64::from(*c) + sigma * g) as f32;
        }
    }
}

/// The first two drops of `scene` as the pipeline takes them: their specs, the circles fitted to their exact
/// silhouettes, and their physical radii as the scale.
pub fn stereo_pair(scene: &Scene) -> Result<([DropSpec; 2], Vec<DropCircle>, [DropScale; 2])> {
    let (Some(a), Some(b)) = (scene.drops.first(), scene.drops.get(1)) else {
        return Err(Error::invalid("scene", scene.drops.len(), "needs two drops"));
    };
    let spheres = [a.drop.spec, b.drop.spec];
    let circles = spheres
        .iter()
        .map(|d| {
            DropFrame::from_sphere(d.sphere.center, d.sphere.radius)?
                .silhouette_circle(&scene.camera)
                .ok_or_else(|| Error::invalid("scene", d.sphere.center, "a drop's silhouette leaves the image plane"))
        })
        .collect::<Result<Vec<_>>>()?;
    Ok((spheres, circles, spheres.map(|d| DropScale::RadiusMm(d.sphere.radius))))
}

/// Renders `scene`, adds `noise`, runs the pipeline and compares with the renderer's depth.
pub fn run_trial(scene: &Scene, noise: f64, config: &StereoConfig) -> Result<Trial> {
    let plan = scene.plan(1.0);
    let rendered = scene.render(&plan.config);
    let mut photo = rendered.image;
    add_noise(&mut photo, noise, scene.seed);
    let (spheres, circles, scales) = stereo_pair(scene)?;
    let result = run_stereo(&photo, &circles, &scene.camera, &scales, spheres[0].ior, config)?;
    let mut errors = Vec::new();
    let mut predicted = Vec::new();
    let mut covered = std::collections::HashSet::new();
    for (p, z) in with_truth(&result, &rendered.depth) {
        errors.push((p.point.z - z).abs());
        predicted.push(p.uncertainty_mm);
        covered.insert((p.left_px.x.round() as i64, p.left_px.y.round() as i64));
    }
    let view = &result.views[0];
    let circles_px = circles.iter().map(|c| c.radius_px).fold(f64::INFINITY, f64::min);
    Ok(Trial {
        baseline_mm: result.pair.baseline_mm,
        drop_radius_px: circles_px,
        drop_distance_mm: 0.5 * (spheres[0].sphere.center.length() + spheres[1].sphere.center.length()),
        scene_depth_mm: scene.world.planes.first().map_or(0.0, |p| p.center.z),
        noise,
        points: errors.len(),
        coverage: covered.len() as f64 / f64::from(view.width * view.height),
        median_error_mm: median(errors.iter().copied()),
        p90_error_mm: percentile(errors.iter().copied(), 0.9),
        median_predicted_mm: median(predicted),
    })
}

/// The points of `result` whose true depth the renderer's `depth` image knows, each with that depth (mm): the
/// scene z the left drop's pixel shows, read where the point's left view pixel looks in the photo.
pub fn with_truth<'a>(
    result: &'a StereoResult,
    depth: &'a LinearImage,
) -> impl Iterator<Item = (&'a StereoPoint, f64)> {
    result.points.iter().filter_map(move |p| {
        let photo_px = result.pair.photo_pixel(0, p.left_px)?;
        bilinear_positive(depth, photo_px).map(|z| (p, z))
    })
}

/// The G channel (scene z through a drop) at `p`, bilinear over the four neighbours, only where all four are
/// positive (a plane, not infinity).
fn bilinear_positive(depth: &LinearImage, p: DVec2) -> Option<f64> {
    let (x0, y0) = (p.x.floor(), p.y.floor());
    if !(x0 >= 0.0 && y0 >= 0.0 && x0 + 1.0 < f64::from(depth.width) && y0 + 1.0 < f64::from(depth.height)) {
        return None;
    }
    let (fx, fy) = (p.x - x0, p.y - y0);
    let g = |dx: u32, dy: u32| f64::from(depth.get(x0 as u32 + dx, y0 as u32 + dy)[1]);
    let v = [g(0, 0), g(1, 0), g(0, 1), g(1, 1)];
    if v.iter().any(|z| !(*z > 0.0)) {
        return None;
    }
    Some(crate::numeric::bilinear(v, fx, fy))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::parse_scene;

    const SCENE: &str = "[camera]\nwidth = 1280\nheight = 400\nfocal_px = 3000.0\n\n\
        [[drop]]\ncenter_mm = [-20.0, 0.5, 120.0]\nradius_mm = 2.5\n\n\
        [[drop]]\ncenter_mm = [20.0, -0.5, 121.0]\nradius_mm = 2.5\n\n\
        [[plane]]\ncenter_mm = [0.0, 0.0, 600.0]\nnormal = [0.0, 0.0, -1.0]\nup = [0.0, -1.0, 0.0]\n\
        size_mm = [1400.0, 1400.0]\nradiance = [0.5, 0.5, 0.5]\n";

    fn scene() -> Scene {
        parse_scene(SCENE, std::path::Path::new("s.toml")).unwrap()
    }

    #[test]
    fn each_parameter_changes_what_it_names_and_nothing_else() {
        let s = scene();
        let c = |s: &Scene, k: usize| s.drops[k].drop.spec.sphere.center;
        let b = vary(&s, Parameter::BaselineMm, 30.0).unwrap();
        assert!(((c(&b, 1) - c(&b, 0)).length() - 30.0).abs() < 1e-12);
        assert!((0.5 * (c(&b, 0) + c(&b, 1)) - 0.5 * (c(&s, 0) + c(&s, 1))).length() < 1e-12, "midpoint kept");
        let r = vary(&s, Parameter::DropRadiusPx, 40.0).unwrap();
        for k in 0..2 {
            let sphere = r.drops[k].drop.spec.sphere;
            let circle = DropFrame::from_sphere(sphere.center, sphere.radius).unwrap().silhouette_circle(&r.camera);
            assert!((circle.unwrap().radius_px - 40.0).abs() < 1e-6, "{:?}", circle);
        }
        let d = vary(&s, Parameter::SceneDepthMm, 900.0).unwrap();
        assert_eq!(d.world.planes[0].center.z, 900.0);
        let z = vary(&s, Parameter::DropDistanceMm, 150.0).unwrap();
        assert!((0.5 * (c(&z, 0).length() + c(&z, 1).length()) - 150.0).abs() < 1e-9);
        assert_eq!(z.drops[0].drop.spec.sphere.radius, 2.5);
        assert!(vary(&s, Parameter::BaselineMm, 80.0).is_err(), "drops pushed out of the photo");
        assert!(vary(&s, Parameter::Noise, -1.0).is_err());
        assert!(Parameter::parse("focal").is_err());
    }

    #[test]
    fn noise_has_the_standard_deviation_asked_for() {
        let mut img = LinearImage::filled(200, 100, [0.5, 0.5, 0.5, 1.0]);
        add_noise(&mut img, 0.02, 7);
        let v: Vec<f64> = img.pixels.iter().map(|p| f64::from(p[1]) - 0.5).collect();
        let mean = v.iter().sum::<f64>() / v.len() as f64;
        let sd = (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / v.len() as f64).sqrt();
        // 20,000 samples: the standard error of σ is σ/√(2n) = 1e-4.
        assert!((sd - 0.02).abs() < 5e-4 && mean.abs() < 5e-4, "sd {sd}, mean {mean}");
    }
}
