//! Bilinear interpolation: the blend of four neighbouring samples, shared by every lookup that reads an
//! image or grid between its samples (plane pictures, the environment map, depth images, value noise). The
//! callers fetch the four samples themselves, since they differ in how they treat the borders (clamp,
//! wrap in longitude, refuse).

use super::Real;

/// The integer part (floor) and the fraction in [0, 1) of a continuous coordinate.
#[inline(always)]
#[must_use]
pub fn split_floor(x: f64) -> (f64, f64) {
    let x0 = x.floor();
    (x0, x - x0)
}

/// The blend of `[v00, v10, v01, v11]` (x then y: top left, top right, bottom left, bottom right) at
/// fractions `fx`, `fy` ∈ [0, 1] from the top left: rows first, then between the rows.
#[inline(always)]
#[must_use]
pub fn bilinear<T: Real>([v00, v10, v01, v11]: [T; 4], fx: T, fy: T) -> T {
    let one = T::of(1.0);
    let top = v00 * (one - fx) + v10 * fx;
    let bottom = v01 * (one - fx) + v11 * fx;
    top * (one - fy) + bottom * fy
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn blends_reproduce_corners_and_planes() {
        let v = [1.0f64, 2.0, 5.0, 6.0];
        assert_eq!(bilinear(v, 0.0, 0.0), 1.0);
        assert_eq!(bilinear(v, 1.0, 0.0), 2.0);
        assert_eq!(bilinear(v, 0.0, 1.0), 5.0);
        assert_eq!(bilinear(v, 1.0, 1.0), 6.0);
        // The corners of the plane 1 + x + 4y: every blend lies on it.
        for (fx, fy) in [(0.25f64, 0.5), (0.9, 0.1), (0.5, 0.5)] {
            assert!((bilinear(v, fx, fy) - (1.0 + fx + 4.0 * fy)).abs() < 1e-15, "{fx} {fy}");
        }
        assert_eq!(bilinear([1.0f32, 3.0, 1.0, 3.0], 0.5, 0.75), 2.0);
        assert!(bilinear([1.0, f64::NAN, 1.0, 1.0], 0.5, 0.5).is_nan());
    }

    #[test]
    fn split_floor_handles_negatives_and_integers() {
        assert_eq!(split_floor(2.25), (2.0, 0.25));
        assert_eq!(split_floor(-0.75), (-1.0, 0.25));
        assert_eq!(split_floor(3.0), (3.0, 0.0));
        assert!(split_floor(f64::NAN).1.is_nan());
    }
}
