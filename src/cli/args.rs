//! The command line as typed: the main job's arguments, the argument groups commands share, and the value
//! parsers that turn text into typed values at parse time.
//!
//! Values that take a comma-separated list accept a leading minus (`--view -20,25`, `--principal
//! -1837.5,1120`) as well as the `--view=-20,25` form. A value parser's error names the flag and the value in
//! clap's one error line (`invalid value '10' for '--view <YAW,PITCH[,ROLL]>': ...`).

use crate::camera::{camera_from_exif, FocalSource, Intrinsics};
use crate::error::{Error, Result};
use crate::io::{Compression, ExifCamera, OutputFormat};
use crate::optics::material::{ior_of, validate_ior, Material};
use crate::optics::Polarization;
use crate::resample::{Interpolation, Precision};
use crate::view::Orientation;
use clap::{Args, ValueEnum};
use glam::{DVec2, DVec3};
use std::path::PathBuf;

/// The largest output side accepted, pixels.
pub const MAX_SIDE: u32 = 16384;
/// The largest output image accepted, pixels.
pub const MAX_PIXELS: u64 = 1 << 26;
/// The most grid tiles per side.
pub const MAX_GRID_SIDE: u32 = 16;

/// The photo's camera and the drop's material: the arguments shared by every command that looks through a
/// drop in a photo (the main job, `project`, `stereo`, and the commands to come). Flatten it with
/// `#[command(flatten)]`; [`CameraArgs::camera`] and [`CameraArgs::ior`] turn it into the library's types.
#[derive(Clone, Debug, Default, Args)]
pub struct CameraArgs {
    /// Focal length of the photo's camera in pixels.
    #[arg(long, value_name = "F", group = "focal", allow_hyphen_values = true, value_parser = positive)]
    pub focal_px: Option<f64>,

    /// Horizontal field of view of the photo's camera in degrees.
    #[arg(long, value_name = "DEG", group = "focal", allow_hyphen_values = true, value_parser = camera_hfov)]
    pub hfov: Option<f64>,

    /// 35 mm-equivalent focal length of the photo's camera in mm (diagonal-based, as cameras report it).
    #[arg(long = "focal-35mm", value_name = "MM", group = "focal", allow_hyphen_values = true, value_parser = positive)]
    pub focal_35mm: Option<f64>,

    /// Principal point in photo pixels, X,Y [default: the image centre ((W-1)/2, (H-1)/2)].
    #[arg(long, value_name = "X,Y", allow_hyphen_values = true, value_parser = xy)]
    pub principal: Option<DVec2>,

    /// Refractive index of the drop relative to air, finite and above 1 [default: 1.333, water].
    #[arg(long, value_name = "MU", conflicts_with = "material", allow_hyphen_values = true, value_parser = ior)]
    pub ior: Option<f64>,

    /// Drop material: water (1.333), acrylic (1.49) or glass (1.52).
    #[arg(long, value_name = "NAME", value_enum, ignore_case = true)]
    pub material: Option<Material>,
}

impl CameraArgs {
    /// Whether a focal flag was given.
    #[must_use]
    pub fn has_focal(&self) -> bool {
        self.focal_px.is_some() || self.hfov.is_some() || self.focal_35mm.is_some()
    }

    /// The drop's index of refraction (from `--ior`, `--material`, or water's).
    pub fn ior(&self) -> Result<f64> {
        ior_of(self.ior, self.material)
    }

