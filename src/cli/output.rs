//! The one output layer of every command: files are encoded in memory first, then written all or nothing.
//!
//! The `-o` rule, the same for a file and a folder: missing parent folders are created, and removed again if
//! the run fails (only those this run created). Each file is written atomically (a temporary in its folder,
//! then a rename), and when any write fails every file this run wrote is removed again, so a failed run
//! leaves the disk as it found it (except files it replaced, which cannot be brought back). The files are
//! flushed to disk once, when the writer commits ([`Writer::commit`]: one `syncfs` on Linux), or, for the
//! frames of a sequence, once at the end of the run ([`Writer::keep`], then [`crate::io::sync_files`]).
//!
//! Images are encoded with [`EncodedImage::encode`], which also measures the coverage a user sees in the file:
//! the share of pixels whose written alpha is above 0 and the share whose written alpha is 1. PNGs are
//! compressed at [`Compression::Fast`] unless a command passes its `--compression` to
//! [`EncodedImage::encode_with`].

use crate::error::{Error, Result};
use crate::image_buf::LinearImage;
use crate::io::{
    encode_image_counted, sync_files, write_file_atomically_deferred, AlphaCounts, BitDepth, Compression, OutputFormat,
};
use serde::Serialize;
use std::path::{Component, Path, PathBuf};

/// One file to write: where, and its whole content.
#[derive(Clone, Debug)]
pub struct PendingFile {
    /// Where.
    pub path: PathBuf,
    /// The whole file.
    pub bytes: Vec<u8>,
}

impl PendingFile {
    /// A file with `bytes` at `path`.
    pub fn new(path: impl Into<PathBuf>, bytes: impl Into<Vec<u8>>) -> Self {
        Self { path: path.into(), bytes: bytes.into() }
    }

    /// A JSON file holding `value`, pretty-printed, with a final newline.
    pub fn json(path: impl Into<PathBuf>, value: &impl Serialize) -> Result<Self> {
        let path = path.into();
        let text = serde_json::to_string_pretty(value)
            .map_err(|e| Error::ImageWrite { path: path.clone(), reason: e.to_string() })?;
        Ok(Self { path, bytes: (text + "\n").into_bytes() })
    }
}

/// What a user sees in an image's alpha, measured on the values the file holds (after quantisation).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Coverage {
    /// Share of the pixels with any data: written alpha > 0.
    pub has_data: f64,
    /// Share of the pixels fully trusted: written alpha = 1 (255 in an 8-bit file).
    pub fully_trusted: f64,
}

impl Coverage {
    /// The coverage the encoder counted.
    #[must_use]
    pub fn from_counts(counts: AlphaCounts) -> Self {
        let n = counts.total.max(1) as f64;
        Self { has_data: counts.nonzero as f64 / n, fully_trusted: counts.full as f64 / n }
    }

    /// `97.3% has data (alpha>0), 69.3% fully trusted (alpha=1)`.
    #[must_use]
    pub fn describe(&self) -> String {
        format!(
            "{:.1}% has data (alpha>0), {:.1}% fully trusted (alpha=1)",
            100.0 * self.has_data,
            100.0 * self.fully_trusted
        )
    }
}

/// An image encoded in memory, with its size and the coverage of the alpha it holds.
#[derive(Clone, Debug)]
pub struct EncodedImage {
    /// The file to write.
    pub file: PendingFile,
    /// Width, pixels.
    pub width: u32,
    /// Height, pixels.
    pub height: u32,
    /// What the written alpha shows.
    pub coverage: Coverage,
}

impl EncodedImage {
    /// Encodes `image` for `path` in `format` at `depth`, PNGs at the fast default level.
    pub fn encode(
        image: &LinearImage,
        path: impl Into<PathBuf>,
        format: OutputFormat,
        depth: BitDepth,
    ) -> Result<Self> {
        Self::encode_with(image, path, format, depth, Compression::default())
    }

    /// Encodes `image` for `path` in `format` at `depth`, PNGs at `compression` (`--compression`).
    pub fn encode_with(
        image: &LinearImage,
        path: impl Into<PathBuf>,
        format: OutputFormat,
        depth: BitDepth,
        compression: Compression,
    ) -> Result<Self> {
        let (bytes, counts) = encode_image_counted(image, format, depth, compression)?;
        Ok(Self {
            file: PendingFile { path: path.into(), bytes },
            width: image.width,
            height: image.height,
            coverage: Coverage::from_counts(counts),
        })
    }

