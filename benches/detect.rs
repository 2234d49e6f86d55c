//! `detect` speed: every drop of a 1920 × 1080 rain frame (32 drops of 3–60 px radius before the city
//! panorama, rendered once by `detect::synthetic::rain_frame`), candidates alone and the whole detection.
//!
//!     cargo bench --bench detect
//!
//! The issue asks for well under a second for the whole detection. Measured (wall, 2 cores at load 12–14):
//! candidates 0.90 s, detect 21.7 s; in CPU time on one thread (load 9–11) detect is 4.8 s, of which the
//! candidates 0.21 s, the rims and scene checks 0.13 s and the refinement of the verified drops the rest.

use criterion::{criterion_group, criterion_main, Criterion};
use drop_undistort::detect::candidates::find_candidates;
use drop_undistort::detect::synthetic::{rain_frame, Shot};
use drop_undistort::detect::{detect, DetectConfig, RefineConfig};
use drop_undistort::io::decode_image;
use drop_undistort::render::EnvironmentMap;
use std::path::Path;

fn bench_detect(c: &mut Criterion) {
    let map = decode_image(&Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/data/city.exr")).unwrap().image;
    let env = EnvironmentMap::Equirect { map, yaw: 0.5, scale: 1.0 };
    let shot = Shot { samples_per_axis: 2, blur_px: 0.0 };
    let photo = rain_frame((1920, 1080), 32, (3.0, 60.0), &env, 11, shot).unwrap();
    let config =
        DetectConfig::for_photo(1920, 1080, RefineConfig { camera: Some(photo.camera), ..RefineConfig::default() });
    let mut group = c.benchmark_group("detect_rain_1920x1080");
    group.sample_size(10);
    group.bench_function("candidates", |b| b.iter(|| find_candidates(&photo.image, 4.0, 540.0)));
    group.bench_function("detect", |b| b.iter(|| detect(&photo.image, &config)));
    group.finish();
}

criterion_group!(benches, bench_detect);
criterion_main!(benches);
