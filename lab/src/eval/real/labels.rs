//! sp-sw-har against its activity labels: whether the body captured from the phone and the watch
//! does, in each labelled segment, what the label says.

use std::path::Path;

use glam::Vec3;
use serde::Serialize;

use super::{Applied, Calibration, FRAME_MS, Refused, forearm_heading_deg, from_hanging_deg, horizontal, input_directions, input_samples, mean, replay, std};
use crate::Result;
use crate::data::sp_sw_har::{self, Activity, Device, Execution, LabelledSample};
use crate::data::utd_mhad::InertialSample;
use crate::report::OrderedMap;
use ego4o::capture::Pipeline;
use ego4o::capture::session::{Pose, SessionOptions, pitch_forward_deg};
use ego4o::motion::representation::hips_facing;
use ego4o::motion::skeleton::JOINT_COUNT;
use ego4o::motion::window::MOTION_FPS;
use ego4o::sensors::Slot;

/// The sp-sw-har thresholds: a seated pelvis is less than this above the lowest foot joint, m.
pub const SEATED_PELVIS_M: f64 = 0.65;
/// Seated knees bend more than this on average, degrees.
pub const SEATED_KNEE_DEGREES: f64 = 45.0;
/// Standing up raises the pelvis (and sitting down lowers it) by more than this, m.
pub const RISE_M: f64 = 0.15;
/// Walking moves the pelvis forward along the body's facing faster than this, m/s.
pub const WALKING_SPEED_M_S: f64 = 0.25;
/// Walking swaps the leading foot at least this often.
pub const FOOT_SWAPS: usize = 2;
/// Turning changes the heading by more than this, degrees.
pub const TURN_DEGREES: f64 = 45.0;
/// Segments shorter than this are not scored, frames (half a second).
const MIN_SEGMENT_FRAMES: usize = 10;

/// One label's check over its segments.
#[derive(Clone, Debug, Serialize)]
pub struct Check {
    pub segments: usize,
    /// Share of segments that pass.
    pub agree: f64,
    /// The measured value, averaged over segments.
    pub mean: f64,
    /// What a segment must be above (or, for `pelvis_low` and `lowers`, below).
    pub threshold: f64,
}

/// The right thigh's angle from hanging over one label's segments, degrees (segment means,
/// averaged): in the model's input (from the pocketed phone through calibration) and in the
/// captured body. A real thigh hangs (0) standing, swings about a few degrees forward of it
/// walking, and slopes to the knee (about 76, [`ego4o::capture::session::SEATED_THIGH_FROM_HANGING_DEG`])
/// seated.
#[derive(Clone, Debug, Serialize)]
pub struct ThighAngle {
    pub segments: usize,
    pub input_deg: f64,
    pub output_deg: f64,
    /// The heading difference between the input's right thigh and left forearm, degrees (segment
    /// means over the frames where both are more than 30 degrees from vertical, averaged): seated
    /// with the hands on the thighs both point forward, so it shows how far the two devices'
    /// headings have drifted apart.
    pub thigh_to_forearm_deg: Option<f64>,
    /// Segments with such frames.
    pub segments_with_heading: usize,
    /// The input's right thigh's heading from the forward of the window it lies in, degrees
    /// (absolute; segment means over the frames where the thigh is more than 30 degrees from
    /// vertical, averaged over the segments that have such frames): a window is cut facing
    /// forward at its first frame, so a body that turned within it sits or steps off it.
    pub thigh_from_window_forward_deg: Option<f64>,
    /// The pocketed phone's linear acceleration in the input (gravity removed), m/s^2, segment
    /// means averaged: near 0 for a seated or standing body, unless the filter's tilt leaks
    /// gravity into it.
    pub phone_acceleration_m_s2: f64,
    /// ...and the watch's.
    pub watch_acceleration_m_s2: f64,
    /// The left forearm's angle from hanging (the watch's bone), degrees, segment means averaged:
    /// in the model's input and in the captured body. Seated with the hands on the thighs it
    /// points forward (90, level, at a seated calibration).
    pub forearm_input_deg: f64,
    pub forearm_output_deg: f64,
    /// The heading of the input's left forearm from its window's forward, degrees, positive
    /// outwards (to the body's left): each segment's [`forearm_heading_deg`], averaged over the
    /// segments that have one (`null` where none has), signed and absolute. Bandai's walking
    /// forearm beside it: `bandai_strides.left_forearm_heading_deg`.
    pub forearm_heading_input_deg: Option<f64>,
    pub forearm_heading_input_abs_deg: Option<f64>,
    /// How far the right thigh swings fore and aft, degrees: the standard deviation over each
    /// segment of its pitch forward of hanging (along the window's forward in the input, the
    /// hips' facing in the output), averaged; a walking thigh swings on both sides of hanging.
    pub thigh_swing_input_deg: f64,
    pub thigh_swing_output_deg: f64,
}

