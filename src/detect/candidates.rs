//! Where drops may be: a circular Hough transform on an image pyramid. Every edge pixel (a local maximum of
//! the Scharr gradient across the edge) votes along its gradient, both ways, for centres at each radius of
//! its pyramid level's range; a drop's rim, whatever its polarity or what it shows, points at its centre
//! from all around. Each octave of radii is searched at the pyramid level where it spans 12–24 px (at 6–12 px
//! the rim of a 27 px drop merged with the ring of sky just inside it and was missed), so the
//! whole range costs about as much as one octave at full resolution.

use super::border_votes::{outside_px, BorderVotes};
use crate::image_buf::LinearImage;
use glam::DVec2;
use image::{ImageBuffer, Luma};
use rayon::prelude::*;

/// A rough circle in full-resolution pixels and its Hough support (share of the rim that voted, ≈ 0–1).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Candidate {
    /// Centre, pixels.
    pub center: DVec2,
    /// Radius, pixels.
    pub radius_px: f64,
    /// Share of the circumference whose edge pixels point at the centre.
    pub support: f64,
}

pub(super) type Grey = ImageBuffer<Luma<f32>, Vec<f32>>;

/// Smallest radius searched at a pyramid level above the first, level pixels (the level spans 12–24 px).
const LEVEL_RADIUS: f64 = 12.0;
/// Spacing of the radii voted for, level px.
const RADIUS_STEP: f64 = 1.0;
/// Hough peaks weaker than this share of a full rim are not candidates.
const MIN_VOTES: f64 = 0.2;
/// A candidate needs edge pixels on this share of its circumference at its radius.
const MIN_SUPPORT: f64 = 0.25;
/// Side of the square tiles in which a band's blurred votes are computed only where a peak may be, px.
const TILE: usize = 16;
/// Radii voted together: a factor √2 (a drop's rim and the ring of sky at half its radius inside it fall in
/// different bands).
const BAND_RATIO: f64 = std::f64::consts::SQRT_2;
/// Each level also searches radii up to this factor above its octave, so a drop at an octave boundary is
/// found at both levels.
const OVERLAP: f64 = 1.25;

/// Candidates with radii in [`min_radius`, `max_radius`] px, strongest first. The levels, and each level's
/// bands of radii, are searched in parallel; the result does not depend on the thread count.
#[must_use]
pub fn find_candidates(image: &LinearImage, min_radius: f64, max_radius: f64) -> Vec<Candidate> {
    let (levels, searches) = level_searches(grey(image), min_radius, max_radius);
    let mut out: Vec<Candidate> = searches
        .par_iter()
        .flat_map_iter(|&(level, lo, hi)| {
            let scale = f64::from(1u32 << level);
            let offset = 0.5 * (scale - 1.0);
            level_candidates(&levels[level], lo / scale, hi / scale).into_iter().map(move |c| Candidate {
                center: c.center * scale + DVec2::splat(offset),
                radius_px: c.radius_px * scale,
                support: c.support,
            })
        })
        .collect();
    out.sort_by(|a, b| b.support.total_cmp(&a.support));
    out
}

/// The pyramid's levels (level k 2^k times coarser) and its searches (level, and the radii [lo, hi]
/// full-resolution px searched there): each octave at the level where it spans [`LEVEL_RADIUS`]–2
/// [`LEVEL_RADIUS`] px, up to [`OVERLAP`] beyond.
fn level_searches(first: Grey, min_radius: f64, max_radius: f64) -> (Vec<Grey>, Vec<(usize, f64, f64)>) {
    let mut levels = vec![first];
    let mut searches = Vec::new();
    let mut lo = min_radius;
    while let Some(level_image) = levels.last().filter(|l| l.width() >= 16 && l.height() >= 16) {
        let level = levels.len() - 1;
        let scale = f64::from(1u32 << level);
        let hi = (2.0 * LEVEL_RADIUS * scale).max(lo * 2.0).min(max_radius).max(lo);
        searches.push((level, lo, (hi * OVERLAP).min(max_radius)));
        if hi >= max_radius {
            break;
        }
        lo = hi;
        if lo >= LEVEL_RADIUS * scale * 2.0 {
            let next = half(level_image);
            levels.push(next);
        }
    }
    (levels, searches)
}

