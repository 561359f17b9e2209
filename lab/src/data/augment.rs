//! Training-time widenings of the motion the models see (the coverage ablation): time warps,
//! smooth bone perturbations, seated copies and calmed arm swings made from a clip's joints as it is loaded, and part
//! recombination (another window's arms on a window's body) over the loaded windows. Body-proportion jitter is
//! not among them: the 263-dim features retarget every clip to one uniform skeleton, which undoes
//! it.

use std::str::FromStr;

use glam::{Quat, Vec3};
use rand::Rng;
use rand::rngs::SmallRng;
use serde::{Deserialize, Serialize};

use ego4o::motion::JointSequence;
use ego4o::motion::representation::{BodyPart, Features, RIC_START, hips_facing};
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
    /// One clip in [`SEATED_EVERY`] also seated: its upper body as it moved, on a lower body
    /// sitting on a chair ([`seated`]). No data set here has people seated on a chair (UTD-MHAD's
    /// Kinect folds a seated thigh down), so a pocketed phone on a seated thigh meets a pose the
    /// models never learnt.
    Seated,
    /// Each clip also with its arms' swing calmed ([`calm_arms`]): Bandai's actors swing their
    /// arms far harder than people walking with a watch (their virtual left wrist reads 6.79 m/s^2
    /// over stride windows, a real watch 3.11: `eval real`'s `bandai_strides`).
    CalmArms,
}