/// The body measures of one frame that the label checks read.
#[derive(Clone, Copy, Debug)]
struct Posture {
    /// Pelvis above the lowest foot joint, m.
    pelvis_height: f32,
    /// Mean of both knees' flexion, degrees.
    knee_degrees: f32,
    /// Horizontal unit vector the hips face.
    facing: Vec3,
    pelvis: Vec3,
    /// Left ankle ahead of the right along the facing, m.
    left_ahead: f32,
    /// The right thigh's angle from hanging, degrees.
    thigh_degrees: f32,
    /// The left forearm's angle from hanging, degrees.
    forearm_degrees: f32,
    /// The right thigh's pitch forward of hanging along the hips' facing, degrees.
    thigh_pitch_degrees: f32,
}

/// The standard deviation of pitches, degrees (0 for none).
fn swing(pitches: impl Iterator<Item = f32>) -> f64 {
    let pitches: Vec<f32> = pitches.collect();
    if pitches.is_empty() { 0.0 } else { std(&pitches) as f64 }
}

fn posture(pose: &[Vec3; JOINT_COUNT]) -> Posture {
    let lowest = [7, 8, 10, 11].iter().map(|&j| pose[j].y).fold(f32::MAX, f32::min);
    let flexion = |hip: usize, knee: usize, ankle: usize| (pose[knee] - pose[hip]).angle_between(pose[ankle] - pose[knee]).to_degrees();
    let facing = hips_facing(pose).unwrap_or(Vec3::ZERO);
    Posture {
        pelvis_height: pose[0].y - lowest,
        knee_degrees: (flexion(1, 4, 7) + flexion(2, 5, 8)) / 2.0,
        facing,
        pelvis: pose[0],
        left_ahead: (pose[7] - pose[8]).dot(facing),
        thigh_degrees: from_hanging_deg(pose[5] - pose[2]) as f32,
        forearm_degrees: from_hanging_deg(pose[20] - pose[18]) as f32,
        thigh_pitch_degrees: pitch_forward_deg(pose[5] - pose[2], facing),
    }
}