/// √ of the luminance (compresses highlights so a glint does not outvote a rim); invalid pixels are 0.
pub(super) fn grey(image: &LinearImage) -> Grey {
    let values = image
        .pixels
        .iter()
        .map(|p| {
            let l = 0.2126 * p[0] + 0.7152 * p[1] + 0.0722 * p[2];
            if p[3] >= 0.999 && l.is_finite() {
                l.max(0.0).sqrt()
            } else {
                0.0
            }
        })
        .collect();
    ImageBuffer::from_raw(image.width, image.height, values).unwrap_or_else(|| ImageBuffer::new(0, 0))
}

/// The 2 × 2 box average (pixel i of the result covers pixels 2i, 2i + 1).
pub(super) fn half(image: &Grey) -> Grey {
    let (w, h) = (image.width() as usize / 2, image.height() as usize / 2);
    let source = image.as_raw();
    let mut values = Vec::with_capacity(w * h);
    for y in 0..h {
        let (top, bottom) =
            (&source[2 * y * image.width() as usize..], &source[(2 * y + 1) * image.width() as usize..]);
        let (top, bottom) = (&top[..2 * w], &bottom[..2 * w]);
        values.extend(
            top.chunks_exact(2).zip(bottom.chunks_exact(2)).map(|(t, b)| 0.25 * (((t[0] + t[1]) + b[0]) + b[1])),
        );
    }
    ImageBuffer::from_raw(w as u32, h as u32, values).unwrap_or_else(|| ImageBuffer::new(0, 0))
}

/// Edge pixels of one level: position and unit gradient, thinned to local maxima across the edge.
fn edge_pixels(image: &Grey) -> Vec<(DVec2, DVec2)> {
    let (w, h) = (image.width() as usize, image.height() as usize);
    let smooth = gaussian_blur(image.as_raw(), (w, h), 0.8);
    let (gx, gy) = scharr(&smooth, (w, h));
    let mag: Vec<f32> = gx.iter().zip(&gy).map(|(x, y)| (x * x + y * y).sqrt()).collect();
    let median = kth_smallest(&mag, mag.len() / 2);
    let threshold = (4.0 * median).max(0.02 * 32.0);
    let mut out = Vec::new();
    for y in 1..h.saturating_sub(1) {
        for x in 1..w - 1 {
            let i = y * w + x;
            let m = mag[i];
            if m < threshold {
                continue;
            }
            let g = DVec2::new(f64::from(gx[i]), f64::from(gy[i])) / f64::from(m);
            // Non-maximum suppression along the gradient (nearest of the eight neighbours).
            let step = g.y.round() as isize * w as isize + g.x.round() as isize;
            if m >= mag[i.wrapping_add_signed(step)] && m > mag[i.wrapping_add_signed(-step)] {
                out.push((DVec2::new(x as f64, y as f64), g));
            }
        }
    }
    out
}

/// The `k`-th smallest of `values` (0-based, in `f32::total_cmp`'s order; `values` not empty), exactly what
/// `select_nth_unstable_by` gives, without copying them all: a histogram of the top 16 bits of each value's
/// order key finds the bucket holding rank `k`, and only that bucket's values are selected among.
fn kth_smallest(values: &[f32], k: usize) -> f32 {
    // The key orders as `total_cmp` does: negative values' bits flipped, positive ones' sign bit set.
    let key = |v: f32| {
        let bits = v.to_bits();
        if bits >> 31 == 1 {
            !bits
        } else {
            bits | 0x8000_0000
        }
    };
    let mut counts = vec![0usize; 1 << 16];
    for &v in values {
        counts[(key(v) >> 16) as usize] += 1;
    }
    let (mut bucket, mut below) = (0, 0);
    while below + counts[bucket] <= k {
        below += counts[bucket];
        bucket += 1;
    }
    let mut same: Vec<f32> = values.iter().copied().filter(|&v| (key(v) >> 16) as usize == bucket).collect();
    *same.select_nth_unstable_by(k - below, f32::total_cmp).1
}

