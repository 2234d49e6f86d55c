//! The `drop-undistort` binary: everything is in the library's `cli` module.

fn main() -> std::process::ExitCode {
    drop_undistort::cli::main_with_args(std::env::args_os())
}
