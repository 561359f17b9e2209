//! `eval describe --folder`: every clip of a folder of motion files gets one description, with
//! the facts of each window it read. Needs what scripts/setup provides (models/) and the shipped
//! motion embedding.

use std::path::PathBuf;

use clap::Parser;
use ego4o_lab::eval::describe::DescribeEvalOptions;
use ego4o_lab::eval::describe::folder;

#[derive(Parser)]
struct Flags {
    #[command(flatten)]
    options: DescribeEvalOptions,
}

#[test]
fn every_clip_of_a_folder_is_described_once() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..");
    let folder_path = std::env::temp_dir().join(format!("ego4o-describe-folder-{}", std::process::id()));
    std::fs::create_dir_all(&folder_path).unwrap();
    // HumanML3D clip 012314 (MIT), as its joints, under two names: two clips.
    let clip = root.join("../shared/data/humanml3d-reference/new_joints/012314.npy");
    for name in ["first.npy", "second.npy"] {
        std::fs::copy(&clip, folder_path.join(name)).unwrap();
    }
    let path = |p: &str| root.join(p).display().to_string();
    let reports = folder_path.join("reports");
    let flags = Flags::parse_from([
        "eval".to_string(),
        "--embedding".into(),
        path("weights/describe-cpu.safetensors"),
        "--language-model".into(),
        path("models/SmolLM2-135M-Instruct.Q4_1.gguf"),
        "--prior".into(),
        path("weights/vqvae-part_aware-cpu.bin"),
        "--encoder".into(),
        path("weights/encoder-cpu.bin"),
        "--max-tokens".into(),
        "12".into(),
        "--reports".into(),
        reports.display().to_string(),
    ]);
    let described = folder::run(&folder_path, &flags.options).unwrap();
    let names: Vec<&str> = described.clips.iter().map(|c| c.clip.as_str()).collect();
    assert_eq!(names, ["first", "second"]);
    for clip in &described.clips {
        assert!((1..=4).contains(&clip.windows) && clip.facts.len() == clip.windows, "{clip:?}");
        assert!(!clip.text.is_empty());
    }
    // The same motion, the same greedy description.
    assert_eq!(described.clips[0].text, described.clips[1].text);
    assert!(reports.join("describe-folder.json").is_file() && reports.join("describe-folder.md").is_file());
    std::fs::remove_dir_all(&folder_path).unwrap();
}
