//! The sRGB transfer function (IEC 61966-2-1): code values in [0, 1] to linear light and back.
//!
//! Undistortion divides radiance by the drop's transmittance, which is only meaningful in linear light, so
//! 8- and 16-bit inputs are decoded with [`srgb_to_linear`] first and outputs re-encoded with
//! [`linear_to_srgb`]. EXR and HDR files are linear already and skip both.

/// Decodes one sRGB-encoded value in [0, 1] to linear light. Values outside [0, 1] are clamped.
#[must_use]
pub fn srgb_to_linear(encoded: f32) -> f32 {
    let c = encoded.clamp(0.0, 1.0);
    if c <= 0.040_45 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

/// Encodes one linear value to sRGB in [0, 1]. Values outside [0, 1] (and NaN) are clamped first.
#[must_use]
pub fn linear_to_srgb(linear: f32) -> f32 {
    let l = if linear.is_nan() { 0.0 } else { f64::from(linear.clamp(0.0, 1.0)) };
    // In f64 so that 1 encodes to exactly 1 (1.055 − 0.055 is not 1 in f32).
    let encoded = if l <= 0.003_130_8 { l * 12.92 } else { 1.055 * l.powf(1.0 / 2.4) - 0.055 };
    encoded as f32
}

/// A 256-entry table of [`srgb_to_linear`] for 8-bit code values.
#[must_use]
pub fn srgb8_to_linear_table() -> [f32; 256] {
    let mut table = [0.0; 256];
    for (code, entry) in table.iter_mut().enumerate() {
        *entry = srgb_to_linear(code as f32 / 255.0);
    }
    table
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trips_every_16_bit_code() {
        for code in 0..=65535u32 {
            let e = code as f32 / 65535.0;
            let back = linear_to_srgb(srgb_to_linear(e));
            assert!((back - e).abs() < 2e-6, "code {code}: {e} -> {back}");
        }
    }

    #[test]
    fn matches_the_standard_at_known_points() {
        // sRGB 0.5 is 21.4 % linear; the two pieces meet continuously at the threshold.
        assert!((srgb_to_linear(0.5) - 0.214_041).abs() < 1e-6);
        let below = 0.040_45_f32 / 12.92;
        let above = ((0.040_45_f32 + 0.055) / 1.055).powf(2.4);
        assert!((below - above).abs() < 1e-6);
        assert_eq!(srgb_to_linear(0.0), 0.0);
        assert_eq!(srgb_to_linear(1.0), 1.0);
    }

    #[test]
    fn clamps_out_of_range_and_nan() {
        assert_eq!(linear_to_srgb(f32::NAN), 0.0);
        assert_eq!(linear_to_srgb(-3.0), 0.0);
        assert_eq!(linear_to_srgb(7.0), 1.0);
    }
}
