//! Encoding a [`LinearImage`] as PNG or TIFF (8- or 16-bit sRGB RGBA) or OpenEXR (32-bit float linear RGBA).
//!
//! Integer outputs encode RGB with the sRGB transfer function and keep alpha straight; both are clamped to
//! [0, 1] and rounded to the nearest code, so an 8-bit round trip is off by at most half a code. EXR keeps
//! the linear values bit for bit, except that NaN, which must never reach a file, becomes 0. Files are
//! written atomically: the whole encoding is built in memory, written to a temporary file in the target's
//! folder and renamed over the target, so a failure leaves either the old file or none.

use std::fs;
use std::io::{Cursor, Write};
use std::path::Path;
use std::sync::atomic::{AtomicU64, Ordering};

use image::{DynamicImage, ImageBuffer, ImageFormat};
use rayon::prelude::*;

use super::srgb_codes::Srgb8Codes;
use crate::error::{Error, Result};
use crate::image_buf::LinearImage;
use crate::radiometry::srgb::linear_to_srgb;

/// An output file format; its [`clap::ValueEnum`] names are also the file extensions (`png`, `tif` or
/// `tiff`, `exr`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum OutputFormat {
    /// PNG, 8 or 16 bits per channel, sRGB-encoded RGBA.
    Png,
    /// TIFF, 8 or 16 bits per channel, sRGB-encoded RGBA.
    #[value(name = "tif", alias = "tiff")]
    Tiff,
    /// OpenEXR, 32-bit float linear RGBA; the bit depth is ignored.
    Exr,
}

impl OutputFormat {
    /// The file extension written for this format: `png`, `tif` or `exr`.
    #[must_use]
    pub fn extension(self) -> &'static str {
        match self {
            Self::Png => "png",
            Self::Tiff => "tif",
            Self::Exr => "exr",
        }
    }

    /// The format named by the path's extension, case-insensitive: `png`, `tif` or `tiff`, `exr`.
    ///
    /// Fails with [`Error::UnsupportedOutput`] for any other extension or none.
    pub fn from_path(path: &Path) -> Result<Self> {
        let extension = path.extension().and_then(|e| e.to_str());
        extension
            .and_then(|e| <Self as clap::ValueEnum>::from_str(e, true).ok())
            .ok_or_else(|| Error::UnsupportedOutput { path: path.to_path_buf() })
    }
}

/// Bits per channel of an integer output (PNG, TIFF).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BitDepth {
    /// 8 bits per channel.
    Eight,
    /// 16 bits per channel.
    Sixteen,
}

/// Encodes `image` into the format named by `path`'s extension and writes it atomically.
///
/// The parent folder must exist. Fails with [`Error::UnsupportedOutput`] for an unknown extension and with
/// [`Error::ImageWrite`] naming `path` when encoding or writing fails; no partial file is left behind.
pub fn encode_image(image: &LinearImage, path: &Path, depth: BitDepth) -> Result<()> {
    let format = OutputFormat::from_path(path)?;
    let bytes = encode_image_bytes(image, format, depth).map_err(|e| match e {
        Error::ImageWrite { reason, .. } => write_error(path, reason),
        other => other,
    })?;
    write_file_atomically(path, &bytes)
}

/// Writes `bytes` to `path` atomically (a temporary file in the same folder, flushed to disk, then a rename),
/// failing with [`Error::ImageWrite`] naming `path`; no partial file is left behind. The folder must exist.
pub fn write_file_atomically(path: &Path, bytes: &[u8]) -> Result<()> {
    replace_file(path, bytes, true)
}

/// Writes `bytes` to `path` atomically as [`write_file_atomically`] does, without flushing it to disk: the
/// target is replaced whole (never half-written, even if the process dies), but it is durable against a power
/// loss only after [`sync_files`]. One flush for many files instead of one each: a flush costs 4–5 ms of wall
/// time per file on the development machine, as much as encoding a 512×384 frame.
pub fn write_file_atomically_deferred(path: &Path, bytes: &[u8]) -> Result<()> {
    replace_file(path, bytes, false)
}

