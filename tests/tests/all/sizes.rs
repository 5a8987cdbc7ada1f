//! Size limits: no source file under a crate's `src/` above [`MAX_FILE_LINES`] lines, and no
//! function above [`MAX_FN_LINES`] lines unless a comment line `// Long: <reason>` stands
//! directly above it (among its doc comments and attributes).
//!
//! A function runs from its `fn` line to the first later line that is its indentation
//! followed by `}` alone: the code is rustfmt-formatted, so that is its closing brace.

use super::modules::CRATES;
use super::workspace::{rust_files, workspace_root};

/// The longest a source file may be, in lines.
const MAX_FILE_LINES: usize = 600;
/// The longest a function may be, in lines, without a `// Long:` reason.
const MAX_FN_LINES: usize = 120;

/// A function of a source text.
#[derive(Debug, PartialEq)]
struct Function {
    /// The line of its `fn`, from 1.
    line: usize,
    name: String,
    /// From the `fn` line to the closing brace, both included.
    lines: usize,
    /// A `// Long:` reason stands above it.
    reasoned: bool,
}

/// The name of the function `line` declares, if it declares one.
fn declared_fn(line: &str) -> Option<&str> {
    let mut rest = line.trim_start();
    loop {
        if let Some(r) = rest.strip_prefix("pub(") {
            rest = r.split_once(')')?.1.trim_start();
        } else if let Some(r) = rest.strip_prefix("extern \"") {
            rest = r.split_once('"')?.1.trim_start();
        } else if let Some(q) = ["pub ", "const ", "async ", "unsafe ", "default ", "extern "]
            .iter()
            .find(|q| rest.starts_with(**q))
        {
            rest = rest[q.len()..].trim_start();
        } else {
            break;
        }
    }
    let rest = rest.strip_prefix("fn ")?;
    let end = rest.find(|c: char| !(c.is_alphanumeric() || c == '_')).unwrap_or(rest.len());
    (end > 0).then_some(&rest[..end])
}

/// Whether the comments and attributes directly above line `at` hold a `// Long:` reason.
fn reasoned(lines: &[&str], at: usize) -> bool {
    lines[..at]
        .iter()
        .rev()
        .map(|l| l.trim())
        .take_while(|l| l.starts_with("//") || l.starts_with("#["))
        .any(|l| l.strip_prefix("// Long:").is_some_and(|reason| !reason.trim().is_empty()))
}

/// Every function with a body in `text`, with its length.
fn functions(text: &str) -> Vec<Function> {
    let lines: Vec<&str> = text.lines().collect();
    let mut found = Vec::new();
    for (at, line) in lines.iter().enumerate() {
        let Some(name) = declared_fn(line) else { continue };
        let indent = &line[..line.len() - line.trim_start().len()];
        // The signature ends at the first line ending in `{` (a body follows), `}` (a body
        // on the same line) or `;` (no body: a trait's declaration).
        let Some(sig_end) =
            (at..lines.len()).find(|&i| lines[i].trim_end().ends_with(['{', '}', ';']))
        else {
            continue;
        };
        let end = match lines[sig_end].trim_end().chars().last() {
            Some(';') => continue,
            Some('}') => sig_end,
            _ => (sig_end + 1..lines.len())
                .find(|&i| lines[i].strip_prefix(indent) == Some("}"))
                .unwrap_or(lines.len() - 1),
        };
        found.push(Function {
            line: at + 1,
            name: name.to_string(),
            lines: end - at + 1,
            reasoned: reasoned(&lines, at),
        });
    }
    found
}

