//! A one-shot view, the map not kept (the command's main job on one photo): for a drop with an angle
//! profile each output row's taps are built into a row of scratch by the map's own row function
//! (`Sampler::row_profiled`) and gathered straight away by apply's (`apply::write_row`), rows in parallel.
//! The map's 24 bytes a pixel of f64 taps (its fresh pages cleared by the kernel, then written, then read
//! back) become a few kilobytes per thread that stay in cache. The same functions on the same values, so
//! the same bits and the same figures as building the map and applying it, for any number of threads.

use super::apply::{write_row, Gather, Row, RowTaps};
use super::build::{map_stats, RowOut, RowStats, Sampler, Slot};
use super::profiled::ProfiledMap;
use super::{MapConfig, MapStats, Precision, Tap, Tap32, WarpMap};
use crate::drop::DropModel;
use crate::error::Result;
use crate::image_buf::LinearImage;
use crate::resample::view_rays::ViewRays;
use crate::view::View;
use rayon::prelude::*;
use std::time::Instant;

/// A view rendered in one pass ([`WarpMap::render_once`]).
#[derive(Clone, Debug)]
pub struct Rendered {
    /// The view.
    pub image: LinearImage,
    /// Its map's figures, as [`WarpMap::stats`] gives them.
    pub stats: MapStats,
    /// The share of the pass's time spent building taps (the rest gathering them): the rows' own build
    /// and gather times summed over rows (each row timed by its thread), or the build's and the apply's.
    pub build_share: f64,
}

impl WarpMap {
    /// The view of `photo` through `model` and its map's figures, without keeping the map: rows built and
    /// gathered in one pass where the drop has an angle profile, else the map built and applied. Equal bit
    /// for bit to `WarpMap::build(model, view, photo size, config).apply(photo)` and its `stats()`.
    pub fn render_once(model: &DropModel, view: &View, photo: &LinearImage, config: &MapConfig) -> Result<Rendered> {
        let input_size = (photo.width, photo.height);
        let Some((sampler, fast)) = Sampler::profiled(model, view, input_size, config) else {
            let t = Instant::now();
            let map = Self::build(model, view, input_size, config);
            let built = t.elapsed().as_secs_f64();
            let image = map.apply(photo)?;
            let build_share = share(built, t.elapsed().as_secs_f64() - built);
            return Ok(Rendered { image, stats: map.stats(), build_share });
        };
        let gather = Gather::detect();
        Ok(match config.precision {
            Precision::F64 => fused::<Tap>(&sampler, &fast, photo, gather),
            Precision::F32 => fused::<Tap32>(&sampler, &fast, photo, gather),
        })
    }
}

/// `build` / (`build` + `gather`), 0 when both are 0.
fn share(build: f64, gather: f64) -> f64 {
    if build + gather > 0.0 {
        build / (build + gather)
    } else {
        0.0
    }
}

/// What a row reports: its figures and its build and gather times, seconds.
type RowReport = (RowStats, f64, f64);

/// The one-pass view in taps of precision `T`: each row through a thread's scratch.
fn fused<T: Slot>(sampler: &Sampler, fast: &ProfiledMap, photo: &LinearImage, gather: Gather) -> Rendered {
    let (width, height) = sampler.view.size();
    let (w, n) = ((width as usize).max(1), width as usize * height as usize);
    let rays = ViewRays::new(sampler.view, sampler.model.frame());
    let mut pixels = Vec::with_capacity(n);
    let rows: Vec<RowReport> = pixels.spare_capacity_mut()[..n]
        .par_chunks_mut(w)
        .enumerate()
        .map_init(
            || Scratch::<T>::new(w),
            |scratch, (y, row)| scratch.row(sampler, fast, &rays, y as u32, photo, row, gather),
        )
        .collect();
    // SAFETY: the rows cover the first n slots of the capacity, and `write_row` writes each of a row's slots.
    unsafe { pixels.set_len(n) };
    let (build, gathered) = rows.iter().fold((0.0, 0.0), |(b, g), r| (b + r.1, g + r.2));
    Rendered {
        image: LinearImage { width, height, pixels },
        stats: map_stats(n, rows.into_iter().map(|r| r.0)),
        build_share: share(build, gathered),
    }
}

