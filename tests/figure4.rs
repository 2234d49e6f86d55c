//! The seed's Figure 4 as a test: a drop rendered in a uniform white world (Le = 1) with one light path
//! switched on at a time shows exactly that path's transfer function (`docs/PHYSICS.md` section 7), and with every
//! path on it is as bright as the world.
//!
//! The scene is the one of `examples/figure4.rs`: the camera 1000 radii from the drop, its principal point on
//! the drop's axis at pixel (0, 0), the focal length making the drop 200 px in radius; one ray per pixel, at
//! its centre, so pixel column k is at ρ = k px.

use drop_undistort::camera::Intrinsics;
use drop_undistort::optics::{internal_transfer, specular_transfer, Polarization, Sphere};
use drop_undistort::render::{render_drops, DropSpec, EnvironmentMap, RenderConfig};
use glam::{DVec2, DVec3};

const RADIUS_MM: f64 = 1.0;
const Z_MM: f64 = 1000.0;
const RADIUS_PX: u32 = 200;
const IOR: f64 = 1.333;

/// Unit roundoff of f32: the renderer stores each pixel as the f32 nearest its f64 radiance, so the stored
/// value is within this fraction of the exact one.
const F32_ROUNDOFF: f64 = 1.0 / (1u64 << 24) as f64;

/// Slack for computing the impact parameter two ways (here and in the renderer's intersection): both are
/// accurate to ~1e-15, and every transfer function's slope is below 1e3 for s ≤ 0.95.
const IMPACT_SLACK: f64 = 1e-12;

fn drop() -> DropSpec {
    DropSpec { sphere: Sphere { center: DVec3::new(0.0, 0.0, Z_MM), radius: RADIUS_MM }, ior: IOR }
}

fn camera() -> Intrinsics {
    // tan β = a / sqrt(Z² − a²) is the silhouette's half-angle; f tan β = r puts the rim at 200 px.
    let focal_px = f64::from(RADIUS_PX) * (Z_MM * Z_MM - RADIUS_MM * RADIUS_MM).sqrt() / RADIUS_MM;
    Intrinsics::from_focal_px(focal_px, RADIUS_PX, 1, Some(DVec2::ZERO)).unwrap()
}

/// One row of pixels, ρ = 0 .. r − 1 px, with the given paths on; the red channel of each pixel.
fn render_row(refraction: bool, specular: bool, max_internal: u32) -> Vec<f64> {
    let config = RenderConfig {
        samples_per_axis: 1,
        refraction,
        specular,
        max_internal,
        ..RenderConfig::new(camera(), RADIUS_PX, 1)
    };
    let image = render_drops(&config, &[drop()], &EnvironmentMap::Constant([1.0; 3]));
    image.pixels.iter().map(|p| f64::from(p[0])).collect()
}

/// The impact parameter of pixel column `k`'s ray, from its own geometry: the ray's miss distance from the
/// centre (0, 0, Z) is Z sin γ, with sin γ the length of the unit ray's (x, y) part.
fn impact_of_pixel(k: u32) -> f64 {
    let dir = camera().ray_of_pixel(DVec2::new(f64::from(k), 0.0));
    Z_MM * dir.truncate().length() / RADIUS_MM
}

#[test]
fn each_rendered_path_shows_its_transfer_function() {
    let refraction = render_row(true, false, 0);
    let specular = render_row(false, true, 0);
    let up_to_one = render_row(false, false, 1);
    let up_to_two = render_row(false, false, 2);
    for rho_over_r in [0.0, 0.5, 0.8, 0.95] {
        let k = (rho_over_r * f64::from(RADIUS_PX)).round() as u32;
        let px = k as usize;
        let s = impact_of_pixel(k);
        // The orthographic limit: s = (ρ/r) cos γ / cos β differs from ρ/r by at most β²/2 = 5e-7.
        assert!((s - rho_over_r).abs() < 1e-6, "s = {s} at ρ/r = {rho_over_r}");
        let cases = [
            ("refraction T", refraction[px], internal_transfer(s, IOR, 0, Polarization::Exact), 0.0),
            ("specular S", specular[px], specular_transfer(s, IOR), 0.0),
            ("N = 1 P_1", up_to_one[px], internal_transfer(s, IOR, 1, Polarization::Exact), 0.0),
            // N = 2 alone is the difference of two renders (the renderer switches on N = 1..=max): each is
            // rounded to f32, so the difference carries the roundoff of N = 1 twice besides its own.
            (
                "N = 2 P_2",
                up_to_two[px] - up_to_one[px],
                internal_transfer(s, IOR, 2, Polarization::Exact),
                2.0 * F32_ROUNDOFF * up_to_one[px],
            ),
        ];
        for (what, got, want, extra) in cases {
            let tol = F32_ROUNDOFF * got.abs().max(want) + extra + IMPACT_SLACK;
            let diff = (got - want).abs();
            assert!(
                diff <= tol,
                "{what} at ρ/r = {rho_over_r} (s = {s:.9}): rendered {got:.9e}, transfer {want:.9e}, \
                 difference {diff:.3e} > tolerance {tol:.3e}"
            );
        }
    }
}

