//! The module graph of a crate's sources, read from its files, and the import circles in it.
//!
//! A module is a file: `src/x.rs` or `src/x/mod.rs` is `x`, `src/x/y.rs` is `x::y`; the crate
//! root (`lib.rs`, `main.rs`) is the empty path. A file refers to a module when its code names a
//! path `crate::a::b`, `super::a` or `self::a` (also inside `use ...::{a, b::c}` groups); the
//! reference goes to the longest module prefix of that path. Comments and everything from a
//! `#[cfg(test)]` line on (the unit tests at the end of a file) are not read.
//!
//! An import circle: among the children of one module (the crate root's children are the
//! top-level modules), each child stands for itself and all its descendants, and those children
//! refer to each other round a loop. A child naming its own ancestors is not a circle (the
//! `use super::Item` of a submodule).

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// A module path, `["faults", "spec"]`; the crate root is empty.
pub type ModPath = Vec<String>;

/// The modules of one crate and which modules each refers to.
#[derive(Debug, Default)]
pub struct ModGraph {
    /// Module → the modules its code names, with the file that names them.
    pub refs: BTreeMap<ModPath, BTreeSet<ModPath>>,
    /// Module → its file.
    pub files: BTreeMap<ModPath, PathBuf>,
}

/// Reads every `.rs` file under `src` (not `src/bin`, whose files are crates of their own).
pub fn read_crate(src: &Path) -> std::io::Result<ModGraph> {
    let mut files = Vec::new();
    collect(src, src, &mut files)?;
    let mut g = ModGraph::default();
    for (path, module) in &files {
        g.files.insert(module.clone(), path.clone());
        g.refs.entry(module.clone()).or_default();
    }
    let mut texts = Vec::new();
    let mut reexports: BTreeMap<ModPath, ModPath> = BTreeMap::new();
    for (path, module) in &files {
        let text = std::fs::read_to_string(path)?;
        for (name, origin) in reexports_of(&text, module) {
            reexports.insert(name, origin);
        }
        texts.push(text);
    }
    for ((_, module), text) in files.iter().zip(&texts) {
        for target in references(text, module) {
            let target = through_reexports(&reexports, &g.files, target);
            let resolved = longest_module(&g.files, &target);
            if resolved != *module {
                g.refs.get_mut(module).expect("inserted").insert(resolved);
            }
        }
    }
    Ok(g)
}

fn collect(root: &Path, dir: &Path, out: &mut Vec<(PathBuf, ModPath)>) -> std::io::Result<()> {
    let mut entries: Vec<_> = std::fs::read_dir(dir)?.collect::<Result<_, _>>()?;
    entries.sort_by_key(|e| e.path());
    for e in entries {
        let p = e.path();
        if p.is_dir() {
            if dir == root && p.file_name().is_some_and(|f| f == "bin") {
                continue;
            }
            collect(root, &p, out)?;
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push((p.clone(), module_of(root, &p)));
        }
    }
    Ok(())
}

fn module_of(root: &Path, file: &Path) -> ModPath {
    let rel = file.strip_prefix(root).unwrap_or(file);
    let mut parts: Vec<String> = rel
        .components()
        .map(|c| c.as_os_str().to_string_lossy().into_owned())
        .collect();
    let last = parts.pop().unwrap_or_default();
    let stem = last.trim_end_matches(".rs");
    if !(stem == "mod" || (parts.is_empty() && (stem == "lib" || stem == "main"))) {
        parts.push(stem.to_string());
    }
    parts
}

fn longest_module(files: &BTreeMap<ModPath, PathBuf>, path: &[String]) -> ModPath {
    (0..=path.len())
        .rev()
        .map(|n| path[..n].to_vec())
        .find(|p| files.contains_key(p))
        .unwrap_or_default()
}

