//! The seed's Figure 5 set-up, rendered by the project's renderer: an acrylic ball (μ 1.49) of radius
//! 0.875 in, 85 in from the camera, a checkerboard 6 in behind its centre. The seed's eq. (8) predicted the
//! board's corners in the photo with 3.5 px RMS error (1 % of the ball's diameter). Here the corners are
//! located in the rendered photo by image analysis alone (gradient-orthogonality refinement, as OpenCV's
//! cornerSubPix), then compared with the exact (non-central) projection and the central model.
//!
//! `cargo test --release --test suite figure5:: -- --nocapture` prints the RMS errors the README quotes.

use drop_undistort::camera::Intrinsics;
use drop_undistort::drop::DropFrame;
use drop_undistort::image_buf::LinearImage;
use drop_undistort::optics::Sphere;
use drop_undistort::render::{
    render_scene, DropSpec, EnvironmentMap, Plane, PlaneTexture, RenderConfig, RenderDrop, World,
};
use drop_undistort::stereo::{place_drop, DropScale, ProjectionModel, Projector};
use glam::{DVec2, DVec3};

const INCH: f64 = 25.4;
const IOR: f64 = 1.49;
/// Squares of the board, one inch each, SQUARES × SQUARES of them.
const SQUARES: usize = 24;
const TEXELS_PER_SQUARE: usize = 64;
/// 440 × 440 px; the ball's radius is about 175 px (a 350 px diameter, as 3.5 px = 1 % of it says).
const SIZE: u32 = 440;
const FOCAL_PX: f64 = 17_000.0;

fn board_texture() -> LinearImage {
    let n = (SQUARES * TEXELS_PER_SQUARE) as u32;
    let mut img = LinearImage::filled(n, n, [0.0; 4]);
    for y in 0..n {
        for x in 0..n {
            let dark = ((x as usize / TEXELS_PER_SQUARE) + (y as usize / TEXELS_PER_SQUARE)).is_multiple_of(2);
            let v = if dark { 0.05 } else { 0.9 };
            img.set(x, y, [v, v, v, 1.0]);
        }
    }
    img
}

/// The photo and the ball's silhouette circle.
fn render() -> (LinearImage, Intrinsics, Sphere, f64) {
    let camera = Intrinsics::from_focal_px(FOCAL_PX, SIZE, SIZE, None).unwrap();
    let ball = Sphere { center: DVec3::new(0.0, 0.0, 85.0 * INCH), radius: 0.875 * INCH };
    let board_z = ball.center.z + 6.0 * INCH;
    let side = SQUARES as f64 * INCH;
    let board = Plane::new(
        DVec3::new(0.0, 0.0, board_z),
        -DVec3::Z,
        -DVec3::Y,
        [side, side],
        PlaneTexture::Image { image: board_texture(), scale: 1.0 },
    )
    .unwrap();
    let world = World { environment: EnvironmentMap::Constant([0.3; 3]), planes: vec![board] };
    let config =
        RenderConfig { samples_per_axis: 4, specular: false, max_internal: 0, ..RenderConfig::new(camera, SIZE, SIZE) };
    let drop = RenderDrop::still(DropSpec { sphere: ball, ior: IOR });
    (render_scene(&config, &[drop], &world, None).image, camera, ball, board_z)
}

fn luminance(img: &LinearImage, x: i64, y: i64) -> f64 {
    let (x, y) = (x.clamp(0, i64::from(img.width) - 1) as u32, y.clamp(0, i64::from(img.height) - 1) as u32);
    f64::from(img.get(x, y)[0])
}

