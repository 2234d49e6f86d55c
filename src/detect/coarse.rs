//! From a rough circle to the drop's rim within about a pixel: the strongest radial edges along rays from
//! the rough centre (and each ray's outermost clear edge, for a rim fainter than a ring inside it), and the
//! circle (or, when the camera is known, the predicted silhouette ellipse moved and scaled) that the most
//! rays agree on (RANSAC), then ellipses fitted to the nearest edges with a shrinking tolerance.
//!
//! The search reaches ±(`MAX_OFFSET` · r + 3) px around the rough circle in centre and radius, so a circle
//! clicked 10 % off still finds its rim; a busy background costs only votes that do not line up.

use super::ellipse::Ellipse;
use crate::image_buf::LinearImage;
use crate::render::random::Rng;
use glam::{DMat2, DVec2};
use std::f64::consts::TAU;

/// How far the rim may be from the rough circle, as a share of its radius (centre and radius each).
pub const MAX_OFFSET: f64 = 0.12;

/// Edge candidates kept per ray.
const PEAKS_PER_RAY: usize = 3;
/// RANSAC hypotheses.
const HYPOTHESES: usize = 400;

/// An edge candidate: the ray it lies on and its position in the shape frame.
#[derive(Clone, Copy, Debug)]
struct Candidate {
    ray: usize,
    point: DVec2,
}

/// The outermost peak of a ray is kept when at least this share of the median ray's strongest peak: a rim
/// that barely differs from the background (the grazing reflection continues it, docs/PHYSICS.md section 7)
/// can be several times weaker than a bright ring of reflected sky just inside it.
const OUTERMOST_FLOOR: f64 = 0.08;

/// RANSAC hypotheses with at least this share of the best one's rays tie with it, and the largest of them
/// is the rim. On the bundled sample from 383.6,215 r 152 a circle on the reflected-sky ring (up to 9.6 px
/// inside the faint lower right rim) had 310 rays, circles on the rim 302–307; on the 36° off-axis drop
/// (tests/off_axis_refine.rs, 79 rays) nearly every circle within a few px had 68–78 rays, and 0.6 picked
/// one 5 px too large. Coarse rim's worst error over eight starts 5 % off, px (`examples/coarse_lab`,
/// session 12, not kept): no tie → 0.95: sample 4.56 → 0.34, stereo.toml's right drop 4.53 → 0.26; the
/// off-axis drop, the left stereo drop, sunny.toml's centre drop and the sample at 160 × 120 unchanged
/// (0.70, 0.39, 1.31, 1.23), the sample at 320 × 240 2.12 → 0.96; 0.98 left the right stereo drop at
/// 4.53. Only refine's [`locate_outermost`] uses it: in `detect` (drops of 3–30 px) it raised the medians of
/// `examples/detect_errors` on seeds 23 and 3 from 0.128 / 0.082 to 0.142 / 0.099 px (also requiring a tie
/// to reach outside the best by more than the tolerance: seed 7 0.137 → 0.183).
const TIE_SHARE: f64 = 0.95;

/// The affine frame in which `shape` is a circle of radius r̄ = √(ab) about the origin.
struct ShapeFrame {
    center: DVec2,
    /// x_frame = to_frame · (x − centre).
    to_frame: DMat2,
    from_frame: DMat2,
    radius: f64,
}

impl ShapeFrame {
    fn new(shape: &Ellipse) -> Self {
        let (a, b, angle) = shape.axes();
        let radius = (a * b).sqrt();
        let rot = DMat2::from_angle(angle);
        let scale = DMat2::from_diagonal(DVec2::new(radius / a, radius / b));
        let to_frame = rot * scale * rot.transpose();
        Self { center: shape.center, to_frame, from_frame: to_frame.inverse(), radius }
    }

    fn to_image(&self, p: DVec2) -> DVec2 {
        self.center + self.from_frame * p
    }

    /// The image ellipse of the frame circle of centre `c` and radius `r`.
    fn ellipse_of(&self, c: DVec2, r: f64) -> Ellipse {
        let m = self.to_frame.transpose() * self.to_frame / (r * r);
        Ellipse { center: self.to_image(c), shape: m }
    }
}

/// The rim near `shape` (the rough circle, or the silhouette ellipse it predicts), within about a pixel;
/// `None` when no closed rim lines up.
#[must_use]
pub fn locate(image: &LinearImage, shape: &Ellipse) -> Option<Ellipse> {
    locate_with(image, shape, false)
}

