//! A shaped drop's predicted silhouette through a pinhole camera: the outline its surface casts (the last
//! pixel outward along each azimuth whose ray meets the drop), and the ellipse fitted to it. What
//! `shape::silhouette` measures against, and what a render's truth reports for a shaped drop.

use super::surface::ShapedDrop;
use crate::camera::Intrinsics;
use crate::detect::Ellipse;
use crate::optics::Ray;
use glam::{DVec2, DVec3};

/// The predicted silhouette of `drop` through `camera` (pinhole at the origin): `n` points, one per azimuth
/// about the centroid's image, each where the ray from that image outward leaves the drop's image for the
/// last time (half-pixel steps, finer for a drop under 5 px, inwards from beyond its bounding sphere, then
/// the grazing ray in that step (`grazing_edge`), or bisection to 10⁻⁶ px where it is not found). `None`
/// when the centroid is not in front of the camera or its ray misses the drop.
#[must_use]
pub fn silhouette_outline(camera: &Intrinsics, drop: &ShapedDrop, n: usize) -> Option<Vec<DVec2>> {
    outline_searched(camera, drop, n, Edge::Grazing).map(|(points, _)| points)
}

/// How [`outline_searched`] finds the edge in the step where the rays start to miss.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Edge {
    /// The grazing ray by Newton's method, confirmed by two ray tests ([`grazing_edge`]), else bisection.
    Grazing,
    /// Bisection alone (about 20 ray tests a point): the reference the grazing ray is held to.
    #[cfg_attr(not(test), allow(dead_code))]
    Bisection,
}

/// [`silhouette_outline`] with its edge search chosen, and how many rays that search tested
/// ([`ShapedDrop::meets`]; the steps inwards to the edge's step are not counted).
fn outline_searched(camera: &Intrinsics, drop: &ShapedDrop, n: usize, search: Edge) -> Option<(Vec<DVec2>, usize)> {
    let c = drop.center;
    let bound = drop.bounding_radius();
    if !(c.z > bound) {
        return None;
    }
    let centre = DVec2::new(camera.fx * c.x / c.z + camera.cx, camera.fy * c.y / c.z + camera.cy);
    let meets = |p: DVec2| drop.meets(&Ray { origin: DVec3::ZERO, dir: camera.ray_of_pixel(p) });
    if !meets(centre) {
        return None;
    }
    let bound_px = bound_image_px(camera, c, bound);
    // Half a pixel, or a tenth of the bounding sphere's image for a drop under 5 px (half-pixel steps
    // stepped over a drop under a pixel to the far side of the centre: outlines 0.5 px off, or none).
    let step = (0.1 * bound_px).min(0.5);
    let reach_px = bound_px * 1.05 + step;
    // The rays tested in the steps where the rays start to miss (the edge search).
    let tested = std::cell::Cell::new(0usize);
    // The last point's edge and grazing point: where the next one's search starts.
    let mut last: Option<(f64, f64)> = None;
    let mut point = |k: usize| {
        let phi = k as f64 / n as f64 * std::f64::consts::TAU;
        let dir = DVec2::new(phi.cos(), phi.sin());
        let mut out = reach_px;
        while out > step && !meets(centre + dir * (out - step)) {
            out -= step;
        }
        let bracket = ((out - step).max(0.0), out);
        let ray = Azimuth { camera, drop, centre, dir };
        let in_step = |rho: f64| {
            tested.set(tested.get() + 1);
            meets(centre + dir * rho)
        };
        let found = match search {
            Edge::Grazing => grazing_edge(&ray, bracket, last, &in_step),
            Edge::Bisection => None,
        };
        last = found;
        let edge = found.map_or_else(|| bisect_edge(bracket, &in_step), |(e, _)| e);
        centre + dir * edge
    };
    let points = (0..n).map(&mut point).collect();
    Some((points, tested.get()))
}

/// How far the grazing ray found by Newton's method must be checked on either side, px: it is used only
/// when the ray this much inside meets the drop and the one this much outside misses it, which puts the
/// edge [`bisect_edge`] would find (to 10⁻⁶ px, its midpoint within 5 × 10⁻⁷ px) within 7.5 × 10⁻⁷ px of it.
const CERTIFY_PX: f64 = 2.5e-7;

/// The edge in `(inside, outside)` (px from the centroid's image; the ray at `inside` meets the drop, the one
/// at `outside` misses it) by bisection on `meets` to 10⁻⁶ px: the midpoint of the last bracket.
fn bisect_edge((mut inside, mut outside): (f64, f64), meets: &dyn Fn(f64) -> bool) -> f64 {
    while outside - inside > 1e-6 {
        let m = 0.5 * (inside + outside);
        if meets(m) {
            inside = m;
        } else {
            outside = m;
        }
    }
    0.5 * (inside + outside)
}