/// The saddle point near `start`: the point q that every image gradient in a Gaussian-weighted window is
/// orthogonal to (Σ g gᵀ (p − q) = 0), iterated to 1e-4 px; `None` when it wanders off or is ill-posed.
fn refine_corner(img: &LinearImage, start: DVec2, radius: i64) -> Option<DVec2> {
    let mut q = start;
    let sigma = radius as f64 / 2.0;
    for _ in 0..50 {
        let (mut a, mut b, mut c, mut bx, mut by) = (0.0, 0.0, 0.0, 0.0, 0.0);
        let (cx, cy) = (q.x.round() as i64, q.y.round() as i64);
        for dy in -radius..=radius {
            for dx in -radius..=radius {
                let (x, y) = (cx + dx, cy + dy);
                let gx = 0.5 * (luminance(img, x + 1, y) - luminance(img, x - 1, y));
                let gy = 0.5 * (luminance(img, x, y + 1) - luminance(img, x, y - 1));
                let (px, py) = (x as f64, y as f64);
                let w = (-((px - q.x).powi(2) + (py - q.y).powi(2)) / (2.0 * sigma * sigma)).exp();
                a += w * gx * gx;
                b += w * gx * gy;
                c += w * gy * gy;
                bx += w * (gx * gx * px + gx * gy * py);
                by += w * (gx * gy * px + gy * gy * py);
            }
        }
        let det = a * c - b * b;
        if det.is_nan() || det <= 1e-12 * (a + c).powi(2) {
            return None;
        }
        let next = DVec2::new((c * bx - b * by) / det, (a * by - b * bx) / det);
        let step = (next - q).length();
        q = next;
        if (q - start).length() > radius as f64 {
            return None;
        }
        if step < 1e-4 {
            return Some(q);
        }
    }
    None
}

#[test]
fn board_corners_seen_through_the_ball_are_where_the_exact_projection_puts_them() {
    let (photo, camera, ball, board_z) = render();
    let circle = DropFrame::from_sphere(ball.center, ball.radius).unwrap().silhouette_circle(&camera).unwrap();
    let drop = place_drop(&circle, &camera, DropScale::RadiusMm(ball.radius)).unwrap();
    let projector = Projector::new(&drop, &camera, IOR).unwrap();
    let half = SQUARES as i64 / 2;
    let (mut exact_sq, mut central_sq, mut n) = (0.0, 0.0, 0usize);
    let mut worst_exact: f64 = 0.0;
    for j in 1 - half..half {
        for i in 1 - half..half {
            let corner = DVec3::new(i as f64 * INCH, j as f64 * INCH, board_z);
            let (Ok(exact), Ok(central)) = (
                projector.project(corner, ProjectionModel::Exact),
                projector.project(corner, ProjectionModel::Central),
            ) else {
                continue;
            };
            // Corners whose squares are at least 12 px across in the photo, inside s < 0.8 (towards the rim
            // the squares are squeezed into slivers a 9 × 9 window cannot resolve).
            let neighbour = projector.project(corner + DVec3::X * INCH, ProjectionModel::Exact);
            let big = neighbour.is_ok_and(|nb| (nb.pixel - exact.pixel).length() > 12.0);
            if !(big && exact.impact < 0.8) {
                continue;
            }
            let Some(found) = refine_corner(&photo, exact.pixel, 4) else { continue };
            // The refinement finds the image's saddle, not its start: from 1.5 px away it lands on the same point.
            let again = refine_corner(&photo, exact.pixel + DVec2::new(1.5, -1.0), 4).expect("converges");
            assert!((again - found).length() < 0.02, "corner {i},{j}: {found} vs {again}");
            let e = (exact.pixel - found).length();
            worst_exact = worst_exact.max(e);
            exact_sq += e * e;
            central_sq += (central.pixel - found).length_squared();
            n += 1;
        }
    }
    let (rms_exact, rms_central) = ((exact_sq / n as f64).sqrt(), (central_sq / n as f64).sqrt());
    let diameter = 2.0 * circle.radius_px;
    eprintln!(
        "Figure 5: {n} corners, ball {diameter:.1} px across; RMS error exact {rms_exact:.3} px (worst \
         {worst_exact:.3}), central {rms_central:.2} px ({:.2} % of the diameter); the seed's eq. (8): 3.5 px (1 %)",
        100.0 * rms_central / diameter
    );
    assert!(n >= 30, "only {n} corners");
    // Exact: a tenth of a pixel, the precision of locating corners on a sampled image (measured 0.043 px).
    assert!(rms_exact < 0.1, "exact projection RMS {rms_exact} px");
    // Central: exit rays leave up to a radius off the centre, 6 in from the board: visibly off.
    assert!(rms_central > 3.0 * rms_exact, "central {rms_central} px vs exact {rms_exact} px");
}
