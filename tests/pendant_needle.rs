//! A pendant drop's needle (`pendant:BOND:NEEDLE`, Figure 9(c)'s pipette) is opaque: a pixel whose camera ray
//! meets it before the drop, or whose refraction path leaves the drop towards it, shows the needle, not the
//! scene, and views mask it (no sample, alpha 0).
//!
//! Hanging straight down before a level camera no refraction path of Figure 9(c)'s drop meets its needle
//! (the exit rays that climb steeply leave the back of the drop beside it, wider than the needle): measured
//! over 25600 pixels, none. Leaning away from the camera (axis 0,-0.6,0.8) the needle stands in the way of
//! light that reaches the drop's top from behind it, which is the case tested here.

use assert_cmd::Command;
use drop_undistort::camera::Intrinsics;
use drop_undistort::drop::{DropCircle, DropModel, Miss};
use drop_undistort::image_buf::LinearImage;
use drop_undistort::io::{decode_image, encode_image, BitDepth};
use drop_undistort::optics::{PathKind, Ray};
use drop_undistort::radiometry::Correction;
use drop_undistort::resample::{MapConfig, WarpMap};
use drop_undistort::shape::{place, trace_shaped, Outline, Placement, Shape, ShapedDropModel};
use drop_undistort::view::{Orientation, PerspectiveView, View};
use glam::{DVec2, DVec3};

const IOR: f64 = 1.333;
const AXIS: DVec3 = DVec3::new(0.0, -0.6, 0.8);
const CIRCLE: (f64, f64, f64) = (240.0, 228.0, 60.0);

fn camera() -> Intrinsics {
    Intrinsics::from_focal_px(2500.0, 480, 480, None).unwrap()
}

/// Figure 9(c)'s drop, `pendant:0.3:0.4` at its natural size, leaning away from the camera, placed as the
/// command places it from its outline's circle.
fn pendant() -> ShapedDropModel {
    let placement = Placement {
        shape: Shape::Pendant { bond: 0.3, needle: Some(0.4) },
        axis_cam: Some(AXIS),
        radius_mm: None,
        ior: IOR,
    };
    let circle = DropCircle::new(DVec2::new(CIRCLE.0, CIRCLE.1), CIRCLE.2).unwrap();
    place(&placement, &Outline::Circle(circle), &camera()).unwrap().0
}

/// How deep the ray from `from` along `dir` (unit) gets into the solid needle within `length` mm (negative:
/// how close it comes), by sphere tracing its exact distance function (independent of the cylinder's
/// quadratic): steps of the distance to the solid, at least 0.1 µm.
fn marched_depth(m: &ShapedDropModel, from: DVec3, dir: DVec3, length: f64) -> f64 {
    let n = m.needle.unwrap();
    let (mut t, mut closest) = (0.0, f64::INFINITY);
    while t <= length {
        let p = from + dir * t - n.base;
        let h = p.dot(n.axis);
        let across = (p - h * n.axis).length();
        if h >= 0.0 && across <= n.radius {
            // Inside: the deepest point over the next 0.5 mm, in steps of 1 µm.
            let depth = |k: u32| {
                let q = p + dir * (f64::from(k) * 1e-3);
                let h = q.dot(n.axis);
                (n.radius - (q - h * n.axis).length()).min(h)
            };
            return (0..500).map(depth).fold(0.0, f64::max).max(1e-12);
        }
        let distance = (across - n.radius).max(0.0).hypot((-h).max(0.0));
        closest = closest.min(distance);
        t += distance.max(1e-4);
    }
    -closest
}