#[test]
fn with_every_path_on_a_white_world_gives_a_white_drop() {
    // S + Σ_{N ≥ 0} P_N = 1; stopping at N = 60 leaves [Rs^61 (1 − Rs) + Rp^61 (1 − Rp)] / 2 < 1e-12 out to the
    // outermost pixel (s = 0.995: Rs = 0.636, Rp = 0.444), so what is left is the f32 rounding of the value.
    let row = render_row(true, true, 60);
    for (k, &l) in row.iter().enumerate() {
        let diff = (l - 1.0).abs();
        assert!(diff <= F32_ROUNDOFF + 1e-12, "ρ = {k} px (s = {:.6}): radiance {l}, off by {diff:.3e}", {
            impact_of_pixel(k as u32)
        });
    }
}

/// docs/PHYSICS.md section 9: in a constant white world, the mean brightness over the drop's disc of each path
/// is its share of the light (uniform in area): specular 6.64 %, refraction 88.37 %, N = 1 4.06 %,
/// N = 2 0.61 %, N = 3 0.17 % (exact polarization). The background is white too, so the drop's part of each
/// pixel is found with a render in which the drop carries no light at all: (path − none) is coverage × path,
/// (1 − none) is the coverage.
#[test]
fn a_white_world_gives_each_path_its_share_of_the_drop() {
    use drop_undistort::camera::Intrinsics;
    use drop_undistort::optics::Sphere;
    use drop_undistort::render::{render_drops, DropSpec, EnvironmentMap, RenderConfig};
    use drop_undistort::LinearImage;
    use glam::DVec3;
    let (w, h, focal) = (129u32, 129u32, 60_000.0);
    let sphere = Sphere { center: DVec3::new(0.0, 0.0, 1000.0), radius: 1.0 };
    let camera = Intrinsics::from_focal_px(focal, w, h, None).unwrap();
    let env = EnvironmentMap::Constant([1.0; 3]);
    let render = |refraction: bool, specular: bool, max_internal: u32| {
        let config =
            RenderConfig { samples_per_axis: 8, refraction, specular, max_internal, ..RenderConfig::new(camera, w, h) };
        render_drops(&config, &[DropSpec { sphere, ior: 1.333 }], &env)
    };
    let none = render(false, false, 0);
    let coverage: f64 = none.pixels.iter().map(|p| 1.0 - f64::from(p[0])).sum();
    let mean = |img: &LinearImage| {
        img.pixels.iter().zip(&none.pixels).map(|(p, q)| f64::from(p[0] - q[0])).sum::<f64>() / coverage
    };
    let (refraction, specular) = (mean(&render(true, false, 0)), mean(&render(false, true, 0)));
    let (up_to_1, up_to_2, up_to_3) =
        (mean(&render(false, false, 1)), mean(&render(false, false, 2)), mean(&render(false, false, 3)));
    for (what, got, want) in [
        ("refraction", refraction, 0.8837_f64),
        ("specular", specular, 0.0664),
        ("N = 1", up_to_1, 0.0406),
        ("N = 2", up_to_2 - up_to_1, 0.0061),
        ("N = 3", up_to_3 - up_to_2, 0.0017),
    ] {
        println!("{what}: rendered share {:.3} %, docs/PHYSICS.md {:.2} %", 100.0 * got, 100.0 * want);
        // Within 0.5 % of the share (the task's bound) where docs/PHYSICS.md prints enough digits for that; the
        // N = 2 and N = 3 shares are printed to 0.01 %, i.e. to 1.6 % and 6 % of themselves.
        let tol = (0.005 * want).max(0.00005_f64);
        assert!((got - want).abs() < tol, "{what}: rendered {got:.5}, share {want:.5}");
    }
}