    /// `wrote PATH (WxH): 97.3% has data (alpha>0), 69.3% fully trusted (alpha=1)`.
    #[must_use]
    pub fn wrote_line(&self) -> String {
        format!("wrote {} ({}x{}): {}", self.file.path.display(), self.width, self.height, self.coverage.describe())
    }
}

/// Files and folders written by this run: removed again when dropped unless [`Writer::commit`] was called,
/// and at once when a write fails.
#[derive(Debug, Default)]
pub struct Writer {
    files: Vec<PathBuf>,
    created_dirs: Vec<PathBuf>,
    committed: bool,
}

impl Writer {
    /// A writer that has written nothing yet.
    #[must_use]
    pub fn new() -> Self {
        Self::default()
    }

    /// Writes `file` atomically (not yet flushed to disk), creating its missing parent folders; on failure
    /// removes everything this run wrote (and the folders it created) and returns the error.
    pub fn write(&mut self, file: &PendingFile) -> Result<()> {
        let result =
            self.create_parents(&file.path).and_then(|()| write_file_atomically_deferred(&file.path, &file.bytes));
        match result {
            Ok(()) => {
                self.files.push(file.path.clone());
                Ok(())
            }
            Err(e) => {
                self.roll_back();
                Err(e)
            }
        }
    }

    /// Writes every file in order, all or nothing.
    pub fn write_all<'a>(&mut self, files: impl IntoIterator<Item = &'a PendingFile>) -> Result<()> {
        files.into_iter().try_for_each(|f| self.write(f))
    }

    /// The files written so far, in order.
    #[must_use]
    pub fn written(&self) -> &[PathBuf] {
        &self.files
    }

    /// Flushes everything written to disk (one `syncfs` per file system on Linux) and keeps it; if the flush
    /// fails, removes it all again and returns the error.
    pub fn commit(mut self) -> Result<()> {
        if let Err(e) = sync_files(&self.files) {
            self.roll_back();
            return Err(e);
        }
        self.committed = true;
        Ok(())
    }

    /// Keeps everything written without flushing it, returning the files for one [`crate::io::sync_files`]
    /// later (the frames of a sequence, flushed together at the end of the run).
    #[must_use]
    pub fn keep(mut self) -> Vec<PathBuf> {
        self.committed = true;
        std::mem::take(&mut self.files)
    }

    /// Removes the files written and then the folders created (deepest first).
    pub fn roll_back(&mut self) {
        for f in self.files.drain(..).rev() {
            let _ = std::fs::remove_file(f);
        }
        for d in self.created_dirs.drain(..).rev() {
            let _ = std::fs::remove_dir(d);
        }
    }

    /// Creates the folders above `path` that do not exist, outermost first, remembering each.
    fn create_parents(&mut self, path: &Path) -> Result<()> {
        let Some(parent) = path.parent().filter(|p| !p.as_os_str().is_empty()) else { return Ok(()) };
        let mut missing: Vec<&Path> =
            parent.ancestors().take_while(|a| !a.as_os_str().is_empty() && !a.exists()).collect();
        missing.reverse();
        for dir in missing {
            match std::fs::create_dir(dir) {
                Ok(()) => self.created_dirs.push(dir.to_path_buf()),
                // Another writer (a frame of the same sequence, in parallel) made it first: it is not ours to
                // remove, and a roll-back of theirs leaves it while it holds our files.
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists && dir.is_dir() => {}
                Err(e) => {
                    return Err(Error::ImageWrite {
                        path: path.to_path_buf(),
                        reason: format!("cannot create folder '{}': {e}", dir.display()),
                    })
                }
            }
        }
        Ok(())
    }
}

impl Drop for Writer {
    fn drop(&mut self) {
        if !self.committed {
            self.roll_back();
        }
    }
}

/// Writes every file, all or nothing, and keeps them.
pub fn write_all_or_nothing(files: &[PendingFile]) -> Result<()> {
    let mut writer = Writer::new();
    writer.write_all(files)?;
    writer.commit()
}

