//! The inverse of a shaped drop's refraction map, direction → photo pixel. The map is no longer radially
//! symmetric about the line of sight, so its inverse is 2D: forward-traced samples (pixel, direction) are
//! triangulated in a chart of directions (azimuthal equidistant about the drop axis z_d: w = θ (cos φ, sin φ)),
//! and a direction's pixel is first interpolated between its natural neighbours (spade), then polished by
//! Newton's method against the exact tracer.

use glam::{DMat2, DVec2, DVec3};
use spade::{DelaunayTriangulation, HasPosition, HierarchyHintGenerator, Point2, Triangulation};

/// A forward sample: the chart position of a direction and the pixel that sees it.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Sample {
    chart: DVec2,
    pixel: DVec2,
}

impl HasPosition for Sample {
    type Scalar = f64;
    fn position(&self) -> Point2<f64> {
        Point2::new(self.chart.x, self.chart.y)
    }
}

/// The chart position of a unit direction given in the drop frame.
#[must_use]
pub fn chart(dir_drop: DVec3) -> DVec2 {
    let side = dir_drop.x.hypot(dir_drop.y);
    let theta = side.atan2(dir_drop.z);
    if side > 0.0 {
        DVec2::new(dir_drop.x, dir_drop.y) * (theta / side)
    } else {
        DVec2::ZERO
    }
}

/// The fewest and the most photo pixels per radian of scene direction (in any direction on the sphere of
/// directions) at chart position `at`, where the chart's derivative with respect to the photo position is
/// `chart_from_pixel`: the reciprocals of the singular values of d direction / d pixel. The chart is
/// azimuthal equidistant, so a chart step is a step of direction of the same length along its radius and
/// sin θ / θ of it across (θ = |at|).
#[must_use]
pub fn pixels_per_radian(at: DVec2, chart_from_pixel: DMat2) -> (f64, f64) {
    let theta = at.length();
    let across = if theta > 1e-4 { theta.sin() / theta } else { 1.0 - theta * theta / 6.0 };
    let radial = if theta > 0.0 { at / theta } else { DVec2::X };
    let basis = DMat2::from_cols(radial, radial.perp());
    let metric = basis * DMat2::from_diagonal(DVec2::new(1.0, across)) * basis.transpose();
    let (small, large) = singular_values(metric * chart_from_pixel);
    (1.0 / large, 1.0 / small)
}

/// The smaller and larger singular values of `m`, in closed form: with e = (a + d)/2, h = (c − b)/2,
/// f = (a − d)/2, g = (c + b)/2 they are |q − r| and q + r, q = hypot(e, h), r = hypot(f, g).
fn singular_values(m: DMat2) -> (f64, f64) {
    let (a, c, b, d) = (m.x_axis.x, m.x_axis.y, m.y_axis.x, m.y_axis.y);
    let q = (0.5 * (a + d)).hypot(0.5 * (c - b));
    let r = (0.5 * (a - d)).hypot(0.5 * (c + b));
    ((q - r).abs(), q + r)
}

/// Azimuth bins of the field's reach.
const REACH_BINS: usize = 256;

/// Relative margin of the reach beyond the farthest sample of a bin and its neighbours: the true edge bulges
/// past the samples between two azimuths by about (π/256)²/2 = 7.5e-5 of its radius.
const REACH_MARGIN: f64 = 1e-3;

/// Natural-neighbour interpolation of pixels over the chart of directions.
#[derive(Debug)]
pub struct DirectionTable {
    /// With a hierarchy of hints: locating a query costs O(log n) rather than a walk across the mesh.
    triangulation: DelaunayTriangulation<Sample, (), (), (), HierarchyHintGenerator<f64>>,
    /// The farthest chart radius any sample reaches, per azimuth bin (with its neighbours and the margin).
    reach: Vec<f64>,
    /// The field's edge traced by the rim's samples, where it bounds every sample.
    edge: Option<FieldEdge>,
}

impl DirectionTable {
    /// Triangulates the samples (chart position, pixel); non-finite ones are skipped. `rim`: the chart
    /// positions of the outermost pixels that see through the drop, one per sampled azimuth (the field's
    /// edge; empty for none).
    #[must_use]
    pub fn new(samples: impl IntoIterator<Item = (DVec2, DVec2)>, rim: &[DVec2]) -> Option<Self> {
        let vertices: Vec<Sample> = samples
            .into_iter()
            .filter(|(c, p)| c.is_finite() && p.is_finite())
            .map(|(chart, pixel)| Sample { chart, pixel })
            .collect();
        let reach = reach_by_azimuth(vertices.iter().map(|v| v.chart));
        let edge = FieldEdge::new(rim).filter(|e| vertices.iter().all(|v| !e.beyond(v.chart)));
        let triangulation = DelaunayTriangulation::bulk_load(vertices).ok()?;
        (triangulation.num_vertices() >= 3).then_some(Self { triangulation, reach, edge })
    }

