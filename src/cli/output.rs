//! Where the images go: one file or a folder, decided before anything is computed, and written all at once
//! at the end: each file atomically, and on any failure everything this run wrote is removed again.

use crate::error::{Error, Result};
use crate::io::{write_file_atomically, OutputFormat};
use std::path::{Path, PathBuf};

/// One image file to write.
#[derive(Clone, Debug)]
pub struct TargetFile {
    /// Where.
    pub path: PathBuf,
    /// In which format.
    pub format: OutputFormat,
}

/// Encoded bytes waiting to be written.
pub struct PendingFile {
    /// Where.
    pub path: PathBuf,
    /// The whole file.
    pub bytes: Vec<u8>,
}

/// The output files and the folder they go into.
#[derive(Debug)]
pub struct OutputPlan {
    folder: Option<PathBuf>,
    files: Vec<TargetFile>,
}

/// Extensions that name an image file rather than a folder.
const IMAGE_EXTENSIONS: [&str; 4] = ["png", "tif", "tiff", "exr"];
/// Image extensions that cannot be written.
const UNWRITABLE_EXTENSIONS: [&str; 7] = ["jpg", "jpeg", "bmp", "gif", "webp", "hdr", "pfm"];

impl OutputPlan {
    /// Plans the outputs named `names` (without extensions) for `--out` = `out` and the input `photo`.
    pub fn new(out: Option<&Path>, photo: &Path, names: &[String], default_format: OutputFormat) -> Result<Self> {
        let ext = out.and_then(|p| p.extension()).map(|e| e.to_string_lossy().to_ascii_lowercase());
        let (folder, files) = match (out, ext.as_deref()) {
            (Some(path), Some(_)) if names_an_image_file(path) => {
                if names.len() != 1 {
                    return Err(Error::invalid(
                        "--out",
                        path.display(),
                        format!("names one file but {} images are asked for; give a folder", names.len()),
                    ));
                }
                let format = OutputFormat::from_path(path)
                    .map_err(|_| Error::invalid("--out", path.display(), "unsupported extension"))?;
                (None, vec![TargetFile { path: path.to_path_buf(), format }])
            }
            (Some(path), Some(e)) if UNWRITABLE_EXTENSIONS.contains(&e) => {
                return Err(Error::invalid(
                    "--out",
                    path.display(),
                    "cannot write this format; use .png, .tif or .exr",
                ));
            }
            (folder, _) => {
                let folder = folder.map_or_else(|| default_folder(photo), Path::to_path_buf);
                if folder.exists() && !folder.is_dir() {
                    return Err(Error::invalid("--out", folder.display(), "exists and is not a folder"));
                }
                // The nearest existing ancestor must be a folder, or the folder cannot be created.
                if let Some(blocker) = folder.ancestors().skip(1).find(|a| a.exists() && !a.is_dir()) {
                    return Err(Error::invalid(
                        "--out",
                        folder.display(),
                        format!("cannot create folder: '{}' is not a folder", blocker.display()),
                    ));
                }
                let ext = match default_format {
                    OutputFormat::Png => "png",
                    OutputFormat::Tiff => "tif",
                    OutputFormat::Exr => "exr",
                };
                let files = names
                    .iter()
                    .map(|n| TargetFile { path: folder.join(format!("{n}.{ext}")), format: default_format })
                    .collect();
                (Some(folder), files)
            }
        };
        for f in &files {
            if same_file(&f.path, photo) {
                return Err(Error::invalid("--out", f.path.display(), "would overwrite the input photo"));
            }
        }
        Ok(Self { folder, files })
    }

    /// Checks that the JSON report at `json` would overwrite neither the photo nor one of the images.
    pub fn check_report_path(&self, json: &Path, photo: &Path) -> Result<()> {
        if same_file(json, photo) {
            return Err(Error::invalid("--json", json.display(), "would overwrite the input photo"));
        }
        if self.files.iter().any(|f| f.path == json || same_path(&f.path, json)) {
            return Err(Error::invalid("--json", json.display(), "is also an image output"));
        }
        Ok(())
    }

