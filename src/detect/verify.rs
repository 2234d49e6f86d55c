//! Whether a circle is a drop, before any refinement: a drop's interior is a small upside-down wide-angle
//! image of the scene around it. The ray through a drop at impact parameter s (the pixel s·r from its
//! centre along u) leaves it turned by D0(s) = 2(i − q) towards the axis (`optics::deflection`), so it sees
//! the scene in the direction of the drop's line of sight turned by D0(s) towards −u; that scene is, for a
//! background much farther than the drop is large, what the photo shows there. The score is the correlation
//! of the drop's pixels with those photo pixels, read at the pyramid level that matches the drop's
//! magnification. A false circle (a window, a wheel, the corner of a building) shows no such image.

use super::candidates::{grey, half, Grey};
use crate::camera::Intrinsics;
use crate::image_buf::LinearImage;
use crate::numeric::{bilinear, split_floor};
use crate::optics::deflection_refraction;
use glam::DVec2;

/// Impact parameters sampled (the rim, s > 0.7, is compressed and holds the Fresnel reflection).
const IMPACTS: [f64; 6] = [0.15, 0.25, 0.35, 0.45, 0.55, 0.65];
/// Radii of the ring outside the rim [`Verifier::interior_structure`] compares the interior with, in radii
/// (beyond the blur and the coarse circle's error).
const OUTSIDE: [f64; 2] = [1.2, 1.35];
/// Directions sampled about the centre.
const DIRECTIONS: usize = 32;
/// Fewest sample pairs with both ends in the photo for a correlation.
const MIN_PAIRS: usize = 48;
/// Scene samples flatter than this standard deviation (√ luminance) say nothing.
const MIN_SCENE_SPREAD: f64 = 0.01;
/// The photo as a pyramid of √ luminance (level k is 2^k times coarser), and the camera the scene is checked
/// through.
pub struct Verifier {
    levels: Vec<Grey>,
    camera: Option<Intrinsics>,
    /// When the camera was estimated, not given: the cameras of the search, through which a drop that its
    /// scene does not confirm may show its own ([`Self::drop_correlation`]).
    searched: Vec<Intrinsics>,
    ior: f64,
    /// Each impact parameter's turn D0(s) towards the axis, as (cos, sin).
    turns: [(f64, f64); IMPACTS.len()],
}

impl Verifier {
    /// The pyramid of `image` and the camera the scenes are checked through; with `None` no scene can be
    /// checked ([`Self::scene_correlation`] is always `None`) until [`Self::set_camera`] gives one
    /// ([`super::scene_camera`] estimates it from the drops' scenes).
    #[must_use]
    pub fn new(image: &LinearImage, camera: Option<Intrinsics>, ior: f64) -> Self {
        let mut levels = vec![grey(image)];
        while let Some(last) = levels.last().filter(|l| l.width() >= 8 && l.height() >= 8) {
            let next = half(last);
            levels.push(next);
        }
        let turns = IMPACTS.map(|s| {
            let d = deflection_refraction(s, ior);
            (d.cos(), d.sin())
        });
        Self { levels, camera, searched: Vec::new(), ior, turns }
    }

    /// The camera the scenes are checked through, if any.
    #[must_use]
    pub fn camera(&self) -> Option<&Intrinsics> {
        self.camera.as_ref()
    }

    /// Checks the scenes through `camera` from now on (`None`: checks none).
    pub fn set_camera(&mut self, camera: Option<Intrinsics>) {
        self.camera = camera;
        self.searched.clear();
    }

    /// Checks the scenes through `camera`, estimated from the photo among the cameras `searched` (focal
    /// lengths in increasing order, a constant factor apart), from now on ([`Self::drop_correlation`]).
    pub fn set_estimated_camera(&mut self, camera: Intrinsics, searched: Vec<Intrinsics>) {
        self.camera = Some(camera);
        self.searched = searched;
    }

    /// The correlation that judges whether the circle is a drop: its [`Self::scene_correlation`], or, when the
    /// camera was estimated ([`Self::set_estimated_camera`]) and that is below `confirmed`, the circle's own
    /// peak among the cameras searched when it is a drop's ([`specific_peak`]). An estimated camera is the one
    /// most candidates agree on, and in a photo of one drop those are background blobs of 4–9 px whose
    /// interiors correlate with their surroundings through a wide range of cameras: a 40 px drop at the left
    /// border of a 60° lens, no camera given, correlated 0.55 through the 97° they agreed on, 0.96 at 64° (its
    /// peak 0.31 above the cameras a factor 1.56 either side; the blobs' 0.01–0.04).
    #[must_use]
    pub fn drop_correlation(&self, center: DVec2, radius_px: f64, confirmed: f64) -> Option<f64> {
        let q = self.scene_correlation(center, radius_px);
        if self.searched.is_empty() || q.is_none_or(|q| q >= confirmed) {
            return q;
        }
        specific_peak(&self.correlations(&self.searched, center, radius_px)).or(q)
    }

