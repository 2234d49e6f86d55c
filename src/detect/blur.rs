//! Whether a fitted drop's edge is blurred, cheaply: the profile likelihood of the edge model
//! ([`super::profile::Band::blur_cost`]) with a sharp edge against a blur of [`BLURRED_SIGMA_PX`], on at
//! most [`BLUR_SECTORS`] sectors of the rim at the ellipse already fitted (e.g. `detect`'s one pass). The full
//! refinement ([`super::refine`]) estimates σ on every sector over a grid of six blurs after its own coarse
//! stage and fit; its estimate on a sharp edge is 0 exactly when the sharp edge beats its next grid blur
//! (0.5 px) in the sum over the sectors or in at least half of them
//! ([`super::profile::most_sectors_prefer`]), the question this answers for a tenth of the cost.

use super::ellipse::Ellipse;
use super::profile::{most_sectors_prefer, Band};
use super::refine::sector_count;
use crate::image_buf::LinearImage;

/// Sectors measured at most (every k-th of the rim's ~4 px sectors).
pub(crate) const BLUR_SECTORS: usize = 24;
/// The blur (Gaussian σ, px) the sharp edge is compared with: `refine`'s first blur above 0 on its grid.
pub(crate) const BLURRED_SIGMA_PX: f64 = 0.5;
/// The edge blur σ (px, refine's estimate) from which a detected drop takes the full refinement's circle
/// instead of `detect`'s one sharp-edge pass (as the main job's detected drop, `cli::locate`'s
/// `FULL_REFINE_BLUR_PX`): sharp and with 1 px of defocus the estimate is 0.00 px; with 2 px 0.36–0.37 px,
/// where the one pass is 0.39–0.54 px off and the full refinement 0.13–0.21 px.
pub(crate) const FULL_REFINE_BLUR_PX: f64 = 0.2;
/// The edge offset searched about the ellipse, px (as `refine`'s blur estimate).
const SEARCH_PX: f64 = 1.0;
/// Pixels used inside and outside the edge, px, before the blur's reach (as `refine`).
const WINDOW_PX: (f64, f64) = (1.0, 3.0);

/// Whether the edge at `ellipse` on `image` is explained better by a blur of [`BLURRED_SIGMA_PX`] than by a
/// sharp edge (for a drop of index `ior`); `false` when neither explains any sector.
pub(crate) fn edge_is_blurred(image: &LinearImage, ellipse: &Ellipse, ior: f64) -> bool {
    let sectors = sector_count(ellipse);
    let stride = sectors.div_ceil(BLUR_SECTORS);
    let (_, b, _) = ellipse.axes();
    let reach = 2.0 * BLURRED_SIGMA_PX + SEARCH_PX;
    let window = ((WINDOW_PX.0 + 2.0 * BLURRED_SIGMA_PX).min(0.6 * b) + SEARCH_PX, WINDOW_PX.1 + reach);
    let band = Band::collect_every(image, ellipse, window, (sectors, stride), ior);
    let (sharp, blurred) =
        (band.sector_blur_costs(0.0, SEARCH_PX), band.sector_blur_costs(BLURRED_SIGMA_PX, SEARCH_PX));
    let total = |costs: &[Option<f64>]| costs.iter().flatten().sum::<f64>();
    total(&blurred) < total(&sharp) && most_sectors_prefer(&blurred, &sharp)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::camera::Intrinsics;
    use crate::detect::synthetic::{render_photo, sphere_at_pixel, Shot};
    use crate::detect::{detect, refine, DetectConfig, RefineConfig};
    use crate::io::decode_image;
    use crate::render::EnvironmentMap;
    use glam::DVec2;

    /// The cheap check at detect's ellipse against the full refinement's estimate (blurred: σ ≥ 0.2 px, the
    /// main job's rule) on a single drop of `radius` px before the courtyard with `blur` px of defocus.
    fn both(radius: f64, blur: f64) -> (bool, f64) {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
        let map = decode_image(&root.join("examples/data/courtyard.exr")).unwrap().image;
        let env = EnvironmentMap::Equirect { map, yaw: 1.5, scale: 1.0 };
        let camera = Intrinsics::from_focal_px(2400.0, 360, 240, None).unwrap();
        let sphere = sphere_at_pixel(&camera, DVec2::new(170.0, 118.0), 50.0, radius * 50.0 / 2400.0);
        let photo =
            render_photo(camera, (360, 240), &[sphere], &env, Shot { samples_per_axis: 4, blur_px: blur }).unwrap();
        let config = RefineConfig { camera: Some(camera), ..RefineConfig::default() };
        let found = detect(&photo.image, &DetectConfig::for_photo(360, 240, config));
        let d = found.first().expect("the drop is detected");
        let cheap = edge_is_blurred(&photo.image, &d.refined.ellipse, config.ior);
        let full = refine(&photo.image, &d.refined.circle, &config).unwrap().blur_sigma_px;
        println!("r {radius} defocus {blur} px: cheap check blurred {cheap}, refine's σ {full:.2} px");
        (cheap, full)
    }

    #[test]
    fn the_cheap_check_calls_a_sharp_drop_sharp_and_a_defocused_one_blurred_as_refine_does() {
        for (radius, blur, blurred) in [(40.0, 0.0, false), (40.0, 2.0, true), (18.0, 0.0, false), (18.0, 2.0, true)] {
            let (cheap, full) = both(radius, blur);
            assert_eq!(cheap, blurred, "r {radius} defocus {blur}: refine's σ {full:.2}");
            assert_eq!(full >= 0.2, blurred, "r {radius} defocus {blur}: refine's σ {full:.2}");
        }
    }

    /// The table behind the rule (`cargo test --release --lib detect::blur -- --ignored --nocapture`).
    #[test]
    #[ignore]
    fn the_cheap_check_against_refine_over_radius_and_defocus() {
        for radius in [18.0, 40.0, 70.0] {
            for blur in [0.0, 1.0, 2.0, 3.0] {
                let (cheap, full) = both(radius, blur);
                assert_eq!(cheap, full >= 0.2, "r {radius} defocus {blur}: refine's σ {full:.2}");
            }
        }
    }
}
