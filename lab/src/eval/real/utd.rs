//! UTD-MHAD against its Kinect skeleton: each trial captured from its own IMU and from the same
//! device held motionless, beside the person's first frame held, scored at the SMPL landmarks.

use std::path::Path;

use glam::{DVec3, Vec3};
use serde::Serialize;

use super::{Applied, Calibration, FRAME_MS, Quartiles, Refused, Replayed, elevation_deg, from_hanging_deg, holds_still, input_elevations, replay};
use crate::Result;
use crate::data::utd_mhad::{self, ActionGroup, InertialSample, KINECT_TO_SMPL, Placement, Recording, Trial};
use crate::eval::metrics::{aligned_pose_error, procrustes};
use crate::report::OrderedMap;
use ego4o::capture::Pipeline;
use ego4o::capture::session::{Pose, SEATED_THIGH_FROM_HANGING_DEG, SessionOptions};
use ego4o::motion::skeleton::JOINT_COUNT;
use ego4o::motion::representation::Features;
use ego4o::motion::window::{MIN_PADDED_FRAMES, MOTION_FPS, WINDOW_FRAMES, padded_windows};
use ego4o::sensors::{ImuWindow, Slot};

/// UTD-MHAD calibrates standing over the first stretch this long in which the device holds
/// still, within the trial's first second (many trials open mid-motion), ms.
const UTD_CALIBRATION_MS: f64 = 400.0;
/// Calibration must end within this much of a trial's start, ms: the trials open in the pose they
/// are calibrated in, and the Kinect shows the forearm within 20 degrees of hanging until then.
const OPENING_MS: f64 = 1000.0;
/// Holding still, as a page waiting to calibrate would judge it from the raw device: mean
/// gyroscope rate below this, rad/s...
const STILL_RATE: f32 = 0.3;
/// ...and the accelerometer's magnitude varying less than this (std), m/s^2.
const STILL_ACCELERATION_STD: f32 = 0.5;
/// The same device held motionless: every sample the mean of the calibration segment's
/// acceleration, no rotation.
fn motionless(samples: &[InertialSample], calibration: Calibration) -> Vec<InertialSample> {
    let held: Vec<&InertialSample> = samples.iter().filter(|s| s.time_ms < calibration.at_ms && s.time_ms >= calibration.at_ms - calibration.seconds * 1000.0).collect();
    let still = held.iter().map(|s| s.acceleration).sum::<Vec3>() / held.len().max(1) as f32;
    samples.iter().map(|s| InertialSample { acceleration: still, rate: Vec3::ZERO, ..*s }).collect()
}

/// One method on one trial (or averaged over trials), mm.
#[derive(Clone, Debug, Default, Serialize)]
pub struct TrialScores {
    /// After one similarity transform (rotation, translation, scale) for the whole trial.
    pub mpjpe_sim_mm: f64,
    /// After a similarity transform per frame.
    pub pa_mpjpe_mm: f64,
    /// The sensed limb's joints (right elbow and wrist, or right knee and ankle) after the trial's
    /// transform.
    pub limb_mm: f64,
    /// Pearson correlation of the sensed joint's (right wrist's, right knee's) height with the
    /// truth's; `None` where either does not vary (a held frame).
    pub height_correlation: Option<f64>,
    /// The same for its speed.
    pub speed_correlation: Option<f64>,
    /// The output pelvis's mean speed, m/s, as given out (before any alignment): what a still
    /// sensor should keep near zero.
    pub pelvis_speed_m_s: f64,
    /// The vertical part of it: how fast the pelvis rises and sinks, m/s.
    pub pelvis_vertical_speed_m_s: f64,
    /// Mean difference between the sensed bone's (forearm's or thigh's) angle from vertical and
    /// the truth's, degrees: free of heading, so it needs no alignment.
    pub bone_elevation_error_deg: f64,
}

/// The sensed bone's mapped joints (parent, child).
fn sensed_bone(slot: Slot) -> (usize, usize) {
    let (parent, child) = slot.bone();
    (mapped_index(parent), mapped_index(child))
}

