//! UTD-MHAD subjects 1-6 (`shared/data/utd-mhad/README.md`; research use with citation): one
//! real IMU (accelerometer in g with gravity, gyroscope in degrees/s, 50 Hz, no orientation) on
//! the right wrist (actions 1-21) or the right thigh (22-27), recorded beside a Kinect v1
//! skeleton whose joints are mapped here onto the SMPL-22 joints at the same landmarks.

use std::path::{Path, PathBuf};

use glam::Vec3;
use serde::Serialize;

use super::files::load_array;
use crate::Result;
use ego4o::capture::session::{Pose, SessionOptions};
use ego4o::sensors::mounting::{DeviceAxis, Mounting};
use ego4o::motion::JointSequence;
use ego4o::motion::skeleton::JOINT_COUNT;
use ego4o::motion::window::MOTION_FPS;
use ego4o::sensors::Slot;
use ego4o::sensors::stream::GRAVITY;

/// How the IMU sat on the wrist and on the thigh. The dataset does not say; it is read from the
/// adaptation subjects' (1-4) recordings: standing, a hanging wrist's and thigh's `+x` reads
/// gravity downwards (-0.96 to -1.11 g); seated, the thigh's `-y` is up, so `-y` faced forward
/// when standing; on the wrist, `-z` is up when the forearm is held forward palm down (pushing,
/// knocking), so `-z` is the back of the wrist (docs/real-devices.md).
#[derive(Clone, Copy, Debug)]
pub struct Placement {
    pub wrist: Mounting,
    pub thigh: Mounting,
}

impl Default for Placement {
    fn default() -> Self {
        Self { wrist: Mounting::Axes { down: DeviceAxis::PlusX, out: DeviceAxis::MinusZ }, thigh: Mounting::Axes { down: DeviceAxis::PlusX, out: DeviceAxis::MinusY } }
    }
}

/// The IMU's sample rate, Hz.
pub const INERTIAL_HZ: f64 = 50.0;

/// Kinect v1 joint -> the SMPL-22 joint at the same landmark. Kinect's spine and hands have no
/// SMPL counterpart and are left out.
pub const KINECT_TO_SMPL: [(usize, usize); 17] = [
    (3, 0),   // hip centre: pelvis
    (12, 1),  // left hip
    (16, 2),  // right hip
    (13, 4),  // left knee
    (17, 5),  // right knee
    (14, 7),  // left ankle
    (18, 8),  // right ankle
    (15, 10), // left foot
    (19, 11), // right foot
    (1, 12),  // shoulder centre: neck
    (0, 15),  // head
    (4, 16),  // left shoulder
    (8, 17),  // right shoulder
    (5, 18),  // left elbow
    (9, 19),  // right elbow
    (6, 20),  // left wrist
    (10, 21), // right wrist
];

/// Joints per Kinect frame.
const KINECT_JOINTS: usize = 20;
/// Kinect's spine joint, mid-torso, which fills SMPL's spine chain.
const KINECT_SPINE: usize = 2;
/// Kinect frames averaged (centred) to take out its jitter before the motion is used: about a
/// quarter of a second at the skeleton's 17-20 frames per second.
const SMOOTHING_FRAMES: usize = 5;

/// The dataset's 27 actions, numbered from 1.
pub const ACTIONS: [&str; 27] = [
    "right arm swipe to the left",
    "right arm swipe to the right",
    "right hand wave",
    "two hand front clap",
    "right arm throw",
    "cross arms in the chest",
    "basketball shoot",
    "right hand draw x",
    "right hand draw circle (clockwise)",
    "right hand draw circle (counter clockwise)",
    "draw triangle",
    "bowling (right hand)",
    "front boxing",
    "baseball swing from right",
    "tennis right hand forehand swing",
    "arm curl (two arms)",
    "tennis serve",
    "two hand push",
    "right hand knock on door",
    "right hand catch an object",
    "right hand pick up and throw",
    "jogging in place",
    "walking in place",
    "sit to stand",
    "stand to sit",
    "forward lunge (left foot forward)",
    "squat (two arms stretch out)",
];

/// Actions grouped by what the body does, which is also where the sensor sits.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ActionGroup {
    /// Actions 1-21, the sensor on the right wrist: gestures, throws, swings.
    Arm,
    /// Jogging and walking in place (thigh).
    Locomotion,
    /// Sit to stand and stand to sit (thigh).
    SitStand,
    /// Forward lunge and squat (thigh).
    LungeSquat,
}

