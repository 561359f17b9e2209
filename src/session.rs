//! Streaming capture: timestamped samples per worn slot in, one continuous full-body motion out.
//!
//! Samples arrive as devices deliver them (see [`StreamFormat`]), are resampled on their
//! timestamps to the motion's 20 fps, and every `hop_frames` a 64-frame window is captured (and,
//! on request, refined). Each window is turned into the heading it starts with, as the model saw
//! canonical windows in training, and its joints are turned back and placed where the previous
//! windows left the body; overlapping windows are blended with weights that favour a window's
//! middle, and a frame is given out once `lag_frames` newer frames have been seen.
//!
//! Calibration (`shared/docs/sensors-and-devices.md`): standing still facing forward makes each
//! device's mean orientation its reference, so bones read as standing; the T-pose variant reads
//! them as the rest pose. Until a calibration, devices are taken to be aligned with their bones.

use std::collections::VecDeque;

use glam::{Mat3, Quat, Vec3};
use serde::{Deserialize, Serialize};

use crate::clock::now_ms;
use crate::models::capture::CaptureModel;
use crate::motion::representation::rotation_between;
use crate::motion::skeleton::{JOINT_COUNT, rest_direction};
use crate::motion::window::{MOTION_FPS, WINDOW_FRAMES};
use crate::optimisation::{OptimiseOptions, Refiner};
use crate::sensors::calibration::{Calibration, mean_rotation};
use crate::sensors::resample::{AtTime, SampleBuffer, WorldSample};
use crate::sensors::slot::parse_configuration;
use crate::sensors::stream::{GRAVITY, StreamFormat};
use crate::sensors::{ImuSignal, ImuWindow, Slot};
use crate::{Error, Result};

/// Raw samples kept for calibration, milliseconds.
const CALIBRATION_MEMORY_MS: f64 = 5000.0;
/// Frames waiting for a window beyond this mean the caller never calls [`CaptureSession::step`].
const MAX_PENDING_FRAMES: usize = 16 * WINDOW_FRAMES;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SessionOptions {
    /// Frames between window starts (16 = a window every 0.8 s).
    pub hop_frames: usize,
    /// Frames held back for newer windows to refine before a frame is given out.
    pub lag_frames: usize,
    /// Longest hole between two samples of a device that is interpolated, milliseconds.
    pub max_gap_ms: f64,
    /// Test-time optimisation of every window; `None` is capture alone.
    pub optimise: Option<OptimiseOptions>,
}

impl Default for SessionOptions {
    fn default() -> Self {
        Self { hop_frames: 16, lag_frames: 16, max_gap_ms: 250.0, optimise: None }
    }
}

/// A session as a page describes it (the JS options object): the worn slots, one format for
/// every device with per-slot overrides, the window timing and optimisation.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(rename_all = "camelCase", deny_unknown_fields)]
pub struct SessionConfig {
    /// Worn slots, such as `"LP+LW"`.
    pub slots: String,
    #[serde(default)]
    pub format: StreamFormat,
    /// Per-slot formats by slot code (`{"LW": {...}}`), overriding `format`.
    #[serde(default)]
    pub formats: std::collections::BTreeMap<String, StreamFormat>,
    pub hop_frames: Option<usize>,
    pub lag_frames: Option<usize>,
    pub max_gap_ms: Option<f64>,
    /// Test-time optimisation of every window; absent or `null` turns it off.
    pub optimise: Option<OptimiseConfig>,
}

/// The optimisation a page asks for; unset fields take the library's defaults.
#[derive(Clone, Copy, Debug, Default, Deserialize)]
#[serde(rename_all = "camelCase", deny_unknown_fields)]
pub struct OptimiseConfig {
    pub iterations: Option<usize>,
    pub time_budget_ms: Option<f64>,
}

impl SessionConfig {
    /// The options from JSON, refusing unknown names (a misspelt option would otherwise be
    /// silently ignored).
    pub fn from_json(text: &str) -> Result<Self> {
        serde_json::from_str(text).map_err(|e| Error::Stream(format!("session options: {e}")))
    }

