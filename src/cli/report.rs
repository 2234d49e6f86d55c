//! The `--json` report: everything a script needs to use the views without re-deriving the geometry.

use super::output::Coverage;
use crate::camera::{FocalSource, Intrinsics};
use crate::io::SourceInfo;
use crate::resample::{MapConfig, MapStats};
use serde::Serialize;

/// The whole report.
#[derive(Debug, Serialize)]
pub struct Report {
    /// Tool name and version.
    pub tool: String,
    /// The photo and what decoding did.
    pub input: InputReport,
    /// The camera, the model, the drop and the resampling (fields of the report itself in the JSON).
    #[serde(flatten)]
    pub geometry: GeometryReport,
    /// One entry per image written.
    pub views: Vec<ViewReport>,
    /// Stage times in milliseconds.
    pub timings_ms: Timings,
    /// Warnings printed on stderr.
    pub warnings: Vec<String>,
}

/// What the views of one photo and of every frame of a sequence share: the camera, the model, the drop and
/// how views were resampled.
#[derive(Debug, Serialize)]
pub struct GeometryReport {
    /// The camera, if known.
    pub camera: Option<CameraReport>,
    /// The mapping model: `ortho` or `perspective`.
    pub model: String,
    /// Index of refraction used.
    pub ior: f64,
    /// The drop (of a sequence: on the reference frame).
    pub drop: DropReport,
    /// Where the drop's circle came from: given (and checked against the photo's edge), refined or detected
    /// (of a sequence: on the reference frame).
    pub circle_source: super::locate::CircleSource,
    /// How views were resampled.
    pub resampling: MapConfig,
    /// How a measured profile fitted the drop's outline (`--shape silhouette` or `pendant`): which profile,
    /// its residual, and the Young–Laplace fit's Bond number and standard error; absent otherwise.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub shape_fit: Option<super::shape_args::ShapeFit>,
}

/// The photo.
#[derive(Debug, Serialize)]
pub struct InputReport {
    /// Path as given.
    pub path: String,
    /// Width after EXIF orientation.
    pub width: u32,
    /// Height after EXIF orientation.
    pub height: u32,
    /// Container format.
    pub format: String,
    /// Bits per channel in the file.
    pub bits_per_channel: u8,
    /// Channels in the file.
    pub channels: u8,
    /// Whether the file's values were linear already.
    pub linear: bool,
    /// EXIF orientation applied (1: none).
    pub orientation: u8,
    /// What decoding changed.
    pub notes: Vec<String>,
}

impl InputReport {
    /// From the decoder's findings.
    #[must_use]
    pub fn new(path: &str, info: &SourceInfo, notes: &[String]) -> Self {
        Self {
            path: path.to_owned(),
            width: info.width,
            height: info.height,
            format: info.format.to_owned(),
            bits_per_channel: info.bits_per_channel,
            channels: info.channels,
            linear: info.linear,
            orientation: info.orientation,
            notes: notes.to_vec(),
        }
    }
}

/// The camera and where its focal length came from.
#[derive(Debug, Serialize)]
pub struct CameraReport {
    /// fx, fy, cx, cy.
    pub intrinsics: Intrinsics,
    /// Source of the focal length.
    pub source: FocalSource,
    /// The photo's horizontal field of view, degrees.
    pub hfov_deg: f64,
}

/// The drop as the model sees it.
#[derive(Debug, Serialize)]
pub struct DropReport {
    /// [x, y, r] in photo pixels.
    pub circle: [f64; 3],
    /// Whether the whole circle is inside the photo.
    pub circle_inside_photo: bool,
    /// Drop axis z_d in the camera frame.
    pub axis: [f64; 3],
    /// Drop frame x_d in the camera frame.
    pub x_axis: [f64; 3],
    /// Drop frame y_d in the camera frame.
    pub y_axis: [f64; 3],
    /// Angular radius β, degrees (0 for the orthographic model).
    pub beta_deg: f64,
    /// Distance over radius Z/a = 1/sin β (null for the orthographic model).
    pub distance_over_radius: Option<f64>,
    /// Full field of view seen through the drop, degrees.
    pub fov_deg: f64,
    /// Scene angle per photo pixel at the drop centre, degrees.
    pub center_resolution_deg_per_px: f64,
}

/// One image written.
#[derive(Clone, Debug, Serialize)]
pub struct ViewReport {
    /// `perspective`, `grid`, `equirect` or `fisheye`.
    pub kind: String,
    /// The file.
    pub file: String,
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// For perspective views and grid tiles.
    pub tiles: Vec<TileReport>,
    /// For fisheye panoramas: the angle at the image circle's edge, degrees.
    pub half_fov_deg: Option<f64>,
    /// The maps' coverage and sampling (the mean over tiles for a grid): `valid_fraction` is the share of
    /// output pixels with any sample, `trusted_fraction` the mean trusted share of samples.
    pub stats: MapStats,
    /// What the file's alpha shows, counted on the written values: `has_data` the share with alpha > 0,
    /// `fully_trusted` the share with alpha = 1 (255 in an 8-bit file). The line `wrote ...` prints these.
    pub coverage: Coverage,
}

/// One perspective view, or one tile of a grid.
#[derive(Clone, Debug, Serialize)]
pub struct TileReport {
    /// Yaw, degrees (right).
    pub yaw_deg: f64,
    /// Pitch, degrees (up).
    pub pitch_deg: f64,
    /// Roll, degrees.
    pub roll_deg: f64,
    /// Horizontal field of view, degrees.
    pub hfov_deg: f64,
    /// Position in the image: [x, y, width, height].
    pub rect: [u32; 4],
}

/// Stage times.
#[derive(Clone, Debug, Default, Serialize)]
pub struct Timings {
    /// Reading and decoding the photo.
    pub decode: f64,
    /// Finding the drop's circle: detecting it, refining it or checking the given one (0 with `--no-check`).
    pub locate: f64,
    /// Building the inverse maps.
    pub map: f64,
    /// Applying them.
    pub resample: f64,
    /// Encoding and writing the images.
    pub encode: f64,
}