impl ActionGroup {
    pub const ALL: [ActionGroup; 4] = [ActionGroup::Arm, ActionGroup::Locomotion, ActionGroup::SitStand, ActionGroup::LungeSquat];

    /// The report's key.
    pub fn key(self) -> &'static str {
        match self {
            ActionGroup::Arm => "arm",
            ActionGroup::Locomotion => "locomotion",
            ActionGroup::SitStand => "sit_stand",
            ActionGroup::LungeSquat => "lunge_squat",
        }
    }
}

/// One trial: action `a`, subject `s`, take `t` (`aA_sS_tT.npy` in `inertial/` and `skeleton/`).
#[derive(Clone, Debug)]
pub struct Trial {
    pub action: u32,
    pub subject: u32,
    pub take: u32,
    root: PathBuf,
}

/// One IMU sample in the units the library's filter takes.
#[derive(Clone, Copy, Debug)]
pub struct InertialSample {
    pub time_ms: f64,
    /// Device frame, gravity included, m/s^2.
    pub acceleration: Vec3,
    /// Device frame, rad/s.
    pub rate: Vec3,
}

/// A trial's IMU samples and its Kinect joints at the SMPL landmarks ([`KINECT_TO_SMPL`]), in
/// metres in a world with Y up and the subject facing +Z (Kinect's camera frame turned half a
/// turn about Y: the subject faces the camera).
#[derive(Clone, Debug)]
pub struct Recording {
    pub inertial: Vec<InertialSample>,
    /// Per Kinect frame, the mapped joints in [`KINECT_TO_SMPL`]'s order.
    pub skeleton: Vec<[Vec3; KINECT_TO_SMPL.len()]>,
    /// Per Kinect frame, its spine joint (no SMPL joint is at it).
    pub spine: Vec<Vec3>,
}

impl Trial {
    pub fn name(&self) -> String {
        format!("a{}_s{}_t{}", self.action, self.subject, self.take)
    }

    pub fn action_name(&self) -> &'static str {
        ACTIONS[self.action as usize - 1]
    }

    /// Where the sensor is worn: the right wrist, or the right thigh (the right pocket's slot).
    pub fn slot(&self) -> Slot {
        if self.action <= 21 { Slot::RightWrist } else { Slot::RightHip }
    }

    /// The session options that replay this trial: `base`, its device worn as `placement` says.
    pub fn session_options(&self, base: SessionOptions, placement: &Placement) -> SessionOptions {
        let mut options = base;
        let slot = self.slot();
        options.mounting[slot] = if slot == Slot::RightWrist { placement.wrist } else { placement.thigh };
        options
    }

    /// The pose the trial opens in, which a calibration at its start holds: seated for "sit to
    /// stand", standing for the rest.
    pub fn opening_pose(&self) -> Pose {
        if self.action == 24 { Pose::Seated } else { Pose::Standing }
    }

    /// The pose the trial ends in: standing after "sit to stand", seated after "stand to sit",
    /// the opening pose for the rest.
    pub fn closing_pose(&self) -> Pose {
        match self.action {
            24 => Pose::Standing,
            25 => Pose::Seated,
            _ => self.opening_pose(),
        }
    }

    pub fn group(&self) -> ActionGroup {
        match self.action {
            1..=21 => ActionGroup::Arm,
            22 | 23 => ActionGroup::Locomotion,
            24 | 25 => ActionGroup::SitStand,
            _ => ActionGroup::LungeSquat,
        }
    }

    pub fn load(&self) -> Result<Recording> {
        let file = format!("{}.npy", self.name());
        let inertial = load_array(self.root.join("inertial").join(&file))?;
        if inertial.shape.len() != 2 || inertial.shape[1] != 6 || inertial.shape[0] < 2 {
            return Err(format!("{file}: inertial shape {:?} is not (N >= 2, 6)", inertial.shape).into());
        }
        let skeleton = load_array(self.root.join("skeleton").join(&file))?;
        if skeleton.shape.len() != 3 || skeleton.shape[1..] != [KINECT_JOINTS, 3] || skeleton.shape[0] < 2 {
            return Err(format!("{file}: skeleton shape {:?} is not (T >= 2, 20, 3)", skeleton.shape).into());
        }
        if inertial.values.iter().chain(&skeleton.values).any(|v| !v.is_finite()) {
            return Err(format!("{file}: holds NaN or an infinite value").into());
        }
        let inertial = inertial
            .values
            .chunks_exact(6)
            .enumerate()
            .map(|(i, row)| InertialSample {
                time_ms: i as f64 * 1000.0 / INERTIAL_HZ,
                acceleration: Vec3::from_slice(&row[..3]) * GRAVITY,
                rate: Vec3::from_slice(&row[3..]).map(f32::to_radians),
            })
            .collect();
        let frames = || skeleton.values.chunks_exact(KINECT_JOINTS * 3);
        let joint = |frame: &[f32], kinect: usize| Vec3::new(-frame[kinect * 3], frame[kinect * 3 + 1], -frame[kinect * 3 + 2]);
        Ok(Recording {
            inertial,
            skeleton: frames().map(|frame| KINECT_TO_SMPL.map(|(kinect, _)| joint(frame, kinect))).collect(),
            spine: frames().map(|frame| joint(frame, KINECT_SPINE)).collect(),
        })
    }

    /// The trial whose skeleton file is `path` (`<root>/skeleton/aA_sS_tT.npy`).
    pub fn at(path: &Path) -> Result<Self> {
        let bad = || format!("{}: not a UTD-MHAD skeleton file (<root>/skeleton/aA_sS_tT.npy)", path.display());
        let root = path.parent().filter(|dir| dir.ends_with("skeleton")).and_then(Path::parent).ok_or_else(bad)?;
        match path.file_stem().and_then(|s| s.to_str()).and_then(trial_numbers) {
            Some([action @ 1..=27, subject, take]) => Ok(Trial { action, subject, take, root: root.to_path_buf() }),
            _ => Err(bad().into()),
        }
    }
}

