//! The command line as typed: clap's derive structs and the small value parsers they need.
//!
//! Values that take a comma-separated pair accept a leading minus (`--view -20,25`, `--principal
//! -1837.5,1120`) as well as the `--view=-20,25` form.

use clap::Parser;
use std::path::PathBuf;

/// See the world through a water drop: invert a drop's refraction and resample upright views of what it sees.
#[derive(Debug, Parser)]
#[command(name = "drop-undistort", version, about, long_about = None, after_help = AFTER_HELP, args_override_self = true)]
pub struct UndistortArgs {
    /// The photo with the drop (.png 8/16-bit, .jpg, .tif, .exr, .hdr).
    pub photo: PathBuf,

    /// Centre of the drop's circle in photo pixels, X,Y (the centre of the top-left pixel is 0,0).
    #[arg(long, value_name = "X,Y", allow_hyphen_values = true)]
    pub center: String,

    /// Radius of the drop's circle in photo pixels (at least 2).
    #[arg(long, value_name = "R", allow_hyphen_values = true)]
    pub radius: String,

    /// Focal length of the photo's camera in pixels.
    #[arg(long, value_name = "F", group = "focal", allow_hyphen_values = true)]
    pub focal_px: Option<String>,

    /// Horizontal field of view of the photo's camera in degrees.
    #[arg(long, value_name = "DEG", group = "focal", allow_hyphen_values = true)]
    pub hfov: Option<String>,

    /// 35 mm-equivalent focal length of the photo's camera in mm (diagonal-based, as cameras report it).
    #[arg(long = "focal-35mm", value_name = "MM", group = "focal", allow_hyphen_values = true)]
    pub focal_35mm: Option<String>,

    /// Principal point in photo pixels, X,Y [default: the image centre ((W-1)/2, (H-1)/2)].
    #[arg(long, value_name = "X,Y", allow_hyphen_values = true)]
    pub principal: Option<String>,

    /// Refractive index of the drop relative to air [default: 1.333, water].
    #[arg(long, value_name = "MU", conflicts_with = "material", allow_hyphen_values = true)]
    pub ior: Option<String>,

    /// Drop material: water (1.333), acrylic (1.49) or glass (1.52).
    #[arg(long, value_name = "NAME")]
    pub material: Option<String>,

    /// Mapping model: ortho (the seed paper's) or perspective (exact central) [default: perspective when
    /// the focal length is known, else ortho].
    #[arg(long, value_name = "MODEL")]
    pub model: Option<String>,

    /// A perspective view YAW,PITCH[,ROLL] in degrees (yaw right, pitch up); repeatable.
    #[arg(long, value_name = "YAW,PITCH[,ROLL]", allow_hyphen_values = true)]
    pub view: Vec<String>,

    /// Horizontal field of view of each --view, degrees, in (0, 180).
    #[arg(long, value_name = "DEG", default_value = "60", allow_hyphen_values = true)]
    pub fov: String,

    /// Size of each perspective view or grid tile, WxH [default: from the drop's resolution].
    #[arg(long, value_name = "WxH")]
    pub size: Option<String>,

    /// A Figure-9-style grid of COLUMNSxROWS views spanning the drop's field of view.
    #[arg(long, value_name = "CxR")]
    pub grid: Option<String>,

    /// A panorama of the drop's whole field: equirect (camera frame) or fisheye (equidistant, about the
    /// drop axis); repeatable.
    #[arg(long, value_name = "KIND")]
    pub panorama: Vec<String>,

    /// Interpolation: nearest, bilinear, bicubic or lanczos3.
    #[arg(long, value_name = "KERNEL", default_value = "bicubic")]
    pub interp: String,

    /// Samples per axis per output pixel, at least (more are taken where an output pixel covers several
    /// photo pixels).
    #[arg(long, value_name = "N", default_value = "1", allow_hyphen_values = true)]
    pub supersample: String,

    /// Keep the drop's Fresnel loss instead of dividing by its transmittance.
    #[arg(long)]
    pub no_radiometric: bool,

    /// Transmittance used by the radiometric correction: exact (polarization-averaged) or scalar (1-R)^2.
    #[arg(long, value_name = "KIND", default_value = "exact")]
    pub transmittance: String,

    /// Output: a file when one image is asked for, otherwise a folder [default: a folder named after the
    /// photo]. The extension picks the format: .png, .tif, .exr.
    #[arg(short, long, value_name = "PATH")]
    pub out: Option<PathBuf>,

    /// Format of the images written into a folder: png, tif or exr [default: exr for EXR/HDR photos, else
    /// png].
    #[arg(long, value_name = "FORMAT")]
    pub format: Option<String>,

