//! Who may read what a service writes: the mode and group of its files (the logs), so that only
//! the rig's user and group can read a run.

use std::ffi::CString;
use std::os::unix::fs::PermissionsExt;
use std::path::Path;

/// The mode of a log file unless told otherwise: the rig user reads and writes, its group reads.
pub const DEFAULT_LOG_MODE: u32 = 0o640;

#[derive(Debug, thiserror::Error)]
pub enum FileAccessError {
    #[error("invalid file mode {0:?}: expected octal digits up to 777 (e.g. 640)")]
    Mode(String),
    #[error("unknown group {0:?} (see /etc/group)")]
    UnknownGroup(String),
    #[error("cannot set mode {mode:o} on {path}")]
    Chmod { path: String, mode: u32, source: std::io::Error },
    #[error("cannot give {path} to group {group} (is this user a member?)")]
    Chown { path: String, group: String, source: std::io::Error },
}

/// Parses an octal mode such as `640` or `0640` (clap value parser).
pub fn parse_mode(s: &str) -> Result<u32, FileAccessError> {
    match u32::from_str_radix(s, 8) {
        Ok(m) if m <= 0o777 && !s.is_empty() => Ok(m),
        _ => Err(FileAccessError::Mode(s.to_string())),
    }
}

/// The id of group `name`.
pub fn group_id(name: &str) -> Result<libc::gid_t, FileAccessError> {
    let c = CString::new(name).map_err(|_| FileAccessError::UnknownGroup(name.to_string()))?;
    // SAFETY: getgrnam reads a NUL-terminated name; the entry is read at once, before any other
    // call that could overwrite its static buffer (the services are single-threaded here).
    let entry = unsafe { libc::getgrnam(c.as_ptr()) };
    if entry.is_null() {
        return Err(FileAccessError::UnknownGroup(name.to_string()));
    }
    // SAFETY: non-null: a valid group entry.
    Ok(unsafe { (*entry).gr_gid })
}

/// Gives `path` the `mode` and, if set, the `group` (the owner stays this process's user).
pub fn restrict(path: &Path, mode: u32, group: Option<&str>) -> Result<(), FileAccessError> {
    let p = path.display().to_string();
    if let Some(group) = group {
        let gid = group_id(group)?;
        std::os::unix::fs::chown(path, None, Some(gid)).map_err(|source| FileAccessError::Chown { path: p.clone(), group: group.to_string(), source })?;
    }
    std::fs::set_permissions(path, std::fs::Permissions::from_mode(mode)).map_err(|source| FileAccessError::Chmod { path: p, mode, source })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::os::unix::fs::MetadataExt;

    #[test]
    fn modes_parse_as_octal_and_bad_ones_are_named() {
        assert_eq!(parse_mode("640").ok(), Some(0o640));
        assert_eq!(parse_mode("0600").ok(), Some(0o600));
        for bad in ["", "800", "1777", "rw-r-----"] {
            let e = parse_mode(bad).expect_err(bad).to_string();
            assert!(e.contains(&format!("{bad:?}")) && e.contains("777"), "{e}");
        }
    }

    #[test]
    fn a_restricted_file_has_the_mode_and_group() {
        let path = std::env::temp_dir().join(format!("pneuservo-file-access-{}", std::process::id()));
        std::fs::write(&path, b"x").expect("write");
        // SAFETY: getegid has no arguments and cannot fail.
        let gid = unsafe { libc::getegid() };
        // SAFETY: getgrgid with our own gid; the name is copied at once.
        let name = unsafe {
            let g = libc::getgrgid(gid);
            (!g.is_null()).then(|| std::ffi::CStr::from_ptr((*g).gr_name).to_string_lossy().into_owned())
        };
        restrict(&path, 0o640, name.as_deref()).expect("restrict");
        let meta = std::fs::metadata(&path).expect("stat");
        assert_eq!(meta.mode() & 0o777, 0o640);
        assert_eq!(meta.gid(), gid);
        let e = restrict(&path, 0o600, Some("no-such-group-pneuservo")).expect_err("unknown group");
        assert!(e.to_string().contains("no-such-group-pneuservo"), "{e}");
        let _ = std::fs::remove_file(&path);
    }
}