/// A labelled segment's measure for each check of its label: (check, value, passes).
fn checks(activity: Activity, frames: &[Posture]) -> Vec<(&'static str, f64, bool)> {
    let n = frames.len();
    let mean = |f: fn(&Posture) -> f32| frames.iter().map(|p| f(p) as f64).sum::<f64>() / n as f64;
    let ends = |f: fn(&Posture) -> f32| {
        let k = (n / 4).clamp(1, 5);
        let average = |part: &[Posture]| part.iter().map(|p| f(p) as f64).sum::<f64>() / k as f64;
        (average(&frames[..k]), average(&frames[n - k..]))
    };
    match activity {
        Activity::Seated => {
            let (height, knees) = (mean(|p| p.pelvis_height), mean(|p| p.knee_degrees));
            vec![("pelvis_low", height, height < SEATED_PELVIS_M), ("knees_bent", knees, knees > SEATED_KNEE_DEGREES)]
        }
        Activity::StandingUp | Activity::SittingDown => {
            let (start, end) = ends(|p| p.pelvis_height);
            let change = end - start;
            match activity {
                Activity::StandingUp => vec![("rises", change, change > RISE_M)],
                _ => vec![("lowers", change, change < -RISE_M)],
            }
        }
        Activity::Walking => {
            let facing = frames.iter().map(|p| p.facing).sum::<Vec3>().normalize_or_zero();
            let seconds = (n - 1) as f64 / MOTION_FPS as f64;
            let speed = (frames[n - 1].pelvis - frames[0].pelvis).dot(facing) as f64 / seconds;
            // A swap counts once the other foot leads by 5 cm, so jitter about zero does not.
            let (mut leading, mut swaps) = (0.0f32, 0);
            for p in frames {
                if p.left_ahead.abs() > 0.05 {
                    if leading != 0.0 && p.left_ahead.signum() != leading {
                        swaps += 1;
                    }
                    leading = p.left_ahead.signum();
                }
            }
            vec![("forward", speed, speed > WALKING_SPEED_M_S), ("feet_alternate", swaps as f64, swaps >= FOOT_SWAPS)]
        }
        Activity::Turning => {
            let mut turned = 0.0f32;
            for pair in frames.windows(2) {
                let (a, b) = (pair[0].facing, pair[1].facing);
                turned += a.cross(b).y.atan2(a.dot(b));
            }
            let degrees = turned.to_degrees().abs() as f64;
            vec![("turns", degrees, degrees > TURN_DEGREES)]
        }
    }
}

fn threshold(check: &str) -> f64 {
    match check {
        "pelvis_low" => SEATED_PELVIS_M,
        "knees_bent" => SEATED_KNEE_DEGREES,
        "rises" => RISE_M,
        "lowers" => -RISE_M,
        "forward" => WALKING_SPEED_M_S,
        "feet_alternate" => FOOT_SWAPS as f64,
        _ => TURN_DEGREES,
    }
}

