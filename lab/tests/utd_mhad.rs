//! Real UTD-MHAD trials through the reader: MATLAB's column-major arrays in row-major order, the
//! IMU in m/s^2 and rad/s, the Kinect skeleton in a world with Y up and the subject facing +Z.

use std::path::PathBuf;

use ego4o::sensors::Slot;
use ego4o::sensors::stream::GRAVITY;
use ego4o_lab::data::utd_mhad::{ActionGroup, KINECT_TO_SMPL, trials};

fn root() -> PathBuf {
    PathBuf::from(format!("{}/../data/utd-mhad", env!("CARGO_MANIFEST_DIR")))
}

fn landmark(smpl: usize) -> usize {
    KINECT_TO_SMPL.iter().position(|&(_, s)| s == smpl).unwrap()
}

#[test]
fn a_trial_reads_in_metres_with_y_up_facing_plus_z() {
    let all = trials(&root(), &[1]).unwrap();
    assert_eq!(all.len(), 107, "27 actions x 4 takes of subject 1, one take missing from the data");
    let wave = all.iter().find(|t| t.action == 3 && t.take == 1).unwrap();
    assert_eq!((wave.slot(), wave.group()), (Slot::RightWrist, ActionGroup::Arm));
    let recording = wave.load().unwrap();
    // 50 Hz; at rest the accelerometer feels about 1 g, and the gyroscope little.
    assert!((recording.inertial[1].time_ms - 20.0).abs() < 1e-9);
    let felt = recording.inertial[0].acceleration.length();
    assert!((felt - GRAVITY).abs() < 1.5, "first sample {felt} m/s^2");
    assert!(recording.inertial.iter().all(|s| s.rate.length() < 40.0), "rates in rad/s");
    let pose = recording.truth_at(0.0);
    let (pelvis, head) = (pose[landmark(0)], pose[landmark(15)]);
    assert!((0.4..0.9).contains(&(head.y - pelvis.y)), "head {head}, pelvis {pelvis}");
    // Facing +Z with Y up puts the left hip at +X of the right one, the feet below.
    assert!(pose[landmark(1)].x > pose[landmark(2)].x, "left hip {} right hip {}", pose[landmark(1)], pose[landmark(2)]);
    assert!(pose[landmark(7)].y < pelvis.y - 0.6);
    let sit = trials(&root(), &[1]).unwrap().into_iter().find(|t| t.action == 24).unwrap();
    assert_eq!((sit.slot(), sit.group()), (Slot::RightHip, ActionGroup::SitStand));
}

#[test]
fn the_kinect_motion_of_the_adaptation_subjects_is_a_training_set() {
    use ego4o_lab::data::manifest::{Manifest, parse_parts};
    // The manifest's roots are relative to the repository, where the commands run.
    std::env::set_current_dir(format!("{}/..", env!("CARGO_MANIFEST_DIR"))).unwrap();
    let manifest = Manifest::load(&PathBuf::from("lab/datasets.json")).unwrap();
    let mut files = manifest.files(&parse_parts("utd:train").unwrap()[0]).unwrap();
    assert_eq!(files.len(), 431, "subjects 1-4");
    assert!(files.iter().all(|f| ["_s1_", "_s2_", "_s3_", "_s4_"].iter().any(|s| f.name.contains(s))));
    // Subject 1 standing up from a chair: the SMPL pelvis rises by about the height of a seat.
    files.retain(|f| f.name == "a24_s1_t1");
    let motion = ego4o_lab::data::dataset::load_motion(&files[0]).unwrap();
    let pelvis: Vec<f32> = (0..motion.frames()).map(|f| motion.frame(f)[0].y).collect();
    let rise = pelvis[pelvis.len() - 1] - pelvis[0];
    assert!((0.15..0.6).contains(&rise), "the pelvis rises {rise} m");
    let windows = ego4o_lab::data::dataset::load_windows(&files, 64, false).unwrap();
    assert_eq!(windows.windows.len(), 1, "a 3 s trial is one padded window");
}

