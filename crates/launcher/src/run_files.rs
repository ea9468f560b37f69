//! What a run's services are started from: their binaries' directory, and the files they read,
//! written by the launcher before it starts them and removed when the run ends (the config as the
//! user wrote it, and the design resolved once for it). `pneuservo set` finds them by the domain,
//! reads the running config from them and, once a change is in force, writes the changed config
//! and design back, so that a stage restarted later starts with them.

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
        let state = RunState::of(domain, std::process::id());
        let files = RunFiles { config: state.config, resolved: state.resolved };
        std::fs::write(&files.config, config_toml).with_context(|| format!("cannot write {}", files.config.display()))?;
        resolved.write(&files.resolved)?;
        Ok(files)
    }
}

/// Where the run files of a launcher are; unlike [`RunFiles`], nothing is removed on drop.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) struct RunState {
    pub config: PathBuf,
    pub resolved: PathBuf,
}

impl RunState {
    /// The files of the launcher `pid` of `domain`, in the temporary directory.
    fn of(domain: &str, pid: u32) -> RunState {
        let stem = format!("pneuservo-{domain}-{pid}");
        let dir = std::env::temp_dir();
        RunState { config: dir.join(format!("{stem}.toml")), resolved: dir.join(format!("{stem}.resolved.toml")) }
    }

    /// The files of the running launcher of `domain` (its process alive), if any.
    pub(crate) fn find(domain: &str) -> Option<RunState> {
        let prefix = format!("pneuservo-{domain}-");
        let entries = std::fs::read_dir(std::env::temp_dir()).ok()?;
        entries.filter_map(Result::ok).find_map(|e| {
            let name = e.file_name().into_string().ok()?;
            let pid: u32 = name.strip_prefix(&prefix)?.strip_suffix(".resolved.toml")?.parse().ok()?;
            let alive = Path::new(&format!("/proc/{pid}")).exists();
            let state = RunState::of(domain, pid);
            (alive && state.config.is_file()).then_some(state)
        })
    }

    /// Replaces both files by a changed config and its design, each by a rename, so a process
    /// that starts meanwhile reads one whole file.
    pub(crate) fn rewrite(&self, resolved: &ResolvedFile) -> anyhow::Result<()> {
        let tmp = |p: &Path| p.with_extension(format!("tmp{}", std::process::id()));
        let (config_tmp, resolved_tmp) = (tmp(&self.config), tmp(&self.resolved));
        std::fs::write(&config_tmp, resolved.config.to_toml_string()).with_context(|| format!("cannot write {}", config_tmp.display()))?;
        resolved.write(&resolved_tmp)?;
        std::fs::rename(&config_tmp, &self.config).with_context(|| format!("cannot replace {}", self.config.display()))?;
        std::fs::rename(&resolved_tmp, &self.resolved).with_context(|| format!("cannot replace {}", self.resolved.display()))?;
        Ok(())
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
