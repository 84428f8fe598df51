//! The README quotes code that a test compiles: its firmware section's Rust block must be,
//! word for word, the part of `dao-core/examples/plan_paper.rs` between the `README` markers
//! (the example is built by `cargo test`, so the quoted code compiles as shown).

use std::path::Path;

/// The text of `path`, relative to the workspace root.
fn read(path: &str) -> String {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    std::fs::read_to_string(root.join(path)).unwrap_or_else(|e| panic!("{path}: {e}"))
}

/// The lines strictly between the line `begin` and the next line `end` of `text`.
fn between<'t>(text: &'t str, begin: &str, end: &str) -> Option<&'t str> {
    let from = text.find(begin)? + begin.len();
    let to = from + text[from..].find(end)?;
    Some(&text[from..to])
}

#[test]
fn the_firmware_section_quotes_the_compiled_example() {
    let example = read("dao-core/examples/plan_paper.rs");
    let quoted = between(&example, "// README: begin\n", "// README: end\n").expect("markers in the example");
    let readme = read("README.md");
    let section = between(&readme, "## Linking dao-core into firmware\n", "\n## ").unwrap_or(&readme);
    let block = between(section, "```rust\n", "```\n").expect("a rust block in the firmware section");
    assert_eq!(block, quoted, "README's firmware block differs from dao-core/examples/plan_paper.rs");
}

#[test]
fn a_changed_quote_is_caught() {
    let text = "a\n```rust\nfn f() {}\n```\n";
    assert_eq!(between(text, "```rust\n", "```\n"), Some("fn f() {}\n"));
    assert_ne!(between(text, "```rust\n", "```\n"), Some("fn g() {}\n"));
}
