//! The camera-frame direction of every output pixel of a view, with the view's angular pitch there (radians
//! per output pixel, the longer of its two axes) and, on demand, the direction's derivatives: what a map
//! build asks per pixel.
//!
//! A perspective view's direction is n/|n| with n = M (u, v, 1), M = cam_from_drop · drop_from_view and
//! (u, v) the pixel's offset from the view's centre over f'. Its derivative along the pixel's x is
//! (M₀ − d (d·M₀))/(f' |n|) (M₀ the first column, a unit vector), of squared length (1 − (d·M₀)²)/(f' |n|)²,
//! and likewise along y: the pitch costs two dot products and the tangents are only formed where the supersampling
//! decision needs the Jacobian. The same directions as [`View::dir_cam`] to rounding (the two rotations
//! multiplied once per view). Panoramas use [`View::dir_cam_with_tangents`] (central differences).

use crate::drop::angle_profile::{Directions, LANES};
use crate::drop::DropFrame;
use crate::view::View;
use glam::{DMat3, DVec2, DVec3};

/// Directions of a view's pixels in the camera frame.
pub(super) enum ViewRays<'a> {
    /// A pinhole view: cam_from_view, the pixel grid's centre and 1/f'.
    Pinhole { cam_from_view: DMat3, centre: DVec2, inv_focal: f64 },
    /// Any other view, through its own functions.
    Other { view: &'a View, frame: &'a DropFrame },
}

impl<'a> ViewRays<'a> {
    pub(super) fn new(view: &'a View, frame: &'a DropFrame) -> Self {
        match view {
            View::Perspective(v) => Self::Pinhole {
                cam_from_view: frame.cam_from_drop * v.orientation.drop_from_view(),
                centre: 0.5 * (DVec2::new(f64::from(v.width), f64::from(v.height)) - DVec2::ONE),
                inv_focal: 1.0 / v.focal_px(),
            },
            _ => Self::Other { view, frame },
        }
    }

    /// A pinhole view's cam_from_view, pixel grid centre and 1/f' (`None` for other views).
    pub(super) fn pinhole_terms(&self) -> Option<(&DMat3, DVec2, f64)> {
        match self {
            Self::Pinhole { cam_from_view, centre, inv_focal } => Some((cam_from_view, *centre, *inv_focal)),
            Self::Other { .. } => None,
        }
    }

    /// [`Self::dir_and_pitch2`] of the `len` (≤ [`LANES`]) pixels (x0 + k, y) of a pinhole view, bit for bit,
    /// across pixels (vectorised): directions into `dirs`, squared pitches into `pitch2`. `false` (and
    /// nothing written) for other views.
    pub(super) fn pinhole_lanes(
        &self,
        x0: usize,
        y: u32,
        len: usize,
        dirs: &mut Directions,
        pitch2: &mut [f64; LANES],
    ) -> bool {
        let Some((m, centre, inv_focal)) = self.pinhole_terms() else { return false };
        let pixels = PinholeLanes { m, centre, inv_focal, x0, y, len };
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the processor has AVX2, just checked.
            unsafe { pixels.write_avx2(dirs, pitch2) };
            return true;
        }
        pixels.write(dirs, pitch2);
        true
    }

    /// The unnormalised pinhole ray n of `pixel` and 1/|n|.
    #[inline(always)]
    fn pinhole(m: &DMat3, centre: DVec2, inv_focal: f64, pixel: DVec2) -> (DVec3, f64) {
        let uv = (pixel - centre) * inv_focal;
        let n = *m * DVec3::new(uv.x, uv.y, 1.0);
        (n, 1.0 / n.length())
    }

    /// The unit direction of output position `pixel`; `None` where the view shows nothing.
    #[inline]
    pub(super) fn dir(&self, pixel: DVec2) -> Option<DVec3> {
        match self {
            Self::Pinhole { cam_from_view, centre, inv_focal } => {
                let (n, inv_len) = Self::pinhole(cam_from_view, *centre, *inv_focal, pixel);
                Some(n * inv_len)
            }
            Self::Other { view, frame } => view.dir_cam(pixel, frame),
        }
    }

    /// The unit direction of `pixel` and the square of the view's pitch there, radians per output pixel
    /// along its longer axis (`None` where it cannot be told: a neighbour outside a fisheye's circle).
    #[inline]
    pub(super) fn dir_and_pitch2(&self, pixel: DVec2) -> Option<(DVec3, Option<f64>)> {
        match self {
            Self::Pinhole { cam_from_view: m, centre, inv_focal } => {
                let (n, inv_len) = Self::pinhole(m, *centre, *inv_focal, pixel);
                let dir = n * inv_len;
                let (a, b) = (dir.dot(m.x_axis), dir.dot(m.y_axis));
                let sin2 = (1.0 - a * a).max(1.0 - b * b).max(0.0);
                Some((dir, Some(sin2 * (inv_focal * inv_len).powi(2))))
            }
            Self::Other { view, frame } => {
                let (dir, tangents) = view.dir_cam_with_tangents(pixel, frame)?;
                Some((dir, tangents.map(|[x, y]| x.length_squared().max(y.length_squared()))))
            }
        }
    }

    /// The derivatives of the unit direction `dir` of `pixel` along the pixel's x and y.
    pub(super) fn tangents(&self, pixel: DVec2, dir: DVec3) -> Option<[DVec3; 2]> {
        match self {
            Self::Pinhole { cam_from_view: m, centre, inv_focal } => {
                let (_, inv_len) = Self::pinhole(m, *centre, *inv_focal, pixel);
                let scale = inv_focal * inv_len;
                Some([m.x_axis, m.y_axis].map(|c| (c - dir * dir.dot(c)) * scale))
            }
            Self::Other { view, frame } => view.dir_cam_with_tangents(pixel, frame)?.1,
        }
    }
}

