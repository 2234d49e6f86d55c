//! The seed paper's Figure 4: a drop's radiance against the distance ρ from its image's centre, for each
//! light path on its own, in a uniform white world (Le = 1), orthographic view (α = 0).
//!
//!     cargo run --release --example figure4        # writes docs/figure4.png and prints a table
//!
//! Each path is measured by rendering the drop with only that path switched on (`render_drops`, one sample
//! at each pixel centre along a radius) and compared with its transfer function (`docs/PHYSICS.md` section 7,
//! exact polarization). The camera is 1000 drop radii away, so the view is orthographic to about 5e-7 in
//! the impact parameter, with a focal length that makes the drop 200 px in radius: ρ/r = pixel / 200.

use drop_undistort::camera::Intrinsics;
use drop_undistort::optics::{internal_transfer, specular_transfer, Polarization, Ray, Sphere};
use drop_undistort::plot::{write_png, Axis, Chart, LegendPosition, Scale, Series, Stroke};
use drop_undistort::render::{render_drops, DropSpec, EnvironmentMap, RenderConfig};
use glam::{DVec2, DVec3};
use std::path::Path;

/// Drop radius, mm.
const RADIUS_MM: f64 = 1.0;
/// Camera-to-centre distance over the radius.
const Z_OVER_A: f64 = 1000.0;
/// The drop's image radius, pixels.
const RADIUS_PX: u32 = 200;
/// Water at 589 nm.
const IOR: f64 = 1.333;

/// The four paths of the figure.
const PATHS: [&str; 4] = ["refraction", "specular", "N = 1", "N = 2"];

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let (camera, drop) = scene()?;
    let rendered = render_paths(&camera, &drop);

    // The rendered pixels: every 5th out to ρ/r = 0.9, then every one, where the curves turn.
    let pixels: Vec<u32> = (0..RADIUS_PX).filter(|&k| k % 5 == 0 || 10 * k >= 9 * RADIUS_PX).collect();
    // The model in the orthographic limit, where s = ρ/r; stopping at s = 0.9999 keeps T, P_N > 0 on the log axis.
    let model_s: Vec<f64> = (0..=1000).map(|k| (f64::from(k) / 1000.0).min(0.9999)).collect();
    let mut series = Vec::new();
    for (p, name) in PATHS.iter().enumerate() {
        series.push(Series {
            name: (*name).into(),
            points: pixels.iter().map(|&k| (rho_over_r(k), rendered[p][k as usize])).collect(),
            stroke: Stroke::Dots,
            colour: Some(p),
        });
        series.push(Series {
            name: String::new(),
            points: model_s.iter().map(|&s| (s, transfer(p, s))).collect(),
            stroke: Stroke::Dashed,
            colour: Some(p),
        });
    }
    let chart = Chart {
        title: "Radiance of a water drop by light path (μ = 1.333, Le = 1, orthographic)".into(),
        caption: "dots: rendered pixels (render_drops with one path switched on, one ray at each pixel centre)\n\
                  dashed: transfer functions T, S, P_N of docs/PHYSICS.md section 7, exact polarization (s and p apart)"
            .into(),
        x: Axis { label: "ρ / r (distance from the drop's centre over its radius)".into(), ..Axis::default() },
        y: Axis { label: "radiance L / Le".into(), scale: Scale::Log, range: None },
        legend: LegendPosition::At { x: 0.1, y: 0.55 },
        ..Chart::default()
    };
    std::fs::create_dir_all(root.join("docs"))?;
    write_png(&root.join("docs/figure4.png"), &chart, &series)?;

    // The table: the rendered value and the transfer function at the pixel ray's exact impact parameter.
    let header: String = PATHS.iter().map(|p| format!(" {p:>23}")).collect();
    println!("{:>6} {:>10} {header}", "ρ/r", "s");
    let sub = format!(" {:>11} {:>11}", "rendered", "transfer").repeat(PATHS.len());
    println!("{:>6} {:>10} {sub}", "", "");
    let mut worst = 0.0f64;
    for k in [0, 20, 40, 60, 80, 100, 120, 140, 160, 180, 190, 196, 199] {
        let s = impact_of_pixel(&camera, &drop.sphere, k);
        let mut row = format!("{:>6.3} {:>10.8} ", rho_over_r(k), s);
        for (p, values) in rendered.iter().enumerate() {
            let (got, want) = (values[k as usize], transfer(p, s));
            worst = worst.max((got - want).abs() / want);
            row += &format!(" {got:>11.5e} {want:>11.5e}");
        }
        println!("{row}");
    }
    println!(
        "largest relative difference: {worst:.1e} (f32 output rounding: 6e-8 of a value; N = 2 is the \
         difference of two renders, so up to 6e-8 of N = 1 + 2, about 6e-6 of N = 2 at the centre)"
    );
    println!("wrote docs/figure4.png");
    Ok(())
}

