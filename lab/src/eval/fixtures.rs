//! The fixtures of the wasm parity tests: what native capture makes of the first test window.

use std::path::{Path, PathBuf};

use rand::SeedableRng;
use rand::rngs::SmallRng;
use serde::{Deserialize, Serialize};

use ego4o::motion::window::WINDOW_FRAMES;
use ego4o::optimise::OptimiseOptions;
use ego4o::prior::VqVaeBundle;
use ego4o::sensors::ImuWindow;
use ego4o::sensors::slot::parse_configuration;
use ego4o::sensors::virtual_imu::sensed_window;

use super::inputs::{CaptureWeights, Source};
use crate::Result;
use crate::data::described::window_description;
use crate::data::read_file;
use ego4o::understanding::Phrasing;
use ego4o_text::TextEncoder;
use crate::report::write_fixture;

/// L-BFGS iterations of the reference's refined joints.
pub const REFERENCE_ITERATIONS: usize = 10;

/// The sensors of the reference's window.
pub const REFERENCE_SLOTS: &str = "LW+RP";

/// `tests/fixtures/capture-reference.json`: the first test window's LW+RP signals in the flat
/// form JS hands over, with the codes, joints and refined joints native capture makes of them.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct CaptureReference {
    pub clip: String,
    pub fps: f32,
    pub slots: String,
    pub acceleration: Vec<f32>,
    pub orientation: Vec<f32>,
    pub codes: Vec<u32>,
    pub joints: Vec<f32>,
    pub refined_iterations: usize,
    pub refined_energy: f64,
    pub refined_joints: Vec<f32>,
    /// For an encoder that reads text: the window's reference description, its sentence
    /// feature, and what capture makes of the window with it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub described: Option<DescribedReference>,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct DescribedReference {
    pub text: String,
    pub feature: Vec<f32>,
    pub codes: Vec<u32>,
    pub joints: Vec<f32>,
}

impl CaptureReference {
    /// Reads a fixture written by [`capture_reference`].
    pub fn read(path: impl AsRef<Path>) -> Result<Self> {
        Ok(serde_json::from_slice(&read_file(path)?)?)
    }

    /// The fixture's sensor window.
    pub fn window(&self) -> Result<ImuWindow> {
        Ok(ImuWindow::from_flat(self.fps, &self.slots, &self.acceleration, &self.orientation)?)
    }
}

/// What `eval capture-reference` makes.
///
/// Also its flags.
#[derive(Clone, Debug, clap::Args)]
pub struct CaptureReferenceOptions {
    #[command(flatten)]
    pub weights: CaptureWeights,
    #[command(flatten)]
    pub source: Source,
    #[arg(long, default_value = "tests/fixtures/capture-reference.json")]
    pub out: PathBuf,
    /// The sentence encoder of the described capture (for an encoder that reads text).
    #[arg(long, default_value = ego4o_text::DEFAULT_MODEL_DIR)]
    pub text_model: PathBuf,
}

/// Captures and refines the reference window and writes the fixture to `options.out`.
pub fn capture_reference(options: &CaptureReferenceOptions) -> Result<CaptureReference> {
    let pipeline = options.weights.pipeline()?;
    let (test, _) = options.source.scored_windows()?;
    let (_, signals) = sensed_window(&test.windows[0])?;
    let kept = signals.keep(&parse_configuration(REFERENCE_SLOTS)?, None, &mut SmallRng::seed_from_u64(0))?;
    // Through the flat form JS hands over, so native and wasm start from the same numbers.
    let (slots, acceleration, orientation) = kept.to_flat();
    let window = ImuWindow::from_flat(kept.fps, &slots, &acceleration, &orientation)?;
    let options_refined = OptimiseOptions { iterations: REFERENCE_ITERATIONS, ..OptimiseOptions::default() };
    let captured = pipeline.capture_window(&window, Some(&options_refined))?;
    let refined = captured.refinement.as_ref().ok_or("the reference was not refined")?;
    let described = match pipeline.model.config.text_width {
        None => None,
        Some(_) => {
            let text = window_description(&test, 0, Phrasing::Reference)?;
            let feature = TextEncoder::load(&options.text_model)?.sentence_features(&[&text])?.swap_remove(0);
            let capture = pipeline.model.capture_described(std::slice::from_ref(&window), &[Some(&feature)])?.remove(0);
            Some(DescribedReference { text, feature, codes: capture.codes, joints: capture.joints.to_flat() })
        }
    };
    let reference = CaptureReference {
        clip: test.clips[0].clone(),
        fps: window.fps,
        slots,
        acceleration,
        orientation,
        codes: captured.capture.codes.clone(),
        joints: captured.capture.joints.to_flat(),
        refined_iterations: REFERENCE_ITERATIONS,
        refined_energy: refined.energy_after,
        refined_joints: refined.joints.to_flat(),
        described,
    };
    write_fixture(&options.out, &reference)?;
    Ok(reference)
}

/// `tests/fixtures/vqvae-decode-reference.json`: the first test window's codes and the joints
/// they decode to.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct DecodeReference {
    pub clip: String,
    pub tokens: usize,
    pub codes: Vec<u32>,
    pub joints: Vec<f32>,
}

/// What `eval decode-reference` makes.
///
/// Also its flags.
#[derive(Clone, Debug, clap::Args)]
pub struct DecodeReferenceOptions {
    /// The VQ-VAE's weights.
    #[arg(long, default_value = "weights/vqvae-part_aware-cpu.bin")]
    pub weights: PathBuf,
    #[command(flatten)]
    pub source: Source,
    #[arg(long, default_value = "tests/fixtures/vqvae-decode-reference.json")]
    pub out: PathBuf,
}

/// Encodes and decodes the reference window and writes the fixture to `options.out`.
pub fn decode_reference(options: &DecodeReferenceOptions) -> Result<DecodeReference> {
    let bundle = VqVaeBundle::from_bytes(&read_file(&options.weights)?)?;
    let (mut test, _) = options.source.scored_windows()?;
    let window = test.windows.swap_remove(0);
    let tokens = WINDOW_FRAMES / bundle.config.downsampling();
    let codes: Vec<u32> = bundle.encode_codes(&[window])?.remove(0).into_iter().flatten().collect();
    let joints = bundle.decode_joints(&codes, tokens)?.to_flat();
    let reference = DecodeReference { clip: test.clips[0].clone(), tokens, codes, joints };
    write_fixture(&options.out, &reference)?;
    Ok(reference)
}