/// The mapped joints of each frame.
type Mapped = [Vec3; KINECT_TO_SMPL.len()];

fn mapped_index(smpl: usize) -> usize {
    KINECT_TO_SMPL.iter().position(|&(_, s)| s == smpl).expect("the sensed joints are mapped")
}

/// The sensed limb's SMPL joints, and the one whose height and speed are correlated.
fn sensed_joints(slot: Slot) -> ([usize; 2], usize) {
    match slot {
        Slot::RightWrist => ([19, 21], 21),
        _ => ([5, 8], 5),
    }
}

fn pearson(a: &[f64], b: &[f64]) -> Option<f64> {
    let n = a.len().min(b.len()) as f64;
    let (ma, mb) = (a.iter().sum::<f64>() / n, b.iter().sum::<f64>() / n);
    let (mut ab, mut aa, mut bb) = (0.0, 0.0, 0.0);
    for (x, y) in a.iter().zip(b) {
        ab += (x - ma) * (y - mb);
        aa += (x - ma).powi(2);
        bb += (y - mb).powi(2);
    }
    (aa > 1e-12 && bb > 1e-12).then(|| ab / (aa * bb).sqrt())
}

/// Scores predicted against true mapped joints, frame by frame.
fn score(predicted: &[Mapped], truth: &[Mapped], slot: Slot) -> TrialScores {
    let flat = |frames: &[Mapped]| frames.iter().flatten().copied().collect::<Vec<Vec3>>();
    let (points, targets) = (flat(predicted), flat(truth));
    let aligned: Vec<DVec3> = procrustes(&points, &targets);
    let error = |i: usize| (aligned[i] - targets[i].as_dvec3()).length();
    let joints = KINECT_TO_SMPL.len();
    let mpjpe_sim = (0..aligned.len()).map(error).sum::<f64>() / aligned.len() as f64;
    let pa = predicted.iter().zip(truth).map(|(p, t)| aligned_pose_error(p, t)).sum::<f64>() / predicted.len() as f64;
    let (limb, sensed) = sensed_joints(slot);
    let limb: Vec<usize> = limb.iter().map(|&j| mapped_index(j)).collect();
    let limb_error = (0..predicted.len()).flat_map(|f| limb.iter().map(move |&k| f * joints + k)).map(error).sum::<f64>() / (predicted.len() * limb.len()) as f64;
    let sensed = mapped_index(sensed);
    let track = |positions: &dyn Fn(usize) -> DVec3| -> (Vec<f64>, Vec<f64>) {
        let heights = (0..predicted.len()).map(|f| positions(f).y).collect();
        let speeds = (1..predicted.len()).map(|f| (positions(f) - positions(f - 1)).length() * MOTION_FPS as f64).collect();
        (heights, speeds)
    };
    let (heights, speeds) = track(&|f| aligned[f * joints + sensed]);
    let (true_heights, true_speeds) = track(&|f| targets[f * joints + sensed].as_dvec3());
    let (parent, child) = sensed_bone(slot);
    let bone_elevation_error = predicted.iter().zip(truth).map(|(p, t)| (elevation_deg(p[parent], p[child]) - elevation_deg(t[parent], t[child])).abs()).sum::<f64>() / predicted.len() as f64;
    let pelvis = mapped_index(0);
    let mean_speed = |of: fn(Vec3) -> f32| predicted.windows(2).map(|pair| of(pair[1][pelvis] - pair[0][pelvis]) as f64).sum::<f64>() * MOTION_FPS as f64 / (predicted.len() - 1) as f64;
    TrialScores {
        pelvis_speed_m_s: mean_speed(Vec3::length),
        pelvis_vertical_speed_m_s: mean_speed(|step| step.y.abs()),
        mpjpe_sim_mm: mpjpe_sim * 1000.0,
        pa_mpjpe_mm: pa * 1000.0,
        limb_mm: limb_error * 1000.0,
        height_correlation: pearson(&heights, &true_heights),
        speed_correlation: pearson(&speeds, &true_speeds),
        bone_elevation_error_deg: bone_elevation_error,
    }
}

