//! Shaped drops in renders: the sphere unchanged, energy in a white world, silhouettes against the analytic
//! ellipsoid's and against the predicted outline, and the effect pilot through the shaped tracer.

use super::shaped::{silhouette_outline, DropShape};
use crate::camera::Intrinsics;
use crate::image_buf::LinearImage;
use crate::optics::{Polarization, Ray, Sphere};
use crate::render::effects::estimate;
use crate::render::{render_scene, DropSpec, EnvironmentMap, RenderConfig, RenderDrop, World};
use crate::scene::parse_scene;
use crate::shape::{trace_shaped_paths, PathSet, Shape};
use glam::{DMat3, DMat4, DVec2, DVec3, DVec4};
use std::path::Path;
use std::sync::Arc;

fn shaped_drop(shape: &Shape, center: DVec3, radius: f64, axis: DVec3) -> RenderDrop {
    let profile = Arc::new(shape.profile(radius).unwrap());
    let spec = DropSpec { sphere: Sphere { center, radius }, ior: 1.333 };
    RenderDrop { shape: Some(DropShape { profile, axis: axis.normalize(), needle: None }), ..RenderDrop::still(spec) }
}

/// Renders a scene file's text with its own plan.
fn render_text(text: &str) -> LinearImage {
    let scene = parse_scene(text, Path::new("test.toml")).unwrap();
    let plan = scene.plan(1.0);
    scene.render(&plan.config).image
}

const SCENE: &str = r#"
[camera]
width = 40
height = 32
focal_px = 900
[environment]
radiance = [0.2, 0.4, 0.8]
[[plane]]
center_mm = [0, 0, 300]
normal = [0, 0, -1]
up = [0, -1, 0]
size_mm = [40, 40]
radiance = [1.0, 0.5, 0.25]
[render]
samples = 4
effects = ["refraction", "specular", "internal"]
[[drop]]
center_mm = [1, -0.5, 60]
radius_mm = 1.2
"#;

#[test]
fn a_sphere_shaped_drop_renders_bit_identically_to_a_plain_one() {
    let plain = render_text(SCENE);
    let sphere = render_text(&format!("{SCENE}shape = \"sphere\"\n"));
    assert_eq!(plain.pixels, sphere.pixels, "shape = \"sphere\" is the sphere's tracer");
    // The shaped tracer on a spheroid of ratio 1 (a sphere by another road) agrees to rounding noise.
    let shaped = render_text(&format!("{SCENE}shape = \"spheroid:1\"\n"));
    let worst = plain.pixels.iter().zip(&shaped.pixels).flat_map(|(a, b)| (0..3).map(move |c| (a[c] - b[c]).abs()));
    let worst = worst.fold(0.0f32, f32::max);
    assert!(worst < 2e-4, "spheroid:1 against the sphere: {worst}");
}

#[test]
fn a_raindrop_in_a_white_world_is_as_bright_as_the_world() {
    // Every path together carries all the light: the drop vanishes in a constant world, up to what stays
    // inside after 40 internal reflections.
    let camera = Intrinsics::from_focal_px(600.0, 48, 48, None).unwrap();
    let config = RenderConfig { samples_per_axis: 2, max_internal: 40, ..RenderConfig::new(camera, 48, 48) };
    let drop = shaped_drop(&Shape::Raindrop { diameter_mm: Some(4.0) }, DVec3::new(0.0, 0.0, 70.0), 2.0, -DVec3::Y);
    let world = World::at_infinity(EnvironmentMap::Constant([1.0; 3]));
    let r = render_scene(&config, std::slice::from_ref(&drop), &world, None);
    let on_drop = r.depth.pixels.iter().filter(|d| d[2] > 0.0).count();
    assert!(on_drop > 600, "the drop covers {on_drop} pixels");
    // Each pixel's deficit is the light its rays leave in the drop (what a raindrop traps by total internal
    // reflection after 40 reflections), from the tracer's budget: brightness + budget = 1.
    let shaped = drop.shaped_at(0.0).unwrap();
    let (mut worst, mut most_kept) = (0.0f64, 0.0f64);
    for (i, p) in r.image.pixels.iter().enumerate() {
        let pixel = DVec2::new((i % 48) as f64, (i / 48) as f64);
        let mut kept = 0.0;
        for offset in [(-0.25, -0.25), (0.25, -0.25), (-0.25, 0.25), (0.25, 0.25)] {
            let ray = Ray { origin: DVec3::ZERO, dir: camera.ray_of_pixel(pixel + DVec2::from(offset)) };
            let all = PathSet { specular: true, refraction: true, max_internal: 40 };
            let budget = trace_shaped_paths(&ray, &shaped, 1.333, Polarization::Exact, all, |_| {});
            kept += budget.map_or(0.0, |b| b.remaining + b.lost + b.absorbed) / 4.0;
        }
        most_kept = most_kept.max(kept);
        worst = worst.max((f64::from(p[0]) + kept - 1.0).abs());
    }
    assert!(worst < 1e-5, "energy: brightness + budget off by {worst}");
    assert!(most_kept < 0.01, "at most 1% stays in the drop: {most_kept}");
    // Refraction alone is darker: energy goes into the other paths.
    let refraction = RenderConfig { specular: false, max_internal: 0, ..config };
    let r = render_scene(&refraction, &[drop], &world, None);
    let centre = r.image.get(24, 24)[0];
    assert!(centre < 0.97 && centre > 0.9, "refraction only at the centre: {centre}");
}

