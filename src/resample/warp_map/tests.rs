//! The map's tests: taps against the exact model, apply against the plain mean, threads, footprints.

use super::build::footprint;
use super::*;
use crate::camera::Intrinsics;
use crate::drop::DropModel;
use crate::drop::{DropCircle, DropFrame, InverseMethod, OrthoModel, PerspectiveModel};
use crate::image_buf::LinearImage;
use crate::optics::deflection_refraction_ds;
use crate::view::View;
use crate::view::{Orientation, PerspectiveView, ViewGrid};
use glam::DMat2;

const WATER: f64 = 1.333;

/// The README's drop: a 640 × 480 photo, 3200 px focal length, circle (383.6, 207.5) radius 160.2, with
/// the command line's inverse (a 4096-entry table and one Newton step).
fn readme_model() -> DropModel {
    let camera = Intrinsics::from_focal_px(3200.0, 640, 480, None).unwrap();
    let circle = DropCircle::new(DVec2::new(383.6, 207.5), 160.2).unwrap();
    let frame = DropFrame::from_circle(&circle, &camera).unwrap();
    let model = PerspectiveModel::new(camera, frame, WATER).unwrap();
    DropModel::Perspective(model.with_inverse(InverseMethod::Hermite))
}

fn forward(fov_deg: f64, width: u32, height: u32) -> View {
    View::Perspective(PerspectiveView::new(Orientation::default(), fov_deg.to_radians(), width, height).unwrap())
}

/// Pixel `i`'s taps as stored in `set` (its slot when it takes one sample and found one, else its
/// supersampled taps).
fn pixel_taps<T: MapTap>(map: &WarpMap, set: &TapSet<T>, i: usize) -> Vec<T> {
    if map.subsamples[i] == 1 {
        let centre = set.centres[i];
        if centre.gain() != 0.0 {
            vec![centre]
        } else {
            vec![]
        }
    } else {
        set.extra[map.starts[i] as usize..map.starts[i + 1] as usize].to_vec()
    }
}

fn taps_of(map: &WarpMap, i: usize) -> Vec<Tap> {
    match &map.taps {
        Taps::F64(t) => pixel_taps(map, t, i),
        Taps::F32(_) => panic!("f64 map expected"),
    }
}

fn taps32_of(map: &WarpMap, i: usize) -> Vec<Tap32> {
    match &map.taps {
        Taps::F32(t) => pixel_taps(map, t, i),
        Taps::F64(_) => panic!("f32 map expected"),
    }
}

/// Every pixel's taps, in pixel order.
fn taps(map: &WarpMap) -> Vec<Tap> {
    (0..map.subsamples.len()).flat_map(|i| taps_of(map, i)).collect()
}

/// Every pixel's taps in pixel order as bits (position, gain, trust), in the map's own precision.
fn tap_bits(map: &WarpMap) -> Vec<[u64; 4]> {
    let bits = |x: f64, y: f64, g: f32, w: f32| [x.to_bits(), y.to_bits(), g.to_bits().into(), w.to_bits().into()];
    match &map.taps {
        Taps::F64(_) => taps(map).iter().map(|t| bits(t.pos.x, t.pos.y, t.gain, t.weight)).collect(),
        Taps::F32(_) => (0..map.subsamples.len())
            .flat_map(|i| taps32_of(map, i))
            .map(|t| bits(t.x.into(), t.y.into(), t.gain, t.weight))
            .collect(),
    }
}

/// The default map with f64 taps: what the geometry tests read (positions exact to the profile's bound).
fn f64_taps() -> MapConfig {
    MapConfig { precision: Precision::F64, ..MapConfig::default() }
}

/// A photo whose every texel differs (so that any misplaced tap changes the output).
fn textured(width: u32, height: u32) -> LinearImage {
    let mut photo = LinearImage::filled(width, height, [0.0; 4]);
    for y in 0..height {
        for x in 0..width {
            let (u, v) = (f64::from(x), f64::from(y));
            photo.set(x, y, [(0.5 + 0.4 * (0.37 * u).sin() * (0.23 * v).cos()) as f32, 0.3, (v / 480.0) as f32, 1.0]);
        }
    }
    photo
}

