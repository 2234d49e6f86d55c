//! Times a shaped drop's model both ways and a 512² perspective view's map through it: a 4 mm raindrop
//! (Chuang–Beard) seen from the side, 100 px in equal-volume radius, 40 mm from a 2000 px camera.
//!
//!     cargo run --release --example shaped_map
//!
//! Wall-clock times swing with the load of a shared machine: the model and the map also print the
//! process's CPU time (all threads, from /proc/self/stat; Linux only), and the load average.

use drop_undistort::camera::Intrinsics;
use drop_undistort::drop::DropModel;
use drop_undistort::resample::{MapConfig, WarpMap};
use drop_undistort::shape::{SamplingConfig, Shape, ShapedDrop, ShapedDropModel};
use drop_undistort::view::{Orientation, PerspectiveView, View};
use glam::{DVec2, DVec3};
use std::sync::Arc;
use std::time::Instant;
/// The process's CPU time (user + system, all threads), seconds; 0 off Linux.
fn cpu_seconds() -> f64 {
    let stat = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    // Fields after the command name (in parentheses): utime is field 14, stime 15.
    let rest = stat.rfind(')').map_or("", |i| &stat[i + 2..]);
    let fields: Vec<f64> = rest.split_whitespace().filter_map(|f| f.parse().ok()).collect();
    fields.get(10).zip(fields.get(11)).map_or(0.0, |(u, s)| (u + s) / 100.0)
}

fn main() {
    println!("load {}", std::fs::read_to_string("/proc/loadavg").unwrap_or_default().trim());
    let camera = Intrinsics { fx: 2000.0, fy: 2000.0, cx: 255.5, cy: 255.5 };
    let profile = Arc::new(Shape::Raindrop { diameter_mm: Some(4.0) }.profile(2.0).unwrap());
    let drop = ShapedDrop { profile, center: DVec3::new(0.0, 0.0, 40.0), axis: -DVec3::Y, radius: 2.0 };
    let (t, cpu) = (Instant::now(), cpu_seconds());
    let m = ShapedDropModel::new(camera, drop, 1.333, SamplingConfig::default()).unwrap();
    println!(
        "model (forward samples, triangulation, Hermite grid): {:?} ({:.2} s CPU); {:.1} % of the grid's cells certified",
        t.elapsed(),
        cpu_seconds() - cpu,
        100.0 * m.grid_certified_fraction()
    );
    let pixels: Vec<DVec2> = (0..20000)
        .map(|k| DVec2::new(255.5 + 80.0 * ((k as f64) * 0.37).sin(), 255.5 + 80.0 * ((k as f64) * 0.91).cos()))
        .collect();
    let t = Instant::now();
    let dirs: Vec<DVec3> = pixels.iter().filter_map(|p| m.pixel_to_scene(*p).ok()).map(|s| s.dir_cam).collect();
    println!("forward (exact tracer): {:?} per pixel ({} of 20000 on the drop)", t.elapsed() / 20000, dirs.len());
    let t = Instant::now();
    let n = dirs.iter().filter_map(|d| m.interpolated_pixel(*d)).count();
    println!("natural-neighbour guess: {:?} per direction ({n})", t.elapsed() / dirs.len() as u32);
    let t = Instant::now();
    let n = dirs.iter().filter_map(|d| m.scene_to_pixel(*d).ok()).count();
    println!("inverse (grid, else polished): {:?} per direction ({n})", t.elapsed() / dirs.len() as u32);
    let t = Instant::now();
    let n = dirs.iter().filter_map(|d| m.scene_to_pixel_polished(*d).ok()).count();
    println!("inverse, always polished: {:?} per direction ({n})", t.elapsed() / dirs.len() as u32);
    let model = DropModel::Shaped(Box::new(m));
    let view = View::Perspective(PerspectiveView::new(Orientation::default(), 100f64.to_radians(), 512, 512).unwrap());
    let (t, cpu) = (Instant::now(), cpu_seconds());
    let map = WarpMap::build(&model, &view, (512, 512), &MapConfig::default());
    println!("512x512 view map: {:?} ({:.2} s CPU); {:?}", t.elapsed(), cpu_seconds() - cpu, map.stats());
}