/// The Scharr derivatives (x, y) of a `w` × `h` image, continued by its border pixels.
fn scharr(image: &[f32], (w, h): (usize, usize)) -> (Vec<f32>, Vec<f32>) {
    let (mut gx, mut gy) = (vec![0f32; w * h], vec![0f32; w * h]);
    for y in 0..h {
        let [a, b, c] = [y.saturating_sub(1), y, (y + 1).min(h - 1)].map(|r| &image[r * w..(r + 1) * w]);
        let (gx, gy) = (&mut gx[y * w..(y + 1) * w], &mut gy[y * w..(y + 1) * w]);
        let at = |x: usize, l: usize, r: usize| {
            let dx = 3.0 * (a[r] - a[l]) + 10.0 * (b[r] - b[l]) + 3.0 * (c[r] - c[l]);
            (dx, 3.0 * (c[l] - a[l]) + 10.0 * (c[x] - a[x]) + 3.0 * (c[r] - a[r]))
        };
        // The inner columns as slices shifted by one (vectorised), the two border columns continued.
        if w > 2 {
            let (al, ax, ar) = (&a[..w - 2], &a[1..w - 1], &a[2..]);
            let (bl, br) = (&b[..w - 2], &b[2..]);
            let (cl, cx, cr) = (&c[..w - 2], &c[1..w - 1], &c[2..]);
            for (i, (ox, oy)) in gx[1..w - 1].iter_mut().zip(&mut gy[1..w - 1]).enumerate() {
                *ox = 3.0 * (ar[i] - al[i]) + 10.0 * (br[i] - bl[i]) + 3.0 * (cr[i] - cl[i]);
                *oy = 3.0 * (cl[i] - al[i]) + 10.0 * (cx[i] - ax[i]) + 3.0 * (cr[i] - ar[i]);
            }
        }
        for x in [0, w - 1] {
            (gx[x], gy[x]) = at(x, x.saturating_sub(1), (x + 1).min(w - 1));
        }
    }
    (gx, gy)
}

/// A Gaussian blur of standard deviation `sigma` px of a `w` × `h` image, continued by its border pixels:
/// imageproc's `gaussian_blur_f32` (its kernel of radius ⌈2σ⌉, normalised), on plain rows.
fn gaussian_blur(image: &[f32], (w, h): (usize, usize), sigma: f32) -> Vec<f32> {
    let (mut across, mut out) = (Vec::new(), Vec::new());
    gaussian_blur_into(image, (w, h), sigma, (&mut across, &mut out));
    out
}

/// [`gaussian_blur`] into `out`, with `across` for the horizontal pass: both are cleared and refilled, so a
/// caller blurring many images of one size allocates (and the system zeroes) their memory once.
fn gaussian_blur_into(
    image: &[f32],
    (w, h): (usize, usize),
    sigma: f32,
    (across, out): (&mut Vec<f32>, &mut Vec<f32>),
) {
    let kernel = gaussian_kernel(sigma);
    let radius = kernel.len() / 2;
    across.clear();
    across.resize(w * h, 0.0);
    let inner = radius..w.saturating_sub(radius).max(radius);
    for (row, out) in image.chunks_exact(w).zip(across.chunks_exact_mut(w)) {
        // Tap by tap over the row's inner part (vectorised), then its margins with the border continued.
        for (i, k) in kernel.iter().enumerate() {
            for (o, v) in out[inner.clone()].iter_mut().zip(&row[i..]) {
                *o += k * v;
            }
        }
        for x in (0..inner.start.min(w)).chain(inner.end..w) {
            out[x] = kernel.iter().enumerate().map(|(i, k)| k * row[(x + i).saturating_sub(radius).min(w - 1)]).sum();
        }
    }
    out.clear();
    out.resize(w * h, 0.0);
    for (y, row) in out.chunks_exact_mut(w).enumerate() {
        for (i, k) in kernel.iter().enumerate() {
            let src = (y + i).saturating_sub(radius).min(h - 1);
            for (o, v) in row.iter_mut().zip(&across[src * w..(src + 1) * w]) {
                *o += k * v;
            }
        }
    }
}

