//! The module graph of a crate's sources, drawn from its own `crate::` / `super::` / `self::`
//! paths (in `use` declarations and inline), to find import circles.
//!
//! A path is followed to the file that defines the item it names: through modules, and through
//! `use` bindings (a re-export, or a parent's private import a child reaches by `super::`), so a
//! child reaching a sibling through its parent's re-export depends on the sibling, not on the
//! parent. `mod x;` declarations are not edges (a parent declaring a child does not use it), nor
//! is a `pub use` of a name the file itself never uses (a facade: its users depend on the item,
//! and are resolved to it); `#[cfg(test)] mod ... { }` blocks are left out: tests may reach anywhere.

use std::collections::{BTreeMap, BTreeSet};

/// A module path from the crate root (`[]` is `lib.rs`).
pub type ModPath = Vec<String>;

#[derive(Debug, Default)]
struct Module {
    file: String,
    /// Names defined here (items and child modules).
    defined: BTreeSet<String>,
    /// Names bound by `use` here, to the absolute path they bind.
    bound: BTreeMap<String, ModPath>,
    /// Modules glob-imported here (`use x::*`).
    globs: Vec<ModPath>,
    /// Every crate-relative path this file names, made absolute.
    paths: Vec<ModPath>,
}

/// The sources of a crate: (path of the file under `src/`, text).
#[derive(Debug)]
pub struct Graph {
    modules: BTreeMap<ModPath, Module>,
}

/// `a/b/mod.rs` and `a/b.rs` are module `[a, b]`; `lib.rs` is the root.
fn module_of(file: &str) -> ModPath {
    let stem = file.trim_end_matches(".rs");
    let mut parts: ModPath = stem.split('/').map(str::to_string).collect();
    if matches!(parts.last().map(String::as_str), Some("mod") | Some("lib")) {
        parts.pop();
    }
    parts
}

/// `text` without comments, string literals and `#[cfg(test)] mod x { .. }` blocks.
fn strip(text: &str) -> String {
    let b = text.as_bytes();
    let mut out = String::with_capacity(text.len());
    let mut i = 0;
    while i < b.len() {
        if b[i..].starts_with(b"//") {
            while i < b.len() && b[i] != b'\n' {
                i += 1;
            }
        } else if b[i..].starts_with(b"/*") {
            i = text[i + 2..].find("*/").map_or(b.len(), |e| i + 2 + e + 2);
        } else if b[i] == b'"' {
            i += 1;
            while i < b.len() && b[i] != b'"' {
                i += if b[i] == b'\\' { 2 } else { 1 };
            }
            i += 1;
            out.push_str("\"\"");
        } else if b[i..].starts_with(b"#[cfg(test)]") {
            // The attributed item: to its matching brace, or to its `;`.
            let mut depth = 0usize;
            while i < b.len() {
                match b[i] {
                    b'{' => depth += 1,
                    b'}' => {
                        depth -= 1;
                        if depth == 0 {
                            i += 1;
                            break;
                        }
                    }
                    b';' if depth == 0 => {
                        i += 1;
                        break;
                    }
                    _ => {}
                }
                i += 1;
            }
        } else {
            let c = text[i..].chars().next().unwrap_or(' ');
            out.push(c);
            i += c.len_utf8();
        }
    }
    out
}

fn tokens(text: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut word = String::new();
    let mut chars = text.chars().peekable();
    while let Some(c) = chars.next() {
        if c.is_alphanumeric() || c == '_' {
            word.push(c);
            continue;
        }
        if !word.is_empty() {
            out.push(std::mem::take(&mut word));
        }
        if c == ':' && chars.peek() == Some(&':') {
            chars.next();
            out.push("::".into());
        } else if !c.is_whitespace() {
            out.push(c.to_string());
        }
    }
    if !word.is_empty() {
        out.push(word);
    }
    out
}

