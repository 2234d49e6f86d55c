//! Matching along the rows of a rectified pair: dense normalized cross-correlation (NCC) block matching with
//! subpixel refinement, a left–right consistency check and a confidence per pixel; and sparse matches at
//! FAST corners (imageproc) with larger patches.
//!
//! Disparity d = x_left − x_right (rectified pixels), positive for points in front (central rays). NCC is
//! computed for every integer disparity from box sums (integral images), so a window costs O(1); the peak
//! is refined by a parabola through its neighbours, then polished by a golden-section search of the NCC with
//! the right window interpolated along the row (Catmull–Rom), which removes the parabola's pull towards
//! whole pixels. Confidence = max(0, NCC) · min(1, (NCC − NCC₂)/0.1),
//! NCC₂ the best score more than one disparity away from the peak: high for a sharp, unique match.

use crate::image_buf::LinearImage;
use imageproc::corners::corners_fast9;

/// How to match.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MatchConfig {
    /// Half size of the dense window (3: 7 × 7 pixels).
    pub window_radius: usize,
    /// Half size of the sparse corner patches (5: 11 × 11).
    pub patch_radius: usize,
    /// Smallest disparity searched, pixels (slightly negative: non-central rays shift points a little).
    pub min_disparity: i32,
    /// Largest disparity searched, pixels.
    pub max_disparity: i32,
    /// Smallest accepted NCC score.
    pub min_ncc: f64,
    /// Smallest accepted confidence.
    pub min_confidence: f64,
    /// Largest left–right disagreement accepted, pixels.
    pub lr_tolerance_px: f64,
    /// Smallest standard deviation of a window's luminance (linear light): flatter windows are not matched.
    pub min_std: f64,
    /// FAST-9 threshold on 8-bit sRGB luminance.
    pub fast_threshold: u8,
}

impl Default for MatchConfig {
    fn default() -> Self {
        Self {
            window_radius: 3,
            patch_radius: 5,
            min_disparity: -2,
            max_disparity: 64,
            min_ncc: 0.8,
            min_confidence: 0.2,
            lr_tolerance_px: 1.0,
            min_std: 2e-3,
            fast_threshold: 12,
        }
    }
}

/// A luminance image with a validity mask (alpha ≥ 0.5).
#[derive(Clone, Debug)]
pub struct Gray {
    /// Width.
    pub width: usize,
    /// Height.
    pub height: usize,
    /// Linear luminance, row-major.
    pub value: Vec<f64>,
    /// Whether each pixel carries trusted data.
    pub valid: Vec<bool>,
}

impl Gray {
    /// Rec. 709 luminance of `image`, valid where alpha ≥ 0.5.
    #[must_use]
    pub fn from_linear(image: &LinearImage) -> Self {
        let value =
            image.pixels.iter().map(|p| 0.2126 * f64::from(p[0]) + 0.7152 * f64::from(p[1]) + 0.0722 * f64::from(p[2]));
        Self {
            width: image.width as usize,
            height: image.height as usize,
            value: value.collect(),
            valid: image.pixels.iter().map(|p| p[3] >= 0.5 && p.iter().all(|v| v.is_finite())).collect(),
        }
    }

    fn at(&self, x: usize, y: usize) -> f64 {
        self.value[y * self.width + x]
    }
}

/// A dense disparity map of the left view.
#[derive(Clone, Debug)]
pub struct DisparityMap {
    /// Width.
    pub width: usize,
    /// Height.
    pub height: usize,
    /// Subpixel disparity per left pixel; `None` where no match was accepted.
    pub disparity: Vec<Option<f64>>,
    /// Confidence in [0, 1] per left pixel (0 where no match).
    pub confidence: Vec<f64>,
}

/// One match: a left pixel and the right pixel on the same row.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Match {
    /// Left x, rectified pixels.
    pub x_left: f64,
    /// Right x.
    pub x_right: f64,
    /// The row.
    pub y: f64,
    /// Confidence in [0, 1].
    pub confidence: f64,
    /// Whether it came from a corner (sparse) rather than the dense map.
    pub sparse: bool,
}

