//! `detect` on the bundled sample (one drop of 160 px, exact circle 383.58 207.46 r 160.22) defocused and
//! cut by the border: Gaussian blur of σ 0–3 px in linear light, and the photo cut to its left W columns
//! or its top H rows (the share of the rim in view given), without a camera as a user runs it (and a few top
//! cuts with its camera); then a rendered 40 px drop cut by the left or top border of a 640 × 480 photo
//! through a 60° and a 20° lens, with and without the camera. For each: the best drop, its
//! circle error (larger of centre and radius error), whether the full refinement gave it, and the rank of
//! the true drop (the first detection within 10 px of it, its error) when it is not the best.
//!
//!     cargo run --release --example detect_sample_cuts

use drop_undistort::camera::Intrinsics;
use drop_undistort::detect::synthetic::{gaussian_blur, render_photo, sphere_at_pixel, Shot};
use drop_undistort::detect::{detect, DetectConfig, Detection, RefineConfig};
use drop_undistort::drop::DropCircle;
use drop_undistort::image_buf::LinearImage;
use drop_undistort::io::decode_image;
use drop_undistort::render::EnvironmentMap;
use glam::DVec2;
use std::path::Path;

/// A detection within this many px (centre and radius) of the exact circle is the drop.
const FOUND_PX: f64 = 10.0;

/// The top left `width` × `height` px of `image`.
fn cropped(image: &LinearImage, width: u32, height: u32) -> LinearImage {
    let mut out = LinearImage::filled(width, height, [0.0; 4]);
    (0..height).for_each(|y| (0..width).for_each(|x| out.set(x, y, image.get(x, y))));
    out
}

/// The share of `exact`'s rim (by angle) inside a photo of `width` × `height` px.
fn share_in_view(exact: &DropCircle, width: u32, height: u32) -> f64 {
    let n = 3600;
    let inside = (0..n)
        .map(|k| {
            exact.center + exact.radius_px * DVec2::from_angle(std::f64::consts::TAU * (k as f64 + 0.5) / n as f64)
        })
        .filter(|p| p.x >= 0.0 && p.y >= 0.0 && p.x <= f64::from(width) && p.y <= f64::from(height))
        .count();
    inside as f64 / n as f64
}

/// The larger of the centre and radius error of `c` against `exact`, px.
fn error(c: &DropCircle, exact: &DropCircle) -> f64 {
    (c.center - exact.center).length().max((c.radius_px - exact.radius_px).abs())
}

/// One table row: the best drop, its error and fit, the true drop's rank.
fn report(what: &str, image: &LinearImage, exact: &DropCircle) {
    report_through(what, image, exact, None);
}

/// [`report`] with `camera` given to `detect`.
fn report_through(what: &str, image: &LinearImage, exact: &DropCircle, camera: Option<Intrinsics>) {
    let config = DetectConfig::for_photo(image.width, image.height, RefineConfig { camera, ..RefineConfig::default() });
    let found: Vec<Detection> = detect(image, &config);
    let Some(d) = found.first() else {
        println!("| {what} | no drop | | | |");
        return;
    };
    let c = d.refined.circle;
    let how = if d.full { format!("full, σ {:.2} px", d.refined.blur_sigma_px) } else { "one pass".into() };
    let rank = found.iter().position(|d| error(&d.refined.circle, exact) < FOUND_PX).map_or("not found".into(), |i| {
        let e = error(&found[i].refined.circle, exact);
        format!("{} of {} ({e:.2} px, score {:.2})", i + 1, found.len(), found[i].score)
    });
    println!(
        "| {what} | {:.2} {:.2} r {:.2}, score {:.2} | {:.2} px | {how} | {rank} |",
        c.center.x,
        c.center.y,
        c.radius_px,
        d.score,
        error(&c, exact)
    );
}

/// A rendered drop of about `radius` px cut by the left border of a 640 × 480 photo of `hfov_deg`
/// horizontal field of view (its centre `inside` radii from the border, at mid-height), or by its top border
/// (at mid-width): far off the lens's axis its silhouette is an ellipse, which a circle does not fit. Each with
/// and without the camera given.
fn wide_cuts(world: &EnvironmentMap, hfov_deg: f64, radius: f64) {
    let (w, h) = (640u32, 480u32);
    let camera = Intrinsics::from_hfov(hfov_deg.to_radians(), w, h, None).unwrap();
    for (side, insides) in [("left", [1.2, 0.6, 0.3, 0.0, -0.2, -0.3]), ("top", [1.2, 0.6, 0.3, 0.0, -0.2, -0.3])] {
        for inside in insides {
            let along = inside * radius - 0.5;
            let centre = if side == "left" {
                DVec2::new(along, 0.5 * f64::from(h))
            } else {
                DVec2::new(0.5 * f64::from(w), along)
            };
            let sphere = sphere_at_pixel(&camera, centre, 50.0, radius * 50.0 / camera.fx);
            let photo =
                render_photo(camera, (w, h), &[sphere], world, Shot { samples_per_axis: 4, blur_px: 0.0 }).unwrap();
            let exact = photo.circles[0];
            let share = share_in_view(&exact, w, h);
            for (how, given) in [("no camera", None), ("camera", Some(camera))] {
                let what = format!("{hfov_deg}° lens, {side} border, {:.0} % in view, {how}", 100.0 * share);
                report_through(&what, &photo.image, &exact, given);
            }
        }
    }
}

fn main() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let sample = decode_image(&root.join("examples/data/drop.png")).unwrap().image;
    let exact = DropCircle::new(DVec2::new(383.5802004761405, 207.45989976193002), 160.2204115039147).unwrap();
    println!("| photo | best drop | its error | fit | true drop's rank |");
    println!("|---|---|---|---|---|");
    for sigma in [0.0, 1.0, 2.0, 3.0] {
        report(&format!("blur σ {sigma} px"), &gaussian_blur(&sample, sigma), &exact);
    }
    let (w, h) = (sample.width, sample.height);
    for width in [520, 490, 470, 440, 420, 400, 390, 380, 370, 360, 340] {
        let share = share_in_view(&exact, width, h);
        let what = format!("left {width} columns ({:.0} % of the rim in view)", 100.0 * share);
        report(&what, &cropped(&sample, width, h), &exact);
    }
    for height in [340, 320, 300, 280, 260, 240, 220, 210, 200, 190, 180] {
        let share = share_in_view(&exact, w, height);
        let what = format!("top {height} rows ({:.0} % of the rim in view)", 100.0 * share);
        report(&what, &cropped(&sample, w, height), &exact);
    }
    // With the sample's camera (`--focal-px 3200`): the sphere's cone holds the cut rim.
    for height in [300, 240, 220, 200] {
        let share = share_in_view(&exact, w, height);
        let what = format!("top {height} rows ({:.0} % of the rim in view), `--focal-px 3200`", 100.0 * share);
        let camera = Intrinsics::from_focal_px(3200.0, w, height, None).unwrap();
        report_through(&what, &cropped(&sample, w, height), &exact, Some(camera));
    }
    let map = decode_image(&root.join("examples/data/city.exr")).unwrap().image;
    let world = EnvironmentMap::Equirect { map, yaw: 0.5, scale: 1.0 };
    for hfov in [60.0, 20.0] {
        wide_cuts(&world, hfov, 40.0);
    }
}
