//! The checked values of scene files: newtypes that serde builds with `try_from`, so that a value out of
//! range is refused while the file is read, with the span of the value (the caller turns the span into
//! file:line:column and the key).

use serde::Deserialize;

/// A newtype of f64 that serde builds only from finite numbers passing `$ok`, else "`$must` (got x)".
macro_rules! checked_number {
    ($(#[$doc:meta])* $name:ident, $ok:expr, $must:literal) => {
        $(#[$doc])*
        #[derive(Clone, Copy, Debug, Default, Deserialize, PartialEq)]
        #[serde(try_from = "f64")]
        pub struct $name(pub f64);

        impl TryFrom<f64> for $name {
            type Error = String;
            fn try_from(x: f64) -> Result<Self, String> {
                let ok: fn(f64) -> bool = $ok;
                if x.is_finite() && ok(x) {
                    Ok(Self(x))
                } else {
                    Err(format!(concat!($must, " (got {})"), x))
                }
            }
        }
    };
}

checked_number!(
    /// A finite number > 0 (lengths, focal lengths).
    Positive,
    |x| x > 0.0,
    "must be a positive number"
);
checked_number!(
    /// A finite number ≥ 0 (times, f-numbers, thresholds, scales).
    NonNegative,
    |x| x >= 0.0,
    "must be a finite number ≥ 0"
);
checked_number!(
    /// An index of refraction: finite and > 1 (the one check, `optics::material::validate_ior`).
    Index,
    |x| crate::optics::material::validate_ior(x).is_ok(),
    "must be a finite number greater than 1"
);

/// A horizontal field of view in degrees, in (0, 180).
#[derive(Clone, Copy, Debug, Deserialize, PartialEq)]
#[serde(try_from = "f64")]
pub struct FieldOfViewDeg(pub f64);

impl TryFrom<f64> for FieldOfViewDeg {
    type Error = String;
    fn try_from(deg: f64) -> Result<Self, String> {
        let Positive(deg) = Positive::try_from(deg)?;
        if deg < 180.0 {
            Ok(Self(deg))
        } else {
            Err(format!("must be below 180 (got {deg})"))
        }
    }
}

/// A count in MIN..=MAX (`UNIT` names it in the message, e.g. " px").
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(try_from = "u32")]
pub struct Count<const MIN: u32, const MAX: u32>(pub u32);

impl<const MIN: u32, const MAX: u32> TryFrom<u32> for Count<MIN, MAX> {
    type Error = String;
    fn try_from(n: u32) -> Result<Self, String> {
        if (MIN..=MAX).contains(&n) {
            Ok(Self(n))
        } else if MIN == 0 {
            Err(format!("must be at most {MAX} (got {n})"))
        } else {
            Err(format!("must be from {MIN} to {MAX} (got {n})"))
        }
    }
}

/// Three finite numbers.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq)]
#[serde(try_from = "[f64; 3]")]
pub struct Finite3(pub [f64; 3]);

impl TryFrom<[f64; 3]> for Finite3 {
    type Error = String;
    fn try_from(v: [f64; 3]) -> Result<Self, String> {
        if v.iter().all(|c| c.is_finite()) {
            Ok(Self(v))
        } else {
            Err(format!("must be three finite numbers (got {v:?})"))
        }
    }
}

/// A point in front of the camera: finite, z > 0 (mm).
#[derive(Clone, Copy, Debug, Deserialize, PartialEq)]
#[serde(try_from = "[f64; 3]")]
pub struct InFront(pub [f64; 3]);

impl TryFrom<[f64; 3]> for InFront {
    type Error = String;
    fn try_from(c: [f64; 3]) -> Result<Self, String> {
        if c.iter().all(|v| v.is_finite()) && c[2] > 0.0 {
            Ok(Self(c))
        } else {
            Err("must be finite and in front of the camera (z > 0)".into())
        }
    }
}

/// A radiance: three finite numbers ≥ 0.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq)]
#[serde(try_from = "[f32; 3]")]
pub struct Radiance(pub [f32; 3]);

impl TryFrom<[f32; 3]> for Radiance {
    type Error = String;
    fn try_from(rgb: [f32; 3]) -> Result<Self, String> {
        if rgb.iter().all(|v| v.is_finite() && *v >= 0.0) {
            Ok(Self(rgb))
        } else {
            Err(format!("must be three non-negative numbers (got {rgb:?})"))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_value_refuses_what_is_out_of_range() {
        assert_eq!(Positive::try_from(2.0), Ok(Positive(2.0)));
        assert!(Positive::try_from(0.0).unwrap_err().contains("positive"));
        assert!(Positive::try_from(f64::NAN).is_err() && Positive::try_from(f64::INFINITY).is_err());
        assert_eq!(NonNegative::try_from(0.0), Ok(NonNegative(0.0)));
        assert!(NonNegative::try_from(-1e-9).is_err() && NonNegative::try_from(f64::NAN).is_err());
        assert!(Index::try_from(1.0).is_err() && Index::try_from(1.333).is_ok());
        assert!(FieldOfViewDeg::try_from(180.0).unwrap_err().contains("below 180"));
        assert!(FieldOfViewDeg::try_from(-5.0).unwrap_err().contains("positive"));
        assert!(Count::<1, 4096>::try_from(0).unwrap_err().contains("from 1 to 4096"));
        assert!(Count::<0, 50>::try_from(51).unwrap_err().contains("at most 50"));
        assert!(Finite3::try_from([0.0, f64::NAN, 1.0]).is_err());
        assert!(InFront::try_from([0.0, 0.0, 0.0]).is_err() && InFront::try_from([0.0, 0.0, 1.0]).is_ok());
        assert!(Radiance::try_from([1.0, -1.0, 0.0]).is_err() && Radiance::try_from([0.0; 3]).is_ok());
    }
}
