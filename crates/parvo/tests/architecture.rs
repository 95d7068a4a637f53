//! The import rules of docs/architecture.md, checked on the source text:
//!
//! - the library's top-level modules form layers, and a module imports only
//!   modules of its own layer or below (`LAYERS`);
//! - there is no import cycle between top-level modules, nor between the files
//!   of one folder (`pub use` re-exports in a `mod.rs` are the module's
//!   surface, not a dependency, and are not counted);
//! - no source file of the library, the CLI, the bindings or the Python layer
//!   is over 1,000 lines (test files aside).
//!
//! Imports are read from `use crate::…`, `use super::…` statements (with
//! nested braces) and from `crate::…`/`super::…` paths in code, after
//! comments, strings and `#[cfg(test)]` modules are removed.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// The library's layers, lowest first. A module may import modules of its
/// own layer or of lower layers only.
const LAYERS: &[(&str, &[&str])] = &[
    (
        "foundation",
        &["error", "math", "cpu", "color", "camera", "output"],
    ),
    (
        "images and textures",
        &[
            "image", "io", "sampling", "mipmap", "tiled", "sampler", "noise", "texture", "compare",
        ],
    ),
    (
        "surfaces",
        &[
            "geometry",
            "raster",
            "tangent",
            "material",
            "light",
            "shading",
            "displace",
            "normalmap",
        ],
    ),
    ("assets", &["assets"]),
    ("scene", &["scene"]),
    ("renderer", &["render"]),
    ("batch", &["batch"]),
];

/// Longest source file, in lines.
const MAX_LINES: usize = 1000;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn files_with_ext(dir: &Path, ext: &str, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    let mut entries: Vec<_> = entries.flatten().map(|e| e.path()).collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            if p.file_name().is_some_and(|n| n == "target" || n == "tests") {
                continue;
            }
            files_with_ext(&p, ext, out);
        } else if p.extension().is_some_and(|e| e == ext) {
            out.push(p);
        }
    }
}

/// Is this a test file (a `tests.rs` or `tests/` module, a `test_*.py`)?
fn is_test_file(p: &Path) -> bool {
    let name = p.file_name().unwrap().to_string_lossy();
    name == "tests.rs" || name.starts_with("test_") || name == "conftest.py"
}

/// The source text without comments, string/char literals and
/// `#[cfg(test)]` items (replaced by spaces, so line structure survives).
fn strip(src: &str) -> String {
    let b = src.as_bytes();
    let mut out = String::with_capacity(src.len());
    let mut i = 0;
    while i < b.len() {
        let c = b[i];
        if c == b'/' && b.get(i + 1) == Some(&b'/') {
            while i < b.len() && b[i] != b'\n' {
                i += 1;
            }
        } else if c == b'/' && b.get(i + 1) == Some(&b'*') {
            let mut depth = 0;
            while i < b.len() {
                if b[i] == b'/' && b.get(i + 1) == Some(&b'*') {
                    depth += 1;
                    i += 2;
                } else if b[i] == b'*' && b.get(i + 1) == Some(&b'/') {
                    depth -= 1;
                    i += 2;
                    if depth == 0 {
                        break;
                    }
                } else {
                    i += 1;
                }
            }
            out.push(' ');
        } else if c == b'r' && matches!(b.get(i + 1), Some(b'"') | Some(b'#')) && {
            // A raw string r"…" or r#"…"#.
            let mut j = i + 1;
            while b.get(j) == Some(&b'#') {
                j += 1;
            }
            b.get(j) == Some(&b'"') && (i == 0 || !(b[i - 1].is_ascii_alphanumeric()))
        } {
            let mut j = i + 1;
            let mut hashes = 0;
            while b[j] == b'#' {
                hashes += 1;
                j += 1;
            }
            j += 1;
            loop {
                if j >= b.len() {
                    break;
                }
                if b[j] == b'"' && (0..hashes).all(|k| b.get(j + 1 + k) == Some(&b'#')) {
                    j += 1 + hashes;
                    break;
                }
                j += 1;
            }
            out.push_str("\"\"");
            i = j;
        } else if c == b'"' {
            i += 1;
            while i < b.len() && b[i] != b'"' {
                if b[i] == b'\\' {
                    i += 1;
                }
                i += 1;
            }
            i += 1;
            out.push_str("\"\"");
        } else if c == b'\'' && (b.get(i + 2) == Some(&b'\'') || (b.get(i + 1) == Some(&b'\\'))) {
            // A char literal ('a', '\n', '\u{..}'); lifetimes have no closing quote.
            let mut j = i + 1;
            if b[j] == b'\\' {
                j += 1;
                while j < b.len() && b[j] != b'\'' {
                    j += 1;
                }
            } else {
                j += 1;
            }
            i = j + 1;
            out.push_str("' '");
        } else {
            out.push(c as char);
            i += 1;
        }
    }
    remove_test_items(&out)
}

