//! The 263-dim representation against HumanML3D's own output for clip 012314, and round trips on
//! real Bandai clips. Reads the shared data in place (`../shared/data`).

use std::path::PathBuf;

use ego4o_lab::eval::metrics::max_joint_distance;
use ego4o_lab::data::files::{load_array, load_joints};
use ego4o::motion::representation::{
    CONTACT_START, FEATURE_DIM, Features, RIC_START, ROT_START, VEL_START, extract_features,
    recover_joints,
};
use ego4o::motion::skeleton::{CANONICAL_BONE_LENGTHS, bone_lengths};

fn shared(relative: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../shared/data").join(relative)
}

fn golden() -> (ego4o::motion::JointSequence, Features) {
    let joints = load_joints(shared("humanml3d-reference/new_joints/012314.npy"), 20.0).unwrap();
    let vecs = load_array(shared("humanml3d-reference/new_joint_vecs/012314.npy")).unwrap();
    assert_eq!(vecs.shape, vec![joints.frames(), FEATURE_DIM]);
    (joints, Features::new(vecs.shape[0], vecs.values).unwrap())
}

#[test]
fn canonical_bone_lengths_are_the_golden_sample_s() {
    let (joints, _) = golden();
    let measured = bone_lengths(joints.frame(0));
    println!("{measured:?}");
    for (j, (m, c)) in measured.iter().zip(CANONICAL_BONE_LENGTHS).enumerate() {
        assert!((m - c).abs() < 1e-5, "joint {j}: measured {m}, constant {c}");
    }
}

#[test]
fn recovery_reproduces_new_joints() {
    let (joints, vecs) = golden();
    let recovered = recover_joints(&vecs, 20.0).unwrap();
    let worst = max_joint_distance(&recovered, &joints);
    assert!(worst < 1e-5, "worst joint difference {worst} m");
}

fn worst_difference(ours: &Features, theirs: &Features, dims: std::ops::Range<usize>, frames: std::ops::Range<usize>) -> f32 {
    frames
        .flat_map(|t| dims.clone().map(move |d| (t, d)))
        .map(|(t, d)| (ours.frame(t)[d] - theirs.frame(t)[d]).abs())
        .fold(0.0, f32::max)
}

#[test]
fn extraction_reproduces_new_joint_vecs() {
    let (joints, vecs) = golden();
    let ours = extract_features(&joints).unwrap();
    assert_eq!(ours.frames, joints.frames() - 1);
    let all = 0..ours.frames;
    // Root height and contacts are exact.
    assert!(worst_difference(&ours, &vecs, 3..4, all.clone()) < 1e-5);
    assert!(worst_difference(&ours, &vecs, CONTACT_START..FEATURE_DIM, all.clone()) < 1e-6);
    // HumanML3D extracted this clip from one frame more than `new_joints` holds, so its smoothed
    // facing differs towards the end; the first 100 frames are out of that filter's reach.
    let interior = 0..100;
    for (name, dims) in [
        ("yaw and root velocity", 0..3),
        ("ric", RIC_START..ROT_START),
        ("rotations", ROT_START..VEL_START),
        ("velocities", VEL_START..CONTACT_START),
    ] {
        let worst = worst_difference(&ours, &vecs, dims, interior.clone());
        println!("{name}: worst interior difference {worst}");
        assert!(worst < 1e-4, "{name}: worst interior difference {worst}");
    }
}


#[test]
fn extraction_differs_only_through_the_filter_edge() {
    let (joints, vecs) = golden();
    let ours = extract_features(&joints).unwrap();
    let worst = worst_difference(&ours, &vecs, 0..CONTACT_START, 0..ours.frames);
    assert!(worst < 2e-2, "worst difference anywhere {worst}");
}