/// Checks, before anything is computed, the output files `outputs` (each with the flag that names it) of a
/// command that reads `photo`: none is the photo, no two are the same file, and each one's folders can be made.
pub fn check_outputs(photo: &Path, outputs: &[(&str, &Path)]) -> Result<()> {
    for (i, (flag, path)) in outputs.iter().enumerate() {
        if photo.exists() && same_path(path, photo) {
            return Err(Error::invalid(*flag, path.display(), "would overwrite the input photo"));
        }
        if let Some((other, _)) = outputs[..i].iter().find(|(_, p)| same_path(p, path)) {
            return Err(Error::invalid(*flag, path.display(), format!("is also the {other} output")));
        }
        check_file(flag, path)?;
    }
    Ok(())
}

/// Checks, before anything is computed, that a file can be written at `path`: it is not an existing folder
/// and the folders above it exist or can be created. `flag` names the option.
pub fn check_file(flag: &str, path: &Path) -> Result<()> {
    if path.is_dir() {
        return Err(Error::invalid(flag, path.display(), "is a folder (this output is a file)"));
    }
    check_parents(flag, path)
}

/// Checks, before anything is computed, that `path` can be a folder or have one created for it: it is not an
/// existing file, and the nearest existing folder above it is a folder. `flag` names the option.
pub fn check_folder(flag: &str, path: &Path) -> Result<()> {
    if path.exists() && !path.is_dir() {
        return Err(Error::invalid(flag, path.display(), "exists and is not a folder"));
    }
    check_parents(flag, path)
}

/// Checks, before anything is computed, that the folders above `path` exist or can be created (none of them
/// is a file). `flag` names the option.
pub fn check_parents(flag: &str, path: &Path) -> Result<()> {
    match path.ancestors().skip(1).find(|a| a.exists() && !a.is_dir()) {
        Some(blocker) => Err(Error::invalid(
            flag,
            path.display(),
            format!("cannot create folder: '{}' is not a folder", blocker.display()),
        )),
        None => Ok(()),
    }
}

/// Whether two paths, existing or not, name the same place: each resolved through its deepest existing
/// ancestor ([`resolved`]), so `missing/../photo.png` is `photo.png`.
#[must_use]
pub fn same_path(a: &Path, b: &Path) -> bool {
    a == b || matches!((resolved(a), resolved(b)), (Some(x), Some(y)) if x == y)
}