/// [`locate`], taking the largest of the RANSAC circles that tie with the best ([`TIE_SHARE`]): the rim
/// where a ring inside it outvotes it by a few rays (refine's coarse stage).
#[must_use]
pub fn locate_outermost(image: &LinearImage, shape: &Ellipse) -> Option<Ellipse> {
    locate_with(image, shape, true)
}

fn locate_with(image: &LinearImage, shape: &Ellipse, outermost: bool) -> Option<Ellipse> {
    let frame = ShapeFrame::new(shape);
    let r0 = frame.radius;
    let rays = ((TAU * r0 / 3.0).round() as usize).clamp(24, 360);
    let reach = MAX_OFFSET * 2.0 * r0 + 3.0;
    let candidates = radial_peaks(image, &frame, rays, (r0 - reach).max(1.0), r0 + reach);
    let (c, r) = ransac_circle(&candidates, rays, r0, outermost)?;
    let mut ellipse = frame.ellipse_of(c, r);
    // Shrinking tolerance: the nearest edge of each ray to the current ellipse, then a fit to them.
    let image_points: Vec<(usize, DVec2)> = candidates.iter().map(|c| (c.ray, frame.to_image(c.point))).collect();
    for tol in [0.06 * r0 + 1.5, 0.03 * r0 + 1.5, 2.0, 1.5] {
        let chosen = nearest_per_ray(&image_points, rays, &ellipse, tol);
        if chosen.len() < 8 {
            return None;
        }
        ellipse = ellipse.fitted_to(&chosen, &vec![1.0; chosen.len()])?;
    }
    Some(ellipse)
}

/// Per ray, the candidate nearest to `ellipse` if within `tol` px.
fn nearest_per_ray(points: &[(usize, DVec2)], rays: usize, ellipse: &Ellipse, tol: f64) -> Vec<DVec2> {
    let mut best: Vec<Option<(f64, DVec2)>> = vec![None; rays];
    for &(ray, p) in points {
        let d = ellipse.signed_distance(p).abs();
        if d <= tol && best[ray].is_none_or(|(bd, _)| d < bd) {
            best[ray] = Some((d, p));
        }
    }
    best.into_iter().flatten().map(|(_, p)| p).collect()
}

/// The strongest local maxima of the radial derivative along `rays` rays of the shape frame, between
/// radii `lo` and `hi` (frame px), and the outermost one above [`OUTERMOST_FLOOR`].
fn radial_peaks(image: &LinearImage, frame: &ShapeFrame, rays: usize, lo: f64, hi: f64) -> Vec<Candidate> {
    let step = 0.5;
    let (c, m) = (frame.center, frame.from_frame);
    // The samples lie within hi·‖from_frame‖ (Frobenius, an upper bound) of the centre; the blur reads 2 px
    // farther.
    let reach = hi * (m.x_axis.length_squared() + m.y_axis.length_squared()).sqrt() + 3.0;
    let patch = RootPatch::new(image, (c - DVec2::splat(reach), c + DVec2::splat(reach)));
    let per_ray: Vec<Vec<(f64, usize)>> = (0..rays)
        .map(|ray| {
            let dir = DVec2::from_angle(TAU * ray as f64 / rays as f64);
            ray_peaks(&patch, frame, dir, (lo, hi, step))
        })
        .collect();
    let tops = per_ray.iter().filter_map(|p| p.first().map(|t| t.0));
    let floor = OUTERMOST_FLOOR * crate::numeric::median(tops).unwrap_or(0.0);
    let mut out = Vec::new();
    for (ray, peaks) in per_ray.iter().enumerate() {
        let dir = DVec2::from_angle(TAU * ray as f64 / rays as f64);
        let top = peaks.first().map_or(0.0, |p| p.0);
        let mut kept: Vec<usize> =
            peaks.iter().take(PEAKS_PER_RAY).filter(|(v, _)| *v > 0.2 * top && *v > 0.0).map(|p| p.1).collect();
        if let Some(&(_, i)) = peaks.iter().filter(|(v, _)| *v >= floor && *v > 0.0).max_by_key(|p| p.1) {
            kept.push(i);
        }
        kept.sort_unstable();
        kept.dedup();
        out.extend(kept.iter().map(|&i| Candidate { ray, point: dir * (lo + step * i as f64) }));
    }
    out
}