/// One thread's row of taps, reused row after row.
struct Scratch<T> {
    centres: Vec<T>,
    subsamples: Vec<u16>,
    /// 0, then each pixel's end in `extra`.
    bounds: Vec<u32>,
    extra: Vec<T>,
}

impl<T: Slot> Scratch<T> {
    fn new(width: usize) -> Self {
        Self {
            centres: Vec::with_capacity(width),
            subsamples: Vec::with_capacity(width),
            bounds: Vec::with_capacity(width + 1),
            extra: Vec::new(),
        }
    }

    /// Output row `y`: its taps built as the map builds them, then gathered into `out`; the row's figures
    /// and the times the two took.
    #[allow(clippy::too_many_arguments)]
    fn row(
        &mut self,
        sampler: &Sampler,
        fast: &ProfiledMap,
        rays: &ViewRays,
        y: u32,
        photo: &LinearImage,
        out: Row,
        gather: Gather,
    ) -> RowReport {
        let (t, len) = (Instant::now(), out.len());
        self.centres.clear();
        self.subsamples.clear();
        self.bounds.clear();
        self.bounds.push(0);
        let taps = RowOut::over(
            &mut self.centres.spare_capacity_mut()[..len],
            &mut self.subsamples.spare_capacity_mut()[..len],
            &mut self.bounds.spare_capacity_mut()[..len],
            std::mem::take(&mut self.extra),
        );
        let (extra, stats) = sampler.row_profiled(y, fast, rays, taps).into_parts();
        // SAFETY: the row's `finish` asserted that it wrote each of its `len` slots of the three arrays
        // (the bounds after their leading 0).
        unsafe {
            self.centres.set_len(len);
            self.subsamples.set_len(len);
            self.bounds.set_len(len + 1);
        }
        self.extra = extra;
        let built = t.elapsed().as_secs_f64();
        let taps =
            RowTaps { subsamples: &self.subsamples, centres: &self.centres, bounds: &self.bounds, extra: &self.extra };
        write_row(sampler.config.interpolation, photo, &taps, out, gather);
        (stats, built, t.elapsed().as_secs_f64() - built)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::camera::Intrinsics;
    use crate::drop::{DropCircle, DropFrame, InverseMethod, OrthoModel, PerspectiveModel};
    use crate::resample::Interpolation;
    use crate::view::{Orientation, PerspectiveView};
    use glam::DVec2;

    fn photo() -> LinearImage {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/data/drop.png");
        crate::io::decode_image(&path).unwrap().image
    }

    fn perspective(inverse: InverseMethod) -> DropModel {
        let camera = Intrinsics::from_focal_px(3200.0, 640, 480, None).unwrap();
        let circle = DropCircle::new(DVec2::new(383.6, 207.5), 160.2).unwrap();
        let frame = DropFrame::from_circle(&circle, &camera).unwrap();
        DropModel::Perspective(PerspectiveModel::new(camera, frame, 1.333).unwrap().with_inverse(inverse))
    }

    fn view(fov_deg: f64, yaw_deg: f64, width: u32, height: u32) -> View {
        let orientation = Orientation { yaw: yaw_deg.to_radians(), ..Orientation::default() };
        View::Perspective(PerspectiveView::new(orientation, fov_deg.to_radians(), width, height).unwrap())
    }

    fn bits(image: &LinearImage) -> Vec<[u32; 4]> {
        image.pixels.iter().map(|p| p.map(f32::to_bits)).collect()
    }

    #[test]
    fn the_fused_pass_gives_the_built_maps_view_and_figures_bit_for_bit_on_any_number_of_threads() {
        // The README's drop with its angle profile (fused) and the ortho model (built and applied); views
        // with one-sample, supersampled (150°, supersample 2) and empty pixels (turned 70°, where the drop
        // does not see), every kernel, both precisions; 1 and 3 threads.
        let photo = photo();
        let profiled = perspective(InverseMethod::Hermite);
        let circle = DropCircle::new(DVec2::new(383.6, 207.5), 160.2).unwrap();
        let ortho = DropModel::Ortho(OrthoModel::new(circle, 1.333).unwrap());
        let (mut supersampled, mut empty) = (0, 0);
        let cases = [
            (&profiled, view(60.0, 0.0, 300, 200), 1, Interpolation::Bicubic, Precision::F64),
            (&profiled, view(150.0, 0.0, 96, 72), 1, Interpolation::Bicubic, Precision::F64),
            (&profiled, view(100.0, 70.0, 120, 90), 2, Interpolation::Bicubic, Precision::F32),
            (&profiled, view(90.0, 20.0, 130, 97), 1, Interpolation::Lanczos3, Precision::F64),
            (&profiled, view(90.0, 0.0, 101, 77), 1, Interpolation::Bilinear, Precision::F32),
            (&profiled, view(90.0, 0.0, 101, 77), 1, Interpolation::Nearest, Precision::F64),
            (&ortho, view(60.0, 0.0, 80, 60), 1, Interpolation::Bicubic, Precision::F64),
        ];
        for (model, view, supersample, interpolation, precision) in cases {
            let config = MapConfig { interpolation, supersample, precision, ..MapConfig::default() };
            let map = WarpMap::build(model, &view, (photo.width, photo.height), &config);
            let want = map.apply(&photo).unwrap();
            supersampled += map.subsamples.iter().filter(|&&n| n > 1).count();
            empty += want.pixels.iter().filter(|p| p[3] == 0.0).count();
            for threads in [1, 3] {
                let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
                let once = pool.install(|| WarpMap::render_once(model, &view, &photo, &config)).unwrap();
                let (got, stats) = (once.image, once.stats);
                assert!((0.0..=1.0).contains(&once.build_share), "{}", once.build_share);
                let case = format!("{interpolation:?} {precision:?} {:?}, {threads} threads", view.size());
                assert_eq!((got.width, got.height), (want.width, want.height), "{case}");
                assert!(bits(&got) == bits(&want), "{case}: the fused view differs from the built map's");
                assert_eq!(stats, map.stats(), "{case}");
            }
        }
        assert!(supersampled > 1000 && empty > 1000, "{supersampled} supersampled and {empty} empty pixels");
    }

    #[test]
    fn apply_gives_the_same_bits_on_the_baseline_and_the_avx2_rows() {
        // The bicubic rows of `bicubic_sse2` and (where the processor has it) `bicubic_avx2` on the bundled
        // photo's view with f64 and f32 taps, and on a photo with NaN, infinite and huge texels.
        let photo = photo();
        let mut odd = photo.clone();
        for (i, p) in odd.pixels.iter_mut().enumerate().step_by(7) {
            *p = [[f32::NAN, 1.0, 0.5, 1.0], [f32::INFINITY, 0.0, 2.0, 0.5], [1e30, -0.0, 0.0, 1.0]][i % 3];
        }
        let model = perspective(InverseMethod::Hermite);
        for precision in [Precision::F64, Precision::F32] {
            let config = MapConfig { precision, ..MapConfig::default() };
            let map = WarpMap::build(&model, &view(60.0, 0.0, 512, 512), (640, 480), &config);
            for image in [&photo, &odd] {
                let baseline = map.apply_with(image, Gather::Baseline).unwrap();
                assert!(bits(&map.apply(image).unwrap()) == bits(&baseline), "{precision:?}");
            }
        }
    }
}
