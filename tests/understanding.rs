//! Descriptions from labels and measured facts: the facts of synthetic motion whose answer is
//! known, Bandai's clip names, and the held-out phrasings.

use ego4o::motion::JointSequence;
use ego4o::motion::skeleton::rest_pose;
use ego4o::understanding::facts::{Direction, Hands, Travel};
use ego4o::understanding::{ClipLabels, MotionFacts, Phrasing, describe};
use glam::{Quat, Vec3};
use wasm_bindgen_test::wasm_bindgen_test;

/// 64 frames at 20 fps of the rest pose (standing, facing +Z) moved by `pose(t, joint, position)`.
fn motion(pose: impl Fn(f32, usize, Vec3) -> Vec3) -> JointSequence {
    let rest = rest_pose();
    let floor = rest.iter().fold(f32::MAX, |low, p| low.min(p.y));
    let positions = (0..64)
        .flat_map(|frame| {
            let t = frame as f32 / 20.0;
            rest.iter().enumerate().map(move |(joint, &p)| (joint, p - Vec3::Y * floor, t)).collect::<Vec<_>>()
        })
        .map(|(joint, p, t)| pose(t, joint, p))
        .collect();
    JointSequence::new(20.0, positions).unwrap()
}

#[wasm_bindgen_test(unsupported = test)]
fn the_facts_of_known_motion() {
    let standing = MotionFacts::measure(&motion(|_, _, p| p)).unwrap();
    assert_eq!((standing.travel, standing.direction, standing.raised, standing.crouch), (Travel::InPlace, None, None, false));
    assert!(standing.turn_degrees.abs() < 1.0);

    let walking = MotionFacts::measure(&motion(|t, _, p| p + Vec3::Z * 1.2 * t)).unwrap();
    assert_eq!((walking.travel, walking.direction), (Travel::Walking, Some(Direction::Forward)));
    assert!((walking.speed_m_s - 1.2).abs() < 0.05, "{}", walking.speed_m_s);
    let backwards = MotionFacts::measure(&motion(|t, _, p| p - Vec3::Z * 3.0 * t)).unwrap();
    assert_eq!((backwards.travel, backwards.direction), (Travel::Running, Some(Direction::Backward)));
    // The person's left is +X when facing +Z.
    let sideways = MotionFacts::measure(&motion(|t, _, p| p + Vec3::X * 0.8 * t)).unwrap();
    assert_eq!(sideways.direction, Some(Direction::Left));

    // Turning anticlockwise seen from above (to the person's left) by 90 degrees over the window.
    let turning = MotionFacts::measure(&motion(|t, _, p| Quat::from_rotation_y(t / 3.15 * std::f32::consts::FRAC_PI_2) * p)).unwrap();
    assert!((turning.turn_degrees - 90.0).abs() < 3.0, "{}", turning.turn_degrees);

    // Both wrists held above the head.
    let raised = MotionFacts::measure(&motion(|_, joint, p| if joint == 20 || joint == 21 { p + Vec3::Y * 1.2 } else { p })).unwrap();
    assert_eq!(raised.raised, Some(Hands::Both));
    // The whole body lowered 0.5 m but the feet: a crouch.
    let crouching = MotionFacts::measure(&motion(|_, joint, p| if [7, 8, 10, 11].contains(&joint) { p } else { p - Vec3::Y * 0.5 })).unwrap();
    assert!(crouching.crouch);
}

#[wasm_bindgen_test(unsupported = test)]
fn bandai_clip_names_give_their_labels() {
    let labels = ClipLabels::of_clip("data/x/dataset-1_walk-back_happy_001.bvh").unwrap();
    assert_eq!((labels.content.key, labels.style.key), ("walk-back", "happy"));
    let labels = ClipLabels::of_clip("dataset-2_raise-up-left-hand_elderly_012").unwrap();
    assert_eq!((labels.content.key, labels.style.key), ("raise-up-left-hand", "elderly"));
    assert!(ClipLabels::of_clip("HDM_bd_squat1Reps_001_120").is_none());
    assert!(ClipLabels::of_clip("dataset-1_fly_happy_001").is_none());
}

#[wasm_bindgen_test(unsupported = test)]
fn descriptions_say_labels_and_facts_and_hold_out_the_reference_phrasings() {
    // Walking at 1.2 m/s along a quarter circle to the left, facing along the path.
    let rate = std::f32::consts::FRAC_PI_2 / 3.15;
    let along_arc = |t: f32| Vec3::new(1.0 - (rate * t).cos(), 0.0, (rate * t).sin()) * 1.2 / rate;
    let walking = MotionFacts::measure(&motion(|t, _, p| Quat::from_rotation_y(rate * t) * p + along_arc(t))).unwrap();
    let labels = ClipLabels::of_clip("dataset-1_walk_happy_001").unwrap();
    let reference = describe(Some(&labels), &walking, Phrasing::Reference);
    assert_eq!(reference, "A person goes for a walk joyfully, advancing forward and swinging round 90 degrees to the left.");
    for seed in 0..50 {
        let training = describe(Some(&labels), &walking, Phrasing::Training(seed));
        assert!(training.starts_with("A person ") && training.ends_with('.') && training.contains("left"), "{training}");
        for held_out in ["goes for a walk", "joyfully", "advancing forward", "swinging round"] {
            assert!(!training.contains(held_out), "{training}");
        }
    }
    // Without labels (another lab's motion) the facts alone are said.
    let standing = MotionFacts::measure(&motion(|_, _, p| p)).unwrap();
    assert_eq!(describe(None, &standing, Phrasing::Reference), "A person stays where they are.");
}
