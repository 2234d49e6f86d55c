//! Renderer speed: a drop of 100 px radius at 16 samples per pixel, refraction only and with every path
//! (specular, N = 1, 2 internal; and with dispersion, 8 wavelengths), in front of the bundled panorama.
//!
//!     cargo bench --bench render
//!
//! Throughput is set to the rays traced into the drop's disc (π r² × 16), so criterion's elements per second
//! are rays per second (on all cores; divide by the core count for per-core figures).

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use drop_undistort::camera::Intrinsics;
use drop_undistort::io::decode_image;
use drop_undistort::optics::Sphere;
use drop_undistort::render::{render_drops, visible_samples, DropSpec, EnvironmentMap, RenderConfig};
use glam::DVec3;
use std::path::Path;

fn bench_render(c: &mut Criterion) {
    let map = decode_image(&Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/data/courtyard.exr")).unwrap().image;
    let env = EnvironmentMap::Equirect { map, yaw: 0.0, scale: 1.0 };
    // A 2 mm drop 40 mm away fills a 100-px radius with this lens; the image is just the drop's square.
    let focal = 100.0 / (2.0f64 / 40.0).asin().tan();
    let camera = Intrinsics::from_focal_px(focal, 202, 202, None).unwrap();
    let drop = DropSpec { sphere: Sphere { center: DVec3::new(0.0, 0.0, 40.0), radius: 2.0 }, ior: 1.333 };
    let all = RenderConfig::new(camera, 202, 202);
    let base = RenderConfig { specular: false, max_internal: 0, ..all.clone() };
    let dispersion = RenderConfig { wavelengths: visible_samples(8), ..all.clone() };
    let mut group = c.benchmark_group("render_drop_r100_16spp");
    group.throughput(Throughput::Elements((std::f64::consts::PI * 100.0 * 100.0 * 16.0) as u64));
    group.sample_size(10);
    for (name, config) in [("refraction", &base), ("all_paths", &all), ("all_paths_dispersion8", &dispersion)] {
        group.bench_function(name, |b| b.iter(|| render_drops(config, &[drop], &env)));
    }
    group.finish();
}

criterion_group!(benches, bench_render);
criterion_main!(benches);