impl Recording {
    /// The span the IMU covers, milliseconds.
    pub fn span_ms(&self) -> f64 {
        self.inertial.last().map_or(0.0, |s| s.time_ms)
    }

    /// The Kinect joints at `time_ms`, interpolated: the two streams start and stop together, so
    /// the skeleton's frames are spread evenly over the IMU's span.
    pub fn truth_at(&self, time_ms: f64) -> [Vec3; KINECT_TO_SMPL.len()] {
        let last = self.skeleton.len() - 1;
        let position = (time_ms / self.span_ms()).clamp(0.0, 1.0) * last as f64;
        let (before, fraction) = ((position.floor() as usize).min(last), (position - position.floor()) as f32);
        let after = (before + 1).min(last);
        std::array::from_fn(|k| self.skeleton[before][k].lerp(self.skeleton[after][k], fraction))
    }
}

impl Recording {
    /// The Kinect skeleton as SMPL-22 motion at 20 fps, for training on the trial's motion: the
    /// mapped joints where Kinect has them, SMPL's spine and collars between them (spine1 two
    /// fifths of the way from the pelvis to Kinect's spine joint, spine2 at it, spine3 a quarter
    /// of the way on to the neck; each collar two fifths of the way from the neck to its
    /// shoulder), smoothed over [`SMOOTHING_FRAMES`] Kinect frames.
    pub fn smpl_motion(&self) -> Result<JointSequence> {
        let frames = self.skeleton.len();
        let smoothed = |k: usize, series: &dyn Fn(usize) -> Vec3| -> Vec3 {
            let half = SMOOTHING_FRAMES / 2;
            let (from, to) = (k.saturating_sub(half), (k + half).min(frames - 1));
            (from..=to).map(series).sum::<Vec3>() / (to - from + 1) as f32
        };
        let mut positions = Vec::with_capacity(frames * JOINT_COUNT);
        for k in 0..frames {
            let mut pose = [Vec3::ZERO; JOINT_COUNT];
            for (mapped, &(_, smpl)) in KINECT_TO_SMPL.iter().enumerate() {
                pose[smpl] = smoothed(k, &|f| self.skeleton[f][mapped]);
            }
            let spine = smoothed(k, &|f| self.spine[f]);
            pose[3] = pose[0].lerp(spine, 0.4);
            pose[6] = spine;
            pose[9] = spine.lerp(pose[12], 0.25);
            pose[13] = pose[12].lerp(pose[16], 0.4);
            pose[14] = pose[12].lerp(pose[17], 0.4);
            positions.extend(pose);
        }
        let fps = (frames - 1) as f64 / (self.span_ms() / 1000.0);
        JointSequence::new(fps as f32, positions)?.resample(MOTION_FPS).map_err(Into::into)
    }
}