    pub fn start(&self) -> Result<CaptureSession> {
        let mut formats = [self.format; 5];
        for (code, format) in &self.formats {
            formats[Slot::from_code(code)?.index()] = *format;
        }
        let defaults = SessionOptions::default();
        let optimise = self.optimise.map(|asked| {
            let library = OptimiseOptions::default();
            OptimiseOptions {
                iterations: asked.iterations.unwrap_or(library.iterations),
                time_budget_ms: asked.time_budget_ms.or(library.time_budget_ms),
                ..library
            }
        });
        let options = SessionOptions {
            hop_frames: self.hop_frames.unwrap_or(defaults.hop_frames),
            lag_frames: self.lag_frames.unwrap_or(defaults.lag_frames),
            max_gap_ms: self.max_gap_ms.unwrap_or(defaults.max_gap_ms),
            optimise,
        };
        CaptureSession::new(&self.slots, formats, options)
    }
}

/// What a calibration assumed the body was doing.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Pose {
    /// Standing still, arms hanging, facing forward.
    Standing,
    /// The rest T-pose: arms out to the sides.
    TPose,
    /// Seated upright facing forward, thighs level, hands on the thighs.
    Seated,
}

/// Frames given out by one [`CaptureSession::step`].
#[derive(Clone, Debug, Default)]
pub struct SessionOutput {
    /// Index of the first frame given out (frame `i` is at the session's start + i / 20 s).
    pub first_frame: usize,
    /// `frames x 22` joint positions, metres, Y up, the body facing +Z at calibration.
    pub joints: Vec<Vec3>,
    /// Part codes of the newest window captured in this step (empty when none was).
    pub codes: Vec<u32>,
    pub windows: usize,
    pub encode_ms: f64,
    pub optimise_ms: f64,
    /// Why the newest optimisation stopped ("off" without optimisation, "" with no window).
    pub stop: String,
}

impl SessionOutput {
    pub fn frames(&self) -> usize {
        self.joints.len() / JOINT_COUNT
    }
}

/// What the session has seen, for a status display.
#[derive(Clone, Debug, Default, Serialize)]
#[serde(rename_all = "camelCase")]
pub struct SessionStatus {
    pub slots: String,
    /// Samples received per worn slot, in the order of `slots`.
    pub samples: Vec<u64>,
    /// Mean sample rate per worn slot over the samples kept, Hz.
    pub rate_hz: Vec<f64>,
    pub last_sample_ms: Vec<Option<f64>>,
    pub frames_resampled: usize,
    pub frames_given_out: usize,
    pub windows: usize,
    /// Holes longer than `maxGapMs`; each restarts the window sequence.
    pub gaps: usize,
    pub calibrated: bool,
}

/// One resampled frame: each worn slot's linear acceleration and device orientation, in the
/// world of the calibration (Y up, the body facing +Z).
type Frame = Vec<(Vec3, Quat)>;

#[derive(Debug)]
pub struct CaptureSession {
    slots: Vec<Slot>,
    formats: [StreamFormat; 5],
    options: SessionOptions,
    buffers: [SampleBuffer; 5],
    received: [u64; 5],
    calibration: Calibration,
    calibrated: bool,
    /// Earth-derived world to the calibration's world: a turn about Y.
    facing: Quat,
    /// Time of frame 0, once every worn slot has a sample.
    origin_ms: Option<f64>,
    /// Resampled frames from absolute index `frames_start`; where they end is the next frame to
    /// resample.
    frames: VecDeque<Frame>,
    frames_start: usize,
    next_window: usize,
    /// Weighted sums of joints for frames from `next_emit` on.
    blend: VecDeque<([Vec3; JOINT_COUNT], f32)>,
    next_emit: usize,
    /// World roots of the last frames given out, for placing the next window.
    recent_roots: VecDeque<(usize, Vec3)>,
    windows: usize,
    gaps: usize,
}

/// The device orientation a calibration pose gives each bone (the virtual IMUs' convention:
/// the rotation from the bone's rest direction).
fn pose_bone(slot: Slot, pose: Pose) -> Mat3 {
    let child = slot.bone().1;
    let along = |direction: Vec3| Mat3::from_quat(rotation_between(rest_direction(child), direction));
    match (pose, slot) {
        (Pose::Standing, Slot::LeftWrist | Slot::RightWrist) => along(Vec3::NEG_Y),
        (Pose::Seated, Slot::LeftWrist | Slot::RightWrist | Slot::LeftHip | Slot::RightHip) => along(Vec3::Z),
        _ => Mat3::IDENTITY,
    }
}

/// Window weight of frame `k`: low at a window's ends, where it knows least about the motion.
fn blend_weight(k: usize) -> f32 {
    (std::f32::consts::PI * (k as f32 + 0.5) / WINDOW_FRAMES as f32).sin() + 0.05
}