/// One labelled segment's checks and where its right thigh pointed.
struct Segment {
    activity: Activity,
    checks: Vec<(&'static str, f64, bool)>,
    thigh: SegmentThigh,
}

/// One segment's means of what [`ThighAngle`] averages over a label's segments.
struct SegmentThigh {
    input_deg: f64,
    output_deg: f64,
    /// `None` where no frame has both bones far enough from vertical to have a heading.
    thigh_to_forearm_deg: Option<f64>,
    /// `None` where no frame has the thigh far enough from vertical.
    thigh_from_window_forward_deg: Option<f64>,
    phone_acceleration_m_s2: f64,
    watch_acceleration_m_s2: f64,
    forearm_input_deg: f64,
    forearm_output_deg: f64,
    forearm_heading_input_deg: Option<f64>,
    thigh_swing_input_deg: f64,
    thigh_swing_output_deg: f64,
}

/// The frames' headings of the input's right thigh from its window's forward (+Z), degrees,
/// where the thigh is more than 30 degrees from vertical.
fn thigh_from_window_forward(thighs: &[Option<Vec3>]) -> Vec<f64> {
    thighs.iter().filter_map(|&thigh| Some(horizontal(thigh?)?.angle_between(Vec3::Z).to_degrees() as f64)).collect()
}

/// The frames' heading differences between the input's right thigh and left forearm, degrees,
/// where both bones are more than 30 degrees from vertical.
fn thigh_to_forearm_headings(thighs: &[Option<Vec3>], forearms: &[Option<Vec3>]) -> Vec<f64> {
    thighs
        .iter()
        .zip(forearms)
        .filter_map(|(&thigh, &forearm)| Some((horizontal(thigh?)?, horizontal(forearm?)?)))
        .map(|(a, b)| a.angle_between(b).to_degrees() as f64)
        .collect()
}

/// One execution: the phone taken to be in the right pocket and the watch on the left wrist (the
/// data does not say which), the phone worn as `executions_info.csv` says, sessions with `base`
/// options, a seated calibration over the end of the opening seated segment, then the labelled
/// segments' checks, and the samples the session refused.
fn spsw_execution(pipeline: &Pipeline, base: SessionOptions, devices: Devices, execution: &Execution, phone: &[LabelledSample], watch: &[LabelledSample]) -> Result<(Vec<Segment>, usize)> {
    let (Some((first_phone, last_phone)), Some((first_watch, last_watch))) = (phone.first().zip(phone.last()), watch.first().zip(watch.last())) else {
        return Err("a device has no samples".into());
    };
    let (start, end) = (first_phone.sample.time_ms.max(first_watch.sample.time_ms), last_phone.sample.time_ms.min(last_watch.sample.time_ms));
    let stood = phone.iter().find(|row| row.activity != Activity::Seated).map(|row| row.sample.time_ms).ok_or("the phone is seated throughout")?;
    let seated_s = (stood - start) / 1000.0;
    if seated_s < 0.3 {
        return Err(format!("the opening seated segment lasts {seated_s:.2} s, too short to calibrate").into());
    }
    let samples = |rows: &[LabelledSample]| -> Vec<InertialSample> { rows.iter().map(|r| r.sample).filter(|s| s.time_ms >= start && s.time_ms <= end).collect() };
    let (phone_samples, watch_samples) = (samples(phone), samples(watch));
    let calibration = Calibration { pose: Pose::Seated, at_ms: stood, seconds: (seated_s - 0.05).min(1.0), applied: Applied::Onwards };
    let mut options = base;
    options.mounting[Slot::RightHip] = execution.phone;
    let worn = [(Slot::RightHip, phone_samples.as_slice()), (Slot::LeftWrist, watch_samples.as_slice())];
    let streams = match devices {
        Devices::PhoneAndWatch => &worn[..],
        Devices::Phone => &worn[..1],
    };
    let replayed = replay(pipeline, streams, calibration, options)?;
    let label_at = |time_ms: f64| phone.iter().take_while(|row| row.sample.time_ms <= time_ms).last().map(|row| row.activity);
    let mut segments: Vec<(Activity, Vec<Posture>, Vec<usize>)> = Vec::new();
    for (i, frame) in replayed.frames.iter().enumerate() {
        let time = replayed.origin_ms + i as f64 * FRAME_MS;
        let (Some(pose), Some(activity)) = (frame, label_at(time)) else { continue };
        match segments.last_mut() {
            Some((current, postures, frames)) if *current == activity => {
                postures.push(posture(pose));
                frames.push(i);
            }
            _ => segments.push((activity, vec![posture(pose)], vec![i])),
        }
    }
    let checked = segments
        .into_iter()
        .filter(|(_, p, _)| p.len() >= MIN_SEGMENT_FRAMES)
        .map(|(activity, postures, frames)| {
            let acceleration = |slot| mean(input_samples(&replayed, &frames, slot).into_iter().flatten().map(|(a, _)| a.length() as f64)).unwrap_or(0.0);
            let (thighs, forearms) = (input_directions(&replayed, &frames, Slot::RightHip), input_directions(&replayed, &frames, Slot::LeftWrist));
            let thigh = SegmentThigh {
                input_deg: mean(thighs.iter().flatten().map(|&d| from_hanging_deg(d))).unwrap_or(0.0),
                output_deg: mean(postures.iter().map(|p| p.thigh_degrees as f64)).unwrap_or(0.0),
                thigh_to_forearm_deg: mean(thigh_to_forearm_headings(&thighs, &forearms)),
                thigh_from_window_forward_deg: mean(thigh_from_window_forward(&thighs)),
                phone_acceleration_m_s2: acceleration(Slot::RightHip),
                watch_acceleration_m_s2: acceleration(Slot::LeftWrist),
                forearm_input_deg: mean(forearms.iter().flatten().map(|&d| from_hanging_deg(d))).unwrap_or(0.0),
                forearm_output_deg: mean(postures.iter().map(|p| p.forearm_degrees as f64)).unwrap_or(0.0),
                forearm_heading_input_deg: forearm_heading_deg(forearms.iter().flatten().copied()),
                thigh_swing_input_deg: swing(thighs.iter().flatten().map(|&d| pitch_forward_deg(d, Vec3::Z))),
                thigh_swing_output_deg: swing(postures.iter().map(|p| p.thigh_pitch_degrees)),
            };
            Segment { activity, checks: checks(activity, &postures), thigh }
        })
        .collect();
    Ok((checked, replayed.refused))
}

/// Which of an execution's devices the session reads.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Devices {
    PhoneAndWatch,
    /// The watch left out.
    Phone,
}

