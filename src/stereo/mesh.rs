//! Meshing the reconstruction in the reference (left rectified) view: a Delaunay triangulation (spade) of
//! the points at their view positions, culling triangles with long edges or depth jumps (they bridge
//! occlusions rather than surfaces), and natural-neighbour interpolation of depth into a dense map, kept only
//! where a surviving triangle covers the pixel.

use spade::handles::FixedFaceHandle;
use spade::{DelaunayTriangulation, HasPosition, Point2, PositionInTriangulation, Triangulation};

/// How triangles are culled.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MeshConfig {
    /// Longest edge kept, view pixels.
    pub max_edge_px: f64,
    /// Largest depth spread kept within a triangle, relative to its nearest vertex: (z_max − z_min)/z_min.
    pub max_depth_jump: f64,
}

impl Default for MeshConfig {
    fn default() -> Self {
        Self { max_edge_px: 6.0, max_depth_jump: 0.1 }
    }
}

/// A vertex: a view position and a depth.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Vertex {
    x: f64,
    y: f64,
    z: f64,
    index: usize,
}

impl HasPosition for Vertex {
    type Scalar = f64;
    fn position(&self) -> Point2<f64> {
        Point2::new(self.x, self.y)
    }
}

/// The mesh: triangles as indices into the points it was built from.
#[derive(Debug)]
pub struct Mesh {
    /// Kept triangles.
    pub triangles: Vec<[usize; 3]>,
    /// Triangles culled for long edges or depth jumps.
    pub culled: usize,
    triangulation: DelaunayTriangulation<Vertex>,
    kept: Vec<bool>,
}

impl Mesh {
    /// Triangulates `points` (view x, view y, depth z > 0); points with non-finite values are skipped.
    #[must_use]
    pub fn build(points: &[(f64, f64, f64)], config: &MeshConfig) -> Self {
        let vertices: Vec<Vertex> = points
            .iter()
            .enumerate()
            .filter(|(_, p)| p.0.is_finite() && p.1.is_finite() && p.2.is_finite() && p.2 > 0.0)
            .map(|(index, &(x, y, z))| Vertex { x, y, z, index })
            .collect();
        let triangulation = DelaunayTriangulation::<Vertex>::bulk_load(vertices).unwrap_or_default();
        let mut kept = vec![false; triangulation.num_all_faces()];
        let mut triangles = Vec::new();
        let mut culled = 0;
        for face in triangulation.inner_faces() {
            let v = face.vertices().map(|h| *h.data());
            let edge = |a: &Vertex, b: &Vertex| (a.x - b.x).hypot(a.y - b.y);
            let longest = edge(&v[0], &v[1]).max(edge(&v[1], &v[2])).max(edge(&v[2], &v[0]));
            let (zmin, zmax) = v.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), p| (lo.min(p.z), hi.max(p.z)));
            if longest <= config.max_edge_px && (zmax - zmin) <= config.max_depth_jump * zmin {
                kept[face.fix().index()] = true;
                triangles.push([v[0].index, v[1].index, v[2].index]);
            } else {
                culled += 1;
            }
        }
        Self { triangles, culled, triangulation, kept }
    }

    fn face_kept(&self, face: FixedFaceHandle<spade::handles::InnerTag>) -> bool {
        self.kept.get(face.index()).copied().unwrap_or(false)
    }

    /// The depth at view position (x, y) by natural-neighbour interpolation; `None` outside the kept
    /// triangles.
    #[must_use]
    pub fn depth_at(&self, x: f64, y: f64) -> Option<f64> {
        let p = Point2::new(x, y);
        let covered = match self.triangulation.locate(p) {
            PositionInTriangulation::OnFace(f) => self.face_kept(f),
            PositionInTriangulation::OnVertex(_) => true,
            PositionInTriangulation::OnEdge(e) => {
                let e = self.triangulation.directed_edge(e);
                [e.face(), e.rev().face()].iter().any(|f| f.as_inner().is_some_and(|f| self.face_kept(f.fix())))
            }
            _ => false,
        };
        if !covered {
            return None;
        }
        self.triangulation.natural_neighbor().interpolate(|v| v.data().z, p).filter(|z| z.is_finite())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_plane_interpolates_exactly_and_a_depth_jump_is_cut() {
        // A linear depth is reproduced by natural-neighbour interpolation.
        let mut pts = Vec::new();
        for j in 0..10 {
            for i in 0..10 {
                let (x, y) = (f64::from(i) * 2.0 + 0.3 * f64::from(j % 2), f64::from(j) * 2.0);
                pts.push((x, y, 500.0 + 3.0 * x - 2.0 * y));
            }
        }
        let mesh = Mesh::build(&pts, &MeshConfig::default());
        let z = mesh.depth_at(7.3, 9.1).unwrap();
        assert!((z - (500.0 + 3.0 * 7.3 - 2.0 * 9.1)).abs() < 1e-9, "{z}");
        assert_eq!(mesh.culled, 0);
        assert!(mesh.depth_at(100.0, 100.0).is_none(), "outside the hull");
        // Two planes, 1 m apart in depth, side by side: the bridging triangles go.
        let stepped: Vec<_> = pts.iter().map(|&(x, y, z)| (x, y, if x < 9.0 { z } else { z + 1000.0 })).collect();
        let mesh = Mesh::build(&stepped, &MeshConfig::default());
        assert!(mesh.culled > 0);
        assert!(mesh.depth_at(9.0, 9.0).is_none(), "across the step");
        assert!(mesh.depth_at(3.0, 9.0).is_some());
    }
}
