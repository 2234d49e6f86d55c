//! The default view (perspective model, bicubic, 1024 × 1024 output, an RGB8 photo) against the memory limits
//! of its gather, on this machine:
//!
//!     cargo bench --bench gather -- --measurement-time 3
//!
//! - `copy_64MiB`: a plain memory copy, for the machine's streaming bandwidth (bytes per ns = 2 × 64 MiB / t).
//! - `gather_4x4_sum`: for each output pixel, read its photo position and add up the 4 × 4 texels around it
//!   with no weights: the memory traffic of a bicubic gather without its arithmetic, the floor for `apply`.
//! - `gather_1`: one texel per output pixel (the floor for nearest).
//! - `apply_{bicubic,nearest}_{f64,f32}`: `WarpMap::apply` itself.
//!
//! All run row-parallel on every core, like `apply`; per output pixel: divide by 1024².

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use drop_undistort::camera::Intrinsics;
use drop_undistort::drop::{DropCircle, DropFrame, DropModel, PerspectiveModel};
use drop_undistort::io::decode_image;
use drop_undistort::resample::{Interpolation, MapConfig, Precision, WarpMap};
use drop_undistort::view::{Orientation, PerspectiveView, View};
use drop_undistort::LinearImage;
use glam::DVec2;
use rayon::prelude::*;
use std::hint::black_box;
use std::path::Path;

const SIZE: u32 = 1024;

fn setup() -> (LinearImage, DropModel, View) {
    let photo = decode_image(&Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/data/drop.png")).unwrap().image;
    let camera = Intrinsics::from_focal_px(3200.0, 640, 480, None).unwrap();
    let circle = DropCircle::new(DVec2::new(383.6, 207.5), 160.2).unwrap();
    let frame = DropFrame::from_circle(&circle, &camera).unwrap();
    let model = DropModel::Perspective(PerspectiveModel::new(camera, frame, 1.333).unwrap());
    let view = View::Perspective(PerspectiveView::new(Orientation::default(), 60f64.to_radians(), SIZE, SIZE).unwrap());
    (photo, model, view)
}

/// The photo position of every output pixel centre (NaN where the view sees nothing).
fn positions(model: &DropModel, view: &View) -> Vec<[f32; 2]> {
    let frame = *model.frame();
    (0..SIZE * SIZE)
        .map(|i| {
            let p = DVec2::new(f64::from(i % SIZE), f64::from(i / SIZE));
            view.dir_cam(p, &frame)
                .and_then(|d| model.scene_to_pixel(d).ok())
                .map_or([f32::NAN; 2], |h| [h.pixel.x as f32, h.pixel.y as f32])
        })
        .collect()
}

/// Σ of the N × N texels around each position (clamped at the border), no weights.
fn gather<const N: usize>(photo: &LinearImage, pos: &[[f32; 2]], out: &mut [[f32; 4]]) {
    let (w, h) = (photo.width as i64, photo.height as i64);
    out.par_chunks_mut(SIZE as usize).zip(pos.par_chunks(SIZE as usize)).for_each(|(row, prow)| {
        for (o, p) in row.iter_mut().zip(prow) {
            if p[0].is_nan() {
                continue;
            }
            let (x0, y0) = (p[0] as i64 - (N as i64 / 2 - 1).max(0), p[1] as i64 - (N as i64 / 2 - 1).max(0));
            let mut acc = [0.0f32; 4];
            for j in 0..N as i64 {
                let r = (y0 + j).clamp(0, h - 1) as usize * w as usize;
                for i in 0..N as i64 {
                    let t = photo.pixels[r + (x0 + i).clamp(0, w - 1) as usize];
                    for c in 0..4 {
                        acc[c] += t[c];
                    }
                }
            }
            *o = acc;
        }
    });
}

fn bench_gather(c: &mut Criterion) {
    let (photo, model, view) = setup();
    let pos = positions(&model, &view);
    let mut out = vec![[0.0f32; 4]; (SIZE * SIZE) as usize];
    let mut group = c.benchmark_group("default_view_1024x1024");
    group.throughput(Throughput::Elements(u64::from(SIZE * SIZE)));
    group.sample_size(20);
    group.bench_function("gather_4x4_sum", |b| b.iter(|| gather::<4>(&photo, black_box(&pos), &mut out)));
    group.bench_function("gather_1", |b| b.iter(|| gather::<1>(&photo, black_box(&pos), &mut out)));
    for interpolation in [Interpolation::Bicubic, Interpolation::Nearest] {
        for precision in [Precision::F64, Precision::F32] {
            let config = MapConfig { interpolation, precision, ..MapConfig::default() };
            let map = WarpMap::build(&model, &view, (photo.width, photo.height), &config);
            let name = format!("apply_{interpolation:?}_{precision:?}").to_lowercase();
            group.bench_function(name, |b| b.iter(|| map.apply(black_box(&photo)).unwrap()));
        }
    }
    group.finish();
    let mut group = c.benchmark_group("memory");
    let src = vec![1u8; 64 << 20];
    let mut dst = vec![0u8; 64 << 20];
    group.throughput(Throughput::Bytes(2 * src.len() as u64));
    group.sample_size(20);
    group.bench_function("copy_64MiB", |b| {
        b.iter(|| {
            dst.par_chunks_mut(1 << 20).zip(src.par_chunks(1 << 20)).for_each(|(d, s)| d.copy_from_slice(s));
            black_box(&dst);
        })
    });
    group.finish();
}

criterion_group!(benches, bench_gather);
criterion_main!(benches);