/// Yaw (about Y) that turns +Z to the horizontal direction of `direction`.
fn yaw_of(direction: Vec3) -> f32 {
    direction.x.atan2(direction.z)
}

impl CaptureSession {
    /// A session for `slots` (such as `"LP+LW"`), one format for every device or one per slot.
    pub fn new(slots: &str, formats: [StreamFormat; 5], options: SessionOptions) -> Result<Self> {
        let slots = parse_configuration(slots)?;
        if options.hop_frames == 0 || options.hop_frames > WINDOW_FRAMES {
            return Err(Error::Stream(format!("hopFrames {} must be 1 to {WINDOW_FRAMES}", options.hop_frames)));
        }
        if options.lag_frames > WINDOW_FRAMES - options.hop_frames {
            return Err(Error::Stream(format!("lagFrames {} must be at most {} with this hop", options.lag_frames, WINDOW_FRAMES - options.hop_frames)));
        }
        if !(options.max_gap_ms.is_finite() && options.max_gap_ms > 0.0) {
            return Err(Error::Stream(format!("maxGapMs {} must be a positive number", options.max_gap_ms)));
        }
        Ok(Self {
            slots,
            formats,
            options,
            buffers: Default::default(),
            received: [0; 5],
            calibration: Calibration::default(),
            calibrated: false,
            facing: Quat::IDENTITY,
            origin_ms: None,
            frames: VecDeque::new(),
            frames_start: 0,
            next_window: 0,
            blend: VecDeque::new(),
            next_emit: 0,
            recent_roots: VecDeque::new(),
            windows: 0,
            gaps: 0,
        })
    }

    pub fn slots(&self) -> &[Slot] {
        &self.slots
    }

    fn worn(&self, slot: Slot) -> Result<()> {
        match self.slots.contains(&slot) {
            true => Ok(()),
            false => Err(Error::Stream(format!(
                "slot {} is not worn in this session ({})",
                slot.code(),
                self.slots.iter().map(|s| s.code()).collect::<Vec<_>>().join("+")
            ))),
        }
    }

    /// One sample of `slot` at `time_ms` in the slot's format; nothing is kept when it is refused.
    pub fn push(&mut self, slot: Slot, time_ms: f64, acceleration: &[f32], orientation: &[f32]) -> Result<()> {
        self.worn(slot)?;
        if self.frames.len() > MAX_PENDING_FRAMES {
            return Err(Error::Stream(format!("{} frames wait for capture; call step() as samples arrive", self.frames.len())));
        }
        let (acceleration, orientation) = self.formats[slot.index()]
            .convert(acceleration, orientation)
            .map_err(|e| Error::Stream(format!("slot {}: {e}", slot.code())))?;
        let buffer = &mut self.buffers[slot.index()];
        buffer
            .push(WorldSample { time_ms, acceleration, orientation })
            .map_err(|e| Error::Stream(format!("slot {}: {e}", slot.code())))?;
        self.received[slot.index()] += 1;
        Ok(())
    }