impl FromStr for Augmentation {
    type Err = Error;
    fn from_str(text: &str) -> Result<Self> {
        match text {
            "time-warp" => Ok(Augmentation::TimeWarp),
            "bone-perturbation" => Ok(Augmentation::BonePerturbation),
            "part-recombination" => Ok(Augmentation::PartRecombination),
            "seated" => Ok(Augmentation::Seated),
            "calm-arms" => Ok(Augmentation::CalmArms),
            other => Err(Error::Shape(format!(
                "unknown augmentation '{other}' (time-warp, bone-perturbation, part-recombination, seated, calm-arms)"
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

/// The share of an arm's swing a calmed copy keeps: drawn per clip.
const CALM_SWING_KEPT: std::ops::Range<f32> = 0.25..0.75;

/// Frames either side of a frame over which an arm's held direction is its mean: about one
/// stride at 20 fps, so a swing averages out.
const CALM_HALF_SPAN: usize = 10;

/// The upper arms and forearms, (parent, child) joints, upper arms first.
const ARM_BONES: [(usize, usize); 4] = [(16, 18), (18, 20), (17, 19), (19, 21)];

/// The clip with each arm bone turned from its direction towards that direction's mean over
/// the frames around it (seen from the body's heading, so turning is not taken for a swing),
/// keeping a random share of the swing ([`CALM_SWING_KEPT`], one per clip); bone lengths and
/// the rest of the body are the clip's.
pub fn calm_arms(joints: &JointSequence, rng: &mut SmallRng) -> Result<JointSequence> {
    let kept = rng.random_range(CALM_SWING_KEPT);
    let n = joints.frames();
    let headings: Vec<Quat> = (0..n).map(|f| heading(joints.frame(f))).collect();
    let local: Vec<[Vec3; 4]> = (0..n)
        .map(|f| {
            let pose = joints.frame(f);
            ARM_BONES.map(|(parent, child)| headings[f].inverse() * (pose[child] - pose[parent]).normalize_or(Vec3::NEG_Y))
        })
        .collect();
    let mut positions = joints.positions().to_vec();
    for frame in 0..n {
        let span = frame.saturating_sub(CALM_HALF_SPAN)..(frame + CALM_HALF_SPAN + 1).min(n);
        let original = joints.frame(frame);
        let pose = &mut positions[frame * JOINT_COUNT..(frame + 1) * JOINT_COUNT];
        for (bone, &(parent, child)) in ARM_BONES.iter().enumerate() {
            let held = local[span.clone()].iter().map(|d| d[bone]).sum::<Vec3>().normalize_or(local[frame][bone]);
            let direction = headings[frame] * towards(held, local[frame][bone], kept);
            // The parent has moved already: upper arms come before forearms.
            pose[child] = pose[parent] + direction * (original[child] - original[parent]).length();
        }
    }
    JointSequence::new(joints.fps, positions)
}

/// One clip in this many gets a seated copy (by its name), so most of a set stays standing.
pub const SEATED_EVERY: u64 = 3;

/// A seated thigh's angle from hanging, degrees: the range drawn per clip (people sit from
/// sloping thighs on a high seat to level ones; UTD-MHAD's adaptation subjects show 63-81).
const SEATED_THIGH_DEGREES: std::ops::Range<f32> = 65.0..92.0;

/// The turn about the vertical from facing +Z to facing as `pose`'s hips do.
fn heading(pose: &[Vec3]) -> Quat {
    let f = hips_facing(pose).unwrap_or(Vec3::Z);
    Quat::from_rotation_y(f.x.atan2(f.z))
}

/// `from` turned towards `to` by the share `s` of the turn between them (unit vectors).
fn towards(from: Vec3, to: Vec3, s: f32) -> Vec3 {
    Quat::IDENTITY.slerp(Quat::from_rotation_arc(from, to), s) * from
}

/// The share of a seated copy's arms that rest, the hand on the thigh: seated people mostly
/// rest their hands (so a watch on a seated wearer points forward, as the seated calibration
/// takes it), and the rest keep the clip's gestures.
const RESTING_ARM_SHARE: f64 = 0.67;

/// A resting forearm's angle from hanging, degrees (level is 90): from the elbow down to the
/// thigh or across it.
const RESTING_FOREARM_DEGREES: std::ops::Range<f32> = 55.0..100.0;

/// Frames a seated copy takes to sit down or stand up: 1 to 1.8 s at 20 fps.
const TRANSITION_FRAMES: std::ops::Range<usize> = 20..36;

/// The clip on a chair, seated throughout, or sitting down or standing up partway (one of the
/// three at random): while seated the pelvis stays where the body sat (or stands up), facing as
/// it did then; the hips and upper body move about the pelvis as in the clip (turned with it);
/// each thigh is forward and sloping down to the knee (a random angle per clip, splayed a little,
/// swaying by a few degrees), each shin down to the floor (a random lean), the feet on the floor
/// where the clip's feet were lowest; each arm rests, the hand on the thigh, or moves as in the
/// clip ([`RESTING_ARM_SHARE`]). Sitting down and standing up turn each bone from the
/// clip's pose to the seated one over 1 to 1.8 s. Bone lengths are the clip's own.
pub fn seated(joints: &JointSequence, rng: &mut SmallRng) -> Result<JointSequence> {
    let n = joints.frames();
    if n == 0 {
        return Err(Error::Shape("an empty clip cannot be seated".into()));
    }
    let span = rng.random_range(TRANSITION_FRAMES);
    let smooth = |x: f32| {
        let x = x.clamp(0.0, 1.0);
        x * x * (3.0 - 2.0 * x)
    };
    // Each frame's share of seated (1) against the clip's own pose (0), and the frame whose place
    // and heading the seat takes.
    let (seatedness, anchor): (Vec<f32>, usize) = match rng.random_range(0..3) {
        1 if n >= 3 * span => {
            let start = rng.random_range(n / 5..n - 2 * span);
            ((0..n).map(|t| smooth((t as f32 - start as f32) / span as f32)).collect(), start)
        }
        2 if n >= 3 * span => {
            let end = rng.random_range(2 * span..n - n / 5);
            ((0..n).map(|t| 1.0 - smooth((t as f32 - (end - span) as f32) / span as f32)).collect(), end)
        }
        _ => (vec![1.0; n], 0),
    };
    let seat = joints.frame(anchor);
    let seat_turn = heading(seat);
    let floor = joints.positions().chunks_exact(JOINT_COUNT).flat_map(|pose| [7, 8, 10, 11].map(|j| pose[j].y)).fold(f32::MAX, f32::min);
    // (hip, knee, ankle, foot, side: +1 left, -1 right)
    let legs = [(1, 4, 7, 10, 1.0f32), (2, 5, 8, 11, -1.0)];
    let shapes: Vec<(f32, f32, f32, f32, f32)> = legs
        .iter()
        .map(|_| {
            let thigh = rng.random_range(SEATED_THIGH_DEGREES).to_radians();
            let splay = rng.random_range(0.0f32..15.0).to_radians();
            let shin = rng.random_range(-10.0f32..20.0).to_radians();
            let sway_hz = rng.random_range(0.1f32..0.5);
            let phase = rng.random_range(0.0..std::f32::consts::TAU);
            (thigh, splay, shin, sway_hz, phase)
        })
        .collect();
    // (shoulder, elbow, wrist, side): while seated an arm rests, its hand on the thigh, or goes
    // on moving as in the clip.
    let arms = [(16, 18, 20, 1.0f32), (17, 19, 21, -1.0)];
    let resting_arms: Vec<Option<(Vec3, Vec3)>> = arms
        .iter()
        .map(|&(_, _, _, side)| {
            rng.random_bool(RESTING_ARM_SHARE).then(|| {
                let upper = rng.random_range(5.0f32..30.0).to_radians();
                let abduction = rng.random_range(0.0f32..12.0).to_radians();
                let forearm = rng.random_range(RESTING_FOREARM_DEGREES).to_radians();
                let inward = rng.random_range(0.0f32..25.0).to_radians();
                let upper_arm = Vec3::new(side * abduction.sin(), -upper.cos(), upper.sin()).normalize();
                let lower_arm = Vec3::new(-side * inward.sin() * forearm.sin(), -forearm.cos(), inward.cos() * forearm.sin());
                (seat_turn * upper_arm, seat_turn * lower_arm)
            })
        })
        .collect();
    // Seated, each shin and foot keeps one direction; only the thighs sway.
    let still_bones: Vec<(Vec3, Vec3)> = legs
        .iter()
        .zip(&shapes)
        .map(|(&(_, _, ankle, foot, _), &(_, _, shin, _, _))| (seat_turn * Vec3::new(0.0, -shin.cos(), shin.sin()), (seat[foot] - seat[ankle]).normalize_or(Vec3::Z)))
        .collect();
    let sway = 4.0f32.to_radians();
    let mut positions = Vec::with_capacity(joints.positions().len());
    for frame in 0..n {
        let (time, pose, s) = (frame as f32 / joints.fps, joints.frame(frame), seatedness[frame]);
        let about_pelvis = Quat::IDENTITY.slerp(seat_turn * heading(pose).inverse(), s);
        let mut body = [Vec3::ZERO; JOINT_COUNT];
        for joint in 1..JOINT_COUNT {
            body[joint] = about_pelvis * (pose[joint] - pose[0]);
        }
        for ((&(hip, knee, ankle, foot, side), &(thigh, splay, _, sway_hz, phase)), &(seated_shin, seated_foot)) in legs.iter().zip(&shapes).zip(&still_bones) {
            let thigh = thigh + sway * (std::f32::consts::TAU * sway_hz * time + phase).sin();
            let seated_thigh = seat_turn * Vec3::new(side * splay.sin() * thigh.sin(), -thigh.cos(), splay.cos() * thigh.sin());
            let (thigh_bone, shin_bone, foot_bone) = (body[knee] - body[hip], body[ankle] - body[knee], body[foot] - body[ankle]);
            body[knee] = body[hip] + towards(thigh_bone.normalize_or(Vec3::NEG_Y), seated_thigh, s) * thigh_bone.length();
            body[ankle] = body[knee] + towards(shin_bone.normalize_or(Vec3::NEG_Y), seated_shin, s) * shin_bone.length();
            body[foot] = body[ankle] + towards(foot_bone.normalize_or(Vec3::Z), seated_foot, s) * foot_bone.length();
        }
        for (&(shoulder, elbow, wrist, _), resting) in arms.iter().zip(&resting_arms) {
            let Some((upper_arm, lower_arm)) = resting else { continue };
            let (upper_bone, lower_bone) = (body[elbow] - body[shoulder], body[wrist] - body[elbow]);
            body[elbow] = body[shoulder] + towards(upper_bone.normalize_or(Vec3::NEG_Y), *upper_arm, s) * upper_bone.length();
            body[wrist] = body[elbow] + towards(lower_bone.normalize_or(Vec3::NEG_Y), *lower_arm, s) * lower_bone.length();
        }
        // Seated at all, the body stays where it sits; its height puts the feet on the floor.
        let lowest = [7, 8, 10, 11].map(|j| body[j].y).into_iter().fold(f32::MAX, f32::min);
        let place = if s > 0.0 { seat[0] } else { pose[0] };
        let pelvis = Vec3::new(place.x, pose[0].y + s * (floor - lowest - pose[0].y), place.z);
        positions.extend(body.iter().map(|p| *p + pelvis));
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
        swinging_for(height, 65)
    }

    /// ...for `frames` frames.
    fn swinging_for(height: f32, frames: usize) -> JointSequence {
        let rest: Vec<Vec3> = ego4o::motion::skeleton::REST_DIRECTIONS
            .iter()
            .zip(ego4o::motion::skeleton::CANONICAL_BONE_LENGTHS)
            .map(|(d, l)| Vec3::from_array(*d) * l)
            .collect();
        let mut positions = Vec::new();
        for t in 0..frames {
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
    fn calmed_arms_keep_a_share_of_the_swing_their_lengths_and_the_rest_of_the_body() {
        let walk = swinging_for(0.9, 140);
        let calm = calm_arms(&walk, &mut SmallRng::seed_from_u64(3)).unwrap();
        // The forearm's range of angles from hanging, away from the clip's ends.
        let swing = |clip: &JointSequence| {
            let angles: Vec<f32> = (20..120).map(|f| (clip.frame(f)[20] - clip.frame(f)[18]).normalize().angle_between(Vec3::NEG_Y)).collect();
            angles.iter().cloned().fold(f32::MIN, f32::max) - angles.iter().cloned().fold(f32::MAX, f32::min)
        };
        let kept = swing(&calm) / swing(&walk);
        assert!((0.2..0.8).contains(&kept), "kept {kept} of the swing");
        for f in [0, 57, 139] {
            let (a, b) = (walk.frame(f), calm.frame(f));
            for (parent, child) in ARM_BONES {
                assert!(((b[child] - b[parent]).length() - (a[child] - a[parent]).length()).abs() < 1e-5, "bone {parent}-{child} keeps its length");
            }
            for j in (0..JOINT_COUNT).filter(|j| ![18, 19, 20, 21].contains(j)) {
                assert!(a[j].distance(b[j]) < 1e-6, "joint {j} stays");
            }
        }
    }

    #[test]
    fn seated_copies_sit_on_the_clip_s_floor_rest_their_hands_and_sit_down_or_stand_up() {
        let walk = swinging_for(0.9, 140);
        let floor = walk.positions().chunks_exact(JOINT_COUNT).flat_map(|p| [7, 8, 10, 11].map(|j| p[j].y)).fold(f32::MAX, f32::min);
        let is_seated = |pose: &[Vec3]| {
            [(1, 4), (2, 5)].iter().all(|&(hip, knee)| {
                let from_hanging = (pose[knee] - pose[hip]).normalize().angle_between(Vec3::NEG_Y).to_degrees();
                (60.0..97.0).contains(&from_hanging) && (pose[knee] - pose[hip]).z > 0.0
            })
        };
        let (mut kinds, mut arm_kinds) = (std::collections::HashSet::new(), std::collections::HashSet::new());
        for seed in 0..12 {
            let sitting = seated(&walk, &mut SmallRng::seed_from_u64(seed)).unwrap();
            let last = sitting.frames() - 1;
            for t in 0..sitting.frames() {
                let (a, b) = (walk.frame(t), sitting.frame(t));
                for j in 1..JOINT_COUNT {
                    let p = PARENTS[j].unwrap();
                    assert!(((a[j] - a[p]).length() - (b[j] - b[p]).length()).abs() < 1e-4, "seed {seed}, frame {t}, bone {j}");
                }
            }
            let (first, end) = (is_seated(sitting.frame(0)), is_seated(sitting.frame(last)));
            for (t, seated_there) in [(0, first), (last, end)] {
                let (a, b) = (walk.frame(t), sitting.frame(t));
                if seated_there {
                    assert!(a[0].y - b[0].y > 0.15, "seated, the pelvis sits {} m lower", a[0].y - b[0].y);
                    // Each arm rests with the forearm forward, or swings about the pelvis as it
                    // did (the clip walks straight: no turn).
                    for (elbow, wrist) in [(18, 20), (19, 21)] {
                        let forearm = b[wrist] - b[elbow];
                        let resting = (50.0..105.0).contains(&forearm.normalize().angle_between(Vec3::NEG_Y).to_degrees()) && forearm.z > 0.0;
                        let as_clip = ((b[wrist] - b[0]) - (a[wrist] - a[0])).length() < 1e-4;
                        assert!(resting || as_clip, "seed {seed}, frame {t}: the forearm neither rests nor swings as it did");
                        arm_kinds.insert(resting);
                    }
                    let lowest = [7, 8, 10, 11].map(|j| b[j].y).into_iter().fold(f32::MAX, f32::min);
                    assert!((lowest - floor).abs() < 1e-4);
                } else {
                    assert!((a[0] - b[0]).length() < 1e-4 || t == last, "standing, the clip's own pose");
                }
            }
            // Seated, the body does not travel: the walk's 1.4 m shrinks.
            let travel = ((sitting.frame(last)[0] - sitting.frame(0)[0]) * Vec3::new(1.0, 0.0, 1.0)).length();
            match (first, end) {
                (true, true) => assert!(travel < 1e-4),
                (false, true) | (true, false) => assert!(travel > 0.1 && travel < 1.3, "seed {seed}: travelled {travel} m"),
                (false, false) => panic!("seed {seed}: never seated"),
            }
            kinds.insert((first, end));
        }
        assert_eq!(kinds.len(), 3, "seated throughout, sitting down and standing up all occur");
        assert_eq!(arm_kinds.len(), 2, "seated arms both rest and move as in the clip");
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