/// The edge in `bracket` as the grazing ray: the root ρ of the ray's depth D(ρ) (the least F along the ray
/// at ρ px from the centroid's image, [`Azimuth::depth`]) by Newton's method kept in the bracket, with
/// dD/dρ = ∇F · t ∂d/∂ρ at the ray's deepest point t d (the envelope theorem: the deepest point is
/// stationary along the ray). Started from the last point's edge and grazing point `last` when there is
/// one. Returns the edge and the grazing point's ray parameter (mm), or `None` when Newton's method does
/// not settle or `meets` does not confirm the edge within [`CERTIFY_PX`] (then the caller bisects).
fn grazing_edge(
    ray: &Azimuth<'_>,
    (mut lo, mut hi): (f64, f64),
    last: Option<(f64, f64)>,
    meets: &dyn Fn(f64) -> bool,
) -> Option<(f64, f64)> {
    let (bracket_lo, bracket_hi) = (lo, hi);
    let mut rho = last.map(|(e, _)| e).filter(|e| *e > lo && *e < hi).unwrap_or(0.5 * (lo + hi));
    let mut warm = last.map(|(_, t)| t);
    for _ in 0..60 {
        let next = match ray.depth(rho, warm) {
            Some((f, t, slope)) => {
                warm = Some(t);
                if f <= 0.0 {
                    lo = rho;
                } else {
                    hi = rho;
                }
                let newton = rho - f / slope;
                if newton > lo && newton < hi {
                    // Quadratic convergence: a step of 10⁻⁸ px leaves the next one ~10⁻¹⁶ px.
                    if (newton - rho).abs() <= 1e-8 {
                        let edge = newton;
                        let confirmed = edge - CERTIFY_PX >= bracket_lo
                            && edge + CERTIFY_PX <= bracket_hi
                            && meets(edge - CERTIFY_PX)
                            && !meets(edge + CERTIFY_PX);
                        return confirmed.then_some((edge, t));
                    }
                    newton
                } else {
                    0.5 * (lo + hi)
                }
            }
            None => {
                hi = rho;
                warm = None;
                0.5 * (lo + hi)
            }
        };
        if !(hi - lo > 1e-12 * hi.max(1.0)) {
            return None;
        }
        rho = next;
    }
    None
}

/// The rays from the centroid's image along one azimuth.
struct Azimuth<'a> {
    camera: &'a Intrinsics,
    drop: &'a ShapedDrop,
    /// The centroid's image, px.
    centre: DVec2,
    /// The azimuth's unit direction in the image.
    dir: DVec2,
}

impl Azimuth<'_> {
    /// The unit direction of the ray ρ px out.
    fn ray(&self, rho: f64) -> DVec3 {
        self.camera.ray_of_pixel(self.centre + self.dir * rho)
    }

    /// The ray ρ px out at its deepest point in the drop (or where it passes closest outside, in F): the
    /// least F along its chord of the bounding sphere, the ray parameter t there (mm), and dF/dρ there
    /// (per px, the point held at t). The deepest point is found from `warm` (the last one's t) by the secant
    /// method on F's slope along the ray, else among the slope's − to + changes on the chord sampled in
    /// 24 intervals. `None` when the ray misses the bounding sphere.
    fn depth(&self, rho: f64, warm: Option<f64>) -> Option<(f64, f64, f64)> {
        let d = self.ray(rho);
        let s = self.drop.star_center();
        let bound = self.drop.radius * self.drop.profile.bound;
        let tc = s.dot(d);
        let miss2 = (s - tc * d).length_squared();
        if !(miss2 < bound * bound) {
            return None;
        }
        let half = (bound * bound - miss2).sqrt();
        let chord = (tc - half, tc + half);
        let slope = |t: f64| self.drop.field_at(d * t).1.dot(d);
        let t = warm
            .and_then(|w| stationary_from(&slope, w, chord, self.drop.radius))
            .or_else(|| deepest_sampled(&|t| self.drop.field_at(d * t).0, &slope, chord))?;
        let (f, grad) = self.drop.field_at(d * t);
        let h = 1e-3;
        let dd = (self.ray(rho + h) - self.ray(rho - h)) / (2.0 * h);
        Some((f, t, grad.dot(dd) * t))
    }
}

/// A zero of `slope` near `from` in `chord` by the secant method (steps down to 10⁻⁷ of `scale`, mm), if it
/// settles there.
fn stationary_from(slope: &dyn Fn(f64) -> f64, from: f64, (t0, t1): (f64, f64), scale: f64) -> Option<f64> {
    let (mut a, mut b) = (from, from + 1e-4 * scale);
    let (mut sa, mut sb) = (slope(a), slope(b));
    for _ in 0..30 {
        let next = b - sb * (b - a) / (sb - sa);
        if !(next > t0 && next < t1) {
            return None;
        }
        // F is stationary there: an error δt in t is one of order δt² in F.
        if (next - b).abs() <= 1e-7 * scale {
            return Some(next);
        }
        (a, sa) = (b, sb);
        (b, sb) = (next, slope(next));
    }
    None
}