#[test]
fn the_pixels_masked_are_those_whose_light_passes_through_the_needle() {
    // The photo pixels that a view looking 45° up samples, as the drop without its needle finds them.
    let m = pendant();
    let mut open = m.clone();
    open.needle = None;
    let (mut occluded, mut seen, mut unclear) = (0, 0, 0);
    for y in 0..64 {
        for x in 0..64 {
            let dir = view().dir_cam(DVec2::new(f64::from(x), f64::from(y)), &m.frame).unwrap();
            let Ok(found) = open.scene_to_pixel(dir) else { continue };
            let p = found.pixel;
            let ray = Ray { origin: DVec3::ZERO, dir: camera().ray_of_pixel(p) };
            let Some(path) = trace_shaped(&ray, &m.drop, IOR, PathKind::Refraction) else { continue };
            let before = marched_depth(&m, ray.origin, ray.dir, path.entry.length());
            let depth = marched_depth(&m, path.exit, path.exit_dir, 1e5).max(before);
            let masked = m.pixel_to_scene(p) == Err(Miss::Occluded);
            assert_eq!(m.path_radiometry(p).is_err(), masked, "pixel {p}");
            if depth.abs() < 1e-3 {
                unclear += 1; // within 1 µm of the needle's surface: rounding decides
                continue;
            }
            assert_eq!(masked, depth > 0.0, "pixel {p}: marched {depth} mm into the needle");
            if masked {
                occluded += 1;
            } else {
                seen += 1;
            }
        }
    }
    eprintln!("{occluded} pixels behind the needle, {seen} see the scene, {unclear} graze the needle");
    assert!(occluded >= 20 && seen > 1000, "{occluded} occluded, {seen} seen");
}

fn view() -> View {
    View::Perspective(
        PerspectiveView::new(Orientation::from_degrees(0.0, 45.0, 0.0), 90f64.to_radians(), 64, 64).unwrap(),
    )
}

#[test]
fn the_command_masks_the_needle_in_a_pendant_drops_view() {
    // The library's view with the needle and with the same drop without it: the pixels the needle takes away
    // are exactly those whose direction the model reports occluded; the command writes the same alpha.
    let with = pendant();
    let mut without = with.clone();
    without.needle = None;
    let photo = LinearImage::filled(480, 480, [0.4, 0.5, 0.6, 1.0]);
    let alpha = |m: &ShapedDropModel, config: &MapConfig| {
        let map = WarpMap::build(&DropModel::Shaped(Box::new(m.clone())), &view(), (480, 480), config);
        map.apply(&photo).unwrap()
    };
    // The open view also without the sampling-density criterion: the map's own density leaves the stretched
    // pixels round the cap untrusted whether the needle is there or not (12 of the 64 below would count).
    let correction = Correction { min_relative_density: f64::MIN_POSITIVE, ..Correction::default() };
    let open_config = MapConfig { correction, ..MapConfig::default() };
    let (masked, open) = (alpha(&with, &MapConfig::default()), alpha(&without, &open_config));
    let mut taken = 0;
    for y in 0..64 {
        for x in 0..64 {
            let dir = view().dir_cam(DVec2::new(f64::from(x), f64::from(y)), &with.frame).unwrap();
            let occluded = with.scene_to_pixel(dir) == Err(Miss::Occluded);
            let (a, b) = (masked.get(x, y)[3], open.get(x, y)[3]);
            if occluded {
                assert_eq!(a, 0.0, "({x}, {y}) is behind the needle but has alpha {a}");
                taken += usize::from(b > 0.0);
            } else {
                assert!(a <= b, "({x}, {y}): the needle cannot add trust ({a} vs {b})");
            }
        }
    }
    eprintln!("the needle masks {taken} pixels of the 64² view that would otherwise be seen");
    assert!(taken >= 20, "{taken} pixels masked");

    let dir = tempfile::tempdir().unwrap();
    let (input, out) = (dir.path().join("photo.png"), dir.path().join("view.png"));
    encode_image(&photo, &input, BitDepth::Sixteen).unwrap();
    Command::cargo_bin("drop-undistort")
        .unwrap()
        .arg(&input)
        .args([
            "--focal-px",
            "2500",
            "--center",
            &format!("{},{}", CIRCLE.0, CIRCLE.1),
            "--radius",
            &CIRCLE.2.to_string(),
        ])
        .args(["--shape", "pendant:0.3:0.4", "--drop-axis", "0,-0.6,0.8", "--view", "0,45", "--fov", "90"])
        .args(["--size", "64x64", "-o"])
        .arg(&out)
        .assert()
        .success();
    let written = decode_image(&out).unwrap().image;
    let worst = (0..64 * 64)
        .map(|i| (written.get(i % 64, i / 64)[3] - masked.get(i % 64, i / 64)[3]).abs())
        .fold(0.0f32, f32::max);
    assert!(worst <= 0.5 / 255.0 + 1e-6, "the command's alpha is off the library's by {worst}");
}
