//! Capture from real IMU streams (`eval real`), through what a page uses: accelerometer and
//! gyroscope -> the orientation filter -> calibration -> the streaming session, with the session's
//! default options (no test-time optimisation).
//!
//! UTD-MHAD (a real wrist or thigh IMU beside a Kinect skeleton) is scored against the Kinect
//! joints at the SMPL landmarks, beside two references that read no sensor: the person's own
//! first frame held, and the package fed a motionless sensor. sp-sw-har (a phone in the pocket
//! and a watch) is scored by whether the body does what each labelled segment says ([`labels`]);
//! [`utd`] scores UTD-MHAD. [`noise`] measures the same devices at rest (`eval noise`).

mod labels;
pub mod noise;
mod strides;
mod utd;

use std::path::PathBuf;

use glam::{Mat3, Vec3};
use serde::Serialize;

use super::inputs::CaptureWeights;
use crate::Result;
use crate::data::manifest::DEFAULT_MANIFEST;
use crate::data::utd_mhad::{self, InertialSample};
use crate::report::{OrderedMap, command, table, write_report};
use ego4o::capture::Pipeline;
use ego4o::capture::session::{CaptureSession, GAIT_THIGH_PITCH_DEG, Pose, SEATED_THIGH_FROM_HANGING_DEG, SessionCalibration, SessionOptions, SessionOutput, WindowInput};
use ego4o::motion::skeleton::{JOINT_COUNT, rest_direction};
use ego4o::optimise::OptimiseOptions;
use ego4o::motion::window::MOTION_FPS;
use ego4o::sensors::mounting::Mounting;
use ego4o::sensors::orientation_filter::OrientationFilter;
use ego4o::sensors::stream::{OrientationFormat, StreamFormat};
use ego4o::sensors::slot::configuration_name;
use ego4o::sensors::{PerSlot, Slot};

pub use labels::{Check, ThighAngle};
pub use strides::Strides;
pub use utd::{CalibratedTrials, SensorPairs, TrialScores, UtdGroup, sensor_pairs};

/// L-BFGS iterations per window, as the PWA's sessions run them (`www/app.js`,
/// `SESSION_OPTIMISE`): with them a phone and a watch stand up, walk and turn far more often
/// (docs/real-devices.md).
pub const PAGE_OPTIMISE_ITERATIONS: usize = 5;

/// Samples between two calls of `step()`, as a page calls it on a timer.
const STEP_EVERY: usize = 25;
const FRAME_MS: f64 = 1000.0 / MOTION_FPS as f64;

/// What `eval real` reads and writes.
///
/// Also its flags.
#[derive(Clone, Debug, clap::Args)]
pub struct RealOptions {
    #[command(flatten)]
    pub weights: CaptureWeights,
    /// The unpacked UTD-MHAD folder (`inertial/`, `skeleton/`).
    #[arg(long, default_value = "data/utd-mhad")]
    pub utd: PathBuf,
    /// UTD-MHAD subjects scored: 5 and 6 are its validation subjects (1-4 are for adaptation).
    #[arg(long, value_delimiter = ',', default_value = "5,6")]
    pub subjects: Vec<u32>,
    /// How UTD-MHAD's IMU sat on the wrist (a preset or `down:<axis>,out:<axis>`), instead of
    /// the placement read from the data ([`utd_mhad::Placement`]).
    #[arg(long)]
    pub utd_wrist: Option<Mounting>,
    /// ...and on the thigh.
    #[arg(long)]
    pub utd_thigh: Option<Mounting>,
    /// Test-time optimisation of every window, L-BFGS iterations (0: capture alone, the
    /// library's default); by default as the PWA runs it.
    #[arg(long, default_value_t = PAGE_OPTIMISE_ITERATIONS)]
    pub optimise_iterations: usize,
    /// The unpacked sp-sw-har folder (`executions_info.csv`, `sNN/`).
    #[arg(long, default_value = "data/sp-sw-har/DATA")]
    pub spsw: PathBuf,
    /// Score only this many sp-sw-har executions, spread over the list (quick checks).
    #[arg(long)]
    pub executions: Option<usize>,
    /// The data set manifest, for the walking thigh's pitch in Bandai's training split.
    #[arg(long, default_value = DEFAULT_MANIFEST)]
    pub manifest: PathBuf,
    #[arg(long, default_value = "reports")]
    pub reports: PathBuf,
    #[arg(long, default_value = "real")]
    pub name: String,
}