    /// The camera of a `width` × `height` photo from the focal flags, else from `exif` (with the photo's EXIF
    /// orientation) when given; `None` when neither knows the focal length.
    pub fn camera(
        &self,
        width: u32,
        height: u32,
        exif: Option<(&ExifCamera, u8)>,
    ) -> Result<Option<(Intrinsics, FocalSource)>> {
        let principal = self.principal;
        if let Some(f) = self.focal_px {
            let k = Intrinsics::from_focal_px(f, width, height, principal)
                .map_err(|e| Error::invalid("--focal-px/--principal", f, e.to_string()))?;
            return Ok(Some((k, FocalSource::FocalPx)));
        }
        if let Some(deg) = self.hfov {
            let k = Intrinsics::from_hfov(deg.to_radians(), width, height, principal)
                .map_err(|_| Error::invalid("--hfov", deg, "must be in (0, 180) degrees"))?;
            return Ok(Some((k, FocalSource::HorizontalFov)));
        }
        if let Some(f) = self.focal_35mm {
            return Ok(Some((Intrinsics::from_focal_35mm(f, width, height, principal)?, FocalSource::Focal35mm)));
        }
        match exif {
            Some((exif, orientation)) => camera_from_exif(exif, orientation, width, height, principal),
            None => Ok(None),
        }
    }
}

/// `camera: fx 3200.00 px, fy 3200.00 px, principal point (319.50, 239.50), from --focal-px`.
#[must_use]
pub fn describe_camera(k: &Intrinsics, source: &FocalSource) -> String {
    let from = match source {
        FocalSource::Exif(detail) => format!("EXIF ({detail})"),
        FocalSource::FocalPx => "--focal-px".into(),
        FocalSource::HorizontalFov => "--hfov".into(),
        FocalSource::Focal35mm => "--focal-35mm (diagonal-based)".into(),
        FocalSource::Given => "given".into(),
    };
    format!("camera: fx {:.2} px, fy {:.2} px, principal point ({:.2}, {:.2}), from {from}", k.fx, k.fy, k.cx, k.cy)
}

/// The drop's circle in the photo, as the main job and `project` take it.
#[derive(Clone, Debug, Args)]
pub struct DropArgs {
    /// Centre of the drop's circle in photo pixels, X,Y (the centre of the top-left pixel is 0,0).
    #[arg(long, value_name = "X,Y", allow_hyphen_values = true, value_parser = xy)]
    pub center: DVec2,

    /// Radius of the drop's circle in photo pixels (at least 2).
    #[arg(long, value_name = "R", allow_hyphen_values = true, value_parser = radius_px)]
    pub radius: f64,
}

/// The main job's drop: a circle given (both flags or neither), refined on request, or else the drop
/// `detect` finds ([`super::locate`]).
#[derive(Clone, Debug, Default, Args)]
pub struct DropChoice {
    /// Centre of the drop's circle in photo pixels, X,Y (the centre of the top-left pixel is 0,0); with
    /// --radius [default: the best drop `detect` finds].
    #[arg(long, value_name = "X,Y", allow_hyphen_values = true, value_parser = xy, requires = "radius")]
    pub center: Option<DVec2>,

    /// Radius of the drop's circle in photo pixels (at least 2); with --center.
    #[arg(long, value_name = "R", allow_hyphen_values = true, value_parser = radius_px, requires = "center")]
    pub radius: Option<f64>,

    /// Refine the given circle to the drop's silhouette (as `refine` does) and use the refined one (without
    /// --center there is no given circle: a detected drop is fitted by detect's own edge pass, and refined
    /// fully when its edge is blurred).
    #[arg(long)]
    pub refine: bool,

    /// Use the given circle without checking it against the photo's drop edge (the check is one edge pass at
    /// the circle, 12-25 ms for a 160 px drop, and a full refinement, about 1 s, when that pass finds the edge
    /// elsewhere; for a circle already refined, or a sequence).
    #[arg(long = "no-check", requires = "center", conflicts_with = "refine")]
    pub no_check: bool,

    /// Without --center/--radius: use the N-th drop of `detect`'s list, 1-based as `detect` prints them
    /// (1 is the best) [default: 1].
    #[arg(long = "drop", value_name = "N", conflicts_with = "center", value_parser = one_based)]
    pub drop_rank: Option<usize>,
}

/// The mapping model of the main job.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum ModelChoice {
    /// The seed paper's orthographic model.
    Ortho,
    /// The exact central model (needs the focal length).
    Perspective,
}

