//! Issue 12, "effect estimates use the real shape": the effect estimates of a shaped drop in sunlight (its
//! sun glints and internal-order plan from the shaped tracer's own paths) against what rendering each effect
//! actually changes on the pixels the main job trusts, with the equal-volume sphere's estimates beside them.
//!
//! The trusted pixels are found here, not by the estimator: every pixel all of whose 3 × 3 pilot rays the
//! main job trusts along their own refraction paths, through [`ShapedDropModel`] (as
//! `a_flattened_drops_interior_is_where_the_main_job_trusts_its_own_paths` in `tests/effects.rs`).

use drop_undistort::camera::Intrinsics;
use drop_undistort::image_buf::LinearImage;
use drop_undistort::optics::{Polarization, Sphere};
use drop_undistort::radiometry::srgb::linear_to_srgb;
use drop_undistort::radiometry::Correction;
use drop_undistort::render::effects::{estimate, Estimates};
use drop_undistort::render::environment::SunLight;
use drop_undistort::render::{
    render_scene, visible_samples, DropShape, DropSpec, EnvironmentMap, RenderConfig, RenderDrop, World,
};
use drop_undistort::resample::Interpolation;
use drop_undistort::shape::{SamplingConfig, Shape, ShapedDrop, ShapedDropModel};
use glam::{DVec2, DVec3};
use std::sync::Arc;

const SIZE: u32 = 112;
const IOR: f64 = 1.333;
/// Equal-volume radius, mm (the judged raindrop's 4 mm diameter).
const RADIUS: f64 = 2.0;
const SAMPLES: u32 = 8;

struct Case {
    name: &'static str,
    shape: Shape,
    axis: DVec3,
}

fn camera() -> Intrinsics {
    Intrinsics::from_focal_px(1000.0, SIZE, SIZE, None).unwrap()
}

/// A dim sky and a large sun (3° radius, so its glints cover whole pixels and a render's samples find them)
/// up behind the camera: the antisolar point 30° below the drop, inside the primary bow.
fn world() -> World {
    let a = 30f64.to_radians();
    let sun = SunLight {
        direction: DVec3::new(0.0, -a.sin(), -a.cos()),
        angular_radius: 3f64.to_radians(),
        radiance: [6.0, 5.8, 5.5],
    };
    World::at_infinity(EnvironmentMap::WithLights {
        base: Box::new(EnvironmentMap::Constant([0.05, 0.06, 0.07])),
        lights: vec![sun],
    })
}

fn centre() -> DVec3 {
    DVec3::new(0.0, 0.0, 80.0)
}

fn drop_of(case: &Case, shaped: bool) -> RenderDrop {
    dispersing_drop_of(case, shaped, false)
}

fn dispersing_drop_of(case: &Case, shaped: bool, disperses: bool) -> RenderDrop {
    let spec = DropSpec { sphere: Sphere { center: centre(), radius: RADIUS }, ior: IOR };
    let profile = Arc::new(case.shape.profile(RADIUS).unwrap());
    let shape = shaped.then_some(DropShape { profile, axis: case.axis, needle: None });
    RenderDrop { shape, disperses, ..RenderDrop::still(spec) }
}

/// The pixels the main job trusts (all 9 pilot rays), found through the shaped drop's model.
fn trusted_pixels(case: &Case) -> Vec<(u32, u32)> {
    let profile = Arc::new(case.shape.profile(RADIUS).unwrap());
    let shaped = ShapedDrop { profile, center: centre(), axis: case.axis, radius: RADIUS };
    let model = ShapedDropModel::new(camera(), shaped, IOR, SamplingConfig::default()).unwrap();
    let reach = Interpolation::default().support_radius() / model.radius_px();
    let correction = Correction::default();
    let trusted = |q: DVec2| match (model.pixel_to_scene(q), model.path_radiometry(q)) {
        (Ok(seen), Ok(path)) => correction.path_trust(&path, seen.impact, reach) > 0.0,
        _ => false,
    };
    let mut pixels = Vec::new();
    for y in 0..SIZE {
        for x in 0..SIZE {
            let p = DVec2::new(f64::from(x), f64::from(y));
            let offsets = (0..9).map(|k| DVec2::new(f64::from(k % 3) - 1.0, f64::from(k / 3) - 1.0) / 3.0);
            if offsets.map(|o| p + o).all(trusted) {
                pixels.push((x, y));
            }
        }
    }
    pixels
}