/// imageproc's Gaussian kernel of standard deviation `sigma` px: radius ⌈2σ⌉, normalised.
pub(super) fn gaussian_kernel(sigma: f32) -> Vec<f32> {
    let radius = (2.0 * sigma).ceil() as usize;
    let mut kernel: Vec<f32> =
        (0..=2 * radius).map(|i| (-((i as f32 - radius as f32) / sigma).powi(2) / 2.0).exp()).collect();
    let sum: f32 = kernel.iter().sum();
    kernel.iter_mut().for_each(|k| *k /= sum);
    kernel
}

/// The unit-σ [`gaussian_blur`] of a band's votes (`w` × `h`, none negative) into `buffers.blurred`, computed
/// only in the [`TILE`]-px tiles where it may reach `floor`, with the same arithmetic (the same value to the
/// bit there); elsewhere `blurred` holds 0. A blurred vote is at most the largest vote within the kernel's
/// reach (the kernel sums to 1, to a few f32 roundings), so a tile whose neighbourhood holds no vote of
/// `floor` / 1.001 blurs to less than `floor`: most of a frame's tiles. Returns which tiles were computed.
fn blur_where_peaks_may_be(buffers: &mut VoteBuffers, (w, h): (usize, usize), floor: f64) -> &[bool] {
    let VoteBuffers { votes, across, blurred, active } = buffers;
    let kernel = gaussian_kernel(1.0);
    let radius = kernel.len() / 2;
    let (columns, rows) = (w.div_ceil(TILE), h.div_ceil(TILE));
    if blurred.len() != w * h || active.len() != columns * rows {
        (*blurred, *across, *active) = (vec![0.0; w * h], vec![0.0; w * h], vec![false; columns * rows]);
    }
    // The largest vote within the kernel's reach of each tile (its rows and columns `radius` px beyond):
    // column by column over the tile's rows (vectorised), then over its columns.
    let reach = |t: usize, n: usize| (t * TILE).saturating_sub(radius)..((t + 1) * TILE + radius).min(n);
    let mut largest = vec![0f32; w];
    for ty in 0..rows {
        largest.fill(0.0);
        for row in reach(ty, h).map(|y| &votes[y * w..(y + 1) * w]) {
            largest.iter_mut().zip(row).for_each(|(m, &v)| *m = if v > *m { v } else { *m });
        }
        let reaches = |tx: usize| {
            let m = largest[reach(tx, w)].iter().fold(0f32, |m, &v| if v > m { v } else { m });
            f64::from(m) * 1.001 >= floor
        };
        for tx in 0..columns {
            let (x0, x1) = (tx * TILE, ((tx + 1) * TILE).min(w));
            let (y0, y1) = (ty * TILE, ((ty + 1) * TILE).min(h));
            let was = active[ty * columns + tx];
            active[ty * columns + tx] = reaches(tx);
            if !active[ty * columns + tx] {
                if was {
                    (y0..y1).for_each(|y| blurred[y * w + x0..y * w + x1].fill(0.0));
                }
                continue;
            }
            // As `gaussian_blur_into`: each value the taps' products summed in tap order from 0, the border
            // continued.
            let inner = x0.max(radius)..x1.min(w.saturating_sub(radius)).max(x0.max(radius));
            for y in y0.saturating_sub(radius)..(y1 + radius).min(h) {
                let (row, out) = (&votes[y * w..(y + 1) * w], &mut across[y * w..(y + 1) * w]);
                // The first tap's product is the sum from 0 (votes are not negative).
                for (i, k) in kernel.iter().enumerate() {
                    let taps = out[inner.clone()].iter_mut().zip(&row[inner.start + i - radius..]);
                    if i == 0 {
                        taps.for_each(|(o, v)| *o = k * v);
                    } else {
                        taps.for_each(|(o, v)| *o += k * v);
                    }
                }
                for x in (x0..inner.start).chain(inner.end..x1) {
                    out[x] = kernel
                        .iter()
                        .enumerate()
                        .map(|(i, k)| k * row[(x + i).saturating_sub(radius).min(w - 1)])
                        .sum();
                }
            }
            for y in y0..y1 {
                let out = &mut blurred[y * w + x0..y * w + x1];
                for (i, k) in kernel.iter().enumerate() {
                    let src = (y + i).saturating_sub(radius).min(h - 1) * w;
                    let taps = out.iter_mut().zip(&across[src + x0..src + x1]);
                    if i == 0 {
                        taps.for_each(|(o, v)| *o = k * v);
                    } else {
                        taps.for_each(|(o, v)| *o += k * v);
                    }
                }
            }
        }
    }
    active
}

