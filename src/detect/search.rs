//! Every drop in a photo: Hough candidates ([`super::candidates`]), each refined ([`super::refine`]), kept
//! when most of its rim is a drop's edge, duplicates and circles inside a better drop left out, best first.

use super::candidates::find_candidates;
use super::refine::{refine, RefineConfig, Refined};
use crate::drop::circle::MIN_RADIUS_PX;
use crate::drop::DropCircle;
use crate::image_buf::LinearImage;
use rayon::prelude::*;

/// What to look for.
#[derive(Clone, Debug)]
pub struct DetectConfig {
    /// Smallest drop radius, px.
    pub min_radius_px: f64,
    /// Largest drop radius, px.
    pub max_radius_px: f64,
    /// Most drops reported.
    pub max_drops: usize,
    /// Camera and index for the refinement.
    pub refine: RefineConfig,
}

impl DetectConfig {
    /// Radii from 4 px to half the photo's shorter side, at most 1000 drops.
    #[must_use]
    pub fn for_photo(width: u32, height: u32, refine: RefineConfig) -> Self {
        Self { min_radius_px: 4.0, max_radius_px: 0.5 * f64::from(width.min(height)), max_drops: 1000, refine }
    }
}

/// A detected drop.
#[derive(Clone, Debug)]
pub struct Detection {
    /// The refined drop.
    pub refined: Refined,
    /// How sure: the share of the rim with a consistent drop edge times the fit's quality, in [0, 1].
    pub score: f64,
}

/// Candidates refined at most (the strongest Hough peaks).
const MAX_CANDIDATES: usize = 150;
/// A detection needs at least this score.
pub const MIN_SCORE: f64 = 0.45;

/// The drops in `image`, best first.
#[must_use]
pub fn detect(image: &LinearImage, config: &DetectConfig) -> Vec<Detection> {
    let lo = config.min_radius_px.max(MIN_RADIUS_PX);
    let mut candidates = find_candidates(image, lo, config.max_radius_px.max(lo));
    candidates.truncate(MAX_CANDIDATES);
    let mut found: Vec<Detection> = candidates
        .par_iter()
        .filter_map(|c| {
            let rough = DropCircle::new(c.center, c.radius_px).ok()?;
            let refined = refine(image, &rough, &config.refine).ok()?;
            let r = refined.circle.radius_px;
            if r < lo * 0.9 || r > config.max_radius_px * 1.1 {
                return None;
            }
            let score = score(&refined);
            (score >= MIN_SCORE).then_some(Detection { refined, score })
        })
        .collect();
    found.sort_by(|a, b| b.score.total_cmp(&a.score));
    let mut kept: Vec<Detection> = Vec::new();
    for d in found {
        // The same drop found twice: the better one stays.
        if !kept.iter().any(|k| same_drop(&k.refined.circle, &d.refined.circle)) {
            kept.push(d);
        }
    }
    // A circle inside a drop is an image in the drop (a reflected window, the ring of the sky), not a drop:
    // the enclosing drop stays unless it scores less than half as well.
    let enclosed =
        |d: &Detection| kept.iter().any(|k| encloses(&k.refined.circle, &d.refined.circle) && k.score >= 0.5 * d.score);
    let drop_out: Vec<bool> = kept.iter().map(enclosed).collect();
    let mut kept: Vec<Detection> = kept.into_iter().zip(drop_out).filter(|(_, out)| !out).map(|(d, _)| d).collect();
    kept.truncate(config.max_drops);
    kept
}

/// Whether two circles are the same drop found twice: centres within half the larger radius, radii within
/// a factor 1.5.
fn same_drop(a: &DropCircle, b: &DropCircle) -> bool {
    let (small, large) = (a.radius_px.min(b.radius_px), a.radius_px.max(b.radius_px));
    (a.center - b.center).length() < 0.5 * large && large < 1.5 * small
}

/// Whether `outer` holds `inner` (to 5 % of its radius) and is the larger.
fn encloses(outer: &DropCircle, inner: &DropCircle) -> bool {
    outer.radius_px > inner.radius_px
        && (outer.center - inner.center).length() + inner.radius_px < 1.05 * outer.radius_px
}

/// Coverage of the rim times a penalty for a fit worse than the model's typical 0.3 px.
fn score(r: &Refined) -> f64 {
    let quality = (-(r.rms_px / 0.6).powi(2)).exp();
    (r.coverage * quality).clamp(0.0, 1.0)
}