/// `pub use` items of a module: `[module.., Name]` → the path it names (`pub use x::Name;`,
/// `pub use crate::x::{A, B}`), so that `crate::Name` resolves to where `Name` is defined.
fn reexports_of(text: &str, module: &[String]) -> Vec<(ModPath, ModPath)> {
    let code = code_of(text);
    let mut out = Vec::new();
    for stmt in code.split(';') {
        let s = stmt.trim();
        let Some(rest) = s.strip_prefix("pub use ") else {
            continue;
        };
        let rest = rest.trim();
        // make the path absolute: crate::.., self::.., super::.., or relative to this module
        let (prefix, tail): (ModPath, &str) = if let Some(r) = rest.strip_prefix("crate::") {
            (Vec::new(), r)
        } else if let Some(r) = rest.strip_prefix("self::") {
            (module.to_vec(), r)
        } else if let Some(r) = rest.strip_prefix("super::") {
            (module[..module.len().saturating_sub(1)].to_vec(), r)
        } else {
            (module.to_vec(), rest)
        };
        let (paths, _) = parse_tail(tail, 0);
        for p in paths {
            let Some(name) = p.last() else { continue };
            let mut origin = prefix.clone();
            origin.extend(p.iter().cloned());
            let mut alias = module.to_vec();
            alias.push(name.clone());
            if alias != origin {
                out.push((alias, origin));
            }
        }
    }
    out
}

/// `target` with a re-exported prefix replaced by the path it re-exports (a few hops at most).
fn through_reexports(
    reexports: &BTreeMap<ModPath, ModPath>,
    files: &BTreeMap<ModPath, PathBuf>,
    mut target: ModPath,
) -> ModPath {
    for _ in 0..4 {
        let m = longest_module(files, &target);
        if m.len() >= target.len() {
            return target;
        }
        let alias: ModPath = target[..m.len() + 1].to_vec();
        match reexports.get(&alias) {
            Some(origin) => {
                let mut t = origin.clone();
                t.extend(target[m.len() + 1..].iter().cloned());
                target = t;
            }
            None => return target,
        }
    }
    target
}

/// The code of a file without comments and without its `#[cfg(test)]` tail.
fn code_of(text: &str) -> String {
    let mut out = String::new();
    for line in text.lines() {
        if line.trim_start().starts_with("#[cfg(test)]") {
            break;
        }
        let code = match line.find("//") {
            Some(i) => &line[..i],
            None => line,
        };
        out.push_str(code);
        out.push('\n');
    }
    out
}

/// Absolute module paths (possibly with item names at the end) that a file's code names.
pub fn references(text: &str, module: &[String]) -> Vec<ModPath> {
    let code = code_of(text);
    let b = code.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let starts_word = i == 0 || !(b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'_');
        let base = ["crate::", "super::", "self::"]
            .into_iter()
            .find(|k| starts_word && b[i..].starts_with(k.as_bytes()));
        let Some(k) = base else {
            i += 1;
            continue;
        };
        // `self` in module `a::b` (file a/b.rs or a/b/mod.rs) is `a::b`; `super` is `a`.
        let here: ModPath = module.to_vec();
        let mut prefix = match k {
            "crate::" => Vec::new(),
            "self::" => here,
            _ => {
                let mut p = here;
                p.pop();
                p
            }
        };
        i += k.len();
        // more `super::` hops
        while b[i..].starts_with(b"super::") {
            prefix.pop();
            i += "super::".len();
        }
        let (paths, next) = parse_tail(&code, i);
        for p in paths {
            let mut full = prefix.clone();
            full.extend(p);
            out.push(full);
        }
        i = next.max(i + 1);
    }
    out
}