/// Candidates of radii [`lo`, `hi`) level pixels in one level, each band of radii (a factor [`BAND_RATIO`])
/// voted and searched for peaks on its own, so a drop's rim does not compete with the smaller rings inside it.
fn level_candidates(image: &Grey, lo: f64, hi: f64) -> Vec<Candidate> {
    let edges = edge_pixels(image);
    let (w, h) = (image.width() as usize, image.height() as usize);
    let grid = EdgeGrid::new(&edges, (w, h), hi * OVERLAP + 2.0);
    let mut bands = Vec::new();
    let mut band_lo = lo;
    while band_lo < hi {
        let band_hi = (band_lo * BAND_RATIO).min(hi);
        let top = if band_hi < hi { band_hi * OVERLAP.min(BAND_RATIO) } else { hi };
        bands.push((band_lo, top));
        band_lo = band_hi;
    }
    bands
        .par_iter()
        .map_init(VoteBuffers::default, |buffers, &(lo, hi)| band_candidates(&edges, &grid, (w, h), (lo, hi), buffers))
        .flat_map_iter(Vec::into_iter)
        .collect()
}

/// A band's votes and their blur (and its horizontal pass), kept from band to band of a level by each worker:
/// three frame-sized buffers, whose fresh allocation and zeroing cost as much as the voting.
#[derive(Default)]
struct VoteBuffers {
    votes: Vec<f32>,
    across: Vec<f32>,
    blurred: Vec<f32>,
    /// Which [`TILE`]-px tiles of `blurred` hold the last band's blur (the others hold 0).
    active: Vec<bool>,
}

/// The Hough peaks of radii [`lo`, `hi`] level px and each one's best radius there.
fn band_candidates(
    edges: &[(DVec2, DVec2)],
    grid: &EdgeGrid,
    (w, h): (usize, usize),
    (lo, hi): (f64, f64),
    buffers: &mut VoteBuffers,
) -> Vec<Candidate> {
    let steps = ((hi - lo) / RADIUS_STEP).ceil().max(1.0) as usize;
    // A full rim of radius d casts 2πd votes at its centre, one per radius step within the pixel's reach:
    // normalise to ≈ 1.
    let radii: Vec<(f64, f32)> = (0..=steps)
        .map(|k| lo + (hi - lo) * k as f64 / steps as f64)
        .map(|d| (d, (RADIUS_STEP / (std::f64::consts::TAU * d)) as f32))
        .collect();
    let window = lo.max(2.0) as usize;
    let mut border = BorderVotes::new((w, h), outside_px(hi), window);
    cast_votes(edges, &radii, (w, h), &mut buffers.votes, &mut border);
    let (columns, floor) = (w.div_ceil(TILE), MIN_VOTES * 0.5);
    let active = blur_where_peaks_may_be(buffers, (w, h), floor).to_vec();
    let votes = &buffers.blurred;
    // The bits of the least f32 at the floor: a value ≥ 0 reaches the floor when its bits reach these.
    let least = f32_at_least(floor).to_bits();
    let mut out = Vec::new();
    for y in 0..h {
        // Row by row as over the whole frame (the candidates' order is kept), in the tiles where a vote may
        // reach the floor (a pixel elsewhere is no peak and keeps none from being one), and only the tiles'
        // rows that do.
        let tiles = (0..columns).filter(|tx| active[(y / TILE) * columns + tx]);
        let spans = tiles.map(|tx| y * w + tx * TILE..y * w + ((tx + 1) * TILE).min(w));
        let reaching = spans.filter(|span| votes[span.clone()].iter().fold(0u32, |a, v| a.max(v.to_bits())) >= least);
        for x in reaching.flat_map(|span| span.start - y * w..span.end - y * w) {
            let v = votes[y * w + x];
            if f64::from(v) < floor || !is_peak(votes, (w, h), (x, y), window) {
                continue;
            }
            let centre = DVec2::new(x as f64, y as f64);
            if let Some((radius, support)) = best_radius(&grid.near(centre), centre, lo, hi) {
                out.push(Candidate { center: centre, radius_px: radius, support });
            }
        }
    }
    // And the centres outside the photo, after its own.
    out.extend(border.candidates((&buffers.votes, (w, h)), grid, (lo, hi), (floor, window)));
    out
}

