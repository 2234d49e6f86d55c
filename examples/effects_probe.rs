use drop_undistort::scene::load_scene;
use std::path::Path;
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let scene = load_scene(Path::new(&args[1])).unwrap();
    let exposure: f64 = args.get(2).map_or(1.0, |s| s.parse().unwrap());
    let t = std::time::Instant::now();
    let plan = scene.plan(exposure);
    eprintln!("plan {:.2} s; orders {:?}", t.elapsed().as_secs_f64(), plan.estimates.orders);
    eprintln!("left_out interior {:?}", plan.estimates.interior.internal_left_out);
    for r in &plan.report {
        eprintln!("{:<13} {} {:.3}: {} [{}]", r.effect.name(), r.simulated, r.estimate, r.reason, r.detail);
    }
}
