//! The radiometric correction of drops that are not spheres (issue 12): each view sample is divided by the
//! transfer of its own refraction path, as the exact shaped tracer follows it, and trusted by that path's T
//! and the reflectance R at its entry, not by a sphere's T(s) and R(s) at the entry's incidence.
//!
//! Checked against what the correction did not write: the renderer (`render::render_scene`, the shaped
//! tracer's radiance through every interface) draws a drop in a white world, and the undistorted view must
//! be the world again, 1 over every trusted pixel; a sphere (and a spheroid of ratio 1) keeps the sphere's
//! gain and trust. The sphere's gain at the entry's incidence (what the views had before) is measured beside
//! it, and must be clearly worse, so the test can fail. The trust's sampling density is the map's own: the
//! fewest photo pixels per radian of scene direction over the most at the centroid's pixel, checked against
//! central differences of the exit directions themselves (the exact central model's for a sphere, the
//! shaped tracer's otherwise).

use drop_undistort::camera::Intrinsics;
use drop_undistort::drop::{DropFrame, DropModel, PerspectiveModel};
use drop_undistort::image_buf::LinearImage;
use drop_undistort::numeric::percentile;
use drop_undistort::optics::{PathKind, Ray};
use drop_undistort::optics::{Polarization, Sphere};
use drop_undistort::radiometry::{relative_sampling_density, Correction, PathRadiometry};
use drop_undistort::render::{render_scene, DropShape, DropSpec, EnvironmentMap, RenderConfig, RenderDrop, World};
use drop_undistort::resample::{MapConfig, WarpMap};
use drop_undistort::shape::{trace_shaped, SamplingConfig, Shape, ShapedDrop, ShapedDropModel};
use drop_undistort::view::{Orientation, PerspectiveView, View};
use glam::{DVec2, DVec3};
use std::sync::Arc;

const SIZE: u32 = 256;
const IOR: f64 = 1.333;

fn camera() -> Intrinsics {
    Intrinsics::from_focal_px(2000.0, SIZE, SIZE, None).unwrap()
}

fn shaped(shape: &Shape, center: DVec3, axis: DVec3) -> ShapedDrop {
    ShapedDrop { profile: Arc::new(shape.profile(2.0).unwrap()), center, axis: axis.normalize(), radius: 2.0 }
}

fn model(drop: &ShapedDrop) -> ShapedDropModel {
    ShapedDropModel::new(camera(), drop.clone(), IOR, SamplingConfig::default()).unwrap()
}

/// Pixels over a disc about `centre`: a sunflower pattern.
fn pixels(centre: DVec2, radius: f64, n: usize) -> impl Iterator<Item = DVec2> {
    (0..n).map(move |k| {
        let (r, t) = (radius * ((k as f64 + 0.5) / n as f64).sqrt(), k as f64 * 2.399_963);
        centre + r * DVec2::new(t.cos(), t.sin())
    })
}

/// The fewest and the most pixels per radian of the unit directions `dir_of` gives about `p`: the singular
/// values of the 3 × 2 Jacobian d direction / d pixel (central differences, steps of 1e-3 px), inverted.
fn pixels_per_radian(dir_of: impl Fn(DVec2) -> Option<DVec3>, p: DVec2) -> Option<(f64, f64)> {
    let h = 1e-3;
    let d = |e: DVec2| Some((dir_of(p + e * h)? - dir_of(p - e * h)?) / (2.0 * h));
    let (dx, dy) = (d(DVec2::X)?, d(DVec2::Y)?);
    let (gxx, gxy, gyy) = (dx.dot(dx), dx.dot(dy), dy.dot(dy));
    let (mean, spread) = (0.5 * (gxx + gyy), (0.5 * (gxx - gyy)).hypot(gxy));
    Some((1.0 / (mean + spread).sqrt(), 1.0 / (mean - spread).max(0.0).sqrt()))
}

/// The relative sampling density at `p` of the directions `dir_of` gives, against the most at `centre`.
fn relative_density(dir_of: &impl Fn(DVec2) -> Option<DVec3>, p: DVec2, centre: DVec2) -> Option<f64> {
    Some((pixels_per_radian(dir_of, p)?.0 / pixels_per_radian(dir_of, centre)?.1).min(1.0))
}

/// The renderer's picture of `drop` in a white world: refraction alone at each pixel centre, or every path
/// (specular, refraction, N = 1..4 internal reflections).
fn white_render(drop: &ShapedDrop, every_path: bool) -> LinearImage {
    let base = RenderConfig { samples_per_axis: 1, ..RenderConfig::new(camera(), SIZE, SIZE) };
    let config = if every_path {
        RenderConfig { max_internal: 4, ..base }
    } else {
        RenderConfig { specular: false, max_internal: 0, ..base }
    };
    let spec = DropSpec { sphere: Sphere { center: drop.center, radius: drop.radius }, ior: IOR };
    let shape = DropShape { profile: Arc::clone(&drop.profile), axis: drop.axis, needle: None };
    let render_drop = RenderDrop { shape: Some(shape), ..RenderDrop::still(spec) };
    render_scene(&config, &[render_drop], &World::at_infinity(EnvironmentMap::Constant([1.0; 3])), None).image
}

