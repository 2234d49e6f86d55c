//! Decoding any supported file (PNG, JPEG, TIFF, OpenEXR, Radiance HDR) into a [`LinearImage`].
//!
//! The format is guessed from the content, so a wrong extension does not matter. The EXIF orientation is
//! applied first, so pixel coordinates everywhere downstream refer to the upright image. 8- and 16-bit
//! data are sRGB-decoded to linear light; float data are linear already and only sanitised: a NaN or
//! infinite texel becomes 0 with alpha 0 (invalid), a negative one is clamped to 0. Grey is expanded to
//! RGB; an input alpha channel becomes validity, and its absence means alpha 1. Every such decision is
//! recorded as one line in [`Decoded::notes`].

use std::io::Cursor;
use std::path::Path;

use image::metadata::Orientation;
use image::{DynamicImage, ImageDecoder, ImageFormat, ImageReader, Limits};

use super::exif::ExifCamera;
use crate::error::{Error, Result};
use crate::image_buf::LinearImage;
use crate::radiometry::srgb::srgb8_to_linear_table;

/// The largest accepted image, in pixels (2^28, 4 GiB as a [`LinearImage`]).
const MAX_PIXELS: u64 = 1 << 28;

/// What the decoder found and did.
#[derive(Clone, Debug, PartialEq)]
pub struct SourceInfo {
    /// Width in pixels, after the EXIF orientation was applied.
    pub width: u32,
    /// Height in pixels, after the EXIF orientation was applied.
    pub height: u32,
    /// The format found from the content: `"png"`, `"jpeg"`, `"tiff"`, `"exr"` or `"hdr"`.
    pub format: &'static str,
    /// Bits per decoded sample: 8, 16, or 32 for float (1-, 2- and 4-bit PNGs decode as 8).
    pub bits_per_channel: u8,
    /// Channels in the file: 1 grey, 2 grey + alpha, 3 RGB, 4 RGBA (palettes count as RGB or RGBA).
    pub channels: u8,
    /// True for float data (EXR, HDR, float TIFF), which is linear; false for sRGB-encoded integer data.
    pub linear: bool,
    /// The EXIF orientation tag (1..=8) that was applied; 1 means none.
    pub orientation: u8,
    /// Camera facts from EXIF, all `None` when the file has none.
    pub exif: ExifCamera,
}

/// A decoded image with what was found and done on the way.
#[derive(Clone, Debug, PartialEq)]
pub struct Decoded {
    /// Linear-light RGB with alpha as validity, upright.
    pub image: LinearImage,
    /// The source file's format and metadata.
    pub info: SourceInfo,
    /// One human-readable line per deliberate change (orientation, expansion, clamping, ...).
    pub notes: Vec<String>,
}

/// Reads and decodes the image file at `path`; see [`decode_image_bytes`].
pub fn decode_image(path: &Path) -> Result<Decoded> {
    let bytes = std::fs::read(path).map_err(|e| read_error(path, e))?;
    decode_image_bytes(&bytes, path)
}