/// One UTD-MHAD trial under the three methods.
struct UtdTrial {
    action: u32,
    group: ActionGroup,
    calibrated: Applied,
    /// [`bone_off_pose_deg`] in the middle of the calibration's stretch.
    bone_off_pose_deg: f64,
    /// Samples of the trial's IMU the session refused.
    samples_refused: usize,
    sensor: TrialScores,
    first_frame: TrialScores,
    motionless: TrialScores,
    /// [`TrialScores::bone_elevation_error_deg`] of the model's input: the bone orientation the
    /// session gave the model (calibration and orientation filter), against the truth's.
    input_elevation_error_deg: f64,
}

/// How a trial is calibrated: in its opening pose over its first stretch of [`UTD_CALIBRATION_MS`]
/// within its first [`OPENING_MS`] in which the device holds still (a later still stretch is not
/// that pose: in half of the arm trials the first one is a pause mid-action, arms crossed or a
/// hand raised to catch, the forearm 90-146 degrees from hanging). Most trials open mid-motion
/// but end still: failing the opening, in the closing pose over the last such stretch within its
/// last [`OPENING_MS`], carried back to its first sample.
fn trial_calibration(samples: &[InertialSample], opening: Pose, closing: Pose) -> Option<Calibration> {
    let per_stretch = samples_in(UTD_CALIBRATION_MS);
    let edge = samples_in(OPENING_MS).min(samples.len() / 2);
    // The stretch of samples before `end`, calibrated at the sample `end`.
    let still_before = |end: usize| -> Option<f64> {
        let stretch = samples.get(end.checked_sub(per_stretch)?..end)?;
        let at_ms = samples.get(end)?.time_ms;
        holds_still(stretch, STILL_RATE, STILL_ACCELERATION_STD).then_some(at_ms)
    };
    let calibration = |pose: Pose, applied: Applied| move |at_ms: f64| Calibration { pose, at_ms, seconds: UTD_CALIBRATION_MS / 1000.0 - 0.02, applied };
    (per_stretch..=edge.max(per_stretch))
        .find_map(still_before)
        .map(calibration(opening, Applied::Onwards))
        .or_else(|| ((samples.len() + per_stretch).saturating_sub(edge)..samples.len()).rev().find_map(still_before).map(calibration(closing, Applied::FromStart)))
}

/// Where a trial was calibrated, as the report keys it.
fn calibrated_at(applied: Applied) -> &'static str {
    match applied {
        Applied::Onwards => "opening",
        Applied::FromStart => "end",
    }
}

/// The sensed bone's angle from where the calibration pose holds it, in the truth, degrees.
fn bone_off_pose_deg(truth: &Mapped, slot: Slot, pose: Pose) -> f64 {
    let (parent, child) = sensed_bone(slot);
    let held = match (pose, slot) {
        (Pose::Seated, Slot::RightWrist) => 90.0,
        (Pose::Seated, _) => SEATED_THIGH_FROM_HANGING_DEG as f64,
        _ => 0.0,
    };
    (from_hanging_deg(truth[child] - truth[parent]) - held).abs()
}

/// The IMU samples in `ms`.
fn samples_in(ms: f64) -> usize {
    (ms / 1000.0 * utd_mhad::INERTIAL_HZ) as usize
}

const NOT_STILL: &str = "the device never holds still for 0.4 s in the trial's first or last second, to calibrate in its opening or closing pose";

/// Real sensor windows paired with the truth: each window's model input as the session cut it
/// from a trial's IMU, and the trial's Kinect motion over the same frames as features.
pub struct SensorPairs {
    pub inputs: Vec<ImuWindow>,
    pub features: Vec<Features>,
    pub trials: usize,
    /// Trials left out, with why.
    pub refused: Vec<Refused>,
}

