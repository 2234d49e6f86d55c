//! `drop-undistort stereo-experiment SCENE.toml [--sweep NAME=V1,V2,...]... -o OUTDIR`: render a two-drop
//! scene, run the stereo pipeline, compare with the renderer's depth, one parameter at a time; a CSV of every
//! trial and, per sweep, a plot of the depth error (median, p90) with the predicted uncertainty, and one of the
//! coverage.

use super::args::numbers;
use super::output::{check_folder, write_all_or_nothing, PendingFile};
use super::progress::Progress;
use crate::error::{Error, Result};
use crate::plot::{encode_png, Axis, Chart, LegendPosition, Series, Stroke};
use crate::scene::load_scene;
use crate::stereo::experiment::{run_trial, stereo_pair, vary, Parameter, Trial};
use crate::stereo::pipeline::check_circles;
use crate::stereo::pipeline::StereoConfig;
use clap::Args;
use std::fmt::Write;
use std::path::PathBuf;

/// Stereo experiments on a rendered two-drop scene.
#[derive(Debug, Args)]
#[command(args_override_self = true)]
pub struct ExperimentArgs {
    /// The scene file (TOML) with exactly two drops and, for depth, at least one [[plane]].
    pub scene: PathBuf,

    /// NAME=V1,V2,...: baseline (mm), drop_radius_px, scene_depth (mm), noise (σ, linear), drop_distance (mm);
    /// repeatable, each varied alone.
    #[arg(long, value_name = "NAME=V1,V2,...", allow_hyphen_values = true, value_parser = sweep)]
    pub sweep: Vec<Sweep>,

    /// Matching precision assumed for the predicted uncertainty, rectified pixels.
    #[arg(long, value_name = "PX", default_value = "0.5", value_parser = super::args::positive)]
    pub match_precision_px: f64,

    /// Output folder (created if missing, with its parents; removed again if the run fails): experiment.csv
    /// and a plot per sweep.
    #[arg(short, long, value_name = "OUTDIR", default_value = "stereo-experiment")]
    pub out: PathBuf,

    /// Worker threads, 1 to 256 [default: all cores].
    #[arg(long, value_name = "N", value_parser = super::args::threads)]
    pub threads: Option<usize>,
}

/// One `--sweep NAME=V1,V2,...`: the parameter and its values.
#[derive(Clone, Debug)]
pub struct Sweep {
    /// What is varied.
    pub parameter: Parameter,
    /// The values, in order.
    pub values: Vec<f64>,
}

/// The value parser of `--sweep`.
pub fn sweep(text: &str) -> std::result::Result<Sweep, String> {
    let (name, values) = text.split_once('=').ok_or_else(|| "must be NAME=V1,V2,...".to_owned())?;
    let parameter = Parameter::parse(name.trim()).map_err(|e| match e {
        Error::InvalidParameter { reason, .. } => reason,
        other => other.to_string(),
    })?;
    Ok(Sweep { parameter, values: numbers(values, 1, 64)? })
}

/// One trial's row: the parameter varied (none for the scene as it is), its value, the outcome.
type Row = (Option<Parameter>, f64, Trial);

/// Runs the command: every scene is built first (a bad value stops the run before any rendering), then the
/// trials run, then the CSV and the plots are encoded and written, all or nothing.
pub fn run(args: &ExperimentArgs) -> Result<()> {
    check_folder("--out", &args.out)?;
    let scene = load_scene(&args.scene)?;
    let config = StereoConfig { match_precision_px: args.match_precision_px, ..StereoConfig::default() };
    for (i, s) in args.sweep.iter().enumerate() {
        if args.sweep[..i].iter().any(|o| o.parameter == s.parameter) {
            return Err(Error::invalid(
                "--sweep",
                s.parameter.name(),
                "is swept twice; give all its values in one --sweep (their plots would overwrite each other)",
            ));
        }
    }
    let mut plans = Vec::new();
    for s in &args.sweep {
        for &v in &s.values {
            plans.push((Some(s.parameter), v, vary(&scene, s.parameter, v)?));
        }
    }
    if plans.is_empty() {
        plans.push((None, 0.0, vary(&scene, Parameter::Noise, 0.0)?));
    }
    for (parameter, value, s) in &plans {
        check_pair(s).map_err(|e| named_by_the_sweep(e, *parameter, *value, args))?;
    }
    let mut rows: Vec<Row> = Vec::new();
    let progress = Progress::new(plans.len() as u64, "trials");
    for (parameter, value, s) in &plans {
        let noise = if *parameter == Some(Parameter::Noise) { *value } else { 0.0 };
        let trial = run_trial(s, noise, &config).map_err(|e| named_by_the_sweep(e, *parameter, *value, args))?;
        progress.inc(1);
        progress.println(&format!(
            "{} = {value}: {} points, coverage {:.1} %, depth error median {} mm, p90 {} mm, predicted {} mm",
            parameter.map_or("scene", |p| p.name()),
            trial.points,
            100.0 * trial.coverage,
            shown(trial.median_error_mm, 2),
            shown(trial.p90_error_mm, 2),
            shown(trial.median_predicted_mm, 2)
        ));
        rows.push((*parameter, *value, trial));
    }
    drop(progress);
    let mut files = vec![PendingFile::new(args.out.join("experiment.csv"), csv(&rows))];
    for s in &args.sweep {
        files.extend(plots(args, s.parameter, &rows)?);
    }
    write_all_or_nothing(&files)?;
    for f in &files {
        eprintln!("wrote {}", f.path.display());
    }
    Ok(())
}