    /// Calibrates every worn device from its last `seconds` of samples, held in `pose`; `facing`
    /// is the compass heading (degrees) the body faces, or `None` to take it from the first worn
    /// device's screen normal. Starts the motion afresh at the origin.
    pub fn calibrate(&mut self, pose: Pose, seconds: f64, facing: Option<f32>) -> Result<()> {
        if !(seconds.is_finite() && seconds > 0.0 && seconds * 1000.0 <= CALIBRATION_MEMORY_MS) {
            return Err(Error::Stream(format!("calibrate over 0 to {} s, not {seconds}", CALIBRATION_MEMORY_MS / 1000.0)));
        }
        let mut held = Vec::new();
        for &slot in &self.slots {
            let buffer = &self.buffers[slot.index()];
            let last = buffer.last_time_ms().ok_or_else(|| Error::Stream(format!("slot {} has no samples to calibrate from", slot.code())))?;
            let samples: Vec<&WorldSample> = buffer.since(last - seconds * 1000.0).collect();
            if samples.len() < 5 {
                return Err(Error::Stream(format!("slot {} has {} samples in the last {seconds} s; hold still longer", slot.code(), samples.len())));
            }
            check_still(slot, &samples, &self.formats[slot.index()])?;
            let orientations: Vec<Mat3> = samples.iter().map(|s| Mat3::from_quat(s.orientation)).collect();
            held.push((slot, mean_rotation(&orientations)?));
        }
        let yaw = match facing {
            Some(degrees) if degrees.is_finite() => {
                // Compass heading: clockwise from north, north being the world's -Z.
                let radians = degrees.to_radians();
                yaw_of(Vec3::new(radians.sin(), 0.0, -radians.cos()))
            }
            Some(degrees) => return Err(Error::Stream(format!("facing {degrees} is not a heading in degrees"))),
            None => {
                let device = held[0].1;
                let normal = device * Vec3::Z;
                let direction = if normal.y.abs() < 0.9 { normal } else { device * Vec3::Y };
                yaw_of(direction)
            }
        };
        self.facing = Quat::from_rotation_y(-yaw);
        let mut calibration = Calibration::default();
        for (slot, device) in held {
            calibration.calibrate(slot, &[Mat3::from_quat(self.facing) * device], pose_bone(slot, pose))?;
        }
        self.calibration = calibration;
        self.calibrated = true;
        self.restart();
        let start = self.slots.iter().filter_map(|s| self.buffers[s.index()].last_time_ms()).fold(f64::MIN, f64::max);
        self.origin_ms = Some(start);
        Ok(())
    }

    /// Forgets the motion so far (not the samples or the calibration).
    fn restart(&mut self) {
        self.origin_ms = None;
        self.frames.clear();
        self.frames_start = 0;
        self.next_window = 0;
        self.blend.clear();
        self.next_emit = 0;
        self.recent_roots.clear();
    }

    pub fn status(&self) -> SessionStatus {
        SessionStatus {
            slots: self.slots.iter().map(|s| s.code()).collect::<Vec<_>>().join("+"),
            samples: self.slots.iter().map(|s| self.received[s.index()]).collect(),
            rate_hz: self
                .slots
                .iter()
                .map(|s| {
                    let buffer = &self.buffers[s.index()];
                    match (buffer.first_time_ms(), buffer.last_time_ms()) {
                        (Some(first), Some(last)) if last > first => (buffer.len() - 1) as f64 * 1000.0 / (last - first),
                        _ => 0.0,
                    }
                })
                .collect(),
            last_sample_ms: self.slots.iter().map(|s| self.buffers[s.index()].last_time_ms()).collect(),
            frames_resampled: self.frames_end(),
            frames_given_out: self.next_emit,
            windows: self.windows,
            gaps: self.gaps,
            calibrated: self.calibrated,
        }
    }

    /// Resamples what has arrived, captures every window that is complete and gives out the
    /// frames that are final.
    pub fn step(&mut self, model: &CaptureModel, refiner: Option<&Refiner>) -> Result<SessionOutput> {
        let mut output = SessionOutput { first_frame: self.next_emit, ..SessionOutput::default() };
        self.resample(&mut output);
        while self.next_window + WINDOW_FRAMES <= self.frames_end() {
            let start = self.next_window;
            self.capture_window(start, model, refiner, &mut output)?;
            self.emit(start + WINDOW_FRAMES - self.options.lag_frames, &mut output);
            self.next_window += self.options.hop_frames;
            // Keep one window of frames for the last window of a recording (see `finish`).
            while self.frames.len() > WINDOW_FRAMES && self.frames_start < self.next_window {
                self.frames.pop_front();
                self.frames_start += 1;
            }
        }
        Ok(output)
    }

    /// The end of a recording: captures a last window over the newest frames, so every frame
    /// resampled is given out, then gives out everything held.
    pub fn finish(&mut self, model: &CaptureModel, refiner: Option<&Refiner>) -> Result<SessionOutput> {
        let mut output = self.step(model, refiner)?;
        let covered = (self.next_window + WINDOW_FRAMES).saturating_sub(self.options.hop_frames);
        let end = self.frames_end();
        if end > covered.max(self.next_emit) && self.frames.len() >= WINDOW_FRAMES {
            self.capture_window(end - WINDOW_FRAMES, model, refiner, &mut output)?;
        }
        self.emit(usize::MAX, &mut output);
        self.next_window = end;
        Ok(output)
    }

    fn frames_end(&self) -> usize {
        self.frames_start + self.frames.len()
    }

