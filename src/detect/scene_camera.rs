//! The camera a photo's scenes are checked through ([`super::verify`]) when it is not given: the focal length
//! at which the most drops show the scene around them. A drop's scene lies f·tan D0(s) px from it, so a
//! wrong focal length reads the wrong pixels, and a too-long one puts the scene outside the photo, where it
//! cannot be checked at all. A low correlation at a guessed field of view is therefore no evidence against a
//! drop (the bundled sample, f = 3200 px: its scene is outside the photo up to 20°, and correlates −0.2–0.4 at
//! 24–52°); the camera is taken only when at least [`MIN_AGREEING`] distinct candidates correlate at least
//! [`STRONG_CORRELATION`] through it, and otherwise no scene is checked, as for a drop whose scene is outside
//! the photo.
//!
//! The search: the Hough candidates' correlations through cameras of horizontal field of view
//! [`HFOV_RANGE_DEG`] (focal lengths a factor [`COARSE_STEP`] apart), then around the best one a factor
//! [`COARSE_STEP`]^(1/[`FINE_SPLIT`]) apart. The camera's principal point is the photo's centre.

use super::candidates::Candidate;
use super::search::same_drop;
use super::verify::Verifier;
use crate::camera::Intrinsics;
use crate::drop::DropCircle;
use rayon::prelude::*;

/// Horizontal fields of view searched, degrees: from a long macro lens to a wide phone camera.
pub const HFOV_RANGE_DEG: (f64, f64) = (8.0, 100.0);
/// Focal-length factor between the cameras of the first search (a drop's correlation stays within a few
/// hundredths over ±10 % of the focal length on the rain frames of `tests/detect.rs`).
const COARSE_STEP: f64 = 1.25;
/// The second search splits the steps either side of the best camera in this many.
const FINE_SPLIT: i32 = 4;
/// A candidate whose interior correlates at least this well with its scene through a camera is a drop seen
/// through it (`examples/detect_camera.rs`: on the 1920 × 1080 rain frame at its 60° camera, 18 of its 32
/// drops at their Hough circles and no false candidate; on the 480 × 270 frames of `tests/detect.rs` 4 drops
/// and up to 6 false candidates, which spread over the fields of view while the drops peak at the true one).
pub const STRONG_CORRELATION: f64 = 0.9;
/// Distinct candidates that must agree on a camera for it to be the photo's (one could be a false circle
/// that happens to correlate).
pub const MIN_AGREEING: usize = 2;

/// How the scenes were checked.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SceneCheck {
    /// Through the camera given (flags or EXIF).
    Given,
    /// Through the camera estimated from the scenes of `agreeing` distinct drops.
    Estimated {
        /// The camera.
        camera: Intrinsics,
        /// Distinct candidates correlating at least [`STRONG_CORRELATION`] through it.
        agreeing: usize,
    },
    /// Not checked: no camera given, and fewer than [`MIN_AGREEING`] candidates agree on any.
    NotChecked {
        /// The most distinct candidates any camera gathered.
        agreeing: usize,
    },
}

/// How `verifier` checks the scenes of `candidates`' photo (of `size` px): through its camera when it has
/// one (given), else through the camera [`estimate`] finds, which it is given.
pub fn settle(verifier: &mut Verifier, candidates: &[Candidate], size: (u32, u32)) -> SceneCheck {
    if verifier.camera().is_some() {
        return SceneCheck::Given;
    }
    let check = estimate(verifier, candidates, size);
    if let SceneCheck::Estimated { camera, .. } = check {
        let (width, height) = size;
        let searched = coarse_focals(size)
            .into_iter()
            .filter_map(|f| Intrinsics::from_focal_px(f, width, height, None).ok())
            .collect();
        verifier.set_estimated_camera(camera, searched);
    }
    check
}

/// The focal lengths of the first search, px, shortest first: [`HFOV_RANGE_DEG`] a factor [`COARSE_STEP`]
/// apart, for a photo of `width` px.
fn coarse_focals((width, _): (u32, u32)) -> Vec<f64> {
    let focal = |hfov_deg: f64| 0.5 * f64::from(width) / (0.5 * hfov_deg.to_radians()).tan();
    let (shortest, longest) = (focal(HFOV_RANGE_DEG.1), focal(HFOV_RANGE_DEG.0));
    let steps = ((longest / shortest).ln() / COARSE_STEP.ln()).ceil() as i32;
    (0..=steps).map(|k| shortest * COARSE_STEP.powi(k)).collect()
}

/// The camera the most distinct candidates agree on (see the module's documentation).
#[must_use]
pub fn estimate(verifier: &Verifier, candidates: &[Candidate], (width, height): (u32, u32)) -> SceneCheck {
    let coarse = coarse_focals((width, height));
    let (best, agreement, strong) = best_of(verifier, candidates, &coarse, (width, height), None);
    let Some(best) = best else { return SceneCheck::NotChecked { agreeing: 0 } };
    let fine: Vec<f64> = (-(FINE_SPLIT - 1)..FINE_SPLIT)
        .map(|j| coarse[best] * COARSE_STEP.powf(f64::from(j) / f64::from(FINE_SPLIT)))
        .collect();
    let (fine_best, fine_agreement, _) = best_of(verifier, candidates, &fine, (width, height), Some(&strong));
    let (focal_px, agreement) = match fine_best {
        Some(k) if fine_agreement > agreement => (fine[k], fine_agreement),
        _ => (coarse[best], agreement),
    };
    let camera = Intrinsics::from_focal_px(focal_px, width, height, None).ok();
    match camera {
        Some(camera) if agreement.0 >= MIN_AGREEING => SceneCheck::Estimated { camera, agreeing: agreement.0 },
        _ => SceneCheck::NotChecked { agreeing: agreement.0 },
    }
}