/// [`SensorPairs`] of every trial of `subjects` worn in one of `slots` that the session can
/// calibrate, through `pipeline`'s session as [`utd_trial`] replays them.
pub fn sensor_pairs(pipeline: &Pipeline, root: &Path, subjects: &[u32], slots: &[Slot]) -> Result<SensorPairs> {
    let placement = Placement::default();
    let mut pairs = SensorPairs { inputs: Vec::new(), features: Vec::new(), trials: 0, refused: Vec::new() };
    for trial in utd_mhad::trials(root, subjects)?.into_iter().filter(|t| slots.contains(&t.slot())) {
        let paired = trial.load().and_then(|recording| {
            let calibration = trial_calibration(&recording.inertial, trial.opening_pose(), trial.closing_pose()).ok_or(NOT_STILL)?;
            let replayed = replay(pipeline, &[(trial.slot(), &recording.inertial)], calibration, trial.session_options(SessionOptions::default(), &placement))?;
            let truth = recording.smpl_motion()?;
            // Session frame i lies at origin + 50 i ms, truth frame j at 50 j ms.
            let offset = (replayed.origin_ms / FRAME_MS).round() as usize;
            let mut windows = Vec::new();
            for input in replayed.inputs {
                let from = offset + input.start;
                let to = (from + input.frames + 1).min(truth.frames());
                if to < from + MIN_PADDED_FRAMES {
                    continue;
                }
                let window = padded_windows(&truth.slice(from, to), WINDOW_FRAMES, WINDOW_FRAMES)?.remove(0);
                windows.push((input.window, window));
            }
            Ok(windows)
        });
        match paired {
            Ok(windows) => {
                pairs.trials += 1;
                for (input, window) in windows {
                    pairs.inputs.push(input);
                    pairs.features.push(window.features);
                }
            }
            Err(error) => pairs.refused.push(Refused { recording: trial.name(), error: error.to_string() }),
        }
    }
    Ok(pairs)
}

/// Captures one trial from its sensor and from a motionless one, and scores both and the held
/// first frame over the frames the session gave out, calibrated by `calibration`.
fn utd_trial(pipeline: &Pipeline, trial: &Trial, recording: &Recording, calibration: Calibration, base: SessionOptions, placement: &Placement) -> Result<UtdTrial> {
    let (slot, options) = (trial.slot(), trial.session_options(base, placement));
    let sensor = replay(pipeline, &[(slot, &recording.inertial)], calibration, options)?;
    let still = motionless(&recording.inertial, calibration);
    let still = replay(pipeline, &[(slot, &still)], calibration, options)?;
    let span = recording.span_ms();
    // Frames both captures gave out, within the recording.
    let frames: Vec<usize> = (0..sensor.frames.len().min(still.frames.len()))
        .filter(|&i| sensor.origin_ms + i as f64 * FRAME_MS <= span && sensor.frames[i].is_some() && still.frames[i].is_some())
        .collect();
    if frames.len() < 2 {
        return Err(format!("{}: {} frames captured", trial.name(), frames.len()).into());
    }
    let map = |pose: &[Vec3; JOINT_COUNT]| -> Mapped { KINECT_TO_SMPL.map(|(_, smpl)| pose[smpl]) };
    let truth: Vec<Mapped> = frames.iter().map(|&i| recording.truth_at(sensor.origin_ms + i as f64 * FRAME_MS)).collect();
    let captured = |replayed: &Replayed| -> Vec<Mapped> { frames.iter().map(|&i| map(replayed.frames[i].as_ref().expect("kept frames were given out"))).collect() };
    let held = vec![truth[0]; truth.len()];
    let (parent, child) = sensed_bone(slot);
    let input_errors: Vec<f64> = input_elevations(&sensor, &frames, slot)
        .into_iter()
        .zip(&truth)
        .filter(|(input, _)| input.is_finite())
        .map(|(input, t)| (input - elevation_deg(t[parent], t[child])).abs())
        .collect();
    let calibration_middle = recording.truth_at(calibration.at_ms - calibration.seconds * 500.0);
    Ok(UtdTrial {
        calibrated: calibration.applied,
        bone_off_pose_deg: bone_off_pose_deg(&calibration_middle, slot, calibration.pose),
        input_elevation_error_deg: input_errors.iter().sum::<f64>() / input_errors.len().max(1) as f64,
        action: trial.action,
        group: trial.group(),
        samples_refused: sensor.refused,
        sensor: score(&captured(&sensor), &truth, slot),
        first_frame: score(&held, &truth, slot),
        motionless: score(&captured(&still), &truth, slot),
    })
}

