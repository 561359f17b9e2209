//! The only `wasm_bindgen` surface: thin wrappers that take bytes and typed arrays from JS and
//! return typed arrays or a `JsError`. Nothing here fetches; the page hands over the weights.

use js_sys::{Array, Float32Array};
use wasm_bindgen::prelude::*;

use crate::models::vqvae::VqVaeBundle;
use crate::motion::skeleton::JOINT_NAMES;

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

/// The 22 SMPL joint names in output order.
#[wasm_bindgen(js_name = jointNames)]
pub fn joint_names() -> Array {
    JOINT_NAMES.iter().map(|n| JsValue::from_str(n)).collect()
}
