//! One window through the whole capture: the encoder and decoder, then, when asked, test-time
//! optimisation of the decoder's latent against the sensors. The wasm facade, the streaming
//! session and the lab's evaluation and benchmarks all capture through here.

use super::model::{Capture, CaptureModel, WindowContext};
use crate::Result;
use crate::clock::now_ms;
use crate::motion::JointSequence;
use crate::optimise::{OptimiseOptions, Refinement, Refiner, Stop};
use crate::sensors::ImuWindow;
use crate::sensors::calibration::Calibration;

/// The capture model with its refiner (the frozen decoder on an autodiff device).
#[derive(Debug)]
pub struct Pipeline {
    pub model: CaptureModel,
    refiner: Refiner,
}

/// What capture made of one window.
#[derive(Clone, Debug)]
pub struct CapturedWindow {
    /// The encoder's codes and latent, and the joints they decode to.
    pub capture: Capture,
    /// The test-time optimisation, when it was asked for.
    pub refinement: Option<Refinement>,
    /// Milliseconds in the encoder and decoder (a batch's time shared equally by its windows).
    pub encode_ms: f64,
}

impl CapturedWindow {
    /// The final joints: the refined ones when optimised (the refinement keeps the encoder's
    /// where it did not help), else the encoder's.
    pub fn joints(&self) -> &JointSequence {
        self.refinement.as_ref().map_or(&self.capture.joints, |r| &r.joints)
    }

    pub fn into_joints(self) -> JointSequence {
        self.refinement.map_or(self.capture.joints, |r| r.joints)
    }

    /// Milliseconds spent optimising (0 when not asked).
    pub fn optimise_ms(&self) -> f64 {
        self.refinement.as_ref().map_or(0.0, |r| r.milliseconds)
    }

    /// Why the optimisation ended; `None` when it was not asked for.
    pub fn stop(&self) -> Option<Stop> {
        self.refinement.as_ref().map(|r| r.stop)
    }
}

impl Pipeline {
    pub fn new(model: CaptureModel) -> Self {
        let refiner = Refiner::new(&model.prior);
        Self { model, refiner }
    }

    /// From the encoder's and the VQ-VAE's weight files.
    pub fn from_bytes(encoder: &[u8], prior: &[u8]) -> Result<Self> {
        Ok(Self::new(CaptureModel::from_bytes(encoder, prior)?))
    }

    /// Captures `windows` in one batch through the encoder and decoder, then optimises each on its
    /// own when `optimise` is given.
    pub fn capture(&self, windows: &[ImuWindow], optimise: Option<&OptimiseOptions>) -> Result<Vec<CapturedWindow>> {
        self.capture_contexts(windows, None, optimise)
    }

    /// [`Self::capture`] with each window's description feature where one is known (see
    /// [`CaptureModel::capture_described`]).
    pub fn capture_described(&self, windows: &[ImuWindow], texts: &[Option<&[f32]>], optimise: Option<&OptimiseOptions>) -> Result<Vec<CapturedWindow>> {
        self.capture_contexts(windows, Some(&WindowContext::described(texts, windows.len())?), optimise)
    }

    /// [`Self::capture`] with what each window carries beside its IMUs (see
    /// [`CaptureModel::capture_in_context`]).
    pub fn capture_in_context(&self, windows: &[ImuWindow], contexts: &[WindowContext], optimise: Option<&OptimiseOptions>) -> Result<Vec<CapturedWindow>> {
        self.capture_contexts(windows, Some(contexts), optimise)
    }

    fn capture_contexts(&self, windows: &[ImuWindow], contexts: Option<&[WindowContext]>, optimise: Option<&OptimiseOptions>) -> Result<Vec<CapturedWindow>> {
        let started = now_ms();
        let captures = match contexts {
            Some(contexts) => self.model.capture_in_context(windows, contexts)?,
            None => self.model.capture(windows)?,
        };
        let encode_ms = (now_ms() - started) / windows.len().max(1) as f64;
        captures.into_iter().zip(windows).map(|(capture, window)| self.refine(capture, window, encode_ms, optimise)).collect()
    }

    /// [`Self::capture`] of a single window.
    pub fn capture_window(&self, window: &ImuWindow, optimise: Option<&OptimiseOptions>) -> Result<CapturedWindow> {
        Ok(self.capture(std::slice::from_ref(window), optimise)?.remove(0))
    }

    /// [`Self::capture_window`] with what the window carries beside its IMUs (a description's
    /// feature, a camera frame's), when anything: an encoder that reads neither captures a window
    /// with nothing beside it as ever.
    pub fn capture_window_in_context(&self, window: &ImuWindow, context: WindowContext, optimise: Option<&OptimiseOptions>) -> Result<CapturedWindow> {
        match context {
            WindowContext { text: None, image: None } => self.capture_window(window, optimise),
            context => Ok(self.capture_in_context(std::slice::from_ref(window), &[context], optimise)?.remove(0)),
        }
    }

    /// The optimisation step alone, for an encoder's `capture` of `window` made elsewhere (a
    /// caller that spreads the refinements of one batch over threads).
    pub fn refine(&self, capture: Capture, window: &ImuWindow, encode_ms: f64, optimise: Option<&OptimiseOptions>) -> Result<CapturedWindow> {
        // Session windows are already in their bones' frames, and virtual IMUs need none: the
        // identity calibration is the pipeline's.
        let refinement = optimise.map(|options| self.refiner.refine(&capture, window, &Calibration::default(), options)).transpose()?;
        Ok(CapturedWindow { capture, refinement, encode_ms })
    }
}
