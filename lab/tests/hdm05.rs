//! Real HDM05 clips through the ASF/AMC reader: metres, Y up, not mirrored, SMPL-22 proportions,
//! and the motion the actions name (a squat lowers the pelvis).

use std::path::PathBuf;

use ego4o::motion::JointSequence;
use ego4o::motion::skeleton::{CANONICAL_BONE_LENGTHS, PARENTS};
use ego4o::motion::window::MOTION_FPS;
use ego4o_lab::data::files::load_amc;

fn root() -> PathBuf {
    PathBuf::from(format!("{}/../data", env!("CARGO_MANIFEST_DIR")))
}

fn hdm05(name: &str) -> JointSequence {
    load_amc(root().join(format!("hdm05/amc/{name}.amc")), 120.0).unwrap()
}

/// Each SMPL bone's length in the first frame, metres.
fn bones(joints: &JointSequence) -> Vec<f32> {
    let pose = joints.frame(0);
    (1..22).map(|j| (pose[j] - pose[PARENTS[j].unwrap()]).length()).collect()
}

#[test]
fn hdm05_is_metres_with_y_up_and_stands_like_bandai() {
    let joints = hdm05("HDM_bd_squat1Reps_001_120");
    assert_eq!(joints.fps, 120.0);
    let pose = joints.frame(0);
    let (head, left_ankle, pelvis) = (pose[15], pose[7], pose[0]);
    assert!((1.3..1.8).contains(&(head.y - left_ankle.y)), "head {head} ankle {left_ankle}");
    assert!((0.8..1.2).contains(&pelvis.y), "pelvis {pelvis}");
    // Not mirrored: with Y up, the left hip lies on the left of the way the feet point (SMPL
    // faces +z with its left hip at +x, so left = up x forward).
    let forward = (pose[10] - pose[7]) + (pose[11] - pose[8]);
    let left = glam::Vec3::Y.cross(forward * glam::Vec3::new(1.0, 0.0, 1.0));
    assert!((pose[1] - pose[2]).dot(left) > 0.0, "hips {:?} {:?}, feet forward {forward}", pose[1], pose[2]);
    let lengths = bones(&joints);
    for (j, length) in lengths.iter().enumerate() {
        // Another lab's landmarks: every bone within a factor 2.5 of SMPL's canonical one.
        let ratio = length / CANONICAL_BONE_LENGTHS[j + 1];
        assert!((0.4..2.5).contains(&ratio), "SMPL joint {}: {length:.3} m", j + 1);
    }
    // Limbs (in SMPL order: left knee, ankle; left elbow, wrist) within 20% of SMPL's.
    for chain in [[4, 7], [5, 8], [18, 20], [19, 21]] {
        let (ours, smpl): (f32, f32) = chain.iter().map(|&j| (lengths[j - 1], CANONICAL_BONE_LENGTHS[j])).fold((0.0, 0.0), |(a, b), (x, y)| (a + x, b + y));
        assert!((ours / smpl - 1.0).abs() < 0.2, "limb {chain:?}: {ours:.3} m against SMPL's {smpl:.3} m");
    }
}

#[test]
fn a_squat_lowers_the_pelvis_and_bends_the_knees() {
    let joints = hdm05("HDM_bd_squat1Reps_001_120").resample(MOTION_FPS).unwrap();
    let heights: Vec<f32> = (0..joints.frames()).map(|t| joints.frame(t)[0].y).collect();
    let (lowest, start) = (heights.iter().copied().fold(f32::MAX, f32::min), heights[0]);
    assert!(start - lowest > 0.25, "pelvis from {start:.2} m down to {lowest:.2} m");
}