#[test]
fn source_files_and_functions_stay_short() {
    let root = workspace_root();
    let mut problems = Vec::new();
    for krate in CRATES {
        for path in rust_files(&root.join(krate).join("src")) {
            let text = std::fs::read_to_string(&path).unwrap();
            let rel = path.strip_prefix(&root).unwrap().display().to_string();
            let count = text.lines().count();
            if count > MAX_FILE_LINES {
                problems.push(format!("{rel}: {count} lines (at most {MAX_FILE_LINES})"));
            }
            for f in functions(&text) {
                if f.lines > MAX_FN_LINES && !f.reasoned {
                    problems.push(format!(
                        "{rel}:{}: fn {} is {} lines (at most {MAX_FN_LINES} without a `// Long:` reason above it)",
                        f.line, f.name, f.lines
                    ));
                }
            }
        }
    }
    assert!(problems.is_empty(), "too long (split by job):\n{}", problems.join("\n"));
}

/// `n` body lines at indentation `indent`, inside a function declared by `head`.
fn function_text(indent: &str, head: &str, n: usize) -> Vec<String> {
    let mut lines = vec![format!("{indent}{head} {{")];
    lines.extend((0..n).map(|i| format!("{indent}    let x{i} = {i};")));
    lines.push(format!("{indent}}}"));
    lines
}

#[test]
fn function_lengths_run_from_fn_to_its_closing_brace() {
    let mut text = vec!["//! A module.".to_string(), String::new()];
    text.extend(function_text("", "fn short()", 3));
    text.push("fn one_line() {}".into());
    text.push("pub(crate) const fn value() -> u8 { 1 }".into());
    text.push("/// Doc.".into());
    text.extend(function_text("", "pub fn long(a: u8) -> u8", 130));
    let found = functions(&text.join("\n"));
    let summary: Vec<(usize, &str, usize, bool)> =
        found.iter().map(|f| (f.line, f.name.as_str(), f.lines, f.reasoned)).collect();
    assert_eq!(
        summary,
        [
            (3, "short", 5, false),
            (8, "one_line", 1, false),
            (9, "value", 1, false),
            (11, "long", 132, false)
        ]
    );
}

#[test]
fn a_long_reason_above_a_function_is_seen() {
    let mut text = vec![
        "/// Doc.".to_string(),
        "// Long: one match over every opcode reads best in one place.".into(),
        "#[inline]".into(),
    ];
    text.extend(function_text("", "fn dispatch()", 130));
    // A `// Long:` without a reason, or one separated by code, does not count.
    text.push("// Long:".into());
    text.extend(function_text("", "fn bare()", 2));
    text.push("// Long: a reason".into());
    text.push("const X: u8 = 1;".into());
    text.extend(function_text("", "fn separated()", 2));
    let found = functions(&text.join("\n"));
    let reasoned: Vec<(&str, bool)> = found.iter().map(|f| (f.name.as_str(), f.reasoned)).collect();
    assert_eq!(reasoned, [("dispatch", true), ("bare", false), ("separated", false)]);
}

#[test]
fn methods_nested_functions_and_signatures_are_measured() {
    let mut text = vec!["impl Thing {".to_string()];
    text.extend(function_text("    ", "pub(super) fn method(&self)", 2));
    // A signature over several lines, with a nested function in the body.
    text.extend(["    fn wide(".into(), "        a: u8,".into(), "    ) -> u8 {".into()]);
    text.extend(function_text("        ", "fn inner()", 1));
    text.extend(["        a".into(), "    }".into(), "}".into()]);
    // A trait's declaration without a body is not a function to measure.
    text.extend(["trait T {".into(), "    fn declared(&self);".into()]);
    text.extend(function_text("    ", "unsafe fn provided(&self)", 1));
    text.push("}".into());
    let found = functions(&text.join("\n"));
    let summary: Vec<(usize, &str, usize)> =
        found.iter().map(|f| (f.line, f.name.as_str(), f.lines)).collect();
    assert_eq!(summary, [(2, "method", 4), (6, "wide", 8), (9, "inner", 3), (17, "provided", 3)]);
    assert_eq!(declared_fn("    let f = fn_pointer;"), None);
    assert_eq!(declared_fn("    field: fn(u8) -> u8,"), None);
    assert_eq!(declared_fn("pub extern \"C\" fn ffi() {"), Some("ffi"));
}