/// Distinct strong candidates and their summed correlation, compared in that order.
type Agreement = (usize, f64);

/// Of the cameras of focal lengths `focals`, the index of the one with the best agreement and that
/// agreement (`None` when no camera gathers a strong candidate), and which candidates correlate at least
/// [`super::search::MIN_CORRELATION`] through that camera or a neighbouring one; only the candidates marked in
/// `only` are looked at when given.
fn best_of(
    verifier: &Verifier,
    candidates: &[Candidate],
    focals: &[f64],
    (width, height): (u32, u32),
    only: Option<&[bool]>,
) -> (Option<usize>, Agreement, Vec<bool>) {
    let cameras: Vec<Intrinsics> =
        focals.iter().filter_map(|f| Intrinsics::from_focal_px(*f, width, height, None).ok()).collect();
    let table: Vec<Vec<Option<f64>>> = candidates
        .par_iter()
        .enumerate()
        .map(|(i, c)| {
            if only.is_some_and(|o| !o[i]) {
                return vec![None; cameras.len()];
            }
            verifier.correlations(&cameras, c.center, c.radius_px)
        })
        .collect();
    let agreements: Vec<Agreement> = (0..cameras.len()).map(|k| agreement(candidates, &table, k)).collect();
    let best = (0..cameras.len())
        .filter(|&k| agreements[k].0 > 0)
        .max_by(|&a, &b| agreements[a].0.cmp(&agreements[b].0).then(agreements[a].1.total_cmp(&agreements[b].1)));
    let Some(best) = best else { return (None, (0, 0.0), vec![false; candidates.len()]) };
    let near = best.saturating_sub(1)..=(best + 1).min(cameras.len() - 1);
    let promising = table
        .iter()
        .map(|row| near.clone().any(|k| row[k].is_some_and(|q| q >= super::search::MIN_CORRELATION)))
        .collect();
    (Some(best), agreements[best], promising)
}

/// How many distinct circles (not [`same_drop`]) among the candidates correlate at least
/// [`STRONG_CORRELATION`] through camera `k` of `table`, and their summed correlation (each circle's best).
fn agreement(candidates: &[Candidate], table: &[Vec<Option<f64>>], k: usize) -> Agreement {
    let mut strong: Vec<(f64, DropCircle)> = candidates
        .iter()
        .zip(table)
        .filter_map(|(c, row)| {
            let q = row[k].filter(|q| *q >= STRONG_CORRELATION)?;
            Some((q, DropCircle::new(c.center, c.radius_px).ok()?))
        })
        .collect();
    strong.sort_by(|a, b| b.0.total_cmp(&a.0));
    let mut kept: Vec<(f64, DropCircle)> = Vec::new();
    for (q, c) in strong {
        if !kept.iter().any(|(_, k)| same_drop(k, &c)) {
            kept.push((q, c));
        }
    }
    (kept.len(), kept.iter().map(|(q, _)| q).sum())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::image_buf::LinearImage;
    use glam::DVec2;

    fn candidate(x: f64, radius_px: f64) -> Candidate {
        Candidate { center: DVec2::new(x, 60.0), radius_px, support: 0.5 }
    }

    #[test]
    fn circles_of_one_drop_agree_once_and_weak_or_unchecked_ones_not_at_all() {
        let candidates = [candidate(50.0, 20.0), candidate(51.0, 21.0), candidate(150.0, 10.0), candidate(250.0, 10.0)];
        let mut table = vec![vec![Some(0.95)], vec![Some(0.97)], vec![Some(0.91)], vec![Some(0.89)]];
        let (n, sum) = agreement(&candidates, &table, 0);
        assert_eq!(n, 2, "the first two are one drop, the last is weak");
        assert!((sum - (0.97 + 0.91)).abs() < 1e-12, "{sum}");
        table[2][0] = None;
        assert_eq!(agreement(&candidates, &table, 0).0, 1);
    }

    #[test]
    fn a_flat_photo_sets_no_camera_and_a_given_one_is_kept() {
        let image = LinearImage::filled(320, 240, [0.3, 0.3, 0.3, 1.0]);
        let candidates = [candidate(100.0, 20.0), candidate(200.0, 30.0)];
        let mut verifier = Verifier::new(&image, None, 1.333);
        assert_eq!(settle(&mut verifier, &candidates, (320, 240)), SceneCheck::NotChecked { agreeing: 0 });
        assert!(verifier.camera().is_none());
        let given = Intrinsics::from_hfov(1.0, 320, 240, None).unwrap();
        let mut verifier = Verifier::new(&image, Some(given), 1.333);
        assert_eq!(settle(&mut verifier, &candidates, (320, 240)), SceneCheck::Given);
        assert_eq!(verifier.camera(), Some(&given));
    }
}