/// Sign of the perspective image conic of the spheroid (centre `c`, axis `k`, equatorial semi-axis `a`,
/// polar `p`) at pixel `px`: negative inside its silhouette. From the dual quadric: C* = K Q*₃ₓ₃ Kᵀ.
fn ellipsoid_conic(camera: &Intrinsics, c: DVec3, k: DVec3, a: f64, p: f64) -> DMat3 {
    let m = (DMat3::IDENTITY - outer(k, k)) / (a * a) + outer(k, k) / (p * p);
    let mc = m * c;
    let q = DMat4::from_cols(
        DVec4::new(m.x_axis.x, m.x_axis.y, m.x_axis.z, -mc.x),
        DVec4::new(m.y_axis.x, m.y_axis.y, m.y_axis.z, -mc.y),
        DVec4::new(m.z_axis.x, m.z_axis.y, m.z_axis.z, -mc.z),
        DVec4::new(-mc.x, -mc.y, -mc.z, c.dot(mc) - 1.0),
    );
    let dual = q.inverse();
    let d3 = DMat3::from_cols(dual.x_axis.truncate(), dual.y_axis.truncate(), dual.z_axis.truncate());
    let kk = DMat3::from_cols(
        DVec3::new(camera.fx, 0.0, 0.0),
        DVec3::new(0.0, camera.fy, 0.0),
        DVec3::new(camera.cx, camera.cy, 1.0),
    );
    (kk * d3 * kk.transpose()).inverse()
}

fn outer(a: DVec3, b: DVec3) -> DMat3 {
    DMat3::from_cols(a * b.x, a * b.y, a * b.z)
}

#[test]
fn a_spheroids_rendered_silhouette_is_the_analytic_ellipsoids() {
    let camera = Intrinsics::from_focal_px(800.0, 80, 64, None).unwrap();
    let config =
        RenderConfig { samples_per_axis: 1, specular: false, max_internal: 0, ..RenderConfig::new(camera, 80, 64) };
    let (q, radius, centre, axis) = (0.6, 1.5, DVec3::new(2.0, -1.0, 50.0), DVec3::new(0.3, -1.0, 0.2).normalize());
    let drop = shaped_drop(&Shape::Spheroid { q }, centre, radius, axis);
    let r = render_scene(
        &config,
        std::slice::from_ref(&drop),
        &World::at_infinity(EnvironmentMap::Constant([1.0; 3])),
        None,
    );
    let a = radius * q.powf(-1.0 / 3.0);
    let conic = ellipsoid_conic(&camera, centre, axis, a, q * a);
    let value = |p: DVec2| p.extend(1.0).dot(conic * p.extend(1.0));
    let inside_sign =
        value(DVec2::new(camera.fx * centre.x / centre.z + camera.cx, camera.fy * centre.y / centre.z + camera.cy))
            .signum();
    let (mut covered, mut wrong) = (0, 0);
    for y in 0..64 {
        for x in 0..80 {
            let p = DVec2::new(f64::from(x), f64::from(y));
            let analytic = value(p) * inside_sign > 0.0;
            let rendered = r.depth.get(x, y)[2] > 0.0;
            covered += usize::from(rendered);
            wrong += usize::from(analytic != rendered);
        }
    }
    assert!(covered > 400, "the spheroid covers {covered} pixels");
    assert_eq!(wrong, 0, "pixels where the render and the analytic silhouette disagree");
    // The predicted outline lies on the analytic conic: |pᵀCp| / |∇| below 10⁻⁵ px.
    let outline = silhouette_outline(&camera, &drop.shaped_at(0.0).unwrap(), 64).unwrap();
    for p in outline {
        let h = 1e-4;
        let grad = DVec2::new(
            value(p + DVec2::X * h) - value(p - DVec2::X * h),
            value(p + DVec2::Y * h) - value(p - DVec2::Y * h),
        ) / (2.0 * h);
        let distance = value(p).abs() / grad.length();
        assert!(distance < 1e-5, "outline point {p} is {distance} px off the ellipsoid's silhouette");
    }
}

