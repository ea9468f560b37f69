//! Where a recorder's data goes, and the file names that keep a restarted bridge from
//! overwriting the first part of its run.

use std::fmt;
use std::path::{Path, PathBuf};

/// Where a [`Recorder`](super::Recorder) actually sends its data.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Destination {
    /// A viewer over gRPC; `spawned`: this process started it.
    Viewer { url: String, spawned: bool },
    /// An .rrd file.
    File(PathBuf),
    /// `spawn` found no viewer and saves here instead.
    FallbackFile { path: PathBuf, reason: String },
    /// Nothing (mode `off`).
    Off,
}

impl Destination {
    /// The .rrd file written, if any.
    pub fn file(&self) -> Option<&Path> {
        match self {
            Destination::File(path) | Destination::FallbackFile { path, .. } => Some(path),
            Destination::Viewer { .. } | Destination::Off => None,
        }
    }
}

impl fmt::Display for Destination {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Destination::Viewer { url, spawned: true } => write!(f, "streaming to a Rerun viewer started at {url}"),
            Destination::Viewer { url, spawned: false } => write!(f, "streaming to the Rerun viewer at {url}"),
            Destination::File(path) => write!(f, "saving the recording to {} (open it with `rerun {}`)", path.display(), path.display()),
            Destination::FallbackFile { path, reason } => write!(
                f,
                "cannot start a Rerun viewer ({reason}); saving the recording to {} instead (open it later with `rerun {}`)",
                path.display(),
                path.display()
            ),
            Destination::Off => f.write_str("viewer off"),
        }
    }
}

/// `path` if it does not exist yet, else `stem-1.ext`, `stem-2.ext`, …
pub fn unused_path(path: &Path) -> PathBuf {
    if !path.exists() {
        return path.to_path_buf();
    }
    let stem = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    let ext = path.extension().map(|e| e.to_string_lossy().into_owned());
    (1u32..)
        .map(|n| {
            let name = match &ext {
                Some(ext) => format!("{stem}-{n}.{ext}"),
                None => format!("{stem}-{n}"),
            };
            path.with_file_name(name)
        })
        .find(|candidate| !candidate.exists())
        .unwrap_or_else(|| path.to_path_buf())
}
