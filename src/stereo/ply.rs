//! ASCII PLY files of the reconstruction: points (x y z in camera coordinates, mm, with sRGB colour) and the
//! mesh (the same vertices and the kept triangles).

use super::pipeline::StereoPoint;
use crate::radiometry::srgb::linear_to_srgb;
use std::fmt::Write;

fn header(out: &mut String, vertices: usize, faces: Option<usize>, metric: bool) {
    let unit = if metric { "millimetres" } else { "drop radii (up to scale)" };
    let _ = write!(
        out,
        "ply\nformat ascii 1.0\ncomment drop-undistort stereo: camera frame (x right, y down, z forward), {unit}\n\
         element vertex {vertices}\nproperty double x\nproperty double y\nproperty double z\n\
         property uchar red\nproperty uchar green\nproperty uchar blue\n"
    );
    if let Some(f) = faces {
        let _ = writeln!(out, "element face {f}\nproperty list uchar int vertex_indices");
    }
    out.push_str("end_header\n");
}

fn vertices(out: &mut String, points: &[StereoPoint]) {
    for p in points {
        let c = p.colour.map(|v| (linear_to_srgb(v.clamp(0.0, 1.0)) * 255.0).round() as u8);
        let _ = writeln!(out, "{:.6} {:.6} {:.6} {} {} {}", p.point.x, p.point.y, p.point.z, c[0], c[1], c[2]);
    }
}

/// The points as a PLY file.
#[must_use]
pub fn points_ply(points: &[StereoPoint], metric: bool) -> String {
    let mut out = String::new();
    header(&mut out, points.len(), None, metric);
    vertices(&mut out, points);
    out
}

/// The mesh (triangles index `points`) as a PLY file.
#[must_use]
pub fn mesh_ply(points: &[StereoPoint], triangles: &[[usize; 3]], metric: bool) -> String {
    let mut out = String::new();
    header(&mut out, points.len(), Some(triangles.len()), metric);
    vertices(&mut out, points);
    for t in triangles {
        let _ = writeln!(out, "3 {} {} {}", t[0], t[1], t[2]);
    }
    out
}