/// The deepest of F's minima along `chord` (its slope − then + between samples of 24 intervals, each found by
/// the Illinois method on the slope), or the lower end when there is none.
fn deepest_sampled(f: &dyn Fn(f64) -> f64, slope: &dyn Fn(f64) -> f64, (t0, t1): (f64, f64)) -> Option<f64> {
    const INTERVALS: usize = 24;
    let at = |k: usize| t0 + (t1 - t0) * k as f64 / INTERVALS as f64;
    let mut best = if f(t0) <= f(t1) { t0 } else { t1 };
    let mut best_f = f(best);
    let mut a = (t0, slope(t0));
    for k in 1..=INTERVALS {
        let b = (at(k), slope(at(k)));
        if a.1 < 0.0 && b.1 >= 0.0 {
            let t = slope_zero(slope, a, b);
            let ft = f(t);
            if ft < best_f {
                (best, best_f) = (t, ft);
            }
        }
        a = b;
    }
    best_f.is_finite().then_some(best)
}

/// The zero of `slope` in [a, b] (negative at a, not at b) by the Illinois method, to the last bits.
fn slope_zero(slope: &dyn Fn(f64) -> f64, (mut a, mut sa): (f64, f64), (mut b, mut sb): (f64, f64)) -> f64 {
    let mut kept = 0i8;
    for _ in 0..100 {
        let mut m = a + (b - a) * (sa / (sa - sb));
        if !(m > a && m < b) {
            m = 0.5 * (a + b);
            if !(m > a && m < b) {
                break;
            }
        }
        let sm = slope(m);
        if sm < 0.0 {
            (a, sa) = (m, sm);
            if kept == -1 {
                sb *= 0.5;
            }
            kept = -1;
        } else {
            (b, sb) = (m, sm);
            if kept == 1 {
                sa *= 0.5;
            }
            kept = 1;
        }
        if b - a <= 1e-12 * b.abs().max(1.0) {
            break;
        }
    }
    0.5 * (a + b)
}

/// How far the image of the sphere of radius `bound` about `c` (in front of the camera) reaches from the
/// image of `c`, px: at most f (tan(θ + α) − tan θ), θ the angle of `c` from the optical axis and α the
/// sphere's angular radius (radially; across, f tan α / cos θ is less).
fn bound_image_px(camera: &Intrinsics, c: DVec3, bound: f64) -> f64 {
    let theta = (c.x.hypot(c.y)).atan2(c.z);
    let alpha = (bound / c.length()).asin();
    camera.fx.max(camera.fy) * ((theta + alpha).tan() - theta.tan())
}