#[test]
fn rendered_silhouettes_are_the_predicted_ones() {
    // Each pixel centre is on the drop in the render exactly when it is inside the predicted outline
    // (point in polygon), but for pixels within 0.05 px of the outline.
    let camera = Intrinsics::from_focal_px(700.0, 64, 72, None).unwrap();
    let config =
        RenderConfig { samples_per_axis: 1, specular: false, max_internal: 0, ..RenderConfig::new(camera, 64, 72) };
    let shapes = [
        (Shape::Raindrop { diameter_mm: Some(5.0) }, 2.5, DVec3::new(1.0, -1.0, 0.0)),
        (Shape::Pendant { bond: 0.3, needle: Some(0.4) }, 1.6, -DVec3::Y),
    ];
    for (shape, radius, axis) in shapes {
        let drop = shaped_drop(&shape, DVec3::new(0.5, 0.2, 70.0), radius, axis);
        let r = render_scene(
            &config,
            std::slice::from_ref(&drop),
            &World::at_infinity(EnvironmentMap::Constant([1.0; 3])),
            None,
        );
        let outline = silhouette_outline(&camera, &drop.shaped_at(0.0).unwrap(), 720).unwrap();
        let mut mismatched = 0;
        for y in 0..72 {
            for x in 0..64 {
                let p = DVec2::new(f64::from(x), f64::from(y));
                let near = outline.windows(2).any(|w| segment_distance(p, w[0], w[1]) < 0.05);
                if !near && inside_polygon(p, &outline) != (r.depth.get(x, y)[2] > 0.0) {
                    mismatched += 1;
                }
            }
        }
        assert_eq!(mismatched, 0, "{}: pixels off the predicted silhouette", shape.name(radius));
    }
}

fn segment_distance(p: DVec2, a: DVec2, b: DVec2) -> f64 {
    let t = ((p - a).dot(b - a) / (b - a).length_squared()).clamp(0.0, 1.0);
    (a + t * (b - a) - p).length()
}

fn inside_polygon(p: DVec2, poly: &[DVec2]) -> bool {
    let mut inside = false;
    for i in 0..poly.len() {
        let (a, b) = (poly[i], poly[(i + 1) % poly.len()]);
        if (a.y > p.y) != (b.y > p.y) && p.x < a.x + (p.y - a.y) / (b.y - a.y) * (b.x - a.x) {
            inside = !inside;
        }
    }
    inside
}

#[test]
fn effect_estimates_trace_the_real_shape() {
    // A 6 mm raindrop against a bright board: the pilot finds trusted interior pixels through the shaped
    // tracer, and its refraction estimate differs from the equal-volume sphere's. The drop is 15 px in radius
    // (the pilot traces every pixel of it through the shaped tracer, 9 rays each, every internal order).
    let camera = Intrinsics::from_focal_px(300.0, 64, 64, None).unwrap();
    let config = RenderConfig::new(camera, 64, 64);
    let mut map = LinearImage::filled(32, 16, [0.0; 4]);
    for (i, p) in map.pixels.iter_mut().enumerate() {
        let (u, v) = ((i % 32) as f32 / 32.0, (i / 32) as f32 / 16.0);
        *p = [u, v, 1.0 - v, 1.0];
    }
    let world = World::at_infinity(EnvironmentMap::Equirect { map, yaw: 0.0, scale: 1.0 });
    let sphere =
        RenderDrop::still(DropSpec { sphere: Sphere { center: DVec3::new(0.0, 0.0, 60.0), radius: 3.0 }, ior: 1.333 });
    let rain = shaped_drop(&Shape::Raindrop { diameter_mm: Some(6.0) }, DVec3::new(0.0, 0.0, 60.0), 3.0, -DVec3::Y);
    let e_sphere = estimate(&config, &[sphere], &world, None, 1.0);
    let e_rain = estimate(&config, &[rain], &world, None, 1.0);
    assert!(e_rain.interior.refraction > 10.0, "{:?}", e_rain.interior);
    assert!(e_rain.interior.specular > 0.0 && e_rain.interior.internal[0] > 0.0);
    assert!(
        (e_rain.interior.refraction - e_sphere.interior.refraction).abs() > 0.1
            || e_rain.interior.internal != e_sphere.interior.internal
    );
}