/// Trials of one group (or all), averaged.
#[derive(Clone, Debug, Serialize)]
pub struct UtdGroup {
    pub trials: usize,
    pub sensor: TrialScores,
    pub first_frame: TrialScores,
    pub motionless: TrialScores,
    /// Share of trials whose sensed limb is closer to the truth than the held first frame's.
    pub limb_beats_first_frame: f64,
    /// Share of trials whose whole body (`mpjpe_sim_mm`) is at most the held first frame's.
    pub body_beats_first_frame: f64,
    /// The sensed bone's elevation error in the model's input (the sensor method's), degrees.
    pub input_elevation_error_deg: f64,
}

fn mean_scores<'a>(scores: impl Iterator<Item = &'a TrialScores>) -> TrialScores {
    let scores: Vec<&TrialScores> = scores.collect();
    let n = scores.len() as f64;
    let mean = |f: fn(&TrialScores) -> f64| scores.iter().map(|s| f(s)).sum::<f64>() / n;
    let mean_some = |f: fn(&TrialScores) -> Option<f64>| {
        let values: Vec<f64> = scores.iter().filter_map(|s| f(s)).collect();
        (!values.is_empty()).then(|| values.iter().sum::<f64>() / values.len() as f64)
    };
    TrialScores {
        mpjpe_sim_mm: mean(|s| s.mpjpe_sim_mm),
        pa_mpjpe_mm: mean(|s| s.pa_mpjpe_mm),
        limb_mm: mean(|s| s.limb_mm),
        height_correlation: mean_some(|s| s.height_correlation),
        speed_correlation: mean_some(|s| s.speed_correlation),
        pelvis_speed_m_s: mean(|s| s.pelvis_speed_m_s),
        pelvis_vertical_speed_m_s: mean(|s| s.pelvis_vertical_speed_m_s),
        bone_elevation_error_deg: mean(|s| s.bone_elevation_error_deg),
    }
}

fn group_of(trials: &[&UtdTrial]) -> UtdGroup {
    let n = trials.len() as f64;
    let share = |beats: fn(&UtdTrial) -> bool| trials.iter().filter(|t| beats(t)).count() as f64 / n;
    UtdGroup {
        trials: trials.len(),
        sensor: mean_scores(trials.iter().map(|t| &t.sensor)),
        first_frame: mean_scores(trials.iter().map(|t| &t.first_frame)),
        motionless: mean_scores(trials.iter().map(|t| &t.motionless)),
        limb_beats_first_frame: share(|t| t.sensor.limb_mm < t.first_frame.limb_mm),
        body_beats_first_frame: share(|t| t.sensor.mpjpe_sim_mm <= t.first_frame.mpjpe_sim_mm),
        input_elevation_error_deg: trials.iter().map(|t| t.input_elevation_error_deg).sum::<f64>() / n,
    }
}

/// The trials calibrated at one end.
#[derive(Clone, Debug, Serialize)]
pub struct CalibratedTrials {
    pub scores: UtdGroup,
    /// How far the truth's sensed bone lay from the calibration pose's, in the middle of the
    /// calibration stretch, degrees.
    pub bone_off_pose_deg: Option<Quartiles>,
}

/// UTD-MHAD's part of the report.
pub(super) struct UtdScores {
    pub groups: OrderedMap<String, UtdGroup>,
    pub actions: OrderedMap<String, UtdGroup>,
    /// By where they were calibrated ([`calibrated_at`]).
    pub calibrated: OrderedMap<String, CalibratedTrials>,
    pub refused: Vec<Refused>,
    /// Samples the sessions of the scored trials refused.
    pub samples_refused: usize,
}

