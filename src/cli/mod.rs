//! The command line, thin over the library: parse, validate into the library's config types, run, and map
//! errors to one line on stderr and a non-zero exit.

pub mod accuracy;
pub mod args;
pub mod output;
pub mod project;
pub mod render;
pub mod report;
pub mod stereo;
pub mod stereo_experiment;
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
    let argv: Vec<OsString> = argv.into_iter().map(Into::into).collect();
    let sub = argv.get(1).and_then(|a| a.to_str()).map(str::to_owned);
    let rest = |name: &str| std::iter::once(OsString::from(format!("drop-undistort {name}"))).chain(argv[2..].to_vec());
    match sub.as_deref() {
        Some("accuracy") => {
            return match accuracy::AccuracyArgs::try_parse_from(rest("accuracy")) {
                Ok(a) => finish(with_threads(a.threads, || accuracy::run(&a))),
                Err(e) => clap_error(&e),
            };
        }
        Some("render") => {
            return match render::RenderArgs::try_parse_from(rest("render")) {
                Ok(a) => finish(with_threads(a.threads, || render::run(&a))),
                Err(e) => clap_error(&e),
            };
        }
        Some("project") => {
            return match project::ProjectArgs::try_parse_from(rest("project")) {
                Ok(a) => finish(project::run(&a)),
                Err(e) => clap_error(&e),
            };
        }
        Some("stereo") => {
            return match stereo::StereoArgs::try_parse_from(rest("stereo")) {
                Ok(a) => finish(with_threads(a.threads, || stereo::run(&a))),
                Err(e) => clap_error(&e),
            };
        }
        Some("stereo-experiment") => {
            return match stereo_experiment::ExperimentArgs::try_parse_from(rest("stereo-experiment")) {
                Ok(a) => finish(with_threads(a.threads, || stereo_experiment::run(&a))),
                Err(e) => clap_error(&e),
            };
        }
        _ => {}
    }
    match args::UndistortArgs::try_parse_from(argv) {
        Ok(a) => finish(with_threads(a.threads, || undistort::run(&a))),
        Err(e) => clap_error(&e),
    }
}

/// Runs `job` on a pool of `threads` workers (all cores when `None`).
fn with_threads(
    threads: Option<usize>,
    job: impl FnOnce() -> crate::error::Result<()> + Send,
) -> crate::error::Result<()> {
    match threads {
        Some(0) => Err(crate::error::Error::invalid("--threads", 0, "must be at least 1")),
        Some(n) => rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .map_err(|e| crate::error::Error::invalid("--threads", n, e.to_string()))
            .and_then(|pool| pool.install(job)),
        None => job(),
    }
}

/// The exit code of a run: 0, or 2 after one error line.
fn finish(result: crate::error::Result<()>) -> ExitCode {
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("drop-undistort: error: {e}");
            ExitCode::from(2)
        }
    }
}

/// clap's outcome for bad arguments (one line: its message up to the usage block, which names the
/// arguments), or for --help and --version (printed, exit 0).
fn clap_error(e: &clap::Error) -> ExitCode {
    if !e.use_stderr() {
        let _ = e.print();
        return ExitCode::SUCCESS;
    }
    let text = e.to_string();
    let message: Vec<&str> =
        text.lines().take_while(|l| !l.trim().is_empty() && !l.starts_with("Usage:")).map(str::trim).collect();
    eprintln!("drop-undistort: error: {} (see --help)", message.join(" ").trim_start_matches("error: "));
    ExitCode::from(2)
}