fn view() -> View {
    View::Perspective(PerspectiveView::new(Orientation::default(), 90f64.to_radians(), 128, 128).unwrap())
}

/// Over the fully trusted pixels (alpha 1) of the view through `model` of a white world's render: the count,
/// and the median, 95th percentile and largest |view − 1| with the path's gain (now) and with the sphere's
/// gain at the entry's sin i (before).
fn flatness(model: &ShapedDropModel, photo: &LinearImage) -> (usize, [f64; 3], [f64; 3]) {
    let (dm, view) = (DropModel::Shaped(Box::new(model.clone())), view());
    let size = (photo.width, photo.height);
    let corrected = WarpMap::build(&dm, &view, size, &MapConfig::default()).apply(photo).unwrap();
    let raw_config =
        MapConfig { correction: Correction { transmittance: None, ..Correction::default() }, ..MapConfig::default() };
    let raw = WarpMap::build(&dm, &view, size, &raw_config).apply(photo).unwrap();
    let sphere_gain = Correction::default();
    let (mut now, mut before) = (Vec::new(), Vec::new());
    for y in 0..corrected.height {
        for x in 0..corrected.width {
            if corrected.get(x, y)[3] < 1.0 {
                continue;
            }
            let dir = view.dir_cam(DVec2::new(f64::from(x), f64::from(y)), &model.frame).unwrap();
            let impact = model.scene_to_pixel(dir).unwrap().impact;
            now.push((f64::from(corrected.get(x, y)[0]) - 1.0).abs());
            before.push((f64::from(raw.get(x, y)[0] * sphere_gain.gain(impact, IOR)) - 1.0).abs());
        }
    }
    let q = |v: &[f64], q: f64| percentile(v.iter().copied(), q).unwrap();
    let stats = |v: &[f64]| [q(v, 0.5), q(v, 0.95), v.iter().copied().fold(0.0, f64::max)];
    (now.len(), stats(&now), stats(&before))
}

#[test]
fn a_rendered_raindrop_and_spheroid_in_a_white_world_undistort_to_white() {
    let cases = [
        (
            "raindrop:4 side-on",
            shaped(&Shape::Raindrop { diameter_mm: Some(4.0) }, DVec3::new(0.0, 0.0, 40.0), -DVec3::Y),
        ),
        (
            "spheroid:0.6 tilted",
            shaped(&Shape::Spheroid { q: 0.6 }, DVec3::new(0.3, -0.2, 40.0), DVec3::new(0.4, -1.0, -0.5)),
        ),
    ];
    for (name, drop) in cases {
        let m = model(&drop);
        let (n, now, before) = flatness(&m, &white_render(&drop, false));
        eprintln!(
            "{name}, refraction only: {n} trusted pixels; |view − 1| median {:.2e}, p95 {:.2e}, max {:.2e} (the sphere's gain: {:.2e}, {:.2e}, {:.2e})",
            now[0], now[1], now[2], before[0], before[1], before[2]
        );
        // The map's own sampling density trusts less of the tilted spheroid than the sphere's at the entry's
        // sin i did (2606 fully trusted pixels, was 4112; the raindrop 4961, was 4324).
        assert!(n > 2000, "{name}: {n} trusted pixels");
        // What is left is f32 rounding, and the bicubic interpolation of the photo where the path's T is
        // steep (the tilted spheroid's inner ray near total reflection at the back: T falls by a quarter
        // over 4 photo pixels there, and the interpolated photo is off by up to 3 %).
        assert!(now[0] < 1e-5 && now[1] < 5e-3, "{name}: |view − 1| median {}, p95 {}", now[0], now[1]);
        assert!(before[0] > 100.0 * now[0].max(1e-6), "{name}: the sphere's gain was off by {} median", before[0]);
    }
}

#[test]
fn every_path_in_a_white_world_leaves_only_the_reflections_the_trust_bounds() {
    // With specular and internal light too the photo's drop is nearly as bright as the world; the view is
    // then 1 + (R + internal) / T, and the trust's ceiling R/T ≤ max_specular_ratio / margin (0.25) where
    // trust is full bounds the specular part of it.
    let drop = shaped(&Shape::Raindrop { diameter_mm: Some(4.0) }, DVec3::new(0.0, 0.0, 40.0), -DVec3::Y);
    let m = model(&drop);
    let (n, now, before) = flatness(&m, &white_render(&drop, true));
    eprintln!(
        "raindrop:4, every path: {n} trusted pixels; |view − 1| median {:.4}, p95 {:.4}, max {:.4} (the sphere's gain: {:.4}, {:.4}, {:.4})",
        now[0], now[1], now[2], before[0], before[1], before[2]
    );
    assert!(now[0] > 0.02 && now[2] < 0.5, "median {}, max {}", now[0], now[2]);
}