/// The bindings of one use tree starting at `toks[*at]`, under `prefix`: (bound name or `*`, path,
/// whether public: set by the caller).
fn use_tree(toks: &[String], at: &mut usize, prefix: ModPath, out: &mut Vec<(String, ModPath, bool)>) {
    let mut path = prefix;
    while *at < toks.len() {
        let t = toks[*at].as_str();
        match t {
            "::" => *at += 1,
            "{" => {
                *at += 1;
                while *at < toks.len() && toks[*at] != "}" {
                    use_tree(toks, at, path.clone(), out);
                    if toks.get(*at).map(String::as_str) == Some(",") {
                        *at += 1;
                    }
                }
                *at += 1;
                return;
            }
            "*" => {
                *at += 1;
                out.push(("*".into(), path, false));
                return;
            }
            "," | "}" | ";" => break,
            "as" => {
                let alias = toks.get(*at + 1).cloned().unwrap_or_default();
                *at += 2;
                out.push((alias, path, false));
                return;
            }
            "self" if !path.is_empty() => *at += 1,
            word => {
                path.push(word.to_string());
                *at += 1;
            }
        }
    }
    if let Some(last) = path.last() {
        out.push((last.clone(), path.clone(), false));
    }
}

impl Graph {
    pub fn new(files: &[(String, String)]) -> Graph {
        let mut modules: BTreeMap<ModPath, Module> = BTreeMap::new();
        for (file, text) in files {
            let me = module_of(file);
            let toks = tokens(&strip(text));
            let mut m = Module { file: file.clone(), ..Module::default() };
            let mut uses = Vec::new();
            // Words outside `use` declarations: what the file's own code names.
            let mut named: BTreeSet<String> = BTreeSet::new();
            let mut i = 0;
            while i < toks.len() {
                let t = toks[i].as_str();
                let next = toks.get(i + 1).cloned().unwrap_or_default();
                match t {
                    "struct" | "enum" | "fn" | "const" | "static" | "type" | "trait" | "mod" | "union" | "macro_rules" => {
                        let name = if t == "macro_rules" { toks.get(i + 2).cloned().unwrap_or_default() } else { next };
                        m.defined.insert(name);
                        named.insert(t.to_string());
                        i += 1;
                    }
                    "use" => {
                        let public = i > 0 && (toks[i - 1] == "pub" || toks[i - 1] == ")");
                        i += 1;
                        let from = uses.len();
                        use_tree(&toks, &mut i, Vec::new(), &mut uses);
                        for u in &mut uses[from..] {
                            u.2 = public;
                        }
                    }
                    "crate" | "super" | "self" if next == "::" => {
                        let mut path = vec![t.to_string()];
                        i += 1;
                        while toks.get(i).map(String::as_str) == Some("::") && toks.get(i + 1).is_some_and(|w| w.chars().all(|c| c.is_alphanumeric() || c == '_')) {
                            path.push(toks[i + 1].clone());
                            i += 2;
                        }
                        m.paths.push(path);
                    }
                    word => {
                        named.insert(word.to_string());
                        i += 1;
                    }
                }
            }
            for (name, path, public) in uses {
                if !public || named.contains(&name) || name == "*" {
                    m.paths.push(path.clone());
                }
                if name == "*" {
                    m.globs.push(path);
                } else {
                    m.bound.insert(name, path);
                }
            }
            modules.insert(me, m);
        }
        // Relative paths made absolute, now that every module is known.
        let known: BTreeSet<ModPath> = modules.keys().cloned().collect();
        for (me, m) in modules.iter_mut() {
            let abs = |p: &ModPath| absolute(me, p, &known);
            m.paths = m.paths.iter().filter_map(abs).collect();
            m.globs = m.globs.iter().filter_map(abs).collect();
            m.bound = std::mem::take(&mut m.bound).into_iter().filter_map(|(k, p)| abs(&p).map(|p| (k, p))).collect();
        }
        Graph { modules }
    }