#[test]
fn scene_files_name_the_line_and_key_of_a_bad_shape() {
    let err = |extra: &str| parse_scene(&format!("{SCENE}{extra}"), Path::new("s.toml")).unwrap_err().to_string();
    let e = err("shape = \"blob\"\n");
    assert!(e.contains("s.toml:20:") && e.contains("drop[0].shape") && e.contains("spheroid:Q"), "{e}");
    let e = err("shape = \"spheroid:1\"\naxis = [0, 0, 0]\n");
    assert!(e.contains("drop[0].axis") && e.contains("zero"), "{e}");
    let e = err("axis = [0, 1, 0]\n");
    assert!(e.contains("drop[0].shape"), "{e}");
    let e = err("shape = \"spheroid:0.7\"\nneedle_mm = 5\n");
    assert!(e.contains("drop[0].needle_mm"), "{e}");
    // The default axis is up (−y), and a pendant drop takes its own size when radius_mm is not given.
    let ok = parse_scene(
        &SCENE.replace("radius_mm = 1.2\n", "shape = \"pendant:0.3:0.4\"\nneedle_mm = 4\n"),
        Path::new("s.toml"),
    )
    .unwrap();
    let shape = ok.drops[0].drop.shape.as_ref().unwrap();
    assert_eq!(shape.axis, -DVec3::Y);
    let natural = shape.profile.natural_radius_mm.unwrap();
    assert_eq!(ok.drops[0].drop.spec.sphere.radius, natural);
    assert!(shape.needle.is_some_and(|n| n.length_mm == 4.0));
}

const RAIN: &str = "[camera]\nwidth = 96\nheight = 64\nfocal_px = 400.0\nexposure_s = 0.01\n\n\
    [environment]\nradiance = [0.5, 0.5, 0.5]\n\n[rain]\nrate_mm_h = 50.0\n\
    region_mm = [[-300.0, -300.0, 300.0], [300.0, 300.0, 900.0]]\nmin_radius_mm = 0.3\n";

#[test]
fn rain_drops_get_their_chuang_beard_shapes_along_their_velocity() {
    let scene = parse_scene(RAIN, Path::new("r.toml")).unwrap();
    let (mut shaped, mut spheres, mut unbuilt) = (0, 0, 0);
    for d in &scene.drops {
        let a = d.drop.spec.sphere.radius;
        match &d.drop.shape {
            Some(s) => {
                shaped += 1;
                assert!(a >= 0.5, "drops under 1 mm diameter are spheres");
                assert!((s.axis + d.drop.velocity_mm_s.normalize()).length() < 1e-12, "the axis is against the fall");
                let expected = Shape::Raindrop { diameter_mm: Some(2.0 * a) }.profile(a).unwrap().axis_ratio();
                assert!((s.profile.axis_ratio() - expected).abs() < 1e-12 && expected < 1.0);
            }
            // Out of view a drop's shape is not built (no pixel sees it).
            None if d.source == crate::scene::DropSource::RainOutOfView => {
                unbuilt += 1;
                assert!(a >= 0.5, "only a drop that would be shaped is left unbuilt");
            }
            None => {
                spheres += 1;
                assert!(a < 0.5);
            }
        }
    }
    assert!(shaped > 0 && spheres > 0 && unbuilt > 0, "{shaped} shaped, {spheres} spheres, {unbuilt} unbuilt");
    let plain = parse_scene(&format!("{RAIN}shapes = \"sphere\"\n"), Path::new("r.toml")).unwrap();
    assert!(plain.drops.iter().all(|d| d.drop.shape.is_none()) && plain.drops.len() == scene.drops.len());
    let e = parse_scene(&format!("{RAIN}shapes = \"cubes\"\n"), Path::new("r.toml")).unwrap_err().to_string();
    assert!(e.contains("rain.shapes") && e.contains("r.toml:"), "{e}");
    let e = parse_scene(&format!("{RAIN}max_radius_mm = 5.0\n"), Path::new("r.toml")).unwrap_err().to_string();
    assert!(e.contains("rain.max_radius_mm"), "{e}");
}
