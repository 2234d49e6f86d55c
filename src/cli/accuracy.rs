//! `drop-undistort accuracy [--quick] [-o DIR]`: what accuracy costs in time, measured on this machine
//! (the library's [`crate::accuracy`]); writes accuracy.md, accuracy.csv and the Pareto plots into DIR.

use crate::accuracy::{measure, write_report, Settings};
use crate::error::Result;
use clap::Parser;
use std::path::PathBuf;

/// Measure every option that trades accuracy for time, against the exact reference.
#[derive(Debug, Parser)]
#[command(name = "drop-undistort accuracy", version, args_override_self = true)]
pub struct AccuracyArgs {
    /// Small images, few repeats and table sizes: well under a minute.
    #[arg(long)]
    pub quick: bool,

    /// The folder for accuracy.md, accuracy.csv and the plots.
    #[arg(short, long, value_name = "DIR", default_value = "accuracy")]
    pub out: PathBuf,

    /// Worker threads of the "all threads" column [default: all cores].
    #[arg(long, value_name = "N")]
    pub threads: Option<usize>,
}

/// Runs the measurement and writes its files.
pub fn run(args: &AccuracyArgs) -> Result<()> {
    let settings = if args.quick { Settings::quick() } else { Settings::full() };
    let report = measure(&settings)?;
    for path in write_report(&report, &args.out)? {
        eprintln!("wrote {}", path.display());
    }
    Ok(())
}
