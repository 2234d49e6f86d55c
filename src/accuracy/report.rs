//! Writing the accuracy measurement: `accuracy.md` (the table), `accuracy.csv` (one row per option, empty
//! cells where a column does not apply) and the Pareto plots of error against time on log axes:
//! `pareto.png` (views: RMS error against the reference view), `pareto_render.png` (renders) and, once
//! stereo rows exist, `pareto_stereo.png`.

use super::{Report, Row};
use crate::error::{Error, Result};
use crate::plot::{encode_png, Axis, Chart, LegendPosition, Scale, Series, Stroke};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Writes the report's files into `dir` (created if needed) and returns their paths; each file atomically.
pub fn write_report(report: &Report, dir: &Path) -> Result<Vec<PathBuf>> {
    let files = report_files(report, dir)?;
    std::fs::create_dir_all(dir)
        .map_err(|e| Error::ImageWrite { path: dir.to_path_buf(), reason: format!("cannot create the folder: {e}") })?;
    for (path, bytes) in &files {
        crate::io::write_file_atomically(path, bytes)?;
    }
    Ok(files.into_iter().map(|(p, _)| p).collect())
}

/// The report's files for the folder `dir`, encoded in memory (nothing is written): `accuracy.md`,
/// `accuracy.csv` and the Pareto plots.
pub fn report_files(report: &Report, dir: &Path) -> Result<Vec<(PathBuf, Vec<u8>)>> {
    let mut files = vec![
        (dir.join("accuracy.md"), markdown(report).into_bytes()),
        (dir.join("accuracy.csv"), csv(report).into_bytes()),
    ];
    let groups = [
        ("pareto.png", "Undistortion: view error against time", "RMS error of the view (linear radiance)", false),
        ("pareto_render.png", "Rendering: image error against time", "RMS error of the render (linear radiance)", true),
    ];
    for (name, title, y_label, render) in groups {
        let rows: Vec<&Row> = report
            .rows
            .iter()
            .filter(|r| r.group.starts_with("render") == render && !r.group.starts_with("stereo"))
            .collect();
        if rows.is_empty() {
            continue;
        }
        let points = |r: &Row| r.psnr_db.map(|p| (r.ms_per_mp_1_thread, rms_of(p)));
        files.push((dir.join(name), pareto_chart(title, y_label, &rows, points)?));
    }
    let stereo: Vec<&Row> = report.rows.iter().filter(|r| r.depth_rel.is_some()).collect();
    if !stereo.is_empty() {
        let points = |r: &Row| r.depth_rel.map(|d| (r.ms_per_mp_1_thread, d[0]));
        let png = pareto_chart("Stereo: depth error against time", "median relative depth error", &stereo, points)?;
        files.push((dir.join("pareto_stereo.png"), png));
    }
    Ok(files)
}

/// The RMS error a PSNR stands for, in units of its peak (the scenes' radiance peaks near 1).
fn rms_of(psnr_db: f64) -> f64 {
    10f64.powf(-psnr_db / 20.0)
}

/// One scatter series per group, plus the Pareto front over all of them (dashed, its points ringed).
fn pareto_chart(
    title: &str,
    y_label: &str,
    rows: &[&Row],
    point: impl Fn(&Row) -> Option<(f64, f64)>,
) -> Result<Vec<u8>> {
    let mut groups: Vec<&str> = Vec::new();
    for r in rows {
        if !groups.contains(&r.group.as_str()) {
            groups.push(&r.group);
        }
    }
    let mut series: Vec<Series> = groups
        .iter()
        .enumerate()
        .map(|(k, g)| Series {
            name: (*g).to_owned(),
            points: rows.iter().filter(|r| r.group == *g).filter_map(|r| point(r)).collect(),
            stroke: Stroke::Dots,
            colour: Some(k),
        })
        .collect();
    let mut all: Vec<(f64, f64)> = rows.iter().filter_map(|r| point(r)).filter(|p| p.0 > 0.0 && p.1 > 0.0).collect();
    all.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut front = Vec::new();
    for p in all {
        if front.last().is_none_or(|last: &(f64, f64)| p.1 < last.1) {
            front.push(p);
        }
    }
    series.push(Series { name: "Pareto front".into(), points: front, stroke: Stroke::DashedRings, colour: Some(6) });
    let chart = Chart {
        title: title.into(),
        caption: "time: the process's CPU time on one thread, median per output megapixel; lower left is better".into(),
        x: Axis { label: "CPU time per output megapixel, 1 thread (ms)".into(), scale: Scale::Log, range: None },
        y: Axis { label: y_label.into(), scale: Scale::Log, range: None },
        // Beside the plot: inside, it covered the stereo plot's triangulation points.
        legend: LegendPosition::OutsideRight,
        ..Chart::default()
    };
    encode_png(&chart, &series)
}

