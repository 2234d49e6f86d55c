//! The Hough votes for centres outside the photo: a drop cut by the border to less than half its rim has its
//! centre beyond it, where the votes of [`super::candidates`] (an accumulator the photo's size) were dropped.
//! The bundled sample cut to its top 190 rows (46 % of its rim in view, its centre 17 px below the bottom) had
//! no candidate within the coarse stage's reach: the nearest peak lay on the last row, 36 px too small.
//!
//! The votes beyond each border, up to [`outside_px`] of a band's largest radius, are kept in a band of
//! pixels about the photo, with the photo's own votes within a few pixels of its border copied in; its peaks
//! outside the photo are candidates as the photo's own. The photo's votes, their blur and its peaks are not
//! touched: a photo with no drop at its border gives the same candidates, and a few more outside it.

use super::candidates::{best_radius, gaussian_kernel, Candidate, EdgeGrid};
use super::one_pass::MIN_IN_VIEW;
use glam::DVec2;

/// How far beyond the photo's border centres are voted for, level px, in a band of radii up to `hi`: a circle
/// whose centre lies d beyond one border has acos(d/r)/π of its rim in the photo, and the one-pass fit takes a
/// rim with [`MIN_IN_VIEW`] of it in view, d = r cos(π · [`MIN_IN_VIEW`]) = 0.31 r.
#[must_use]
pub(super) fn outside_px(hi: f64) -> usize {
    (hi * (std::f64::consts::PI * MIN_IN_VIEW).cos()).ceil() as usize
}

/// The votes of the pixels of the photo grown by `outside` px on every side (`width` × `height`), kept only
/// within `depth` px of the grown photo's border: the centres outside the photo, and the photo's own pixels
/// that a peak outside it is compared with and blurred from.
pub(super) struct BorderVotes {
    outside: usize,
    depth: usize,
    width: usize,
    height: usize,
    /// Whether the band covers the whole grown photo (a photo less than twice `depth` across).
    whole: bool,
    votes: Vec<f32>,
}

impl BorderVotes {
    /// No votes about a `w` × `h` photo, `outside` px beyond it, peaks compared within `window` px.
    pub(super) fn new((w, h): (usize, usize), outside: usize, window: usize) -> Self {
        let (width, height) = (w + 2 * outside, h + 2 * outside);
        // The peaks' neighbours within `window`, and the blur's reach (2 px) about them.
        let depth = outside + window + 3;
        let whole = 2 * depth >= width.min(height);
        let len = if whole { width * height } else { 2 * depth * width + 2 * depth * (height - 2 * depth) };
        Self { outside, depth, width, height, whole, votes: vec![0.0; len] }
    }

    /// The index in `votes` of grown pixel (x, y); `None` off the band.
    fn index(&self, x: usize, y: usize) -> Option<usize> {
        let (d, w, h) = (self.depth, self.width, self.height);
        if x >= w || y >= h {
            return None;
        }
        if self.whole || y < d {
            return Some(y * w + x);
        }
        if y >= h - d {
            return Some((y - (h - 2 * d)) * w + x);
        }
        let row = 2 * d * w + (y - d) * 2 * d;
        if x < d {
            Some(row + x)
        } else if x >= w - d {
            Some(row + d + x - (w - d))
        } else {
            None
        }
    }

    /// Adds `weight` to the vote at `p` (photo px, rounded as the photo's votes are: half up), when it lies
    /// outside the photo and within the band.
    pub(super) fn add(&mut self, p: DVec2, weight: f32) {
        // The photo's votes take the pixel floor(v) for v > 0 (a vote at exactly 0 is dropped there): the
        // pixel below for v ≤ 0.
        let cell = |v: f64| if v > 0.0 { v.floor() } else { v.ceil() - 1.0 } + self.outside as f64;
        let (x, y) = (cell(p.x), cell(p.y));
        if x >= 0.0 && y >= 0.0 {
            if let Some(i) = self.index(x as usize, y as usize) {
                self.votes[i] += weight;
            }
        }
    }

    /// Copies the photo's own votes (`w` × `h`) into the band.
    fn copy_photo(&mut self, votes: &[f32], (w, h): (usize, usize)) {
        let m = self.outside;
        for (x, y) in ring((self.width, self.height), self.depth) {
            let inside = x >= m && y >= m && x < m + w && y < m + h;
            if let Some(i) = self.index(x, y).filter(|_| inside) {
                self.votes[i] = votes[(y - m) * w + x - m];
            }
        }
    }

    /// The grown pixel of index `i` in `votes` (the inverse of [`Self::index`]).
    fn pixel(&self, i: usize) -> (usize, usize) {
        let (d, w, h) = (self.depth, self.width, self.height);
        if self.whole || i < d * w {
            return (i % w, i / w);
        }
        if i < 2 * d * w {
            return (i % w, h - 2 * d + i / w);
        }
        let (row, k) = ((i - 2 * d * w) / (2 * d), (i - 2 * d * w) % (2 * d));
        (if k < d { k } else { w - 2 * d + k }, d + row)
    }