/// The place `path` names, existing or not: its deepest existing ancestor made canonical (symbolic links
/// followed), then the missing rest resolved as the folders the writer would create (`..` leaves a folder,
/// `.` stays). `None` only when no ancestor can be resolved (no current folder).
fn resolved(path: &Path) -> Option<PathBuf> {
    let absolute = if path.is_absolute() { path.to_path_buf() } else { std::env::current_dir().ok()?.join(path) };
    let (existing, mut place) = absolute.ancestors().find_map(|a| Some((a, a.canonicalize().ok()?)))?;
    for part in absolute.strip_prefix(existing).ok()?.components() {
        match part {
            Component::ParentDir => {
                place.pop();
            }
            Component::Normal(name) => place.push(name),
            _ => {}
        }
    }
    Some(place)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn listing(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> = walk(dir).iter().map(|p| p.strip_prefix(dir).unwrap().display().to_string()).collect();
        v.sort();
        v
    }

    fn walk(dir: &Path) -> Vec<PathBuf> {
        let mut out = Vec::new();
        for e in std::fs::read_dir(dir).unwrap() {
            let p = e.unwrap().path();
            out.push(p.clone());
            if p.is_dir() {
                out.extend(walk(&p));
            }
        }
        out
    }

    #[test]
    fn a_failed_write_removes_the_files_and_folders_this_run_wrote_and_nothing_else() {
        let dir = tempfile::TempDir::new().unwrap();
        let root = dir.path();
        std::fs::write(root.join("keep.txt"), b"old").unwrap();
        std::fs::create_dir(root.join("existing")).unwrap();
        std::fs::write(root.join("blocker"), b"a file").unwrap();
        let files = [
            PendingFile::new(root.join("a.png"), b"1".to_vec()),
            PendingFile::new(root.join("existing/b.json"), b"2".to_vec()),
            PendingFile::new(root.join("new/deeper/c.exr"), b"3".to_vec()),
            // Its parent is a file: this write fails.
            PendingFile::new(root.join("blocker/d.png"), b"4".to_vec()),
            PendingFile::new(root.join("e.png"), b"5".to_vec()),
        ];
        let before = listing(root);
        let err = write_all_or_nothing(&files).unwrap_err().to_string();
        assert!(err.contains("blocker"), "{err}");
        assert_eq!(listing(root), before, "the run's files and folders are gone, the others untouched");
        assert_eq!(std::fs::read(root.join("keep.txt")).unwrap(), b"old");
    }

    #[test]
    fn writers_in_parallel_share_the_folders_they_create() {
        // Frames of a sequence write into the same new folders at once; each must succeed, whoever makes a
        // folder first (run many rounds: the race is between `exists` and `create_dir`).
        use rayon::prelude::*;
        for round in 0..20 {
            let dir = tempfile::TempDir::new().unwrap();
            let root = dir.path().join(format!("r{round}"));
            let results: Vec<Result<()>> = (0..8)
                .into_par_iter()
                .map(|i| write_all_or_nothing(&[PendingFile::new(root.join(format!("v/f{i}.png")), vec![i as u8])]))
                .collect();
            assert!(results.iter().all(Result::is_ok), "round {round}: {:?}", results);
            assert_eq!(std::fs::read_dir(root.join("v")).unwrap().count(), 8);
        }
    }

    #[test]
    fn paths_through_missing_folders_and_dot_dot_name_the_file_they_reach() {
        let dir = tempfile::TempDir::new().unwrap();
        let photo = dir.path().join("photo.png");
        std::fs::write(&photo, b"x").unwrap();
        std::fs::create_dir(dir.path().join("sub")).unwrap();
        for alias in ["missing/../photo.png", "a/b/../../photo.png", "sub/../photo.png", "./missing/./../photo.png"] {
            assert!(same_path(&dir.path().join(alias), &photo), "{alias}");
            assert!(check_outputs(&photo, &[("--out", &dir.path().join(alias))]).is_err(), "{alias}");
        }
        for other in ["missing/photo.png", "sub/photo.png", "missing/../../photo.png", "photo.png/.."] {
            assert!(!same_path(&dir.path().join(other), &photo), "{other}");
        }
        let err = check_file("--json", dir.path().join("sub").as_path()).unwrap_err().to_string();
        assert!(err.contains("--json") && err.contains("is a folder"), "{err}");
    }

    #[test]
    fn missing_parent_folders_are_created_for_files_and_kept_on_success() {
        let dir = tempfile::TempDir::new().unwrap();
        let file = dir.path().join("a/b/c/v.png");
        write_all_or_nothing(&[PendingFile::new(&file, b"x".to_vec())]).unwrap();
        assert_eq!(std::fs::read(&file).unwrap(), b"x");
    }

    #[test]
    fn a_writer_dropped_without_commit_rolls_back() {
        let dir = tempfile::TempDir::new().unwrap();
        {
            let mut w = Writer::new();
            w.write(&PendingFile::new(dir.path().join("x/y.txt"), b"y".to_vec())).unwrap();
            assert_eq!(w.written().len(), 1);
        }
        assert!(std::fs::read_dir(dir.path()).unwrap().next().is_none());
    }

    #[test]
    fn coverage_counts_the_quantised_alpha() {
        let mut image = LinearImage::filled(4, 1, [0.5; 4]);
        image.pixels[0][3] = 0.0;
        image.pixels[1][3] = 0.001; // 8-bit code 0: no data in a PNG
        image.pixels[2][3] = 0.999; // 8-bit code 255: trusted in a PNG
        image.pixels[3][3] = 1.0;
        let coverage = |format| EncodedImage::encode(&image, "x", format, BitDepth::Eight).unwrap().coverage;
        let png = coverage(OutputFormat::Png);
        assert_eq!((png.has_data, png.fully_trusted), (0.5, 0.5));
        let exr = coverage(OutputFormat::Exr);
        assert_eq!((exr.has_data, exr.fully_trusted), (0.75, 0.25));
        assert_eq!(png.describe(), "50.0% has data (alpha>0), 50.0% fully trusted (alpha=1)");
    }
}
