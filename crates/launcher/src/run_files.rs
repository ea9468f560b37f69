//! What a run's services are started from: their binaries' directory, and the files they read,
//! written by the launcher before it starts them and removed when the run ends (the config as the
//! user wrote it, and the design resolved once for it).

use std::path::{Path, PathBuf};

use anyhow::Context;
use pneuservo_runtime::resolved_file::ResolvedFile;

/// The run's config (`--config`) and resolved design (`--resolved`) files; dropping removes them.
#[derive(Debug)]
pub(crate) struct RunFiles {
    pub config: PathBuf,
    pub resolved: PathBuf,
}

impl RunFiles {
    /// Writes both beside each other in the temporary directory, named after the domain and this process.
    pub(crate) fn write(domain: &str, config_toml: &str, resolved: &ResolvedFile) -> anyhow::Result<RunFiles> {
        let stem = format!("pneuservo-{domain}-{}", std::process::id());
        let dir = std::env::temp_dir();
        let files = RunFiles { config: dir.join(format!("{stem}.toml")), resolved: dir.join(format!("{stem}.resolved.toml")) };
        std::fs::write(&files.config, config_toml).with_context(|| format!("cannot write {}", files.config.display()))?;
        resolved.write(&files.resolved)?;
        Ok(files)
    }
}

impl Drop for RunFiles {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.config);
        let _ = std::fs::remove_file(&self.resolved);
    }
}

/// Where the service binaries are: `bin_dir`, else the directory of the current executable.
pub fn binary_dir(bin_dir: Option<&Path>) -> anyhow::Result<PathBuf> {
    match bin_dir {
        Some(d) => Ok(d.to_path_buf()),
        None => {
            let exe = std::env::current_exe().context("cannot find the current executable")?;
            Ok(exe.parent().map(Path::to_path_buf).unwrap_or_default())
        }
    }
}