/// Every trial of `subjects` under `root` through sessions with `base` options, its device worn
/// as `placement` says: the groups' and actions' scores, and the trials the session refused.
pub(super) fn score_trials(pipeline: &Pipeline, root: &Path, subjects: &[u32], base: SessionOptions, placement: &Placement) -> Result<UtdScores> {
    let mut scored = Vec::new();
    let mut utd_refused = Vec::new();
    let trials = utd_mhad::trials(root, subjects)?;
    for trial in &trials {
        let outcome = trial.load().and_then(|recording| {
            let calibration = trial_calibration(&recording.inertial, trial.opening_pose(), trial.closing_pose()).ok_or(NOT_STILL)?;
            utd_trial(pipeline, trial, &recording, calibration, base, placement)
        });
        match outcome {
            Ok(result) => scored.push(result),
            Err(error) => utd_refused.push(Refused { recording: trial.name(), error: error.to_string() }),
        }
    }
    println!("UTD-MHAD: {} trials scored, {} refused", scored.len(), utd_refused.len());
    let of = |keep: &dyn Fn(&UtdTrial) -> bool| -> Vec<&UtdTrial> { scored.iter().filter(|t| keep(t)).collect() };
    let mut utd: Vec<(String, UtdGroup)> = ActionGroup::ALL
        .iter()
        .map(|&group| (group, of(&|t: &UtdTrial| t.group == group)))
        .filter(|(_, trials)| !trials.is_empty())
        .map(|(group, trials)| (group.key().to_string(), group_of(&trials)))
        .collect();
    if !scored.is_empty() {
        utd.push(("all".to_string(), group_of(&of(&|_| true))));
    }
    let utd_actions: OrderedMap<String, UtdGroup> = (1..=27u32)
        .map(|action| (action, of(&|t: &UtdTrial| t.action == action)))
        .filter(|(_, trials)| !trials.is_empty())
        .map(|(action, trials)| (action.to_string(), group_of(&trials)))
        .collect();

    let calibrated: OrderedMap<String, CalibratedTrials> = [Applied::Onwards, Applied::FromStart]
        .into_iter()
        .map(|applied| (applied, of(&|t: &UtdTrial| t.calibrated == applied)))
        .filter(|(_, trials)| !trials.is_empty())
        .map(|(applied, trials)| {
            let mut off: Vec<f64> = trials.iter().map(|t| t.bone_off_pose_deg).collect();
            off.sort_by(f64::total_cmp);
            (calibrated_at(applied).to_string(), CalibratedTrials { scores: group_of(&trials), bone_off_pose_deg: Quartiles::of(&off) })
        })
        .collect();
    let samples_refused = scored.iter().map(|t| t.samples_refused).sum();
    Ok(UtdScores { groups: OrderedMap(utd), actions: utd_actions, calibrated, refused: utd_refused, samples_refused })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// 3 s at 50 Hz: the device turning for its first `moving` seconds, then still.
    fn opening_mid_motion(moving: f64) -> Vec<InertialSample> {
        (0..150)
            .map(|i| {
                let time_ms = i as f64 * 20.0;
                let rate = if time_ms < moving * 1000.0 { Vec3::new(0.0, 2.0, 0.0) } else { Vec3::ZERO };
                InertialSample { time_ms, acceleration: Vec3::new(0.0, 9.81, 0.0), rate }
            })
            .collect()
    }

    #[test]
    fn a_trial_that_opens_mid_motion_and_ends_still_is_calibrated_at_its_end_from_its_start() {
        let calibration = trial_calibration(&opening_mid_motion(2.0), Pose::Seated, Pose::Standing).expect("still for its last second");
        assert_eq!((calibration.pose, calibration.applied), (Pose::Standing, Applied::FromStart));
        // The last still stretch, ending one sample before the last.
        assert_eq!(calibration.at_ms, 149.0 * 20.0);
        let opening = trial_calibration(&opening_mid_motion(0.0), Pose::Seated, Pose::Standing).expect("still from the start");
        assert_eq!((opening.pose, opening.applied, opening.at_ms), (Pose::Seated, Applied::Onwards, 20.0 * 20.0));
        assert!(trial_calibration(&opening_mid_motion(3.0), Pose::Standing, Pose::Standing).is_none(), "moving to its end");
    }
}