/// Decodes an image file held in memory; `path_for_messages` only names it in errors.
///
/// Fails with [`Error::ImageRead`] when the bytes are empty, of no supported format, corrupt or truncated,
/// or when the image has no pixels or more than 2^28.
pub fn decode_image_bytes(bytes: &[u8], path_for_messages: &Path) -> Result<Decoded> {
    let fail = |reason: String| read_error(path_for_messages, reason);
    if bytes.is_empty() {
        return Err(fail("empty file".into()));
    }

    // Guess the format from the content.
    let mut reader = ImageReader::new(Cursor::new(bytes)).with_guessed_format().map_err(|e| fail(e.to_string()))?;
    let format = match reader.format() {
        Some(f) => format_name(f).ok_or_else(|| fail(format!("unsupported format {f:?}")))?,
        None => return Err(fail("not a PNG, JPEG, TIFF, OpenEXR or Radiance HDR file".into())),
    };
    // The default 512 MiB allocation limit would refuse large 16-bit images below our own pixel limit.
    let mut limits = Limits::default();
    limits.max_alloc = Some(MAX_PIXELS * 16);
    reader.limits(limits);
    let mut decoder = reader.into_decoder().map_err(|e| fail(e.to_string()))?;

    // Check the size before any pixel is allocated.
    let (width, height) = decoder.dimensions();
    if width == 0 || height == 0 {
        return Err(fail(format!("image is empty ({width}×{height})")));
    }
    if u64::from(width) * u64::from(height) > MAX_PIXELS {
        return Err(fail(format!("too large ({width}×{height} pixels, at most 2^28)")));
    }

    let mut notes = Vec::new();
    let orientation = decoder.orientation().unwrap_or_else(|e| {
        notes.push(format!("could not read the EXIF orientation ({e}); assumed upright"));
        Orientation::NoTransforms
    });
    if matches!(decoder.icc_profile(), Ok(Some(_))) {
        notes.push("ignored the embedded ICC profile; assumed sRGB primaries".into());
    }
    let mut dynamic = DynamicImage::from_decoder(decoder).map_err(|e| fail(e.to_string()))?;
    if orientation != Orientation::NoTransforms {
        dynamic.apply_orientation(orientation);
        notes.push(format!(
            "applied EXIF orientation {} ({}); pixel coordinates refer to the upright image",
            orientation.to_exif(),
            describe(orientation)
        ));
    }

    let color = dynamic.color();
    let channels = color.channel_count();
    let bits_per_channel = color.bytes_per_pixel() / channels * 8;
    let linear = dynamic.as_flat_samples_f32().is_some();
    let pixels = to_linear(&dynamic, &mut notes).ok_or_else(|| fail(format!("unsupported pixel type {color:?}")))?;
    let (width, height) = (dynamic.width(), dynamic.height());

    let info = SourceInfo {
        width,
        height,
        format,
        bits_per_channel,
        channels,
        linear,
        orientation: orientation.to_exif(),
        exif: ExifCamera::from_container(bytes),
    };
    Ok(Decoded { image: LinearImage { width, height, pixels }, info, notes })
}

fn read_error(path: &Path, reason: impl ToString) -> Error {
    Error::ImageRead { path: path.to_path_buf(), reason: reason.to_string() }
}

fn format_name(format: ImageFormat) -> Option<&'static str> {
    match format {
        ImageFormat::Png => Some("png"),
        ImageFormat::Jpeg => Some("jpeg"),
        ImageFormat::Tiff => Some("tiff"),
        ImageFormat::OpenExr => Some("exr"),
        ImageFormat::Hdr => Some("hdr"),
        _ => None,
    }
}

fn describe(orientation: Orientation) -> &'static str {
    match orientation {
        Orientation::NoTransforms => "none",
        Orientation::FlipHorizontal => "mirrored left to right",
        Orientation::Rotate180 => "rotated 180°",
        Orientation::FlipVertical => "mirrored top to bottom",
        Orientation::Rotate90FlipH => "rotated 90° clockwise, then mirrored left to right",
        Orientation::Rotate90 => "rotated 90° clockwise",
        Orientation::Rotate270FlipH => "rotated 90° counter-clockwise, then mirrored left to right",
        Orientation::Rotate270 => "rotated 90° counter-clockwise",
    }
}

/// Converts any 8-bit, 16-bit or f32 image to linear RGBA, noting what was done; `None` for other types.
fn to_linear(image: &DynamicImage, notes: &mut Vec<String>) -> Option<Vec<[f32; 4]>> {
    let channels = usize::from(image.color().channel_count());
    if channels < 3 {
        notes.push("expanded grey-level input to RGB".into());
    }
    if image.color().has_alpha() {
        notes.push("input alpha channel is used as validity".into());
    }
    let samples = if let Some(flat) = image.as_flat_samples_u8() {
        Samples::U8(flat.samples)
    } else if let Some(flat) = image.as_flat_samples_u16() {
        Samples::U16(flat.samples)
    } else {
        Samples::F32(image.as_flat_samples_f32()?.samples)
    };
    Some(linear_from_samples(samples, channels, notes))
}