    /// The correlation in [−1, 1] of the circle's interior with the scene its rays see through the camera;
    /// `None` without a camera, or when too little of that scene is in the photo, or it is flat.
    #[must_use]
    pub fn scene_correlation(&self, center: DVec2, radius_px: f64) -> Option<f64> {
        let camera = self.camera.as_ref()?;
        self.correlations(std::slice::from_ref(camera), center, radius_px)[0]
    }

    /// How much the circle's interior varies against how much it differs from its surroundings: the standard
    /// deviation of its pixels (√ luminance, at the impact parameters the scene check reads) over the
    /// difference of their mean from the mean of a ring just outside the rim ([`OUTSIDE`]). A drop's
    /// interior is a compressed image of the whole half-world behind it, so where it differs from the
    /// background it shows structure: sky and ground, the dark ring of the grazing rays; a flat disc on a
    /// flat background differs from it as much with none. `None` when too few pixels are in the photo;
    /// infinite when inside and outside have the same mean.
    #[must_use]
    pub fn interior_structure(&self, center: DVec2, radius_px: f64) -> Option<f64> {
        let ring = |impacts: &[f64]| -> Vec<f64> {
            let at = |k: usize, s: f64| sample(&self.levels[0], center + s * radius_px * direction(k));
            (0..DIRECTIONS).flat_map(|k| impacts.iter().filter_map(move |&s| at(k, s))).collect()
        };
        let (inside, outside) = (ring(&IMPACTS), ring(&OUTSIDE));
        if inside.len() < MIN_PAIRS || outside.len() < MIN_PAIRS / 2 {
            return None;
        }
        let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
        let (m_in, m_out) = (mean(&inside), mean(&outside));
        let spread = (inside.iter().map(|v| (v - m_in).powi(2)).sum::<f64>() / inside.len() as f64).sqrt();
        Some(spread / (m_in - m_out).abs())
    }

    /// The circle's scene correlation through each of `cameras` (as [`Self::scene_correlation`] through that
    /// camera); the drop's own pixels are read once.
    #[must_use]
    pub fn correlations(&self, cameras: &[Intrinsics], center: DVec2, radius_px: f64) -> Vec<Option<f64>> {
        let mut inside = [[None; IMPACTS.len()]; DIRECTIONS];
        for (k, row) in inside.iter_mut().enumerate() {
            for (value, s) in row.iter_mut().zip(IMPACTS) {
                *value = sample(&self.levels[0], center + s * radius_px * direction(k));
            }
        }
        cameras.iter().map(|camera| self.correlation_with(camera, center, radius_px, &inside)).collect()
    }

    /// The correlation through `camera` of the drop's pixels `inside` (per direction and impact parameter)
    /// with the scene their rays see.
    fn correlation_with(
        &self,
        camera: &Intrinsics,
        center: DVec2,
        radius_px: f64,
        inside: &[[Option<f64>; IMPACTS.len()]; DIRECTIONS],
    ) -> Option<f64> {
        let ray_drop = camera.ray_of_pixel(center);
        // A ray's sideways change per unit of impact parameter: magnification of the scene in the drop.
        let magnification = camera.fx * 2.0 * (1.0 - 1.0 / self.ior) / radius_px;
        let level = (magnification.max(1.0).log2().round() as usize).min(self.levels.len() - 1);
        let mut pairs = Vec::with_capacity(IMPACTS.len() * DIRECTIONS);
        for (k, row) in inside.iter().enumerate() {
            let away = camera.ray_of_pixel(center - direction(k));
            let Some(side) = (away - ray_drop * away.dot(ray_drop)).try_normalize() else { continue };
            for (a, (cos, sin)) in row.iter().zip(self.turns) {
                let Some(seen) = camera.pixel_of_ray(ray_drop * cos + side * sin) else { continue };
                // The scene behind the drop itself is hidden by it.
                if (seen - center).length() < 1.2 * radius_px {
                    continue;
                }
                if let (Some(a), Some(b)) = (*a, sample(&self.levels[level], scaled(seen, level))) {
                    pairs.push((a, b));
                }
            }
        }
        pearson(&pairs)
    }
}

/// A drop's own camera shows in its correlations as a peak: at least [`PEAK_CORRELATION`], and at least
/// [`PEAK_CONTRAST`] above its correlations through the cameras [`PEAK_REACH`] steps longer and shorter (a
/// factor 1.56 in focal length at `scene_camera`'s steps of 1.25), which must both be measured.
const PEAK_CORRELATION: f64 = 0.9;
/// See [`PEAK_CORRELATION`]. Measured at exact circles: the seed-11 rain frame's drops of 16–28 px 0.16–0.28
/// above, the 40 px drop at a 60° lens's border 0.31; 4–9 px background blobs 0.01–0.04 (and drops of 4–10 px
/// 0.01–0.06: a small drop's scene is read at a coarse pyramid level, smooth over the cameras).
const PEAK_CONTRAST: f64 = 0.1;
/// See [`PEAK_CORRELATION`].
const PEAK_REACH: usize = 2;