#[test]
fn every_centre_tap_is_the_models_own_pixel_with_its_gain_and_trust() {
    let model = readme_model();
    // 60° at 440 px looking 50° right: 1.07 output pixels per photo pixel at the drop's centre, one sample
    // per pixel except where a view pixel covers more than one photo pixel; out to the rim and past it.
    let view = View::Perspective(
        PerspectiveView::new(Orientation::from_degrees(50.0, 0.0, 0.0), 60f64.to_radians(), 440, 330).unwrap(),
    );
    let config = f64_taps();
    let map = WarpMap::build(&model, &view, (640, 480), &config);
    let reach = 2.0 / model.radius_px();
    let (mut checked, mut fading) = (0, 0);
    for y in (0..330u32).step_by(3) {
        for x in (0..440u32).step_by(3) {
            let i = (y * 440 + x) as usize;
            let dir = view.dir_cam(DVec2::new(f64::from(x), f64::from(y)), model.frame()).unwrap();
            let exact = model.scene_to_pixel(dir);
            if map.subsamples[i] != 1 {
                continue;
            }
            match (taps_of(&map, i).as_slice(), exact) {
                ([tap], Ok(hit)) => {
                    // The profile's bound (1e-9 px), T interpolated to within an f32 rounding of the
                    // gain, the exact trust at an impact within 1e-9.
                    assert!(tap.pos.distance(hit.pixel) <= 1e-9, "pixel ({x}, {y}): {} vs {}", tap.pos, hit.pixel);
                    let gain = config.correction.gain(hit.impact, WATER);
                    assert!((tap.gain - gain).abs() <= 2.0 * f32::EPSILON * gain, "gain {} vs {gain}", tap.gain);
                    let weight = config.correction.trust(hit.impact, WATER, reach);
                    assert!((tap.weight - weight).abs() <= 1e-6, "weight {} vs {weight}", tap.weight);
                    checked += 1;
                    fading += usize::from(tap.weight > 0.0 && tap.weight < 1.0);
                }
                ([], Err(_)) => {}
                (t, e) => panic!("pixel ({x}, {y}): taps {t:?} but the model says {e:?}"),
            }
        }
    }
    assert!(checked > 5000 && fading > 1000 && checked < 110 * 147, "checked {checked}, {fading} of them fading");
}