/// Walking segments of at least this many samples (about 2 s) average a stride's swing away.
const MIN_WALKING_SAMPLES: usize = 100;

/// How far the pocketed phone turns from the execution's opening seated segment to its walking,
/// degrees: the angle between gravity's mean direction in the device seated and over each
/// walking segment (a stride's swing averaged away), the median over the walking segments.
fn phone_seated_to_walking_deg(phone: &[LabelledSample]) -> Option<f64> {
    let gravity = |rows: &[LabelledSample]| rows.iter().map(|r| r.sample.acceleration).sum::<Vec3>().normalize_or_zero();
    let mut runs = phone.chunk_by(|a, b| a.activity == b.activity);
    let seated = runs.next().filter(|rows| rows[0].activity == Activity::Seated).map(gravity)?;
    let mut turns: Vec<f64> = runs.filter(|rows| rows[0].activity == Activity::Walking && rows.len() >= MIN_WALKING_SAMPLES).map(|rows| seated.angle_between(gravity(rows)).to_degrees() as f64).collect();
    turns.sort_by(f64::total_cmp);
    turns.get(turns.len() / 2).copied()
}

/// One device set's part of the report.
pub(super) struct LabelScores {
    pub checks: OrderedMap<String, OrderedMap<String, Check>>,
    /// Per label, where the right thigh pointed.
    pub thigh: OrderedMap<String, ThighAngle>,
    pub refused: Vec<Refused>,
    /// Samples the sessions of the scored executions refused.
    pub samples_refused: usize,
}

/// sp-sw-har's part of the report: each recording read once, scored with both device sets.
pub(super) struct SpswScores {
    pub executions: usize,
    pub phone_and_watch: LabelScores,
    /// The watch left out.
    pub phone_alone: LabelScores,
    /// Each execution's [`phone_seated_to_walking_deg`] where it has one, sorted.
    pub phone_turns_deg: Vec<f64>,
}