/// Box sums over (2r + 1)² windows from an integral image.
struct BoxSum {
    w: usize,
    table: Vec<f64>,
}

impl BoxSum {
    fn new(w: usize, h: usize, f: impl Fn(usize, usize) -> f64) -> Self {
        let mut table = vec![0.0; (w + 1) * (h + 1)];
        for y in 0..h {
            let mut row = 0.0;
            for x in 0..w {
                row += f(x, y);
                table[(y + 1) * (w + 1) + x + 1] = table[y * (w + 1) + x + 1] + row;
            }
        }
        Self { w, table }
    }

    /// Sum over the window of radius `r` centred at (x, y); the caller keeps it inside the image.
    fn sum(&self, x: usize, y: usize, r: usize) -> f64 {
        let (x0, y0, x1, y1) = (x - r, y - r, x + r + 1, y + r + 1);
        let s = self.w + 1;
        self.table[y1 * s + x1] - self.table[y0 * s + x1] - self.table[y1 * s + x0] + self.table[y0 * s + x0]
    }
}

/// Per-pixel window mean, standard deviation and validity.
struct WindowStats {
    mean: Vec<f64>,
    std: Vec<f64>,
    ok: Vec<bool>,
}

fn window_stats(g: &Gray, r: usize, min_std: f64) -> WindowStats {
    let (w, h) = (g.width, g.height);
    let s1 = BoxSum::new(w, h, |x, y| g.at(x, y));
    let s2 = BoxSum::new(w, h, |x, y| g.at(x, y).powi(2));
    let bad = BoxSum::new(w, h, |x, y| if g.valid[y * w + x] { 0.0 } else { 1.0 });
    let n = ((2 * r + 1) * (2 * r + 1)) as f64;
    let (mut mean, mut std, mut ok) = (vec![0.0; w * h], vec![0.0; w * h], vec![false; w * h]);
    for y in r..h.saturating_sub(r) {
        for x in r..w.saturating_sub(r) {
            let i = y * w + x;
            let m = s1.sum(x, y, r) / n;
            let var = (s2.sum(x, y, r) / n - m * m).max(0.0);
            mean[i] = m;
            std[i] = var.sqrt();
            ok[i] = bad.sum(x, y, r) == 0.0 && std[i] >= min_std;
        }
    }
    WindowStats { mean, std, ok }
}

