//! Training-time widenings of the motion the models see (the coverage ablation): time warps and
//! smooth bone perturbations made from a clip's joints as it is loaded, and part recombination
//! (another window's arms on a window's body) over the loaded windows. Body-proportion jitter is
//! not among them: the 263-dim features retarget every clip to one uniform skeleton, which undoes
//! it.

use std::str::FromStr;

use glam::{Quat, Vec3};
use rand::Rng;
use rand::rngs::SmallRng;
use serde::{Deserialize, Serialize};

use ego4o::motion::JointSequence;
use ego4o::motion::representation::{BodyPart, Features, RIC_START};
use ego4o::motion::skeleton::{JOINT_COUNT, PARENTS};
use ego4o::{Error, Result};

/// One augmentation, written as in `--train hdm05:train*8+time-warp`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Augmentation {
    /// Each clip also played at 0.8x and 1.25x its pace.
    TimeWarp,
    /// Each clip also with every bone turned by a smooth random rotation of up to 12 degrees.
    BonePerturbation,
    /// Each window also with another training window's arms, and its arms on another's body.
    PartRecombination,
}

impl FromStr for Augmentation {
    type Err = Error;
    fn from_str(text: &str) -> Result<Self> {
        match text {
            "time-warp" => Ok(Augmentation::TimeWarp),
            "bone-perturbation" => Ok(Augmentation::BonePerturbation),
            "part-recombination" => Ok(Augmentation::PartRecombination),
            other => Err(Error::Shape(format!(
                "unknown augmentation '{other}' (time-warp, bone-perturbation, part-recombination)"
            ))),
        }
    }
}

/// The paces a time-warped clip is also played at.
pub const TIME_WARPS: [f32; 2] = [0.8, 1.25];

/// The largest turn of a perturbed bone, degrees.
pub const BONE_PERTURBATION_DEGREES: f32 = 12.0;

/// The clip played at `pace` times its speed, at its frame rate.
pub fn time_warped(joints: &JointSequence, pace: f32) -> Result<JointSequence> {
    JointSequence::new(joints.fps * pace, joints.positions().to_vec())?.resample(joints.fps)
}

/// Every bone (the pelvis's children included) turned about its own random axis by an angle that
/// drifts smoothly (a sinusoid of 0.2 to 1 Hz with a random phase and an amplitude up to
/// `max_degrees`); a bone's turn carries its descendants with it.
pub fn perturbed_bones(joints: &JointSequence, max_degrees: f32, rng: &mut SmallRng) -> Result<JointSequence> {
    let waves: Vec<(Vec3, f32, f32, f32)> = (0..JOINT_COUNT)
        .map(|_| {
            let axis = Vec3::new(rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0)).normalize_or(Vec3::Y);
            let amplitude = rng.random_range(0.0..max_degrees).to_radians();
            let frequency = rng.random_range(0.2..1.0);
            let phase = rng.random_range(0.0..std::f32::consts::TAU);
            (axis, amplitude, frequency, phase)
        })
        .collect();
    let mut positions = Vec::with_capacity(joints.positions().len());
    for frame in 0..joints.frames() {
        let time = frame as f32 / joints.fps;
        let pose = joints.frame(frame);
        let mut turned = [Vec3::ZERO; JOINT_COUNT];
        let mut turns = [Quat::IDENTITY; JOINT_COUNT];
        turned[0] = pose[0];
        // SMPL's order lists every parent before its children.
        for joint in 1..JOINT_COUNT {
            let parent = PARENTS[joint].expect("only the pelvis has no parent");
            let (axis, amplitude, frequency, phase) = waves[joint];
            let angle = amplitude * (std::f32::consts::TAU * frequency * time + phase).sin();
            turns[joint] = turns[parent] * Quat::from_axis_angle(axis, angle);
            turned[joint] = turned[parent] + turns[joint] * (pose[joint] - pose[parent]);
        }
        positions.extend_from_slice(&turned);
    }
    JointSequence::new(joints.fps, positions)
}

/// The feature dims of both arms (collar, shoulder, elbow, wrist).
fn arm_dims() -> Vec<usize> {
    [BodyPart::LeftArm, BodyPart::RightArm].iter().flat_map(|p| p.dims()).collect()
}

