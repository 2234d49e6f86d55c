//! Map building and resampling, per output pixel, for each model and kernel, on the bundled sample.
//!
//!     cargo bench --bench map
//!
//! Criterion reports time per iteration and, with the throughput set to the output pixel count, output
//! pixels per second: divide 1e6 by it for µs per output megapixel.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use drop_undistort::camera::Intrinsics;
use drop_undistort::drop::{DropCircle, DropFrame, DropModel, InverseMethod, OrthoModel, PerspectiveModel};
use drop_undistort::io::decode_image;
use drop_undistort::resample::{Interpolation, MapConfig, WarpMap};
use drop_undistort::view::{Orientation, PerspectiveView, View};
use glam::DVec2;
use std::path::Path;

const SIZE: u32 = 512;

/// The orthographic model, the central one with bracketed Newton (the library's default) and with the
/// command's Hermite table.
fn models() -> Vec<(&'static str, DropModel)> {
    let camera = Intrinsics::from_focal_px(3200.0, 640, 480, None).unwrap();
    let circle = DropCircle::new(DVec2::new(383.6, 207.5), 160.2).unwrap();
    let frame = DropFrame::from_circle(&circle, &camera).unwrap();
    let exact = PerspectiveModel::new(camera, frame, 1.333).unwrap();
    vec![
        ("ortho", DropModel::Ortho(OrthoModel::new(circle, 1.333).unwrap())),
        ("perspective", DropModel::Perspective(exact.clone())),
        ("perspective_hermite", DropModel::Perspective(exact.with_inverse(InverseMethod::Hermite))),
    ]
}

fn view() -> View {
    View::Perspective(PerspectiveView::new(Orientation::default(), 60f64.to_radians(), SIZE, SIZE).unwrap())
}

fn bench_map(c: &mut Criterion) {
    let mut group = c.benchmark_group("map_build_512x512_60deg");
    group.throughput(Throughput::Elements(u64::from(SIZE * SIZE)));
    group.sample_size(20);
    for (name, model) in models() {
        for ss in [1, 2] {
            let config = MapConfig { supersample: ss, ..MapConfig::default() };
            group.bench_with_input(BenchmarkId::new(name, format!("ss{ss}")), &config, |b, config| {
                b.iter(|| WarpMap::build(&model, &view(), (640, 480), config));
            });
        }
    }
    group.finish();
}

fn bench_resample(c: &mut Criterion) {
    let photo = decode_image(&Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/data/drop.png")).unwrap().image;
    let model = &models()[2].1;
    let mut group = c.benchmark_group("resample_512x512_60deg");
    group.throughput(Throughput::Elements(u64::from(SIZE * SIZE)));
    group.sample_size(30);
    for interpolation in
        [Interpolation::Nearest, Interpolation::Bilinear, Interpolation::Bicubic, Interpolation::Lanczos3]
    {
        let map = WarpMap::build(model, &view(), (640, 480), &MapConfig { interpolation, ..MapConfig::default() });
        group.bench_function(format!("{interpolation:?}").to_lowercase(), |b| b.iter(|| map.apply(&photo).unwrap()));
    }
    group.finish();
}

criterion_group!(benches, bench_map, bench_resample);
criterion_main!(benches);