    /// Whether chart position `chart` may be seen: within the farthest sample's reach in its azimuth (and
    /// its neighbours', plus [`REACH_MARGIN`]), and not beyond the rim's edge (plus [`REACH_MARGIN`]) where
    /// that bounds every sample. Farther out no sampled pixel sees it.
    #[must_use]
    pub fn within_reach(&self, chart: DVec2) -> bool {
        chart.length() <= self.reach[azimuth_bin(chart)] && !self.edge.as_ref().is_some_and(|e| e.beyond(chart))
    }

    /// The interpolated pixel at chart position `chart`; `None` outside the samples' convex hull.
    #[must_use]
    pub fn pixel(&self, chart: DVec2) -> Option<DVec2> {
        let mut weights = Vec::with_capacity(12);
        self.triangulation.natural_neighbor().get_weights(Point2::new(chart.x, chart.y), &mut weights);
        if weights.is_empty() {
            return None;
        }
        let pixel = weights.iter().map(|&(v, w)| w * self.triangulation.vertex(v).data().pixel).sum::<DVec2>();
        Some(pixel).filter(|p| p.is_finite())
    }

    /// The pixel of the sample nearest to `chart`.
    #[must_use]
    pub fn nearest_pixel(&self, chart: DVec2) -> Option<DVec2> {
        self.triangulation.nearest_neighbor(Point2::new(chart.x, chart.y)).map(|v| v.data().pixel)
    }

    /// Number of samples.
    #[must_use]
    pub fn len(&self) -> usize {
        self.triangulation.num_vertices()
    }

    /// Whether there are no samples.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// The field's edge in the chart: the polygon of the rim's samples in order of azimuth about the chart's
/// origin (each azimuth meets it once). Between two rim samples the true edge bulges past the polygon's
/// side by its sag, (side length)² × curvature / 8, a few 1e-5 of the radius for 256 azimuths; the edge
/// is widened by [`REACH_MARGIN`].
#[derive(Debug)]
struct FieldEdge {
    /// The rim's chart positions, by increasing azimuth in (−π, π].
    corners: Vec<DVec2>,
    /// Their azimuths.
    azimuths: Vec<f64>,
}

/// The widest gap in azimuth between neighbouring rim samples for which their polygon stands for the edge.
const EDGE_GAP: f64 = std::f64::consts::PI / 16.0;

impl FieldEdge {
    /// The polygon of `rim`; `None` for fewer than 16 finite points or a gap in azimuth wider than
    /// [`EDGE_GAP`].
    fn new(rim: &[DVec2]) -> Option<Self> {
        let mut corners: Vec<(f64, DVec2)> =
            rim.iter().filter(|c| c.is_finite() && c.length() > 0.0).map(|c| (c.y.atan2(c.x), *c)).collect();
        if corners.len() < 16 {
            return None;
        }
        corners.sort_by(|a, b| a.0.total_cmp(&b.0));
        let (first, last) = (corners[0].0, corners[corners.len() - 1].0);
        let widest = corners.windows(2).map(|w| w[1].0 - w[0].0).fold(first + std::f64::consts::TAU - last, f64::max);
        (widest <= EDGE_GAP).then(|| Self {
            azimuths: corners.iter().map(|c| c.0).collect(),
            corners: corners.into_iter().map(|c| c.1).collect(),
        })
    }

