//! The focal length a photo's EXIF implies: which tags to trust, and why.
//!
//! The focal-plane resolution (`FocalLength` × `FocalPlaneXResolution`) is exact at the camera's own
//! resolution; the 35 mm equivalent (`FocalLengthIn35mmFilm`, diagonal-based, rounded to whole mm) does not
//! depend on resolution. A resized photo keeps its EXIF, which makes the focal-plane route wrong, so when the
//! two disagree by more than [`EXIF_FOCAL_AGREEMENT`] the 35 mm equivalent is used and the reason reported.

use super::{FocalSource, Intrinsics};
use crate::error::Result;
use crate::io::ExifCamera;
use glam::DVec2;

/// Largest relative disagreement between the focal-plane and 35 mm-equivalent focal lengths accepted before
/// the focal-plane one is distrusted (the 35 mm value is rounded to whole mm: ~2 % at 26 mm).
pub const EXIF_FOCAL_AGREEMENT: f64 = 0.05;

/// The camera implied by `exif` for a `width` × `height` photo whose EXIF orientation is `orientation`, with
/// its source (the tags used, or why one was not); `None` when EXIF does not give the focal length.
///
/// The principal point is `principal`, or the image centre. Orientations 5–8 turn the sensor by 90°, so the
/// focal plane's x resolution then runs along the image's y.
pub fn camera_from_exif(
    exif: &ExifCamera,
    orientation: u8,
    width: u32,
    height: u32,
    principal: Option<DVec2>,
) -> Result<Option<(Intrinsics, FocalSource)>> {
    let from_35mm =
        exif.focal_length_35mm.map(|f35| Intrinsics::from_focal_35mm(f35, width, height, principal)).transpose()?;
    if let (Some(f_mm), Some((px_x, px_y))) = (exif.focal_length_mm, exif.focal_plane_px_per_mm) {
        let (rx, ry) = if (5..=8).contains(&orientation) { (px_y, px_x) } else { (px_x, px_y) };
        let mut k = Intrinsics::from_focal_px(f_mm * rx, width, height, principal)?;
        k.fy = f_mm * ry;
        let agrees = from_35mm.is_none_or(|k35| (k.fx / k35.fx - 1.0).abs() <= EXIF_FOCAL_AGREEMENT);
        if agrees {
            let detail = format!("FocalLength {f_mm} mm × FocalPlaneResolution {rx:.2} px/mm");
            return Ok(Some((k, FocalSource::Exif(detail))));
        }
        if let (Some(k35), Some(f35)) = (from_35mm, exif.focal_length_35mm) {
            let detail = format!(
                "FocalLengthIn35mmFilm {f35} mm, diagonal-based; FocalLength × FocalPlaneResolution gives {:.0} px, \
                 {:.0} % off (a resized photo?), not used",
                k.fx,
                100.0 * (k.fx / k35.fx - 1.0)
            );
            return Ok(Some((k35, FocalSource::Exif(detail))));
        }
    }
    if let (Some(k), Some(f35)) = (from_35mm, exif.focal_length_35mm) {
        return Ok(Some((k, FocalSource::Exif(format!("FocalLengthIn35mmFilm {f35} mm, diagonal-based")))));
    }
    Ok(None)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn exif(focal_plane: Option<f64>, f35: Option<f64>) -> ExifCamera {
        ExifCamera {
            focal_length_mm: Some(5.0),
            focal_length_35mm: f35,
            focal_plane_px_per_mm: focal_plane.map(|r| (r, r)),
            ..ExifCamera::default()
        }
    }

    #[test]
    fn exif_prefers_the_focal_plane_unless_a_resize_made_it_disagree() {
        // 640 × 480 (diagonal 800 px); 5 mm × 640 px/mm = 3200 px, and 173 mm-equivalent ≈ 3198.8 px.
        let (k, source) = camera_from_exif(&exif(Some(640.0), Some(173.0)), 1, 640, 480, None).unwrap().unwrap();
        assert_eq!(k.fx, 3200.0);
        assert!(matches!(source, FocalSource::Exif(d) if d.starts_with("FocalLength 5 mm")));
        // The same camera's EXIF on a photo resized to half: the focal-plane route says 3200 px, wrongly.
        let (k, source) = camera_from_exif(&exif(Some(640.0), Some(173.0)), 1, 320, 240, None).unwrap().unwrap();
        assert!((k.fx - 1599.4).abs() < 0.1, "{}", k.fx);
        assert!(matches!(source, FocalSource::Exif(d) if d.contains("resized")));
        // Orientation 6 swaps the sensor's axes.
        let e = ExifCamera { focal_plane_px_per_mm: Some((640.0, 600.0)), ..exif(None, None) };
        let (k, _) = camera_from_exif(&e, 6, 480, 640, None).unwrap().unwrap();
        assert_eq!((k.fx, k.fy), (3000.0, 3200.0));
        assert!(camera_from_exif(&ExifCamera::default(), 1, 640, 480, None).unwrap().is_none());
    }
}
