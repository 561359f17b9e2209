//! Real Bandai-Namco clips through the BVH reader and the representation.

use std::path::PathBuf;

use ego4o_lab::eval::metrics::max_joint_distance;
use ego4o_lab::data::files::load_bvh;
use ego4o::motion::representation::{canonical_joints, extract_features, recover_joints};
use ego4o::motion::window::MOTION_FPS;

fn clip(name: &str) -> PathBuf {
    let root = std::env::var("EGO4O_BANDAI_DIR").unwrap_or_else(|_| {
        format!("{}/../data/bandai", env!("CARGO_MANIFEST_DIR"))
    });
    let dataset = if name.starts_with("dataset-1") { "1" } else { "2" };
    PathBuf::from(root).join(format!("Bandai-Namco-Research-Motiondataset-{dataset}/data/{name}.bvh"))
}

/// Clips from the `test` rows of `split.tsv`.
const TEST_CLIPS: [&str; 4] = [
    "dataset-1_call_normal_002",
    "dataset-2_raise-up-left-hand_active_020",
    "dataset-2_walk-turn-left_exhausted_030",
    "dataset-2_wave-both-hands_masculine_020",
];

#[test]
fn walking_clip_is_metres_and_faces_forward() {
    let joints = load_bvh(clip("dataset-1_walk_normal_001")).unwrap();
    assert!((joints.fps - 30.0).abs() < 0.1);
    let joints = joints.resample(MOTION_FPS).unwrap();
    let canonical = canonical_joints(&joints).unwrap();
    let first = canonical.frame(0);
    let head_height = first[15].y;
    assert!((1.3..2.0).contains(&head_height), "head at {head_height} m");
    // Left joints on +x when facing +Z, and the walk goes forward.
    assert!(first[1].x > first[2].x && first[16].x > first[17].x);
    let last = canonical.frame(canonical.frames() - 1);
    assert!(last[0].z > 1.0, "walked {} m along +Z", last[0].z);
}

#[test]
fn feature_round_trip_is_below_a_millimetre() {
    for name in TEST_CLIPS {
        let joints = load_bvh(clip(name)).unwrap().resample(MOTION_FPS).unwrap();
        let canonical = canonical_joints(&joints).unwrap();
        let recovered = recover_joints(&extract_features(&joints).unwrap(), MOTION_FPS).unwrap();
        let worst = max_joint_distance(&recovered, &canonical);
        println!("{name}: worst round-trip error {:.4} mm", worst * 1000.0);
        assert!(worst < 1e-3, "{name}: {worst} m");
    }
}

#[test]
fn mirroring_twice_is_identity_and_swaps_sides() {
    let joints = load_bvh(clip(TEST_CLIPS[1])).unwrap();
    let mirrored = joints.mirrored();
    assert_eq!(mirrored.mirrored(), joints);
    let (a, b) = (joints.frame(0), mirrored.frame(0));
    assert!((a[20].x + b[21].x).abs() < 1e-6);
}
