//! The measured outline of a drop (`shape::measured_outline`) against the exact silhouette: each edge point's
//! signed distance from it along the ray from the band ellipse's centre (positive outside), the silhouette
//! found by bisection on whether a pixel's ray meets the drop (the renderer's own intersection). On the
//! judged raindrop (issue 12: Chuang–Beard, 4 mm, side on, a direction-coded photo) and a sphere, the
//! points sit a tenth of a pixel and more outside; this test holds what causes it (the band's depth inside
//! the edge) and what does not (the ray sampling, the pixel-centre convention).

use drop_undistort::camera::Intrinsics;
use drop_undistort::detect::profile::Band;
use drop_undistort::detect::{Ellipse, SectorEdge};
use drop_undistort::drop::DropCircle;
use drop_undistort::image_buf::LinearImage;
use drop_undistort::numeric::median;
use drop_undistort::optics::{PathKind, Ray};
use drop_undistort::shape::measured_outline::measure_outline;
use drop_undistort::shape::{trace_shaped, Shape, ShapedDrop};
use glam::{DVec2, DVec3};
use std::sync::Arc;

const SIZE: u32 = 256;
const IOR: f64 = 1.333;

fn camera() -> Intrinsics {
    Intrinsics::from_focal_px(2000.0, SIZE, SIZE, None).unwrap()
}

fn shaped(shape: &Shape) -> ShapedDrop {
    let profile = Arc::new(shape.profile(2.0).unwrap());
    ShapedDrop { profile, center: DVec3::new(0.0, 0.0, 40.0), axis: -DVec3::Y, radius: 2.0 }
}

fn hits(d: &ShapedDrop, p: DVec2) -> bool {
    d.intersect(&Ray { origin: DVec3::ZERO, dir: camera().ray_of_pixel(p) }).is_some()
}

/// The direction-coded photo of `d` (each direction d shows (d + 1)/2), each pixel the mean of n × n rays
/// over its square (n = 1: the ray through its centre, as `tests/shaped_undistort.rs` renders it).
fn photo(d: &ShapedDrop, n: u32) -> LinearImage {
    let k = camera();
    let mut image = LinearImage::filled(SIZE, SIZE, [0.0; 4]);
    let step = |i: u32| (f64::from(i) + 0.5) / f64::from(n) - 0.5;
    for y in 0..SIZE {
        for x in 0..SIZE {
            let mut sum = DVec3::ZERO;
            for j in 0..n {
                for i in 0..n {
                    let p = DVec2::new(f64::from(x) + step(i), f64::from(y) + step(j));
                    let ray = Ray { origin: DVec3::ZERO, dir: k.ray_of_pixel(p) };
                    let seen = trace_shaped(&ray, d, IOR, PathKind::Refraction).map_or(ray.dir, |p| p.exit_dir);
                    sum += 0.5 * (seen + DVec3::ONE);
                }
            }
            let c = sum / f64::from(n * n);
            image.set(x, y, [c.x as f32, c.y as f32, c.z as f32, 1.0]);
        }
    }
    image
}

/// The exact silhouette's distance from `from` along `dir` (bisection from inside).
fn silhouette_along(d: &ShapedDrop, from: DVec2, dir: DVec2) -> f64 {
    let (mut lo, mut hi) = (0.0, 400.0);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if hits(d, from + dir * mid) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    lo
}

/// Median signed distances of `edges` from the silhouette of `d`, about `centre`: all of them, then those
/// within 45° of right, down, left and up.
fn offsets(d: &ShapedDrop, centre: DVec2, edges: &[SectorEdge]) -> [f64; 5] {
    let signed: Vec<(f64, DVec2)> = edges
        .iter()
        .map(|e| {
            let dir = (e.point - centre).normalize();
            ((e.point - centre).length() - silhouette_along(d, centre, dir), dir)
        })
        .collect();
    let side = |towards: DVec2| {
        median(signed.iter().filter(|(_, dir)| dir.dot(towards) > 45f64.to_radians().cos()).map(|s| s.0))
            .unwrap_or(f64::NAN)
    };
    [median(signed.iter().map(|s| s.0)).unwrap(), side(DVec2::X), side(DVec2::Y), side(-DVec2::X), side(-DVec2::Y)]
}

/// The sector edges of `image` in a band (`inner`, `outer`) px about `ellipse`, searched ±`search` px, with
/// the significance `measure_outline` asks for.
fn band_edges(
    image: &LinearImage,
    ellipse: &Ellipse,
    (inner, outer, search): (f64, f64, f64),
    n: usize,
) -> Vec<SectorEdge> {
    let band = Band::collect(image, ellipse, (inner, outer), n, IOR);
    band.edges(0.0, search).into_iter().filter(|e| e.significance >= 25.0).collect()
}

#[test]
fn the_measured_outline_sits_outside_the_silhouette_by_the_depth_of_its_band() {
    for (name, d) in
        [("sphere", shaped(&Shape::Sphere)), ("raindrop:4", shaped(&Shape::Raindrop { diameter_mm: Some(4.0) }))]
    {
        let c = camera().pixel_of_ray(d.center).unwrap();
        let rough = DropCircle::new(c, 2000.0 * 2.0 / 40.0).unwrap();
        let mut medians = Vec::new();
        for n in [1, 4] {
            let image = photo(&d, n);
            let outline = measure_outline(&image, &rough, Some(camera()), IOR).unwrap();
            let [all, right, down, left, up] = offsets(&d, outline.ellipse.center, &outline.edges);
            eprintln!(
                "{name}, {n}×{n} rays per pixel: {} points of {} sectors, median {all:.3} px outside (right {right:.3}, \
                 down {down:.3}, left {left:.3}, up {up:.3})",
                outline.edges.len(),
                outline.sectors
            );
            // Outside on every side: a pixel-centre convention half a pixel off would move opposite sides
            // opposite ways.
            assert!([right, down, left, up].iter().all(|m| *m > 0.03), "{name}, {n}×{n}: not outside on every side");
            medians.push(all);
            if name == "sphere" && n == 4 {
                // The cause: the band's depth. The measured outline's band (4 px + its search inside) against
                // refine's (1 px + 0.3 px), about the same ellipse.
                let (deep, narrow) = ((8.0, 7.0, 4.0), (1.3, 3.3, 0.3));
                let at = |w| {
                    let e = band_edges(&image, &outline.ellipse, w, outline.sectors);
                    offsets(&d, outline.ellipse.center, &e)[0]
                };
                let (deep, narrow) = (at(deep), at(narrow));
                eprintln!("sphere, 4×4: band 8 px deep {deep:.3} px outside, refine's 1.3 px {narrow:.3} px");
                assert!(deep > 0.1 && narrow < 0.5 * deep, "deep {deep}, narrow {narrow}");
            }
        }
        // Not the ray sampling: the same with one ray per pixel as with 16.
        assert!(medians.iter().all(|m| *m > 0.08) && (medians[0] - medians[1]).abs() < 0.05, "{name}: {medians:?}");
    }
}
