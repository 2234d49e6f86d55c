//! The seed's Figure 4 as a test: a drop rendered in a uniform white world (Le = 1) with one light path
//! switched on at a time shows exactly that path's transfer function (`PHYSICS.md` section 7), and with every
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
        camera: camera(),
        width: RADIUS_PX,
        height: 1,
        samples_per_axis: 1,
        refraction,
        specular,
        max_internal,
        polarization: Polarization::Exact,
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