#[test]
fn the_sensors_placement_is_what_the_adaptation_subjects_show() {
    // At the opening of each trial of subjects 1-4 (the first 0.2 s), the accelerometer feels
    // gravity upwards: standing, along the bone's up (the placement's down axis reversed) on the
    // wrist and the thigh; seated (sit to stand), the thigh level, along the axis the placement
    // says faces forward when standing. Checked per group, so that the few seated trials cannot
    // hide a thigh's forward axis the wrong way round.
    use ego4o::motion::representation::rotation_between;
    use ego4o::motion::skeleton::rest_direction;
    use ego4o_lab::data::utd_mhad::Placement;
    use glam::{Mat3, Vec3};
    let placement = Placement::default();
    let all = trials(&root(), &[1, 2, 3, 4]).unwrap();
    let groups: [(&str, fn(u32) -> bool); 3] = [("wrist", |a| a <= 21), ("thigh standing", |a| a > 21 && a != 24), ("thigh seated", |a| a == 24)];
    for (group, holds) in groups {
        let mut agreement = Vec::new();
        for trial in all.iter().filter(|t| holds(t.action)) {
            let recording = trial.load().unwrap();
            let felt = recording.inertial[..10].iter().map(|s| s.acceleration).sum::<Vec3>().normalize();
            let slot = trial.slot();
            let mounting = if slot == Slot::RightWrist { placement.wrist } else { placement.thigh };
            let bone = if trial.action == 24 { Mat3::from_quat(rotation_between(rest_direction(slot.bone().1), Vec3::Z)) } else { Mat3::IDENTITY };
            // The world's up in the device's frame: (R_bone * M)^T * Y.
            let up = (bone * mounting.device_in_bone(slot)).transpose() * Vec3::Y;
            agreement.push((trial.name(), felt.dot(up)));
        }
        let mean = agreement.iter().map(|(_, a)| a).sum::<f32>() / agreement.len() as f32;
        let off: Vec<&(String, f32)> = agreement.iter().filter(|(_, a)| *a < 0.7).collect();
        assert!(agreement.len() >= 14 && mean > 0.85 && off.len() * 5 < agreement.len(), "{group}: gravity along the placement's up, {mean:.2} on average over {} trials; off by more than 45 degrees: {off:?}", agreement.len());
    }
}

#[test]
fn the_seated_thigh_angle_is_what_the_adaptation_subjects_show() {
    // `SEATED_THIGH_FROM_HANGING_DEG`: in "sit to stand" (action 24) of subjects 1-4 the thigh
    // sensor turns from the trial's opening (seated) to its end (standing) by the seated thigh's
    // angle from hanging, read from the accelerometer's gravity alone (the first and last 0.2 s).
    use ego4o::capture::session::SEATED_THIGH_FROM_HANGING_DEG;
    use glam::Vec3;
    let mut turns: Vec<f32> = trials(&root(), &[1, 2, 3, 4])
        .unwrap()
        .iter()
        .filter(|t| t.action == 24)
        .map(|trial| {
            let inertial = trial.load().unwrap().inertial;
            let gravity = |samples: &[ego4o_lab::data::utd_mhad::InertialSample]| samples.iter().map(|s| s.acceleration).sum::<Vec3>();
            gravity(&inertial[..10]).angle_between(gravity(&inertial[inertial.len() - 10..])).to_degrees()
        })
        .collect();
    turns.sort_by(f32::total_cmp);
    let median = (turns[turns.len() / 2 - 1] + turns[turns.len() / 2]) / 2.0;
    assert_eq!(turns.len(), 16);
    assert!((median - SEATED_THIGH_FROM_HANGING_DEG).abs() < 1.5, "the thigh turns a median {median:.1} degrees (range {:.0}-{:.0}); the seated calibration takes {SEATED_THIGH_FROM_HANGING_DEG}", turns[0], turns[15]);
}
