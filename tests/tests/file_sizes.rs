//! No source file over 350 lines in core/src, services/, crates/, simboards/ (the project's
//! one-concept-per-file rule). Test code does not count: a `#[cfg(test)] mod NAME { ... }` block,
//! a `tests.rs` file and the `tests/` folders (integration tests) are left out; examples, benches
//! and build scripts count.

use std::path::{Path, PathBuf};

use pneuservo_process_tests::repo_root;

const MAX_LINES: usize = 350;
const ROOTS: [&str; 4] = ["core/src", "services", "crates", "simboards"];

/// The lines of `text` outside its `#[cfg(test)] mod NAME {` blocks. A block ends at the first
/// line that is its closing brace at the indentation of the `mod` line (rustfmt's layout).
fn lines_outside_test_modules(text: &str) -> usize {
    let lines: Vec<&str> = text.lines().collect();
    let mut count = 0;
    let mut i = 0;
    while i < lines.len() {
        let opens_test_module = lines[i].trim() == "#[cfg(test)]" && lines.get(i + 1).is_some_and(|l| is_inline_mod(l));
        if opens_test_module {
            let mod_line = lines[i + 1];
            let close = format!("{}}}", &mod_line[..mod_line.len() - mod_line.trim_start().len()]);
            i += 2;
            while i < lines.len() && lines[i].trim_end() != close {
                i += 1;
            }
            i += 1;
            continue;
        }
        count += 1;
        i += 1;
    }
    count
}

/// `mod NAME {` (optionally `pub` / `pub(crate)`), not `mod NAME;`.
fn is_inline_mod(line: &str) -> bool {
    let l = line.trim();
    let l = l.strip_prefix("pub(crate) ").or_else(|| l.strip_prefix("pub ")).unwrap_or(l);
    l.strip_prefix("mod ").and_then(|rest| rest.strip_suffix('{')).is_some_and(|name| {
        let name = name.trim();
        !name.is_empty() && name.chars().all(|c| c.is_alphanumeric() || c == '_')
    })
}

fn rust_sources(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else { return };
    for entry in entries.flatten() {
        let path = entry.path();
        let name = entry.file_name();
        if path.is_dir() {
            if name != "tests" && name != "target" {
                rust_sources(&path, out);
            }
        } else if path.extension().is_some_and(|e| e == "rs") && name != "tests.rs" {
            out.push(path);
        }
    }
}

#[test]
fn the_counting_leaves_out_test_modules_only() {
    let text = "use a;\n\nfn f() {}\n\n#[cfg(test)]\nmod tests {\n    #[test]\n    fn t() {\n    }\n}\n";
    assert_eq!(lines_outside_test_modules(text), 4);
    // A nested one, a declaration of a test file (counted: one line), and a cfg(test) item that
    // is no module.
    let text = "mod inner {\n    #[cfg(test)]\n    mod tests {\n        fn x() {}\n    }\n}\n#[cfg(test)]\nmod tests;\n#[cfg(test)]\nfn helper() {}\n";
    assert_eq!(lines_outside_test_modules(text), 6);
    assert!(is_inline_mod("pub(crate) mod checks {") && !is_inline_mod("mod tests;") && !is_inline_mod("// mod x {"));
}

#[test]
fn no_source_file_is_over_350_lines_outside_its_tests() {
    let root = repo_root();
    let mut files = Vec::new();
    for dir in ROOTS {
        rust_sources(&root.join(dir), &mut files);
    }
    assert!(files.len() > 100, "found only {} source files under {ROOTS:?}", files.len());
    let mut over: Vec<(usize, String)> = files
        .iter()
        .filter_map(|f| {
            let text = std::fs::read_to_string(f).unwrap_or_else(|e| panic!("{}: {e}", f.display()));
            let n = lines_outside_test_modules(&text);
            (n > MAX_LINES).then(|| (n, f.strip_prefix(&root).unwrap_or(f).display().to_string()))
        })
        .collect();
    over.sort();
    assert!(over.is_empty(), "over {MAX_LINES} lines outside their tests (split them by concept): {over:?}");
}