/// Interleaved samples held in memory (a NumPy array, a decoded file), by type.
#[derive(Clone, Copy, Debug)]
pub enum Samples<'a> {
    /// 8-bit sRGB-encoded colour, alpha in 1/255.
    U8(&'a [u8]),
    /// 16-bit sRGB-encoded colour, alpha in 1/65535.
    U16(&'a [u16]),
    /// Linear float colour and alpha.
    F32(&'a [f32]),
}

/// Converts interleaved samples, `channels` per pixel (1 grey, 2 grey + alpha, 3 RGB, 4 RGBA), to linear
/// RGBA exactly as decoding a file of that type does: integers are sRGB-decoded, floats are sanitised (NaN
/// or infinite RGB becomes 0 with alpha 0, negative RGB 0, alpha clamped into [0, 1]); alpha is 1 when
/// there is none. Each conversion and repair is noted in `notes`; a trailing partial pixel is ignored.
pub fn linear_from_samples(samples: Samples<'_>, channels: usize, notes: &mut Vec<String>) -> Vec<[f32; 4]> {
    let channels = channels.max(1);
    match samples {
        Samples::U8(samples) => {
            let table = srgb8_to_linear_table();
            notes.push("decoded 8-bit sRGB to linear light".into());
            expand(samples, channels, |v| table[usize::from(v)], |v| f32::from(v) / 255.0)
        }
        Samples::U16(samples) => {
            let table = super::srgb_codes::srgb16_to_linear_table();
            notes.push("decoded 16-bit sRGB to linear light".into());
            expand(samples, channels, |v| table[usize::from(v)], |v| f32::from(v) / 65535.0)
        }
        Samples::F32(samples) => {
            let mut pixels = expand(samples, channels, |v| v, |v| v);
            sanitise(&mut pixels, notes);
            pixels
        }
    }
}

/// Interleaved grey, grey + alpha, RGB or RGBA samples to RGBA: `colour` maps one colour sample, `alpha`
/// one alpha sample; alpha is 1 when the input has none (more than four channels: the first four).
fn expand<T: Copy>(
    samples: &[T],
    channels: usize,
    colour: impl Fn(T) -> f32,
    alpha: impl Fn(T) -> f32,
) -> Vec<[f32; 4]> {
    // One loop per layout, so that the per-pixel work has no branch on the layout.
    match channels {
        1 => samples.iter().map(|&l| [colour(l), colour(l), colour(l), 1.0]).collect(),
        2 => samples.chunks_exact(2).map(|p| [colour(p[0]), colour(p[0]), colour(p[0]), alpha(p[1])]).collect(),
        3 => samples.chunks_exact(3).map(|p| [colour(p[0]), colour(p[1]), colour(p[2]), 1.0]).collect(),
        n => samples.chunks_exact(n).map(|p| [colour(p[0]), colour(p[1]), colour(p[2]), alpha(p[3])]).collect(),
    }
}

/// Repairs linear float pixels in place, noting each kind of repair with its count: NaN or infinite RGB
/// becomes 0 with alpha 0, negative RGB is clamped to 0, alpha is clamped into [0, 1] with NaN to 0.
fn sanitise(pixels: &mut [[f32; 4]], notes: &mut Vec<String>) {
    let (mut non_finite, mut negative, mut alpha_clamped) = (0usize, 0usize, 0usize);
    for p in pixels.iter_mut() {
        let [r, g, b, a] = *p;
        if ![r, g, b].iter().all(|c| c.is_finite()) {
            non_finite += 1;
            *p = [0.0; 4];
            continue;
        }
        if r < 0.0 || g < 0.0 || b < 0.0 {
            negative += 1;
        }
        let alpha = if a.is_nan() { 0.0 } else { a.clamp(0.0, 1.0) };
        if alpha != a {
            alpha_clamped += 1;
        }
        *p = [r.max(0.0), g.max(0.0), b.max(0.0), alpha];
    }
    if non_finite > 0 {
        notes.push(format!("replaced {non_finite} NaN/infinite texels with 0 and marked them invalid"));
    }
    if negative > 0 {
        notes.push(format!("clamped {negative} negative texels to 0"));
    }
    if alpha_clamped > 0 {
        notes.push(format!("clamped {alpha_clamped} alpha values into [0, 1] (NaN to 0)"));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::encode::tests::test_image;
    use crate::io::exif::tests::{exif_block, field, phone_fields};
    use crate::io::{encode_image_bytes, BitDepth, OutputFormat};
    use crate::radiometry::srgb::srgb_to_linear;
    use ::exif::{Tag, Value};
    use image::{GrayAlphaImage, ImageBuffer, Luma, Rgb32FImage, RgbImage, Rgba32FImage};

    fn encode_with_image(image: &DynamicImage, format: ImageFormat) -> Vec<u8> {
        let mut out = Cursor::new(Vec::new());
        image.write_to(&mut out, format).unwrap();
        out.into_inner()
    }

    fn decode(bytes: &[u8]) -> Decoded {
        decode_image_bytes(bytes, Path::new("test")).expect("decodes")
    }

    fn has_note(decoded: &Decoded, text: &str) -> bool {
        decoded.notes.iter().any(|n| n.contains(text))
    }

    #[test]
    fn sixteen_bit_grey_png_expands_to_rgb() {
        let grey = ImageBuffer::from_raw(3, 1, vec![0u16, 30_000, 65_535]).map(DynamicImage::ImageLuma16).unwrap();
        let decoded = decode(&encode_with_image(&grey, ImageFormat::Png));
        assert_eq!((decoded.info.channels, decoded.info.bits_per_channel, decoded.info.linear), (1, 16, false));
        for (pixel, code) in decoded.image.pixels.iter().zip([0u16, 30_000, 65_535]) {
            let v = srgb_to_linear(f32::from(code) / 65535.0);
            assert_eq!(*pixel, [v, v, v, 1.0]);
        }
        assert!(has_note(&decoded, "expanded grey-level input to RGB"), "{:?}", decoded.notes);
    }

    #[test]
    fn eight_bit_grey_alpha_png_keeps_alpha_as_validity() {
        let image = DynamicImage::ImageLumaA8(GrayAlphaImage::from_raw(2, 1, vec![128, 0, 255, 64]).unwrap());
        let decoded = decode(&encode_with_image(&image, ImageFormat::Png));
        let table = srgb8_to_linear_table();
        assert_eq!(decoded.image.pixels, [[table[128], table[128], table[128], 0.0], [1.0, 1.0, 1.0, 64.0 / 255.0]]);
        assert_eq!(decoded.info.channels, 2);
        assert!(has_note(&decoded, "alpha channel is used as validity"), "{:?}", decoded.notes);
    }

    #[test]
    fn exr_nan_infinite_and_negative_texels_are_repaired_and_counted() {
        let pixels: [[f32; 4]; 6] = [
            [f32::NAN, 0.5, 0.5, 1.0],
            [f32::INFINITY, 1.0, 1.0, 1.0],
            [0.1, f32::NEG_INFINITY, 0.1, 0.5],
            [-0.5, 0.2, 0.3, 0.7],
            [2.0, 3.0, 4.0, f32::NAN],
            [0.1, 0.2, 0.3, 1.5],
        ];
        let image = DynamicImage::ImageRgba32F(Rgba32FImage::from_raw(3, 2, pixels.as_flattened().to_vec()).unwrap());
        let decoded = decode(&encode_with_image(&image, ImageFormat::OpenExr));
        assert_eq!(
            decoded.image.pixels,
            [[0.0; 4], [0.0; 4], [0.0; 4], [0.0, 0.2, 0.3, 0.7], [2.0, 3.0, 4.0, 0.0], [0.1, 0.2, 0.3, 1.0]]
        );
        for note in ["replaced 3 NaN/infinite texels", "clamped 1 negative texels", "clamped 2 alpha values"] {
            assert!(has_note(&decoded, note), "missing '{note}' in {:?}", decoded.notes);
        }
        assert_eq!((decoded.info.format, decoded.info.bits_per_channel, decoded.info.linear), ("exr", 32, true));
    }

    #[test]
    fn radiance_hdr_decodes_as_linear_rgb() {
        let image =
            DynamicImage::ImageRgb32F(Rgb32FImage::from_raw(2, 1, vec![0.25, 1.0, 8.0, 0.0, 0.5, 100.0]).unwrap());
        let decoded = decode(&encode_with_image(&image, ImageFormat::Hdr));
        assert_eq!((decoded.info.format, decoded.info.channels, decoded.info.linear), ("hdr", 3, true));
        // RGBE shares one exponent per pixel: 8 mantissa bits relative to the largest channel.
        for (got, want) in decoded.image.pixels.iter().zip([[0.25, 1.0, 8.0], [0.0, 0.5, 100.0]]) {
            let step = want.iter().copied().fold(0.0, f32::max) / 128.0;
            assert!((0..3).all(|c| (got[c] - want[c]).abs() <= step) && got[3] == 1.0, "{got:?} vs {want:?}");
        }
    }

    /// Inserts an APP1 segment holding `exif` right after the SOI marker of a JPEG.
    fn with_app1(jpeg: &[u8], exif: &[u8]) -> Vec<u8> {
        let length = u16::try_from(2 + 6 + exif.len()).unwrap();
        let mut out = jpeg[..2].to_vec();
        out.extend_from_slice(&[0xFF, 0xE1]);
        out.extend_from_slice(&length.to_be_bytes());
        out.extend_from_slice(b"Exif\0\0");
        out.extend_from_slice(exif);
        out.extend_from_slice(&jpeg[2..]);
        out
    }

    #[test]
    fn jpeg_exif_orientation_is_applied_and_focal_fields_are_read() {
        // Stored 32×16, white 8×8 block in the top-left corner. Orientation 6 rotates 90° clockwise, so
        // stored (x, y) lands at upright (15 - y, x): the block ends up in the top-right corner of 16×32.
        let stored = RgbImage::from_fn(32, 16, |x, y| if x < 8 && y < 8 { [255; 3].into() } else { [0; 3].into() });
        let jpeg = encode_with_image(&DynamicImage::ImageRgb8(stored), ImageFormat::Jpeg);
        let mut fields = phone_fields();
        fields.push(field(Tag::Orientation, Value::Short(vec![6])));
        let decoded = decode(&with_app1(&jpeg, &exif_block(&fields)));

        let info = &decoded.info;
        assert_eq!((info.width, info.height, info.orientation, info.format), (16, 32, 6, "jpeg"));
        assert_eq!((decoded.image.width, decoded.image.height), (16, 32));
        assert!(decoded.image.get(12, 4)[0] > 0.8, "block: {:?}", decoded.image.get(12, 4));
        assert!(decoded.image.get(3, 4)[0] < 0.05, "left of block: {:?}", decoded.image.get(3, 4));
        assert!(decoded.image.get(12, 27)[0] < 0.05, "bottom: {:?}", decoded.image.get(12, 27));
        assert!(has_note(&decoded, "applied EXIF orientation 6 (rotated 90° clockwise)"), "{:?}", decoded.notes);

        assert_eq!(info.exif.focal_length_mm, Some(4.25));
        assert_eq!(info.exif.focal_length_35mm, Some(26.0));
        let (px_per_mm, _) = info.exif.focal_plane_px_per_mm.expect("focal plane resolution");
        assert!((px_per_mm - 5000.0 / 7.0).abs() < 1e-9, "{px_per_mm}");
    }

    #[test]
    fn a_wrong_extension_does_not_matter() {
        let folder = tempfile::tempdir().unwrap();
        let path = folder.path().join("actually-a-png.jpg");
        let grey = ImageBuffer::<Luma<u8>, _>::from_raw(1, 1, vec![7u8]).map(DynamicImage::ImageLuma8).unwrap();
        std::fs::write(&path, encode_with_image(&grey, ImageFormat::Png)).unwrap();
        assert_eq!(decode_image(&path).unwrap().info.format, "png");
    }

    #[test]
    fn unreadable_inputs_are_image_read_errors() {
        let folder = tempfile::tempdir().unwrap();
        let png = encode_with_image(&DynamicImage::ImageRgba8(image::RgbaImage::new(64, 64)), ImageFormat::Png);
        let cases: [(&str, &[u8]); 5] = [
            ("empty", b""),
            ("garbage", b"this is not an image, just some text"),
            ("truncated png", &png[..png.len() / 2]),
            ("png header only", &png[..40]),
            ("gif", b"GIF89a\x01\x00\x01\x00\x00\x00\x00;"),
        ];
        for (name, bytes) in cases {
            let path = folder.path().join(name);
            std::fs::write(&path, bytes).unwrap();
            let result = decode_image(&path);
            assert!(matches!(&result, Err(Error::ImageRead { path: p, .. }) if *p == path), "{name}: {result:?}");
        }
        for path in [folder.path().join("missing.png"), folder.path().to_path_buf()] {
            let result = decode_image(&path);
            assert!(matches!(result, Err(Error::ImageRead { .. })), "{}: {result:?}", path.display());
        }
    }

    /// The CRC-32 of a PNG chunk's type and data.
    fn crc32(bytes: &[u8]) -> u32 {
        !bytes.iter().fold(!0u32, |crc, &byte| {
            (0..8).fold(crc ^ u32::from(byte), |c, _| if c & 1 == 1 { (c >> 1) ^ 0xEDB8_8320 } else { c >> 1 })
        })
    }

    #[test]
    fn refuses_images_above_two_to_the_28_pixels() {
        // A valid 1×1 PNG whose IHDR (bytes 16..24, CRC at 29..33) then claims 20000×20000.
        let mut png = encode_with_image(&DynamicImage::ImageRgb8(RgbImage::new(1, 1)), ImageFormat::Png);
        png[16..20].copy_from_slice(&20_000u32.to_be_bytes());
        png[20..24].copy_from_slice(&20_000u32.to_be_bytes());
        let crc = crc32(&png[12..29]);
        png[29..33].copy_from_slice(&crc.to_be_bytes());
        match decode_image_bytes(&png, Path::new("huge.png")) {
            Err(Error::ImageRead { reason, .. }) => assert!(reason.contains("too large"), "{reason}"),
            other => panic!("expected 'too large', got {other:?}"),
        }
    }

    #[test]
    fn decodes_the_studio_hdri() {
        let path = Path::new("/work/shared/data/hdri/studio.exr");
        if !path.exists() {
            println!("skipped: {} not found", path.display());
            return;
        }
        let decoded = decode_image(path).unwrap();
        let info = &decoded.info;
        assert_eq!((info.width, info.height, info.format, info.linear), (1024, 512, "exr", true));
        assert_eq!(decoded.image.pixels.len(), 1024 * 512);
        assert!(decoded.image.pixels.iter().flatten().all(|v| v.is_finite() && *v >= 0.0));
    }

    #[test]
    fn a_clean_exr_needs_no_repairs_and_has_no_exif() {
        let decoded = decode(&encode_image_bytes(&test_image(7, 5), OutputFormat::Exr, BitDepth::Eight).unwrap());
        assert_eq!((decoded.info.orientation, decoded.info.exif.clone()), (1, ExifCamera::default()));
        assert_eq!(decoded.notes, ["input alpha channel is used as validity"]);
    }

    #[test]
    fn mutated_files_of_every_format_fail_cleanly_or_decode_without_nan() {
        let rgb8 = DynamicImage::ImageRgb8(RgbImage::from_fn(40, 30, |x, y| [x as u8 * 6, y as u8 * 8, 99].into()));
        let seeds = [
            (OutputFormat::Png, BitDepth::Sixteen),
            (OutputFormat::Tiff, BitDepth::Eight),
            (OutputFormat::Exr, BitDepth::Eight),
        ]
        .map(|(format, depth)| encode_image_bytes(&test_image(40, 30), format, depth).unwrap())
        .into_iter()
        .chain([
            encode_with_image(&rgb8, ImageFormat::Jpeg),
            encode_with_image(&rgb8.to_rgb32f().into(), ImageFormat::Hdr),
        ]);

        // Deterministic mutations: truncation, or a few bytes overwritten, biased towards the headers.
        let mut state = 0x2545_f491_4f6c_dd1d_u64;
        let mut next = move |below: usize| {
            state = state.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1_442_695_040_888_963_407);
            (state >> 33) as usize % below.max(1)
        };
        for seed in seeds {
            for _ in 0..400 {
                let mut bytes = seed.clone();
                if next(3) == 0 {
                    bytes.truncate(next(seed.len()));
                } else {
                    for _ in 0..=next(4) {
                        let range = if next(2) == 0 { 256 } else { seed.len() };
                        let at = next(range).min(seed.len() - 1);
                        bytes[at] = next(256) as u8;
                    }
                }
                // A mutant that claims a huge (but allowed) size tests memory, not robustness: skip it.
                let claimed =
                    ImageReader::new(Cursor::new(&bytes)).with_guessed_format().map(ImageReader::into_dimensions);
                if matches!(claimed, Ok(Ok((w, h))) if u64::from(w) * u64::from(h) > 1 << 20) {
                    continue;
                }
                match decode_image_bytes(&bytes, Path::new("mutated")) {
                    Ok(decoded) => assert!(decoded.image.pixels.iter().flatten().all(|v| v.is_finite())),
                    Err(e) => assert!(matches!(e, Error::ImageRead { .. }), "{e:?}"),
                }
            }
        }
    }
}
