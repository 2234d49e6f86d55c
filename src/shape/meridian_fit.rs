//! `--shape silhouette`'s measured meridian smoothed before it becomes a drop.
//!
//! [`crate::shape::measure_silhouette`] turns every edge point into a meridian point and builds the profile
//! through them, with normals from three-point differences: an edge point off by a pixel (a busy background,
//! the needle's shadow) tilts the surface there by tens of degrees, and refraction follows the normal.
//! Measured on Figure 9(c)'s pendant drop before the city (`cargo run --release --example figure9c`): the
//! raw profile's views are off by 17° median, worse than a sphere's 5°. Here the meridian is fitted, in polar
//! form about the measured centroid, by a cosine series r(θ) = Σₙ cₙ cos nθ (n ≤ order: smooth and
//! symmetric at both poles, as a surface of revolution is; the Chuang–Beard raindrop is such a series of
//! order 10), robustly (points beyond 3 robust standard deviations left out, three rounds), the order from
//! 2 to [`MAX_ORDER`] chosen by generalised cross-validation, n·RSS / (n − p)².

use crate::detect::ellipse::solve_in_place;
use crate::error::{Error, Result};
use crate::shape::{MeasuredDrop, Shape, ShapedDrop};
use std::f64::consts::PI;
use std::sync::Arc;

/// The highest order of the cosine series.
pub const MAX_ORDER: usize = 10;
const TERMS: usize = MAX_ORDER + 1;
/// Points of the smoothed meridian, pole to pole.
const SAMPLES: usize = 721;

/// The smoothed drop and how the fit went.
#[derive(Clone, Debug)]
pub struct SmoothedDrop {
    /// The drop with the smoothed profile, placed where the measured one was (its centroid moved with the
    /// smoothed profile's).
    pub drop: ShapedDrop,
    /// The order chosen.
    pub order: usize,
    /// RMS distance of the kept meridian points from the series, units of the measured equal-volume radius.
    pub rms: f64,
    /// Meridian points left out as outliers, and the number fitted.
    pub outliers: usize,
    /// Meridian points fitted.
    pub points: usize,
}

/// The measured drop with its meridian smoothed (see the module documentation).
pub fn smoothed(measured: &MeasuredDrop) -> Result<SmoothedDrop> {
    let m = &measured.meridian;
    // The first and last points close the meridian on the axis; the fit needs the measured ones only.
    let polar: Vec<(f64, f64)> =
        m.iter().skip(1).take(m.len().saturating_sub(2)).map(|&(rho, z)| (rho.atan2(z), rho.hypot(z))).collect();
    if polar.len() < 2 * TERMS {
        return Err(Error::invalid("drop silhouette", polar.len(), "too few meridian points to smooth (22 needed)"));
    }
    let best = (2..=MAX_ORDER)
        .filter_map(|order| robust_fit(&polar, order))
        .min_by(|a, b| a.gcv.total_cmp(&b.gcv))
        .ok_or_else(|| Error::invalid("drop silhouette", polar.len(), "the meridian points fit no smooth profile"))?;
    let meridian: Vec<(f64, f64)> = (0..SAMPLES)
        .map(|k| {
            let t = k as f64 / (SAMPLES - 1) as f64 * PI;
            let r = series(&best.c, t);
            let rho = if k == 0 || k == SAMPLES - 1 { 0.0 } else { r * t.sin() };
            (rho, r * t.cos())
        })
        .collect();
    if meridian.iter().any(|&(rho, z)| !(rho >= 0.0 && z.is_finite())) || series(&best.c, 0.0) <= 0.0 {
        return Err(Error::invalid("drop silhouette", best.order, "the smoothed meridian crosses the axis"));
    }
    let profile = Arc::new(Shape::Profile(meridian.clone().into()).profile(1.0)?);
    // The smoothed profile is normalised to its own centroid and volume: its height fixes its size in the
    // measured units, its top where that centroid lies on the measured axis.
    let (top, base, _) = profile.extents();
    let (z_top, z_bottom) = (meridian[0].1, meridian[SAMPLES - 1].1);
    let sigma = (z_top - z_bottom) / (top + base);
    let d = &measured.drop;
    let center = d.center + (z_top - top * sigma) * d.radius * d.axis;
    let drop = ShapedDrop { profile, center, axis: d.axis, radius: sigma * d.radius };
    let outliers = best.kept.iter().filter(|k| !**k).count();
    Ok(SmoothedDrop { drop, order: best.order, rms: best.rms, outliers, points: polar.len() })
}

/// One order's robust fit.
struct Fit {
    order: usize,
    c: [f64; TERMS],
    kept: Vec<bool>,
    rms: f64,
    gcv: f64,
}

/// The least-squares series of `order` through the points (θ, r), refitted three times without the points
/// beyond 3 robust standard deviations (1.4826 × the median absolute residual).
fn robust_fit(polar: &[(f64, f64)], order: usize) -> Option<Fit> {
    let mut kept = vec![true; polar.len()];
    let mut c = fit(polar, &kept, order)?;
    for _ in 0..3 {
        let residuals: Vec<f64> = polar.iter().map(|&(t, r)| (r - series(&c, t)).abs()).collect();
        let sigma = 1.4826 * crate::numeric::median(residuals.iter().copied())?;
        kept = residuals.iter().map(|e| *e <= 3.0 * sigma.max(1e-12)).collect();
        c = fit(polar, &kept, order)?;
    }
    let n = kept.iter().filter(|k| **k).count();
    let p = order + 1;
    if n <= p + 2 {
        return None;
    }
    let rss: f64 = polar.iter().zip(&kept).filter(|(_, k)| **k).map(|(&(t, r), _)| (r - series(&c, t)).powi(2)).sum();
    let gcv = n as f64 * rss / ((n - p) as f64).powi(2);
    Some(Fit { order, c, kept, rms: (rss / n as f64).sqrt(), gcv })
}

/// The least-squares coefficients of the series of `order` through the kept points; the terms above the
/// order are held at zero (identity rows), so one fixed-size solver serves every order.
fn fit(polar: &[(f64, f64)], kept: &[bool], order: usize) -> Option<[f64; TERMS]> {
    let mut a = [[0.0; TERMS]; TERMS];
    let mut b = [0.0; TERMS];
    for (&(t, r), _) in polar.iter().zip(kept).filter(|(_, k)| **k) {
        let f: Vec<f64> = (0..=order).map(|n| (n as f64 * t).cos()).collect();
        for j in 0..=order {
            b[j] += f[j] * r;
            for k in 0..=order {
                a[j][k] += f[j] * f[k];
            }
        }
    }
    for (j, row) in a.iter_mut().enumerate().skip(order + 1) {
        row[j] = 1.0;
    }
    solve_in_place(&mut a, &mut b)?;
    Some(b)
}

/// Σ cₙ cos nθ.
fn series(c: &[f64; TERMS], theta: f64) -> f64 {
    c.iter().enumerate().map(|(n, cn)| cn * (n as f64 * theta).cos()).sum()
}