#[test]
fn a_sphere_and_a_spheroid_of_ratio_one_keep_the_spheres_gain_and_trust() {
    let center = DVec3::new(3.0, -2.0, 40.0);
    let exact = PerspectiveModel::new(camera(), DropFrame::from_sphere(center, 2.0).unwrap(), IOR).unwrap();
    let c = camera().pixel_of_ray(center).unwrap();
    let reach = 2.0 / exact.camera.fx / exact.frame.beta.tan();
    let exact_dir = |p: DVec2| exact.pixel_to_scene(p).ok().map(|s| s.dir_cam);
    for shape in [Shape::Sphere, Shape::Spheroid { q: 1.0 }] {
        let m = model(&shaped(&shape, center, -DVec3::Y));
        let (mut worst_path, mut worst_gain, mut worst_trust) = (0.0f64, 0.0f32, 0.0f32);
        let (mut worst_density, mut from_ideal) = (0.0f64, 0.0f64);
        for p in pixels(c, 0.999 * m.radius_px(), 600) {
            let want = exact.pixel_to_scene(p).unwrap();
            // The sphere's T and R, and the exact central model's own sampling density at the pixel (its
            // −γ term makes it up to 10 % below the deflection's alone, `relative_sampling_density`).
            let density = relative_density(&exact_dir, p, c).unwrap();
            let sphere = PathRadiometry { relative_density: density, ..PathRadiometry::sphere(want.impact, IOR) };
            let traced = m.path_radiometry(p).unwrap();
            for (a, b) in [
                (traced.transmittance, sphere.transmittance),
                (traced.transmittance_scalar, sphere.transmittance_scalar),
                (traced.reflectance, sphere.reflectance),
            ] {
                worst_path = worst_path.max((a - b).abs());
            }
            // Through the inverse, as a map takes it: the same gain and trust as the sphere's.
            let found = m.scene_to_pixel(want.dir_cam).unwrap();
            let path = found.path.expect("a shaped drop's sample carries its path");
            if want.impact < 0.99 {
                worst_density = worst_density.max((path.relative_density - density).abs() / density);
                from_ideal = from_ideal.max((density / relative_sampling_density(want.impact, IOR) - 1.0).abs());
            }
            for correction in [
                Correction::default(),
                Correction { transmittance: Some(Polarization::Scalar), ..Correction::default() },
            ] {
                let (g, t) = (correction.path_gain(&path), correction.path_trust(&path, found.impact, reach));
                worst_gain = worst_gain.max((g - correction.gain(want.impact, IOR)).abs() / g);
                worst_trust = worst_trust.max((t - correction.path_trust(&sphere, want.impact, reach)).abs());
            }
        }
        eprintln!(
            "{}: T, R within {worst_path:.1e}; density within {worst_density:.1e} (relative, sin i < 0.99; the \
             exact map's is up to {from_ideal:.3} off the deflection's); gain within {worst_gain:.1e} (relative), \
             trust within {worst_trust:.1e}",
            shape.name(2.0)
        );
        assert!(worst_path < 1e-12, "{}: path radiometry off by {worst_path}", shape.name(2.0));
        // The inverse's density is the Hermite interpolant's Jacobian in certified cells (measured 1.6e-5).
        assert!(worst_density < 5e-5, "{}: sampling density off by {worst_density}", shape.name(2.0));
        // The inverse's T is the trace's one Newton step away, within 2e-6 (the next test): relative to
        // T ≥ 0.25 (the gain's cap) 8e-6 of the gain, and at most 1.5/ln 2 times that of a trust ramp.
        assert!(worst_gain <= 8e-6, "{}: gain off by {worst_gain}", shape.name(2.0));
        assert!(worst_trust <= 2e-5, "{}: trust off by {worst_trust}", shape.name(2.0));
    }
}