/// Every edge pixel's votes along its gradient, both ways, at each of `radii` (distance, weight) into
/// `votes`, cleared to a `w` × `h` image first: at the nearest pixel (round half up) of each point within
/// the image; the points outside it into `border`.
fn cast_votes(
    edges: &[(DVec2, DVec2)],
    radii: &[(f64, f32)],
    (w, h): (usize, usize),
    votes: &mut Vec<f32>,
    border: &mut BorderVotes,
) {
    votes.clear();
    votes.resize(w * h, 0.0);
    let signed: Vec<(f64, f32)> =
        [-1.0, 1.0].iter().flat_map(|s| radii.iter().map(move |&(d, v)| (s * d, v))).collect();
    let (right, bottom) = (w as f64, h as f64);
    for (p, g) in edges {
        for &(d, weight) in &signed {
            // x > 0 is round(x) ≥ 0; below the width (an integer), its floor is too.
            let (x, y) = (p.x + d * g.x + 0.5, p.y + d * g.y + 0.5);
            if x > 0.0 && y > 0.0 && x < right && y < bottom {
                votes[y as u32 as usize * w + x as u32 as usize] += weight;
            } else {
                border.add(DVec2::new(x, y), weight);
            }
        }
    }
}

/// The least f32 whose value is at least `v` (> 0).
fn f32_at_least(v: f64) -> f32 {
    let nearest = v as f32;
    if f64::from(nearest) < v {
        f32::from_bits(nearest.to_bits() + 1)
    } else {
        nearest
    }
}

/// Whether (x, y) holds the largest vote of the `w` × `h` image within `window` px (ties broken by
/// position).
fn is_peak(votes: &[f32], (w, h): (usize, usize), (x, y): (usize, usize), window: usize) -> bool {
    // The eight neighbours first (the same answer, sooner): most pixels above the floor lie on a peak's slope.
    is_peak_within(votes, (w, h), (x, y), window.min(1)) && is_peak_within(votes, (w, h), (x, y), window)
}

/// [`is_peak`] over the pixels within `window` px.
fn is_peak_within(votes: &[f32], (w, h): (usize, usize), (x, y): (usize, usize), window: usize) -> bool {
    let v = votes[y * w + x];
    for yy in y.saturating_sub(window)..=(y + window).min(h - 1) {
        let row = &votes[yy * w..(yy + 1) * w];
        for (xx, &o) in row.iter().enumerate().take((x + window).min(w - 1) + 1).skip(x.saturating_sub(window)) {
            if o > v || (o == v && (yy, xx) < (y, x)) {
                return false;
            }
        }
    }
    true
}

/// The radius in [`lo`, `hi`] at which the most of the circumference has edge pixels pointing at `centre`,
/// and that share.
pub(super) fn best_radius(edges: &[&(DVec2, DVec2)], centre: DVec2, lo: f64, hi: f64) -> Option<(f64, f64)> {
    let bins = ((hi - lo).ceil() as usize + 3).max(3);
    let mut hist = vec![0.0f64; bins];
    for (p, g) in edges {
        let d = *p - centre;
        let r = d.length();
        if r < lo - 1.0 || r >= hi + 1.0 || r == 0.0 {
            continue;
        }
        if (d.dot(*g) / r).abs() > 0.85 {
            let bin = ((r - lo + 1.0).floor() as usize).min(bins - 1);
            hist[bin] += 1.0;
        }
    }
    let (best, share) = (1..bins - 1)
        .map(|i| {
            let r = lo - 1.0 + i as f64 + 0.5;
            (i, (hist[i - 1] * 0.5 + hist[i] + hist[i + 1] * 0.5) / (std::f64::consts::TAU * r.max(1.0)))
        })
        .max_by(|a, b| a.1.total_cmp(&b.1))?;
    let r = lo - 1.0 + best as f64 + 0.5;
    (share >= MIN_SUPPORT).then_some((r.clamp(lo, hi), share.min(1.0)))
}