/// Dense matching of `left` against `right` (same size).
#[must_use]
pub fn match_dense(left: &Gray, right: &Gray, config: &MatchConfig) -> DisparityMap {
    let (w, h, r) = (left.width, left.height, config.window_radius);
    let (dmin, dmax) = (config.min_disparity, config.max_disparity.max(config.min_disparity));
    let nd = (dmax - dmin + 1) as usize;
    let n = ((2 * r + 1) * (2 * r + 1)) as f64;
    let (sl, sr) = (window_stats(left, r, config.min_std), window_stats(right, r, config.min_std));
    // NCC volume [y][x][d − dmin]; −2 marks impossible pairs.
    let mut volume = vec![-2.0f32; w * h * nd];
    for (k, d) in (dmin..=dmax).enumerate() {
        let products = BoxSum::new(w, h, |x, y| {
            let xr = x as i64 - i64::from(d);
            if xr < 0 || xr >= w as i64 {
                0.0
            } else {
                left.at(x, y) * right.at(xr as usize, y)
            }
        });
        for y in r..h.saturating_sub(r) {
            for x in r..w.saturating_sub(r) {
                let xr = x as i64 - i64::from(d);
                if xr < r as i64 || xr + r as i64 >= w as i64 {
                    continue;
                }
                let (i, j) = (y * w + x, y * w + xr as usize);
                if !(sl.ok[i] && sr.ok[j]) {
                    continue;
                }
                let cov = products.sum(x, y, r) / n - sl.mean[i] * sr.mean[j];
                volume[(y * w + x) * nd + k] = (cov / (sl.std[i] * sr.std[j])) as f32;
            }
        }
    }
    let scores = |x: usize, y: usize| &volume[(y * w + x) * nd..(y * w + x + 1) * nd];
    // Right-to-left: the right pixel xr's candidates are left pixels xr + d.
    let right_best = |xr: usize, y: usize| -> Option<usize> {
        (0..nd)
            .filter_map(|k| {
                let x = xr as i64 + i64::from(dmin) + k as i64;
                (x >= 0 && (x as usize) < w).then(|| (k, volume[(y * w + x as usize) * nd + k]))
            })
            .filter(|(_, s)| *s > -1.5)
            .max_by(|a, b| a.1.total_cmp(&b.1))
            .map(|(k, _)| k)
    };
    let mut disparity = vec![None; w * h];
    let mut confidence = vec![0.0; w * h];
    for y in 0..h {
        for x in 0..w {
            let s = scores(x, y);
            let Some(best) = best_peak(s) else { continue };
            let Some((sub, conf)) = refine(s, best, config) else { continue };
            let d0 = f64::from(dmin) + best as f64 + sub;
            let Some(d) = polish(left, right, x, y, r, d0) else { continue };
            // Left–right consistency.
            let xr = (x as f64 - d).round();
            if xr < 0.0 || xr >= w as f64 {
                continue;
            }
            let Some(kr) = right_best(xr as usize, y) else { continue };
            if (f64::from(dmin) + kr as f64 - d).abs() > config.lr_tolerance_px {
                continue;
            }
            disparity[y * w + x] = Some(d);
            confidence[y * w + x] = conf;
        }
    }
    DisparityMap { width: w, height: h, disparity, confidence }
}

/// NCC between the left window at (x, y) and the right window at x − `d` (fractional: Catmull–Rom
/// interpolation along the row), radius `r`; `None` where a window leaves the image or the valid data.
fn ncc_at(left: &Gray, right: &Gray, x: usize, y: usize, r: usize, d: f64) -> Option<f64> {
    let w = left.width;
    let xr = x as f64 - d;
    let base = xr.floor();
    let t = xr - base;
    // The samples at base − 1 .. base + 2.
    let wts = crate::numeric::catmull_rom_weights(t);
    let first = base as i64 - r as i64 - 1;
    if first < 0 || base as i64 + r as i64 + 2 >= w as i64 || x < r || x + r >= w || y < r || y + r >= left.height {
        return None;
    }
    let (mut sa, mut sb, mut saa, mut sbb, mut sab) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for yy in y - r..=y + r {
        for dx in 0..=2 * r {
            let ia = x + dx - r;
            let ib = (base as i64 + dx as i64 - r as i64) as usize;
            if !(left.valid[yy * w + ia] && right.valid[yy * w + ib] && right.valid[yy * w + ib + 1]) {
                return None;
            }
            let p = left.at(ia, yy);
            let q: f64 = (0..4).map(|k| wts[k] * right.at(ib + k - 1, yy)).sum();
            sa += p;
            sb += q;
            saa += p * p;
            sbb += q * q;
            sab += p * q;
        }
    }
    let n = ((2 * r + 1) * (2 * r + 1)) as f64;
    let (va, vb) = (saa / n - (sa / n).powi(2), sbb / n - (sb / n).powi(2));
    if !(va > 0.0 && vb > 0.0) {
        return None;
    }
    Some((sab / n - sa * sb / (n * n)) / (va * vb).sqrt())
}

