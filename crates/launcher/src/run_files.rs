//! What a run's services are started from: their binaries' directory, and the files they read,
//! written by the launcher before it starts them and removed when the run ends (the config as the
//! user wrote it, and the design resolved once for it). `pneuservo set` finds them by the domain,
//! reads the running config from them and, once a change is in force, writes the changed config
//! and design back, so that a stage restarted later starts with them. Beside them, the designs
//! already resolved for configs of this run (`*.designs/`): the launch config's, the other
//! controller kind's (resolved in the background while the set runs) and every change's, so a
//! `pneuservo set` back to one of them answers without the design step (1-3 s of a core for the
//! auto design on the rig stand-in).

use std::path::{Path, PathBuf};

use anyhow::Context;
use pneuservo_runtime::resolved_file::ResolvedFile;

/// The run's config (`--config`) and resolved design (`--resolved`) files; dropping removes them.
#[derive(Debug)]
pub(crate) struct RunFiles {
    pub config: PathBuf,
    pub resolved: PathBuf,
    pub designs: PathBuf,
}

impl RunFiles {
    /// Writes both beside each other in the temporary directory, named after the domain and this process.
    pub(crate) fn write(domain: &str, config_toml: &str, resolved: &ResolvedFile) -> anyhow::Result<RunFiles> {
        let state = RunState::of(domain, std::process::id());
        std::fs::create_dir_all(&state.designs).with_context(|| format!("cannot create {}", state.designs.display()))?;
        state.cache_design(resolved);
        let files = RunFiles { config: state.config, resolved: state.resolved, designs: state.designs };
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
    /// The designs resolved so far for configs of this run, one [`ResolvedFile`] each.
    pub designs: PathBuf,
}

impl RunState {
    /// The files of the launcher `pid` of `domain`, in the temporary directory.
    fn of(domain: &str, pid: u32) -> RunState {
        let stem = format!("pneuservo-{domain}-{pid}");
        let dir = std::env::temp_dir();
        RunState { config: dir.join(format!("{stem}.toml")), resolved: dir.join(format!("{stem}.resolved.toml")), designs: dir.join(format!("{stem}.designs")) }
    }

    /// The design resolved earlier in this run for exactly `config`, if any.
    pub(crate) fn cached_design(&self, config: &pneuservo_core::config::Config) -> Option<pneuservo_core::config::params::ResolvedDesign> {
        let entries = std::fs::read_dir(&self.designs).ok()?;
        entries.filter_map(Result::ok).filter_map(|e| ResolvedFile::read(&e.path()).ok()).find(|r| &r.config == config).map(|r| r.design)
    }

    /// Keeps `resolved` for [`RunState::cached_design`]; a failure only costs a later design
    /// step. The directory is not created here: once the run has removed it, nothing is kept.
    pub(crate) fn cache_design(&self, resolved: &ResolvedFile) {
        if self.cached_design(&resolved.config).is_some() {
            return;
        }
        let n = std::fs::read_dir(&self.designs).map_or(0, |e| e.count());
        let (tmp, path) = (self.designs.join(format!("{n}.tmp{}", std::process::id())), self.designs.join(format!("{n}-{}.toml", std::process::id())));
        if resolved.write(&tmp).is_ok() && std::fs::rename(&tmp, &path).is_err() {
            let _ = std::fs::remove_file(&tmp);
        }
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

impl RunFiles {
    /// Where these files are, for [`RunState`]'s readers and writers.
    pub(crate) fn state(&self) -> RunState {
        RunState { config: self.config.clone(), resolved: self.resolved.clone(), designs: self.designs.clone() }
    }
}

/// Keeps the design of the running config with the other controller kind in `state`, resolved
/// on a thread of its own at a low priority, again after every change (it looks every
/// [`CACHE_POLL`]): `pneuservo set controller.kind=…` then answers without the design step. The
/// thread ends with the run (its files gone).
pub(crate) fn cache_other_kind_in_background(state: RunState) {
    use pneuservo_core::config::ControllerKind;
    let spawned = std::thread::Builder::new().name("design-cache".into()).spawn(move || {
        crate::live_set::lower_thread_priority();
        while let Ok(running) = ResolvedFile::read(&state.resolved) {
            let mut other = running.config;
            other.controller.kind = match other.controller.kind {
                ControllerKind::Mss => ControllerKind::Lugre,
                ControllerKind::Lugre => ControllerKind::Mss,
            };
            // A config the other kind makes invalid has no design to keep; `set` will say why.
            if state.cached_design(&other).is_none() {
                if let Ok(params) = pneuservo_core::config::params::Params::new(&other) {
                    let design = pneuservo_core::design::resolve(&params);
                    state.cache_design(&ResolvedFile { design, config: other, change_generation: 0 });
                }
            }
            std::thread::sleep(CACHE_POLL);
        }
    });
    if let Err(e) = spawned {
        tracing::debug!("no design cache for the other controller kind: {e}");
    }
}

/// How often the design cache looks for a changed config.
const CACHE_POLL: std::time::Duration = std::time::Duration::from_millis(200);

impl Drop for RunFiles {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.config);
        let _ = std::fs::remove_file(&self.resolved);
        let _ = std::fs::remove_dir_all(&self.designs);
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

#[cfg(test)]
mod tests {
    use super::*;
    use pneuservo_core::config::params::Params;
    use pneuservo_core::config::{Config, ControllerKind};

    #[test]
    fn a_design_kept_for_a_config_is_found_for_that_config_only() {
        let state = RunState::of("design-cache-test", std::process::id());
        let _ = std::fs::remove_dir_all(&state.designs);
        std::fs::create_dir_all(&state.designs).expect("designs dir");
        let config = Config::from_toml_str("[sensors]\nprofile = \"rig\"\n").expect("config");
        let params = Params::designed(&config).expect("valid");
        state.cache_design(&ResolvedFile::of(&config, &params));
        state.cache_design(&ResolvedFile::of(&config, &params));
        assert_eq!(std::fs::read_dir(&state.designs).expect("dir").count(), 1, "kept once");
        assert_eq!(state.cached_design(&config), Some(params.design()));
        let mut other = config.clone();
        other.controller.kind = ControllerKind::Mss;
        assert_eq!(state.cached_design(&other), None);
        std::fs::remove_dir_all(&state.designs).expect("clean up");
        // Once the run has removed the directory, nothing is kept.
        state.cache_design(&ResolvedFile::of(&config, &params));
        assert!(!state.designs.exists());
    }
}