/// A shaped drop's trust weighs its samples by the map's own sampling density: through the inverse, as a map
/// takes it, against central differences of the shaped tracer's exit directions; and for these flattened
/// drops that is not the sphere's density at the entry's sin i (what the trust used before), so the test can
/// fail.
#[test]
fn a_shaped_drops_sampling_density_is_its_maps_own() {
    let cases = [
        (
            "raindrop:4 side-on",
            shaped(&Shape::Raindrop { diameter_mm: Some(4.0) }, DVec3::new(0.0, 0.0, 40.0), -DVec3::Y),
        ),
        (
            "spheroid:0.6 tilted",
            shaped(&Shape::Spheroid { q: 0.6 }, DVec3::new(0.3, -0.2, 40.0), DVec3::new(0.4, -1.0, -0.5)),
        ),
    ];
    for (name, drop) in cases {
        let m = model(&drop);
        let traced = |p: DVec2| {
            let ray = Ray { origin: DVec3::ZERO, dir: camera().ray_of_pixel(p) };
            trace_shaped(&ray, &drop, IOR, PathKind::Refraction).map(|path| path.exit_dir)
        };
        let c = camera().pixel_of_ray(drop.center).unwrap();
        let (mut worst, mut off_sphere, mut count) = (0.0f64, 0.0f64, 0);
        let (mut worst_ramp, mut worst_fresh) = (0.0f64, 0.0f64);
        for p in pixels(c, 1.3 * m.radius_px(), 3000) {
            let Ok(seen) = m.pixel_to_scene(p) else { continue };
            let Some(want) = relative_density(&traced, p, c) else { continue };
            // A tilted flattened drop folds its map near total reflection: a few directions do not invert.
            let Ok(found) = m.scene_to_pixel(seen.dir_cam) else { continue };
            let carried = found.path.unwrap().relative_density;
            // Where either density is above a tenth of the floor (1/80): the trust's ramp and all it decides;
            // not in the outermost 1 % of sin i, where a pixel's step moves directions by degrees.
            if want.max(carried) < 0.0125 || seen.impact > 0.99 {
                continue;
            }
            let fresh = m.path_radiometry(found.pixel).unwrap().relative_density;
            worst_fresh = worst_fresh.max((fresh - want).abs() / want);
            worst = worst.max((carried - want).abs() / want);
            if (0.1..=0.3).contains(&want) {
                worst_ramp = worst_ramp.max((carried - want).abs() / want);
            }
            off_sphere = off_sphere.max((relative_sampling_density(seen.impact, IOR) - want).abs());
            count += 1;
        }
        eprintln!(
            "{name}: {count} pixels; carried density within {worst:.2e} (relative) of the tracer's, {worst_ramp:.2e} \
             where it is 0.1–0.3 (the trust's ramp is 1/8–1/4); forward trace within {worst_fresh:.2e}; the \
             sphere's at sin i off by up to {off_sphere:.3}"
        );
        assert!(count > 1000, "{name}: {count}");
        // The inverse's density in certified cells is the Hermite interpolant's Jacobian (measured on the
        // raindrop: within 8.1e-5 on the ramp, more towards the rim); the forward trace's is the tracer's.
        assert!(worst < 1e-3 && worst_ramp < 1e-4, "{name}: density off by {worst}, {worst_ramp} on the ramp");
        assert!(worst_fresh < 1e-6, "{name}: the forward density off by {worst_fresh}");
        assert!(off_sphere > 0.05, "{name}: the sphere's density is within {off_sphere} of the map's");
    }
}

#[test]
fn the_inverses_path_radiometry_is_the_tracers_at_its_pixel() {
    // In the grid's certified cells the inverse takes T from the trace at the interpolant's guess, one
    // Newton step from the pixel it returns: measured against a fresh trace at that pixel (1.25e-6 at worst
    // for T, near the rim where T is steep; R follows the carried sin i and is exact to 1.2e-10).
    let drop = shaped(&Shape::Raindrop { diameter_mm: Some(4.0) }, DVec3::new(0.0, 0.0, 40.0), -DVec3::Y);
    let m = model(&drop);
    let c = camera().pixel_of_ray(drop.center).unwrap();
    let (mut worst_t, mut worst_r, mut count) = (0.0f64, 0.0f64, 0);
    for p in pixels(c, 1.2 * m.radius_px(), 4000) {
        let Ok(seen) = m.pixel_to_scene(p) else { continue };
        if seen.impact > 0.99 {
            continue;
        }
        let found = m.scene_to_pixel(seen.dir_cam).unwrap();
        let (carried, traced) = (found.path.unwrap(), m.path_radiometry(found.pixel).unwrap());
        worst_t = worst_t.max((carried.transmittance - traced.transmittance).abs());
        worst_t = worst_t.max((carried.transmittance_scalar - traced.transmittance_scalar).abs());
        worst_r = worst_r.max((carried.reflectance - traced.reflectance).abs());
        count += 1;
    }
    eprintln!("{count} directions: carried T within {worst_t:.2e}, R within {worst_r:.2e} of the trace at the pixel");
    assert!(count > 2000);
    assert!(worst_t < 2e-6 && worst_r < 1e-9, "T off by {worst_t}, R by {worst_r}");
}
