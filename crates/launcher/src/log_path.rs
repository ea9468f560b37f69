//! The run log's file name: `run-<UTC date and time>-<domain>.pnlog`, never an existing one.

use std::path::{Path, PathBuf};

pub(crate) fn unique_log_path(dir: &Path, domain: &str) -> PathBuf {
    let secs = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_secs());
    let (days, rem) = ((secs / 86_400) as i64, secs % 86_400);
    // Civil date from days since 1970-01-01 (Howard Hinnant's algorithm).
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    let stem = format!("run-{y:04}{m:02}{d:02}T{:02}{:02}{:02}Z-{domain}", rem / 3600, rem / 60 % 60, rem % 60);
    let mut path = dir.join(format!("{stem}.pnlog"));
    let mut n = 2;
    while path.exists() {
        path = dir.join(format!("{stem}-{n}.pnlog"));
        n += 1;
    }
    path
}
