//! No module cycles: within each crate, the top-level modules (`src/x.rs`, `src/x/`) form a
//! graph without cycles, so each can be read knowing only the ones below it.
//!
//! A module depends on another when its source names it after `crate::` (directly, as
//! `crate::other::…`, or through a name the crate root re-exports from it, as
//! `crate::{Item}` with `pub use other::Item` in the root). Comments are not read.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

use super::workspace::{rust_files, workspace_root};

/// The crates whose `src/` is checked.
pub(super) const CRATES: &[&str] = &[
    "btf-cli",
    "btf-color",
    "btf-core",
    "btf-experiment",
    "btf-io",
    "btf-linalg",
    "btf-model",
    "btf-recon",
    "btf-render",
    "btf-sampling",
    "btf-synth",
    "python",
    "xtask",
];

/// Source text without `//` comments (line and doc comments alike).
fn code(text: &str) -> String {
    text.lines().map(|l| l.split("//").next().unwrap_or("")).collect::<Vec<_>>().join("\n")
}

/// The first identifier of each item of the `{…}` group starting at `text[0] == '{'`.
fn group_heads(text: &str) -> Vec<String> {
    let (mut depth, mut heads, mut item) = (0, Vec::new(), String::new());
    for c in text.chars() {
        match c {
            '{' => {
                depth += 1;
                if depth == 1 {
                    continue;
                }
            }
            '}' => {
                depth -= 1;
                if depth == 0 {
                    heads.push(std::mem::take(&mut item));
                    break;
                }
            }
            ',' if depth == 1 => {
                heads.push(std::mem::take(&mut item));
                continue;
            }
            _ => {}
        }
        if depth >= 1 {
            item.push(c);
        }
    }
    heads
        .iter()
        .filter_map(|h| {
            let head: String =
                h.trim().chars().take_while(|c| c.is_alphanumeric() || *c == '_').collect();
            (!head.is_empty()).then_some(head)
        })
        .collect()
}

/// Every name that follows `crate::` in `code`.
fn crate_names(code: &str) -> Vec<String> {
    let mut names = Vec::new();
    for (i, _) in code.match_indices("crate::") {
        let rest = &code[i + "crate::".len()..];
        if rest.starts_with('{') {
            names.extend(group_heads(rest));
        } else {
            let name: String =
                rest.chars().take_while(|c| c.is_alphanumeric() || *c == '_').collect();
            names.push(name);
        }
    }
    names
}

/// `pub use module::{A, B}` / `pub use module::A` of a crate root: exported name → module.
fn root_exports(root: &str, modules: &BTreeSet<String>) -> BTreeMap<String, String> {
    let mut exports = BTreeMap::new();
    let root = code(root);
    for (i, _) in root.match_indices("pub use ") {
        let rest = &root[i + "pub use ".len()..];
        let module: String =
            rest.chars().take_while(|c| c.is_alphanumeric() || *c == '_').collect();
        if !modules.contains(&module) {
            continue;
        }
        let after = &rest[module.len()..];
        let Some(after) = after.strip_prefix("::") else { continue };
        let names = if after.starts_with('{') {
            group_heads(after)
        } else {
            vec![after.chars().take_while(|c| c.is_alphanumeric() || *c == '_').collect()]
        };
        for name in names {
            exports.insert(name, module.clone());
        }
    }
    exports
}

/// Top-level module name → the text of every file in it.
fn modules_of(src: &Path) -> BTreeMap<String, String> {
    let mut modules = BTreeMap::new();
    for path in rust_files(src) {
        let rel = path.strip_prefix(src).unwrap();
        let top = rel.components().next().unwrap().as_os_str().to_string_lossy().into_owned();
        let top = top.strip_suffix(".rs").unwrap_or(&top).to_string();
        let text = std::fs::read_to_string(&path).unwrap();
        modules.entry(top).or_insert_with(String::new).push_str(&text);
    }
    modules
}

/// A cycle of `graph`, as the modules along it, if there is one.
fn find_cycle(graph: &BTreeMap<String, BTreeSet<String>>) -> Option<Vec<String>> {
    fn visit(
        node: &str,
        graph: &BTreeMap<String, BTreeSet<String>>,
        path: &mut Vec<String>,
        done: &mut BTreeSet<String>,
    ) -> Option<Vec<String>> {
        if let Some(at) = path.iter().position(|n| n == node) {
            let mut cycle = path[at..].to_vec();
            cycle.push(node.to_string());
            return Some(cycle);
        }
        if done.contains(node) {
            return None;
        }
        path.push(node.to_string());
        for next in graph.get(node).into_iter().flatten() {
            if let Some(cycle) = visit(next, graph, path, done) {
                return Some(cycle);
            }
        }
        path.pop();
        done.insert(node.to_string());
        None
    }
    let mut done = BTreeSet::new();
    graph.keys().find_map(|n| visit(n, graph, &mut Vec::new(), &mut done))
}

#[test]
fn no_crate_has_a_module_cycle() {
    let root = workspace_root();
    let mut cycles = Vec::new();
    for krate in CRATES {
        let src = root.join(krate).join("src");
        let mut modules = modules_of(&src);
        let roots: String = ["lib", "main"]
            .iter()
            .filter_map(|r| modules.remove(*r))
            .collect::<Vec<_>>()
            .join("\n");
        let names: BTreeSet<String> = modules.keys().cloned().collect();
        let exports = root_exports(&roots, &names);
        let graph: BTreeMap<String, BTreeSet<String>> = modules
            .iter()
            .map(|(module, text)| {
                let deps =
                    crate_names(&code(text))
                        .into_iter()
                        .filter_map(|n| {
                            if names.contains(&n) { Some(n) } else { exports.get(&n).cloned() }
                        })
                        .filter(|n| n != module)
                        .collect();
                (module.clone(), deps)
            })
            .collect();
        if let Some(cycle) = find_cycle(&graph) {
            cycles.push(format!("{krate}: {}", cycle.join(" → ")));
        }
    }
    assert!(cycles.is_empty(), "module cycles:\n{}", cycles.join("\n"));
}

/// The reader of `crate::` references sees grouped imports and root re-exports, so the
/// test above would see the cycles it exists to forbid.
#[test]
fn the_reader_sees_grouped_and_re_exported_names() {
    let text = "use crate::{bdi::{self, X}, Error};\nlet a = crate::fast::F::new(); // crate::gone";
    assert_eq!(crate_names(&code(text)), ["bdi", "Error", "fast"]);
    let modules: BTreeSet<String> = ["error".to_string()].into();
    let exports = root_exports("pub use error::{Error, Result};\npub use other::X;", &modules);
    assert_eq!(exports.get("Error").map(String::as_str), Some("error"));
    assert!(!exports.contains_key("X"));
    let graph: BTreeMap<String, BTreeSet<String>> =
        [("a".into(), ["b".into()].into()), ("b".into(), ["a".into()].into())].into();
    assert_eq!(find_cycle(&graph), Some(vec!["a".into(), "b".into(), "a".into()]));
}