/// A temporary in `path`'s folder, written whole (and flushed with `sync`), renamed over `path`.
fn replace_file(path: &Path, bytes: &[u8], sync: bool) -> Result<()> {
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let fail = |reason: String| write_error(path, reason);
    let name = path.file_name().ok_or_else(|| fail("not a file path".into()))?.to_string_lossy();
    let folder = folder_of(path);
    if !folder.is_dir() {
        return Err(fail(format!("folder '{}' does not exist", folder.display())));
    }
    let unique = format!(".{name}.{}-{}.tmp", std::process::id(), COUNTER.fetch_add(1, Ordering::Relaxed));
    let temporary = folder.join(unique);

    let written = fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(&temporary)
        .and_then(|mut file| file.write_all(bytes).and_then(|()| if sync { file.sync_all() } else { Ok(()) }))
        .and_then(|()| fs::rename(&temporary, path));
    written.map_err(|e| {
        // Best effort: the temporary may not exist if creating it was what failed.
        let _ = fs::remove_file(&temporary);
        fail(e.to_string())
    })
}

/// The folder a file path is in (`.` for a bare name).
fn folder_of(path: &Path) -> &Path {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    }
}

/// Flushes `files` (written by [`write_file_atomically_deferred`]) and their folders' entries to disk. On
/// Linux one `syncfs` per file system holding them (it also waits for other programs' unwritten data on that
/// file system); elsewhere an `fsync` of each file. Fails with [`Error::ImageWrite`] naming the first file of
/// the file system that could not be flushed.
pub fn sync_files(files: &[std::path::PathBuf]) -> Result<()> {
    #[cfg(target_os = "linux")]
    {
        use std::os::unix::fs::MetadataExt;
        let mut synced: Vec<u64> = Vec::new();
        for path in files {
            let folder = fs::File::open(folder_of(path)).map_err(|e| write_error(path, e.to_string()))?;
            let device = folder.metadata().map_err(|e| write_error(path, e.to_string()))?.dev();
            if !synced.contains(&device) {
                rustix::fs::syncfs(&folder).map_err(|e| write_error(path, format!("cannot flush to disk: {e}")))?;
                synced.push(device);
            }
        }
        Ok(())
    }
    #[cfg(not(target_os = "linux"))]
    {
        files.iter().try_for_each(|path| {
            fs::File::open(path)
                .and_then(|f| f.sync_all())
                .map_err(|e| write_error(path, format!("cannot flush to disk: {e}")))
        })
    }
}

/// Encodes `image` in memory as a complete file of the given format, PNGs at [`Compression::Fast`].
///
/// Fails with [`Error::ImageWrite`] (naming the in-memory format, not a file) when the image is empty, its
/// pixel count does not match its size, or the encoder refuses it.
pub fn encode_image_bytes(image: &LinearImage, format: OutputFormat, depth: BitDepth) -> Result<Vec<u8>> {
    encode_image_bytes_with(image, format, depth, Compression::Fast)
}

/// Encodes `image` in memory as a complete file of the given format; `compression` applies to PNG (TIFF is
/// written uncompressed, EXR with the `image` crate's default).
///
/// Fails as [`encode_image_bytes`] does.
pub fn encode_image_bytes_with(
    image: &LinearImage,
    format: OutputFormat,
    depth: BitDepth,
    compression: Compression,
) -> Result<Vec<u8>> {
    encode_image_counted(image, format, depth, compression).map(|(bytes, _)| bytes)
}

/// How many pixels of an encoded image hold an alpha above 0, and how many alpha 1, counted on the values
/// written (an 8-bit alpha of 0.998 is written as 255, i.e. 1).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct AlphaCounts {
    /// Pixels.
    pub total: usize,
    /// Pixels whose written alpha is above 0.
    pub nonzero: usize,
    /// Pixels whose written alpha is 1.
    pub full: usize,
}

