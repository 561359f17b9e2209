//! Writes a report as `reports/<name>.json` (stable keys) and `reports/<name>.md`.

use std::path::Path;

use crate::Result;

pub fn write_report(dir: &Path, name: &str, json: &serde_json::Value, markdown: &str) -> Result<()> {
    std::fs::create_dir_all(dir)?;
    let text = serde_json::to_string_pretty(json).expect("report json");
    std::fs::write(dir.join(format!("{name}.json")), text + "\n")?;
    std::fs::write(dir.join(format!("{name}.md")), markdown)?;
    Ok(())
}

/// A markdown table from a header and rows.
pub fn table(header: &[&str], rows: &[Vec<String>]) -> String {
    let mut out = format!("| {} |\n|{}\n", header.join(" | "), "---|".repeat(header.len()));
    for row in rows {
        out += &format!("| {} |\n", row.join(" | "));
    }
    out
}
