//! The README's option lists match the binary's `--help`: every long
//! option `render --help` and `trace-rays --help` print is named in the
//! README's paragraph on that command, and the paragraph names no option
//! the command does not have.

use crate::common;

use common::cli::{root, run};
use std::collections::BTreeSet;

/// The `--long-options` in `text`.
fn options(text: &str) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    let b = text.as_bytes();
    let mut k = 0;
    while let Some(at) = text[k..].find("--") {
        let start = k + at;
        let mut end = start + 2;
        while end < b.len() && (b[end].is_ascii_lowercase() || b[end] == b'-') {
            end += 1;
        }
        // Not a `---` rule or a lone `--`.
        if end > start + 2 && b[start + 2] != b'-' {
            out.insert(text[start..end].trim_end_matches('-').to_string());
        }
        k = end;
    }
    out
}

/// The README's bullet on `command`: from its `- **`command …` line to the
/// next bullet.
fn readme_bullet(command: &str) -> String {
    let readme = std::fs::read_to_string(root().join("README.md")).unwrap();
    let head = format!("- **`{command}");
    let start = readme
        .find(&head)
        .unwrap_or_else(|| panic!("no README bullet {head}"));
    let rest = &readme[start + head.len()..];
    let end = rest.find("\n- **").unwrap_or(rest.len());
    rest[..end].to_string()
}

fn help_options(command: &str) -> BTreeSet<String> {
    let o = run(&[command, "--help"]);
    assert!(o.status.success());
    let help = String::from_utf8(o.stdout).unwrap();
    // Only the options' own lines (they start with spaces and `-`), not
    // the prose of their descriptions.
    let lines: String = help
        .lines()
        .filter(|l| l.trim_start().starts_with('-'))
        .map(|l| {
            format!(
                "{}\n",
                l.split("  ").find(|p| !p.trim().is_empty()).unwrap_or("")
            )
        })
        .collect();
    let mut set = options(&lines);
    for builtin in ["--help", "--version"] {
        set.remove(builtin);
    }
    set
}

#[test]
fn render_options_in_the_readme_match_help() {
    let help = help_options("render");
    assert!(
        help.contains("--look-at") && help.contains("--output"),
        "{help:?}"
    );
    // `-o` is named by its short form in the README's heading.
    let mut readme = options(&readme_bullet("render"));
    readme.insert("--output".into());
    assert_eq!(readme, help, "README (left) against render --help (right)");
}

#[test]
fn trace_rays_options_in_the_readme_match_help() {
    let help = help_options("trace-rays");
    let mut readme = options(&readme_bullet("trace-rays"));
    readme.insert("--output".into());
    assert_eq!(
        readme, help,
        "README (left) against trace-rays --help (right)"
    );
}