/// A panorama of the drop's whole field.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum PanoramaKind {
    /// Equirectangular, in the camera frame.
    Equirect,
    /// Equidistant fisheye about the drop axis.
    Fisheye,
}

impl PanoramaKind {
    /// The name as typed (`equirect`, `fisheye`).
    #[must_use]
    pub fn name(self) -> String {
        self.to_possible_value().map(|v| v.get_name().to_owned()).unwrap_or_default()
    }
}

/// Two positive whole numbers `AxB` (a size WxH or a grid CxR).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Dims {
    /// Width, or columns.
    pub width: u32,
    /// Height, or rows.
    pub height: u32,
}

/// The main job: `drop-undistort PHOTO [--center X,Y --radius R] [options]`.
#[derive(Clone, Debug, Args)]
pub struct UndistortArgs {
    /// The photo with the drop (.png 8/16-bit, .jpg, .tif, .exr, .hdr); or an image sequence: several
    /// photos, a folder, or a quoted pattern with `*`/`?` in the file name ('frames/*.png').
    #[arg(value_name = "PHOTO", required = true, num_args = 1..)]
    pub photos: Vec<PathBuf>,

    /// The drop's circle, or which detected drop.
    #[command(flatten)]
    pub drop: DropChoice,

    /// The camera and the drop's material.
    #[command(flatten)]
    pub camera: CameraArgs,

    #[command(flatten)]
    pub shape: super::shape_args::ShapeArgs,

    /// Mapping model [default: perspective when the focal length is known, else ortho].
    #[arg(long, value_name = "MODEL", value_enum)]
    pub model: Option<ModelChoice>,

    /// A perspective view YAW,PITCH[,ROLL] in degrees (yaw right, pitch up); repeatable.
    #[arg(long, value_name = "YAW,PITCH[,ROLL]", allow_hyphen_values = true, value_parser = view_angles)]
    pub view: Vec<Orientation>,

    /// Horizontal field of view of each --view, degrees, in (0, 180).
    #[arg(long, value_name = "DEG", default_value = "60", allow_hyphen_values = true, value_parser = view_fov)]
    pub fov: f64,

    /// Size of each perspective view or grid tile, WxH [default: from the drop's resolution].
    #[arg(long, value_name = "WxH", value_parser = image_size)]
    pub size: Option<Dims>,

    /// A Figure-9-style grid of COLUMNSxROWS views spanning the drop's field of view (at most 16x16).
    #[arg(long, value_name = "CxR", value_parser = grid)]
    pub grid: Option<Dims>,

    /// A panorama of the drop's whole field: equirect (camera frame) or fisheye (equidistant, about the drop
    /// axis); repeatable.
    #[arg(long, value_name = "KIND", value_enum)]
    pub panorama: Vec<PanoramaKind>,

    /// Interpolation kernel.
    #[arg(long, value_name = "KERNEL", value_enum, default_value_t = Interpolation::Bicubic)]
    pub interp: Interpolation,