/// Quartiles of a measure over recordings.
#[derive(Clone, Debug, Serialize)]
pub struct Quartiles {
    pub recordings: usize,
    pub q25: f64,
    pub median: f64,
    pub q75: f64,
}

impl Quartiles {
    /// Of `sorted` values; `None` for none.
    fn of(sorted: &[f64]) -> Option<Self> {
        let at = |q: f64| sorted[((sorted.len() - 1) as f64 * q).round() as usize];
        (!sorted.is_empty()).then(|| Self { recordings: sorted.len(), q25: at(0.25), median: at(0.5), q75: at(0.75) })
    }
}

/// A stream captured by the session: frame `i` (20 fps) lies at `origin_ms + 50 i`; frames a gap
/// skipped are `None`.
struct Replayed {
    origin_ms: f64,
    frames: Vec<Option<[Vec3; JOINT_COUNT]>>,
    /// The model's input for each window, as the session cut it.
    inputs: Vec<WindowInput>,
    /// Samples the session refused with an error (counted; the replay goes on, as a page would).
    refused: usize,
}

/// When and how a replay calibrates.
#[derive(Clone, Copy)]
struct Calibration {
    pose: Pose,
    /// Calibrate once the samples reach this time...
    at_ms: f64,
    /// ...over this many seconds before it...
    seconds: f64,
    /// ...and capture from there or from the first sample.
    applied: Applied,
}

/// Where a replay's capture starts.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Applied {
    /// From the calibration on, as a page calibrates before the motion.
    Onwards,
    /// From the first sample: the calibration is found by a replay up to it and carried to a
    /// fresh session ([`ego4o::capture::session::SessionCalibration`]), as a recording that only
    /// holds still at its end is calibrated.
    FromStart,
}

/// Replays each slot's samples in time order through a fresh session with `options` as a page
/// would: each device's orientation from its own filter, a calibration, `step()` every few
/// samples and `finish()` at the end.
fn replay(pipeline: &Pipeline, streams: &[(Slot, &[InertialSample])], calibration: Calibration, options: SessionOptions) -> Result<Replayed> {
    let mut session = session_for(streams, options)?;
    let (mut origin_ms, mut newest_ms, mut refused) = (None, f64::MIN, 0);
    if calibration.applied == Applied::FromStart {
        session.restore_calibration(&calibration_found(streams, calibration, options)?)?;
        // The session's frames start once every stream has a sample.
        origin_ms = Some(streams.iter().filter_map(|(_, samples)| samples.first()).map(|s| s.time_ms).fold(f64::MIN, f64::max));
    }
    let (mut frames, mut inputs) = (Vec::new(), Vec::new());
    for (n, oriented_sample) in oriented(streams).enumerate() {
        let (stream, sample, quaternion) = oriented_sample?;
        if origin_ms.is_none() && sample.time_ms >= calibration.at_ms {
            session.calibrate(calibration.pose, calibration.seconds, None)?;
            origin_ms = Some(newest_ms);
        }
        match session.push(streams[stream].0, sample.time_ms, &sample.acceleration.to_array(), &quaternion) {
            Ok(()) => newest_ms = newest_ms.max(sample.time_ms),
            Err(_) => refused += 1,
        }
        if origin_ms.is_some() && n % STEP_EVERY == 0 {
            place(session.step(pipeline)?, &mut frames, &mut inputs);
        }
    }
    let origin_ms = origin_ms.ok_or_else(|| format!("the samples end before {} ms, where calibration was to start", calibration.at_ms))?;
    place(session.finish(pipeline)?, &mut frames, &mut inputs);
    Ok(Replayed { origin_ms, frames, inputs, refused })
}

