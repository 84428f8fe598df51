//! The layout of the JSON text dao-host writes.
//!
//! Objects are indented two spaces per level, one member per line, in the order of the Rust
//! structure's fields; arrays whose first element is a number (or another plain value) stay on
//! one line, so that a control sequence or a gradient reads as one line per step rather than one
//! line per number. Numbers are printed by `serde_json`, which writes every finite `f64` in the
//! shortest form that reads back to the same bits, so writing and reading again is exact.

use serde::Serialize;

use crate::error::{Error, Result};

/// `value` as dao-host's JSON text, ending in a newline.
pub fn to_text<T: Serialize + ?Sized>(value: &T) -> Result<String> {
    let compact = serde_json::to_string(value).map_err(|e| Error::internal(format_args!("JSON output: {e}")))?;
    Ok(layout(&compact))
}

/// The kinds of open containers while laying out.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Open {
    Object,
    /// An array of containers: one element per line.
    Lines,
    /// An array of plain values: on one line.
    Inline,
}

/// Re-lays compact JSON text (as `serde_json::to_string` writes it) out in dao-host's style.
fn layout(compact: &str) -> String {
    let bytes = compact.as_bytes();
    let mut out = String::with_capacity(compact.len() + compact.len() / 4);
    let mut stack: Vec<Open> = Vec::new();
    let mut depth = 0usize;
    let mut i = 0;
    let mut start = 0; // start of the pending run of copied text
    while i < bytes.len() {
        let c = bytes[i];
        if c == b'"' {
            // Skip over the string, escapes included.
            i += 1;
            while i < bytes.len() && bytes[i] != b'"' {
                i += if bytes[i] == b'\\' { 2 } else { 1 };
            }
            i += 1;
            continue;
        }
        if !matches!(c, b'{' | b'}' | b'[' | b']' | b',' | b':') {
            i += 1;
            continue;
        }
        out.push_str(&compact[start..i]);
        let next = bytes.get(i + 1).copied();
        match c {
            b'{' | b'[' if next == Some(if c == b'{' { b'}' } else { b']' }) => {
                out.push_str(if c == b'{' { "{}" } else { "[]" });
                i += 1;
            }
            b'{' => {
                stack.push(Open::Object);
                depth += 1;
                out.push('{');
                newline(&mut out, depth);
            }
            b'[' if matches!(next, Some(b'[' | b'{')) => {
                stack.push(Open::Lines);
                depth += 1;
                out.push('[');
                newline(&mut out, depth);
            }
            b'[' => {
                stack.push(Open::Inline);
                out.push('[');
            }
            b'}' | b']' => {
                if stack.pop() != Some(Open::Inline) {
                    depth = depth.saturating_sub(1);
                    newline(&mut out, depth);
                }
                out.push(c as char);
            }
            b',' => {
                if stack.last() == Some(&Open::Inline) {
                    out.push_str(", ");
                } else {
                    out.push(',');
                    newline(&mut out, depth);
                }
            }
            _ => out.push_str(": "),
        }
        i += 1;
        start = i;
    }
    out.push_str(&compact[start.min(compact.len())..]);
    out.push('\n');
    out
}

fn newline(out: &mut String, depth: usize) {
    out.push('\n');
    for _ in 0..depth {
        out.push_str("  ");
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn number_arrays_stay_on_one_line_and_read_back() {
        #[derive(Serialize)]
        struct S {
            z: Vec<f64>,
            b: Vec<Vec<i32>>,
            c: std::collections::BTreeMap<String, i32>,
            d: Vec<i32>,
            e: &'static str,
        }
        let v = S {
            z: vec![1.0, 0.1, 1e-300],
            b: vec![vec![1, 2], vec![3]],
            c: Default::default(),
            d: vec![],
            e: "x\"y,[{:",
        };
        let text = to_text(&v).unwrap();
        assert_eq!(
            text,
            "{\n  \"z\": [1.0, 0.1, 1e-300],\n  \"b\": [\n    [1, 2],\n    [3]\n  ],\n  \"c\": {},\n  \"d\": [],\n  \"e\": \"x\\\"y,[{:\"\n}\n"
        );
        let back: serde_json::Value = serde_json::from_str(&text).unwrap();
        assert_eq!(back, serde_json::to_value(&v).unwrap());
        assert_eq!(to_text(&3).unwrap(), "3\n");
    }
}