/// One device set's segments as they are scored, gathered per check and per label.
#[derive(Default)]
struct Tally {
    by_check: Vec<((Activity, &'static str), Vec<(f64, bool)>)>,
    by_thigh: Vec<(Activity, Vec<SegmentThigh>)>,
    refused: Vec<Refused>,
    samples_refused: usize,
}

impl Tally {
    fn add(&mut self, execution: &Execution, outcome: Result<(Vec<Segment>, usize)>) {
        let (segments, refused) = match outcome {
            Ok(scored) => scored,
            Err(error) => return self.refused.push(Refused { recording: execution.id.clone(), error: error.to_string() }),
        };
        self.samples_refused += refused;
        for segment in segments {
            for (check, value, passes) in segment.checks {
                match self.by_check.iter_mut().find(|(key, _)| *key == (segment.activity, check)) {
                    Some((_, values)) => values.push((value, passes)),
                    None => self.by_check.push(((segment.activity, check), vec![(value, passes)])),
                }
            }
            match self.by_thigh.iter_mut().find(|(activity, _)| *activity == segment.activity) {
                Some((_, values)) => values.push(segment.thigh),
                None => self.by_thigh.push((segment.activity, vec![segment.thigh])),
            }
        }
    }

    fn scores(mut self) -> LabelScores {
        self.by_check.sort_by_key(|((activity, check), _)| (*activity, *check));
        let mut checks: Vec<(String, OrderedMap<String, Check>)> = Vec::new();
        for ((activity, check), values) in self.by_check {
            let n = values.len() as f64;
            let summary = Check {
                segments: values.len(),
                agree: values.iter().filter(|(_, passes)| *passes).count() as f64 / n,
                mean: values.iter().map(|(v, _)| *v).sum::<f64>() / n,
                threshold: threshold(check),
            };
            match checks.iter_mut().find(|(label, _)| label == activity.label()) {
                Some((_, label_checks)) => label_checks.0.push((check.to_string(), summary)),
                None => checks.push((activity.label().to_string(), OrderedMap(vec![(check.to_string(), summary)]))),
            }
        }
        self.by_thigh.sort_by_key(|(activity, _)| *activity);
        let thigh = self
            .by_thigh
            .into_iter()
            .map(|(activity, values)| {
                let average = |f: fn(&SegmentThigh) -> f64| mean(values.iter().map(f)).unwrap_or(0.0);
                let angle = ThighAngle {
                    segments: values.len(),
                    input_deg: average(|t| t.input_deg),
                    output_deg: average(|t| t.output_deg),
                    thigh_to_forearm_deg: mean(values.iter().filter_map(|t| t.thigh_to_forearm_deg)),
                    segments_with_heading: values.iter().filter(|t| t.thigh_to_forearm_deg.is_some()).count(),
                    thigh_from_window_forward_deg: mean(values.iter().filter_map(|t| t.thigh_from_window_forward_deg)),
                    phone_acceleration_m_s2: average(|t| t.phone_acceleration_m_s2),
                    watch_acceleration_m_s2: average(|t| t.watch_acceleration_m_s2),
                    forearm_input_deg: average(|t| t.forearm_input_deg),
                    forearm_output_deg: average(|t| t.forearm_output_deg),
                    forearm_heading_input_deg: mean(values.iter().filter_map(|t| t.forearm_heading_input_deg)),
                    forearm_heading_input_abs_deg: mean(values.iter().filter_map(|t| t.forearm_heading_input_deg.map(f64::abs))),
                    thigh_swing_input_deg: average(|t| t.thigh_swing_input_deg),
                    thigh_swing_output_deg: average(|t| t.thigh_swing_output_deg),
                };
                (activity.label().to_string(), angle)
            })
            .collect();
        LabelScores { checks: OrderedMap(checks), thigh: OrderedMap(thigh), refused: self.refused, samples_refused: self.samples_refused }
    }
}

/// `executions` of sp-sw-har under `root` (all, or this many spread over the list): each label's
/// checks with the phone and the watch and with the phone alone, and the executions the session
/// refused.
pub(super) fn score_executions(pipeline: &Pipeline, root: &Path, count: Option<usize>, base: SessionOptions) -> Result<SpswScores> {
    let mut executions = sp_sw_har::executions(root)?;
    if let Some(count) = count.filter(|&c| c > 0 && c < executions.len()) {
        let stride = executions.len() as f64 / count as f64;
        executions = (0..count).map(|i| executions[(i as f64 * stride) as usize].clone()).collect();
    }
    let (mut phone_and_watch, mut phone_alone, mut phone_turns_deg) = (Tally::default(), Tally::default(), Vec::new());
    for execution in &executions {
        let read = |device| sp_sw_har::read_device(&sp_sw_har::device_file(root, &execution.id, device));
        match read(Device::Phone).and_then(|phone| Ok((phone, read(Device::Watch)?))) {
            Ok((phone, watch)) => {
                phone_turns_deg.extend(phone_seated_to_walking_deg(&phone));
                phone_and_watch.add(execution, spsw_execution(pipeline, base, Devices::PhoneAndWatch, execution, &phone, &watch));
                phone_alone.add(execution, spsw_execution(pipeline, base, Devices::Phone, execution, &phone, &watch));
            }
            Err(error) => {
                let refused = Refused { recording: execution.id.clone(), error: error.to_string() };
                phone_alone.refused.push(refused.clone());
                phone_and_watch.refused.push(refused);
            }
        }
    }
    println!("sp-sw-har: {} executions scored, {} refused", executions.len() - phone_and_watch.refused.len(), phone_and_watch.refused.len());
    phone_turns_deg.sort_by(f64::total_cmp);
    Ok(SpswScores { executions: executions.len(), phone_and_watch: phone_and_watch.scores(), phone_alone: phone_alone.scores(), phone_turns_deg })
}