#[test]
fn apply_equals_the_plain_mean_of_every_pixels_samples_bit_for_bit() {
    // The reference is apply's general loop for every pixel (gain-weighted mean of the taps, alpha over
    // the sub-samples), without the one-sample shortcut, the row batches or the bicubic fast path (the
    // kernel's generic code): all must give the same bits, for f64 and f32 taps, on views with one-sample
    // pixels, supersampled pixels and empty ones, on a textured photo and on the bundled sample (the
    // benchmarks' 1024 × 1024 view).
    let model = readme_model();
    let textured = textured(640, 480);
    let sample =
        crate::io::decode_image(&std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/data/drop.png"))
            .unwrap()
            .image;
    let (mut single, mut several) = (0, 0);
    for (view, precision, photo) in [
        (forward(60.0, 440, 330), Precision::F64, &textured),
        (forward(150.0, 96, 72), Precision::F64, &textured),
        (forward(60.0, 440, 330), Precision::F32, &textured),
        (forward(60.0, 1024, 1024), Precision::F64, &sample),
        (forward(60.0, 512, 512), Precision::F32, &sample),
    ] {
        let map = WarpMap::build(&model, &view, (640, 480), &MapConfig { precision, ..MapConfig::default() });
        let out = map.apply(photo).unwrap();
        for (i, px) in out.pixels.iter().enumerate() {
            let samples: Vec<([f32; 4], f32, f32)> = match &map.taps {
                Taps::F64(_) => taps_of(&map, i)
                    .iter()
                    .map(|t| (map.interpolation.sample_generic(photo, t.pos.x, t.pos.y), t.gain, t.weight))
                    .collect(),
                Taps::F32(_) => taps32_of(&map, i)
                    .iter()
                    .map(|t| (map.interpolation.sample_f32_generic(photo, t.x, t.y), t.gain, t.weight))
                    .collect(),
            };
            let mut want = [0.0f32; 4];
            if !samples.is_empty() {
                let (mut rgb, mut alpha) = ([0.0f32; 3], 0.0f32);
                for (v, gain, weight) in &samples {
                    (0..3).for_each(|c| rgb[c] += gain * v[c]);
                    alpha += weight * v[3];
                }
                let inv = 1.0 / samples.len() as f32;
                want = [rgb[0] * inv, rgb[1] * inv, rgb[2] * inv, alpha / f32::from(map.subsamples[i])];
            }
            assert_eq!(px.map(f32::to_bits), want.map(f32::to_bits), "pixel {i} ({precision:?})");
            single += usize::from(samples.len() == 1 && map.subsamples[i] == 1);
            several += usize::from(samples.len() > 1);
        }
    }
    assert!(single > 100_000 && several > 5000, "{single} one-sample and {several} supersampled pixels");
}

#[test]
fn f32_taps_are_the_f64_taps_within_half_an_f32_ulp_of_the_position() {
    // The f32 fast path's bound: each position rounded to the nearest f32, |Δ| ≤ 2⁻²⁴ |x| (3.05e-5 px at
    // x = 512 in a 640 px photo, 2.4e-4 px at 4096), gains and weights the same bits; the views then
    // differ by the gradient times that (measured here on a textured photo).
    let model = readme_model();
    let view = forward(100.0, 300, 225);
    let config = MapConfig { supersample: 2, ..f64_taps() };
    let exact = WarpMap::build(&model, &view, (640, 480), &config);
    let fast = WarpMap::build(&model, &view, (640, 480), &MapConfig { precision: Precision::F32, ..config });
    let t32: Vec<Tap32> = (0..fast.subsamples.len()).flat_map(|i| taps32_of(&fast, i)).collect();
    assert_eq!((&exact.starts, &exact.subsamples), (&fast.starts, &fast.subsamples));
    let mut worst = 0.0f64;
    for (a, b) in taps(&exact).iter().zip(&t32) {
        for (x, x32) in [(a.pos.x, b.x), (a.pos.y, b.y)] {
            let err = (f64::from(x32) - x).abs();
            assert!(err <= x.abs() * 2f64.powi(-24), "{x} stored as {x32}");
            worst = worst.max(err);
        }
        assert_eq!((a.gain.to_bits(), a.weight.to_bits()), (b.gain.to_bits(), b.weight.to_bits()));
    }
    let photo = textured(640, 480);
    let (oa, ob) = (exact.apply(&photo).unwrap(), fast.apply(&photo).unwrap());
    let diff = oa.pixels.iter().zip(&ob.pixels).flat_map(|(p, q)| (0..4).map(move |c| (p[c] - q[c]).abs()));
    let worst_value = diff.fold(0.0f32, f32::max);
    println!("f32 taps: positions within {worst:e} px, view values within {worst_value:e}");
    assert!(worst > 1e-6 && worst <= 3.1e-5, "{worst:e} px");
    // Bound: the photo's steepest slope, 0.4 (0.37 + 0.23) = 0.24 per px, times 3.05e-5 px, times 1.25 for
    // the bicubic interpolant's slope over its samples' and 4 for the largest gain (1/min_transmittance):
    // 3.7e-5 (measured 5.4e-6).
    assert!(worst_value <= 3.7e-5, "{worst_value:e}");
}

#[test]
fn the_map_and_its_output_are_the_same_for_any_number_of_threads() {
    let model = readme_model();
    let view = forward(120.0, 64, 48);
    let photo = textured(640, 480);
    for precision in [Precision::F32, Precision::F64] {
        let config = MapConfig { supersample: 2, precision, ..MapConfig::default() };
        let run = |threads| {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            pool.install(|| {
                let map = WarpMap::build(&model, &view, (640, 480), &config);
                let out = map.apply(&photo).unwrap();
                (map.starts.clone(), map.subsamples.clone(), tap_bits(&map), out.pixels)
            })
        };
        let one = run(1);
        assert!(one == run(3), "1 and 3 threads differ ({precision:?})");
        assert!(one.3.iter().any(|p| p[3] > 0.0));
    }
}

#[test]
fn the_profiled_map_equals_the_exact_per_pixel_map_within_its_bounds() {
    // The README's drop and the exact model solving every pixel by bracketed Newton, with footprints from
    // neighbouring pixels: same samples per pixel except where a footprint sits on a multiple of
    // SAMPLE_SPAN (central differences and the analytic Jacobian differ by second-order terms), positions
    // within the profile's 1e-9 px, the same views to f32 rounding where the samples agree (measured: 0 of
    // 30000 pixels differ at 60°, 19 of 10800 at 150°, all minified).
    let fast = readme_model();
    let DropModel::Perspective(m) = &fast else { unreachable!() };
    let exact = DropModel::Perspective(m.clone().with_inverse(InverseMethod::Newton));
    let photo = textured(640, 480);
    for (view, supersample) in [(forward(60.0, 200, 150), 1), (forward(150.0, 120, 90), 1), (forward(100.0, 60, 45), 2)]
    {
        let config = MapConfig { supersample, ..f64_taps() };
        let (a, b) =
            (WarpMap::build(&fast, &view, (640, 480), &config), WarpMap::build(&exact, &view, (640, 480), &config));
        let (oa, ob) = (a.apply(&photo).unwrap(), b.apply(&photo).unwrap());
        let (mut differ, mut worst_pos, mut worst_px) = (0, 0.0f64, 0.0f32);
        for i in 0..a.subsamples.len() {
            if a.subsamples[i] != b.subsamples[i] {
                // Only in minified pixels (≥ 2 samples per axis), by one sample per axis: there a central
                // difference over one output pixel sees the map's curvature.
                let (na, nb) = (f64::from(a.subsamples[i]).sqrt(), f64::from(b.subsamples[i]).sqrt());
                assert!((na - nb).abs() == 1.0 && na.min(nb) >= 2.0, "pixel {i}: {na} vs {nb} per axis");
                differ += 1;
                continue;
            }
            let (ta, tb) = (taps_of(&a, i), taps_of(&b, i));
            assert_eq!(ta.len(), tb.len(), "pixel {i}");
            for (p, q) in ta.iter().zip(tb) {
                worst_pos = worst_pos.max(p.pos.distance(q.pos));
            }
            for c in 0..4 {
                worst_px = worst_px.max((oa.pixels[i][c] - ob.pixels[i][c]).abs());
            }
        }
        println!("{view:?}: {differ} of {} pixels sample differently; positions within {worst_pos:e} px, values within {worst_px:e}", a.subsamples.len());
        assert!(worst_pos <= 1e-9 && worst_px <= 1e-5, "{worst_pos:e} px, {worst_px:e}");
        assert!(differ * 200 <= a.subsamples.len(), "{differ} pixels sample differently");
    }
}

#[test]
fn a_minifying_view_supersamples_its_footprint_at_the_models_positions() {
    // 24 × 18 output pixels for 60° where the default is 370 wide: each output pixel covers about 15 photo
    // pixels, so it takes the most samples allowed, each the model's pixel at its sub-pixel offset.
    let model = readme_model();
    let view = forward(60.0, 24, 18);
    for (max, want) in [(8, 8), (4, 4)] {
        let config = MapConfig { max_supersample: max, ..f64_taps() };
        let map = WarpMap::build(&model, &view, (640, 480), &config);
        let i = 9 * 24 + 12;
        assert_eq!(map.subsamples[i], want * want);
        let (j, k) = (2, want - 1);
        let offset =
            DVec2::new((f64::from(k) + 0.5) / f64::from(want) - 0.5, (f64::from(j) + 0.5) / f64::from(want) - 0.5);
        let dir = view.dir_cam(DVec2::new(12.0, 9.0) + offset, model.frame()).unwrap();
        let exact = model.scene_to_pixel(dir).unwrap().pixel;
        assert!(taps_of(&map, i)[(j * want + k) as usize].pos.distance(exact) <= 1e-9);
        assert_eq!(map.stats().max_supersample, u32::from(want));
    }
    // Finer than one output pixel per photo pixel at the centre (0.93 photo px per output px at 440 px
    // wide; the default size, with the −γ term of the model's centre pitch, is 411 wide: 1.00): one
    // sample, or `supersample` at least.
    let view = forward(60.0, 440, 330);
    let map = WarpMap::build(&model, &view, (640, 480), &f64_taps());
    assert_eq!(map.subsamples[165 * 440 + 220], 1);
    let map = WarpMap::build(&model, &view, (640, 480), &MapConfig { supersample: 3, ..f64_taps() });
    assert!(map.subsamples.iter().all(|&n| n >= 9));
}

#[test]
fn directions_seen_outside_the_photo_get_no_samples_and_stay_transparent() {
    // The drop's circle runs 40 px past the photo's left edge: those directions have no data.
    let model =
        DropModel::Ortho(OrthoModel::new(DropCircle::new(DVec2::new(20.0, 100.0), 60.0).unwrap(), WATER).unwrap());
    let view = forward(120.0, 80, 60);
    let map = WarpMap::build(&model, &view, (200, 200), &f64_taps());
    assert!(taps(&map).iter().all(|t| t.pos.x >= -0.5 && t.pos.y >= -0.5 && t.pos.x <= 199.5 && t.pos.y <= 199.5));
    let out = map.apply(&LinearImage::filled(200, 200, [0.5, 0.5, 0.5, 1.0])).unwrap();
    let mut outside = 0;
    for y in 0..60u32 {
        for x in 0..80u32 {
            let dir = view.dir_cam(DVec2::new(f64::from(x), f64::from(y)), model.frame()).unwrap();
            if let Ok(hit) = model.scene_to_pixel(dir) {
                if hit.pixel.x < -0.5 - 0.5 * 60.0 / 80.0 * 4.0 {
                    outside += 1;
                    assert_eq!(out.get(x, y), [0.0; 4], "({x}, {y}) sees photo x {}", hit.pixel.x);
                }
            }
        }
    }
    assert!(outside > 100, "{outside} pixels see past the photo's edge");
    assert!(map.stats().valid_fraction < 0.9);
}

#[test]
fn apply_divides_by_t_and_alpha_is_the_mean_trust_weight_times_the_photos() {
    let model = readme_model();
    let view = forward(150.0, 40, 30);
    let config = MapConfig { supersample: 2, ..f64_taps() };
    let map = WarpMap::build(&model, &view, (640, 480), &config);
    for photo_alpha in [1.0f32, 0.5] {
        let out = map.apply(&LinearImage::filled(640, 480, [0.5, 0.25, 0.1, photo_alpha])).unwrap();
        let mut partial = 0;
        for (i, px) in out.pixels.iter().enumerate() {
            let t = taps_of(&map, i);
            let n = f32::from(map.subsamples[i]);
            let alpha = photo_alpha * t.iter().map(|t| t.weight).sum::<f32>() / n;
            assert!((px[3] - alpha).abs() < 1e-6 && (0.0..=1.0).contains(&px[3]), "alpha {} vs {alpha}", px[3]);
            if !t.is_empty() {
                let gain = t.iter().map(|t| t.gain).sum::<f32>() / t.len() as f32;
                assert!((px[0] - 0.5 * gain).abs() < 1e-5 && (px[1] - 0.25 * gain).abs() < 1e-5);
            }
            partial += usize::from(px[3] > 0.01 * photo_alpha && px[3] < 0.99 * photo_alpha);
        }
        assert!(partial > 20, "alpha fades: {partial} pixels between 0 and 1");
    }
    let raw = MapConfig { correction: Correction { transmittance: None, ..Correction::default() }, ..config };
    let out = WarpMap::build(&model, &view, (640, 480), &raw).apply(&LinearImage::filled(640, 480, [0.5; 4])).unwrap();
    assert!(out.pixels.iter().all(|p| (p[0] - 0.5).abs() < 1e-6 || p[3] == 0.0 && p[0] == 0.0));
    assert!(map.apply(&LinearImage::filled(64, 48, [0.0; 4])).is_err(), "a frame of another size is refused");
}

#[test]
fn a_fully_trusted_pixel_of_an_opaque_photo_has_alpha_exactly_one() {
    // The f32 weights' own sum missed 1 by a few ulps on a third of the README view's pixels, so a float
    // output's trusted alpha read 0.99999964–0.99999994; the last weight now completes the sum to 1.
    let model = readme_model();
    let view = forward(60.0, 96, 72);
    let photo = textured(640, 480);
    let pixels = 96 * 72;
    for interpolation in [Interpolation::Bicubic, Interpolation::Lanczos3, Interpolation::Bilinear] {
        let f64_map = WarpMap::build(&model, &view, (640, 480), &MapConfig { interpolation, ..f64_taps() });
        let trusted: Vec<usize> = (0..pixels)
            .filter(|&i| {
                let t = taps_of(&f64_map, i);
                t.len() == usize::from(f64_map.subsamples[i]) && t.iter().all(|t| t.weight == 1.0)
            })
            .collect();
        assert!(trusted.len() > pixels / 2, "{interpolation:?}: {} trusted", trusted.len());
        for precision in [Precision::F64, Precision::F32] {
            let config = MapConfig { interpolation, precision, ..MapConfig::default() };
            let out = WarpMap::build(&model, &view, (640, 480), &config).apply(&photo).unwrap();
            let short: Vec<f32> = trusted.iter().map(|&i| out.pixels[i][3]).filter(|&a| a != 1.0).collect();
            assert!(
                short.is_empty(),
                "{interpolation:?} {precision:?}: {} below 1, e.g. {:?}",
                short.len(),
                short.first()
            );
        }
    }
}

#[test]
fn footprints_come_from_central_differences_or_one_side() {
    let c = Some(DVec2::new(10.0, 10.0));
    let fp =
        footprint(c, [Some(DVec2::new(7.0, 10.0)), Some(DVec2::new(13.0, 10.0))], [None, Some(DVec2::new(10.0, 12.0))]);
    assert_eq!(fp, 3.0);
    assert_eq!(footprint(c, [None, None], [Some(DVec2::new(10.0, 8.5)), None]), 1.5);
    assert_eq!(footprint(c, [None, None], [None, None]), 1.0);
    assert_eq!(footprint(None, [c, c], [c, c]), 1.0);
    assert_eq!(footprint(c, [Some(DVec2::splat(f64::INFINITY)), None], [None, None]), 1.0);
}

#[test]
fn the_readme_grid_trusts_only_pixels_where_a_photo_pixel_spans_at_most_eight_times_its_centre_angle() {
    // Trust ends where the drop's relative sampling density falls to 1/8 (radially D0'(0)/D0'(s)). The exact
    // model's radial pitch, angle per photo pixel, is (D0'(s) cos γ − sin β)/(f tan β) (times the pinhole's
    // pixel-to-ray factor, within 0.5 % over this drop), so at most D0'(s)/(f tan β) ≤ 8 D0'(0)/(f tan β),
    // 8 times the deflection-only centre pitch p0 = D0'(0)/(f tan β) (the density criterion's reference;
    // the model's `center_resolution`, with the −γ term, is 10 % finer). A tile of f' output pixels has
    // cos²φ/f' radians per pixel at φ from its axis, so it stretches a photo pixel over at most
    // 8·1.005·p0·f'/cos²φ output pixels. Both are checked, the first with the model's own derivative.
    let model = readme_model();
    let frame = *model.frame();
    assert!(deflection_refraction_ds(0.0, WATER) > 0.0);
    let bound = 8.0 * 1.005;
    let pitch0 = deflection_refraction_ds(0.0, WATER) / model.radius_px();
    let grid = ViewGrid::new(3, 3, model.half_fov(), 1, 1).unwrap();
    let hfov = grid.views[0].hfov;
    let side = (2.0 * (0.5 * hfov).tan() / model.center_resolution()).round() as u32;
    let grid = ViewGrid::new(3, 3, model.half_fov(), side, side).unwrap();
    let (mut worst_pitch, mut worst_stretch, mut trusted) = (0.0f64, 0.0f64, 0);
    for tile in &grid.views {
        let view = View::Perspective(*tile);
        let map = WarpMap::build(&model, &view, (640, 480), &f64_taps());
        let at = |p: DVec2| model.scene_to_pixel(view.dir_cam(p, &frame).unwrap()).ok().map(|h| h.pixel);
        for y in (0..side).step_by(3) {
            for x in (0..side).step_by(3) {
                let i = (y * side + x) as usize;
                let &[tap] = taps_of(&map, i).as_slice() else { continue };
                if tap.weight == 0.0 {
                    continue;
                }
                trusted += 1;
                // The photo's radial pitch: the angle between what the pixels half a pixel either side see.
                let radial = (tap.pos - DVec2::new(383.6, 207.5)).normalize();
                let seen = |p: DVec2| model.pixel_to_scene(p).unwrap().dir_cam;
                let pitch = seen(tap.pos + 0.5 * radial).angle_between(seen(tap.pos - 0.5 * radial));
                worst_pitch = worst_pitch.max(pitch / pitch0);
                // The view's stretch: output pixels per photo pixel in the worst direction, from the map's
                // Jacobian (photo pixels per output pixel) by central differences.
                let p = DVec2::new(f64::from(x), f64::from(y));
                let (Some(xp), Some(xm), Some(yp), Some(ym)) =
                    (at(p + 0.5 * DVec2::X), at(p - 0.5 * DVec2::X), at(p + 0.5 * DVec2::Y), at(p - 0.5 * DVec2::Y))
                else {
                    continue;
                };
                let inverse = DMat2::from_cols(xp - xm, yp - ym).inverse();
                let m = inverse.transpose() * inverse;
                let (tr, det) = (m.x_axis.x + m.y_axis.y, m.determinant());
                let stretch = (0.5 * (tr + (tr * tr - 4.0 * det).max(0.0).sqrt())).sqrt();
                let cos_phi = tile.dir_drop(p).dot(tile.orientation.drop_from_view().z_axis);
                let view_factor = tile.focal_px() * pitch0 / (cos_phi * cos_phi);
                worst_stretch = worst_stretch.max(stretch);
                assert!(stretch <= bound * view_factor, "stretch {stretch} > {} at ({x}, {y})", bound * view_factor);
            }
        }
    }
    println!("grid {side} px tiles: {trusted} trusted pixels sampled; radial pitch up to {worst_pitch:.2}× the centre's (bound {bound:.2}); stretch up to {worst_stretch:.2} output px per photo px");
    // The bound is nearly reached (measured 7.90): a looser criterion would fail here.
    assert!(worst_pitch <= bound && worst_pitch > 0.97 * 8.0, "pitch ratio {worst_pitch} vs {bound}");
    assert!(trusted > 1000);
}

#[test]
fn pinhole_rows_in_lanes_equal_the_rows_pixel_by_pixel_bit_for_bit() {
    // The lanes (directions, lookups and projections vectorised across pixels) against the per-pixel
    // chunks, for wide and narrow, magnifying and minifying, turned views and supersampling: the same
    // samples, positions, gains and weights, bit for bit.
    let model = readme_model();
    let turned = PerspectiveView::new(Orientation::from_degrees(35.0, -20.0, 10.0), 1.9, 150, 70).unwrap();
    let views = [
        (forward(60.0, 200, 150), 1),
        (forward(150.0, 130, 90), 1),
        (forward(100.0, 70, 45), 2),
        (forward(10.0, 67, 31), 1),
        (View::Perspective(turned), 1),
    ];
    for (view, supersample) in views {
        let config = MapConfig { supersample, ..f64_taps() };
        let lanes = WarpMap::build_rows(&model, &view, (640, 480), &config, true);
        let chunks = WarpMap::build_rows(&model, &view, (640, 480), &config, false);
        assert_eq!((&lanes.starts, &lanes.subsamples), (&chunks.starts, &chunks.subsamples), "{view:?}");
        let bits = |m: &WarpMap| -> Vec<[u64; 4]> {
            let t = match &m.taps {
                Taps::F64(t) => t,
                Taps::F32(_) => unreachable!(),
            };
            let key =
                |t: &Tap| [t.pos.x.to_bits(), t.pos.y.to_bits(), t.gain.to_bits().into(), t.weight.to_bits().into()];
            t.centres.iter().chain(&t.extra).map(key).collect()
        };
        let (a, b) = (bits(&lanes), bits(&chunks));
        assert!(a == b, "{view:?}: taps differ");
        let found = taps(&lanes).len();
        assert!(found > lanes.subsamples.len() / 4, "{view:?}: {found} taps");
    }
}

/// A photo of independent texels in [0, 1] (a hash per texel and channel): the steepest slopes a photo can
/// have, so the largest change a rounded position can make.
fn noise(width: u32, height: u32) -> LinearImage {
    let mut photo = LinearImage::filled(width, height, [0.0; 4]);
    for y in 0..height {
        for x in 0..width {
            let h = |c: u32| {
                let mut v = (x.wrapping_mul(73_856_093) ^ y.wrapping_mul(19_349_663) ^ c.wrapping_mul(83_492_791))
                    .wrapping_mul(2_654_435_761);
                v ^= v >> 15;
                (v & 0xFFFF) as f32 / 65535.0
            };
            photo.set(x, y, [h(0), h(1), h(2), 1.0]);
        }
    }
    photo
}

/// Max and RMS of |a − b| over the colour channels of the pixels both views trust (alpha > 0), in linear
/// values and in 8- and 16-bit sRGB codes, and the count of codes that differ.
fn view_difference(a: &LinearImage, b: &LinearImage) -> [(f64, f64, usize); 3] {
    use crate::radiometry::srgb::linear_to_srgb;
    let code = |v: f32, max: f32| f64::from((linear_to_srgb(v) * max).round());
    let mut stats = [(0.0f64, 0.0f64, 0usize); 3];
    let mut n = 0usize;
    for (p, q) in a.pixels.iter().zip(&b.pixels).filter(|(p, q)| p[3] > 0.0 && q[3] > 0.0) {
        for c in 0..3 {
            n += 1;
            let d = [
                f64::from((p[c] - q[c]).abs()),
                (code(p[c], 255.0) - code(q[c], 255.0)).abs(),
                (code(p[c], 65535.0) - code(q[c], 65535.0)).abs(),
            ];
            for (s, d) in stats.iter_mut().zip(d) {
                *s = (s.0.max(d), s.1 + d * d, s.2 + usize::from(d > 0.0));
            }
        }
    }
    stats.map(|(max, sq, differ)| (max, (sq / n.max(1) as f64).sqrt(), differ))
}

#[test]
#[ignore = "a measurement: cargo test --release --lib f32_taps_views_against_f64_taps -- --ignored --nocapture"]
fn f32_taps_views_against_f64_taps() {
    // The default f32 taps against f64 taps on the README's drop: the benches' 1024 × 1024 forward view of
    // the bundled sample, the 1024 × 1024 view and a 150° one (minified, supersampled) of a textured photo
    // and of independent noise texels. Bound: |Δx| ≤ 2⁻²⁴ · 640 = 3.8e-5 px, times the interpolant's slope,
    // times the gain (≤ 4).
    let model = readme_model();
    let sample =
        crate::io::decode_image(&std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/data/drop.png"))
            .unwrap()
            .image;
    let photos = [("sample", sample), ("textured", textured(640, 480)), ("noise", noise(640, 480))];
    for (name, photo) in &photos {
        for view in [forward(60.0, 1024, 1024), forward(150.0, 512, 384)] {
            let view_of = |precision| {
                let map = WarpMap::build(&model, &view, (640, 480), &MapConfig { precision, ..MapConfig::default() });
                map.apply(photo).unwrap()
            };
            let (a, b) = (view_of(Precision::F64), view_of(Precision::F32));
            let [lin, c8, c16] = view_difference(&a, &b);
            let samples = 3 * a.pixels.iter().filter(|p| p[3] > 0.0).count();
            println!(
                "{name} {}x{}: linear max {:.2e} rms {:.2e}; 8-bit max {} rms {:.2e} ({} of {samples} differ); \
                 16-bit max {} rms {:.2e} ({} differ)",
                a.width, a.height, lin.0, lin.1, c8.0, c8.1, c8.2, c16.0, c16.1, c16.2
            );
            assert!(lin.0 <= 4.0 * 2.0 * 3.8e-5, "{name}: {:e}", lin.0);
            assert!(c8.0 <= 1.0, "{name}: 8-bit codes differ by {}", c8.0);
        }
    }
}
