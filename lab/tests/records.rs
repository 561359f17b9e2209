//! Every shipped model's record names the command that made it, and the training history in
//! `docs/training.md` quotes each of those commands as it was run.

use std::path::PathBuf;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

#[test]
fn the_training_history_quotes_every_record_command() {
    let history = std::fs::read_to_string(root().join("docs/training.md")).unwrap();
    let mut records = 0;
    for entry in std::fs::read_dir(root().join("weights")).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().and_then(|e| e.to_str()) != Some("json") {
            continue;
        }
        let record: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
        let command = record["command"].as_str().unwrap_or_else(|| panic!("{} has no command", path.display()));
        assert!(history.contains(command), "docs/training.md does not quote the command of {}: {command}", path.display());
        records += 1;
    }
    assert!(records >= 6, "only {records} records found");
}

#[test]
fn every_shipped_weight_file_has_its_record() {
    for entry in std::fs::read_dir(root().join("weights")).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().and_then(|e| e.to_str()) == Some("bin") {
            assert!(path.with_extension("json").exists(), "{} has no record beside it", path.display());
        }
    }
}
