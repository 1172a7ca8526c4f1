//! What a command reports: one value that prints itself as one JSON object (`--json`) or
//! as lines of text. Each report type implements [`Report`] beside its definition.

use serde::Serialize;

/// A command's result, printable as JSON or text.
pub trait Report: Serialize {
    /// The report as lines of text (no trailing newline).
    fn text(&self) -> String;
}

/// Prints `r` on stdout: one JSON line with `json`, else its text.
pub fn print(r: &impl Report, json: bool) {
    if json {
        println!("{}", serde_json::to_string(r).expect("serialisable report"));
    } else {
        println!("{}", r.text());
    }
}

/// The text of a flat report: one `name value` line per field.
pub fn field_lines(r: &impl Serialize) -> String {
    let v = serde_json::to_value(r).expect("serialisable report");
    v.as_object()
        .expect("report is an object")
        .iter()
        .map(|(k, v)| format!("{k:32} {v}"))
        .collect::<Vec<_>>()
        .join("\n")
}

/// `wrote PATH` for each file.
pub fn wrote<'a>(files: impl IntoIterator<Item = &'a std::path::PathBuf>) -> Vec<String> {
    files
        .into_iter()
        .map(|f| format!("wrote {}", f.display()))
        .collect()
}