/// Three significant digits, or an empty cell.
fn num(v: Option<f64>) -> String {
    match v {
        Some(0.0) => "0".into(),
        Some(x) if x.is_finite() && (x.abs() >= 1e4 || x.abs() < 1e-2) => format!("{x:.2e}"),
        Some(x) if x.is_finite() => format!("{}", (x * 1e3).round() / 1e3).chars().take(6).collect(),
        Some(_) => "inf".into(),
        None => String::new(),
    }
}

fn triple(v: Option<[f64; 3]>) -> String {
    v.map_or_else(String::new, |t| format!("{} / {} / {}", num(Some(t[0])), num(Some(t[1])), num(Some(t[2]))))
}

/// The Markdown table.
#[must_use]
pub fn markdown(report: &Report) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "# Accuracy against time ({})\n", if report.settings.quick { "quick run" } else { "full run" });
    let _ = writeln!(
        s,
        "Measured by `drop-undistort accuracy{}` on {} threads: a {}-px-radius drop rendered by the exact tracer, \
         undistorted into a {n} × {n} 90° view; times are the median of {} repeats per output megapixel \
         (map build + resampling; renders: the whole image): the process's CPU time on a one-thread pool \
         (the work, whatever else the machine runs) and the wall time on all threads. The undistortion rows \
         each change one option of the baseline, the command's fast path with f32 taps.\n",
        if report.settings.quick { " --quick" } else { "" },
        report.threads,
        report.settings.drop_radius_px,
        report.settings.repeats,
        n = report.settings.view_size,
    );
    for (what, reference) in &report.references {
        let _ = writeln!(s, "- Reference for {what}: {reference}.");
    }
    let _ = writeln!(
        s,
        "\n| group | option | CPU ms/MP, 1 thread | wall ms/MP, {} threads | angle error max / p95 / median (°) | position error max / p95 / median (input px) | PSNR (dB) | max abs | PSNR vs default (dB) | note |",
        report.threads
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|---|");
    let (stereo, others): (Vec<&Row>, Vec<&Row>) =
        report.rows.iter().partition(|r| r.depth_rel.is_some() || r.group.starts_with("stereo"));
    for r in others {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            r.group,
            r.option,
            num(Some(r.ms_per_mp_1_thread)),
            num(Some(r.ms_per_mp_all_threads)),
            triple(r.angle_deg),
            triple(r.position_px),
            num(r.psnr_db),
            num(r.max_abs),
            num(r.psnr_vs_default_db),
            r.note
        );
    }
    if !stereo.is_empty() {
        let _ = writeln!(
            s,
            "\nStereo: the pipeline on a rendered two-drop scene, times per output megapixel of the left rectified \
             view, depth error |z − z_true| / z_true of its points against the renderer's depth.\n"
        );
        let _ = writeln!(
            s,
            "| group | option | CPU ms/MP, 1 thread | wall ms/MP, {} threads | depth error median / p95 (relative) | note |",
            report.threads
        );
        let _ = writeln!(s, "|---|---|---|---|---|---|");
        for r in stereo {
            let depth =
                r.depth_rel.map_or("no points".to_owned(), |[m, p]| format!("{} / {}", num(Some(m)), num(Some(p))));
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {depth} | {} |",
                r.group,
                r.option,
                num(Some(r.ms_per_mp_1_thread)),
                num(Some(r.ms_per_mp_all_threads)),
                r.note
            );
        }
    }
    s
}

/// The CSV: raw numbers, one row per option.
#[must_use]
pub fn csv(report: &Report) -> String {
    let mut s = String::from(
        "group,option,ms_per_mp_1_thread,ms_per_mp_all_threads,angle_max_deg,angle_p95_deg,angle_median_deg,\
         position_max_px,position_p95_px,position_median_px,psnr_db,max_abs,psnr_vs_default_db,depth_rel_median,depth_rel_p95,note\n",
    );
    let opt = |v: Option<f64>| v.map_or_else(String::new, |x| format!("{x:e}"));
    for r in &report.rows {
        let a = r.angle_deg.map_or([None; 3], |t| t.map(Some));
        let p = r.position_px.map_or([None; 3], |t| t.map(Some));
        let d = r.depth_rel.map_or([None; 2], |t| t.map(Some));
        let _ = writeln!(
            s,
            "{},{},{:e},{:e},{},{},{},{},{},{},{},{},{},{},{},\"{}\"",
            r.group,
            r.option,
            r.ms_per_mp_1_thread,
            r.ms_per_mp_all_threads,
            opt(a[0]),
            opt(a[1]),
            opt(a[2]),
            opt(p[0]),
            opt(p[1]),
            opt(p[2]),
            opt(r.psnr_db),
            opt(r.max_abs),
            opt(r.psnr_vs_default_db),
            opt(d[0]),
            opt(d[1]),
            r.note.replace('"', "'")
        );
    }
    s
}
