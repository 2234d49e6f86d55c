//! `drop-undistort stereo-experiment SCENE.toml [--sweep NAME=V1,V2,...]... -o OUTDIR`: render a two-drop
//! scene, run the stereo pipeline, compare with the renderer's depth, one parameter at a time; a CSV of every
//! trial and, per sweep, a plot of the depth error (median, p90) with the predicted uncertainty, and one of the
//! coverage.

use super::args::{parse_list, parse_number};
use crate::error::{Error, Result};
use crate::io::write_file_atomically;
use crate::plot::{write_png, Axis, Chart, Series, Stroke};
use crate::scene::load_scene;
use crate::stereo::experiment::{run_trial, vary, Parameter, Trial};
use crate::stereo::pipeline::StereoConfig;
use clap::Parser;
use std::fmt::Write;
use std::path::PathBuf;

/// Stereo experiments on a rendered two-drop scene.
#[derive(Debug, Parser)]
#[command(name = "drop-undistort stereo-experiment", version, args_override_self = true)]
pub struct ExperimentArgs {
    /// The scene file (TOML) with exactly two drops and, for depth, at least one [[plane]].
    pub scene: PathBuf,

    /// NAME=V1,V2,...: baseline (mm), drop_radius_px, scene_depth (mm), noise (σ, linear), drop_distance (mm);
    /// repeatable, each varied alone.
    #[arg(long, value_name = "NAME=V1,V2,...", allow_hyphen_values = true)]
    pub sweep: Vec<String>,

    /// Matching precision assumed for the predicted uncertainty, rectified pixels.
    #[arg(long, value_name = "PX", default_value = "0.5")]
    pub match_precision_px: String,

    /// Output folder (created if missing): experiment.csv and a plot per sweep.
    #[arg(short, long, value_name = "OUTDIR", default_value = "stereo-experiment")]
    pub out: PathBuf,

    /// Worker threads [default: all cores].
    #[arg(long, value_name = "N")]
    pub threads: Option<usize>,
}

/// Runs the command.
pub fn run(args: &ExperimentArgs) -> Result<()> {
    let mut sweeps = Vec::new();
    for s in &args.sweep {
        let (name, values) = s.split_once('=').ok_or_else(|| Error::invalid("--sweep", s, "must be NAME=V1,V2,..."))?;
        let parameter = Parameter::parse(name.trim())?;
        sweeps.push((parameter, parse_list("--sweep", values, 1, 64)?));
    }
    let precision = parse_number("--match-precision-px", &args.match_precision_px)?;
    if !(precision > 0.0) {
        return Err(Error::invalid("--match-precision-px", &args.match_precision_px, "must be positive"));
    }
    if args.out.exists() && !args.out.is_dir() {
        return Err(Error::invalid("--out", args.out.display(), "exists and is not a folder"));
    }
    let scene = load_scene(&args.scene)?;
    let config = StereoConfig { match_precision_px: precision, ..StereoConfig::default() };
    // Every scene first, so that a bad value stops the run before any rendering.
    let mut plans = Vec::new();
    for (parameter, values) in &sweeps {
        for &v in values {
            plans.push((Some(*parameter), v, vary(&scene, *parameter, v)?));
        }
    }
    if plans.is_empty() {
        plans.push((None, 0.0, vary(&scene, Parameter::Noise, 0.0)?));
    }
    let mut rows: Vec<(Option<Parameter>, f64, Trial)> = Vec::new();
    for (parameter, value, s) in &plans {
        let noise = if *parameter == Some(Parameter::Noise) { *value } else { 0.0 };
        let trial = run_trial(s, noise, &config)?;
        eprintln!(
            "{} = {value}: {} points, coverage {:.1} %, depth error median {:.2} mm, p90 {:.2} mm, predicted {:.2} mm",
            parameter.map_or("scene", |p| p.name()),
            trial.points,
            100.0 * trial.coverage,
            trial.median_error_mm,
            trial.p90_error_mm,
            trial.median_predicted_mm
        );
        rows.push((*parameter, *value, trial));
    }
    let mut csv = String::from(
        "sweep,value,baseline_mm,drop_radius_px,drop_distance_mm,scene_depth_mm,noise,points,coverage,\
         median_error_mm,p90_error_mm,median_predicted_mm\n",
    );
    for (p, v, t) in &rows {
        let _ = writeln!(
            csv,
            "{},{v},{:.4},{:.3},{:.3},{:.3},{},{},{:.4},{:.4},{:.4},{:.4}",
            p.map_or("scene", |p| p.name()),
            t.baseline_mm,
            t.drop_radius_px,
            t.drop_distance_mm,
            t.scene_depth_mm,
            t.noise,
            t.points,
            t.coverage,
            t.median_error_mm,
            t.p90_error_mm,
            t.median_predicted_mm
        );
    }
    std::fs::create_dir_all(&args.out)
        .map_err(|e| Error::ImageWrite { path: args.out.clone(), reason: e.to_string() })?;
    write_file_atomically(&args.out.join("experiment.csv"), csv.as_bytes())?;
    for (parameter, _) in &sweeps {
        let of = |f: &dyn Fn(&Trial) -> f64| -> Vec<(f64, f64)> {
            rows.iter().filter(|r| r.0 == Some(*parameter)).map(|r| (r.1, f(&r.2))).collect()
        };
        let errors = [
            Series { name: "median |error|".into(), points: of(&|t| t.median_error_mm), ..Series::default() },
            Series { name: "p90 |error|".into(), points: of(&|t| t.p90_error_mm), ..Series::default() },
            Series {
                name: format!("predicted ({precision} px)"),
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
            ..Chart::default()
        };
        write_png(&args.out.join(format!("{}_error.png", parameter.name())), &chart, &errors)?;
        let coverage = [Series { name: String::new(), points: of(&|t| 100.0 * t.coverage), ..Series::default() }];
        let chart = Chart {
            title: format!("Two-drop stereo: coverage against {}", parameter.name()),
            x: Axis { label: parameter.label().into(), ..Axis::default() },
            y: Axis { label: "left view with a point (%)".into(), range: Some((0.0, 100.0)), ..Axis::default() },
            ..chart
        };
        write_png(&args.out.join(format!("{}_coverage.png", parameter.name())), &chart, &coverage)?;
    }
    eprintln!("wrote {}", args.out.display());
    Ok(())
}
