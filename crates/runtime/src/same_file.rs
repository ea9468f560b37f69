//! Never write over an input: a command that reads a file and writes another refuses an output
//! that is the input itself (the same file, however it is named: `./RUN`, a symlink, a hard
//! link), and a command that reads several files refuses one given twice.

use std::os::unix::fs::MetadataExt;
use std::path::{Path, PathBuf};

#[derive(Debug, thiserror::Error, PartialEq, Eq)]
pub enum SameFileError {
    #[error("refusing to write {output}: it is the input {input} itself (the same file); nothing was written, choose another {what}")]
    OutputIsInput { output: String, input: String, what: &'static str },
    #[error("{second} is {first} given a second time (the same file): each input counts once, give it once")]
    Duplicate { first: String, second: String },
}

/// The identity of an existing file (device and inode), None if it does not exist.
fn identity(path: &Path) -> Option<(u64, u64)> {
    std::fs::metadata(path).ok().map(|m| (m.dev(), m.ino()))
}

/// Whether `a` and `b` name the same existing file.
pub fn same_file(a: &Path, b: &Path) -> bool {
    matches!((identity(a), identity(b)), (Some(x), Some(y)) if x == y)
}

/// Refuses `output` (a `what`, e.g. "CSV file") if it is one of `inputs`.
pub fn refuse_output_over_input(output: &Path, inputs: &[&Path], what: &'static str) -> Result<(), SameFileError> {
    match inputs.iter().find(|input| same_file(output, input)) {
        Some(input) => Err(SameFileError::OutputIsInput { output: output.display().to_string(), input: input.display().to_string(), what }),
        None => Ok(()),
    }
}

/// Refuses a file that is among `paths` twice.
pub fn refuse_duplicates(paths: &[PathBuf]) -> Result<(), SameFileError> {
    for (i, second) in paths.iter().enumerate() {
        if let Some(first) = paths[..i].iter().find(|first| same_file(first, second)) {
            return Err(SameFileError::Duplicate { first: first.display().to_string(), second: second.display().to_string() });
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("pneuservo-same-file-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).expect("scratch dir");
        dir
    }

    #[test]
    fn the_same_file_under_another_name_is_refused() {
        let dir = scratch("names");
        let run = dir.join("run.pnlog");
        std::fs::write(&run, b"log").expect("write");
        std::os::unix::fs::symlink(&run, dir.join("link.pnlog")).expect("symlink");
        std::fs::hard_link(&run, dir.join("hard.pnlog")).expect("hard link");
        for output in [run.clone(), dir.join("./run.pnlog"), dir.join("link.pnlog"), dir.join("hard.pnlog")] {
            let e = refuse_output_over_input(&output, &[&run], "CSV file");
            assert!(matches!(e, Err(SameFileError::OutputIsInput { .. })), "{}", output.display());
        }
        std::fs::create_dir_all(dir.join("x")).expect("dir");
        assert!(refuse_output_over_input(&dir.join("x/../run.pnlog"), &[&run], "CSV file").is_err());
        assert_eq!(refuse_output_over_input(&dir.join("out.csv"), &[&run], "CSV file"), Ok(()));
        std::fs::write(dir.join("other.csv"), b"csv").expect("write");
        assert_eq!(refuse_output_over_input(&dir.join("other.csv"), &[&run], "CSV file"), Ok(()));
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn an_input_given_twice_is_refused() {
        let dir = scratch("dups");
        let (a, b) = (dir.join("a.pnlog"), dir.join("b.pnlog"));
        std::fs::write(&a, b"a").expect("write");
        std::fs::write(&b, b"b").expect("write");
        assert_eq!(refuse_duplicates(&[a.clone(), b.clone()]), Ok(()));
        let e = refuse_duplicates(&[a.clone(), b.clone(), dir.join("./a.pnlog")]).expect_err("duplicate");
        assert!(e.to_string().contains("a.pnlog given a second time"), "{e}");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