/// The camera (principal point on the drop's axis at pixel (0, 0)) and the drop.
fn scene() -> drop_undistort::Result<(Intrinsics, DropSpec)> {
    let z = Z_OVER_A * RADIUS_MM;
    // The silhouette's half-angle β has tan β = a / sqrt(Z² − a²); choose f so that f tan β = r.
    let focal_px = f64::from(RADIUS_PX) * (z * z - RADIUS_MM * RADIUS_MM).sqrt() / RADIUS_MM;
    let camera = Intrinsics::from_focal_px(focal_px, RADIUS_PX, 1, Some(DVec2::ZERO))?;
    let drop = DropSpec { sphere: Sphere { center: DVec3::new(0.0, 0.0, z), radius: RADIUS_MM }, ior: IOR };
    Ok((camera, drop))
}

/// Renders one row of pixels (ρ = 0 .. r − 1 px) four times, one path each; values are the red channel.
fn render_paths(camera: &Intrinsics, drop: &DropSpec) -> [Vec<f64>; 4] {
    let render = |refraction: bool, specular: bool, max_internal: u32| {
        let config = RenderConfig {
            samples_per_axis: 1,
            refraction,
            specular,
            max_internal,
            ..RenderConfig::new(*camera, RADIUS_PX, 1)
        };
        let image = render_drops(&config, std::slice::from_ref(drop), &EnvironmentMap::Constant([1.0; 3]));
        image.pixels.iter().map(|p| f64::from(p[0])).collect::<Vec<f64>>()
    };
    let up_to_one = render(false, false, 1);
    // The renderer switches internal paths on as N = 1..=max: N = 2 alone is the difference of two renders.
    let up_to_two = render(false, false, 2);
    let second = up_to_two.iter().zip(&up_to_one).map(|(two, one)| two - one).collect();
    [render(true, false, 0), render(false, true, 0), up_to_one, second]
}

/// Transfer function of path `p` (index into [`PATHS`]) at impact parameter `s`.
fn transfer(p: usize, s: f64) -> f64 {
    match p {
        0 => internal_transfer(s, IOR, 0, Polarization::Exact),
        1 => specular_transfer(s, IOR),
        n => internal_transfer(s, IOR, (n - 1) as u32, Polarization::Exact),
    }
}

/// ρ/r of pixel column `k`.
fn rho_over_r(k: u32) -> f64 {
    f64::from(k) / f64::from(RADIUS_PX)
}

/// The impact parameter of pixel `k`'s ray: its miss distance from the centre over the radius.
fn impact_of_pixel(camera: &Intrinsics, sphere: &Sphere, k: u32) -> f64 {
    let dir = camera.ray_of_pixel(DVec2::new(f64::from(k), 0.0));
    let ray = Ray { origin: DVec3::ZERO, dir };
    sphere.intersect(&ray).map_or(f64::NAN, |hit| hit.impact)
}
