//! `--shape silhouette`'s measured meridian smoothed before it becomes a drop.
//!
//! [`crate::shape::measure_silhouette`] turns every edge point into a meridian point; a profile built
//! through them, with normals from three-point differences, tilts the surface by tens of degrees where an
//! edge point is a pixel off (a busy background, the needle's shadow), and refraction follows the normal
//! (Figure 9(c)'s pendant drop before the city: 17° median with the raw profile, a sphere 5°). Here the
//! meridian is a cosine series r(θ) = Σₙ cₙ cos nθ about the measured centroid (n ≤ order: smooth and
//! symmetric at both poles, as a surface of revolution is; the Chuang–Beard raindrop is such a series of
//! order 10), first fitted to the meridian points robustly (points beyond 3 robust standard deviations left
//! out, three rounds), then polished against the edge points themselves through the camera
//! ([`crate::shape::outline_fit`]: the meridian points are only first-order); the order from 2 to
//! [`MAX_ORDER`] is chosen by generalised cross-validation of that outline fit, n·RSS / (n − p)².

use crate::detect::ellipse::solve_in_place;
use crate::error::{Error, Result};
use crate::shape::outline_fit::{polish, PolishedSeries, SeriesFrame};
use crate::shape::{MeasuredDrop, Shape, ShapedDrop};
use rayon::prelude::*;
use std::f64::consts::PI;
use std::sync::Arc;

/// The highest order of the cosine series.
pub const MAX_ORDER: usize = 10;
pub(super) const TERMS: usize = MAX_ORDER + 1;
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
    /// RMS distance of the kept edge points from the outline the smoothed drop casts, px.
    pub rms_px: f64,
    /// Largest distance of an edge point from that outline, px.
    pub max_px: f64,
    /// Edge points left out as outliers.
    pub outliers: usize,
    /// Edge points fitted.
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
    let d = &measured.drop;
    let frame = SeriesFrame { origin: d.center, unit: d.radius, axis: d.axis };
    let orders: Vec<usize> = (2..=MAX_ORDER).collect();
    let fits: Vec<Option<(usize, PolishedSeries)>> = orders
        .par_iter()
        .map(|&order| {
            let start = robust_fit(&polar, order)?;
            polish(&start, order, frame, &measured.camera, &measured.pixels).map(|p| (order, p))
        })
        .collect();
    let best =
        fits.into_iter().flatten().min_by(|a, b| a.1.gcv.total_cmp(&b.1.gcv)).ok_or_else(|| {
            Error::invalid("drop silhouette", polar.len(), "the meridian points fit no smooth profile")
        })?;
    let (order, fitted) = best;
    let meridian: Vec<(f64, f64)> = (0..SAMPLES)
        .map(|k| {
            let t = k as f64 / (SAMPLES - 1) as f64 * PI;
            let r = series(&fitted.c, t);
            let rho = if k == 0 || k == SAMPLES - 1 { 0.0 } else { r * t.sin() };
            (rho, r * t.cos())
        })
        .collect();
    if meridian.iter().any(|&(rho, z)| !(rho >= 0.0 && z.is_finite())) || series(&fitted.c, 0.0) <= 0.0 {
        return Err(Error::invalid("drop silhouette", order, "the smoothed meridian crosses the axis"));
    }
    let profile = Arc::new(Shape::Profile(meridian.clone().into()).profile(1.0)?);
    // The smoothed profile is normalised to its own centroid and volume: its height fixes its size in the
    // measured units, its top where that centroid lies on the measured axis.
    let (top, base, _) = profile.extents();
    let (z_top, z_bottom) = (meridian[0].1, meridian[SAMPLES - 1].1);
    let sigma = (z_top - z_bottom) / (top + base);
    let center = fitted.frame.origin + (z_top - top * sigma) * d.radius * d.axis;
    let drop = ShapedDrop { profile, center, axis: d.axis, radius: sigma * d.radius };
    Ok(SmoothedDrop {
        drop,
        order,
        rms_px: fitted.rms_px,
        max_px: fitted.max_px,
        outliers: fitted.outliers,
        points: measured.pixels.len(),
    })
}

/// The least-squares series of `order` through the points (θ, r), refitted three times without the points
/// beyond 3 robust standard deviations (1.4826 × the median absolute residual): the start of the outline fit.
/// `None` when no more than order + 3 points are kept.
fn robust_fit(polar: &[(f64, f64)], order: usize) -> Option<[f64; TERMS]> {
    let mut kept = vec![true; polar.len()];
    let mut c = fit(polar, &kept, order)?;
    for _ in 0..3 {
        let residuals: Vec<f64> = polar.iter().map(|&(t, r)| (r - series(&c, t)).abs()).collect();
        let sigma = 1.4826 * crate::numeric::median(residuals.iter().copied())?;
        kept = residuals.iter().map(|e| *e <= 3.0 * sigma.max(1e-12)).collect();
        c = fit(polar, &kept, order)?;
    }
    (kept.iter().filter(|k| **k).count() > order + 3).then_some(c)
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
pub(super) fn series(c: &[f64; TERMS], theta: f64) -> f64 {
    c.iter().enumerate().map(|(n, cn)| cn * (n as f64 * theta).cos()).sum()
}