    /// Whether `chart` lies beyond the polygon by more than [`REACH_MARGIN`] of its radius there.
    fn beyond(&self, chart: DVec2) -> bool {
        let n = self.corners.len();
        let k = self.azimuths.partition_point(|&a| a <= chart.y.atan2(chart.x));
        let (a, b) = (self.corners[(k + n - 1) % n], self.corners[k % n]);
        // The polygon's side from a to b meets the ray from the origin through `chart` at chart · ρ/|chart|:
        // ρ = (a × b) / (û × (b − a)); outside when the chart's own cross product exceeds the side's.
        let side = b - a;
        chart.perp_dot(side) > a.perp_dot(b) * (1.0 + REACH_MARGIN)
    }
}

fn azimuth_bin(c: DVec2) -> usize {
    let turn = c.y.atan2(c.x) / std::f64::consts::TAU + 0.5;
    ((turn * REACH_BINS as f64) as usize).min(REACH_BINS - 1)
}

/// The farthest radius of the charts in each azimuth bin, widened to its neighbours (a bin without samples
/// takes the larger of its nearest filled bins on either side) and by [`REACH_MARGIN`].
fn reach_by_azimuth(charts: impl Iterator<Item = DVec2>) -> Vec<f64> {
    let mut far = vec![f64::NAN; REACH_BINS];
    for c in charts {
        let b = azimuth_bin(c);
        far[b] = if far[b].is_nan() { c.length() } else { far[b].max(c.length()) };
    }
    let filled = |b: usize, step: usize| {
        (1..REACH_BINS).map(|k| far[(b + k * step) % REACH_BINS]).find(|r| !r.is_nan()).unwrap_or(0.0)
    };
    let far: Vec<f64> = (0..REACH_BINS)
        .map(|b| if far[b].is_nan() { filled(b, 1).max(filled(b, REACH_BINS - 1)) } else { far[b] })
        .collect();
    (0..REACH_BINS)
        .map(|b| {
            let (l, r) = (far[(b + REACH_BINS - 1) % REACH_BINS], far[(b + 1) % REACH_BINS]);
            far[b].max(l).max(r) * (1.0 + REACH_MARGIN)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chart_is_azimuthal_equidistant() {
        assert_eq!(chart(DVec3::Z), DVec2::ZERO);
        let t = 1.2f64;
        let c = chart(DVec3::new(t.sin() * 0.6, t.sin() * 0.8, t.cos()));
        assert!((c - DVec2::new(0.6, 0.8) * t).length() < 1e-15);
    }

    #[test]
    fn pixels_per_radian_are_the_singular_values_of_the_map_on_the_sphere_of_directions() {
        // A direction 50° from the axis at azimuth 30°, and a pixel map with a shear: the chart's Jacobian by
        // central differences of `chart` through the map, against the singular values of the 3 × 2 Jacobian
        // of the unit direction itself (its Gram matrix's eigenvalues).
        let (theta, phi) = (50f64.to_radians(), 30f64.to_radians());
        let dir_of = |p: DVec2| {
            let (t, f) = (theta + 0.004 * p.x + 0.001 * p.y, phi + 0.002 * p.y);
            DVec3::new(t.sin() * f.cos(), t.sin() * f.sin(), t.cos())
        };
        let h = 1e-4;
        let d = |e: DVec2| (dir_of(e * h) - dir_of(-e * h)) / (2.0 * h);
        let jacobian = DMat2::from_cols(
            (chart(dir_of(DVec2::X * h)) - chart(dir_of(-DVec2::X * h))) / (2.0 * h),
            (chart(dir_of(DVec2::Y * h)) - chart(dir_of(-DVec2::Y * h))) / (2.0 * h),
        );
        let (least, most) = pixels_per_radian(chart(dir_of(DVec2::ZERO)), jacobian);
        let (dx, dy) = (d(DVec2::X), d(DVec2::Y));
        let (gxx, gxy, gyy) = (dx.dot(dx), dx.dot(dy), dy.dot(dy));
        let (mean, spread) = (0.5 * (gxx + gyy), (0.5 * (gxx - gyy)).hypot(gxy));
        let (large, small) = ((mean + spread).sqrt(), (mean - spread).sqrt());
        assert!((least * large - 1.0).abs() < 1e-7 && (most * small - 1.0).abs() < 1e-7, "{least} {most}");
        // Along the axis: the chart is the plane of directions.
        let (least, most) = pixels_per_radian(DVec2::ZERO, DMat2::from_diagonal(DVec2::new(0.5, 0.25)));
        assert!((least - 2.0).abs() < 1e-15 && (most - 4.0).abs() < 1e-15);
    }

    /// An elliptical field's rim in 256 azimuths: directions a little inside its edge are within reach and
    /// 0.2 % beyond it are not (the bins' reach alone keeps up to a neighbour's radius); a sample beyond the
    /// rim's polygon leaves the polygon out.
    #[test]
    fn the_rims_polygon_bounds_the_reach() {
        let edge = |t: f64| DVec2::new(1.4 * t.cos(), 0.9 * t.sin());
        let rim: Vec<DVec2> = (0..256).map(|k| edge(k as f64 / 256.0 * std::f64::consts::TAU)).collect();
        let inside = |c: DVec2| -> Vec<(DVec2, DVec2)> { (1..=20).map(|k| (c * (k as f64 / 20.0), c)).collect() };
        let samples: Vec<(DVec2, DVec2)> = rim.iter().flat_map(|c| inside(*c)).collect();
        let table = DirectionTable::new(samples.clone(), &rim).unwrap();
        let mut cut = 0;
        for k in 0..1000 {
            let e = edge(k as f64 * 0.006_283 + 0.001);
            assert!(table.within_reach(e * 0.9995), "{e}");
            cut += usize::from(table.reach[azimuth_bin(e)] >= e.length() * 1.002);
            assert!(!table.within_reach(e * 1.002), "{e}");
        }
        assert!(cut > 300, "{cut} directions the polygon refuses beyond the bins' reach");
        let mut beyond = samples;
        beyond.push((DVec2::new(1.6, 0.0), DVec2::ZERO));
        assert!(DirectionTable::new(beyond, &rim).unwrap().within_reach(DVec2::new(1.41, 0.01)));
    }

    #[test]
    fn interpolation_reproduces_a_linear_map_and_refuses_outside() {
        let samples = (0..400).map(|k| {
            let c = DVec2::new((k % 20) as f64 * 0.1, (k / 20) as f64 * 0.1);
            (c, DVec2::new(3.0 * c.x - c.y + 1.0, 2.0 * c.y))
        });
        let table = DirectionTable::new(samples, &[]).unwrap();
        let p = table.pixel(DVec2::new(0.53, 1.21)).unwrap();
        assert!((p - DVec2::new(3.0 * 0.53 - 1.21 + 1.0, 2.42)).length() < 1e-12, "{p}");
        assert!(table.pixel(DVec2::new(-0.5, 0.5)).is_none());
    }
}
