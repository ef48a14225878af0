//! CSV trace files: a header of column names, then one row per sample. Numbers are written in
//! Rust's shortest round-trip form, so a reader gets the trace's f64 values back exactly.

use std::fmt::Write;

use super::{Cell, Column};
use crate::sim::TraceSample;

pub(super) fn encode(columns: &[Column], samples: &[TraceSample]) -> Vec<u8> {
    let mut out = String::new();
    let names: Vec<&str> = columns.iter().map(|c| c.name.as_str()).collect();
    out.push_str(&names.join(","));
    out.push('\n');
    for s in samples {
        for (k, col) in columns.iter().enumerate() {
            if k > 0 {
                out.push(',');
            }
            // Writing to a String cannot fail.
            let _ = match col.cell(s) {
                Cell::Number(Some(v)) => write!(out, "{v}"),
                Cell::Flag(b) => write!(out, "{b}"),
                Cell::Text(Some(t)) => write!(out, "{t}"),
                Cell::Number(None) | Cell::Text(None) => Ok(()),
            };
        }
        out.push('\n');
    }
    out.into_bytes()
}