    /// The raw vote at grown pixel (x, y), continued by the grown photo's border; 0 off the band.
    fn vote(&self, x: i64, y: i64) -> f32 {
        let clamp = |v: i64, n: usize| v.clamp(0, n as i64 - 1) as usize;
        self.index(clamp(x, self.width), clamp(y, self.height)).map_or(0.0, |i| self.votes[i])
    }

    /// The unit-σ Gaussian blur of the votes at grown pixel (x, y) (the photo's kernel, its border
    /// continued).
    fn blurred(&self, kernel: &[f32], (x, y): (i64, i64)) -> f32 {
        let r = (kernel.len() / 2) as i64;
        let across = |yy: i64| -> f32 { (-r..=r).zip(kernel).map(|(dx, k)| k * self.vote(x + dx, yy)).sum() };
        (-r..=r).zip(kernel).map(|(dy, k)| k * across(y + dy)).sum()
    }

    /// The candidates whose centres lie outside the photo (`votes`, `w` × `h`, its own votes): pixels of the
    /// band beyond the photo whose blurred vote reaches `floor` and is the largest within `window` px (ties
    /// broken by position, as the photo's peaks), each with its best radius in [`lo`, `hi`] level px among
    /// `grid`'s edges. A blurred vote reaches the floor only within the kernel's reach of a vote that does
    /// (the kernel sums to 1): only there is it computed, and only when a vote outside the photo does (most
    /// bands of a photo with no drop at its border have none).
    pub(super) fn candidates(
        &mut self,
        (votes, (w, h)): (&[f32], (usize, usize)),
        grid: &EdgeGrid,
        (lo, hi): (f64, f64),
        (floor, window): (f64, usize),
    ) -> Vec<Candidate> {
        let strong = |v: f32| f64::from(v) * 1.001 >= floor;
        if !self.votes.iter().any(|&v| strong(v)) {
            return Vec::new();
        }
        self.copy_photo(votes, (w, h));
        let kernel = gaussian_kernel(1.0);
        let r = kernel.len() / 2;
        let (m, gw, gh) = (self.outside, self.width, self.height);
        // The pixels within the kernel's reach of a strong vote.
        let mut near = vec![false; self.votes.len()];
        for i in (0..self.votes.len()).filter(|&i| strong(self.votes[i])) {
            let (x, y) = self.pixel(i);
            for yy in y.saturating_sub(r)..=(y + r).min(gh - 1) {
                for xx in x.saturating_sub(r)..=(x + r).min(gw - 1) {
                    if let Some(j) = self.index(xx, yy) {
                        near[j] = true;
                    }
                }
            }
        }
        let mut memo: Vec<Option<f32>> = vec![None; self.votes.len()];
        let mut at = |x: usize, y: usize| -> f32 {
            let Some(i) = self.index(x, y).filter(|&i| near[i]) else { return 0.0 };
            *memo[i].get_or_insert_with(|| self.blurred(&kernel, (x as i64, y as i64)))
        };
        let outside = |x: usize, y: usize| x < m || y < m || x >= gw - m || y >= gh - m;
        let mut peaks = Vec::new();
        for i in (0..self.votes.len()).filter(|&i| near[i]) {
            let (x, y) = self.pixel(i);
            if !outside(x, y) {
                continue;
            }
            let v = at(x, y);
            if f64::from(v) < floor {
                continue;
            }
            let mut peak = true;
            'window: for yy in y.saturating_sub(window)..=(y + window).min(gh - 1) {
                for xx in x.saturating_sub(window)..=(x + window).min(gw - 1) {
                    let o = at(xx, yy);
                    if o > v || (o == v && (yy, xx) < (y, x)) {
                        peak = false;
                        break 'window;
                    }
                }
            }
            if peak {
                peaks.push((y, x));
            }
        }
        // Row by row, as the photo's peaks.
        peaks.sort_unstable();
        peaks
            .into_iter()
            .filter_map(|(y, x)| {
                let centre = DVec2::new(x as f64 - m as f64, y as f64 - m as f64);
                let (radius, support) = best_radius(&grid.near(centre), centre, lo, hi)?;
                Some(Candidate { center: centre, radius_px: radius, support })
            })
            .collect()
    }
}

/// The pixels of a `w` × `h` image within `depth` px of its border, row by row.
fn ring((w, h): (usize, usize), depth: usize) -> impl Iterator<Item = (usize, usize)> {
    (0..h).flat_map(move |y| {
        let full = y < depth || y + depth >= h || 2 * depth >= w;
        let (left, right) = if full { (w, w) } else { (depth, w - depth) };
        (0..left).chain(right..w).map(move |x| (x, y))
    })
}
