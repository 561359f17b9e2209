//! Streaming capture: timestamped samples per worn slot in, one continuous full-body motion out.
//!
//! Samples arrive as devices deliver them ([`ingest`], formats in
//! [`crate::sensors::stream::StreamFormat`]), are resampled on their timestamps to the motion's
//! 20 fps ([`frames`]), and every `hop_frames` a 64-frame window is cut ([`windows`]) and captured
//! through the [`Pipeline`] (refined on request); overlapping windows are blended into one motion
//! ([`blend`]) and a frame is given out once `lag_frames` newer frames have been seen.
//! [`calibrate`] makes each device's pose while held still its bone's, and the heading faced the
//! world's +Z; until a calibration, devices are taken to be aligned with their bones. Where every
//! device holds still, the body does not travel ([`stillness`]).

mod blend;
mod calibrate;
mod config;
mod frames;
mod ingest;
mod stillness;
mod windows;

use glam::Vec3;
use serde::Serialize;

pub use calibrate::Pose;
pub use config::{OptimiseConfig, SessionConfig, SessionOptions};

use super::{Pipeline, WindowContext};
use crate::motion::skeleton::JOINT_COUNT;
use crate::motion::window::{MIN_PADDED_FRAMES, WINDOW_FRAMES};
use crate::optimise::Stop;
use crate::sensors::stream::StreamFormat;
use crate::sensors::{ImuWindow, PerSlot, Slot};
use crate::{Error, Result};
use blend::Blender;
use calibrate::{BodyFrame, CALIBRATION_MEMORY_MS};
use frames::{Frames, Resampled};
use ingest::Ingest;

/// Frames waiting for a window beyond this mean the caller never calls [`CaptureSession::step`].
const MAX_PENDING_FRAMES: usize = 16 * WINDOW_FRAMES;
/// The longest hole a session may be asked to interpolate across, ms: past a few seconds an
/// interpolated sensor is invented motion (and a huge limit would make a session bridge hours of
/// frames one at a time).
const MAX_GAP_LIMIT_MS: f64 = 10_000.0;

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
    /// Why the newest window's optimisation stopped; `None` without optimisation or window.
    pub stop: Option<Stop>,
    /// The model's input for each window captured in this step, as the session cut it (real
    /// streams paired with their truth are the real-sensor training data).
    pub inputs: Vec<WindowInput>,
}

/// One window's model input: the frames it covers and the signals in the window's canonical
/// frame.
#[derive(Clone, Debug)]
pub struct WindowInput {
    /// Absolute index of the window's first frame.
    pub start: usize,
    /// How many of its frames are recorded (fewer than a window only at the end of a short
    /// recording, the rest held).
    pub frames: usize,
    pub window: ImuWindow,
}

impl SessionOutput {
    pub fn frames(&self) -> usize {
        self.joints.len() / JOINT_COUNT
    }