/// The local maxima (strength, sample index) of the radial derivative along `dir`, strongest first.
fn ray_peaks(image: &RootPatch, frame: &ShapeFrame, dir: DVec2, (lo, hi, step): (f64, f64, f64)) -> Vec<(f64, usize)> {
    let n = ((hi - lo) / step).ceil() as usize + 1;
    let samples: Vec<Option<[f64; 3]>> =
        (0..n).map(|i| smoothed_at(image, frame.to_image(dir * (lo + step * i as f64)))).collect();
    let strength = |i: usize| -> Option<f64> {
        let (a, b) = (samples.get(i.wrapping_sub(1))?.as_ref()?, samples.get(i + 1)?.as_ref()?);
        Some((0..3).map(|c| (b[c] - a[c]).abs()).sum())
    };
    let s: Vec<Option<f64>> = (0..n).map(strength).collect();
    let mut peaks: Vec<(f64, usize)> = Vec::new();
    for i in 1..n.saturating_sub(1) {
        if let (Some(a), Some(b), Some(c)) = (s[i - 1], s[i], s[i + 1]) {
            if b > a && b >= c {
                peaks.push((b, i));
            }
        }
    }
    peaks.sort_by(|a, b| b.0.total_cmp(&a.0));
    peaks
}

/// The √ of each colour channel (negative values as 0) of the pixels of a box of the photo, each computed
/// once; invalid pixels (alpha < 1) are marked NaN.
struct RootPatch {
    x0: i64,
    y0: i64,
    width: usize,
    height: usize,
    roots: Vec<[f64; 3]>,
}

impl RootPatch {
    /// The pixels of `image` in the box (`lo`, `hi`), clipped to the photo.
    fn new(image: &LinearImage, (lo, hi): (DVec2, DVec2)) -> Self {
        let clip = |v: f64, n: u32| v.clamp(0.0, f64::from(n)) as i64;
        let (x0, y0) = (clip(lo.x.floor(), image.width), clip(lo.y.floor(), image.height));
        let (x1, y1) = (clip(hi.x.ceil() + 1.0, image.width), clip(hi.y.ceil() + 1.0, image.height));
        let (width, height) = ((x1 - x0).max(0) as usize, (y1 - y0).max(0) as usize);
        let mut roots = Vec::with_capacity(width * height);
        for y in y0..y0 + height as i64 {
            for x in x0..x0 + width as i64 {
                let px = image.get(x as u32, y as u32);
                let root = |v: f32| f64::from(v).max(0.0).sqrt();
                roots.push(if px[3] >= 0.999 { [root(px[0]), root(px[1]), root(px[2])] } else { [f64::NAN; 3] });
            }
        }
        Self { x0, y0, width, height, roots }
    }

    /// The roots of pixel (x, y); `None` outside the box or for an invalid pixel.
    fn get(&self, x: i64, y: i64) -> Option<&[f64; 3]> {
        let (dx, dy) = (x - self.x0, y - self.y0);
        if dx < 0 || dy < 0 || dx as usize >= self.width || dy as usize >= self.height {
            return None;
        }
        Some(&self.roots[dy as usize * self.width + dx as usize]).filter(|r| !r[0].is_nan())
    }
}

/// The √-compressed colour at `p`, bilinear over a 3 × 3 binomial blur (one 4 × 4 separable kernel: each
/// pixel read once); `None` outside the photo or on invalid pixels.
fn smoothed_at(patch: &RootPatch, p: DVec2) -> Option<[f64; 3]> {
    let (x0, y0) = (p.x.floor(), p.y.floor());
    let (fx, fy) = (p.x - x0, p.y - y0);
    if !(x0.abs() < 1e9 && y0.abs() < 1e9) {
        return None;
    }
    let taps = |f: f64| [0.25 * (1.0 - f), 0.5 - 0.25 * f, 0.25 + 0.25 * f, 0.25 * f];
    let (wx, wy) = (taps(fx), taps(fy));
    let (x0, y0) = (x0 as i64 - 1, y0 as i64 - 1);
    let mut out = [0.0; 3];
    for (ky, wy) in wy.iter().enumerate() {
        for (kx, wx) in wx.iter().enumerate() {
            let root = patch.get(x0 + kx as i64, y0 + ky as i64)?;
            let w = wy * wx;
            for c in 0..3 {
                out[c] += w * root[c];
            }
        }
    }
    out.iter().all(|v| v.is_finite()).then_some(out)
}

