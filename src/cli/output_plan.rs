//! Where the main job's images go: one file or a folder, decided (and checked) before anything is computed.
//! The writing itself is [`super::output`]'s.

use super::output::{check_folder, check_parents, same_path};
use crate::error::{Error, Result};
use crate::io::{BitDepth, OutputFormat};
use std::path::{Path, PathBuf};

/// One image file to write.
#[derive(Clone, Debug)]
pub struct TargetFile {
    /// Where.
    pub path: PathBuf,
    /// In which format.
    pub format: OutputFormat,
}

/// The output files, in the order the images were asked for, and their bit depth.
#[derive(Debug)]
pub struct OutputPlan {
    files: Vec<TargetFile>,
    depth: BitDepth,
}

/// Extensions that name an image file rather than a folder.
const IMAGE_EXTENSIONS: [&str; 4] = ["png", "tif", "tiff", "exr"];
/// Image extensions that cannot be written.
const UNWRITABLE_EXTENSIONS: [&str; 7] = ["jpg", "jpeg", "bmp", "gif", "webp", "hdr", "pfm"];

impl OutputPlan {
    /// Plans the outputs named `names` (without extensions) for `--out` = `out` and the input `photo`:
    /// one file when `out` has an image extension (then exactly one image must be asked for), else files
    /// in the folder `out` (default: `<photo stem>-undistort`) in `default_format`. Missing folders are
    /// created when writing; here it is only checked that they can be.
    pub fn new(
        out: Option<&Path>,
        photo: &Path,
        names: &[String],
        default_format: OutputFormat,
        depth: BitDepth,
    ) -> Result<Self> {
        let files = match out {
            Some(path) if names_an_image_file(path) => vec![single_file(path, names.len())?],
            Some(path) if has_unwritable_extension(path) => {
                return Err(Error::invalid(
                    "--out",
                    path.display(),
                    "cannot write this format; use .png, .tif or .exr",
                ));
            }
            folder => {
                let folder = folder.map_or_else(|| default_folder(photo), Path::to_path_buf);
                check_folder("--out", &folder)?;
                let ext = default_format.extension();
                names
                    .iter()
                    .map(|n| TargetFile { path: folder.join(format!("{n}.{ext}")), format: default_format })
                    .collect()
            }
        };
        for f in &files {
            if photo.exists() && same_path(&f.path, photo) {
                return Err(Error::invalid("--out", f.path.display(), "would overwrite the input photo"));
            }
        }
        Ok(Self { files, depth })
    }

    /// Checks that the JSON report at `json` would overwrite neither the photo nor one of the images, and
    /// that its folder can be created.
    pub fn check_report_path(&self, json: &Path, photo: &Path) -> Result<()> {
        if photo.exists() && same_path(json, photo) {
            return Err(Error::invalid("--json", json.display(), "would overwrite the input photo"));
        }
        if self.files.iter().any(|f| same_path(&f.path, json)) {
            return Err(Error::invalid("--json", json.display(), "is also an image output"));
        }
        check_parents("--json", json)
    }

    /// The files, in the order the images were asked for.
    #[must_use]
    pub fn files(&self) -> &[TargetFile] {
        &self.files
    }

    /// Bits per channel of integer formats (16 for 16-bit photos, else 8).
    #[must_use]
    pub fn depth(&self) -> BitDepth {
        self.depth
    }
}

/// `--out` naming one image file, for `count` images.
fn single_file(path: &Path, count: usize) -> Result<TargetFile> {
    if count != 1 {
        return Err(Error::invalid(
            "--out",
            path.display(),
            format!("names one file but {count} images are asked for; give a folder"),
        ));
    }
    check_parents("--out", path)?;
    let format =
        OutputFormat::from_path(path).map_err(|_| Error::invalid("--out", path.display(), "unsupported extension"))?;
    Ok(TargetFile { path: path.to_path_buf(), format })
}

/// Whether `--out` = `path` names one image file (by its extension) rather than a folder.
#[must_use]
pub fn names_an_image_file(path: &Path) -> bool {
    extension(path).is_some_and(|e| IMAGE_EXTENSIONS.contains(&e.as_str()))
}

fn has_unwritable_extension(path: &Path) -> bool {
    extension(path).is_some_and(|e| UNWRITABLE_EXTENSIONS.contains(&e.as_str()))
}

fn extension(path: &Path) -> Option<String> {
    path.extension().map(|e| e.to_string_lossy().to_ascii_lowercase())
}

/// `<photo stem>-undistort` in the current folder.
fn default_folder(photo: &Path) -> PathBuf {
    let stem = photo.file_stem().map_or_else(|| "photo".into(), |s| s.to_string_lossy().into_owned());
    PathBuf::from(format!("{stem}-undistort"))
}
