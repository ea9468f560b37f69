//! The user documentation kept by its rules (scripts/check_docs.py): README length and test
//! command, no tracker numbers, tables only where a script writes them, links and anchors that
//! resolve, no citation of a contract outside the repository.

use std::path::Path;
use std::process::Command;

#[test]
fn the_docs_keep_their_rules() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).parent().expect("tests/ sits in the workspace");
    let out = Command::new("python3")
        .arg("scripts/check_docs.py")
        .current_dir(root)
        .output()
        .expect("python3 runs scripts/check_docs.py (the machine image has it)");
    assert!(
        out.status.success(),
        "scripts/check_docs.py found problems:\n{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
}
