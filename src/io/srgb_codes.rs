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
    buckets: &'static [u8],
    thresholds: &'static [f32; 255],
}

impl Srgb8Codes {
    /// The tables (built on first use).
    #[must_use]
    pub fn get() -> Self {
        Self { buckets: buckets(), thresholds: thresholds() }
    }

    /// The 8-bit sRGB code of `linear`.
    #[inline]
    #[must_use]
    pub fn code(&self, linear: f32) -> u8 {
        // NaN, −0 and negatives fail `> 0` and get code 0, as the direct formula gives them.
        if !(linear > 0.0) {
            return 0;
        }
        if linear >= 1.0 {
            return 255;
        }
        let code = self.buckets[(linear.to_bits() >> BUCKET_SHIFT) as usize];
        code + u8::from(code < 255 && linear >= self.thresholds[usize::from(code)])
    }
}

/// The f32 bit patterns of [0, 1) fall into 2¹⁵ buckets by their top bits; each holds at most one threshold
/// (the widest bucket, [1 − 2⁻⁸, 1), spans under a quarter of a code; asserted when the table is built).
const BUCKET_SHIFT: u32 = 15;

/// The code at the start of each bucket.
fn buckets() -> &'static [u8] {
    static TABLE: OnceLock<Vec<u8>> = OnceLock::new();
    TABLE.get_or_init(|| {
        let count = (1.0f32.to_bits() >> BUCKET_SHIFT) as usize;
        let code_at = |bits: u32| thresholds().partition_point(|&t| t <= f32::from_bits(bits)) as u8;
        (0..count)
            .map(|b| {
                let (first, last) = ((b as u32) << BUCKET_SHIFT, (((b as u32) + 1) << BUCKET_SHIFT) - 1);
                let code = code_at(first);
                assert!(code_at(last) <= code.saturating_add(1), "bucket {b} holds two thresholds");
                code
            })
            .collect()
    })
}

/// Thresholds 1 to 255, ascending.
fn thresholds() -> &'static [f32; 255] {
    static TABLE: OnceLock<[f32; 255]> = OnceLock::new();
    TABLE.get_or_init(|| {
        let mut table = [0.0; 255];
        for (i, t) in table.iter_mut().enumerate() {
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
        for (i, &t) in thresholds().iter().enumerate() {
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
