//! Whether two paths name one file (the same device and inode: links and `./` spellings too),
//! so that an export never overwrites its input and a run is not compared with itself.

use std::os::unix::fs::MetadataExt;
use std::path::Path;

/// True when both paths exist and are the same file.
pub fn same_file(a: &Path, b: &Path) -> bool {
    match (std::fs::metadata(a), std::fs::metadata(b)) {
        (Ok(a), Ok(b)) => (a.dev(), a.ino()) == (b.dev(), b.ino()),
        _ => false,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_file_is_itself_under_another_spelling_and_not_its_neighbour() {
        let dir = std::env::temp_dir().join(format!("pneuservo-same-file-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("dir");
        let (a, b) = (dir.join("a"), dir.join("b"));
        std::fs::write(&a, "a").expect("a");
        std::fs::write(&b, "b").expect("b");
        assert!(same_file(&a, &dir.join(".").join("a")));
        assert!(!same_file(&a, &b));
        assert!(!same_file(&a, &dir.join("missing")));
        let _ = std::fs::remove_dir_all(&dir);
    }
}
