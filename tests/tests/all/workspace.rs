//! Repository rules checked as plain tests ("tidy"): the crate dependency graph flows one
//! way, as ARCHITECTURE.md draws it, and every crate inherits the workspace settings.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use std::process::Command;

/// Allowed normal dependencies between the workspace's own crates (ARCHITECTURE.md).
/// A crate missing here is an error: a new crate must be placed in the graph.
fn allowed() -> BTreeMap<&'static str, &'static [&'static str]> {
    BTreeMap::from([
        ("btf-color", &[][..]),
        ("btf-linalg", &[][..]),
        ("btf-core", &["btf-color"][..]),
        ("btf-io", &["btf-core", "btf-color", "btf-linalg"][..]),
        ("btf-synth", &["btf-core", "btf-color"][..]),
        ("btf-model", &["btf-core", "btf-color", "btf-linalg"][..]),
        ("btf-sampling", &["btf-model", "btf-core", "btf-color", "btf-linalg"][..]),
        (
            "btf-recon",
            &["btf-model", "btf-sampling", "btf-io", "btf-core", "btf-color", "btf-linalg"][..],
        ),
        ("btf-render", &["btf-core", "btf-color"][..]),
        (
            "btf-experiment",
            &[
                "btf-color",
                "btf-core",
                "btf-synth",
                "btf-model",
                "btf-sampling",
                "btf-recon",
                "btf-render",
                "btf-io",
                "btf-linalg",
            ][..],
        ),
        (
            "btf-cli",
            &[
                "btf-color",
                "btf-linalg",
                "btf-core",
                "btf-io",
                "btf-synth",
                "btf-model",
                "btf-sampling",
                "btf-recon",
                "btf-render",
                "btf-experiment",
            ][..],
        ),
        (
            "btf-python",
            &[
                "btf-color",
                "btf-core",
                "btf-io",
                "btf-synth",
                "btf-model",
                "btf-sampling",
                "btf-recon",
            ][..],
        ),
        ("xtask", &[][..]),
        (
            "tests",
            &[
                "btf-color",
                "btf-linalg",
                "btf-core",
                "btf-io",
                "btf-synth",
                "btf-model",
                "btf-sampling",
                "btf-recon",
                "btf-render",
                "btf-experiment",
                "btf-cli",
            ][..],
        ),
    ])
}

pub(crate) fn workspace_root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("tests/ sits in the root")
        .to_path_buf()
}

/// The `.rs` files under `dir`, recursively, sorted.
pub(crate) fn rust_files(dir: &Path) -> Vec<PathBuf> {
    let mut files = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(dir) = stack.pop() {
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                stack.push(path);
            } else if path.extension().is_some_and(|e| e == "rs") {
                files.push(path);
            }
        }
    }
    files.sort();
    files
}