impl AlphaCounts {
    fn add(self, other: Self) -> Self {
        Self { total: self.total + other.total, nonzero: self.nonzero + other.nonzero, full: self.full + other.full }
    }
}

/// The alpha counts of `image` as a float file holds it (an EXR, or an array handed to Python): alpha above
/// 0, and alpha 1.
#[must_use]
pub fn float_alpha_counts(image: &LinearImage) -> AlphaCounts {
    image.pixels.iter().fold(AlphaCounts::default(), |c, p| {
        let a = alpha_as_written(p[3], OutputFormat::Exr, BitDepth::Sixteen);
        c.add(AlphaCounts { total: 1, nonzero: usize::from(a > 0.0), full: usize::from(a >= 1.0) })
    })
}

/// Encodes `image` as [`encode_image_bytes_with`] does, counting the written alpha on the way (the counts
/// [`alpha_as_written`] gives pixel by pixel, without a second pass).
pub fn encode_image_counted(
    image: &LinearImage,
    format: OutputFormat,
    depth: BitDepth,
    compression: Compression,
) -> Result<(Vec<u8>, AlphaCounts)> {
    let label = match format {
        OutputFormat::Png => "<in-memory png>",
        OutputFormat::Tiff => "<in-memory tiff>",
        OutputFormat::Exr => "<in-memory exr>",
    };
    let fail = |reason: String| write_error(Path::new(label), reason);
    let (w, h) = (image.width, image.height);
    if w == 0 || h == 0 || image.pixels.len() as u64 != u64::from(w) * u64::from(h) {
        return Err(fail(format!("a {w}×{h} image cannot hold {} pixels", image.pixels.len())));
    }
    if format == OutputFormat::Exr {
        let linear = image.pixels.iter().flatten().map(|&v| if v.is_nan() { 0.0 } else { v }).collect();
        let buffer = ImageBuffer::from_raw(w, h, linear).map(DynamicImage::ImageRgba32F);
        return Ok((encode_with_image(buffer, ImageFormat::OpenExr).map_err(fail)?, float_alpha_counts(image)));
    }
    let (data, counts) = match depth {
        BitDepth::Eight => integer_codes::<1>(image),
        BitDepth::Sixteen => integer_codes::<2>(image),
    };
    let bytes = match format {
        OutputFormat::Png => encode_png(image, depth, data, compression),
        _ => encode_tiff(image, depth, &data),
    };
    Ok((bytes.map_err(fail)?, counts))
}

/// The PNG encoder's effort: the DEFLATE level and the row filter, set on the `png` crate directly. With
/// `fdeflate`, Paeth was both faster and smaller than Up or adaptive filters on the README command's grid when
/// it was 855 × 855 (15–16 ms and 984,921 bytes against 18 ms / 1,156,687 and 19.7 ms / 987,618, load 9).
///
/// The `image` crate's `DynamicImage::write_to` always uses its default (`fdeflate` and adaptive filters), so
/// a level chosen there never reached the file; here each level is a distinct setting of the `png` crate.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum Compression {
    /// `fdeflate` (a DEFLATE tuned for PNG) with the Paeth filter on every row: the fastest, largest files.
    #[default]
    Fast,
    /// zlib level 6 with adaptive per-row filters.
    Default,
    /// zlib level 9 with adaptive per-row filters: the smallest files, the slowest.
    Best,
}

impl Compression {
    /// The `png` crate's DEFLATE setting and row filter for this level.
    fn png_settings(self) -> (png::DeflateCompression, png::Filter) {
        match self {
            Self::Fast => (png::DeflateCompression::FdeflateUltraFast, png::Filter::Paeth),
            Self::Default => (png::DeflateCompression::Level(6), png::Filter::Adaptive),
            Self::Best => (png::DeflateCompression::Level(9), png::Filter::Adaptive),
        }
    }
}

