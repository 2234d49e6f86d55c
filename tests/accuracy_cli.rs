//! `drop-undistort accuracy --quick`: the files exist and parse, every option is there, and the errors say
//! what the physics says (not timings: those belong to the machine).

use assert_cmd::Command;
use tempfile::TempDir;

/// Splits one CSV line on commas outside double quotes.
fn fields(line: &str) -> Vec<String> {
    let (mut out, mut cur, mut quoted) = (Vec::new(), String::new(), false);
    for ch in line.chars() {
        match ch {
            '"' => quoted = !quoted,
            ',' if !quoted => out.push(std::mem::take(&mut cur)),
            _ => cur.push(ch),
        }
    }
    out.push(cur);
    out
}

#[test]
fn quick_accuracy_writes_a_table_a_csv_and_pareto_plots_that_parse() {
    let dir = TempDir::new().unwrap();
    let out = Command::cargo_bin("drop-undistort")
        .unwrap()
        .current_dir(dir.path())
        .args(["accuracy", "--quick", "-o", "acc"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let acc = dir.path().join("acc");

    let md = std::fs::read_to_string(acc.join("accuracy.md")).unwrap();
    let table: Vec<&str> = md.lines().filter(|l| l.starts_with("| ")).collect();
    assert!(table[0].contains("CPU ms/MP, 1 thread") && table.len() > 25, "{md}");
    let csv = std::fs::read_to_string(acc.join("accuracy.csv")).unwrap();
    let mut lines = csv.lines();
    let header = fields(lines.next().unwrap());
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    let rows: Vec<Vec<String>> = lines.map(fields).collect();
    let headers = table.iter().filter(|l| l.starts_with("| group |")).count();
    assert_eq!(headers, 2, "the main table and the stereo table");
    assert_eq!(rows.len(), table.len() - headers, "one CSV row per table row (each table also has its header)");
    let get = |group: &str, option: &str, name: &str| -> f64 {
        let r = rows.iter().find(|r| r[0] == group && r[1] == option).unwrap_or_else(|| panic!("{group} {option}"));
        r[col(name)].parse().unwrap_or_else(|_| panic!("{group} {option} {name}: '{}'", r[col(name)]))
    };
    for r in &rows {
        assert_eq!(r.len(), header.len(), "{r:?}");
        let errors = if r[0].starts_with("stereo") { [""; 2] } else { ["psnr_db", "max_abs"] };
        for name in ["ms_per_mp_1_thread", "ms_per_mp_all_threads"]
            .into_iter()
            .chain(errors.into_iter().filter(|n| !n.is_empty()))
        {
            let v: f64 = r[col(name)].parse().unwrap();
            assert!(v.is_finite() && v >= 0.0, "{name} = {v} in {r:?}");
        }
    }
    for text in [&md, &csv] {
        assert!(!text.contains("NaN") && !text.contains("nan"));
    }
    // Every option the issue names is measured.
    for (group, option) in [
        ("fast path", "f64"),
        ("fast path", "f32"),
        ("model", "ortho"),
        ("inverse", "closed_form"),
        ("inverse", "newton"),
        ("inverse", "table256"),
        ("inverse", "table4096+polish"),
        ("interpolation", "nearest"),
        ("interpolation", "lanczos3"),
        ("supersample", "4x4"),
        ("render_spp", "1 spp"),
        ("render_paths", "refraction only"),
        ("render_max_internal", "N ≤ 1"),
        ("stereo_matching", "dense+sparse"),
        ("stereo_matching", "dense"),
        ("stereo_matching", "sparse"),
        ("stereo_triangulation", "optimal"),
        ("stereo_triangulation", "midpoint"),
    ] {
        get(group, option, "ms_per_mp_all_threads");
    }
    // Physics: the exact model equals the tracer (docs/PHYSICS.md: 1e-9 rad); the orthographic model and the
    // closed form alone err by about β (2.9° for this drop 20 radii away); a larger table is more accurate,
    // and one Newton step makes it as exact as Newton itself.
    assert!(get("inverse", "newton", "angle_max_deg") < 1e-9_f64.to_degrees());
    assert!(get("model", "ortho", "angle_max_deg") > 1.0 && get("inverse", "closed_form", "angle_max_deg") > 1.0);
    assert!(get("inverse", "table4096", "angle_max_deg") < get("inverse", "table256", "angle_max_deg") / 50.0);
    assert!(get("inverse", "table4096+polish", "position_max_px") < 1e-9);
    // The command's fast path, the map from the angle profile, samples within its stated 1e-9 px of the exact
    // model and sees what the tracer sees to 1e-9 rad; its f32 taps change the view by less than f32 rounding
    // of a 3e-5 px position shift (issue 11: measured 3.05e-5 px).
    assert!(get("fast path", "f64", "position_max_px") < 1e-9);
    assert!(get("fast path", "f64", "angle_max_deg") < 1e-9_f64.to_degrees());
    assert!(get("fast path", "f32", "psnr_vs_default_db") > 90.0);
    // Views: Lanczos3 is the reference's own kernel, nearest the worst; more samples per pixel render better.
    assert!(get("interpolation", "lanczos3", "psnr_db") > get("interpolation", "nearest", "psnr_db"));
    assert!(get("render_spp", "16 spp", "psnr_db") > get("render_spp", "1 spp", "psnr_db") + 10.0);

    // Stereo on the quick two-drop scene (25-px drops 40 mm apart, a plane 0.6 m away): the dense matches put
    // the median point within a few per cent of the renderer's depth, and for such well-conditioned rays the
    // midpoint and the optimal triangulation agree to within a tenth of that.
    let dense = get("stereo_matching", "dense+sparse", "depth_rel_median");
    assert!(dense < 0.05, "median relative depth error {dense}");
    let (opt, mid) = (
        get("stereo_triangulation", "optimal", "depth_rel_median"),
        get("stereo_triangulation", "midpoint", "depth_rel_median"),
    );
    assert!((opt - mid).abs() < 0.1 * opt, "{opt} vs {mid}");

    for png in ["pareto.png", "pareto_render.png", "pareto_stereo.png"] {
        let img = image::open(acc.join(png)).unwrap_or_else(|e| panic!("{png}: {e}"));
        assert!(img.width() >= 600 && img.height() >= 400);
    }
}

#[test]
fn accuracy_rejects_unknown_flags_in_one_line() {
    let out = Command::cargo_bin("drop-undistort").unwrap().args(["accuracy", "--quik"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(err.contains("--quik"));
}
