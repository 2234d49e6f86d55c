//! 8-bit sRGB codes of linear values by a threshold table: the same code as rounding
//! [`linear_to_srgb`]`(x) · 255`, without its `powf`.
//!
//! The code of x is the number of thresholds at or below x, where threshold k (1 ≤ k ≤ 255) is the smallest
//! f32 whose rounded code is k, found by bisecting the f32 bit patterns of [0, 1] (which are ordered like the
//! values) over the direct formula, which is monotone. A lookup by x's top bits gives the code at the start of
//! its bucket, and one comparison with the next threshold the code. The tests compare both ways at every
//! threshold, its neighbour below, and a sweep over f32 bit patterns in [0, 1].

use crate::radiometry::srgb::{linear_to_srgb, srgb_to_linear};
use std::sync::OnceLock;

/// The linear value of every 16-bit sRGB code, [`srgb_to_linear`]`(code / 65535)` (built on first use, 256 KiB,
/// 65,536 `powf`s): decoding a 16-bit 640×480 frame looks up 921,600 samples instead of computing them.
#[must_use]
pub fn srgb16_to_linear_table() -> &'static [f32] {
    static TABLE: OnceLock<Vec<f32>> = OnceLock::new();
    TABLE.get_or_init(|| (0..=u16::MAX).map(|v| srgb_to_linear(f32::from(v) / 65535.0)).collect())
}

/// The direct 8-bit code: `linear_to_srgb(x)` (clamped, NaN as 0) times 255, rounded.
#[must_use]
pub fn srgb8_code_direct(linear: f32) -> u8 {
    (linear_to_srgb(linear) * 255.0).round() as u8
}

/// The 8-bit sRGB codes by table, equal to [`srgb8_code_direct`] for every f32 (NaN and values below 0 give
/// 0, values above 1 give 255); the two tables are fetched once, so that a loop over pixels keeps them at hand.
#[derive(Clone, Copy, Debug)]
pub struct Srgb8Codes {
    buckets: &'static [u8; BUCKETS + 1],
    thresholds: &'static [f32; 256],
}

impl Srgb8Codes {
    /// The tables (built on first use).
    #[must_use]
    pub fn get() -> Self {
        Self { buckets: buckets(), thresholds: thresholds() }
    }

    /// The 8-bit sRGB code of `linear`, without a branch: the value clamped to [0, 1] (NaN, −0 and
    /// negatives fail `> 0` and become 0, as the direct formula gives them code 0), the code at the start of
    /// its bucket (1.0 has a bucket of its own, code 255), plus one if the value reaches the next threshold
    /// (the threshold after 255 is +∞).
    #[inline]
    #[must_use]
    pub fn code(&self, linear: f32) -> u8 {
        let x = if linear > 0.0 { linear.min(1.0) } else { 0.0 };
        let code = self.buckets[((x.to_bits() >> BUCKET_SHIFT) as usize).min(BUCKETS)];
        code + u8::from(x >= self.thresholds[usize::from(code)])
    }
}

/// The f32 bit patterns of [0, 1) fall into 2¹⁵ buckets by their top bits; each holds at most one threshold
/// (the widest bucket, [1 − 2⁻⁸, 1), spans under a quarter of a code; asserted when the table is built).
const BUCKET_SHIFT: u32 = 15;

/// The number of buckets of [0, 1); 1.0 itself is the one after them.
const BUCKETS: usize = (0x3F80_0000 >> BUCKET_SHIFT) as usize;

/// The code at the start of each bucket, then 255 for 1.0.
fn buckets() -> &'static [u8; BUCKETS + 1] {
    static TABLE: OnceLock<Box<[u8; BUCKETS + 1]>> = OnceLock::new();
    TABLE.get_or_init(|| {
        let code_at = |bits: u32| thresholds()[..255].partition_point(|&t| t <= f32::from_bits(bits)) as u8;
        let mut table = Box::new([255u8; BUCKETS + 1]);
        for (b, slot) in table[..BUCKETS].iter_mut().enumerate() {
            let (first, last) = ((b as u32) << BUCKET_SHIFT, (((b as u32) + 1) << BUCKET_SHIFT) - 1);
            let code = code_at(first);
            assert!(code_at(last) <= code.saturating_add(1), "bucket {b} holds two thresholds");
            *slot = code;
        }
        table
    })
}

/// Thresholds 1 to 255, ascending, then +∞ (no code after 255).
fn thresholds() -> &'static [f32; 256] {
    static TABLE: OnceLock<[f32; 256]> = OnceLock::new();
    TABLE.get_or_init(|| {
        let mut table = [f32::INFINITY; 256];
        for (i, t) in table[..255].iter_mut().enumerate() {
            *t = first_with_code(i as u8 + 1);
        }
        table
    })
}

/// The smallest f32 in [0, 1] whose direct code is at least `code` (≥ 1).
fn first_with_code(code: u8) -> f32 {
    // Non-negative f32s are ordered like their bit patterns.
    let (mut below, mut at) = (0u32, 1.0f32.to_bits());
    while at - below > 1 {
        let mid = below + (at - below) / 2;
        if srgb8_code_direct(f32::from_bits(mid)) >= code {
            at = mid;
        } else {
            below = mid;
        }
    }
    f32::from_bits(at)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_16_bit_table_is_the_formula_at_every_code() {
        let table = srgb16_to_linear_table();
        assert_eq!(table.len(), 65536);
        for (code, &v) in table.iter().enumerate() {
            assert_eq!(v.to_bits(), srgb_to_linear(code as f32 / 65535.0).to_bits(), "code {code}");
        }
    }

    #[test]
    fn every_threshold_and_the_value_below_it_get_the_direct_code() {
        for (i, &t) in thresholds()[..255].iter().enumerate() {
            let code = i as u8 + 1;
            assert_eq!(srgb8_code_direct(t), code, "threshold {t}");
            assert_eq!(Srgb8Codes::get().code(t), code, "threshold {t}");
            let below = f32::from_bits(t.to_bits() - 1);
            assert_eq!(srgb8_code_direct(below), code - 1, "below {t}");
            assert_eq!(Srgb8Codes::get().code(below), code - 1, "below {t}");
        }
    }

    #[test]
    fn a_sweep_over_f32_bit_patterns_agrees_with_the_direct_code() {
        // Every 997th pattern of [0, 1] (about a million values) and the out-of-range cases.
        let mut checked = 0;
        for bits in (0..=1.0f32.to_bits()).step_by(997) {
            let x = f32::from_bits(bits);
            assert_eq!(Srgb8Codes::get().code(x), srgb8_code_direct(x), "{x}");
            checked += 1;
        }
        assert!(checked > 1_000_000);
        for x in [f32::NAN, -1.0, -0.0, 1.0, 1.5, f32::INFINITY, f32::NEG_INFINITY] {
            assert_eq!(Srgb8Codes::get().code(x), srgb8_code_direct(x), "{x}");
        }
        assert_eq!(
            (Srgb8Codes::get().code(0.0), Srgb8Codes::get().code(1.0), Srgb8Codes::get().code(f32::NAN)),
            (0, 255, 0)
        );
    }
}
