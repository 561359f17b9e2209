//! The IMUPoser-style baseline (Mollyn et al. 2023): a linear layer and a 2-layer bidirectional
//! LSTM from the five masked slots (acceleration 3 + rotation matrix 9 each, zeros for absent
//! slots) to the 263-dim frames, normalised as the VQ-VAE's.

use burn::module::Module;
use burn::nn::{BiLstm, BiLstmConfig, Linear, LinearConfig};
use burn::prelude::*;
use burn::tensor::activation::relu;
use serde::{Deserialize, Serialize};

use ego4o::encoder::input::ACCELERATION_SCALE;
use ego4o::weights::{Bundle, BundledModel, CheckedConfig, check_within};
use ego4o::motion::JointSequence;
use ego4o::motion::representation::{FEATURE_DIM, Features, recover_joints};
use ego4o::motion::window::MOTION_FPS;
use ego4o::sensors::ImuWindow;
use ego4o::{Error, Result};

/// Inputs per frame: 5 slots x (3 + 9).
pub const FRAME_INPUTS: usize = 60;

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ImuPoserConfig {
    /// Hidden size of each LSTM direction (512 in the original).
    pub hidden: usize,
}

impl CheckedConfig for ImuPoserConfig {
    fn check(&self) -> ego4o::Result<()> {
        check_within("hidden", self.hidden, 1..=2048)
    }
}

impl ImuPoserConfig {
    pub fn cpu() -> Self {
        Self { hidden: 128 }
    }

    pub fn paper() -> Self {
        Self { hidden: 512 }
    }
}

#[derive(Module, Debug)]
pub struct ImuPoser {
    input: Linear,
    first: BiLstm,
    second: BiLstm,
    output: Linear,
}

impl ImuPoser {
    pub fn new(config: &ImuPoserConfig, device: &Device) -> Self {
        let h = config.hidden;
        Self {
            input: LinearConfig::new(FRAME_INPUTS, h).init(device),
            first: BiLstmConfig::new(h, h, true).init(device),
            second: BiLstmConfig::new(2 * h, h, true).init(device),
            output: LinearConfig::new(2 * h, FEATURE_DIM).init(device),
        }
    }

    /// `[batch, frames, 60]` to normalised frames `[batch, frames, 263]`.
    pub fn forward(&self, inputs: Tensor<3>) -> Tensor<3> {
        let x = relu(self.input.forward(inputs));
        let (x, _) = self.first.forward(x, None);
        let (x, _) = self.second.forward(x, None);
        self.output.forward(x)
    }
}

/// Per-frame inputs of a window, `[frames][60]` flattened.
pub fn frame_inputs(window: &ImuWindow) -> Result<Vec<f32>> {
    window.validate()?;
    let mut values = vec![0.0; window.frames * FRAME_INPUTS];
    for slot in window.slots() {
        let signal = window.signals[slot].as_ref().expect("listed slots are present");
        for frame in 0..window.frames {
            let at = frame * FRAME_INPUTS + slot.index() * 12;
            let a = signal.acceleration[frame] / ACCELERATION_SCALE;
            values[at..at + 3].copy_from_slice(&a.to_array());
            values[at + 3..at + 12].copy_from_slice(&signal.orientation[frame].to_cols_array());
        }
    }
    Ok(values)
}

/// A trained baseline ready for inference on the CPU.
pub type ImuPoserBundle = Bundle<ImuPoser>;

impl BundledModel for ImuPoser {
    type Config = ImuPoserConfig;
    const MAGIC: &'static [u8; 8] = b"EGO4OIP1";

    fn build(config: &ImuPoserConfig, device: &Device) -> Self {
        ImuPoser::new(config, device)
    }
}

/// Joints of each window.
pub fn capture(bundle: &ImuPoserBundle, windows: &[ImuWindow]) -> Result<Vec<JointSequence>> {
    let Some(first) = windows.first() else { return Ok(Vec::new()) };
    let frames = first.frames;
    let mut values = Vec::with_capacity(windows.len() * frames * FRAME_INPUTS);
    for window in windows {
        if window.frames != frames {
            return Err(Error::Shape("windows of different lengths".into()));
        }
        values.extend(frame_inputs(window)?);
    }
    let inputs = Tensor::<3>::from_data(TensorData::new(values, [windows.len(), frames, FRAME_INPUTS]), bundle.device());
    let mut out: Vec<f32> = bundle
        .model
        .forward(inputs)
        .into_data()
        .try_into_vec()
        .map_err(|e| Error::Model(format!("{e:?}")))?;
    bundle.normaliser.denormalise(&mut out);
    out.chunks_exact(frames * FEATURE_DIM)
        .map(|chunk| recover_joints(&Features::new(frames, chunk.to_vec())?, MOTION_FPS))
        .collect()
}