/// The pixels (x0 + k, y), k < len, of a pinhole view (cam_from_view `m`, grid centre, 1/f'), for
/// [`ViewRays::pinhole_lanes`].
#[derive(Clone, Copy)]
struct PinholeLanes<'a> {
    m: &'a DMat3,
    centre: DVec2,
    inv_focal: f64,
    x0: usize,
    y: u32,
    len: usize,
}

impl PinholeLanes<'_> {
    /// [`Self::write`] in four-lane AVX2 registers: the same operations, so the same bits.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn write_avx2(&self, dirs: &mut Directions, pitch2: &mut [f64; LANES]) {
        self.write(dirs, pitch2);
    }

    /// The directions and squared pitches, across pixels.
    #[inline(always)]
    // The lanes index several arrays in step (k is the pixel), which is what vectorises.
    #[allow(clippy::needless_range_loop)]
    fn write(&self, dirs: &mut Directions, pitch2: &mut [f64; LANES]) {
        let Self { m, centre, inv_focal, x0, y, len } = *self;
        // M (u, v, 1) = (M₀ u + M₁ v) + M₂, as glam multiplies, with M₁ v the same for the whole row.
        let yv = m.y_axis * ((f64::from(y) - centre.y) * inv_focal);
        let (a, z) = (m.x_axis, m.z_axis);
        let b = m.y_axis;
        for k in 0..len.min(LANES) {
            let u = ((x0 + k) as f64 - centre.x) * inv_focal;
            let (nx, ny, nz) = (a.x * u + yv.x + z.x, a.y * u + yv.y + z.y, a.z * u + yv.z + z.z);
            let inv_len = 1.0 / (nx * nx + ny * ny + nz * nz).sqrt();
            let (dx, dy, dz) = (nx * inv_len, ny * inv_len, nz * inv_len);
            (dirs.x[k], dirs.y[k], dirs.z[k]) = (dx, dy, dz);
            let (da, db) = (dx * a.x + dy * a.y + dz * a.z, dx * b.x + dy * b.y + dz * b.z);
            let sin2 = (1.0 - da * da).max(1.0 - db * db).max(0.0);
            let scale = inv_focal * inv_len;
            pitch2[k] = sin2 * (scale * scale);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::camera::Intrinsics;
    use crate::drop::DropCircle;
    use crate::view::{Orientation, PerspectiveView};

    /// The bundled sample's drop and a 100° view turned about all three axes, 300 × 200.
    fn turned_view() -> (DropFrame, View) {
        let camera = Intrinsics::from_focal_px(3200.0, 640, 480, None).unwrap();
        let frame =
            DropFrame::from_circle(&DropCircle::new(DVec2::new(383.6, 207.5), 160.2).unwrap(), &camera).unwrap();
        let orientation = Orientation::from_degrees(40.0, -25.0, 10.0);
        (frame, View::Perspective(PerspectiveView::new(orientation, 100f64.to_radians(), 300, 200).unwrap()))
    }

    #[test]
    fn pinhole_rays_pitches_and_tangents_equal_the_views_own() {
        let (frame, view) = turned_view();
        let rays = ViewRays::new(&view, &frame);
        assert!(matches!(rays, ViewRays::Pinhole { .. }));
        for p in [DVec2::new(0.0, 0.0), DVec2::new(149.5, 99.5), DVec2::new(299.0, 17.25), DVec2::new(-3.0, 250.0)] {
            let (want, Some([tx, ty])) = view.dir_cam_with_tangents(p, &frame).unwrap() else { panic!("tangents") };
            let (dir, pitch2) = rays.dir_and_pitch2(p).unwrap();
            // The same to a few roundings of a unit vector (the rotations multiplied once, 1/f' for ÷f').
            assert!((dir - want).length() < 4e-15 && (rays.dir(p).unwrap() - want).length() < 4e-15, "{p}");
            let exact = tx.length().max(ty.length());
            let pitch = pitch2.unwrap().sqrt();
            assert!((pitch - exact).abs() < 1e-13 * exact, "{p}: pitch {pitch} vs {exact}");
            let [ux, uy] = rays.tangents(p, dir).unwrap();
            assert!((ux - tx).length() < 1e-13 * exact && (uy - ty).length() < 1e-13 * exact, "{p}");
        }
    }

    #[test]
    fn pinhole_lanes_are_each_pixels_own_direction_and_pitch_bit_for_bit() {
        let (frame, view) = turned_view();
        let rays = ViewRays::new(&view, &frame);
        let (m, centre, inv_focal) = rays.pinhole_terms().unwrap();
        for (x0, y, len) in [(0, 0, LANES), (64, 17, LANES), (256, 199, 44)] {
            let (mut dirs, mut pitch2) = (Directions::ZERO, [0.0; LANES]);
            assert!(rays.pinhole_lanes(x0, y, len, &mut dirs, &mut pitch2));
            let (mut portable, mut portable2) = (Directions::ZERO, [0.0; LANES]);
            PinholeLanes { m, centre, inv_focal, x0, y, len }.write(&mut portable, &mut portable2);
            for k in 0..len {
                let (dir, p2) = rays.dir_and_pitch2(DVec2::new((x0 + k) as f64, f64::from(y))).unwrap();
                let want = [dir.x, dir.y, dir.z, p2.unwrap()].map(f64::to_bits);
                assert_eq!([dirs.x[k], dirs.y[k], dirs.z[k], pitch2[k]].map(f64::to_bits), want, "{x0} + {k}, {y}");
                let got = [portable.x[k], portable.y[k], portable.z[k], portable2[k]].map(f64::to_bits);
                assert_eq!(got, want, "{x0} + {k}, {y}");
            }
        }
    }
}
