//! `drop-undistort accuracy [--quick] [-o DIR]`: what accuracy costs in time, measured on this machine
//! (the library's [`crate::accuracy`]); writes accuracy.md, accuracy.csv and the Pareto plots into DIR.

use super::output::{check_folder, write_all_or_nothing, PendingFile};
use super::progress::Progress;
use crate::accuracy::{measure_with_progress, report_files, Settings};
use crate::error::Result;
use clap::Args;
use std::path::PathBuf;

/// Measure every option that trades accuracy for time, against the exact reference.
#[derive(Debug, Args)]
#[command(args_override_self = true)]
pub struct AccuracyArgs {
    /// Small images, few repeats and table sizes: well under a minute.
    #[arg(long)]
    pub quick: bool,

    /// The folder for accuracy.md, accuracy.csv and the plots (created if missing, with its parents).
    #[arg(short, long, value_name = "DIR", default_value = "accuracy")]
    pub out: PathBuf,

    /// Worker threads of the "all threads" column, 1 to 256 [default: all cores].
    #[arg(long, value_name = "N", value_parser = super::args::threads)]
    pub threads: Option<usize>,
}

/// Runs the measurement and writes its files.
pub fn run(args: &AccuracyArgs) -> Result<()> {
    check_folder("--out", &args.out)?;
    let settings = if args.quick { Settings::quick() } else { Settings::full() };
    let progress = Progress::open_ended("measurements");
    let report = measure_with_progress(&settings, &|what| progress.step(what));
    drop(progress);
    let report = report?;
    let files: Vec<PendingFile> =
        report_files(&report, &args.out)?.into_iter().map(|(path, bytes)| PendingFile::new(path, bytes)).collect();
    write_all_or_nothing(&files)?;
    for f in &files {
        eprintln!("wrote {}", f.path.display());
    }
    Ok(())
}