/// Action, subject and take from a file stem `aA_sS_tT`.
fn trial_numbers(stem: &str) -> Option<[u32; 3]> {
    let numbers: Vec<u32> = stem.split('_').filter_map(|part| part.get(1..)?.parse().ok()).collect();
    numbers.try_into().ok()
}

/// The trials of `subjects` under `root`, ordered by action, subject and take.
pub fn trials(root: &Path, subjects: &[u32]) -> Result<Vec<Trial>> {
    let folder = root.join("inertial");
    let entries = std::fs::read_dir(&folder).map_err(|e| format!("{}: {e} (run scripts/unpack-data)", folder.display()))?;
    let mut trials = Vec::new();
    for entry in entries {
        let name = entry?.file_name().to_string_lossy().into_owned();
        let Some(stem) = name.strip_suffix(".npy") else { continue };
        let Some([action, subject, take]) = trial_numbers(stem) else {
            return Err(format!("{}: {name} is not named aA_sS_tT.npy", folder.display()).into());
        };
        if !(1..=27).contains(&action) {
            return Err(format!("{}: {name} names action {action}; UTD-MHAD has 1 to 27", folder.display()).into());
        }
        if subjects.contains(&subject) {
            trials.push(Trial { action, subject, take, root: root.to_path_buf() });
        }
    }
    trials.sort_by_key(|t| (t.action, t.subject, t.take));
    Ok(trials)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn truth_is_interpolated_over_the_imu_span() {
        let frame = |x: f32| [Vec3::new(x, 0.0, 0.0); KINECT_TO_SMPL.len()];
        let sample = |i: usize| InertialSample { time_ms: i as f64 * 20.0, acceleration: Vec3::Y * GRAVITY, rate: Vec3::ZERO };
        let recording = Recording { inertial: (0..11).map(sample).collect(), skeleton: vec![frame(0.0), frame(1.0), frame(2.0)], spine: vec![Vec3::ZERO; 3] };
        // 200 ms span, three frames: frame 1 at 100 ms.
        assert_eq!(recording.truth_at(100.0)[0].x, 1.0);
        assert!((recording.truth_at(150.0)[3].x - 1.5).abs() < 1e-6);
        assert_eq!(recording.truth_at(1e6)[0].x, 2.0);
    }

    #[test]
    fn the_kinect_skeleton_becomes_smpl_motion_at_20_fps() {
        // Two seconds of the rest pose's landmarks at 19 Kinect frames a second, the spine joint
        // at SMPL's spine2.
        let rest = ego4o::motion::skeleton::rest_pose();
        let frames = 39;
        let recording = Recording {
            inertial: (0..101).map(|i| InertialSample { time_ms: i as f64 * 20.0, acceleration: Vec3::Y * GRAVITY, rate: Vec3::ZERO }).collect(),
            skeleton: vec![KINECT_TO_SMPL.map(|(_, smpl)| rest[smpl]); frames],
            spine: vec![rest[6]; frames],
        };
        let motion = recording.smpl_motion().unwrap();
        assert_eq!(motion.frames(), 41, "two seconds at 20 fps");
        let pose = motion.frame(20);
        for (_, smpl) in KINECT_TO_SMPL {
            assert!((pose[smpl] - rest[smpl]).length() < 1e-5, "joint {smpl}");
        }
        // The filled joints lie on the chain between their neighbours.
        assert_eq!(pose[6], rest[6]);
        assert!(pose[3].y > pose[0].y && pose[3].y < pose[6].y);
        assert!(pose[9].y > pose[6].y && pose[9].y < pose[12].y);
        assert!(pose[13].x > pose[12].x.min(pose[16].x) && pose[13].x < pose[12].x.max(pose[16].x));
    }

    #[test]
    fn a_file_outside_a_skeleton_folder_is_not_a_trial() {
        assert_eq!(Trial::at(Path::new("data/utd-mhad/skeleton/a24_s3_t2.npy")).unwrap().name(), "a24_s3_t2");
        assert!(Trial::at(Path::new("data/utd-mhad/inertial/a24_s3_t2.npy")).is_err());
        assert!(Trial::at(Path::new("data/utd-mhad/skeleton/a28_s3_t2.npy")).is_err());
    }
}