/// Edge pixels binned in square cells, for the ones near a point.
pub(super) struct EdgeGrid<'a> {
    cell: f64,
    columns: usize,
    rows: usize,
    cells: Vec<Vec<&'a (DVec2, DVec2)>>,
}

impl<'a> EdgeGrid<'a> {
    fn new(edges: &'a [(DVec2, DVec2)], (w, h): (usize, usize), cell: f64) -> Self {
        let columns = (w as f64 / cell).ceil() as usize + 1;
        let rows = (h as f64 / cell).ceil() as usize + 1;
        let mut cells = vec![Vec::new(); columns * rows];
        for e in edges {
            let (cx, cy) = ((e.0.x / cell) as usize, (e.0.y / cell) as usize);
            cells[cy.min(rows - 1) * columns + cx.min(columns - 1)].push(e);
        }
        Self { cell, columns, rows, cells }
    }

    /// The edge pixels within one cell size of `p` (and some farther).
    pub(super) fn near(&self, p: DVec2) -> Vec<&'a (DVec2, DVec2)> {
        let (cx, cy) = ((p.x / self.cell) as i64, (p.y / self.cell) as i64);
        let mut out = Vec::new();
        for y in (cy - 1).max(0)..=(cy + 1).min(self.rows as i64 - 1) {
            for x in (cx - 1).max(0)..=(cx + 1).min(self.columns as i64 - 1) {
                out.extend_from_slice(&self.cells[y as usize * self.columns + x as usize]);
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_tiled_vote_blur_is_the_full_blur_bit_for_bit_wherever_it_may_reach_the_floor() {
        // Two bands in the same buffers (the second clears the first's tiles), on a frame that is no multiple
        // of the tile: faint votes everywhere, and a few clusters of strong ones, one at a corner.
        let (w, h, floor) = (70, 45, 0.1);
        let mut buffers = VoteBuffers::default();
        for (band, clusters) in [[(8, 6), (40, 30), (69, 44)], [(20, 20), (0, 0), (55, 10)]].iter().enumerate() {
            let mut votes: Vec<f32> = (0..w * h).map(|i| ((i * 7 + band) % 13) as f32 * 1e-3).collect();
            for &(cx, cy) in clusters {
                for (dx, dy) in [(0, 0), (1, 0), (0, 1), (-1, -1)] {
                    let (x, y) = ((cx + dx).clamp(0, w as i64 - 1) as usize, (cy + dy).clamp(0, h as i64 - 1) as usize);
                    votes[y * w + x] += 0.3;
                }
            }
            let full = gaussian_blur(&votes, (w, h), 1.0);
            buffers.votes = votes;
            let computed = blur_where_peaks_may_be(&mut buffers, (w, h), floor).iter().filter(|a| **a).count();
            assert!(computed > 0 && computed < w.div_ceil(TILE) * h.div_ceil(TILE), "band {band}: {computed} tiles");
            for (i, (tiled, exact)) in buffers.blurred.iter().zip(&full).enumerate() {
                let same = tiled.to_bits() == exact.to_bits();
                assert!(same || (*tiled == 0.0 && f64::from(*exact) < floor), "band {band} pixel {i}: {tiled} {exact}");
            }
            assert!(full.iter().any(|v| f64::from(*v) >= floor));
        }
    }

    #[test]
    fn the_bucketed_selection_is_select_nth_bit_for_bit() {
        // Duplicates, both zeros, negatives, one bucket holding most values, and a spread over many buckets.
        let mut state = 12345u64;
        let mut next = || {
            state = state.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1_442_695_040_888_963_407);
            (state >> 40) as f32 / (1u64 << 24) as f32
        };
        let mut values: Vec<f32> = (0..5000).map(|i| if i % 7 == 0 { 0.25 } else { 3.0 * next() - 1.0 }).collect();
        values.extend([0.0, -0.0, 0.0, f32::MIN_POSITIVE, -1e30, 1e30]);
        for k in [0, 1, 714, 2500, 3003, values.len() - 1] {
            let mut sorted = values.clone();
            let expected = *sorted.select_nth_unstable_by(k, f32::total_cmp).1;
            assert_eq!(kth_smallest(&values, k).to_bits(), expected.to_bits(), "rank {k}");
        }
    }
}
