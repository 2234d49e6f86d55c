//! The command line, thin over the library: parse, validate into the library's config types, run, and map
//! errors to one line on stderr and a non-zero exit.

pub mod args;
pub mod output;
pub mod report;
pub mod undistort;

use clap::Parser;
use std::ffi::OsString;
use std::process::ExitCode;

/// Runs the command line `argv` (including the program name) and returns the process exit code: 0 on
/// success, 2 on bad input or failure (after one line on stderr), clap's own codes for --help/--version.
pub fn main_with_args<I, T>(argv: I) -> ExitCode
where
    I: IntoIterator<Item = T>,
    T: Into<OsString> + Clone,
{
    let args = match args::UndistortArgs::try_parse_from(argv) {
        Ok(a) => a,
        Err(e) if !e.use_stderr() => {
            // --help and --version.
            let _ = e.print();
            return ExitCode::SUCCESS;
        }
        Err(e) => {
            // clap's message up to its usage block, on one line: it names the arguments.
            let text = e.to_string();
            let message: Vec<&str> =
                text.lines().take_while(|l| !l.trim().is_empty() && !l.starts_with("Usage:")).map(str::trim).collect();
            let message = message.join(" ");
            eprintln!("drop-undistort: error: {} (see --help)", message.trim_start_matches("error: "));
            return ExitCode::from(2);
        }
    };
    let result = match args.threads {
        Some(n) => rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .map_err(|e| crate::error::Error::invalid("--threads", n, e.to_string()))
            .and_then(|pool| pool.install(|| undistort::run(&args))),
        None => undistort::run(&args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("drop-undistort: error: {e}");
            ExitCode::from(2)
        }
    }
}
