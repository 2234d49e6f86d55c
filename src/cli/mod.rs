//! The command line, thin over the library: parse (clap's derive: [`Cli`], one [`Command`] per subcommand,
//! the main job's [`args::UndistortArgs`] when no subcommand is named), validate into the library's config
//! types, run, and map errors to one line on stderr and exit code 2.

pub mod accuracy;
pub mod args;
pub mod circle_check;
pub mod detect;
pub mod locate;
pub mod output;
pub mod output_plan;
pub mod progress;
pub mod project;
pub mod refine;
pub mod render;
pub mod report;
pub mod sequence;
pub mod shape_args;
pub mod stereo;
pub mod stereo_experiment;
pub mod undistort;

use clap::{CommandFactory, FromArgMatches, Parser, Subcommand};
use std::ffi::OsString;
use std::process::ExitCode;

/// The whole command line as clap sees it (its help, its checks): the subcommands, and the main job's
/// arguments flattened for when none is named. [`parse`] turns its matches into a [`Cli`] (the main job's
/// required arguments are required only without a subcommand, so the two are read apart).
///
/// The main job needs no subcommand word: `drop-undistort PHOTO [--center X,Y --radius R] [options]` (without
/// a circle it uses the best drop `detect` finds). Without
/// --view, --grid or --panorama it writes the forward view and a 3×3 grid into a folder named after the
/// photo (only the forward view when -o names one file).
#[derive(Debug, Parser)]
#[command(
    name = "drop-undistort",
    version,
    about = "See the world through a water drop: invert a drop's refraction and resample upright views of what it sees.",
    long_about = None,
    after_help = AFTER_HELP,
    args_override_self = true,
    args_conflicts_with_subcommands = true,
    propagate_version = true,
    subcommand_negates_reqs = true,
    subcommand_value_name = "COMMAND",
    override_usage = "drop-undistort PHOTO [--center X,Y --radius R] [OPTIONS]\n       drop-undistort <COMMAND> [ARGS]"
)]
struct Definition {
    /// A subcommand; none for the main job.
    #[command(subcommand)]
    command: Option<Command>,

    /// The main job's arguments.
    #[command(flatten)]
    undistort: args::UndistortArgs,
}

/// A parsed command line: a subcommand, or the main job's arguments.
#[derive(Debug)]
pub struct Cli {
    /// The subcommand; `None` for the main job.
    pub command: Option<Command>,
    /// The main job's arguments, when no subcommand is named.
    pub undistort: Option<args::UndistortArgs>,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Measure every option that trades accuracy for time, against the exact reference.
    Accuracy(accuracy::AccuracyArgs),
    /// Render drops in front of an environment from a scene file (forward simulation, ground truth).
    Render(render::RenderArgs),
    /// Project 3D points (camera frame, mm) through a drop into the photo.
    Project(project::ProjectArgs),
    /// Two drops in one photo as a stereo pair: rectified views, disparity, 3D points, mesh and depth.
    Stereo(stereo::StereoArgs),
    /// Stereo experiments on a rendered two-drop scene, one parameter swept at a time.
    StereoExperiment(stereo_experiment::ExperimentArgs),
    /// Refine a rough drop circle to the drop's silhouette; prints `x y r` for --center/--radius.
    Refine(refine::RefineArgs),
    /// Find every drop in a photo; prints `x y r score` per drop, best first.
    Detect(detect::DetectArgs),
}

const AFTER_HELP: &str = "\
Without --view, --grid or --panorama the main job writes the forward view and a 3x3 grid (only the
forward view when -o names one file). -o names a file or a folder; missing parent folders are created, and
removed again if the run fails. Each image written is reported as `wrote FILE (WxH): P% has data (alpha>0),
Q% fully trusted (alpha=1)`.

PHOTO may also be an image sequence: several files, a folder, or a quoted pattern ('frames/*.png'). One map
is built and every frame goes through it; images go to OUT/<image>/<frame stem>.png; frames that fail are
skipped (exit code 3, the others written).

Conventions: OpenCV pixels (x right, y down, the centre of the top-left pixel is 0,0); views in the drop
frame (forward = from the camera through the drop); alpha = validity (0 no data, 1 trusted, fading between).

Each command has its own help: drop-undistort help COMMAND, or drop-undistort COMMAND --help.

Example:
  drop-undistort examples/data/drop.png --center 383.6,207.5 --radius 160.2 --focal-px 3200";

/// Parses `argv` (including the program name).
pub fn parse<I, T>(argv: I) -> Result<Cli, clap::Error>
where
    I: IntoIterator<Item = T>,
    T: Into<OsString> + Clone,
{
    let argv: Vec<OsString> = argv.into_iter().map(Into::into).collect();
    refuse_repeated(&argv)?;
    let mut definition = Definition::command();
    let matches = definition.try_get_matches_from_mut(argv)?;
    if matches.subcommand().is_some() {
        let command = Command::from_arg_matches(&matches).map_err(|e| e.format(&mut definition))?;
        Ok(Cli { command: Some(command), undistort: None })
    } else {
        let undistort = args::UndistortArgs::from_arg_matches(&matches).map_err(|e| e.format(&mut definition))?;
        Ok(Cli { command: None, undistort: Some(undistort) })
    }
}

