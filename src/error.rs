//! The library's one error type. Every variant's message is one line that names what was wrong and the
//! value that made it so; the command line adds the flag it came from.

use std::path::PathBuf;

/// Everything that can go wrong in the library, as a value.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A parameter outside its valid range; `what` names it (a field or a flag), `value` is what was given.
    #[error("{what}: {reason} (got {value})")]
    InvalidParameter {
        /// The parameter, e.g. `--radius` or `ior`.
        what: String,
        /// What was given, as typed.
        value: String,
        /// Why it is rejected, e.g. "must be at least 2 px".
        reason: String,
    },
    /// An image that cannot be opened, decoded or is of an unsupported kind.
    #[error("cannot read image '{}': {reason}", path.display())]
    ImageRead {
        /// The file.
        path: PathBuf,
        /// Why.
        reason: String,
    },
    /// An output that cannot be written.
    #[error("cannot write '{}': {reason}", path.display())]
    ImageWrite {
        /// The file.
        path: PathBuf,
        /// Why.
        reason: String,
    },
    /// A scene file that cannot be used: where (file:line:column), which key, and why.
    #[error("{location}: {}{message}", if key.is_empty() { String::new() } else { format!("{key}: ") })]
    Scene {
        /// `file:line:column`.
        location: String,
        /// The key, e.g. `drop[0].radius_mm`; empty when the file does not parse as TOML.
        key: String,
        /// Why.
        message: String,
    },
    /// An output path whose extension names no supported format.
    #[error("cannot write '{}': unsupported extension (use .png, .tif or .exr)", path.display())]
    UnsupportedOutput {
        /// The file.
        path: PathBuf,
    },
}

impl Error {
    /// Shorthand for [`Error::InvalidParameter`].
    pub fn invalid(what: impl Into<String>, value: impl ToString, reason: impl Into<String>) -> Self {
        Self::InvalidParameter { what: what.into(), value: value.to_string(), reason: reason.into() }
    }
}

/// The library's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;