/// Removes every item that follows `#[cfg(test)]` (a `mod tests { … }` block,
/// a `mod tests;` line or a single item).
fn remove_test_items(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    let mut rest = s;
    while let Some(at) = rest.find("#[cfg(test)]") {
        out.push_str(&rest[..at]);
        let after = &rest[at + "#[cfg(test)]".len()..];
        // The item ends at the first `;` before any `{`, or at the brace that
        // closes the first `{`.
        let b = after.as_bytes();
        let mut i = 0;
        let mut depth = 0;
        while i < b.len() {
            match b[i] {
                b';' if depth == 0 => {
                    i += 1;
                    break;
                }
                b'{' => depth += 1,
                b'}' => {
                    depth -= 1;
                    if depth == 0 {
                        i += 1;
                        break;
                    }
                }
                _ => {}
            }
            i += 1;
        }
        rest = &after[i.min(after.len())..];
    }
    out.push_str(rest);
    out
}

/// A `use` tree's leaf paths: `crate::{a::X, b::{Y, Z}}` gives
/// `crate::a::X`, `crate::b::Y`, `crate::b::Z`.
fn expand_use(tree: &str) -> Vec<String> {
    let tree = tree.replace(" as ", "@");
    let tree: String = tree.chars().filter(|c| !c.is_whitespace()).collect();
    let mut out = Vec::new();
    expand_into("", &tree, &mut out);
    out
}

fn expand_into(prefix: &str, tree: &str, out: &mut Vec<String>) {
    if let Some(open) = tree.find('{') {
        let head = &tree[..open];
        let inner = &tree[open + 1..tree.rfind('}').unwrap_or(tree.len())];
        let mut depth = 0;
        let mut start = 0;
        for (i, c) in inner.char_indices() {
            match c {
                '{' => depth += 1,
                '}' => depth -= 1,
                ',' if depth == 0 => {
                    expand_into(&format!("{prefix}{head}"), &inner[start..i], out);
                    start = i + 1;
                }
                _ => {}
            }
        }
        if start < inner.len() {
            expand_into(&format!("{prefix}{head}"), &inner[start..], out);
        }
    } else if !tree.is_empty() {
        let path = tree.split('@').next().unwrap_or(tree);
        out.push(format!("{prefix}{path}"));
    }
}

/// One file's module path (`["render", "setup"]` for `render/setup.rs`).
fn module_path(src_dir: &Path, file: &Path) -> Vec<String> {
    let rel = file.strip_prefix(src_dir).unwrap();
    let mut parts: Vec<String> = rel
        .iter()
        .map(|p| p.to_string_lossy().into_owned())
        .collect();
    let last = parts.pop().unwrap();
    let stem = last.trim_end_matches(".rs");
    if stem != "mod" && stem != "lib" {
        parts.push(stem.to_string());
    }
    parts
}

/// Import statements and inline paths of a stripped file, as
/// (is a `pub use` re-export, path).
fn imports(stripped: &str) -> Vec<(bool, String)> {
    let mut out = Vec::new();
    let b = stripped.as_bytes();
    let is_ident = |c: u8| c.is_ascii_alphanumeric() || c == b'_';
    let mut i = 0;
    while i < b.len() {
        let word_start = i == 0 || !is_ident(b[i - 1]);
        if word_start && stripped[i..].starts_with("use ") {
            let end = stripped[i..].find(';').map_or(b.len(), |e| i + e);
            let tree = &stripped[i + 4..end];
            // `pub use` / `pub(crate) use` / `pub(super) use`.
            let line_start = stripped[..i].rfind('\n').map_or(0, |p| p + 1);
            let reexport = stripped[line_start..i].trim_start().starts_with("pub");
            for p in expand_use(tree) {
                if p.starts_with("crate::") || p.starts_with("super::") || p.starts_with("self::") {
                    out.push((reexport, p));
                }
            }
            i = end;
            continue;
        }
        if word_start
            && (stripped[i..].starts_with("crate::") || stripped[i..].starts_with("super::"))
        {
            let mut j = i;
            while j < b.len() && (is_ident(b[j]) || b[j] == b':') {
                j += 1;
            }
            out.push((false, stripped[i..j].trim_end_matches(':').to_string()));
            i = j;
            continue;
        }
        i += 1;
    }
    out
}