    /// Takes the frames `blender` gives out before `until`; the first frame given out in a step
    /// names where the step's frames start.
    fn emit(&mut self, blender: &mut Blender, until: usize) {
        let had_frames = !self.joints.is_empty();
        let first = blender.emit(until, &mut self.joints);
        if !had_frames && !self.joints.is_empty() {
            self.first_frame = first;
        }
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

#[derive(Debug)]
pub struct CaptureSession {
    options: SessionOptions,
    ingest: Ingest,
    body: BodyFrame,
    calibrated: bool,
    frames: Frames,
    /// Absolute frame of the next window to capture.
    next_window: usize,
    blender: Blender,
    windows: usize,
    gaps: usize,
    /// The sentence feature of what the person is doing, for the windows captured from now on.
    description: Option<Vec<f32>>,
    /// The image feature of the newest camera frame, for the windows captured from now on.
    view: Option<Vec<f32>>,
}

impl CaptureSession {
    /// A session for `slots` (such as `"LP+LW"`), one format for every device or one per slot.
    pub fn new(slots: &str, formats: PerSlot<StreamFormat>, options: SessionOptions) -> Result<Self> {
        let ingest = Ingest::new(slots, formats)?;
        if options.hop_frames == 0 || options.hop_frames > WINDOW_FRAMES {
            return Err(Error::Stream(format!("hopFrames {} must be 1 to {WINDOW_FRAMES}", options.hop_frames)));
        }
        if options.lag_frames > WINDOW_FRAMES - options.hop_frames {
            return Err(Error::Stream(format!("lagFrames {} must be at most {} with this hop", options.lag_frames, WINDOW_FRAMES - options.hop_frames)));
        }
        if !(options.max_gap_ms > 0.0 && options.max_gap_ms <= MAX_GAP_LIMIT_MS) {
            return Err(Error::Stream(format!("maxGapMs {} must be above 0 and at most {MAX_GAP_LIMIT_MS}", options.max_gap_ms)));
        }
        Ok(Self {
            options,
            ingest,
            body: BodyFrame::default(),
            calibrated: false,
            frames: Frames::default(),
            next_window: 0,
            blender: Blender::default(),
            windows: 0,
            gaps: 0,
            description: None,
            view: None,
        })
    }

    pub fn slots(&self) -> &[Slot] {
        self.ingest.slots()
    }

    /// One sample of `slot` at `time_ms` in the slot's format; nothing is kept when it is refused.
    pub fn push(&mut self, slot: Slot, time_ms: f64, acceleration: &[f32], orientation: &[f32]) -> Result<()> {
        if self.frames.len() > MAX_PENDING_FRAMES {
            return Err(Error::Stream(format!("{} frames wait for capture; call step() as samples arrive", self.frames.len())));
        }
        self.ingest.push(slot, time_ms, acceleration, orientation)
    }

    /// Calibrates every worn device from its last `seconds` of samples, held in `pose`; `facing`
    /// is the compass heading (degrees) the body faces, or `None` to take it from the first worn
    /// device's screen normal. Starts the motion afresh at the origin.
    pub fn calibrate(&mut self, pose: Pose, seconds: f64, facing: Option<f32>) -> Result<()> {
        self.body = calibrate::calibrate(&self.ingest, pose, seconds, facing)?;
        self.calibrated = true;
        self.frames = Frames::starting_at(Some(self.ingest.newest_ms()));
        self.next_window = 0;
        self.blender = Blender::default();
        Ok(())
    }

    /// What the person is doing, as a description's sentence feature (all-MiniLM-L6-v2's, as
    /// the server's `/api/embed-text` answers), for the windows captured from now on; `None`
    /// goes back to the IMUs alone. Refused, keeping the one before, when the pipeline's encoder
    /// cannot read it.
    pub fn describe(&mut self, feature: Option<Vec<f32>>, pipeline: &Pipeline) -> Result<()> {
        if let Some(feature) = &feature {
            pipeline.model.check_description(feature)?;
        }
        self.description = feature;
        Ok(())
    }

    /// What the head (or chest) camera sees, as a frame's image feature (the image encoder's, see
    /// [`crate::image::ImageEncoder::features`]), for the windows captured from now on; `None`
    /// goes back to none. Refused, keeping the one before, when the pipeline's encoder cannot
    /// read it.
    pub fn see(&mut self, feature: Option<Vec<f32>>, pipeline: &Pipeline) -> Result<()> {
        if let Some(feature) = &feature {
            pipeline.model.check_image(feature)?;
        }
        self.view = feature;
        Ok(())
    }

    pub fn status(&self) -> SessionStatus {
        SessionStatus {
            slots: self.ingest.slots_name(),
            samples: self.ingest.received(),
            rate_hz: self.ingest.rates_hz(),
            last_sample_ms: self.ingest.last_sample_ms(),
            frames_resampled: self.frames.end(),
            frames_given_out: self.blender.next_emit(),
            windows: self.windows,
            gaps: self.gaps,
            calibrated: self.calibrated,
        }
    }

    /// Resamples what has arrived, captures every window that is complete and gives out the
    /// frames that are final.
    pub fn step(&mut self, pipeline: &Pipeline) -> Result<SessionOutput> {
        let mut output = SessionOutput { first_frame: self.blender.next_emit(), ..SessionOutput::default() };
        self.resample(&mut output);
        while self.next_window + WINDOW_FRAMES <= self.frames.end() {
            let start = self.next_window;
            self.capture_window(start, WINDOW_FRAMES, pipeline, &mut output)?;
            output.emit(&mut self.blender, start + WINDOW_FRAMES - self.options.lag_frames);
            self.next_window += self.options.hop_frames;
            // Stillness looks a few frames before a window's start.
            self.frames.forget_before(self.next_window.saturating_sub(stillness::LOOK_BACK_FRAMES));
        }
        Ok(output)
    }

    /// The end of a recording: captures a last window over the newest frames, so every frame
    /// resampled is given out, then gives out everything held.
    pub fn finish(&mut self, pipeline: &Pipeline) -> Result<SessionOutput> {
        let mut output = self.step(pipeline)?;
        let covered = (self.next_window + WINDOW_FRAMES).saturating_sub(self.options.hop_frames);
        let (end, run) = (self.frames.end(), self.frames.len());
        if run >= WINDOW_FRAMES && end > covered.max(self.blender.next_emit()) {
            self.capture_window(end - WINDOW_FRAMES, WINDOW_FRAMES, pipeline, &mut output)?;
        } else if (MIN_PADDED_FRAMES..WINDOW_FRAMES).contains(&run) && end > self.blender.next_emit() {
            // A recording (or the run after a gap) shorter than one window: one window held
            // still after its last frame, of which only the recorded frames are given out.
            self.capture_window(end - run, run, pipeline, &mut output)?;
        }
        output.emit(&mut self.blender, usize::MAX);
        self.next_window = end;
        Ok(output)
    }

    /// Captures the window at absolute frame `start` into the blend, its first `frames` frames
    /// (all but at the end of a recording shorter than a window).
    fn capture_window(&mut self, start: usize, frames: usize, pipeline: &Pipeline, output: &mut SessionOutput) -> Result<()> {
        let (window, heading) = windows::window_at(&self.frames, self.ingest.slots(), &self.body.calibration, start)?;
        let context = WindowContext { text: self.description.as_deref(), image: self.view.as_deref() };
        let captured = pipeline.capture_window_in_context(&window, context, self.options.optimise.as_ref())?;
        output.encode_ms += captured.encode_ms;
        output.optimise_ms += captured.optimise_ms();
        output.stop = captured.stop();
        let mut positions = captured.joints().positions()[..frames * JOINT_COUNT].to_vec();
        let still = stillness::still_frames(&self.frames, start);
        stillness::hold_root_when_still(&mut positions, &still);
        self.blender.add_window(start, heading, &positions, &still);
        output.inputs.push(WindowInput { start, frames, window });
        output.codes = captured.capture.codes;
        self.windows += 1;
        output.windows += 1;
        Ok(())
    }

    /// Makes the frames the samples cover; at a hole, gives out what is held and starts a new
    /// run of windows after it.
    fn resample(&mut self, output: &mut SessionOutput) {
        while self.frames.resample(&self.ingest, self.body.facing, self.options.max_gap_ms) == Resampled::Gap {
            self.gaps += 1;
            output.emit(&mut self.blender, usize::MAX);
            let after = self.frames.end();
            self.next_window = after;
            self.blender.skip_to(after);
        }
        if let Some(next) = self.frames.next_time_ms() {
            self.ingest.forget_before(next - CALIBRATION_MEMORY_MS);
        }
    }
}