/// An 8- or 16-bit sRGB RGBA PNG of `image`'s size from its codes `data` in the PNG's byte order (big-endian
/// for 16 bits).
fn encode_png(
    image: &LinearImage,
    depth: BitDepth,
    data: Vec<u8>,
    compression: Compression,
) -> std::result::Result<Vec<u8>, String> {
    let bits = match depth {
        BitDepth::Eight => png::BitDepth::Eight,
        BitDepth::Sixteen => png::BitDepth::Sixteen,
    };
    let mut out = Vec::with_capacity(data.len() / 2 + 1024);
    let mut encoder = png::Encoder::new(&mut out, image.width, image.height);
    encoder.set_color(png::ColorType::Rgba);
    encoder.set_depth(bits);
    let (deflate, filter) = compression.png_settings();
    encoder.set_deflate_compression(deflate);
    encoder.set_filter(filter);
    let mut writer = encoder.write_header().map_err(|e| e.to_string())?;
    writer.write_image_data(&data).map_err(|e| e.to_string())?;
    writer.finish().map_err(|e| e.to_string())?;
    Ok(out)
}

/// Pixels per parallel chunk of [`integer_codes`].
const CODE_CHUNK: usize = 4096;

/// The sRGB RGBA codes of `image`, `BYTES` = 1 (8-bit) or 2 (16-bit, big-endian) per channel, with the
/// counts of the written alpha; pixels in parallel chunks, in order, so the bytes do not depend on the
/// number of threads.
fn integer_codes<const BYTES: usize>(image: &LinearImage) -> (Vec<u8>, AlphaCounts) {
    let mut data = vec![0u8; image.pixels.len() * 4 * BYTES];
    let srgb8 = Srgb8Codes::get();
    let max = if BYTES == 1 { 255 } else { 65535 };
    let counts = data
        .par_chunks_mut(4 * BYTES * CODE_CHUNK)
        .zip(image.pixels.par_chunks(CODE_CHUNK))
        .map(|(bytes, pixels)| {
            let mut counts = AlphaCounts { total: pixels.len(), ..AlphaCounts::default() };
            for (out, &[r, g, b, a]) in bytes.chunks_exact_mut(4 * BYTES).zip(pixels) {
                let alpha = alpha_code(a, max);
                counts.nonzero += usize::from(alpha > 0);
                counts.full += usize::from(alpha == max);
                if BYTES == 1 {
                    out.copy_from_slice(&[srgb8.code(r), srgb8.code(g), srgb8.code(b), alpha as u8]);
                    continue;
                }
                let codes =
                    [srgb_code(r, 65535.0) as u16, srgb_code(g, 65535.0) as u16, srgb_code(b, 65535.0) as u16, alpha];
                for (o, c) in out.chunks_exact_mut(2).zip(codes) {
                    o.copy_from_slice(&c.to_be_bytes());
                }
            }
            counts
        })
        .reduce(AlphaCounts::default, AlphaCounts::add);
    (data, counts)
}

/// An 8- or 16-bit RGBA TIFF of `data` (the codes, 16-bit ones big-endian), written with the `tiff` crate so
/// that the fourth sample is declared as alpha (ExtraSamples = 2, unassociated: the colour is not
/// premultiplied); the image crate's encoder wrote four samples as RGB with no ExtraSamples tag, which
/// libtiff (OpenCV) warns about and other readers need not take as alpha. Uncompressed, as before.
fn encode_tiff(image: &LinearImage, depth: BitDepth, data: &[u8]) -> std::result::Result<Vec<u8>, String> {
    use tiff::encoder::{colortype, TiffEncoder};
    use tiff::tags::ExtraSamples;
    let (w, h) = (image.width, image.height);
    let bytes_per_sample = if depth == BitDepth::Eight { 1 } else { 2 };
    if data.len() != image.pixels.len() * 4 * bytes_per_sample {
        return Err("pixel buffer does not match the image size".to_owned());
    }
    let mut out = Cursor::new(Vec::new());
    let mut encoder = TiffEncoder::new(&mut out).map_err(|e| e.to_string())?;
    let written = match depth {
        BitDepth::Eight => encoder.new_image::<colortype::RGB8>(w, h).and_then(|mut rgba| {
            rgba.extra_samples(&[ExtraSamples::UnassociatedAlpha])?;
            rgba.write_data(data)
        }),
        BitDepth::Sixteen => {
            let codes: Vec<u16> = data.chunks_exact(2).map(|b| u16::from_be_bytes([b[0], b[1]])).collect();
            encoder.new_image::<colortype::RGB16>(w, h).and_then(|mut rgba| {
                rgba.extra_samples(&[ExtraSamples::UnassociatedAlpha])?;
                rgba.write_data(&codes)
            })
        }
    };
    written.map_err(|e| e.to_string())?;
    Ok(out.into_inner())
}