    /// The file defining what `path` names (its longest known module when it names no item).
    fn target(&self, path: &[String], depth: usize) -> Option<String> {
        let mut at: ModPath = Vec::new();
        for (i, seg) in path.iter().enumerate() {
            let mut child = at.clone();
            child.push(seg.clone());
            if self.modules.contains_key(&child) {
                at = child;
                continue;
            }
            let m = self.modules.get(&at)?;
            if m.defined.contains(seg) {
                return Some(m.file.clone());
            }
            if depth < 16 {
                let rest = &path[i + 1..];
                if let Some(bound) = m.bound.get(seg) {
                    return self.target(&[bound.as_slice(), rest].concat(), depth + 1);
                }
                for glob in &m.globs {
                    let mut p = glob.clone();
                    p.push(seg.clone());
                    if let Some(f) = self.target(&[p.as_slice(), rest].concat(), depth + 1) {
                        return Some(f);
                    }
                }
            }
            return Some(m.file.clone());
        }
        self.modules.get(&at).map(|m| m.file.clone())
    }

    /// File → the files it uses.
    pub fn file_edges(&self) -> BTreeMap<String, BTreeSet<String>> {
        self.modules
            .values()
            .map(|m| {
                let targets = m.paths.iter().filter_map(|p| self.target(p, 0)).filter(|t| *t != m.file).collect();
                (m.file.clone(), targets)
            })
            .collect()
    }

    /// Top-level group (`config`, `design`, ...) → the groups its files use.
    pub fn group_edges(&self) -> BTreeMap<String, BTreeSet<String>> {
        let group = |f: &str| module_of(f).first().cloned();
        let mut out: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
        for (from, tos) in self.file_edges() {
            let Some(g) = group(&from) else { continue };
            let entry = out.entry(g.clone()).or_default();
            entry.extend(tos.iter().filter_map(|t| group(t)).filter(|t| *t != g));
        }
        out
    }
}

/// `p` from module `me` as a path from the root; None for another crate's path.
fn absolute(me: &ModPath, p: &ModPath, known: &BTreeSet<ModPath>) -> Option<ModPath> {
    let (first, rest) = p.split_first()?;
    let mut base = match first.as_str() {
        "crate" => Vec::new(),
        "self" => me.clone(),
        "super" => me[..me.len().saturating_sub(1)].to_vec(),
        // 2018 paths: a child module of this one named without `self::`.
        child if known.contains(&[me.as_slice(), &[child.to_string()]].concat()) => {
            let mut b = me.clone();
            b.push(child.to_string());
            b
        }
        _ => return None,
    };
    let mut rest = rest;
    while let Some(("super", tail)) = rest.split_first().map(|(h, t)| (h.as_str(), t)) {
        base.pop();
        rest = tail;
    }
    base.extend(rest.iter().cloned());
    Some(base)
}

/// The circles of `edges`: its strongly connected components of more than one node.
pub fn cycles(edges: &BTreeMap<String, BTreeSet<String>>) -> Vec<Vec<String>> {
    // Tarjan's algorithm, iterating over the nodes in order so the report is stable.
    struct Walk<'a> {
        edges: &'a BTreeMap<String, BTreeSet<String>>,
        index: BTreeMap<&'a str, usize>,
        low: BTreeMap<&'a str, usize>,
        stack: Vec<&'a str>,
        found: Vec<Vec<String>>,
    }
    impl<'a> Walk<'a> {
        fn visit(&mut self, v: &'a str) {
            let i = self.index.len();
            self.index.insert(v, i);
            self.low.insert(v, i);
            self.stack.push(v);
            for w in self.edges.get(v).into_iter().flatten() {
                if !self.index.contains_key(w.as_str()) {
                    self.visit(w);
                    let lw = self.low[w.as_str()];
                    self.low.insert(v, self.low[v].min(lw));
                } else if self.stack.contains(&w.as_str()) {
                    let iw = self.index[w.as_str()];
                    self.low.insert(v, self.low[v].min(iw));
                }
            }
            if self.low[v] == self.index[v] {
                let mut component = Vec::new();
                while let Some(w) = self.stack.pop() {
                    component.push(w.to_string());
                    if w == v {
                        break;
                    }
                }
                if component.len() > 1 {
                    component.sort();
                    self.found.push(component);
                }
            }
        }
    }
    let mut walk = Walk { edges, index: BTreeMap::new(), low: BTreeMap::new(), stack: Vec::new(), found: Vec::new() };
    for v in edges.keys() {
        if !walk.index.contains_key(v.as_str()) {
            walk.visit(v);
        }
    }
    walk.found
}
