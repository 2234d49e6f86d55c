//! The camera facts in an image's EXIF block that the lens model can use: focal length, its 35 mm
//! equivalent and the sensor's pixel pitch (focal-plane resolution), plus make and model for reports.
//!
//! The block is found by `kamadak-exif` in the container itself (JPEG APP1, PNG eXIf, TIFF IFDs), so one
//! path serves every format. EXIF is advisory: a missing or garbled block, or a field that is zero,
//! negative or not finite, simply leaves the corresponding value `None`.

use std::io::Cursor;

use ::exif::{Exif, In, Reader, Tag, Value};

/// Camera facts read from EXIF; every field is `None` when absent or not a positive finite number.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ExifCamera {
    /// `FocalLength`: the lens focal length in mm.
    pub focal_length_mm: Option<f64>,
    /// `FocalLengthIn35mmFilm`: the focal length in mm that gives the same field of view on a 36 × 24 mm frame.
    pub focal_length_35mm: Option<f64>,
    /// `FocalPlaneXResolution` and `FocalPlaneYResolution` in pixels per mm on the sensor, converted with
    /// `FocalPlaneResolutionUnit` (2 inch, the EXIF default when absent; 3 cm; 4 mm; 5 µm). Y falls back
    /// to X (square pixels) when only X is given.
    pub focal_plane_px_per_mm: Option<(f64, f64)>,
    /// `Make`: the camera manufacturer, trimmed.
    pub make: Option<String>,
    /// `Model`: the camera model, trimmed.
    pub model: Option<String>,
}

impl ExifCamera {
    /// Reads the camera facts from a whole image file (JPEG, PNG, TIFF, HEIF or WebP container, or a bare
    /// TIFF-structured EXIF block). Anything unreadable yields the default (all `None`).
    #[must_use]
    pub fn from_container(bytes: &[u8]) -> Self {
        Reader::new()
            .read_from_container(&mut Cursor::new(bytes))
            .map(|exif| Self::from_exif(&exif))
            .unwrap_or_default()
    }

    fn from_exif(exif: &Exif) -> Self {
        let number = |tag| exif.get_field(tag, In::PRIMARY).and_then(|f| positive(&f.value));
        let text = |tag| exif.get_field(tag, In::PRIMARY).and_then(|f| ascii(&f.value));

        // Pixels per unit to pixels per mm; unit 1 ("no absolute unit") and unknown units give nothing.
        let mm_per_unit = match exif.get_field(Tag::FocalPlaneResolutionUnit, In::PRIMARY) {
            None => Some(25.4),
            Some(f) => match f.value.get_uint(0) {
                Some(2) => Some(25.4),
                Some(3) => Some(10.0),
                Some(4) => Some(1.0),
                Some(5) => Some(1e-3),
                _ => None,
            },
        };
        let focal_plane_px_per_mm = mm_per_unit.and_then(|mm| {
            let x = number(Tag::FocalPlaneXResolution)?;
            let y = number(Tag::FocalPlaneYResolution).unwrap_or(x);
            Some((x / mm, y / mm))
        });

        Self {
            focal_length_mm: number(Tag::FocalLength),
            focal_length_35mm: number(Tag::FocalLengthIn35mmFilm),
            focal_plane_px_per_mm,
            make: text(Tag::Make),
            model: text(Tag::Model),
        }
    }
}

/// The first element of a numeric field, if it is a positive finite number.
fn positive(value: &Value) -> Option<f64> {
    let v = match value {
        Value::Rational(r) => r.first()?.to_f64(),
        Value::SRational(r) => r.first()?.to_f64(),
        Value::Float(f) => f64::from(*f.first()?),
        Value::Double(d) => *d.first()?,
        other => f64::from(other.get_uint(0)?),
    };
    (v.is_finite() && v > 0.0).then_some(v)
}

