//! No import circle inside core: neither among its top-level groups (config, control, design,
//! estimation, identification, model, simulation, trajectory) nor among its files, and a small
//! public root. The graph is drawn from core's own paths (`module_graph`).

mod module_graph;

use std::path::Path;

use module_graph::{cycles, Graph};

fn sources(root: &Path) -> Vec<(String, String)> {
    fn walk(dir: &Path, root: &Path, out: &mut Vec<(String, String)>) {
        let mut entries: Vec<_> = std::fs::read_dir(dir).expect("read core/src").map(|e| e.expect("entry").path()).collect();
        entries.sort();
        for path in entries {
            if path.is_dir() {
                walk(&path, root, out);
            } else if path.extension().is_some_and(|e| e == "rs") {
                let name = path.strip_prefix(root).expect("under src").to_string_lossy().replace('\\', "/");
                out.push((name, std::fs::read_to_string(&path).expect("read source")));
            }
        }
    }
    let mut out = Vec::new();
    walk(root, root, &mut out);
    out
}

fn core_graph() -> Graph {
    Graph::new(&sources(&Path::new(env!("CARGO_MANIFEST_DIR")).join("src")))
}

#[test]
fn no_circle_among_the_groups() {
    let edges = core_graph().group_edges();
    for group in ["config", "control", "design", "estimation", "model", "simulation", "trajectory"] {
        assert!(edges.contains_key(group), "group {group} missing from the graph: {edges:?}");
    }
    let found = cycles(&edges);
    assert!(found.is_empty(), "import circles among core's groups: {found:?}\nthe graph: {edges:#?}");
}

#[test]
fn no_circle_among_the_files() {
    let edges = core_graph().file_edges();
    let found = cycles(&edges);
    let detail: Vec<String> = found
        .iter()
        .flatten()
        .map(|f| format!("{f} -> {:?}", edges[f].iter().filter(|t| found.iter().any(|c| c.contains(t) && c.contains(f))).collect::<Vec<_>>()))
        .collect();
    assert!(found.is_empty(), "import circles among core's files: {found:?}\n{}", detail.join("\n"));
}

#[test]
fn the_root_keeps_a_small_public_surface() {
    let lib = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("src/lib.rs")).expect("lib.rs");
    let public = lib.lines().filter(|l| l.trim_start().starts_with("pub mod ")).count();
    assert!((1..=12).contains(&public), "core's root lists {public} public modules (at most 12)");
}

fn files(list: &[(&str, &str)]) -> Vec<(String, String)> {
    list.iter().map(|(f, t)| (f.to_string(), t.to_string())).collect()
}

#[test]
fn the_checker_follows_re_exports_to_the_defining_file_and_finds_circles() {
    // b uses a's item through the root's re-export: b -> a, not b -> lib; a's test module and its
    // comment are not edges.
    let g = Graph::new(&files(&[
        ("lib.rs", "pub mod a;\npub mod b;\npub use self::a::Thing;\n"),
        ("a.rs", "pub struct Thing;\n// crate::b::Other\n#[cfg(test)]\nmod tests {\n    use crate::b::Other;\n}\n"),
        ("b/mod.rs", "use crate::Thing;\nmod inner;\npub use self::inner::Other;\n"),
        ("b/inner.rs", "pub struct Other(super::super::a::Thing);\n"),
    ]));
    let edges = g.file_edges();
    assert_eq!(edges["b/mod.rs"].iter().collect::<Vec<_>>(), ["a.rs"]);
    assert_eq!(edges["b/inner.rs"].iter().collect::<Vec<_>>(), ["a.rs"]);
    assert!(edges["a.rs"].is_empty(), "{edges:?}");
    // The root only re-exports a's item (a facade): no edge of its own.
    assert!(edges["lib.rs"].is_empty(), "{edges:?}");
    assert!(cycles(&edges).is_empty() && cycles(&g.group_edges()).is_empty());
    // a now uses b's item inline: a circle between the files and between the groups.
    let g = Graph::new(&files(&[
        ("lib.rs", "pub mod a;\npub mod b;\n"),
        ("a.rs", "pub struct Thing(crate::b::Other);\n"),
        ("b/mod.rs", "mod inner;\npub use self::inner::Other;\n"),
        ("b/inner.rs", "use crate::a::{self as top, Thing};\npub struct Other;\n"),
    ]));
    assert_eq!(cycles(&g.file_edges()), [vec!["a.rs".to_string(), "b/inner.rs".to_string()]]);
    assert_eq!(cycles(&g.group_edges()), [vec!["a".to_string(), "b".to_string()]]);
}