fn metadata() -> serde_json::Value {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let out = Command::new(cargo)
        .args(["metadata", "--format-version", "1", "--no-deps", "--offline"])
        .current_dir(workspace_root())
        .output()
        .expect("cargo metadata runs");
    assert!(
        out.status.success(),
        "cargo metadata failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("cargo metadata prints JSON")
}

#[test]
fn dependencies_flow_one_way() {
    let meta = metadata();
    let allowed = allowed();
    let members: BTreeSet<String> = meta["packages"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["name"].as_str().unwrap().to_string())
        .collect();
    let mut problems = Vec::new();
    for package in meta["packages"].as_array().unwrap() {
        let name = package["name"].as_str().unwrap();
        let Some(ok) = allowed.get(name) else {
            problems.push(format!("{name} is not placed in the dependency graph (tests/tests/all/workspace.rs, ARCHITECTURE.md)"));
            continue;
        };
        for dep in package["dependencies"].as_array().unwrap() {
            let dep_name = dep["name"].as_str().unwrap();
            if !members.contains(dep_name) {
                continue;
            }
            let kind = dep["kind"].as_str();
            if dep_name == "btf-cli" && name != "tests" {
                problems.push(format!("{name} depends on btf-cli; nothing may"));
            }
            // Dev-dependencies may reach further down (a test fixture from btf-synth),
            // never up to the CLI; normal and build dependencies must follow the graph.
            if kind != Some("dev") && !ok.contains(&dep_name) {
                problems.push(format!("{name} → {dep_name} is not an allowed edge"));
            }
        }
    }
    assert!(problems.is_empty(), "dependency graph violations:\n{}", problems.join("\n"));
}

#[test]
fn every_crate_inherits_workspace_settings() {
    let root = workspace_root();
    let meta = metadata();
    for package in meta["packages"].as_array().unwrap() {
        let manifest = PathBuf::from(package["manifest_path"].as_str().unwrap());
        let text = std::fs::read_to_string(&manifest).unwrap();
        let rel = manifest.strip_prefix(&root).unwrap_or(&manifest).display().to_string();
        assert!(
            text.contains("[lints]") && text.contains("workspace = true"),
            "{rel}: must inherit [workspace.lints]"
        );
        assert!(
            text.contains("version.workspace = true"),
            "{rel}: must inherit the workspace version"
        );
        assert!(
            text.contains("edition.workspace = true"),
            "{rel}: must inherit the workspace edition"
        );
    }
}

/// The workspace names its members one by one: with a glob (`btf-*`), a folder the tool
/// writes into the checkout, such as the demo's `./btf-demo/`, is taken for a crate and
/// every later cargo command fails. Every crate folder at the root must be listed.
#[test]
fn workspace_members_are_named_explicitly() {
    let root = workspace_root();
    let manifest = std::fs::read_to_string(root.join("Cargo.toml")).unwrap();
    let start = manifest.find("members = [").expect("Cargo.toml lists members");
    let end = start + manifest[start..].find(']').expect("members list closes");
    let members: BTreeSet<String> = manifest[start + "members = [".len()..end]
        .lines()
        .map(|l| l.split('#').next().unwrap())
        .flat_map(|l| l.split(','))
        .map(|m| m.trim().trim_matches('"').to_string())
        .filter(|m| !m.is_empty())
        .collect();
    for m in &members {
        assert!(!m.contains(['*', '?', '[']), "workspace member {m:?} is a glob; name each crate");
    }
    let mut unlisted = Vec::new();
    for entry in std::fs::read_dir(&root).unwrap() {
        let path = entry.unwrap().path();
        let name = path.file_name().unwrap().to_string_lossy().to_string();
        // fuzz/ is a workspace of its own (cargo fuzz needs nightly).
        if path.join("Cargo.toml").is_file() && name != "fuzz" && !members.contains(&name) {
            unlisted.push(name);
        }
    }
    assert!(unlisted.is_empty(), "crate folders missing from [workspace] members: {unlisted:?}");
}

/// Every folder the tool or the project's scripts write inside a checkout by default is
/// ignored by git, so a demo or a test run leaves `git status` clean.
#[test]
fn default_outputs_are_ignored_by_git() {
    let root = workspace_root();
    let outputs = [
        "btf-demo/report.md",
        "btf-cli/btf-demo/report.md",
        "target/experiments/paper/quick/spec.json",
        ".venv-interop/bin/python",
        ".venv-py/bin/python",
        ".venv-sklearn/bin/python",
        ".venv-python/bin/python",
        "python/tests/__pycache__/conftest.cpython-311.pyc",
        ".pytest_cache/README.md",
        ".model.safetensors.btf-tmp-0123456789abcdef",
        "fuzz/target/x",
        "fuzz/coverage/bonn/coverage.profdata",
    ];
    let out = Command::new("git")
        .args(["check-ignore", "--no-index", "--stdin", "-v", "-n"])
        .current_dir(&root)
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .spawn()
        .and_then(|mut child| {
            use std::io::Write;
            child.stdin.take().unwrap().write_all(outputs.join("\n").as_bytes())?;
            child.wait_with_output()
        })
        .expect("git check-ignore runs");
    let text = String::from_utf8_lossy(&out.stdout);
    // With -v -n every path gets a line; an unmatched one starts with "::".
    let unignored: Vec<&str> =
        text.lines().filter(|l| l.starts_with("::")).map(|l| l[2..].trim()).collect();
    assert_eq!(text.lines().count(), outputs.len(), "git check-ignore answered:\n{text}");
    assert!(unignored.is_empty(), "default outputs not covered by .gitignore: {unignored:?}");
}
