//! What the main job's PHOTO arguments name: one photo, or the frames of an image sequence.
//!
//! One argument that is an existing file is one photo. Anything else is a sequence, in the order given:
//! a folder stands for its image files (by extension: png, jpg, jpeg, tif, tiff, exr, hdr), a pattern with
//! `*` (any run of characters) or `?` (one character) in its file name for the files of its folder that
//! match, and several arguments for all of them. Folders and matches are sorted by file name (zero-pad frame
//! numbers: `frame_0002` sorts before `frame_0010`). The shell's own expansion of an unquoted pattern gives
//! several files, which is the same sequence.
//!
//! Hand-written rather than the `glob` crate: only the file name holds wildcards, which is a 20-line match
//! over one `read_dir`; `glob`'s recursive `**` and classes are not needed for a folder of frames.

use crate::error::{Error, Result};
use std::path::{Path, PathBuf};

/// The main job's input.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Photos {
    /// One photo: the main job as it always was, all or nothing.
    One(PathBuf),
    /// Frames of a sequence, in order: one map, every frame through it, failed frames skipped.
    Sequence(Vec<PathBuf>),
}

/// Extensions of the image files a folder contributes.
const FRAME_EXTENSIONS: [&str; 7] = ["png", "jpg", "jpeg", "tif", "tiff", "exr", "hdr"];

impl Photos {
    /// Expands the PHOTO arguments (see the module documentation).
    pub fn expand(args: &[PathBuf]) -> Result<Self> {
        if let [one] = args {
            if one.is_file() || (!one.is_dir() && !has_wildcards(one)) {
                return Ok(Self::One(one.clone()));
            }
        }
        let mut frames = Vec::new();
        for arg in args {
            frames.extend(expand_one(arg)?);
        }
        Ok(Self::Sequence(frames))
    }
}

/// The frames one argument names: a folder's image files, a pattern's matches, or the file itself (which may
/// not exist: it is then reported as a frame that failed).
fn expand_one(arg: &Path) -> Result<Vec<PathBuf>> {
    if arg.is_dir() {
        let files = sorted_files(arg, |name| {
            Path::new(name)
                .extension()
                .is_some_and(|e| FRAME_EXTENSIONS.contains(&e.to_string_lossy().to_ascii_lowercase().as_str()))
        })?;
        if files.is_empty() {
            return Err(Error::invalid(
                "PHOTO",
                arg.display(),
                "is a folder with no image files (.png, .jpg, .tif, .exr, .hdr)",
            ));
        }
        return Ok(files);
    }
    if arg.is_file() || !has_wildcards(arg) {
        return Ok(vec![arg.to_path_buf()]);
    }
    let folder = arg.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    if has_wildcards(folder) {
        return Err(Error::invalid("PHOTO", arg.display(), "only the file name may hold * or ?"));
    }
    let pattern: Vec<char> = arg.file_name().map(|n| n.to_string_lossy().chars().collect()).unwrap_or_default();
    let files = sorted_files(folder, |name| matches(&pattern, &name.chars().collect::<Vec<_>>()))?;
    if files.is_empty() {
        return Err(Error::invalid("PHOTO", arg.display(), "matches no file"));
    }
    Ok(files)
}

fn has_wildcards(path: &Path) -> bool {
    path.to_string_lossy().contains(['*', '?'])
}

/// The files (not folders) in `folder` whose names pass `keep`, sorted by name.
fn sorted_files(folder: &Path, keep: impl Fn(&str) -> bool) -> Result<Vec<PathBuf>> {
    let entries = std::fs::read_dir(folder).map_err(|e| Error::invalid("PHOTO", folder.display(), e.to_string()))?;
    let mut files: Vec<PathBuf> = entries
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_str().is_some_and(&keep))
        .map(|e| e.path())
        .filter(|p| p.is_file())
        .collect();
    files.sort();
    Ok(files)
}

/// Whether `name` matches `pattern`, where `*` matches any run of characters and `?` one character.
fn matches(pattern: &[char], name: &[char]) -> bool {
    // The classic backtracking match: remember the last `*` and how much it has swallowed.
    let (mut p, mut n) = (0, 0);
    let mut star: Option<(usize, usize)> = None;
    while n < name.len() {
        if p < pattern.len() && (pattern[p] == '?' || pattern[p] == name[n]) {
            (p, n) = (p + 1, n + 1);
        } else if p < pattern.len() && pattern[p] == '*' {
            star = Some((p, n));
            p += 1;
        } else if let Some((sp, sn)) = star {
            (p, n) = (sp + 1, sn + 1);
            star = Some((sp, sn + 1));
        } else {
            return false;
        }
    }
    pattern[p..].iter().all(|&c| c == '*')
}

#[cfg(test)]
mod tests {
    use super::*;

    fn m(pattern: &str, name: &str) -> bool {
        matches(&pattern.chars().collect::<Vec<_>>(), &name.chars().collect::<Vec<_>>())
    }

    #[test]
    fn wildcards_match_as_in_a_shell() {
        assert!(m("*.png", "frame_0001.png"));
        assert!(m("frame_????.png", "frame_0001.png"));
        assert!(!m("frame_???.png", "frame_0001.png"));
        assert!(m("*", ""));
        assert!(m("a*b*c", "aXXbYYc"));
        assert!(!m("a*b*c", "aXXbYY"));
        assert!(!m("*.png", "frame.png.txt"));
        assert!(m("*.png", ".png"));
        assert!(!m("f*.png", "g.png"));
    }

    #[test]
    fn one_existing_file_is_one_photo_and_anything_else_a_sequence() {
        let dir = tempfile::tempdir().unwrap();
        let root = dir.path();
        for name in ["b.png", "a.png", "c.jpg", "notes.txt"] {
            std::fs::write(root.join(name), b"x").unwrap();
        }
        let a = root.join("a.png");
        assert_eq!(Photos::expand(std::slice::from_ref(&a)).unwrap(), Photos::One(a.clone()));
        let missing = root.join("missing.png");
        assert_eq!(Photos::expand(std::slice::from_ref(&missing)).unwrap(), Photos::One(missing.clone()));
        let sorted = vec![a.clone(), root.join("b.png"), root.join("c.jpg")];
        assert_eq!(Photos::expand(&[root.to_path_buf()]).unwrap(), Photos::Sequence(sorted));
        let pattern = root.join("*.png");
        assert_eq!(Photos::expand(&[pattern]).unwrap(), Photos::Sequence(vec![a.clone(), root.join("b.png")]));
        let given = vec![root.join("b.png"), a.clone(), missing.clone()];
        assert_eq!(Photos::expand(&given).unwrap(), Photos::Sequence(given.clone()));
    }

    #[test]
    fn a_pattern_without_matches_or_an_empty_folder_is_refused_naming_the_argument() {
        let dir = tempfile::tempdir().unwrap();
        let none = dir.path().join("*.exr");
        let err = Photos::expand(&[none]).unwrap_err().to_string();
        assert!(err.contains("PHOTO") && err.contains("*.exr") && err.contains("matches no file"), "{err}");
        let err = Photos::expand(&[dir.path().to_path_buf()]).unwrap_err().to_string();
        assert!(err.contains("no image files"), "{err}");
        let err = Photos::expand(&[dir.path().join("*/a.png")]).unwrap_err().to_string();
        assert!(err.contains("only the file name"), "{err}");
    }
}
