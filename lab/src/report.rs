//! Writes a report as `reports/<name>.json` (stable keys) and `reports/<name>.md`, and the
//! pieces the reports share: markdown tables, maps that keep their order, the command line that
//! generated a report.

use std::path::Path;

use serde::{Serialize, Serializer};

use crate::Result;

/// The JSON of a report: through [`serde_json::Value`], so keys are sorted and every number is
/// written as an f64 (an f32 as its f64 value), as the committed reports are.
fn to_json(report: &impl Serialize) -> Result<serde_json::Value> {
    Ok(serde_json::to_value(report)?)
}

/// `<dir>/<name>.json` (pretty) and `<dir>/<name>.md`.
pub fn write_report(dir: &Path, name: &str, report: &impl Serialize, markdown: &str) -> Result<()> {
    std::fs::create_dir_all(dir)?;
    let text = serde_json::to_string_pretty(&to_json(report)?)?;
    std::fs::write(dir.join(format!("{name}.json")), text + "\n")?;
    std::fs::write(dir.join(format!("{name}.md")), markdown)?;
    Ok(())
}

/// A report's chart as `<dir>/<name>.svg`.
pub fn write_plot(dir: &Path, name: &str, svg: &str) -> Result<()> {
    std::fs::create_dir_all(dir)?;
    std::fs::write(dir.join(format!("{name}.svg")), svg)?;
    Ok(())
}

/// A test fixture: one line of compact JSON.
pub fn write_fixture(path: &Path, fixture: &impl Serialize) -> Result<()> {
    std::fs::write(path, serde_json::to_string(&to_json(fixture)?)? + "\n")?;
    println!("wrote {}", path.display());
    Ok(())
}

/// How a report names the command that made it: `cargo run --release -p ego4o-lab --bin eval -- vqvae`.
pub fn command(bin: &str, subcommand: &str) -> String {
    format!("cargo run --release -p ego4o-lab --bin {bin} -- {subcommand}")
}

/// A markdown table from a header and rows.
pub fn table(header: &[&str], rows: &[Vec<String>]) -> String {
    let mut out = format!("| {} |\n|{}\n", header.join(" | "), "---|".repeat(header.len()));
    for row in rows {
        out += &format!("| {} |\n", row.join(" | "));
    }
    out
}

/// Pairs written as one JSON object in their order: keys are anything that writes as a string
/// (a method, a configuration name, a number of sensors).
#[derive(Clone, Debug, PartialEq)]
pub struct OrderedMap<K, V>(pub Vec<(K, V)>);

impl<K: PartialEq, V> OrderedMap<K, V> {
    pub fn get(&self, key: &K) -> Option<&V> {
        self.0.iter().find(|(k, _)| k == key).map(|(_, v)| v)
    }

    pub fn iter(&self) -> impl Iterator<Item = (&K, &V)> {
        self.0.iter().map(|(k, v)| (k, v))
    }

    pub fn keys(&self) -> impl Iterator<Item = &K> {
        self.0.iter().map(|(k, _)| k)
    }

    pub fn values(&self) -> impl Iterator<Item = &V> {
        self.0.iter().map(|(_, v)| v)
    }
}

impl<K, V> FromIterator<(K, V)> for OrderedMap<K, V> {
    fn from_iter<I: IntoIterator<Item = (K, V)>>(pairs: I) -> Self {
        Self(pairs.into_iter().collect())
    }
}

impl<K: Serialize, V: Serialize> Serialize for OrderedMap<K, V> {
    fn serialize<S: Serializer>(&self, serializer: S) -> std::result::Result<S::Ok, S::Error> {
        serializer.collect_map(self.0.iter().map(|(k, v)| (k, v)))
    }
}


#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ordered_maps_write_as_objects_with_text_keys() {
        let by_count: OrderedMap<usize, &str> = [(2, "two"), (1, "one")].into_iter().collect();
        assert_eq!(serde_json::to_string(&by_count).unwrap(), r#"{"2":"two","1":"one"}"#);
        assert_eq!(by_count.get(&1), Some(&"one"));
    }

    #[test]
    fn reports_sort_keys_and_write_f32_as_f64() {
        #[derive(Serialize)]
        struct Fixture {
            zeta: f32,
            alpha: usize,
        }
        let json = to_json(&Fixture { zeta: 0.2, alpha: 3 }).unwrap();
        assert_eq!(serde_json::to_string(&json).unwrap(), r#"{"alpha":3,"zeta":0.20000000298023224}"#);
    }
}