/// The largest 8-bit code difference between two renders over `pixels`.
fn change(a: &LinearImage, b: &LinearImage, pixels: &[(u32, u32)]) -> f64 {
    let code = |img: &LinearImage, x, y, c: usize| 255.0 * f64::from(linear_to_srgb(img.get(x, y)[c].clamp(0.0, 1.0)));
    pixels
        .iter()
        .flat_map(|&(x, y)| (0..3).map(move |c| (code(a, x, y, c) - code(b, x, y, c)).abs()))
        .fold(0.0, f64::max)
}

/// What rendering each effect changes on the trusted pixels: specular; internal N alone (N against N − 1);
/// what N = 1..=M leaves out against 20 orders, M = 0..=3; polarization (exact against scalar, with N ≤ 3).
struct Measured {
    specular: f64,
    internal: Vec<f64>,
    left_out: Vec<f64>,
    polarization: f64,
}

fn measure(case: &Case, pixels: &[(u32, u32)]) -> Measured {
    let (drops, world) = (vec![drop_of(case, true)], world());
    let base = RenderConfig {
        samples_per_axis: SAMPLES,
        specular: false,
        max_internal: 0,
        ..RenderConfig::new(camera(), SIZE, SIZE)
    };
    let render = |c: &RenderConfig| render_scene(c, &drops, &world, None).image;
    let orders: Vec<LinearImage> = (0..=3).map(|m| render(&RenderConfig { max_internal: m, ..base.clone() })).collect();
    let all = render(&RenderConfig { max_internal: 20, ..base.clone() });
    let with_specular = render(&RenderConfig { specular: true, ..base.clone() });
    let scalar = render(&RenderConfig { max_internal: 3, polarization: Polarization::Scalar, ..base.clone() });
    Measured {
        specular: change(&orders[0], &with_specular, pixels),
        internal: (1..=3).map(|n| change(&orders[n - 1], &orders[n], pixels)).collect(),
        left_out: orders.iter().map(|o| change(o, &all, pixels)).collect(),
        polarization: change(&orders[3], &scalar, pixels),
    }
}

fn estimates(case: &Case, shaped: bool) -> Estimates {
    let config = RenderConfig::new(camera(), SIZE, SIZE);
    estimate(&RenderConfig { max_internal: 20, ..config }, &[drop_of(case, shaped)], &world(), None, 1.0)
}

/// An estimate agrees with a measured change when within half a code value (the default threshold) and
/// 10 % of it.
fn agrees(estimate: f64, measured: f64) -> bool {
    (estimate - measured).abs() <= 0.5 + 0.1 * measured
}

/// Each effect's (name, measured change, estimate) for the internal orders and polarization.
fn compared(m: &Measured, e: &Estimates) -> Vec<(String, f64, f64)> {
    let i = &e.interior;
    let mut rows: Vec<(String, f64, f64)> =
        (0..3).map(|n| (format!("N={} alone", n + 1), m.internal[n], i.internal[n])).collect();
    rows.extend((0..=3u32).map(|k| (format!("left out past N={k}"), m.left_out[k as usize], i.left_out(k))));
    rows.push(("polarization".to_owned(), m.polarization, i.polarization));
    rows
}