    /// Captures the window at absolute frame `start` into the blend.
    fn capture_window(&mut self, start: usize, model: &CaptureModel, refiner: Option<&Refiner>, output: &mut SessionOutput) -> Result<()> {
        let (window, heading) = self.window_at(start)?;
        let started = now_ms();
        let capture = model.capture(std::slice::from_ref(&window))?.remove(0);
        output.encode_ms += now_ms() - started;
        let joints = match (self.options.optimise, refiner) {
            (Some(options), Some(refiner)) => {
                let refinement = refiner.refine(&capture, &window, &Calibration::default(), &options)?;
                output.optimise_ms += refinement.milliseconds;
                output.stop = refinement.stop.name().into();
                refinement.joints
            }
            (Some(_), None) => return Err(Error::Stream("optimisation is on but no refiner was given".into())),
            (None, _) => {
                output.stop = "off".into();
                capture.joints
            }
        };
        output.codes = capture.codes;
        self.add_window(start, heading, joints.positions());
        self.windows += 1;
        output.windows += 1;
        Ok(())
    }

    fn resample(&mut self, output: &mut SessionOutput) {
        let frame_ms = 1000.0 / MOTION_FPS as f64;
        if self.origin_ms.is_none() {
            let firsts: Option<Vec<f64>> = self.slots.iter().map(|s| self.buffers[s.index()].first_time_ms()).collect();
            self.origin_ms = firsts.map(|f| f.into_iter().fold(f64::MIN, f64::max));
        }
        let Some(origin) = self.origin_ms else { return };
        'frames: loop {
            let time = origin + self.frames_end() as f64 * frame_ms;
            let mut frame = Vec::with_capacity(self.slots.len());
            for &slot in &self.slots {
                match self.buffers[slot.index()].at(time, self.options.max_gap_ms) {
                    AtTime::NotYet => break 'frames,
                    AtTime::Gap { .. } => {
                        // A hole no interpolation should bridge: give out what is held and start a
                        // new run of windows after it.
                        self.gaps += 1;
                        self.emit(usize::MAX, output);
                        let after = self.frames_end() + 1;
                        self.frames.clear();
                        (self.frames_start, self.next_window, self.next_emit) = (after, after, after);
                        continue 'frames;
                    }
                    AtTime::Sample(sample) => frame.push((self.facing * sample.acceleration, self.facing * sample.orientation)),
                }
            }
            self.frames.push_back(frame);
        }
        let keep_from = origin + self.frames_end() as f64 * frame_ms - CALIBRATION_MEMORY_MS;
        for slot in &self.slots {
            self.buffers[slot.index()].forget_before(keep_from);
        }
    }

    /// The model's input for the window starting at absolute frame `start`, turned to the heading
    /// the body has at its start (returned), with bone orientations as the virtual IMUs give them.
    fn window_at(&self, start: usize) -> Result<(ImuWindow, f32)> {
        let frames: Vec<&Frame> = (start..start + WINDOW_FRAMES).map(|f| &self.frames[f - self.frames_start]).collect();
        let heading = self.heading(&frames[..4]);
        let unturn = Mat3::from_rotation_y(-heading);
        let mut signals: [Option<ImuSignal>; 5] = Default::default();
        for (i, &slot) in self.slots.iter().enumerate() {
            let child = slot.bone().1;
            let mut signal = ImuSignal { acceleration: Vec::with_capacity(WINDOW_FRAMES), orientation: Vec::with_capacity(WINDOW_FRAMES) };
            for frame in &frames {
                let (acceleration, device) = frame[i];
                let bone = unturn * self.calibration.bone_orientation(slot, Mat3::from_quat(device));
                // The virtual IMUs carry no twist about the bone: keep the limb's direction only.
                let direction = (bone * rest_direction(child)).normalize_or(rest_direction(child));
                signal.acceleration.push(unturn * acceleration);
                signal.orientation.push(Mat3::from_quat(rotation_between(rest_direction(child), direction)));
            }
            signals[slot.index()] = Some(signal);
        }
        let window = ImuWindow { fps: MOTION_FPS, frames: WINDOW_FRAMES, signals };
        window.validate()?;
        Ok((window, heading))
    }

    /// The body's heading over `frames`: the horizontal left-right axis of the calibrated bones,
    /// the thighs and head first (a hanging forearm turns freely).
    fn heading(&self, frames: &[&Frame]) -> f32 {
        let mut lateral = Vec3::ZERO;
        for (i, &slot) in self.slots.iter().enumerate() {
            let weight = match slot {
                Slot::LeftHip | Slot::RightHip | Slot::Head => 1.0,
                Slot::LeftWrist | Slot::RightWrist => 0.05,
            };
            for frame in frames {
                let bone = self.calibration.bone_orientation(slot, Mat3::from_quat(frame[i].1));
                let axis = bone * Vec3::X;
                lateral += weight * Vec3::new(axis.x, 0.0, axis.z).normalize_or_zero();
            }
        }
        // A turn by h takes +X to (cos h, 0, -sin h).
        (-lateral.z).atan2(lateral.x)
    }

    /// Adds a captured window (canonical joints) at absolute frame `start`, turned to `heading`
    /// and placed so its root continues the motion given out and held so far.
    fn add_window(&mut self, start: usize, heading: f32, canonical: &[Vec3]) {
        let turn = Quat::from_rotation_y(heading);
        let turned: Vec<Vec3> = canonical.iter().map(|&p| turn * p).collect();
        let root = |k: usize| turned[k * JOINT_COUNT];
        let mut known: Vec<(usize, Vec3)> = self.recent_roots.iter().copied().filter(|(f, _)| *f >= start).collect();
        for (offset, (sum, weight)) in self.blend.iter().enumerate() {
            let frame = self.next_emit + offset;
            if frame >= start && *weight > 0.0 {
                known.push((frame, sum[0] / *weight));
            }
        }
        let shift = if known.is_empty() {
            match self.recent_roots.back() {
                Some(&(_, last)) => last - root(0),
                None => -root(0),
            }
        } else {
            known.iter().map(|&(f, world)| world - root(f - start)).sum::<Vec3>() / known.len() as f32
        };
        let shift = Vec3::new(shift.x, 0.0, shift.z);
        let needed = start + WINDOW_FRAMES;
        while self.next_emit + self.blend.len() < needed {
            self.blend.push_back(([Vec3::ZERO; JOINT_COUNT], 0.0));
        }
        for k in 0..WINDOW_FRAMES {
            let frame = start + k;
            if frame < self.next_emit {
                continue;
            }
            let weight = blend_weight(k);
            let (sum, total) = &mut self.blend[frame - self.next_emit];
            for (joint, slot) in sum.iter_mut().enumerate() {
                *slot += weight * (turned[k * JOINT_COUNT + joint] + shift);
            }
            *total += weight;
        }
    }

    /// Gives out the held frames before absolute frame `until`.
    fn emit(&mut self, until: usize, output: &mut SessionOutput) {
        while self.next_emit < until {
            let Some((sum, weight)) = self.blend.pop_front() else { break };
            if output.joints.is_empty() {
                output.first_frame = self.next_emit;
            }
            let frame: Vec<Vec3> = sum.iter().map(|&p| p / weight.max(f32::MIN_POSITIVE)).collect();
            self.recent_roots.push_back((self.next_emit, frame[0]));
            if self.recent_roots.len() > WINDOW_FRAMES {
                self.recent_roots.pop_front();
            }
            output.joints.extend(frame);
            self.next_emit += 1;
        }
    }
}