/// The pipeline's checks of the two drops' circles (large enough to match, inside the photo, apart), run on a
/// planned scene before anything is rendered.
fn check_pair(scene: &crate::scene::Scene) -> Result<()> {
    let (_, circles, _) = stereo_pair(scene)?;
    check_circles(&circles, (scene.width, scene.height))
}

/// A pipeline error that names `stereo`'s `--drop` (a flag this command does not have) renamed after what set
/// the drops: `--sweep NAME` and its value, or the scene file when nothing is swept.
fn named_by_the_sweep(e: Error, parameter: Option<Parameter>, value: f64, args: &ExperimentArgs) -> Error {
    let Error::InvalidParameter { what, value: got, reason } = e else { return e };
    if what != "--drop" {
        return Error::InvalidParameter { what, value: got, reason };
    }
    // A circle x,y,r at 2 decimals; other values (a gap, a baseline) as they are.
    let circle: Vec<f64> = got.split(',').filter_map(|v| v.parse().ok()).collect();
    let detail = match circle[..] {
        [x, y, r] => format!("the drop's circle is at {x:.2},{y:.2}, radius {r:.2} px"),
        _ => got,
    };
    let reason = format!("{reason} ({detail})");
    match parameter {
        Some(p) => Error::invalid(format!("--sweep {}", p.name()), value, reason),
        None => Error::invalid("SCENE", args.scene.display(), reason),
    }
}

/// `v` to `digits` decimals, or "n/a" (a trial without points has no error).
fn shown(v: Option<f64>, digits: usize) -> String {
    v.map_or_else(|| "n/a".to_owned(), |v| format!("{v:.digits$}"))
}

/// `v` as a CSV cell: 4 decimals, or empty.
fn cell(v: Option<f64>) -> String {
    v.map_or_else(String::new, |v| format!("{v:.4}"))
}

/// Every trial as a CSV row.
fn csv(rows: &[Row]) -> String {
    let mut csv = String::from(
        "sweep,value,baseline_mm,drop_radius_px,drop_distance_mm,scene_depth_mm,noise,points,coverage,\
         median_error_mm,p90_error_mm,median_predicted_mm\n",
    );
    for (p, v, t) in rows {
        let _ = writeln!(
            csv,
            "{},{v},{:.4},{:.3},{:.3},{:.3},{},{},{:.4},{},{},{}",
            p.map_or("scene", |p| p.name()),
            t.baseline_mm,
            t.drop_radius_px,
            t.drop_distance_mm,
            t.scene_depth_mm,
            t.noise,
            t.points,
            t.coverage,
            cell(t.median_error_mm),
            cell(t.p90_error_mm),
            cell(t.median_predicted_mm)
        );
    }
    csv
}

/// The two plots of one sweep, encoded: the depth error (median, p90, predicted) and the coverage.
fn plots(args: &ExperimentArgs, parameter: Parameter, rows: &[Row]) -> Result<[PendingFile; 2]> {
    let of = |f: &dyn Fn(&Trial) -> Option<f64>| -> Vec<(f64, f64)> {
        rows.iter().filter(|r| r.0 == Some(parameter)).filter_map(|r| Some((r.1, f(&r.2)?))).collect()
    };
    let errors = [
        Series { name: "median |error|".into(), points: of(&|t| t.median_error_mm), ..Series::default() },
        Series { name: "p90 |error|".into(), points: of(&|t| t.p90_error_mm), ..Series::default() },
        Series {
            name: format!("predicted ({} px)", args.match_precision_px),
            points: of(&|t| t.median_predicted_mm),
            stroke: Stroke::Dashed,
            ..Series::default()
        },
    ];
    let chart = Chart {
        title: format!("Two-drop stereo: depth error against {}", parameter.name()),
        caption: format!("{}; truth: the renderer's depth through the left drop", args.scene.display()),
        x: Axis { label: parameter.label().into(), ..Axis::default() },
        y: Axis { label: "depth error (mm)".into(), ..Axis::default() },
        // Beside the plot: the p90 curve rises into any corner inside it.
        legend: LegendPosition::OutsideRight,
        ..Chart::default()
    };
    let error_png = encode_png(&chart, &errors)?;
    let coverage = [Series { name: String::new(), points: of(&|t| Some(100.0 * t.coverage)), ..Series::default() }];
    let chart = Chart {
        title: format!("Two-drop stereo: coverage against {}", parameter.name()),
        x: Axis { label: parameter.label().into(), ..Axis::default() },
        y: Axis { label: "left view with a point (%)".into(), range: Some((0.0, 100.0)), ..Axis::default() },
        ..chart
    };
    let coverage_png = encode_png(&chart, &coverage)?;
    Ok([
        PendingFile::new(args.out.join(format!("{}_error.png", parameter.name())), error_png),
        PendingFile::new(args.out.join(format!("{}_coverage.png", parameter.name())), coverage_png),
    ])
}