/// Spheroid 0.6 and the Chuang–Beard 4-mm raindrop side on, and the spheroid tilted, in sunlight: each
/// internal order alone, what each cut N ≤ M leaves out (the order tail, against 20 rendered orders) and
/// polarization agree with the rendered change on the trusted pixels; the equal-volume sphere's estimates
/// miss on every drop. The specular glint (whose incidence, and so transfer, is the same on every shape) is
/// a bound: the sun's image, 1.3 px² here, counted as filling its pixel.
#[test]
fn a_shaped_drops_sun_glints_and_order_tail_match_what_rendering_them_changes() {
    let tilted = DVec3::new(0.5, -1.0, 0.35).normalize();
    let cases = [
        Case { name: "spheroid:0.6 side on", shape: Shape::Spheroid { q: 0.6 }, axis: -DVec3::Y },
        Case { name: "raindrop:4 side on", shape: Shape::Raindrop { diameter_mm: Some(4.0) }, axis: -DVec3::Y },
        Case { name: "spheroid:0.6 tilted", shape: Shape::Spheroid { q: 0.6 }, axis: tilted },
    ];
    for case in &cases {
        let pixels = trusted_pixels(case);
        let m = measure(case, &pixels);
        let clock = std::time::Instant::now();
        let own = estimates(case, true);
        let own_s = clock.elapsed().as_secs_f64();
        let sphere = estimates(case, false);
        eprintln!(
            "{}: {} trusted pixels; orders pilot {} glints {} (the sphere's {} / {}); estimate {own_s:.2} s",
            case.name,
            pixels.len(),
            own.orders.pilot,
            own.orders.glints,
            sphere.orders.pilot,
            sphere.orders.glints
        );
        eprintln!(
            "  specular: measured {:.2}, own {:.2}, sphere {:.2}",
            m.specular, own.interior.specular, sphere.interior.specular
        );
        let (rows, sphere_rows) = (compared(&m, &own), compared(&m, &sphere));
        for ((what, measured, e), (_, _, s)) in rows.iter().zip(&sphere_rows) {
            eprintln!("  {what}: measured {measured:.2}, own {e:.2}, sphere {s:.2}");
        }
        assert!(pixels.len() > 500 && own.interior.pixels == pixels.len(), "{}", own.interior.pixels);
        for (what, measured, e) in &rows {
            assert!(agrees(*e, *measured), "{}: {what} estimated {e}, rendered {measured}", case.name);
        }
        let misses = sphere_rows.iter().filter(|(_, measured, s)| !agrees(*s, *measured)).count();
        assert!(misses >= 2, "{}: the sphere's estimates should miss: {sphere_rows:?}", case.name);
        let specular = own.interior.specular;
        assert!(specular >= m.specular - 0.5 && specular <= 2.5 * m.specular, "specular {specular} vs {}", m.specular);
    }
}

/// Dispersion on the tilted spheroid, whose N = 1 and N = 2 glints land on trusted pixels: 8 wavelengths
/// against one index (N ≤ 3), rendered, against the estimate from the glints' own red–blue separation.
#[test]
fn a_tilted_drops_dispersion_estimate_matches_what_rendering_it_changes() {
    let case = Case {
        name: "spheroid:0.6 tilted",
        shape: Shape::Spheroid { q: 0.6 },
        axis: DVec3::new(0.5, -1.0, 0.35).normalize(),
    };
    let pixels = trusted_pixels(&case);
    let world = world();
    let base = RenderConfig {
        samples_per_axis: SAMPLES,
        specular: false,
        max_internal: 3,
        ..RenderConfig::new(camera(), SIZE, SIZE)
    };
    let spectral = RenderConfig { wavelengths: visible_samples(8), ..base.clone() };
    let render = |c: &RenderConfig, shaped: bool| {
        render_scene(c, &[dispersing_drop_of(&case, shaped, true)], &world, None).image
    };
    let measured = change(&render(&base, true), &render(&spectral, true), &pixels);
    let full = RenderConfig { max_internal: 20, ..RenderConfig::new(camera(), SIZE, SIZE) };
    let own = estimate(&full, &[dispersing_drop_of(&case, true, true)], &world, None, 1.0).interior.dispersion;
    let sphere = estimate(&full, &[dispersing_drop_of(&case, false, true)], &world, None, 1.0).interior.dispersion;
    eprintln!("{}: dispersion measured {measured:.2}, own {own:.2}, sphere {sphere:.2}", case.name);
    assert!(agrees(own, measured), "dispersion estimated {own}, rendered {measured}");
}