/// The disparity in [d0 − 1, d0 + 1] with the highest interpolated NCC (golden-section search to 1e-3 px).
fn polish(left: &Gray, right: &Gray, x: usize, y: usize, r: usize, d0: f64) -> Option<f64> {
    let g = 0.5 * (5f64.sqrt() - 1.0);
    let (mut a, mut b) = (d0 - 1.0, d0 + 1.0);
    let score = |d: f64| ncc_at(left, right, x, y, r, d);
    let (mut c, mut e) = (b - g * (b - a), a + g * (b - a));
    let (mut fc, mut fe) = (score(c)?, score(e)?);
    while b - a > 1e-3 {
        if fc > fe {
            (b, e, fe) = (e, c, fc);
            c = b - g * (b - a);
            fc = score(c)?;
        } else {
            (a, c, fc) = (c, e, fe);
            e = a + g * (b - a);
            fe = score(e)?;
        }
    }
    Some(0.5 * (a + b))
}

/// The index of the highest score, if any is a real score.
fn best_peak(s: &[f32]) -> Option<usize> {
    let (k, v) = s.iter().enumerate().max_by(|a, b| a.1.total_cmp(b.1))?;
    (*v > -1.5).then_some(k)
}

/// Subpixel offset in (−0.5, 0.5) of the peak `k` and its confidence; `None` for a peak at the edge of the
/// range, below the NCC or confidence floor.
fn refine(s: &[f32], k: usize, config: &MatchConfig) -> Option<(f64, f64)> {
    if k == 0 || k + 1 >= s.len() {
        return None;
    }
    let (a, b, c) = (f64::from(s[k - 1]), f64::from(s[k]), f64::from(s[k + 1]));
    if !(b >= config.min_ncc) || a < -1.5 || c < -1.5 {
        return None;
    }
    let curvature = a - 2.0 * b + c;
    let sub = if curvature < 0.0 { (0.5 * (a - c) / curvature).clamp(-0.5, 0.5) } else { 0.0 };
    let second =
        s.iter().enumerate().filter(|(j, _)| j.abs_diff(k) > 1).map(|(_, v)| f64::from(*v)).fold(-1.0f64, f64::max);
    let conf = b.max(0.0) * ((b - second) / 0.1).clamp(0.0, 1.0);
    (conf >= config.min_confidence).then_some((sub, conf.min(1.0)))
}