    /// Samples per axis per output pixel, at least (more are taken where an output pixel covers several
    /// photo pixels); 1 to 8.
    #[arg(long, value_name = "N", default_value = "1", allow_hyphen_values = true,
          value_parser = clap::value_parser!(u32).range(1..=8))]
    pub supersample: u32,

    /// Arithmetic of the resampling taps: f32 (positions rounded to f32, within 2⁻²⁴ of their size) or f64
    /// (positions exact to the geometry's 1e-9 px); the geometry is f64 either way.
    #[arg(long, value_name = "PRECISION", value_enum, default_value_t = Precision::F32)]
    pub taps: Precision,

    /// Keep the drop's Fresnel loss instead of dividing by its transmittance.
    #[arg(long)]
    pub no_radiometric: bool,

    /// Transmittance used by the radiometric correction: exact (polarization-averaged) or scalar (1-R)^2.
    #[arg(long, value_name = "KIND", value_enum, default_value_t = Polarization::Exact)]
    pub transmittance: Polarization,

    /// Output: a file when one image is asked for, otherwise a folder [default: a folder named after the
    /// photo]. The extension picks the format: .png, .tif, .exr. Missing parent folders are created (and
    /// removed again if the run fails).
    #[arg(short, long, value_name = "PATH")]
    pub out: Option<PathBuf>,

    /// Format of the images written into a folder [default: exr for float photos (EXR, HDR, float TIFF), else
    /// png]; PNG and TIFF are written 16-bit from 16-bit or float photos, else 8-bit.
    #[arg(long, value_name = "FORMAT", value_enum)]
    pub format: Option<OutputFormat>,

    /// PNG compression: fast (fdeflate, the Paeth filter), default (zlib 6, adaptive filters) or best (zlib 9,
    /// adaptive filters); the pixels are the same, only size and time differ.
    #[arg(long, value_name = "LEVEL", value_enum, default_value_t = Compression::Fast)]
    pub compression: Compression,

    /// Image sequences: refine the drop's circle on every frame, each from the previous frame's, and rebuild
    /// the maps when it moved by more than 0.05 px (a drop that moves between frames).
    #[arg(long, conflicts_with = "no_check")]
    pub track: bool,

    /// Write a machine-readable JSON report here (missing parent folders are created).
    #[arg(long, value_name = "PATH")]
    pub json: Option<PathBuf>,

    /// Print the time of each stage on stderr: decode, locate (finding or checking the drop's circle), map,
    /// resample, encode (an image sequence: locate and map once, the others summed over the frames).
    #[arg(long)]
    pub timing: bool,

    /// Worker threads, 1 to 256 [default: all cores]; the output is the same for any number.
    #[arg(long, value_name = "N", value_parser = threads)]
    pub threads: Option<usize>,
}

/// Most worker threads: beyond the cores they only cost (1000 threads took 11.6 s of wall time for an 8 × 6
/// view that one thread makes in 0.1 s).
pub const MAX_THREADS: usize = 256;

/// The value parser of `--threads`: a whole number from 1 to [`MAX_THREADS`].
pub fn threads(text: &str) -> Result<usize, String> {
    match one_based(text) {
        Ok(n) if n <= MAX_THREADS => Ok(n),
        Ok(_) => Err(format!(
            "must be a whole number from 1 to {MAX_THREADS} (worker threads beyond the cores only cost time)"
        )),
        Err(_) => Err(format!("must be a whole number from 1 to {MAX_THREADS} (leave it out for all cores)")),
    }
}

/// A 1-based rank (`--drop N`): a whole number of at least 1.
pub fn one_based(text: &str) -> Result<usize, String> {
    match text.trim().parse::<usize>() {
        Ok(n) if n >= 1 => Ok(n),
        _ => Err("must be a whole number of at least 1".into()),
    }
}

/// A finite number.
pub fn finite(text: &str) -> Result<f64, String> {
    text.trim().parse::<f64>().ok().filter(|v| v.is_finite()).ok_or_else(|| "must be a finite number".into())
}

/// A finite positive number.
pub fn positive(text: &str) -> Result<f64, String> {
    finite(text).and_then(|v| if v > 0.0 { Ok(v) } else { Err("must be positive".into()) })
}

/// An index of refraction: finite and above 1 (the one check, [`validate_ior`]).
pub fn ior(text: &str) -> Result<f64, String> {
    let v = text.trim().parse::<f64>().map_err(|_| "must be a finite number greater than 1".to_owned())?;
    validate_ior(v).map_err(|_| "must be a finite number greater than 1".into())
}

/// A drop circle's radius in photo pixels: at least [`crate::drop::circle::MIN_RADIUS_PX`].
pub fn radius_px(text: &str) -> Result<f64, String> {
    let min = crate::drop::circle::MIN_RADIUS_PX;
    finite(text).and_then(|r| if r >= min { Ok(r) } else { Err(format!("must be at least {min} px")) })
}