/// Parses `a::b::c` or `{a::b, c::{d, e}}` from `i`; returns the paths and where it stopped.
fn parse_tail(code: &str, mut i: usize) -> (Vec<ModPath>, usize) {
    let b = code.as_bytes();
    if i < b.len() && b[i] == b'{' {
        let mut depth = 0usize;
        let start = i + 1;
        let mut end = start;
        for (j, &c) in b.iter().enumerate().skip(i) {
            match c {
                b'{' => depth += 1,
                b'}' => {
                    depth -= 1;
                    if depth == 0 {
                        end = j;
                        break;
                    }
                }
                _ => {}
            }
        }
        let inner = &code[start..end];
        let mut paths = Vec::new();
        for item in split_top(inner) {
            let item = item.trim();
            if item.is_empty() || item == "self" || item == "*" {
                continue;
            }
            let (sub, _) = parse_tail(item, 0);
            paths.extend(sub);
        }
        return (paths, end + 1);
    }
    let mut path = Vec::new();
    loop {
        let s = i;
        while i < b.len() && (b[i].is_ascii_alphanumeric() || b[i] == b'_') {
            i += 1;
        }
        if s == i {
            break;
        }
        path.push(code[s..i].to_string());
        if b[i..].starts_with(b"::") {
            i += 2;
            if i < b.len() && b[i] == b'{' {
                let (sub, next) = parse_tail(code, i);
                return (
                    sub.into_iter()
                        .map(|p| path.iter().cloned().chain(p).collect())
                        .collect(),
                    next,
                );
            }
        } else {
            break;
        }
    }
    (vec![path], i)
}

fn split_top(s: &str) -> Vec<&str> {
    let mut out = Vec::new();
    let mut depth = 0usize;
    let mut start = 0;
    for (j, c) in s.char_indices() {
        match c {
            '{' => depth += 1,
            '}' => depth = depth.saturating_sub(1),
            ',' if depth == 0 => {
                out.push(&s[start..j]);
                start = j + 1;
            }
            _ => {}
        }
    }
    out.push(&s[start..]);
    out
}

/// Every import circle of the graph, each as the loop of sibling modules, e.g.
/// `["run", "transport", "run"]`, with the parent they are children of first: `("", [...])`.
pub fn circles(g: &ModGraph) -> Vec<(String, Vec<String>)> {
    let mut found = Vec::new();
    let parents: BTreeSet<ModPath> = g
        .files
        .keys()
        .filter(|m| !m.is_empty())
        .map(|m| m[..m.len() - 1].to_vec())
        .collect();
    for parent in parents {
        let child_of = |m: &ModPath| -> Option<String> {
            (m.len() > parent.len() && m[..parent.len()] == parent[..])
                .then(|| m[parent.len()].clone())
        };
        let mut edges: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
        for (from, tos) in &g.refs {
            let Some(a) = child_of(from) else { continue };
            for to in tos {
                if let Some(bb) = child_of(to) {
                    if a != bb {
                        edges.entry(a.clone()).or_default().insert(bb);
                    }
                }
            }
        }
        for cycle in find_cycles(&edges) {
            found.push((parent.join("::"), cycle));
        }
    }
    found
}

/// One loop per strongly connected group of more than one node (Tarjan), as a path.
fn find_cycles(edges: &BTreeMap<String, BTreeSet<String>>) -> Vec<Vec<String>> {
    let mut out = Vec::new();
    let nodes: Vec<&String> = edges.keys().collect();
    let mut done: BTreeSet<String> = BTreeSet::new();
    for start in nodes {
        if done.contains(start) {
            continue;
        }
        if let Some(path) = loop_through(edges, start) {
            for n in &path {
                done.insert(n.clone());
            }
            out.push(path);
        }
    }
    out
}

/// A shortest path from `start` back to itself, if there is one (breadth first).
fn loop_through(edges: &BTreeMap<String, BTreeSet<String>>, start: &String) -> Option<Vec<String>> {
    let mut prev: BTreeMap<String, String> = BTreeMap::new();
    let mut queue = std::collections::VecDeque::new();
    queue.push_back(start.clone());
    while let Some(n) = queue.pop_front() {
        for m in edges.get(&n).into_iter().flatten() {
            if m == start {
                let mut path = vec![start.clone()];
                let mut cur = n.clone();
                while cur != *start {
                    path.push(cur.clone());
                    cur = prev[&cur].clone();
                }
                path[1..].reverse();
                path.push(start.clone());
                return Some(path);
            }
            if !prev.contains_key(m) {
                prev.insert(m.clone(), n.clone());
                queue.push_back(m.clone());
            }
        }
    }
    None
}
