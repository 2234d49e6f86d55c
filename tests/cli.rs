//! The command line, run as a user runs it: the real binary on the bundled sample and on files made here.

use assert_cmd::Command;
use drop_undistort::image_buf::LinearImage;
use drop_undistort::io::{decode_image, encode_image, BitDepth};
use std::path::{Path, PathBuf};
use tempfile::TempDir;

/// The sample's circle and camera (examples/data/drop.json).
const CENTER: &str = "--center=331.36,-": "";
