//! The silhouette measurement on renders of drops whose profile is known: a pendant drop under its needle and
//! an oblate spheroid, each rendered by the renderer, measured, and compared with the true meridian.

use super::silhouette::{measure_silhouette, MeasuredDrop, SilhouetteInput};
use super::{Profile, Shape};
use crate::camera::Intrinsics;
use crate::drop::DropCircle;
use crate::image_buf::LinearImage;
use crate::optics::Sphere;
use crate::render::{render_scene, DropShape, DropSpec, EnvironmentMap, Needle, RenderConfig, RenderDrop, World};
use glam::{DVec2, DVec3};
use std::f64::consts::PI;
use std::sync::Arc;

/// A smooth sky: bright above, darker below, a little colour across.
fn sky() -> EnvironmentMap {
    let mut map = LinearImage::filled(64, 32, [0.0; 4]);
    for (i, p) in map.pixels.iter_mut().enumerate() {
        let (u, v) = ((i % 64) as f32 / 64.0, (i / 64) as f32 / 32.0);
        *p = [0.9 - 0.6 * v, 0.8 - 0.5 * v + 0.1 * u, 0.7 - 0.3 * v, 1.0];
    }
    EnvironmentMap::Equirect { map, yaw: 0.0, scale: 1.0 }
}

/// Renders `shape` (radius `a`, axis up) 60 mm away at 160 × 176 px through a `focal_px` lens and measures
/// it, cutting the outline `cut` of the drop's height above its lowest point (when given).
fn render_and_measure(
    shape: &Shape,
    a: f64,
    needle: Option<Needle>,
    focal_px: f64,
    cut: Option<f64>,
) -> (MeasuredDrop, Profile) {
    let (w, h) = (160, 176);
    let camera = Intrinsics::from_focal_px(focal_px, w, h, None).unwrap();
    let profile = Arc::new(shape.profile(a).unwrap());
    let centre = DVec3::new(0.0, 0.6, 60.0);
    let spec = DropSpec { sphere: Sphere { center: centre, radius: a }, ior: 1.333 };
    let drop_shape = DropShape { profile: Arc::clone(&profile), axis: -DVec3::Y, needle };
    let drop = RenderDrop { shape: Some(drop_shape), ..RenderDrop::still(spec) };
    let config = RenderConfig { samples_per_axis: 3, ..RenderConfig::new(camera, w, h) };
    let image = render_scene(&config, &[drop], &World::at_infinity(sky()), None).image;
    let px = DVec2::new(camera.fx * centre.x / centre.z + camera.cx, camera.fy * centre.y / centre.z + camera.cy);
    let rough = DropCircle::new(px, camera.fx * a / centre.z).unwrap();
    let (top, base, _) = profile.extents();
    let top_cut_px = cut.map(|c| c * (top + base) * a * focal_px / centre.z);
    let input = SilhouetteInput { image: &image, rough, camera, axis: -DVec3::Y, ior: 1.333, radius_mm: a, top_cut_px };
    (measure_silhouette(&input).unwrap(), (*profile).clone())
}

/// Largest and RMS distance of the measured meridian's points (but the two closing ones on the axis) below
/// `below` (height over the centroid, units of a) from the true meridian, in units of the equal-volume radius.
fn meridian_error(measured: &MeasuredDrop, truth: &Profile, below: f64) -> (f64, f64) {
    let curve: Vec<DVec2> =
        (0..=4096).map(|k| truth.meridian(k as f64 / 4096.0 * PI)).map(|(r, z)| DVec2::new(r, z)).collect();
    let inner = &measured.meridian[1..measured.meridian.len() - 1];
    let d: Vec<f64> = inner
        .iter()
        .filter(|p| p.1 < below)
        .map(|&(r, z)| curve.iter().map(|c| (*c - DVec2::new(r, z)).length()).fold(f64::INFINITY, f64::min))
        .collect();
    let rms = (d.iter().map(|x| x * x).sum::<f64>() / d.len() as f64).sqrt();
    (d.iter().copied().fold(0.0, f64::max), rms)
}

#[test]
fn a_spheroids_profile_is_measured_from_its_render() {
    let (m, truth) = render_and_measure(&Shape::Spheroid { q: 0.75 }, 1.5, None, 2400.0, None);
    let (max, rms) = meridian_error(&m, &truth, f64::INFINITY);
    let fit = super::meridian_fit::smoothed(&m).unwrap();
    eprintln!("spheroid:0.75: {:?}; meridian error max {max:.4} a, rms {rms:.4} a; fitted drop of revolution {:.3} px RMS, order {}, axis ratio {:.4}", m.report, fit.rms_px, fit.order, fit.drop.profile.axis_ratio());
    assert!(m.report.coverage > 0.9, "{:?}", m.report);
    assert!(m.report.residual_rms_px < 0.2, "{:?}", m.report);
    assert!(max < 0.02 && rms < 0.01, "meridian error max {max} rms {rms}");
    assert!(
        (m.profile.axis_ratio() - truth.axis_ratio()).abs() < 0.01,
        "{} vs {}",
        m.profile.axis_ratio(),
        truth.axis_ratio()
    );
    // The centroid's direction (where views are from) within 0.02°, its distance within 0.5 %.
    let truth_centre = DVec3::new(0.0, 0.6, 60.0);
    let angle = crate::geometry::angle_between(m.drop.center, truth_centre).to_degrees();
    assert!(
        angle < 0.02 && (m.drop.center.length() / truth_centre.length() - 1.0).abs() < 0.005,
        "{} {angle}°",
        m.drop.center
    );
}

#[test]
fn a_pendant_drops_bulb_is_measured_from_its_render() {
    // The outline is found along rays from the rough centre (`shape::measured_outline`); edges above the
    // cut (the needle) are left out, so the profile is closed flat at the highest point kept. Measured: the
    // meridian within 0.021 a below the equator (0.011 a RMS) and over all of it; the fitted drop of
    // revolution predicts the outline to 0.093 px RMS. Stated in the README; this test holds what it achieves.
    let shape = Shape::Pendant { bond: 0.3, needle: Some(0.4) };
    let needle = Some(Needle { length_mm: 20.0, radiance: [0.02; 3] });
    let (m, truth) = render_and_measure(&shape, 1.2, needle, 1400.0, Some(0.95));
    let (max_bulb, rms_bulb) = meridian_error(&m, &truth, 0.0);
    let (max, rms) = meridian_error(&m, &truth, f64::INFINITY);
    let fit = super::meridian_fit::smoothed(&m).unwrap();
    eprintln!("pendant:0.3:0.4: {:?}; below the equator max {max_bulb:.4} a rms {rms_bulb:.4} a; all max {max:.4} a rms {rms:.4} a; fitted drop of revolution {:.3} px RMS, order {}", m.report, fit.rms_px, fit.order);
    assert!(fit.rms_px < 0.1 && m.report.coverage > 0.9, "{:?}, fit {} px", m.report, fit.rms_px);
    assert!(max_bulb < 0.04 && rms_bulb < 0.02, "below the equator: max {max_bulb} rms {rms_bulb}");
}
