//! A shaped drop's 512² view, map included: the model (forward samples, triangulation, Hermite grid of
//! exact inverses) and the view's map through it, for a 4 mm raindrop (Chuang–Beard) seen from the side,
//! 100 px in equal-volume radius, 40 mm from a 2000 px camera, 100° view (the `shaped_map` example's case).
//!
//!     cargo bench --bench shaped

use criterion::{criterion_group, criterion_main, Criterion};
use drop_undistort::camera::Intrinsics;
use drop_undistort::drop::DropModel;
use drop_undistort::resample::{MapConfig, WarpMap};
use drop_undistort::shape::{SamplingConfig, Shape, ShapedDrop, ShapedDropModel};
use drop_undistort::view::{Orientation, PerspectiveView, View};
use glam::DVec3;
use std::sync::Arc;

fn model() -> ShapedDropModel {
    let camera = Intrinsics { fx: 2000.0, fy: 2000.0, cx: 255.5, cy: 255.5 };
    let profile = Arc::new(Shape::Raindrop { diameter_mm: Some(4.0) }.profile(2.0).unwrap());
    let drop = ShapedDrop { profile, center: DVec3::new(0.0, 0.0, 40.0), axis: -DVec3::Y, radius: 2.0 };
    ShapedDropModel::new(camera, drop, 1.333, SamplingConfig::default()).unwrap()
}

fn view() -> View {
    View::Perspective(PerspectiveView::new(Orientation::default(), 100f64.to_radians(), 512, 512).unwrap())
}

fn bench_shaped(c: &mut Criterion) {
    let mut group = c.benchmark_group("shaped_raindrop4mm_512x512_100deg");
    group.sample_size(10);
    group.bench_function("model", |b| b.iter(model));
    let shaped = DropModel::Shaped(Box::new(model()));
    group.bench_function("map", |b| b.iter(|| WarpMap::build(&shaped, &view(), (512, 512), &MapConfig::default())));
    group.bench_function("model_and_map", |b| {
        b.iter(|| {
            let m = DropModel::Shaped(Box::new(model()));
            WarpMap::build(&m, &view(), (512, 512), &MapConfig::default())
        });
    });
    group.finish();
}

criterion_group!(benches, bench_shaped);
criterion_main!(benches);