/// The camera's horizontal field of view, degrees, in (0, 180).
pub fn camera_hfov(text: &str) -> Result<f64, String> {
    finite(text).and_then(|d| if d > 0.0 && d < 180.0 { Ok(d) } else { Err("must be in (0, 180) degrees".into()) })
}

/// A perspective view's horizontal field of view, degrees, in (0, 180).
pub fn view_fov(text: &str) -> Result<f64, String> {
    finite(text).ok().filter(|d| *d > 0.0 && *d < 180.0).ok_or_else(|| {
        "a perspective view needs a field of view in (0, 180) degrees; use --panorama for wider views".into()
    })
}

/// `min` to `max` comma-separated finite numbers.
pub fn numbers(text: &str, min: usize, max: usize) -> Result<Vec<f64>, String> {
    let parts: Vec<&str> = text.split(',').collect();
    if parts.len() < min || parts.len() > max {
        let want = if min == max { format!("{min}") } else { format!("{min} to {max}") };
        return Err(format!("must be {want} comma-separated numbers"));
    }
    parts.iter().map(|p| finite(p).map_err(|_| "must be comma-separated finite numbers".to_owned())).collect()
}

/// `X,Y`.
pub fn xy(text: &str) -> Result<DVec2, String> {
    numbers(text, 2, 2).map(|v| DVec2::new(v[0], v[1]))
}

/// `X,Y,Z`.
pub fn xyz(text: &str) -> Result<DVec3, String> {
    numbers(text, 3, 3).map(|v| DVec3::new(v[0], v[1], v[2]))
}

/// One positive number or several, comma-separated (`A` or `A1,A2`).
pub fn positive_list(text: &str) -> Result<Vec<f64>, String> {
    let v = numbers(text, 1, 64)?;
    if v.iter().all(|x| *x > 0.0) {
        Ok(v)
    } else {
        Err("must be positive".into())
    }
}

/// `YAW,PITCH[,ROLL]` in degrees.
pub fn view_angles(text: &str) -> Result<Orientation, String> {
    numbers(text, 2, 3).map(|a| Orientation::from_degrees(a[0], a[1], a.get(2).copied().unwrap_or(0.0)))
}

/// `AxB`, two positive whole numbers.
pub fn dims(text: &str) -> Result<Dims, String> {
    let bad = || "must be two positive whole numbers like 640x480".to_owned();
    let (a, b) = text.split_once(['x', 'X']).ok_or_else(bad)?;
    let width: u32 = a.trim().parse().map_err(|_| bad())?;
    let height: u32 = b.trim().parse().map_err(|_| bad())?;
    if width == 0 || height == 0 {
        return Err(bad());
    }
    Ok(Dims { width, height })
}

/// An output image size `WxH` within [`MAX_SIDE`] and [`MAX_PIXELS`].
pub fn image_size(text: &str) -> Result<Dims, String> {
    let d = dims(text)?;
    within_limits(d.width, d.height).map_err(|e| e.to_string())?;
    Ok(d)
}

/// A grid `CxR` of at most [`MAX_GRID_SIDE`] tiles a side.
pub fn grid(text: &str) -> Result<Dims, String> {
    let d = dims(text)?;
    if d.width > MAX_GRID_SIDE || d.height > MAX_GRID_SIDE {
        return Err(format!("must be at most {MAX_GRID_SIDE}x{MAX_GRID_SIDE}"));
    }
    Ok(d)
}

