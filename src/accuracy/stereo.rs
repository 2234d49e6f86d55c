//! The stereo rows of the accuracy measurement: dense against sparse matching, midpoint against optimal
//! triangulation, on a rendered two-drop scene with the renderer's ground-truth depth.
//!
//! The scene is [`crate::stereo::two_drops`]'s (the stereo tests' scene, built in code so the command needs no
//! files): two 2.5 mm water drops 40 mm apart, 120 mm from the camera, before a textured plane tilted 17°
//! about 0.6 m away, refraction only. The quick run shrinks the lens (drops 25 px instead of 62 px in radius).
//! Each option runs the whole pipeline on the same rendered photo; its time is per output megapixel of the left
//! rectified view, and its error the |z − z_true| / z_true of its points against the renderer's depth through
//! the left drop (median, p95).

use super::{on_threads, timed_median, Row, Settings};
use crate::error::Result;
use crate::stereo::experiment::{stereo_pair, with_truth};
use crate::stereo::pipeline::{median, percentile, run_stereo, MatchKinds, StereoConfig, TriangulationMethod};
use crate::stereo::two_drops::{render_refraction_only, two_drop_scene, FULL_FOCAL_PX};

/// The quick run's focal length: drops of about 25 px radius in a 512 × 160 photo.
pub const QUICK_FOCAL_PX: f64 = 1200.0;

/// The stereo rows.
pub fn rows(settings: &Settings) -> Result<Vec<Row>> {
    let scene = two_drop_scene(if settings.quick { QUICK_FOCAL_PX } else { FULL_FOCAL_PX })?;
    let rendered = render_refraction_only(&scene);
    let (specs, circles, scales) = stereo_pair(&scene)?;
    let all = rayon::current_num_threads();
    let options = [
        ("stereo_matching", "dense+sparse", MatchKinds::DenseAndSparse, TriangulationMethod::Optimal),
        ("stereo_matching", "dense", MatchKinds::Dense, TriangulationMethod::Optimal),
        ("stereo_matching", "sparse", MatchKinds::Sparse, TriangulationMethod::Optimal),
        ("stereo_triangulation", "optimal", MatchKinds::DenseAndSparse, TriangulationMethod::Optimal),
        ("stereo_triangulation", "midpoint", MatchKinds::DenseAndSparse, TriangulationMethod::Midpoint),
    ];
    let mut rows = Vec::new();
    for (group, option, matches, triangulation) in options {
        let stereo = StereoConfig { matches, triangulation, ..StereoConfig::default() };
        let run = || run_stereo(&rendered.image, &circles, &scene.camera, &scales, specs[0].ior, &stereo);
        let (t1, _) = on_threads(1, || timed_median(settings.repeats, run))?;
        let (tn, result) = on_threads(all, || timed_median(settings.repeats, run))?;
        let view = &result.views[0];
        let megapixels = f64::from(view.width * view.height) / 1e6;
        let rel: Vec<f64> = with_truth(&result, &rendered.depth).map(|(p, z)| (p.point.z - z).abs() / z).collect();
        let depth_rel = median(rel.iter().copied()).zip(percentile(rel.iter().copied(), 0.95)).map(|(m, p)| [m, p]);
        rows.push(Row {
            group: group.into(),
            option: option.into(),
            ms_per_mp_1_thread: t1.cpu * 1e3 / megapixels,
            ms_per_mp_all_threads: tn.wall * 1e3 / megapixels,
            depth_rel,
            note: format!(
                "{} points with a known depth of {}, {} × {} rectified views",
                rel.len(),
                result.points.len(),
                view.width,
                view.height
            ),
            ..Row::default()
        });
    }
    Ok(rows)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::stereo::pipeline::{place_pair, MIN_STEREO_RADIUS_PX};
    use crate::stereo::RectifiedPair;

    #[test]
    fn the_quick_run_measures_the_same_scene_smaller_and_the_pipeline_accepts_it() {
        // What `accuracy --quick` changes for the stereo rows is the lens alone: the same drops and plane,
        // imaged 0.4 × as large, still above the pipeline's smallest drop and still a valid pair. (The rows
        // themselves, finite and physical, are checked on the quick run by tests/accuracy_cli.rs.)
        let [quick, full] = [QUICK_FOCAL_PX, FULL_FOCAL_PX].map(|f| two_drop_scene(f).unwrap());
        let centres = |s: &crate::scene::Scene| s.drops.iter().map(|d| d.drop.spec.sphere).collect::<Vec<_>>();
        assert_eq!(centres(&quick), centres(&full));
        let (_, quick_circles, scales) = stereo_pair(&quick).unwrap();
        let (_, full_circles, _) = stereo_pair(&full).unwrap();
        for (q, f) in quick_circles.iter().zip(&full_circles) {
            let ratio = q.radius_px / f.radius_px;
            assert!((ratio - QUICK_FOCAL_PX / FULL_FOCAL_PX).abs() < 1e-3, "radius ratio {ratio}");
            assert!(q.radius_px >= MIN_STEREO_RADIUS_PX, "{} px: too small for the pipeline", q.radius_px);
        }
        let drops = place_pair(&quick_circles, (quick.width, quick.height), &quick.camera, &scales).unwrap();
        for (placed, sphere) in drops.iter().zip(centres(&quick)) {
            assert!((placed.frame.center - sphere.center).length() < 1e-3, "placed at {}", placed.frame.center);
        }
        let hfov = StereoConfig::default().hfov;
        assert!(RectifiedPair::new([&drops[0], &drops[1]], &quick.camera, 1.333, hfov, (64, 48)).is_ok());
    }
}
