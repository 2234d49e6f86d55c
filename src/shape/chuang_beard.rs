//! The shape of a falling raindrop: Chuang & Beard (1990), the generalized Chebyshev form of the seed's
//! eq. 1, r(θ) = a' (1 + Σₙ₌₀¹⁰ cₙ cos nθ) about the series origin, with θ = 0 pointing up, against the fall,
//! and the flattened base at θ = π (`docs/PHYSICS.md` section 10, with its erratum on the seed's sign of θ).
//! a' is set so that the volume equals the sphere's of the equal-volume diameter D; the coefficients are
//! interpolated linearly in D between the table's columns, and drops under 1 mm are spheres.

use super::polar::Polar;

/// The table's equal-volume diameters, mm.
const DIAMETERS_MM: [f64; 15] = [1.0, 1.5, 2.0, 2.5, 3.0, 3.5, 4.0, 4.5, 5.0, 5.5, 6.0, 6.5, 7.0, 8.0, 9.0];

/// cₙ × 10⁴ for n = 0..=10 (rows) at each diameter of [`DIAMETERS_MM`] (columns).
const COEFFS_E4: [[f64; 15]; 11] = [
    [-28., -72., -134., -211., -297., -388., -481., -573., -665., -755., -843., -930., -1014., -1187., -1328.],
    [30., 70., 118., 180., 247., 309., 359., 401., 435., 465., 472., 487., 492., 482., 403.],
    [-83., -210., -385., -592., -816., -1042., -1263., -1474., -1674., -1863., -2040., -2207., -2364., -2650., -2899.],
    [22., 57., 100., 147., 188., 221., 244., 255., 258., 251., 240., 222., 199., 148., 106.],
    [-3., -6., -5., 4., 24., 53., 91., 137., 187., 242., 299., 358., 419., 543., 662.],
    [-2., -7., -17., -32., -52., -75., -99., -121., -141., -157., -168., -175., -178., -171., -153.],
    [1., 3., 6., 10., 13., 15., 15., 11., 4., -7., -21., -37., -56., -100., -146.],
    [0., 0., 1., 3., 8., 15., 25., 36., 48., 61., 73., 84., 93., 107., 111.],
    [0., -1., -3., -5., -8., -12., -16., -19., -21., -21., -20., -16., -12., 2., 18.],
    [0., 0., 1., 1., 1., 0., -2., -6., -11., -17., -25., -34., -43., -64., -81.],
    [0., 1., 1., 2., 4., 7., 10., 13., 17., 21., 24., 27., 30., 32., 31.],
];

/// The largest equal-volume diameter of the table, mm (larger drops break up).
pub const MAX_DIAMETER_MM: f64 = 9.0;

/// The Chebyshev coefficients c₀..c₁₀ at equal-volume diameter `diameter_mm` in [1, 9], interpolated
/// linearly between the table's columns.
#[must_use]
pub fn coefficients(diameter_mm: f64) -> [f64; 11] {
    let d = diameter_mm.clamp(DIAMETERS_MM[0], MAX_DIAMETER_MM);
    let k = DIAMETERS_MM.partition_point(|&x| x <= d).clamp(1, DIAMETERS_MM.len() - 1);
    let t = (d - DIAMETERS_MM[k - 1]) / (DIAMETERS_MM[k] - DIAMETERS_MM[k - 1]);
    std::array::from_fn(|n| 1e-4 * (COEFFS_E4[n][k - 1] + t * (COEFFS_E4[n][k] - COEFFS_E4[n][k - 1])))
}

/// The polar form about the series origin (unit a'; the profile normalises the volume): a sphere below
/// 1 mm.
pub(crate) fn polar(diameter_mm: f64) -> Polar {
    if diameter_mm < DIAMETERS_MM[0] {
        return Polar::Sphere { radius: 1.0 };
    }
    Polar::chebyshev(1.0, coefficients(diameter_mm).to_vec())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interpolation_hits_the_columns_and_is_linear_between() {
        assert_eq!(coefficients(4.0)[2], -0.1263);
        assert!((coefficients(7.5)[0] - 0.5 * (-0.1014 - 0.1187)).abs() < 1e-15);
        assert_eq!(coefficients(12.0), coefficients(9.0));
        assert_eq!(polar(0.8), Polar::Sphere { radius: 1.0 });
    }
}