/// The file a path resolves to: the longest prefix of it that is a module.
fn resolve(
    from: &[String],
    from_is_dir_module: bool,
    path: &str,
    modules: &BTreeSet<Vec<String>>,
) -> Option<Vec<String>> {
    let segs: Vec<&str> = path.split("::").filter(|s| !s.is_empty()).collect();
    let mut base: Vec<String> = Vec::new();
    let mut k = 0;
    match segs.first().copied() {
        Some("crate") => k = 1,
        Some("super") | Some("self") => {
            // `self` is the file's module; `super` its parent. A `mod.rs`
            // (or lib.rs) is its folder's module.
            let mut m = from.to_vec();
            let _ = from_is_dir_module;
            while k < segs.len() && (segs[k] == "super" || segs[k] == "self") {
                if segs[k] == "super" {
                    m.pop();
                }
                k += 1;
            }
            base = m;
        }
        _ => return None,
    }
    let mut best = base.clone();
    let mut cur = base;
    for s in &segs[k..] {
        cur.push(s.to_string());
        if modules.contains(&cur) {
            best = cur.clone();
        } else {
            break;
        }
    }
    Some(best)
}

/// A cycle in `graph`, if any, as the list of its nodes.
fn find_cycle(graph: &BTreeMap<String, BTreeSet<String>>) -> Option<Vec<String>> {
    fn visit(
        n: &str,
        graph: &BTreeMap<String, BTreeSet<String>>,
        state: &mut BTreeMap<String, u8>,
        stack: &mut Vec<String>,
    ) -> Option<Vec<String>> {
        state.insert(n.to_string(), 1);
        stack.push(n.to_string());
        for m in graph.get(n).into_iter().flatten() {
            match state.get(m.as_str()).copied().unwrap_or(0) {
                1 => {
                    let at = stack.iter().position(|s| s == m).unwrap();
                    let mut c = stack[at..].to_vec();
                    c.push(m.clone());
                    return Some(c);
                }
                0 => {
                    if let Some(c) = visit(m, graph, state, stack) {
                        return Some(c);
                    }
                }
                _ => {}
            }
        }
        stack.pop();
        state.insert(n.to_string(), 2);
        None
    }
    let mut state = BTreeMap::new();
    for n in graph.keys() {
        if state.get(n).copied().unwrap_or(0) == 0 {
            let mut stack = Vec::new();
            if let Some(c) = visit(n, graph, &mut state, &mut stack) {
                return Some(c);
            }
        }
    }
    None
}

struct Library {
    /// Top-level module -> the top-level modules it imports.
    top: BTreeMap<String, BTreeSet<String>>,
    /// File module path (joined with ::) -> file modules it imports, both
    /// inside one folder, re-exports left out.
    files: BTreeMap<String, BTreeSet<String>>,
}

fn read_library() -> Library {
    let src = root().join("crates/parvo/src");
    let mut paths = Vec::new();
    files_with_ext(&src, "rs", &mut paths);
    assert!(
        paths.len() > 20,
        "found only {} files in {src:?}",
        paths.len()
    );
    let paths: Vec<_> = paths.into_iter().filter(|p| !is_test_file(p)).collect();
    let modules: BTreeSet<Vec<String>> = paths.iter().map(|p| module_path(&src, p)).collect();
    let mut top: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    let mut files: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for p in &paths {
        let m = module_path(&src, p);
        if m.is_empty() {
            continue; // lib.rs: the module list and the re-exports.
        }
        let is_dir_module = p.file_name().is_some_and(|n| n == "mod.rs");
        let text = std::fs::read_to_string(p).unwrap();
        let me = m.join("::");
        top.entry(m[0].clone()).or_default();
        files.entry(me.clone()).or_default();
        for (reexport, path) in imports(&strip(&text)) {
            let Some(target) = resolve(&m, is_dir_module, &path, &modules) else {
                continue;
            };
            if target.is_empty() || target == m {
                continue;
            }
            if target[0] != m[0] {
                top.entry(m[0].clone())
                    .or_default()
                    .insert(target[0].clone());
            } else if !reexport {
                files
                    .entry(me.clone())
                    .or_default()
                    .insert(target.join("::"));
            }
        }
    }
    Library { top, files }
}