/// A session for `streams`' slots, fed as [`replay`] feeds it.
fn session_for(streams: &[(Slot, &[InertialSample])], options: SessionOptions) -> Result<CaptureSession> {
    let format = StreamFormat { includes_gravity: true, orientation: OrientationFormat::QuaternionXyzw, ..StreamFormat::default() };
    let slots: Vec<Slot> = streams.iter().map(|&(slot, _)| slot).collect();
    Ok(CaptureSession::new(&configuration_name(&slots), PerSlot::filled(format), options)?)
}

/// Every stream's samples in time order, each with its stream's index and the device-to-earth
/// quaternion `[x, y, z, w]` its own orientation filter gives, as a page's filters would.
fn oriented<'a>(streams: &[(Slot, &'a [InertialSample])]) -> impl Iterator<Item = Result<(usize, &'a InertialSample, [f32; 4])>> + use<'a> {
    let mut events: Vec<(usize, &InertialSample)> = streams.iter().enumerate().flat_map(|(i, &(_, samples))| samples.iter().map(move |s| (i, s))).collect();
    events.sort_by(|a, b| a.1.time_ms.total_cmp(&b.1.time_ms));
    let mut filters = vec![OrientationFilter::default(); streams.len()];
    events.into_iter().map(move |(stream, sample)| {
        let orientation = filters[stream].update(sample.time_ms, sample.acceleration, sample.rate)?;
        Ok((stream, sample, [orientation.x, orientation.y, orientation.z, orientation.w]))
    })
}

/// What `calibration` finds of `streams`, fed through their filters up to its time.
fn calibration_found(streams: &[(Slot, &[InertialSample])], calibration: Calibration, options: SessionOptions) -> Result<SessionCalibration> {
    let mut session = session_for(streams, options)?;
    for oriented_sample in oriented(streams) {
        let (stream, sample, quaternion) = oriented_sample?;
        if sample.time_ms >= calibration.at_ms {
            break;
        }
        // A refused sample is left out, as the replay leaves it out.
        let _ = session.push(streams[stream].0, sample.time_ms, &sample.acceleration.to_array(), &quaternion);
    }
    session.calibrate(calibration.pose, calibration.seconds, None)?;
    Ok(session.calibration().ok_or("a calibration that succeeded leaves none to carry")?)
}

/// A bone's angle from vertical, degrees.
fn elevation_deg(parent: Vec3, child: Vec3) -> f64 {
    ((child - parent).normalize_or(Vec3::NEG_Y).y.clamp(-1.0, 1.0) as f64).acos().to_degrees()
}

/// A direction's angle from hanging straight down, degrees.
fn from_hanging_deg(direction: Vec3) -> f64 {
    180.0 - elevation_deg(Vec3::ZERO, direction)
}

/// A bone direction's horizontal part, where the bone is more than 30 degrees from vertical.
fn horizontal(direction: Vec3) -> Option<Vec3> {
    Some(direction * Vec3::new(1.0, 0.0, 1.0)).filter(|h| h.length() > 0.5)
}

/// The heading of a forearm's horizontal part summed over `directions` (in a frame facing +Z),
/// degrees from +Z towards +X (outwards for the left forearm): a forearm swinging fore and aft
/// about a bent elbow points forward on the whole. Frames whose forearm is within 30 degrees of
/// vertical carry no heading ([`horizontal`]); `None` where none has one.
fn forearm_heading_deg(directions: impl IntoIterator<Item = Vec3>) -> Option<f64> {
    let sum: Vec3 = directions.into_iter().filter_map(horizontal).sum();
    (sum.length() > 0.0).then(|| (sum.x.atan2(sum.z) as f64).to_degrees())
}

/// The mean of `values`, `None` when there are none.
fn mean(values: impl IntoIterator<Item = f64>) -> Option<f64> {
    let (sum, count) = values.into_iter().fold((0.0, 0usize), |(sum, count), v| (sum + v, count + 1));
    (count > 0).then(|| sum / count as f64)
}

/// The slot's signal in the model's input at each of `frames` (session frame indices), from the
/// newest window covering it (in that window's canonical frame): its linear acceleration and its
/// bone's orientation; `None` where no window covers it or the slot is not worn.
fn input_samples(replayed: &Replayed, frames: &[usize], slot: Slot) -> Vec<Option<(Vec3, Mat3)>> {
    frames
        .iter()
        .map(|&frame| {
            let covering = replayed.inputs.iter().rev().find(|input| input.start <= frame && frame < input.start + input.frames)?;
            let signal = covering.window.signals[slot].as_ref()?;
            let k = frame - covering.start;
            Some((signal.acceleration[k], signal.orientation[k]))
        })
        .collect()
}

/// The sensed bone's direction in the model's input at each of `frames` ([`input_samples`]).
fn input_directions(replayed: &Replayed, frames: &[usize], slot: Slot) -> Vec<Option<Vec3>> {
    let child = slot.bone().1;
    input_samples(replayed, frames, slot).into_iter().map(|s| s.map(|(_, bone)| bone * rest_direction(child))).collect()
}

/// The sensed bone's elevation in the model's input at each of `frames` ([`input_directions`]),
/// NaN where there is none.
fn input_elevations(replayed: &Replayed, frames: &[usize], slot: Slot) -> Vec<f64> {
    input_directions(replayed, frames, slot).into_iter().map(|d| d.map_or(f64::NAN, |d| elevation_deg(Vec3::ZERO, d))).collect()
}

/// Whether a device holds still over `stretch` of its raw samples: a mean rate under `max_rate`
/// (rad/s, bias included) and its acceleration's magnitude varying less than
/// `max_acceleration_std` (m/s^2).
fn holds_still(stretch: &[InertialSample], max_rate: f32, max_acceleration_std: f32) -> bool {
    let rate = stretch.iter().map(|s| s.rate.length()).sum::<f32>() / stretch.len() as f32;
    let magnitudes: Vec<f32> = stretch.iter().map(|s| s.acceleration.length()).collect();
    rate < max_rate && std(&magnitudes) < max_acceleration_std
}

/// The standard deviation of `values`.
fn std(values: &[f32]) -> f32 {
    let n = values.len() as f32;
    let mean = values.iter().sum::<f32>() / n;
    (values.iter().map(|v| (v - mean).powi(2)).sum::<f32>() / n).sqrt()
}

/// Puts a step's frames at their absolute indices and keeps its windows' inputs.
fn place(output: SessionOutput, frames: &mut Vec<Option<[Vec3; JOINT_COUNT]>>, inputs: &mut Vec<WindowInput>) {
    inputs.extend(output.inputs);
    for (offset, joints) in output.joints.chunks_exact(JOINT_COUNT).enumerate() {
        let index = output.first_frame + offset;
        if frames.len() <= index {
            frames.resize(index + 1, None);
        }
        frames[index] = Some(std::array::from_fn(|j| joints[j]));
    }
}

/// A trial the session could not capture, and the error a page would have seen.
#[derive(Clone, Debug, Serialize)]
pub struct Refused {
    pub recording: String,
    pub error: String,
}

/// `reports/real.json`.
#[derive(Clone, Debug, Serialize)]
pub struct RealReport {
    pub encoder: String,
    pub prior: String,
    /// L-BFGS iterations per window (0: capture alone).
    pub optimise_iterations: usize,
    pub utd_subjects: Vec<u32>,
    /// Per action group (and `all`).
    pub utd: OrderedMap<String, UtdGroup>,
    /// Per action, by number.
    pub utd_actions: OrderedMap<String, UtdGroup>,
    pub utd_refused: Vec<Refused>,
    /// Samples the sessions of the scored trials refused.
    pub utd_samples_refused: usize,
    /// The scored trials by where they were calibrated: `opening` (their first second, captured
    /// from there) or `end` (their last second, captured from their first sample).
    pub utd_calibrated: OrderedMap<String, CalibratedTrials>,
    pub spsw_executions: usize,
    /// Per label, per check.
    pub spsw: OrderedMap<String, OrderedMap<String, Check>>,
    /// Per label, the right thigh's angle from hanging in the model's input and in the output.
    pub spsw_thigh: OrderedMap<String, ThighAngle>,
    /// Per label, per check, the phone alone (the watch left out).
    pub spsw_phone_alone: OrderedMap<String, OrderedMap<String, Check>>,
    /// How far the pocketed phone turns from sitting to walking, degrees, over executions.
    pub spsw_phone_seated_to_walking_deg: Option<Quartiles>,
    /// The walking thigh's pitch the session levels a seated calibration's thighs to.
    pub bandai_strides: Strides,
    pub spsw_refused: Vec<Refused>,
    pub spsw_samples_refused: usize,
    /// The executions the session refused with the phone alone.
    pub spsw_phone_alone_refused: Vec<Refused>,
}

/// Runs both data sets through the session and writes `<name>.json` and `.md`.
pub fn run(options: &RealOptions) -> Result<RealReport> {
    let pipeline = options.weights.pipeline()?;
    let read = utd_mhad::Placement::default();
    let placement = utd_mhad::Placement { wrist: options.utd_wrist.unwrap_or(read.wrist), thigh: options.utd_thigh.unwrap_or(read.thigh) };
    let optimise = (options.optimise_iterations > 0).then(|| OptimiseOptions { iterations: options.optimise_iterations, ..OptimiseOptions::default() });
    let base = SessionOptions { optimise, ..SessionOptions::default() };
    let utd = utd::score_trials(&pipeline, &options.utd, &options.subjects, base, &placement)?;
    let spsw = labels::score_executions(&pipeline, &options.spsw, options.executions, base)?;
    let (labels, phone_alone) = (spsw.phone_and_watch, spsw.phone_alone);
    let bandai_strides = strides::measure(&options.manifest)?;
    let report = RealReport {
        encoder: options.weights.encoder.display().to_string(),
        prior: options.weights.prior.display().to_string(),
        optimise_iterations: options.optimise_iterations,
        utd_subjects: options.subjects.clone(),
        utd: utd.groups,
        utd_actions: utd.actions,
        utd_refused: utd.refused,
        utd_samples_refused: utd.samples_refused,
        utd_calibrated: utd.calibrated,
        spsw_executions: spsw.executions,
        spsw: labels.checks,
        spsw_thigh: labels.thigh,
        spsw_phone_alone: phone_alone.checks,
        spsw_phone_seated_to_walking_deg: Quartiles::of(&spsw.phone_turns_deg),
        bandai_strides,
        spsw_refused: labels.refused,
        spsw_samples_refused: labels.samples_refused,
        spsw_phone_alone_refused: phone_alone.refused,
    };
    write_report(&options.reports, &options.name, &report, &report.markdown())?;
    println!("{}", report.markdown());
    Ok(report)
}

impl RealReport {
    pub fn markdown(&self) -> String {
        let correlation = |c: Option<f64>| c.map_or("-".to_string(), |c| format!("{c:.2}"));
        let method_rows = |group: &str, g: &UtdGroup| -> Vec<Vec<String>> {
            [("sensor", &g.sensor), ("first frame held", &g.first_frame), ("motionless sensor", &g.motionless)]
                .iter()
                .map(|&(method, s)| {
                    let first = method == "sensor";
                    vec![
                        if first { format!("{group} ({})", g.trials) } else { String::new() },
                        method.to_string(),
                        format!("{:.0}", s.mpjpe_sim_mm),
                        format!("{:.0}", s.pa_mpjpe_mm),
                        format!("{:.0}", s.limb_mm),
                        correlation(s.height_correlation),
                        correlation(s.speed_correlation),
                        format!("{:.3} / {:.3}", s.pelvis_speed_m_s, s.pelvis_vertical_speed_m_s),
                        if first { format!("{:.0} / {:.0}", g.input_elevation_error_deg, s.bone_elevation_error_deg) } else { format!("- / {:.0}", s.bone_elevation_error_deg) },
                        if first { format!("{:.0}% / {:.0}%", 100.0 * g.limb_beats_first_frame, 100.0 * g.body_beats_first_frame) } else { String::new() },
                    ]
                })
                .collect()
        };
        let calibrated: Vec<Vec<String>> = self
            .utd_calibrated
            .iter()
            .map(|(at, c)| {
                let g = &c.scores;
                vec![
                    at.clone(),
                    g.trials.to_string(),
                    format!("{:.0} / {:.0}", g.sensor.mpjpe_sim_mm, g.first_frame.mpjpe_sim_mm),
                    format!("{:.0}% / {:.0}%", 100.0 * g.limb_beats_first_frame, 100.0 * g.body_beats_first_frame),
                    c.bone_off_pose_deg.as_ref().map_or("-".to_string(), |q| format!("{:.0} ({:.0}-{:.0})", q.median, q.q25, q.q75)),
                ]
            })
            .collect();
        let header = ["group (trials)", "method", "MPJPE sim (mm)", "PA-MPJPE (mm)", "sensed limb (mm)", "height r", "speed r", "pelvis speed / vertical (m/s)", "bone elevation error, input / output (deg)", "limb / body beat first frame"];
        let groups: Vec<Vec<String>> = self.utd.iter().flat_map(|(key, g)| method_rows(key, g)).collect();
        let actions: Vec<Vec<String>> = self
            .utd_actions
            .iter()
            .map(|(action, g)| {
                let number: usize = action.parse().unwrap_or(1);
                vec![
                    format!("{action} {}", utd_mhad::ACTIONS[number.clamp(1, 27) - 1]),
                    g.trials.to_string(),
                    format!("{:.0}", g.sensor.limb_mm),
                    format!("{:.0}", g.first_frame.limb_mm),
                    format!("{:.0}", g.motionless.limb_mm),
                    format!("{:.0}%", 100.0 * g.limb_beats_first_frame),
                    format!("{:.0} / {:.0}", g.sensor.mpjpe_sim_mm, g.first_frame.mpjpe_sim_mm),
                ]
            })
            .collect();
        let checks: Vec<Vec<String>> = self
            .spsw
            .iter()
            .flat_map(|(label, checks)| {
                checks.iter().map(move |(check, c)| {
                    let alone = self.spsw_phone_alone.get(label).and_then(|checks| checks.get(check)).map_or("-".to_string(), |a| format!("{:.0}%", 100.0 * a.agree));
                    vec![label.clone(), check.clone(), c.segments.to_string(), format!("{:.0}%", 100.0 * c.agree), format!("{:.2}", c.mean), format!("{}", c.threshold), alone]
                })
            })
            .collect();
        let turn = self.spsw_phone_seated_to_walking_deg.as_ref().map_or("none measured".to_string(), |q| format!("median {:.0} degrees (quartiles {:.0} and {:.0}) over {} executions", q.median, q.q25, q.q75, q.recordings));
        let stride = &self.bandai_strides;
        let walking = self.spsw_thigh.get(&"WALKING".to_string());
        let thigh: Vec<Vec<String>> = self
            .spsw_thigh
            .iter()
            .map(|(label, t)| {
                let heading = t.thigh_to_forearm_deg.map_or("-".to_string(), |h| format!("{h:.0} ({})", t.segments_with_heading));
                vec![
                    label.clone(),
                    t.segments.to_string(),
                    format!("{:.0}", t.input_deg),
                    format!("{:.0}", t.output_deg),
                    heading,
                    format!("{:.2} / {:.2}", t.phone_acceleration_m_s2, t.watch_acceleration_m_s2),
                    format!("{:.0}", t.forearm_input_deg),
                    format!("{:.0}", t.forearm_output_deg),
                    t.forearm_heading_input_deg.zip(t.forearm_heading_input_abs_deg).map_or("-".to_string(), |(h, a)| format!("{h:.0} / {a:.0}")),
                    t.thigh_from_window_forward_deg.map_or("-".to_string(), |h| format!("{h:.0}")),
                    format!("{:.1} / {:.1}", t.thigh_swing_input_deg, t.thigh_swing_output_deg),
                ]
            })
            .collect();
        let refused = |list: &[Refused]| -> String {
            if list.is_empty() {
                return "none".to_string();
            }
            list.iter().map(|r| format!("- {}: {}", r.recording, r.error)).collect::<Vec<_>>().join("\n")
        };
        format!(
            "# Capture from real IMU streams\n\nGenerated by `{}`, with `{}` and `{}`: each recording through the streaming\n\
             session as a page feeds it (the orientation filter on the accelerometer and gyroscope, a calibration, the\n\
             session's default options but for test-time optimisation: {}).\n\n\
             ## UTD-MHAD, subjects {:?}\n\nA real IMU on the right wrist (actions 1-21) or right thigh (22-27), worn as the data shows (`+x` down the\n\
             forearm or thigh; `-z` out of the wrist, `-y` forward on the thigh: `utd_mhad::Placement`), calibrated in the\n\
             trial's opening pose (seated for sit to stand, standing otherwise) over its first 0.4 s of stillness within its first second (a later still stretch is a pause mid-action, not that pose)\n\
             and captured from there; a trial that opens mid-motion is calibrated in its closing pose (standing after sit to stand, seated after\n\
             stand to sit, its opening pose otherwise) over its last 0.4 s of stillness within its last second, and captured from its first sample\n\
             with that calibration (`SessionCalibration`, found by a replay up to there). Scored against the Kinect skeleton at 17 SMPL landmarks over\n\
             the frames captured.\n\
             References that read no sensor: the person's own first frame held, and the package fed the same device held\n\
             motionless. `limb / body beat first frame`: share of trials whose sensed limb (right elbow and wrist, or right\n\
             knee and ankle) is closer to the truth than the held frame's, and whose whole body is at most the held frame's.\n\
             `bone elevation error`: the sensed bone's (forearm's or thigh's) angle from vertical against the truth's, mean\n\
             absolute difference: in the model's input (what calibration and the orientation filter made of the device) and\n\
             in its output.\n\n{}\n\
             Per action (sensed limb, mm):\n\n{}\nSamples refused by the sessions of the scored trials: {}. Trials refused:\n{}\n\
             \nBy where the trials were calibrated (the sensed bone off the pose: its angle in the truth, in the middle of the calibration stretch,\n\
             from where the pose holds it; quartiles over trials):\n\n{}\n\
             ## sp-sw-har, {} executions\n\nThe phone in the right pocket as `executions_info.csv` says it sat, the watch on the left wrist, calibrated seated over the end of the\n\
             opening seated segment; each labelled segment of at least 0.5 s checked: `pelvis_low` (pelvis above the lowest foot\n\
             joint, m, below the threshold), `knees_bent` (mean knee flexion, degrees), `rises` / `lowers` (pelvis height change, m),\n\
             `forward` (pelvis progression along the hips' facing, m/s), `feet_alternate` (times the leading ankle swaps),\n\
             `turns` (heading change, degrees); `phone alone`: the same checks with the watch left out.\n\n{}\n\
             Levelling (`src/capture/session/levelling.rs`): the pocketed phone turns from sitting to walking by a {turn}\n\
             (gravity's mean direction in the device), where a thigh turns about {SEATED_THIGH_FROM_HANGING_DEG}, so the session levels a seated calibration's\n\
             thighs by the strides it sees, to a walking thigh's mean pitch in the motion the models learnt: {:.1} degrees\n\
             forward of hanging over the {} of {} thigh windows of `{}` taken for strides (the session uses {GAIT_THIGH_PITCH_DEG}); over the same\n\
             windows the left forearm lies {:.1} degrees from hanging, heading {:.0} degrees outwards of the body's facing ({:.0} absolute), and the virtual IMUs' linear acceleration is {:.2} m/s^2 in the\n\
             right pocket and {:.2} on the left wrist (the real devices', walking: {:.2} and {:.2}, below).\n\n\
             The right thigh's angle from hanging, degrees, segment means averaged per label: in the model's input (the\n\
             pocketed phone through calibration) and in the captured body. A real thigh hangs (0) standing, swings about a\n\
             little forward of it walking, and slopes to the knee (about 76) seated. The heading difference between the\n\
             input's thigh and forearm, where both are more than 30 degrees from vertical: seated with the hands on the\n\
             thighs both point forward (0 at calibration), so it shows how far the devices' headings drift apart. The\n\
             phone's and the watch's linear acceleration in the input (gravity removed): near 0 for a body at rest, unless gravity leaks in.\n\
             The left forearm's (the watch's bone's) angle from hanging, in the input and the output: level (90) forward at\n\
             a seated calibration, hands on the thighs. The input forearm's heading from its window's forward (its horizontal part summed over\n\
             the segment, outwards positive), signed / absolute. The input thigh's heading from the forward of the window it lies in\n\
             (where it is more than 30 degrees from vertical): each window is cut facing forward at its first frame. The\n\
             thigh's fore-aft swing: the standard deviation of its pitch forward of hanging over a segment.\n\n{}\n\
             Samples refused by the sessions of the scored executions: {}. Executions refused:\n{}\n\
             \nExecutions refused with the phone alone: {}\n",
            command("eval", "real"),
            self.encoder,
            self.prior,
            match self.optimise_iterations {
                0 => "none".to_string(),
                PAGE_OPTIMISE_ITERATIONS => format!("{PAGE_OPTIMISE_ITERATIONS} L-BFGS iterations per window, as the PWA runs it"),
                n => format!("{n} L-BFGS iterations per window"),
            },
            self.utd_subjects,
            table(&header, &groups),
            table(&["action", "trials", "sensor", "first frame", "motionless", "limb beats first frame", "body sim (sensor / first frame)"], &actions),
            self.utd_samples_refused,
            refused(&self.utd_refused),
            table(&["calibrated at", "trials", "MPJPE sim, sensor / first frame (mm)", "limb / body beat first frame", "bone off the pose (deg)"], &calibrated),
            self.spsw_executions,
            table(&["label", "check", "segments", "agree", "mean", "threshold", "phone alone"], &checks),
            stride.thigh_pitch_deg,
            stride.stride_windows,
            stride.thigh_windows,
            stride.part,
            stride.left_forearm_from_hanging_deg,
            stride.left_forearm_heading_deg,
            stride.left_forearm_heading_abs_deg,
            stride.right_pocket_acceleration_m_s2,
            stride.left_wrist_acceleration_m_s2,
            walking.map_or(0.0, |t| t.phone_acceleration_m_s2),
            walking.map_or(0.0, |t| t.watch_acceleration_m_s2),
            table(
                &[
                    "label",
                    "segments",
                    "thigh in input",
                    "thigh in output",
                    "thigh to forearm heading in input (segments)",
                    "phone's / watch's linear acceleration in input (m/s^2)",
                    "forearm in input",
                    "forearm in output",
                    "forearm's heading in input, signed / absolute",
                    "thigh's heading from its window's forward in input",
                    "thigh's fore-aft swing, input / output",
                ],
                &thigh
            ),
            self.spsw_samples_refused,
            refused(&self.spsw_refused),
            if self.spsw_phone_alone_refused.iter().map(|r| &r.recording).eq(self.spsw_refused.iter().map(|r| &r.recording)) {
                "the same.".to_string()
            } else {
                format!("\n{}", refused(&self.spsw_phone_alone_refused))
            },
        )
    }
}
