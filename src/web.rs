//! The only `wasm_bindgen` surface: thin wrappers that take bytes and typed arrays from JS and
//! return typed arrays or a `JsError`. Nothing here fetches; the page hands over the weights.

use js_sys::{Array, Float32Array, Uint32Array};
use wasm_bindgen::prelude::*;

use crate::clock::now_ms;
use crate::models::capture::CaptureModel;
use crate::models::vqvae::VqVaeBundle;
use crate::motion::skeleton::JOINT_NAMES;
use crate::motion::window::MOTION_FPS;
use crate::optimisation::{OptimiseOptions, Refiner};
use crate::sensors::ImuWindow;
use crate::sensors::calibration::Calibration;

fn js_error(error: crate::Error) -> JsError {
    JsError::new(&error.to_string())
}

/// The VQ-VAE decoder: part codes to a window of SMPL-22 joints.
#[wasm_bindgen]
pub struct MotionDecoder {
    bundle: VqVaeBundle,
}

#[wasm_bindgen]
impl MotionDecoder {
    /// Loads weights (the bytes of `weights/vqvae-part_aware-cpu.bin`).
    #[wasm_bindgen(constructor)]
    pub fn new(weights: &[u8]) -> Result<MotionDecoder, JsError> {
        Ok(Self { bundle: VqVaeBundle::from_bytes(weights).map_err(js_error)? })
    }

    /// Number of codebooks (6 body parts, or 1 for the holistic variant).
    #[wasm_bindgen(getter)]
    pub fn codebooks(&self) -> usize {
        self.bundle.model.codebooks.len()
    }

    /// Codes in each codebook.
    #[wasm_bindgen(getter, js_name = codebookSize)]
    pub fn codebook_size(&self) -> usize {
        self.bundle.model.codebooks.first().map_or(0, |b| b.size())
    }

    /// Motion frames per token.
    #[wasm_bindgen(getter, js_name = framesPerToken)]
    pub fn frames_per_token(&self) -> usize {
        self.bundle.config.downsampling()
    }

    /// Decodes `codes` (codebook-major: `codes[book * tokens + token]`) to joint positions,
    /// `frames x 22 x 3` in metres, Y up, with frames = tokens x framesPerToken.
    pub fn decode(&self, codes: &[u32], tokens: usize) -> Result<Float32Array, JsError> {
        let joints = self.bundle.decode_joints(codes, tokens).map_err(js_error)?;
        Ok(Float32Array::from(joints.to_flat().as_slice()))
    }
}

/// Capture from 1 to 3 worn sensors: the sensor encoder, the VQ-VAE decoder and, on request,
/// test-time optimisation.
#[wasm_bindgen]
pub struct MotionCapture {
    model: CaptureModel,
    refiner: Refiner,
}

/// One captured window.
#[wasm_bindgen]
pub struct CapturedWindow {
    joints: Vec<f32>,
    codes: Vec<u32>,
    encode_ms: f64,
    optimise_ms: f64,
    stop: String,
}

#[wasm_bindgen]
impl CapturedWindow {
    /// Joint positions, `frames x 22 x 3`, metres, Y up, in the window's frame.
    #[wasm_bindgen(getter)]
    pub fn joints(&self) -> Float32Array {
        Float32Array::from(self.joints.as_slice())
    }

    /// Part codes, `codes[part * tokens + token]`.
    #[wasm_bindgen(getter)]
    pub fn codes(&self) -> Uint32Array {
        Uint32Array::from(self.codes.as_slice())
    }

    /// Milliseconds spent in the encoder and decoder.
    #[wasm_bindgen(getter, js_name = encodeMs)]
    pub fn encode_ms(&self) -> f64 {
        self.encode_ms
    }

    /// Milliseconds spent optimising (0 when not asked).
    #[wasm_bindgen(getter, js_name = optimiseMs)]
    pub fn optimise_ms(&self) -> f64 {
        self.optimise_ms
    }

    /// Why optimisation ended (`"off"` when not asked).
    #[wasm_bindgen(getter)]
    pub fn stop(&self) -> String {
        self.stop.clone()
    }
}

#[wasm_bindgen]
impl MotionCapture {
    /// Loads the sensor encoder (`weights/encoder-cpu.bin`) and the VQ-VAE it was trained
    /// against (`weights/vqvae-part_aware-cpu.bin`).
    #[wasm_bindgen(constructor)]
    pub fn new(encoder: &[u8], prior: &[u8]) -> Result<MotionCapture, JsError> {
        let model = CaptureModel::from_bytes(encoder, prior).map_err(js_error)?;
        let refiner = Refiner::new(&model.prior);
        Ok(Self { model, refiner })
    }

    /// Captures one 64-frame window at 20 fps. `slots` names the worn slots (`"LW+RP"`; LW, RW,
    /// LP, RP, H); per frame and slot, `acceleration` holds `[x, y, z]` m/s^2 without gravity and
    /// `orientation` a unit quaternion `[x, y, z, w]`, both in the window's world frame (Y up).
    /// `iterations` of test-time optimisation; 0 turns it off.
    #[wasm_bindgen(js_name = captureWindow)]
    pub fn capture_window(&self, slots: &str, acceleration: &[f32], orientation: &[f32], iterations: usize) -> Result<CapturedWindow, JsError> {
        let window = ImuWindow::from_flat(MOTION_FPS, slots, acceleration, orientation).map_err(js_error)?;
        let started = now_ms();
        let capture = self.model.capture(std::slice::from_ref(&window)).map_err(js_error)?.remove(0);
        let encode_ms = now_ms() - started;
        if iterations == 0 {
            let joints = capture.joints.to_flat();
            return Ok(CapturedWindow { joints, codes: capture.codes, encode_ms, optimise_ms: 0.0, stop: "off".into() });
        }
        let options = OptimiseOptions { iterations, ..OptimiseOptions::default() };
        let refined = self.refiner.refine(&capture, &window, &Calibration::default(), &options).map_err(js_error)?;
        Ok(CapturedWindow {
            joints: refined.joints.to_flat(),
            codes: capture.codes,
            encode_ms,
            optimise_ms: refined.milliseconds,
            stop: refined.stop.name().into(),
        })
    }
}

/// The 22 SMPL joint names in output order.
#[wasm_bindgen(js_name = jointNames)]
pub fn joint_names() -> Array {
    JOINT_NAMES.iter().map(|n| JsValue::from_str(n)).collect()
}