/// `body` with `donor`'s arms: their rotations and velocities as the donor has them, their
/// positions (root-relative across, absolute in height) raised by the difference of the two root
/// heights, so the arms stay on the shoulders' level of the body they join.
pub fn with_arms_of(body: &Features, donor: &Features) -> Result<Features> {
    let frames = body.frames.min(donor.frames);
    let dims = arm_dims();
    let width = body.values.len() / body.frames.max(1);
    let mut values = body.values[..frames * width].to_vec();
    for t in 0..frames {
        let (body_frame, donor_frame) = (body.frame(t), donor.frame(t));
        // Dim 3 is the root's height; ric dims are (x, y, z) per joint from RIC_START.
        let lift = body_frame[3] - donor_frame[3];
        for &d in &dims {
            let is_height = (RIC_START..RIC_START + 3 * (JOINT_COUNT - 1)).contains(&d) && (d - RIC_START) % 3 == 1;
            values[t * width + d] = donor_frame[d] + if is_height { lift } else { 0.0 };
        }
    }
    Features::new(frames, values)
}

#[cfg(test)]
mod tests {
    use super::*;
    use ego4o::motion::representation::{extract_features, recover_joints};
    use rand::SeedableRng;

    /// A body standing with its arms swinging, 65 frames at 20 fps.
    fn swinging(height: f32) -> JointSequence {
        let rest: Vec<Vec3> = ego4o::motion::skeleton::REST_DIRECTIONS
            .iter()
            .zip(ego4o::motion::skeleton::CANONICAL_BONE_LENGTHS)
            .map(|(d, l)| Vec3::from_array(*d) * l)
            .collect();
        let mut positions = Vec::new();
        for t in 0..65 {
            let mut pose = [Vec3::ZERO; JOINT_COUNT];
            pose[0] = Vec3::new(0.0, height, 0.01 * t as f32);
            for j in 1..JOINT_COUNT {
                let swing = if [18, 19, 20, 21].contains(&j) { Quat::from_rotation_x(0.5 * (t as f32 * 0.3).sin()) } else { Quat::IDENTITY };
                pose[j] = pose[PARENTS[j].unwrap()] + swing * rest[j];
            }
            positions.extend_from_slice(&pose);
        }
        JointSequence::new(20.0, positions).unwrap()
    }

    #[test]
    fn a_time_warp_changes_the_pace_not_the_path() {
        let walk = swinging(0.9);
        let fast = time_warped(&walk, 1.25).unwrap();
        assert_eq!(fast.frames(), 52);
        assert!((fast.frame(51)[0] - walk.frame(64)[0]).length() < 0.011);
        assert_eq!(time_warped(&walk, 0.8).unwrap().frames(), 81);
    }

    #[test]
    fn perturbed_bones_keep_their_lengths_and_stay_near() {
        let walk = swinging(0.9);
        let turned = perturbed_bones(&walk, BONE_PERTURBATION_DEGREES, &mut SmallRng::seed_from_u64(3)).unwrap();
        for t in [0, 30, 64] {
            let (a, b) = (walk.frame(t), turned.frame(t));
            for j in 1..JOINT_COUNT {
                let p = PARENTS[j].unwrap();
                assert!(((a[j] - a[p]).length() - (b[j] - b[p]).length()).abs() < 1e-5);
            }
            assert!((a[21] - b[21]).length() < 0.6, "the wrist moved {} m", (a[21] - b[21]).length());
        }
        assert!(walk.positions().iter().zip(turned.positions()).any(|(a, b)| (*a - *b).length() > 0.01));
    }

    #[test]
    fn grafted_arms_move_as_the_donor_s_on_the_body_s_shoulders() {
        let (low, high) = (swinging(0.7), swinging(1.0));
        let (body, donor) = (extract_features(&low).unwrap(), extract_features(&high).unwrap());
        let grafted = recover_joints(&with_arms_of(&body, &donor).unwrap(), 20.0).unwrap();
        let (expected, donor_joints) = (recover_joints(&body, 20.0).unwrap(), recover_joints(&donor, 20.0).unwrap());
        for t in [0, 20, 40] {
            let (g, e, d) = (grafted.frame(t), expected.frame(t), donor_joints.frame(t));
            // The same body here, the same arms: only the heights' shift separates them.
            assert!((g[0] - e[0]).length() < 1e-4);
            assert!(((g[20] - g[0]) - (d[20] - d[0])).length() < 1e-3, "frame {t}");
        }
    }
}