/// The first string of an ASCII field, trimmed of padding; `None` when empty.
fn ascii(value: &Value) -> Option<String> {
    let Value::Ascii(strings) = value else { return None };
    let text = String::from_utf8_lossy(strings.first()?);
    let text = text.trim_matches(|c: char| c.is_whitespace() || c == '\0');
    (!text.is_empty()).then(|| text.to_owned())
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use ::exif::experimental::Writer;
    use ::exif::{Field, Rational};

    /// A field in the primary IFD.
    pub(crate) fn field(tag: Tag, value: Value) -> Field {
        Field { tag, ifd_num: In::PRIMARY, value }
    }

    /// A TIFF-structured EXIF block (the payload of a JPEG APP1 segment after `Exif\0\0`).
    pub(crate) fn exif_block(fields: &[Field]) -> Vec<u8> {
        let mut writer = Writer::new();
        for f in fields {
            writer.push_field(f);
        }
        let mut out = Cursor::new(Vec::new());
        writer.write(&mut out, false).expect("EXIF writer");
        out.into_inner()
    }

    /// The fields of a typical phone photo: 4.25 mm lens, 26 mm equivalent, 1.4 µm pixels.
    pub(crate) fn phone_fields() -> Vec<Field> {
        vec![
            field(Tag::FocalLength, Value::Rational(vec![Rational { num: 425, denom: 100 }])),
            field(Tag::FocalLengthIn35mmFilm, Value::Short(vec![26])),
            // 714.285 px per mm, written per cm.
            field(Tag::FocalPlaneXResolution, Value::Rational(vec![Rational { num: 50_000, denom: 7 }])),
            field(Tag::FocalPlaneYResolution, Value::Rational(vec![Rational { num: 50_000, denom: 7 }])),
            field(Tag::FocalPlaneResolutionUnit, Value::Short(vec![3])),
            field(Tag::Make, Value::Ascii(vec![b"Acme ".to_vec()])),
            field(Tag::Model, Value::Ascii(vec![b"Droplet 1".to_vec()])),
        ]
    }

    #[test]
    fn reads_focal_fields_and_converts_the_focal_plane_unit() {
        let camera = ExifCamera::from_container(&exif_block(&phone_fields()));
        assert_eq!(camera.focal_length_mm, Some(4.25));
        assert_eq!(camera.focal_length_35mm, Some(26.0));
        let (x, y) = camera.focal_plane_px_per_mm.expect("focal plane resolution");
        let expected = 50_000.0 / 7.0 / 10.0;
        assert!((x - expected).abs() < 1e-9 && (y - expected).abs() < 1e-9, "{x}, {y} vs {expected}");
        assert_eq!(camera.make.as_deref(), Some("Acme"));
        assert_eq!(camera.model.as_deref(), Some("Droplet 1"));
    }

    #[test]
    fn every_resolution_unit_gives_pixels_per_mm() {
        // 1000 px per unit: inch, cm, mm, µm; unit 1 has no absolute size.
        for (unit, expected) in
            [(2, Some(1000.0 / 25.4)), (3, Some(100.0)), (4, Some(1000.0)), (5, Some(1e6)), (1, None)]
        {
            let block = exif_block(&[
                field(Tag::FocalPlaneXResolution, Value::Rational(vec![Rational { num: 1000, denom: 1 }])),
                field(Tag::FocalPlaneResolutionUnit, Value::Short(vec![unit])),
            ]);
            let got = ExifCamera::from_container(&block).focal_plane_px_per_mm;
            match (got, expected) {
                (Some((x, y)), Some(e)) => assert!((x - e).abs() < 1e-9 * e && x == y, "unit {unit}: {x}, {y}"),
                (None, None) => {}
                _ => panic!("unit {unit}: got {got:?}, expected {expected:?}"),
            }
        }
    }

    #[test]
    fn rejects_zero_and_undefined_values() {
        let block = exif_block(&[
            field(Tag::FocalLength, Value::Rational(vec![Rational { num: 0, denom: 1 }])),
            field(Tag::FocalLengthIn35mmFilm, Value::Short(vec![0])),
            field(Tag::FocalPlaneXResolution, Value::Rational(vec![Rational { num: 1, denom: 0 }])),
            field(Tag::Make, Value::Ascii(vec![b"  ".to_vec()])),
        ]);
        assert_eq!(ExifCamera::from_container(&block), ExifCamera::default());
    }

    #[test]
    fn missing_or_garbled_exif_gives_the_default() {
        assert_eq!(ExifCamera::from_container(b""), ExifCamera::default());
        assert_eq!(ExifCamera::from_container(b"not an image at all"), ExifCamera::default());
        let mut block = exif_block(&phone_fields());
        block.truncate(block.len() / 2);
        assert_eq!(ExifCamera::from_container(&block), ExifCamera::default());
        assert_eq!(ExifCamera::from_container(b"II*\0\xff\xff\xff\xff"), ExifCamera::default());
    }
}