#[test]
fn no_import_cycle_between_modules() {
    let lib = read_library();
    if let Some(c) = find_cycle(&lib.top) {
        panic!("import cycle between modules: {}", c.join(" -> "));
    }
}

#[test]
fn no_import_cycle_between_files_of_a_folder() {
    let lib = read_library();
    if let Some(c) = find_cycle(&lib.files) {
        panic!("import cycle between files: {}", c.join(" -> "));
    }
}

#[test]
fn modules_import_only_their_layer_and_below() {
    let lib = read_library();
    let layer_of: BTreeMap<&str, usize> = LAYERS
        .iter()
        .enumerate()
        .flat_map(|(i, (_, ms))| ms.iter().map(move |m| (*m, i)))
        .collect();
    let mut bad = Vec::new();
    for (m, deps) in &lib.top {
        let Some(&lm) = layer_of.get(m.as_str()) else {
            bad.push(format!(
                "module `{m}` is in no layer: add it to LAYERS and docs/architecture.md"
            ));
            continue;
        };
        for d in deps {
            match layer_of.get(d.as_str()) {
                Some(&ld) if ld <= lm => {}
                Some(&ld) => bad.push(format!(
                    "`{m}` ({}) imports `{d}` ({}), a higher layer",
                    LAYERS[lm].0, LAYERS[ld].0
                )),
                None => {}
            }
        }
    }
    assert!(bad.is_empty(), "layer rule broken:\n{}", bad.join("\n"));
}

#[test]
fn no_source_file_over_the_line_limit() {
    let r = root();
    let mut paths = Vec::new();
    for (dir, ext) in [
        ("crates/parvo/src", "rs"),
        ("crates/parvo-cli/src", "rs"),
        ("crates/parvo-py/src", "rs"),
        ("python/parvo", "py"),
    ] {
        files_with_ext(&r.join(dir), ext, &mut paths);
    }
    assert!(paths.len() > 20, "found only {} source files", paths.len());
    let mut long = Vec::new();
    for p in paths.iter().filter(|p| !is_test_file(p)) {
        let n = std::fs::read_to_string(p).unwrap().lines().count();
        if n > MAX_LINES {
            long.push(format!(
                "{} ({n} lines)",
                p.strip_prefix(&r).unwrap().display()
            ));
        }
    }
    assert!(
        long.is_empty(),
        "files over {MAX_LINES} lines:\n{}",
        long.join("\n")
    );
}

// The checker's own parts, on small inputs.

#[test]
fn use_trees_expand() {
    assert_eq!(
        expand_use("crate::{a::X, b::{Y, Z as W}, c}"),
        ["crate::a::X", "crate::b::Y", "crate::b::Z", "crate::c"]
    );
}

#[test]
fn comments_strings_and_tests_are_ignored() {
    let src = "use crate::a::X; // use crate::b::Y;\nlet s = \"crate::c::Z\";\n\
               #[cfg(test)]\nmod tests { use crate::d::Q; }\nfn f() { crate::e::g(); }";
    let paths: Vec<String> = imports(&strip(src)).into_iter().map(|(_, p)| p).collect();
    assert_eq!(paths, ["crate::a::X", "crate::e::g"]);
}

#[test]
fn a_cycle_is_found_and_a_chain_is_not() {
    let g = |edges: &[(&str, &str)]| {
        let mut m: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
        for (a, b) in edges {
            m.entry(a.to_string()).or_default().insert(b.to_string());
            m.entry(b.to_string()).or_default();
        }
        m
    };
    assert!(find_cycle(&g(&[("a", "b"), ("b", "c")])).is_none());
    let c = find_cycle(&g(&[("a", "b"), ("b", "c"), ("c", "a")])).unwrap();
    assert_eq!(c.len(), 4);
}

#[test]
fn paths_resolve_to_the_longest_module() {
    let modules: BTreeSet<Vec<String>> = [vec!["render"], vec!["render", "setup"], vec!["scene"]]
        .into_iter()
        .map(|v| v.into_iter().map(String::from).collect())
        .collect();
    let from = vec!["render".to_string(), "tile".to_string()];
    let r = |p: &str| resolve(&from, false, p, &modules).unwrap().join("::");
    assert_eq!(r("crate::render::setup::Bin"), "render::setup");
    assert_eq!(r("crate::scene::Scene"), "scene");
    assert_eq!(r("super::setup::Bin"), "render::setup");
    assert_eq!(r("super::Frame"), "render");
}