/// `buffer` encoded by the `image` crate as `container`.
fn encode_with_image(buffer: Option<DynamicImage>, container: ImageFormat) -> std::result::Result<Vec<u8>, String> {
    let buffer = buffer.ok_or_else(|| "pixel buffer does not match the image size".to_owned())?;
    let mut out = Cursor::new(Vec::new());
    buffer.write_to(&mut out, container).map_err(|e| e.to_string())?;
    Ok(out.into_inner())
}

/// A linear colour value as the nearest sRGB code in [0, `max`] (NaN to 0).
fn srgb_code(linear: f32, max: f32) -> f32 {
    (linear_to_srgb(linear) * max).round()
}

/// A straight alpha as the nearest code in [0, `max`] (`max` 255 or 65535; NaN to 0): the same code as
/// `(alpha.clamp(0.0, 1.0) * max).round()`, without the call to `roundf`. For x = alpha · max ≥ 1, x + 0.5 is
/// exact or rounds without crossing an integer (0.5 is a multiple of x's ulp, or x + 0.5 lands in the next
/// binade, whose spacing is twice x's), so truncating it rounds x half away from zero; below 1 the code is
/// x ≥ 0.5 (the sum x + 0.5 alone could round 0.49999997 up to 1). Tested around every half code.
fn alpha_code(alpha: f32, max: u16) -> u16 {
    // NaN and negatives fail `> 0`.
    let x = if alpha > 0.0 { alpha.min(1.0) * f32::from(max) } else { 0.0 };
    if x < 1.0 {
        u16::from(x >= 0.5)
    } else {
        (x + 0.5) as u16
    }
}

/// The alpha a file of `format` and `depth` holds for `alpha`, read back as a value in [0, 1] for integer
/// formats (the code over its maximum: an 8-bit alpha of 0.998 is written as 255, i.e. 1), or the float
/// itself (NaN as 0) for EXR: what a reader of the file sees, for coverage reports.
#[must_use]
pub fn alpha_as_written(alpha: f32, format: OutputFormat, depth: BitDepth) -> f32 {
    match (format, depth) {
        (OutputFormat::Exr, _) => {
            if alpha.is_nan() {
                0.0
            } else {
                alpha
            }
        }
        (_, BitDepth::Eight) => f32::from(alpha_code(alpha, 255)) / 255.0,
        (_, BitDepth::Sixteen) => f32::from(alpha_code(alpha, 65535)) / 65535.0,
    }
}

