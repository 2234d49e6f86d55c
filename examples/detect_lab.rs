//! Scratch: where detect loses a photo's drop (candidates near a circle, their located rims, one-pass fits).
use drop_undistort::detect::candidates::find_candidates;
use drop_undistort::detect::coarse;
use drop_undistort::detect::one_pass;
use drop_undistort::detect::{Ellipse, RefineConfig, refine};
use drop_undistort::drop::DropCircle;
use drop_undistort::io::decode_image;
use glam::DVec2;

fn main() {
    let a: Vec<String> = std::env::args().skip(1).collect();
    if a[0] == "rain" {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
        let map = decode_image(&root.join("examples/data/city.exr")).unwrap().image;
        let env = drop_undistort::render::EnvironmentMap::Equirect { map, yaw: 0.5, scale: 1.0 };
        for seed in [11u64, 23, 7, 3, 5, 6] {
            let (size, n, radii, spp) = if seed < 10 && seed > 4 { ((480, 270), 6, (6.0, 20.0), 2) } else { ((960, 540), 16, (3.0, 30.0), 3) };
            let blur: f64 = a.get(1).map_or(0.0, |b| b.parse().unwrap());
            let photo = drop_undistort::detect::synthetic::rain_frame(size, n, radii, &env, seed, drop_undistort::detect::synthetic::Shot { samples_per_axis: spp, blur_px: blur }).unwrap();
            let v = drop_undistort::detect::verify::Verifier::new(&photo.image, None, 1.333);
            let mut all: Vec<(f64, f64)> = photo.circles.iter().filter_map(|c| v.interior_structure(c.center, c.radius_px).map(|q| (q, c.radius_px))).collect();
            all.sort_by(|x, y| x.0.total_cmp(&y.0));
            println!("seed {seed}: {:?}", all.iter().take(5).map(|(q, r)| format!("{q:.3}@r{r:.1}")).collect::<Vec<_>>());
        }
        return;
    }
    let img = decode_image(std::path::Path::new(&a[0])).unwrap().image;
    let (cx, cy, r): (f64, f64, f64) = (a[1].parse().unwrap(), a[2].parse().unwrap(), a[3].parse().unwrap());
    let config = RefineConfig::default();
    let v = drop_undistort::detect::verify::Verifier::new(&img, None, 1.333);
    println!("structure at the circle {:?}", v.interior_structure(DVec2::new(cx, cy), r));
    let cands = find_candidates(&img, 4.0, 0.5 * f64::from(img.width.min(img.height)));
    println!("{} candidates", cands.len());
    for c in cands.iter().filter(|c| (c.center - DVec2::new(cx, cy)).length() < 0.3 * r && (c.radius_px / r - 1.0).abs() < 0.3) {
        print!("cand {:.1},{:.1} r {:.1} sup {:.2}:", c.center.x, c.center.y, c.radius_px, c.support);
        for outer in [false, true] {
            let e = Ellipse::circle(c.center, c.radius_px);
            let rim = if outer { coarse::locate_outermost(&img, &e) } else { coarse::locate(&img, &e) };
            let Some(rim) = rim else { print!(" [{outer}: no rim]"); continue };
            let (m, mr) = rim.mean_circle();
            print!(" [{outer}: rim {:.2},{:.2} r {:.2}", m.x, m.y, mr);
            match one_pass::fit(&img, &rim, &config) {
                Some(f) => print!(" fit {:.2},{:.2} r {:.2} cov {:.2} rms {:.2}]", f.circle.center.x, f.circle.center.y, f.circle.radius_px, f.coverage, f.rms_px),
                None => print!(" no fit]"),
            }
        }
        println!();
    }
    if let Ok(f) = refine(&img, &DropCircle::new(DVec2::new(cx, cy), r).unwrap(), &config) {
        println!("refine {:.2},{:.2} r {:.2} cov {:.2} rms {:.2} blur {:.2}", f.circle.center.x, f.circle.center.y, f.circle.radius_px, f.coverage, f.rms_px, f.blur_sigma_px);
    }
}
