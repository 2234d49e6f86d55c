//! `detect` on the bundled sample (one drop of 160 px, exact circle 383.58 207.46 r 160.22) defocused and
//! cut by the border: Gaussian blur of σ 0–3 px in linear light, and the photo cut to its left W columns
//! or its top H rows (the share of the rim in view given), without a camera as a user runs it. For each: the best drop, its
//! circle error (larger of centre and radius error), whether the full refinement gave it, and the rank of
//! the true drop (the first detection within 10 px of it, its error) when it is not the best.
//!
//!     cargo run --release --example detect_sample_cuts

use drop_undistort::detect::synthetic::gaussian_blur;
use drop_undistort::detect::{detect, DetectConfig, Detection, RefineConfig};
use drop_undistort::drop::DropCircle;
use drop_undistort::image_buf::LinearImage;
use drop_undistort::io::decode_image;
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
    let config = DetectConfig::for_photo(image.width, image.height, RefineConfig::default());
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
}