/// Whether a `w` × `h` image is within the limits; the error says which.
pub fn within_limits(w: u32, h: u32) -> Result<(), String> {
    if w > MAX_SIDE || h > MAX_SIDE || u64::from(w) * u64::from(h) > MAX_PIXELS {
        return Err(format!("exceeds the limit of {MAX_SIDE} px per side and {MAX_PIXELS} px in all"));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cli::{parse, Command};

    fn main_job(args: &[&str]) -> std::result::Result<UndistortArgs, clap::Error> {
        let cli = parse(std::iter::once("drop-undistort").chain(args.iter().copied()))?;
        assert!(cli.command.is_none());
        Ok(cli.undistort.expect("the main job's arguments"))
    }

    #[test]
    fn negative_pairs_parse_as_typed() {
        let args = main_job(&[
            "p.png",
            "--center",
            "-3,4",
            "--radius",
            "9",
            "--view",
            "-20,25",
            "--view=-5,-6,7",
            "--principal",
            "-1837.5,1120",
        ])
        .unwrap();
        assert_eq!(
            args.view,
            [Orientation::from_degrees(-20.0, 25.0, 0.0), Orientation::from_degrees(-5.0, -6.0, 7.0)]
        );
        assert_eq!(args.camera.principal, Some(DVec2::new(-1837.5, 1120.0)));
        assert_eq!(args.drop.center, Some(DVec2::new(-3.0, 4.0)));
        let args = main_job(&["p.png", "--center=-3,4", "--radius=9", "--principal=-1837.5,1120"]).unwrap();
        assert_eq!(
            (args.drop.center, args.camera.principal),
            (Some(DVec2::new(-3.0, 4.0)), Some(DVec2::new(-1837.5, 1120.0)))
        );
    }

    #[test]
    fn bad_values_name_the_flag_and_the_value() {
        let e = main_job(&["p.png", "--center", "1,1", "--radius", "9", "--view", "10"]).unwrap_err().to_string();
        assert!(e.contains("--view") && e.contains("'10'"), "{e}");
        let e = main_job(&["p.png", "--center", "1,1", "--radius", "nan"]).unwrap_err().to_string();
        assert!(e.contains("--radius") && e.contains("nan"), "{e}");
        assert!(dims("0x5").is_err() && dims("12").is_err());
        assert_eq!(dims("640x480").unwrap(), Dims { width: 640, height: 480 });
        assert!(image_size("20000x100").unwrap_err().contains("limit"));
    }

    #[test]
    fn focal_options_are_mutually_exclusive() {
        let r = main_job(&["p.png", "--center", "1,1", "--radius", "9", "--focal-px", "100", "--hfov", "40"]);
        assert!(r.is_err());
        let r = main_job(&["p.png", "--center", "1,1", "--radius", "9", "--ior", "1.4", "--material", "glass"]);
        assert!(r.is_err());
    }

    #[test]
    fn center_and_radius_come_together_or_not_at_all() {
        let e = main_job(&["p.png", "--center", "1,1"]).unwrap_err().to_string();
        assert!(e.contains("--radius"), "{e}");
        let e = main_job(&["p.png", "--radius", "9"]).unwrap_err().to_string();
        assert!(e.contains("--center"), "{e}");
        let args = main_job(&["p.png", "--drop", "2"]).unwrap();
        assert_eq!((args.drop.center, args.drop.radius, args.drop.drop_rank), (None, None, Some(2)));
        assert!(main_job(&["p.png", "--center", "1,1", "--radius", "9", "--drop", "2"]).is_err());
        assert!(main_job(&["p.png", "--drop", "0"]).unwrap_err().to_string().contains("--drop"));
    }

    #[test]
    fn threads_zero_is_refused_at_parse_time() {
        let e = main_job(&["p.png", "--center", "1,1", "--radius", "9", "--threads", "0"]).unwrap_err().to_string();
        assert!(e.contains("--threads") && e.contains("'0'"), "{e}");
    }

    #[test]
    fn a_subcommand_word_selects_the_subcommand() {
        let cli = parse(["drop-undistort", "render", "s.toml", "-o", "r.exr"]).unwrap();
        assert!(matches!(cli.command, Some(Command::Render(_))) && cli.undistort.is_none());
    }
}
