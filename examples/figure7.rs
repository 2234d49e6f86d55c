//! The seed's section 5 (Figure 7): drops are brighter than their background and nearly independent of it.
//!
//!     cargo run --release --example figure7      # prints the table; writes docs/figure7.png
//!
//! Six drops fall in front of six grey stripes 3 m behind them under an overcast sky
//! (`examples/scenes/figure7.toml`); each drop sees ~165° of the scene, mostly sky and ground, and the stripe
//! behind it fills a few degrees of that.

#[path = "common/figure7.rs"]
mod figure7;

use drop_undistort::io::{encode_image_bytes, BitDepth, OutputFormat};
use drop_undistort::render::RenderConfig;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let scene = figure7::scene();
    let stripes = figure7::measure(&scene, 4);
    // The control: one uniform grey at the stripes' mean radiance.
    let mean = stripes.iter().map(|s| s.background).sum::<f64>() / 6.0;
    let control = figure7::measure(&figure7::uniform_control(mean as f32), 4);
    println!("| stripe | background | drop (mean) | drop / background | drop, uniform {mean:.3} behind |");
    println!("|---|---|---|---|---|");
    for (k, (s, c)) in stripes.iter().zip(&control).enumerate() {
        let name = char::from(b'A' + k as u8);
        println!("| {name} | {:.4} | {:.4} | {:.2} | {:.4} |", s.background, s.drop, s.drop / s.background, c.drop);
    }
    let (bg, drop): (Vec<f64>, Vec<f64>) = stripes.iter().map(|s| (s.background, s.drop)).unzip();
    let spread = |v: &[f64]| {
        v.iter().copied().fold(f64::NEG_INFINITY, f64::max) - v.iter().copied().fold(f64::INFINITY, f64::min)
    };
    println!(
        "\nbackgrounds span {:.4}; the drops span {:.4} ({:.1} % of it)",
        spread(&bg),
        spread(&drop),
        100.0 * spread(&drop) / spread(&bg)
    );
    let plan = scene.plan(0.8);
    let mut image = scene.render(&RenderConfig { samples_per_axis: 4, ..plan.config }).image;
    for p in &mut image.pixels {
        p[..3].iter_mut().for_each(|c| *c *= 0.8);
    }
    let out = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/figure7.png");
    std::fs::write(&out, encode_image_bytes(&image, OutputFormat::Png, BitDepth::Eight)?)?;
    println!("wrote {}", out.display());
    Ok(())
}
