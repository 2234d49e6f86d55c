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
        let (c, r) = (d.refined.circle.center, d.refined.circle.radius_px);
        let clash = kept.iter().any(|k| {
            let (kc, kr) = (k.refined.circle.center, k.refined.circle.radius_px);
            let gap = (c - kc).length();
            // The same drop found twice, or a circle inside (or around) a better drop.
            gap < 0.5 * r.max(kr) || gap + r.min(kr) < 1.05 * r.max(kr)
        });
        if !clash {
            kept.push(d);
        }
        if kept.len() >= config.max_drops {
            break;
        }
    }
    kept
}

/// Coverage of the rim times a penalty for a fit worse than the model's typical 0.3 px.
fn score(r: &Refined) -> f64 {
    let quality = (-(r.rms_px / 0.6).powi(2)).exp();
    (r.coverage * quality).clamp(0.0, 1.0)
}