/// The ellipse fitted to the predicted silhouette (`silhouette_outline`, 128 points): the outline a shaped
/// drop's truth reports.
#[must_use]
pub fn silhouette_ellipse(camera: &Intrinsics, drop: &ShapedDrop) -> Option<Ellipse> {
    let points = silhouette_outline(camera, drop, 128)?;
    let centre = points.iter().copied().sum::<DVec2>() / points.len() as f64;
    let r = points.iter().map(|p| (*p - centre).length()).sum::<f64>() / points.len() as f64;
    Ellipse::circle(centre, r).fitted_to(&points, &vec![1.0; points.len()])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shape::Shape;
    use std::sync::Arc;

    /// The grazing ray gives the outline bisection gives, within 10⁻⁶ px, with at most 2.5 ray tests a point
    /// in the step where the rays start to miss (two confirm it; bisection took 15 to 20): raindrops of 0.8
    /// and 40 px, off the axis, and a tilted spheroid.
    #[test]
    fn the_grazing_ray_is_the_bisected_edge_with_two_ray_tests_a_point() {
        let raindrop = Arc::new(Shape::Raindrop { diameter_mm: Some(5.0) }.profile(2.5).unwrap());
        let spheroid = Arc::new(Shape::Spheroid { q: 0.6 }.profile(2.0).unwrap());
        let tilted = DVec3::new(0.3, -1.0, 0.2).normalize();
        let camera = Intrinsics { fx: 900.0, fy: 900.0, cx: 319.5, cy: 239.5 };
        let drops = [
            ShapedDrop {
                profile: raindrop.clone(),
                center: DVec3::new(-900.0, 700.0, 2800.0),
                axis: -DVec3::Y,
                radius: 2.5,
            },
            ShapedDrop { profile: raindrop, center: DVec3::new(30.0, -20.0, 56.0), axis: -DVec3::Y, radius: 2.5 },
            ShapedDrop { profile: spheroid, center: DVec3::new(10.0, 5.0, 120.0), axis: tilted, radius: 2.0 },
        ];
        for drop in &drops {
            let (bisected, slow) = outline_searched(&camera, drop, 180, Edge::Bisection).unwrap();
            let (grazing, fast) = outline_searched(&camera, drop, 180, Edge::Grazing).unwrap();
            let apart = bisected.iter().zip(&grazing).map(|(a, b)| (*a - *b).length()).fold(0.0, f64::max);
            let size = (bisected[0] - bisected[90]).length();
            assert!(apart < 1e-6, "{} at {} ({size:.2} px across): {apart:e} px apart", drop.profile.name, drop.center);
            assert!(fast <= 450 && slow >= 15 * 180, "{}: {fast} ray tests against {slow}", drop.profile.name);
        }
    }

    /// Every shaped drop of `examples/scenes/rain.toml` in view, its outlines of 128 and 360 points (the
    /// truth's ellipse and place circle) by the grazing ray against bisection: the largest distance between
    /// them, the ray tests and the CPU time of each (`cargo test --release --lib outline::tests::rain --
    /// --ignored --nocapture`).
    #[test]
    #[ignore = "a measurement: every drop of rain.toml, about a minute"]
    fn rain_toml_outlines_by_the_grazing_ray_against_bisection() {
        let scene = crate::scene::load_scene(std::path::Path::new("examples/scenes/rain.toml")).unwrap();
        let config = crate::render::RenderConfig {
            exposure_s: scene.exposure_s,
            lens: scene.lens,
            ..crate::render::RenderConfig::new(scene.camera, scene.width, scene.height)
        };
        let shaped: Vec<ShapedDrop> = scene
            .drops
            .iter()
            .filter(|d| crate::render::tiles::touches_image(&config, &d.drop))
            .filter_map(|d| d.drop.shaped_at(0.0))
            .collect();
        let mut worst = (0.0f64, 0usize);
        let (mut rays, mut cpu) = ([0usize; 2], [0.0f64; 2]);
        let clock = || crate::accuracy::cpu_time::thread_cpu_seconds().unwrap_or(f64::NAN);
        for (k, drop) in shaped.iter().enumerate() {
            for n in [128, 360] {
                let mut run = |search: Edge, i: usize| {
                    let start = clock();
                    let found = outline_searched(&scene.camera, drop, n, search);
                    cpu[i] += clock() - start;
                    found.map(|(points, tested)| {
                        rays[i] += tested;
                        points
                    })
                };
                let (bisected, grazing) = (run(Edge::Bisection, 0), run(Edge::Grazing, 1));
                assert_eq!(bisected.is_some(), grazing.is_some(), "drop {k}");
                for (a, b) in bisected.iter().flatten().zip(grazing.iter().flatten()) {
                    if (*a - *b).length() > worst.0 {
                        worst = ((*a - *b).length(), k);
                    }
                }
            }
        }
        println!(
            "{} shaped drops in view: outlines {:e} px apart at most (drop {}); bisection {} ray tests in the edge's \
             step, {:.2} s of CPU; grazing ray {}, {:.2} s",
            shaped.len(),
            worst.0,
            worst.1,
            rays[0],
            cpu[0],
            rays[1],
            cpu[1]
        );
        assert!(worst.0 < 1e-6);
    }

    /// A raindrop a fifth of a pixel across casts the outline of the same drop through a lens 100× longer,
    /// scaled (half-pixel steps stepped over it to the far side of its centre).
    #[test]
    fn a_drop_under_a_pixel_casts_the_outline_of_a_longer_lens_scaled() {
        let profile = Arc::new(Shape::Raindrop { diameter_mm: Some(3.0) }.profile(1.5).unwrap());
        let drop = ShapedDrop { profile, center: DVec3::new(-200.0, 150.0, 2500.0), axis: -DVec3::Y, radius: 1.5 };
        let pp = DVec2::new(160.0, 90.0);
        let outline = |f: f64| silhouette_outline(&Intrinsics { fx: f, fy: f, cx: pp.x, cy: pp.y }, &drop, 90).unwrap();
        let (small, large) = (outline(300.0), outline(30000.0));
        let size = (small[0] - small[45]).length();
        assert!(size < 0.4, "{size} px across");
        for (k, (s, l)) in small.iter().zip(&large).enumerate() {
            let d = ((*s - pp) * 100.0 - (*l - pp)).length();
            assert!(d < 2e-4, "point {k}: {s} at f = 300 px, {l} at f = 30000 px, {d} px apart scaled");
        }
    }
}