/// The best of `correlations` (through cameras of increasing focal length, a constant factor apart) when it
/// is a drop's peak ([`PEAK_CORRELATION`]); `None` otherwise.
fn specific_peak(correlations: &[Option<f64>]) -> Option<f64> {
    let (k, q) =
        correlations.iter().enumerate().filter_map(|(k, q)| q.map(|q| (k, q))).max_by(|a, b| a.1.total_cmp(&b.1))?;
    let side = |j: Option<usize>| j.and_then(|j| correlations.get(j).copied().flatten());
    let (shorter, longer) = (side(k.checked_sub(PEAK_REACH)), side(Some(k + PEAK_REACH)));
    let (shorter, longer) = (shorter?, longer?);
    (q >= PEAK_CORRELATION && q - shorter.max(longer) >= PEAK_CONTRAST).then_some(q)
}

/// The `k`-th of the [`DIRECTIONS`] unit directions about a drop's centre.
fn direction(k: usize) -> DVec2 {
    let angle = std::f64::consts::TAU * k as f64 / DIRECTIONS as f64;
    DVec2::new(angle.cos(), angle.sin())
}

/// Full-resolution pixel `p` in the coordinates of pyramid level `level`.
fn scaled(p: DVec2, level: usize) -> DVec2 {
    let scale = f64::from(1u32 << level);
    (p + DVec2::splat(0.5)) / scale - DVec2::splat(0.5)
}

/// The bilinear value of `image` at `p`; `None` outside it.
fn sample(image: &Grey, p: DVec2) -> Option<f64> {
    let (x0, fx) = split_floor(p.x);
    let (y0, fy) = split_floor(p.y);
    if x0 < 0.0 || y0 < 0.0 || x0 + 1.0 >= f64::from(image.width()) || y0 + 1.0 >= f64::from(image.height()) {
        return None;
    }
    let (x, y) = (x0 as u32, y0 as u32);
    let v = |dx, dy| f64::from(image.get_pixel(x + dx, y + dy)[0]);
    Some(bilinear([v(0, 0), v(1, 0), v(0, 1), v(1, 1)], fx, fy))
}

/// Pearson's correlation of the pairs; `None` with too few or a flat scene.
fn pearson(pairs: &[(f64, f64)]) -> Option<f64> {
    if pairs.len() < MIN_PAIRS {
        return None;
    }
    let n = pairs.len() as f64;
    let (ma, mb) = pairs.iter().fold((0.0, 0.0), |(a, b), p| (a + p.0 / n, b + p.1 / n));
    let (mut saa, mut sbb, mut sab) = (0.0, 0.0, 0.0);
    for (a, b) in pairs {
        saa += (a - ma).powi(2);
        sbb += (b - mb).powi(2);
        sab += (a - ma) * (b - mb);
    }
    if (sbb / n).sqrt() < MIN_SCENE_SPREAD || saa <= 0.0 {
        return None;
    }
    Some(sab / (saa * sbb).sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_a_peak_standing_above_the_cameras_either_side_is_a_drops() {
        let drop = [Some(0.51), Some(0.79), Some(0.96), Some(0.83), Some(0.65)];
        assert_eq!(specific_peak(&drop), Some(0.96));
        let blob = [Some(0.75), Some(0.85), Some(0.93), Some(0.92), Some(0.89)];
        assert_eq!(specific_peak(&blob), None, "broad");
        assert_eq!(specific_peak(&drop[1..]), None, "no camera two steps shorter");
        let weak = drop.map(|q| q.map(|q| q - 0.1));
        assert_eq!(specific_peak(&weak), None, "under 0.9");
        let unchecked = [Some(0.51), Some(0.79), Some(0.96), Some(0.83), None];
        assert_eq!(specific_peak(&unchecked), None, "one side not measured");
    }

    #[test]
    fn correlation_is_one_for_a_linear_relation_minus_one_reversed_and_none_for_a_flat_scene() {
        let line: Vec<(f64, f64)> = (0..64).map(|i| (f64::from(i), 0.5 + 0.01 * f64::from(i))).collect();
        assert!((pearson(&line).unwrap() - 1.0).abs() < 1e-12);
        let reversed: Vec<(f64, f64)> = line.iter().map(|(a, b)| (-a, *b)).collect();
        assert!((pearson(&reversed).unwrap() + 1.0).abs() < 1e-12);
        let flat: Vec<(f64, f64)> = line.iter().map(|(a, _)| (*a, 0.5)).collect();
        assert_eq!(pearson(&flat), None);
        assert_eq!(pearson(&line[..MIN_PAIRS - 1]), None);
    }
}