fn write_error(path: &Path, reason: impl Into<String>) -> Error {
    Error::ImageWrite { path: path.to_path_buf(), reason: reason.into() }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::io::decode_image_bytes;

    /// A deterministic pseudo-random image with every channel in [0, 1).
    pub(crate) fn test_image(width: u32, height: u32) -> LinearImage {
        let mut image = LinearImage::filled(width, height, [0.0; 4]);
        let mut state = 0x9e37_79b9_u32;
        for p in &mut image.pixels {
            for c in p.iter_mut() {
                state = state.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
                *c = (state >> 8) as f32 / (1 << 24) as f32;
            }
        }
        image
    }

    fn decode(bytes: &[u8]) -> LinearImage {
        decode_image_bytes(bytes, Path::new("round-trip")).expect("decodes").image
    }

    #[test]
    fn integer_round_trips_are_within_half_a_code() {
        let original = test_image(37, 23);
        for (format, depth, max) in [
            (OutputFormat::Png, BitDepth::Eight, 255.0),
            (OutputFormat::Png, BitDepth::Sixteen, 65535.0),
            (OutputFormat::Tiff, BitDepth::Eight, 255.0),
            (OutputFormat::Tiff, BitDepth::Sixteen, 65535.0),
        ] {
            let back = decode(&encode_image_bytes(&original, format, depth).unwrap());
            assert_eq!((back.width, back.height), (original.width, original.height));
            // Half a code from rounding, plus the sRGB pair's own round-trip error (< 2e-6, see srgb.rs).
            let tolerance = 0.5 + 2e-6 * max;
            for (o, b) in original.pixels.iter().zip(&back.pixels) {
                for c in 0..4 {
                    let (eo, eb) = if c < 3 { (linear_to_srgb(o[c]), linear_to_srgb(b[c])) } else { (o[c], b[c]) };
                    let codes = (eo - eb).abs() * max;
                    assert!(codes <= tolerance, "{format:?} {depth:?} channel {c}: {o:?} -> {b:?}, {codes} codes");
                }
            }
        }
    }

    #[test]
    fn tiffs_declare_their_fourth_sample_as_unassociated_alpha() {
        use tiff::decoder::Decoder;
        use tiff::tags::Tag;
        for depth in [BitDepth::Eight, BitDepth::Sixteen] {
            let bytes = encode_image_bytes(&test_image(5, 3), OutputFormat::Tiff, depth).unwrap();
            let mut tiff = Decoder::new(Cursor::new(bytes)).unwrap();
            let field = |tiff: &mut Decoder<_>, tag| tiff.get_tag_u32_vec(tag).unwrap();
            assert_eq!(field(&mut tiff, Tag::SamplesPerPixel), [4], "{depth:?}");
            assert_eq!(field(&mut tiff, Tag::PhotometricInterpretation), [2], "{depth:?}: RGB");
            // Without ExtraSamples a reader sees four samples of RGB (libtiff warns and guesses).
            assert_eq!(field(&mut tiff, Tag::ExtraSamples), [2], "{depth:?}: unassociated alpha");
        }
    }

    /// A smooth image with texture: compressible, unlike [`test_image`]'s noise, which every level stores.
    fn smooth_image(width: u32, height: u32) -> LinearImage {
        let mut image = LinearImage::filled(width, height, [0.0; 4]);
        for (i, p) in image.pixels.iter_mut().enumerate() {
            let (x, y) = ((i as u32 % width) as f32, (i as u32 / width) as f32);
            let wave = 0.5 + 0.4 * (0.11 * x + 0.07 * y).sin() * (0.05 * x * y / (1.0 + x)).cos();
            *p =
                [wave, x / width as f32, y / height as f32, if ((x + y) as u32).is_multiple_of(7) { 0.5 } else { 1.0 }];
        }
        image
    }

    #[test]
    fn png_compression_levels_write_different_bytes_of_the_same_pixels() {
        let image = smooth_image(160, 120);
        for depth in [BitDepth::Eight, BitDepth::Sixteen] {
            let files: Vec<Vec<u8>> = [Compression::Fast, Compression::Default, Compression::Best]
                .into_iter()
                .map(|c| encode_image_bytes_with(&image, OutputFormat::Png, depth, c).unwrap())
                .collect();
            assert_ne!(files[0], files[1], "{depth:?}");
            assert_ne!(files[1], files[2], "{depth:?}");
            assert!(files[2].len() < files[0].len(), "{depth:?}: best {} vs fast {}", files[2].len(), files[0].len());
            let pixels: Vec<LinearImage> = files.iter().map(|f| decode(f)).collect();
            assert_eq!(pixels[0], pixels[1]);
            assert_eq!(pixels[1], pixels[2]);
        }
    }

    #[test]
    fn png_codes_match_the_image_crates_encoding_of_the_direct_formula() {
        // The table-driven 8-bit codes in the file, read back by `image`, are the direct formula's codes.
        let image = smooth_image(64, 48);
        let direct: Vec<u8> = image
            .pixels
            .iter()
            .flat_map(|&[r, g, b, a]| {
                [srgb_code(r, 255.0), srgb_code(g, 255.0), srgb_code(b, 255.0), (a.clamp(0.0, 1.0) * 255.0).round()]
            })
            .map(|c| c as u8)
            .collect();
        let ours = image::load_from_memory(&encode_image_bytes(&image, OutputFormat::Png, BitDepth::Eight).unwrap())
            .unwrap()
            .into_rgba8();
        assert_eq!(ours.as_raw(), &direct);
    }

    #[test]
    fn alpha_codes_round_like_the_formula_around_every_half_code_and_over_a_sweep() {
        let formula = |a: f32, max: u16| (a.clamp(0.0, 1.0) * f32::from(max)).round() as u16;
        for max in [255u16, 65535] {
            for k in 0..=u32::from(max) {
                // The f32s nearest to the half code k + 0.5, on both sides.
                let half = ((k as f32 + 0.5) / f32::from(max)).to_bits();
                for bits in half.saturating_sub(64)..half + 64 {
                    let a = f32::from_bits(bits);
                    assert_eq!(alpha_code(a, max), formula(a, max), "{a} at {max}");
                }
            }
            for bits in (0..=1.0f32.to_bits()).step_by(4099) {
                let a = f32::from_bits(bits);
                assert_eq!(alpha_code(a, max), formula(a, max), "{a} at {max}");
            }
            for a in [f32::NAN, -1.0, -0.0, 0.0, 0.49999997 / f32::from(max), 1.0, 2.0, f32::INFINITY] {
                let want = if a.is_nan() { 0 } else { formula(a, max) };
                assert_eq!(alpha_code(a, max), want, "{a} at {max}");
            }
        }
    }

    #[test]
    fn the_counted_alpha_is_what_the_file_holds() {
        let image = smooth_image(61, 17);
        for (format, depth) in [
            (OutputFormat::Png, BitDepth::Eight),
            (OutputFormat::Tiff, BitDepth::Sixteen),
            (OutputFormat::Exr, BitDepth::Eight),
        ] {
            let (bytes, counts) = encode_image_counted(&image, format, depth, Compression::Fast).unwrap();
            let back = decode(&bytes);
            let nonzero = back.pixels.iter().filter(|p| p[3] > 0.0).count();
            let full = back.pixels.iter().filter(|p| p[3] >= 1.0).count();
            assert_eq!(counts, AlphaCounts { total: 61 * 17, nonzero, full }, "{format:?} {depth:?}");
            assert!(full > 0 && full < nonzero, "{format:?}: the image has both kinds");
        }
    }

    #[test]
    fn integer_outputs_clamp_out_of_range_and_nan() {
        let image = LinearImage {
            width: 2,
            height: 1,
            pixels: vec![[2.0, -1.0, f32::NAN, 1.5], [f32::INFINITY, 0.0, 0.0, f32::NAN]],
        };
        let back = decode(&encode_image_bytes(&image, OutputFormat::Png, BitDepth::Sixteen).unwrap());
        assert_eq!(back.pixels[0], [1.0, 0.0, 0.0, 1.0]);
        assert_eq!(back.pixels[1], [1.0, 0.0, 0.0, 0.0]);
    }

    #[test]
    fn exr_round_trip_is_bit_exact() {
        let mut image = test_image(19, 11);
        image.pixels[0] = [0.0, 1e-30, 65504.0, 0.25];
        image.pixels[1] = [3.5, 1e6, 1.0 + f32::EPSILON, 1.0];
        let back = decode(&encode_image_bytes(&image, OutputFormat::Exr, BitDepth::Eight).unwrap());
        assert_eq!(back, image);
    }

    #[test]
    fn exr_never_contains_nan() {
        let image =
            LinearImage { width: 2, height: 1, pixels: vec![[f32::NAN, 0.5, 2.0, 0.75], [1.0, 1.0, 1.0, f32::NAN]] };
        let bytes = encode_image_bytes(&image, OutputFormat::Exr, BitDepth::Sixteen).unwrap();
        let raw = image::load_from_memory(&bytes).unwrap().into_rgba32f();
        assert!(raw.as_raw().iter().all(|v| !v.is_nan()), "{:?}", raw.as_raw());
        assert_eq!(raw.as_raw()[..4], [0.0, 0.5, 2.0, 0.75]);
    }

    #[test]
    fn empty_or_inconsistent_images_are_refused() {
        let empty = LinearImage { width: 0, height: 4, pixels: vec![] };
        let short = LinearImage { width: 2, height: 2, pixels: vec![[0.0; 4]; 3] };
        for image in [empty, short] {
            let result = encode_image_bytes(&image, OutputFormat::Png, BitDepth::Eight);
            assert!(matches!(result, Err(Error::ImageWrite { .. })), "{result:?}");
        }
    }

    #[test]
    fn output_format_follows_the_extension_in_any_case() {
        assert_eq!(OutputFormat::from_path(Path::new("out/a.PNG")).unwrap(), OutputFormat::Png);
        assert_eq!(OutputFormat::from_path(Path::new("a.tiff")).unwrap(), OutputFormat::Tiff);
        assert_eq!(OutputFormat::from_path(Path::new("a.Tif")).unwrap(), OutputFormat::Tiff);
        assert_eq!(OutputFormat::from_path(Path::new("a.exr")).unwrap(), OutputFormat::Exr);
        for bad in ["a.jpg", "png", "a.png.bak", ""] {
            let result = OutputFormat::from_path(Path::new(bad));
            assert!(matches!(result, Err(Error::UnsupportedOutput { .. })), "{bad}: {result:?}");
        }
    }

    fn entries(folder: &Path) -> Vec<String> {
        let mut names: Vec<_> =
            fs::read_dir(folder).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
        names.sort();
        names
    }

    #[test]
    fn writes_and_replaces_the_target_leaving_no_temporary() {
        let folder = tempfile::tempdir().unwrap();
        let path = folder.path().join("out.png");
        fs::write(&path, b"old").unwrap();
        let image = test_image(5, 4);
        encode_image(&image, &path, BitDepth::Sixteen).unwrap();
        assert_eq!(entries(folder.path()), ["out.png"]);
        assert_eq!(fs::read(&path).unwrap(), encode_image_bytes(&image, OutputFormat::Png, BitDepth::Sixteen).unwrap());
    }

    #[test]
    fn fails_when_the_parent_folder_is_missing() {
        let folder = tempfile::tempdir().unwrap();
        let path = folder.path().join("missing").join("out.exr");
        let result = encode_image(&test_image(2, 2), &path, BitDepth::Eight);
        assert!(matches!(&result, Err(Error::ImageWrite { path: p, .. }) if *p == path), "{result:?}");
        assert!(entries(folder.path()).is_empty());
    }

    #[test]
    fn failed_rename_removes_the_temporary() {
        let folder = tempfile::tempdir().unwrap();
        let path = folder.path().join("taken.tif");
        fs::create_dir(&path).unwrap();
        let result = encode_image(&test_image(2, 2), &path, BitDepth::Eight);
        assert!(matches!(&result, Err(Error::ImageWrite { path: p, .. }) if *p == path), "{result:?}");
        assert_eq!(entries(folder.path()), ["taken.tif"]);
    }

    #[test]
    fn unknown_extension_writes_nothing() {
        let folder = tempfile::tempdir().unwrap();
        let result = encode_image(&test_image(2, 2), &folder.path().join("out.jpg"), BitDepth::Eight);
        assert!(matches!(result, Err(Error::UnsupportedOutput { .. })), "{result:?}");
        assert!(entries(folder.path()).is_empty());
    }
}