/// Sparse matches at FAST-9 corners of the left view, patches of radius `patch_radius`, checked right to left.
#[must_use]
pub fn match_corners(left: &Gray, right: &Gray, left_rgb: &LinearImage, config: &MatchConfig) -> Vec<Match> {
    let (w, h, r) = (left.width, left.height, config.patch_radius);
    let gray8 = image::GrayImage::from_fn(left_rgb.width, left_rgb.height, |x, y| {
        let v = left.at(x as usize, y as usize).clamp(0.0, 1.0) as f32;
        image::Luma([(crate::radiometry::srgb::linear_to_srgb(v) * 255.0).round() as u8])
    });
    let ncc = |a: &Gray, xa: usize, b: &Gray, xb: usize, y: usize| -> Option<f64> {
        let (mut sa, mut sb, mut saa, mut sbb, mut sab) = (0.0, 0.0, 0.0, 0.0, 0.0);
        for dy in 0..=2 * r {
            for dx in 0..=2 * r {
                let (yy, ia, ib) = (y + dy - r, xa + dx - r, xb + dx - r);
                if !(a.valid[yy * w + ia] && b.valid[yy * w + ib]) {
                    return None;
                }
                let (p, q) = (a.at(ia, yy), b.at(ib, yy));
                sa += p;
                sb += q;
                saa += p * p;
                sbb += q * q;
                sab += p * q;
            }
        }
        let n = ((2 * r + 1) * (2 * r + 1)) as f64;
        let (va, vb) = (saa / n - (sa / n).powi(2), sbb / n - (sb / n).powi(2));
        if !(va.sqrt() >= config.min_std && vb.sqrt() >= config.min_std) {
            return None;
        }
        Some((sab / n - sa * sb / (n * n)) / (va * vb).sqrt())
    };
    let inside = |x: i64| x >= r as i64 && x + (r as i64) < w as i64;
    let scan = |a: &Gray, b: &Gray, x: usize, y: usize, sign: i64| -> Vec<f32> {
        (config.min_disparity..=config.max_disparity)
            .map(|d| {
                let xb = x as i64 - sign * i64::from(d);
                if inside(xb) {
                    ncc(a, x, b, xb as usize, y).map_or(-2.0, |v| v as f32)
                } else {
                    -2.0
                }
            })
            .collect()
    };
    let mut out = Vec::new();
    for corner in corners_fast9(&gray8, config.fast_threshold) {
        let (x, y) = (corner.x as usize, corner.y as usize);
        if !(inside(x as i64) && y >= r && y + r < h) {
            continue;
        }
        let s = scan(left, right, x, y, 1);
        let Some(best) = best_peak(&s) else { continue };
        let Some((sub, conf)) = refine(&s, best, config) else { continue };
        let d0 = f64::from(config.min_disparity) + best as f64 + sub;
        let Some(d) = polish(left, right, x, y, r, d0) else { continue };
        // Back from the right view: its best left match must be this corner.
        let xr = (x as f64 - d).round() as i64;
        if !inside(xr) {
            continue;
        }
        let back = scan(right, left, xr as usize, y, -1);
        let Some(kb) = best_peak(&back) else { continue };
        if (f64::from(config.min_disparity) + kb as f64 - d).abs() > config.lr_tolerance_px {
            continue;
        }
        out.push(Match { x_left: x as f64, x_right: x as f64 - d, y: y as f64, confidence: conf, sparse: true });
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A smooth random texture, shifted by `shift` pixels to make the right view.
    fn textured(w: u32, h: u32, shift: f64) -> LinearImage {
        let mut img = LinearImage::filled(w, h, [0.0, 0.0, 0.0, 1.0]);
        for y in 0..h {
            for x in 0..w {
                let u = f64::from(x) + shift;
                let v = f64::from(y);
                let t = 0.5
                    + 0.2 * (0.37 * u + 0.11 * v).sin() * (0.23 * v - 0.05 * u).cos()
                    + 0.15 * (0.71 * u - 0.29 * v + 1.0).sin()
                    + 0.1 * (0.6 * u + 0.5 * v).cos();
                img.set(x, y, [t as f32, t as f32, t as f32, 1.0]);
            }
        }
        img
    }

    #[test]
    fn a_shifted_texture_gives_its_shift_to_a_twentieth_of_a_pixel() {
        let shift = 7.3;
        let (l, r) = (textured(120, 60, shift), textured(120, 60, 0.0));
        // l(x) = T(x + shift), r(x) = T(x): the left view of a pair is r, the right one l (x_l − x_r = shift).
        let (gl, gr) = (Gray::from_linear(&r), Gray::from_linear(&l));
        let map = match_dense(&gl, &gr, &MatchConfig { max_disparity: 20, ..MatchConfig::default() });
        let ds: Vec<f64> = map.disparity.iter().flatten().copied().collect();
        assert!(ds.len() > 3000, "only {} matches", ds.len());
        let worst = ds.iter().map(|d| (d - shift).abs()).fold(0.0, f64::max);
        // Measured 0.011 px: the interpolated polish, not the parabola's 0.25 px pull to whole pixels.
        assert!(worst < 0.05, "worst disparity error {worst}");
        let corners = match_corners(&gl, &gr, &r, &MatchConfig { max_disparity: 20, ..MatchConfig::default() });
        for m in &corners {
            assert!((m.x_left - m.x_right - shift).abs() < 0.05, "{m:?}");
        }
    }

    #[test]
    fn a_flat_image_matches_nothing() {
        let flat = LinearImage::filled(40, 30, [0.5, 0.5, 0.5, 1.0]);
        let g = Gray::from_linear(&flat);
        let map = match_dense(&g, &g, &MatchConfig::default());
        assert!(map.disparity.iter().all(Option::is_none));
        assert!(match_corners(&g, &g, &flat, &MatchConfig::default()).is_empty());
    }
}