/// The circle (frame coordinates) through the most rays' candidates, centre and radius within the search
/// reach of the rough circle (centre 0, radius `r0`); with `outermost` the largest of those that tie with it.
fn ransac_circle(candidates: &[Candidate], rays: usize, r0: f64, outermost: bool) -> Option<(DVec2, f64)> {
    if candidates.len() < 3 {
        return None;
    }
    let reach = MAX_OFFSET * r0 + 2.0;
    let tol = 1.0 + 0.02 * r0;
    let mut rng = Rng::new(0x5eed_d509);
    let mut best: Option<(usize, DVec2, f64)> = None;
    let mut tried: Vec<(usize, DVec2, f64)> = Vec::new();
    let pick = |rng: &mut Rng| candidates[(rng.next_f64() * candidates.len() as f64) as usize % candidates.len()];
    for _ in 0..HYPOTHESES {
        let (a, b, c) = (pick(&mut rng), pick(&mut rng), pick(&mut rng));
        let min_gap = (rays / 8).max(1);
        let gap = |i: usize, j: usize| {
            let d = i.abs_diff(j);
            d.min(rays - d)
        };
        if gap(a.ray, b.ray) < min_gap || gap(b.ray, c.ray) < min_gap || gap(a.ray, c.ray) < min_gap {
            continue;
        }
        let Some((centre, r)) = circle_through(a.point, b.point, c.point) else { continue };
        if centre.length() > reach || (r - r0).abs() > reach {
            continue;
        }
        let count = hits(candidates, centre, r, tol);
        tried.push((count, centre, r));
        if best.is_none_or(|(n, _, _)| count > n) {
            best = Some((count, centre, r));
        }
    }
    let (count, centre, r) = best?;
    if count < (rays / 4).max(6) {
        return None;
    }
    // The silhouette is the outermost closed edge: the rim's own reflection makes a ring a few px inside it
    // that can outvote it, over the whole rim or only where the rim is faint (then the ring's circle is
    // smaller and off centre). With `outermost`, of the hypotheses that tie with the best ([`TIE_SHARE`])
    // take the largest; then the largest radius about its centre that most rays still agree on.
    let (_, centre, r) = tried
        .into_iter()
        .filter(|h| outermost && h.0 as f64 >= TIE_SHARE * count as f64)
        .fold((count, centre, r), |a, h| if h.2 > a.2 { h } else { a });
    let count_at = |radius: f64| hits(candidates, centre, radius, tol);
    let outer = (1..=((0.06 * r0 + 3.0) / 0.5) as usize)
        .map(|k| r + 0.5 * k as f64)
        .filter(|&radius| count_at(radius) * 5 >= count * 3)
        .fold(r, f64::max);
    Some((centre, outer))
}

/// How many rays have a candidate within `tol` of the circle (`centre`, `r`) (the candidates come ray by
/// ray, in order).
fn hits(candidates: &[Candidate], centre: DVec2, r: f64, tol: f64) -> usize {
    let (inner, outer) = ((r - tol).max(0.0).powi(2), (r + tol).powi(2));
    let mut last = None;
    let mut count = 0;
    for cand in candidates {
        let d = (cand.point - centre).length_squared();
        if d >= inner && d <= outer && last != Some(cand.ray) {
            last = Some(cand.ray);
            count += 1;
        }
    }
    count
}

/// The circle through three points; `None` when they are collinear.
fn circle_through(a: DVec2, b: DVec2, c: DVec2) -> Option<(DVec2, f64)> {
    let (ab, ac) = (b - a, c - a);
    let d = 2.0 * ab.perp_dot(ac);
    if d.abs() < 1e-12 {
        return None;
    }
    let (ab2, ac2) = (ab.length_squared(), ac.length_squared());
    let centre = a + DVec2::new(ac.y * ab2 - ab.y * ac2, ab.x * ac2 - ac.x * ab2) / d;
    Some((centre, (a - centre).length()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_circle_through_three_points_passes_through_them() {
        let (c, r) = circle_through(DVec2::new(5.0, 0.0), DVec2::new(0.0, 5.0), DVec2::new(-5.0, 0.0)).unwrap();
        assert!(c.length() < 1e-12 && (r - 5.0).abs() < 1e-12);
        assert!(circle_through(DVec2::ZERO, DVec2::X, DVec2::X * 2.0).is_none());
    }

    #[test]
    fn the_shape_frame_maps_its_ellipse_to_a_circle() {
        let e = Ellipse::from_axes(DVec2::new(40.0, 30.0), 20.0, 15.0, 0.3);
        let frame = ShapeFrame::new(&e);
        let back = frame.ellipse_of(DVec2::ZERO, frame.radius);
        assert!(back.distance_to(&e) < 1e-9);
    }
}