/// Refuses a calibration segment that is not held still, or whose accelerations show the wrong
/// unit or gravity setting: the mistakes that otherwise give a wrong body silently.
fn check_still(slot: Slot, samples: &[&WorldSample], format: &StreamFormat) -> Result<()> {
    let count = samples.len() as f32;
    let mean = samples.iter().map(|s| s.acceleration).sum::<Vec3>() / count;
    let spread = (samples.iter().map(|s| (s.acceleration - mean).length_squared()).sum::<f32>() / count).sqrt();
    let offset = mean.length();
    let code = slot.code();
    if offset > 3.0 {
        let about_gravity = (offset - GRAVITY).abs() < 0.5;
        let hint = match (about_gravity, mean.y > 0.0, format.includes_gravity) {
            (true, true, false) => "gravity is still in: set includesGravity true",
            (true, false, true) => "gravity was removed twice: set includesGravity false",
            _ => "check the unit (m/s2 or g) and the frame (device or earth)",
        };
        return Err(Error::Stream(format!("slot {code}: at rest the acceleration reads {offset:.1} m/s^2 without gravity; {hint}")));
    }
    if spread > 2.0 {
        return Err(Error::Stream(format!("slot {code}: the device moved during calibration ({spread:.1} m/s^2 spread); hold still")));
    }
    Ok(())
}