/// Single-valued flags whose repetition is refused rather than taken last-wins (`args_override_self` lets a
/// later value replace an earlier one, which scripts that append to a base command rely on, but a second
/// `--grid` or `--format` is more likely a mistake than an override).
const GIVEN_ONCE: [&str; 2] = ["--grid", "--format"];

/// An error when a flag of [`GIVEN_ONCE`] appears twice before a `--`, naming it and both values.
fn refuse_repeated(argv: &[OsString]) -> Result<(), clap::Error> {
    let words: Vec<String> = argv.iter().map(|a| a.to_string_lossy().into_owned()).collect();
    let words = &words[..words.iter().position(|w| w == "--").unwrap_or(words.len())];
    for flag in GIVEN_ONCE {
        let values: Vec<&str> = words
            .iter()
            .enumerate()
            .filter_map(|(i, w)| match w.strip_prefix(flag) {
                Some("") => Some(words.get(i + 1).map_or("", String::as_str)),
                Some(v) => v.strip_prefix('='),
                None => None,
            })
            .collect();
        if values.len() > 1 {
            let given = values.iter().map(|v| format!("'{v}'")).collect::<Vec<_>>().join(", then ");
            let times = if values.len() == 2 { "twice".to_owned() } else { format!("{} times", values.len()) };
            let message = format!("the argument '{flag}' was given {times} ({given}): give it once");
            return Err(clap::Error::raw(clap::error::ErrorKind::ArgumentConflict, message));
        }
    }
    Ok(())
}

/// Runs the command line `argv` (including the program name) and returns the process exit code: 0 on
/// success, 2 on bad input or failure (after one line on stderr), 3 when some frames of an image sequence
/// failed and were skipped (the others written), 0 after --help/--version.
pub fn main_with_args<I, T>(argv: I) -> ExitCode
where
    I: IntoIterator<Item = T>,
    T: Into<OsString> + Clone,
{
    match parse(argv) {
        Ok(cli) => finish(run(cli)),
        Err(e) => match error_line(&e) {
            Some(line) => {
                eprintln!("{line}");
                ExitCode::from(2)
            }
            None => {
                let _ = e.print();
                ExitCode::SUCCESS
            }
        },
    }
}

/// Runs a parsed command line; the main job's outcome says whether frames of a sequence were skipped.
fn run(cli: Cli) -> crate::error::Result<undistort::Outcome> {
    let done = |r: crate::error::Result<()>| r.map(|()| undistort::Outcome::default());
    match (cli.command, cli.undistort) {
        (Some(Command::Accuracy(a)), _) => done(with_threads(a.threads, || accuracy::run(&a))),
        (Some(Command::Render(a)), _) => done(with_threads(a.threads, || render::run(&a))),
        (Some(Command::Project(a)), _) => done(project::run(&a)),
        (Some(Command::Stereo(a)), _) => done(with_threads(a.threads, || stereo::run(&a))),
        (Some(Command::StereoExperiment(a)), _) => done(with_threads(a.threads, || stereo_experiment::run(&a))),
        (Some(Command::Refine(a)), _) => done(refine::run(&a)),
        (Some(Command::Detect(a)), _) => done(with_threads(a.threads, || detect::run(&a))),
        (None, Some(a)) => with_threads(a.threads, || undistort::run(&a)),
        (None, None) => Err(crate::error::Error::invalid(
            "PHOTO",
            "none",
            "give a photo (with --center and --radius, or without to detect the drop), or a command (see --help)",
        )),
    }
}

/// Runs `job` on a pool of `threads` workers (all cores when `None`; 0 is refused at parse time).
fn with_threads<T: Send>(
    threads: Option<usize>,
    job: impl FnOnce() -> crate::error::Result<T> + Send,
) -> crate::error::Result<T> {
    match threads {
        Some(n) => rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .map_err(|e| crate::error::Error::invalid("--threads", n, e.to_string()))
            .and_then(|pool| pool.install(job)),
        None => job(),
    }
}

/// The exit code of a run: 0, 2 after one error line, or 3 when frames of a sequence were skipped (the
/// others written).
fn finish(result: crate::error::Result<undistort::Outcome>) -> ExitCode {
    match result {
        Ok(outcome) => ExitCode::from(outcome.exit_code()),
        Err(e) => {
            eprintln!("drop-undistort: error: {e}");
            ExitCode::from(2)
        }
    }
}

/// The one line printed for a clap error (its message up to the usage block, which names the arguments,
/// joined into one line), or `None` for --help and --version, which are printed as they are and exit 0.
#[must_use]
pub fn error_line(e: &clap::Error) -> Option<String> {
    if !e.use_stderr() {
        return None;
    }
    let text = e.to_string();
    let message: Vec<&str> = text
        .lines()
        .take_while(|l| !l.trim().is_empty() && !l.starts_with("Usage:"))
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .collect();
    let message = message.join(" ");
    let message = message.trim_start_matches("error: ");
    Some(format!("drop-undistort: error: {message} (see --help)").replace(['\n', '\r'], " "))
}