    /// Write a machine-readable JSON report here.
    #[arg(long, value_name = "PATH")]
    pub json: Option<PathBuf>,

    /// Print the time of each stage (decode, map, resample, encode) on stderr.
    #[arg(long)]
    pub timing: bool,

    /// Worker threads [default: all cores]; the output is the same for any number.
    #[arg(long, value_name = "N")]
    pub threads: Option<usize>,
}

const AFTER_HELP: &str = "\
Conventions: OpenCV pixels (x right, y down, the centre of the top-left pixel is 0,0); views in the drop
frame (forward = from the camera through the drop); alpha = validity (0 no data, 1 trusted).

Forward simulation: drop-undistort render SCENE.toml -o out.exr [--truth truth.json] (see render --help).
3D points through a drop: drop-undistort project --center X,Y --radius R --focal-px F ... --point X,Y,Z
(see project --help).
Two drops as a stereo pair: drop-undistort stereo photo.png --drop X,Y,R --drop X,Y,R --focal-px F -o OUTDIR
(see stereo --help); experiments on a rendered scene: drop-undistort stereo-experiment SCENE.toml
--sweep baseline=10,20,40 (see stereo-experiment --help).

Example:
  drop-undistort examples/data/drop.png --center 383.6,207.5 --radius 160.2 --focal-px 3200";

/// Parses a finite number, naming `flag` on failure.
pub fn parse_number(flag: &str, text: &str) -> Result<f64, crate::error::Error> {
    text.trim()
        .parse::<f64>()
        .ok()
        .filter(|v| v.is_finite())
        .ok_or_else(|| crate::error::Error::invalid(flag, text, "must be a finite number"))
}

/// Parses `count` to `max` comma-separated finite numbers, naming `flag` on failure.
pub fn parse_list(flag: &str, text: &str, min: usize, max: usize) -> Result<Vec<f64>, crate::error::Error> {
    let parts: Vec<&str> = text.split(',').collect();
    if parts.len() < min || parts.len() > max {
        let want = if min == max {
            format!("{min} comma-separated numbers")
        } else {
            format!("{min} to {max} comma-separated numbers")
        };
        return Err(crate::error::Error::invalid(flag, text, format!("must be {want}")));
    }
    parts
        .iter()
        .map(|p| {
            parse_number(flag, p)
                .map_err(|_| crate::error::Error::invalid(flag, text, "must be comma-separated finite numbers"))
        })
        .collect()
}

/// Parses `AxB` into two positive integers, naming `flag` on failure.
pub fn parse_dims(flag: &str, text: &str) -> Result<(u32, u32), crate::error::Error> {
    let bad = || crate::error::Error::invalid(flag, text, "must be two positive whole numbers like 640x480");
    let (a, b) = text.split_once(['x', 'X']).ok_or_else(bad)?;
    let a: u32 = a.trim().parse().map_err(|_| bad())?;
    let b: u32 = b.trim().parse().map_err(|_| bad())?;
    if a == 0 || b == 0 {
        return Err(bad());
    }
    Ok((a, b))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn negative_pairs_parse_as_typed() {
        let args = UndistortArgs::try_parse_from([
            "drop-undistort",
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
        assert_eq!(args.view, ["-20,25", "-5,-6,7"]);
        assert_eq!(parse_list("--view", &args.view[1], 2, 3).unwrap(), [-5.0, -6.0, 7.0]);
        assert_eq!(parse_list("--principal", args.principal.as_deref().unwrap(), 2, 2).unwrap(), [-1837.5, 1120.0]);
        assert_eq!(parse_list("--center", &args.center, 2, 2).unwrap(), [-3.0, 4.0]);
    }

    #[test]
    fn bad_values_name_the_flag_and_the_value() {
        let e = parse_list("--view", "10", 2, 3).unwrap_err().to_string();
        assert!(e.contains("--view") && e.contains("10"), "{e}");
        let e = parse_number("--radius", "nan").unwrap_err().to_string();
        assert!(e.contains("--radius") && e.contains("nan"), "{e}");
        assert!(parse_dims("--size", "0x5").is_err() && parse_dims("--size", "12").is_err());
        assert_eq!(parse_dims("--size", "640x480").unwrap(), (640, 480));
    }

    #[test]
    fn focal_options_are_mutually_exclusive() {
        let r = UndistortArgs::try_parse_from([
            "drop-undistort",
            "p.png",
            "--center",
            "1,1",
            "--radius",
            "9",
            "--focal-px",
            "100",
            "--hfov",
            "40",
        ]);
        assert!(r.is_err());
    }
}