    /// The files, in the order the images were asked for.
    #[must_use]
    pub fn files(&self) -> &[TargetFile] {
        &self.files
    }

    /// Creates the folder if needed and writes every file; on failure removes whatever it wrote (and the
    /// folder if it made it) and returns the error.
    pub fn write_all(&self, pending: Vec<PendingFile>) -> Result<Written> {
        let mut written = Written { files: Vec::new(), created_dir: None, keep: false };
        if let Some(folder) = &self.folder {
            if !folder.is_dir() {
                std::fs::create_dir_all(folder)
                    .map_err(|e| Error::invalid("--out", folder.display(), format!("cannot create folder: {e}")))?;
                written.created_dir = Some(folder.clone());
            }
        } else if let Some(parent) = self.files[0].path.parent().filter(|p| !p.as_os_str().is_empty()) {
            if !parent.is_dir() {
                return Err(Error::invalid("--out", self.files[0].path.display(), "its folder does not exist"));
            }
        }
        for file in pending {
            write_file_atomically(&file.path, &file.bytes)?;
            written.files.push(file.path);
        }
        Ok(written)
    }
}

/// Files written by this run: removed again on drop unless [`Written::keep`] was called.
pub struct Written {
    files: Vec<PathBuf>,
    created_dir: Option<PathBuf>,
    keep: bool,
}

impl Written {
    /// Keeps the files.
    pub fn keep(mut self) {
        self.keep = true;
    }

    /// Removes the files (and the folder this run created).
    pub fn roll_back(&mut self) {
        for f in self.files.drain(..) {
            let _ = std::fs::remove_file(f);
        }
        if let Some(dir) = self.created_dir.take() {
            let _ = std::fs::remove_dir(dir);
        }
    }
}

impl Drop for Written {
    fn drop(&mut self) {
        if !self.keep {
            self.roll_back();
        }
    }
}

/// Writes a new file (the JSON report) atomically; its folder must exist.
pub fn write_new_file(path: &Path, bytes: &[u8]) -> Result<()> {
    if let Some(parent) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
        if !parent.is_dir() {
            return Err(Error::invalid("--json", path.display(), "its folder does not exist"));
        }
    }
    write_file_atomically(path, bytes)
}

/// Whether `--out` = `path` names one image file (by its extension) rather than a folder.
#[must_use]
pub fn names_an_image_file(path: &Path) -> bool {
    path.extension().is_some_and(|e| IMAGE_EXTENSIONS.contains(&e.to_string_lossy().to_ascii_lowercase().as_str()))
}

/// `<photo stem>-undistort` in the current folder.
fn default_folder(photo: &Path) -> PathBuf {
    let stem = photo.file_stem().map_or_else(|| "photo".into(), |s| s.to_string_lossy().into_owned());
    PathBuf::from(format!("{stem}-undistort"))
}

/// Whether two paths, existing or not, name the same place (compared through their canonical folders).
fn same_path(a: &Path, b: &Path) -> bool {
    let canonical = |p: &Path| -> Option<PathBuf> {
        let dir = p.parent().map(|d| if d.as_os_str().is_empty() { Path::new(".") } else { d })?;
        Some(dir.canonicalize().ok()?.join(p.file_name()?))
    };
    matches!((canonical(a), canonical(b)), (Some(x), Some(y)) if x == y)
}

/// Whether two paths name the same file (the second must exist for a positive answer).
fn same_file(a: &Path, b: &Path) -> bool {
    let Ok(b) = b.canonicalize() else { return false };
    if let Ok(a) = a.canonicalize() {
        return a == b;
    }
    // `a` does not exist yet: compare its canonical folder and name.
    match (a.parent().map(|p| if p.as_os_str().is_empty() { Path::new(".") } else { p }), a.file_name()) {
        (Some(dir), Some(name)) => dir.canonicalize().map(|d| d.join(name) == b).unwrap_or(false),
        _ => false,
    }
}
