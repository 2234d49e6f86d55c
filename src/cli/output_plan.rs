//! Where the main job's images go: one file or a folder, decided (and checked) before anything is rendered or written.
//! The writing itself is [`super::output`]'s.
//!
//! An image sequence's rule ([`SequencePlan`]): `OUT/<image name>/<frame stem>.<ext>`, e.g.
//! `frames-undistort/view_yaw0_pitch0/frame_0001.png`, so that each folder is itself a frame sequence (what a
//! video tool reads back); OUT defaults to `<name of the first frame's folder>-undistort`.

use super::output::{check_file, check_folder, same_path};
use crate::error::{Error, Result};
use crate::io::{BitDepth, OutputFormat};
use std::collections::{HashMap, HashSet};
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
        check_distinct(names)?;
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
            check_file("--out", &f.path)?;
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
        if json.is_dir() || self.files.iter().any(|f| f.path.parent().is_some_and(|p| same_path(p, json))) {
            return Err(Error::invalid("--json", json.display(), "is a folder (the report is a file)"));
        }
        check_file("--json", json)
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

/// Refuses two images of the same name (a view asked twice, or two views the same to the 0.01° their names
/// keep, a panorama twice): the second would overwrite the first.
fn check_distinct(names: &[String]) -> Result<()> {
    let mut seen = HashSet::new();
    match names.iter().find(|n| !seen.insert(n.as_str())) {
        Some(name) => {
            let flag = ["view", "panorama", "grid"].into_iter().find(|k| name.starts_with(k)).unwrap_or("view");
            Err(Error::invalid(
                format!("--{flag}"),
                name,
                "asks for the same image twice (images are named to 0.01°), so one would overwrite the other; give it once",
            ))
        }
        None => Ok(()),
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
    check_file("--out", path)?;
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

/// Where every frame's images go: `root/<image name>/<frame stem>.<ext>`.
#[derive(Debug)]
pub struct SequencePlan {
    root: PathBuf,
    names: Vec<String>,
    format: OutputFormat,
    depth: BitDepth,
}

impl SequencePlan {
    /// Plans the images `names` of every frame in `frames` under `--out` = `out` (a folder; default
    /// `<first frame's folder name>-undistort`). Refuses, before the maps are built, an `out` that names an
    /// image file, two frames with the same file stem (their images would collide), and any image that would
    /// overwrite a frame.
    pub fn new(
        out: Option<&Path>,
        frames: &[PathBuf],
        names: &[String],
        format: OutputFormat,
        depth: BitDepth,
    ) -> Result<Self> {
        check_distinct(names)?;
        if let Some(path) = out.filter(|p| names_an_image_file(p) || has_unwritable_extension(p)) {
            return Err(Error::invalid(
                "--out",
                path.display(),
                format!("names one file but {} frames are given; give a folder", frames.len()),
            ));
        }
        let root = out.map_or_else(|| sequence_folder(frames), Path::to_path_buf);
        check_folder("--out", &root)?;
        let plan = Self { root, names: names.to_vec(), format, depth };
        let mut stems: HashMap<String, &Path> = HashMap::new();
        for frame in frames {
            if let Some(first) = stems.insert(stem(frame), frame) {
                return Err(Error::invalid(
                    "PHOTO",
                    frame.display(),
                    format!("has the same file stem as '{}': their images would collide; rename one", first.display()),
                ));
            }
            if let Some(f) = plan.frame(frame).files.iter().find(|f| frame.exists() && same_path(&f.path, frame)) {
                return Err(Error::invalid("--out", f.path.display(), "would overwrite an input frame"));
            }
        }
        Ok(plan)
    }

    /// The files of `frame`'s images, in the order of the names.
    #[must_use]
    pub fn frame(&self, frame: &Path) -> OutputPlan {
        let (stem, ext) = (stem(frame), self.format.extension());
        let files = self
            .names
            .iter()
            .map(|n| TargetFile { path: self.root.join(n).join(format!("{stem}.{ext}")), format: self.format })
            .collect();
        OutputPlan { files, depth: self.depth }
    }

    /// The folder that holds every image.
    #[must_use]
    pub fn root(&self) -> &Path {
        &self.root
    }
}

/// A frame's file stem (`frame_0001` of `frames/frame_0001.png`).
fn stem(frame: &Path) -> String {
    frame.file_stem().map_or_else(|| "frame".into(), |s| s.to_string_lossy().into_owned())
}

/// `<name of the folder holding the first frame>-undistort` in the current folder (`frames-undistort`).
fn sequence_folder(frames: &[PathBuf]) -> PathBuf {
    let folder =
        frames.first().and_then(|f| f.parent()).filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    let name = folder
        .canonicalize()
        .ok()
        .and_then(|p| p.file_name().map(|n| n.to_string_lossy().into_owned()))
        .unwrap_or_else(|| "frames".into());
    PathBuf::from(format!("{name}-undistort"))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names() -> Vec<String> {
        vec!["view_yaw0_pitch0".into(), "grid_3x3".into()]
    }

    #[test]
    fn a_sequence_writes_one_folder_per_image_named_after_each_frame() {
        let dir = tempfile::tempdir().unwrap();
        let frames_dir = dir.path().join("shots");
        std::fs::create_dir(&frames_dir).unwrap();
        let frames = vec![frames_dir.join("f_01.png"), frames_dir.join("f_02.jpg")];
        let out = dir.path().join("out");
        let plan = SequencePlan::new(Some(&out), &frames, &names(), OutputFormat::Png, BitDepth::Eight).unwrap();
        let files: Vec<PathBuf> = plan.frame(&frames[1]).files().iter().map(|f| f.path.clone()).collect();
        assert_eq!(files, [out.join("view_yaw0_pitch0/f_02.png"), out.join("grid_3x3/f_02.png")]);
        assert_eq!(sequence_folder(&frames), PathBuf::from("shots-undistort"));
    }

    #[test]
    fn frames_whose_images_would_collide_or_overwrite_a_frame_are_refused() {
        let dir = tempfile::tempdir().unwrap();
        let (a, b) = (dir.path().join("a"), dir.path().join("b"));
        let same_stem = vec![a.join("f.png"), b.join("f.png")];
        let err = SequencePlan::new(Some(dir.path()), &same_stem, &names(), OutputFormat::Png, BitDepth::Eight);
        assert!(err.unwrap_err().to_string().contains("same file stem"));
        std::fs::create_dir(dir.path().join("grid_3x3")).unwrap();
        let frame = dir.path().join("grid_3x3/f.png");
        std::fs::write(&frame, b"x").unwrap();
        let err = SequencePlan::new(Some(dir.path()), &[frame], &names(), OutputFormat::Png, BitDepth::Eight);
        assert!(err.unwrap_err().to_string().contains("would overwrite an input frame"));
        let err = SequencePlan::new(
            Some(&dir.path().join("x.png")),
            &same_stem,
            &names(),
            OutputFormat::Png,
            BitDepth::Eight,
        );
        assert!(err.unwrap_err().to_string().contains("give a folder"));
    }

    #[test]
    fn two_images_of_the_same_name_are_refused_naming_their_flag() {
        let dir = tempfile::tempdir().unwrap();
        let photo = dir.path().join("p.png");
        for (names, flag) in [
            (vec!["view_yaw0_pitch0", "grid_3x3", "view_yaw0_pitch0"], "--view"),
            (vec!["panorama_fisheye", "panorama_fisheye"], "--panorama"),
        ] {
            let names: Vec<String> = names.into_iter().map(String::from).collect();
            let err = OutputPlan::new(Some(dir.path()), &photo, &names, OutputFormat::Png, BitDepth::Eight);
            let err = err.unwrap_err().to_string();
            assert!(err.starts_with(flag) && err.contains("twice") && err.contains(&names[names.len() - 1]), "{err}");
            let frames = [photo.clone()];
            let err = SequencePlan::new(Some(dir.path()), &frames, &names, OutputFormat::Png, BitDepth::Eight);
            assert!(err.unwrap_err().to_string().starts_with(flag));
        }
        let distinct = names();
        assert!(OutputPlan::new(Some(dir.path()), &photo, &distinct, OutputFormat::Png, BitDepth::Eight).is_ok());
    }
}
