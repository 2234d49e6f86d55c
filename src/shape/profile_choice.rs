//! Which profile a measured drop gets: the cosine series of [`crate::shape::meridian_fit`] (any drop of
//! revolution) or the Young–Laplace profile of [`crate::shape::pendant_fit`] (a drop hanging from a needle).
//! `--shape silhouette` takes the Young–Laplace profile when the outline is a pendant's (the fit's kept
//! edges reach a top narrowed to a neck or needle) and that profile predicts the outline as well as the
//! series, within [`AS_WELL_PX`]: judged for both alike by the distances of every edge point from the
//! outline each drop casts (traced), each capped at [`CAP_PX`] so that the needle's edges, which neither
//! profile has, count the same for both. A raindrop has no neck, so it keeps the series. `--shape pendant`
//! (no Bond number) takes the Young–Laplace profile whatever the outline.

use super::meridian_fit::{smoothed, SmoothedDrop};
use super::pendant_fit::{fit_pendant, PendantFit};
use super::silhouette::{outline_distances, MeasuredDrop};
use super::surface::ShapedDrop;
use crate::error::Result;

/// The Young–Laplace profile predicts "as well" when its capped RMS is at most this much above the series'.
pub const AS_WELL_PX: f64 = 0.01;
/// Each edge point's distance counts at most this much in the comparison, px.
pub const CAP_PX: f64 = 1.0;

/// Which profile to fit.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ProfileRequest {
    /// The better of the two (`--shape silhouette`).
    Either,
    /// The Young–Laplace profile (`--shape pendant`, no Bond number).
    Pendant,
}

/// The profile chosen and why.
#[derive(Clone, Debug)]
pub struct ChosenProfile {
    /// The drop placed with the chosen profile.
    pub drop: ShapedDrop,
    /// The cosine series' fit (`None` when only the Young–Laplace profile was asked for).
    pub series: Option<SmoothedDrop>,
    /// The Young–Laplace fit (`None` when it failed; with the error).
    pub pendant: std::result::Result<PendantFit, String>,
    /// Whether the Young–Laplace profile was chosen.
    pub is_pendant: bool,
    /// Capped RMS distance of the edge points from the series' and the Young–Laplace drop's outlines, px.
    pub capped_rms_px: (Option<f64>, Option<f64>),
    /// Why, for stderr.
    pub reason: String,
}

/// Fits the profile `request` asks for to `measured` (module documentation). Errors: the one asked for
/// fails (for `Either`: both fail, the series' error).
pub fn choose_profile(measured: &MeasuredDrop, request: ProfileRequest) -> Result<ChosenProfile> {
    let pendant = fit_pendant(measured);
    if request == ProfileRequest::Pendant {
        let fit = pendant?;
        let capped = capped_rms(measured, &fit.drop);
        let reason = if fit.hangs {
            "asked for (--shape pendant)".to_owned()
        } else {
            "asked for (--shape pendant), though the outline shows no neck or needle at its top".to_owned()
        };
        let drop = fit.drop.clone();
        return Ok(ChosenProfile {
            drop,
            series: None,
            pendant: Ok(fit),
            is_pendant: true,
            capped_rms_px: (None, capped),
            reason,
        });
    }
    let series = smoothed(measured);
    let series_rms = series.as_ref().ok().and_then(|s| capped_rms(measured, &s.drop));
    let pendant_rms = pendant.as_ref().ok().and_then(|p| capped_rms(measured, &p.drop));
    let (is_pendant, reason) = decide(&series, &pendant, series_rms, pendant_rms);
    let (drop, series) = match (&pendant, is_pendant) {
        (Ok(p), true) => (p.drop.clone(), series.ok()),
        _ => {
            let s = series?;
            (s.drop.clone(), Some(s))
        }
    };
    Ok(ChosenProfile {
        drop,
        series,
        pendant: pendant.map_err(|e| e.to_string()),
        is_pendant,
        capped_rms_px: (series_rms, pendant_rms),
        reason,
    })
}

/// Whether to take the Young–Laplace profile, and why.
fn decide(
    series: &Result<SmoothedDrop>,
    pendant: &Result<PendantFit>,
    series_rms: Option<f64>,
    pendant_rms: Option<f64>,
) -> (bool, String) {
    let Ok(p) = pendant else { return (false, "no Young–Laplace profile fits the outline".to_owned()) };
    if !p.hangs {
        return (false, "the outline shows no neck or needle at its top (it does not hang)".to_owned());
    }
    match (series, series_rms, pendant_rms) {
        (Err(_), _, Some(_)) => (true, "the outline hangs and no cosine series fits it".to_owned()),
        (_, Some(s), Some(y)) if y <= s + AS_WELL_PX => (
            true,
            format!("the outline hangs and the Young–Laplace drop predicts it as well ({y:.3} px capped RMS, the series {s:.3})"),
        ),
        (_, Some(s), Some(y)) => (
            false,
            format!("the outline hangs, but the cosine series predicts it better ({s:.3} px capped RMS, Young–Laplace {y:.3})"),
        ),
        _ => (false, "the Young–Laplace drop casts no outline to compare".to_owned()),
    }
}

/// √(mean min(d², CAP_PX²)) over the measured edge points' distances d from `drop`'s traced outline, px.
fn capped_rms(measured: &MeasuredDrop, drop: &ShapedDrop) -> Option<f64> {
    let d = outline_distances(&measured.camera, drop, &measured.pixels).ok()?;
    let sum: f64 = d.iter().map(|x| (x * x).min(CAP_PX * CAP_PX)).sum();
    Some((sum / d.len().max(1) as f64).sqrt())
}
