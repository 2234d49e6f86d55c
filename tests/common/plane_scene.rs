//! A two-drop scene at finite distance for the stereo tests and the README example: two water drops in
//! front of a textured, tilted plane, rendered with the library's exact tracer (the renderer's environments
//! are at infinity, which has no depth to measure).

#![allow(dead_code)]

use drop_undistort::camera::Intrinsics;
use drop_undistort::drop::{DropCircle, DropFrame};
use drop_undistort::image_buf::LinearImage;
use drop_undistort::optics::{internal_transfer, trace, PathKind, Polarization, Ray, Sphere};
use glam::{DVec2, DVec3};

pub const IOR: f64 = 1.333;
pub const RADIUS_MM: f64 = 2.5;
pub const WIDTH: u32 = 1280;
pub const HEIGHT: u32 = 400;

pub fn camera() -> Intrinsics {
    Intrinsics::from_focal_px(3000.0, WIDTH, HEIGHT, None).unwrap()
}

pub fn drops() -> [Sphere; 2] {
    [
        Sphere { center: DVec3::new(-20.0, 0.5, 120.0), radius: RADIUS_MM },
        Sphere { center: DVec3::new(20.0, -0.5, 121.0), radius: RADIUS_MM },
    ]
}

/// The plane z = 600 + 0.3 x (mm): 480 mm behind the drops, tilted.
pub fn plane_hit(ray: &Ray) -> Option<DVec3> {
    // n·X = 600 with n = (−0.3, 0, 1).
    let n = DVec3::new(-0.3, 0.0, 1.0);
    let denom = n.dot(ray.dir);
    if denom.is_nan() || denom <= 1e-9 {
        return None;
    }
    let t = (600.0 - n.dot(ray.origin)) / denom;
    (t > 0.0).then(|| ray.origin + t * ray.dir)
}

/// A band-limited, aperiodic texture on the plane (periods 18 to 70 mm, several directions), darkened inside
/// a letter F about 110 mm tall ahead of the left drop: upright and unmirrored views show it as an F.
pub fn texture(p: DVec3) -> f64 {
    let waves = [(0.35, 0.09, 0.0), (-0.12, 0.29, 1.3), (0.21, -0.23, 2.1), (0.07, 0.15, 0.4), (0.27, 0.18, 5.0)];
    let sum: f64 = waves.iter().map(|(a, b, ph)| (a * p.x + b * p.y + ph).sin()).sum();
    let inside = |x0: f64, x1: f64, y0: f64, y1: f64| p.x >= x0 && p.x <= x1 && p.y >= y0 && p.y <= y1;
    let letter_f =
        inside(-75.0, -60.0, -55.0, 55.0) || inside(-75.0, 5.0, -55.0, -40.0) || inside(-75.0, -20.0, -8.0, 7.0);
    (0.5 + 0.09 * sum) * if letter_f { 0.35 } else { 1.0 }
}

pub fn radiance(ray: &Ray) -> f64 {
    plane_hit(ray).map_or(0.1, texture)
}

/// The photo: refraction through the drops (exact tracer, exact transmittance), the plane elsewhere;
/// 3 × 3 stratified samples per pixel.
pub fn render_photo() -> LinearImage {
    {
        let camera = camera();
        let mut img = LinearImage::filled(WIDTH, HEIGHT, [0.0, 0.0, 0.0, 1.0]);
        let n = 3;
        for y in 0..HEIGHT {
            for x in 0..WIDTH {
                let mut sum = 0.0;
                for j in 0..n {
                    for i in 0..n {
                        let o = DVec2::new(
                            (f64::from(i) + 0.5) / f64::from(n) - 0.5,
                            (f64::from(j) + 0.5) / f64::from(n) - 0.5,
                        );
                        let ray = Ray {
                            origin: DVec3::ZERO,
                            dir: camera.ray_of_pixel(DVec2::new(f64::from(x), f64::from(y)) + o),
                        };
                        let hit = drops().into_iter().find_map(|s| s.intersect(&ray).map(|h| (s, h)));
                        sum += match hit {
                            Some((sphere, h)) => trace(&ray, &sphere, IOR, PathKind::Refraction).map_or(0.0, |p| {
                                internal_transfer(h.impact, IOR, 0, Polarization::Exact)
                                    * radiance(&Ray { origin: p.exit, dir: p.exit_dir })
                            }),
                            None => radiance(&ray),
                        };
                    }
                }
                let v = (sum / f64::from(n * n)) as f32;
                img.set(x, y, [v, v, v, 1.0]);
            }
        }
        img
    }
}

pub fn circles() -> Vec<DropCircle> {
    drops()
        .iter()
        .map(|s| DropFrame::from_sphere(s.center, s.radius).unwrap().silhouette_circle(&camera()).unwrap())
        .collect()
}
