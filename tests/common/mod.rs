//! The shipped weights and the native fixtures (written by `eval capture-reference` and `eval
//! decode-reference`), shared by the capture and decoding tests, with the fingerprints of the
//! weights the fixtures were computed from.
#![allow(dead_code)] // each test binary uses the parts it checks

use ego4o::sensors::ImuWindow;

pub const ENCODER: &[u8] = include_bytes!("../../weights/encoder-cpu.bin");
pub const PRIOR: &[u8] = include_bytes!("../../weights/vqvae-part_aware-cpu.bin");
const REFERENCE: &str = include_str!("../fixtures/capture-reference.json");

/// The first test window's LW+RP signals with what native capture and refinement make of them.
/// FNV-1a (64-bit) of the shipped weight files the fixtures were computed from. Natively the
/// fixtures pin the code's output: new weights must come with fixtures made anew from them (and
/// these fingerprints), or the parity tests would compare the code with another model.
const FIXTURE_WEIGHTS: [(&str, &[u8], u64); 2] = [
    ("weights/encoder-cpu.bin", ENCODER, 0x6e87_d01d_86ee_2657),
    ("weights/vqvae-part_aware-cpu.bin", PRIOR, 0x179b_c17a_30f2_f0b1),
];

/// Fails when a shipped weight file is not the one the fixtures were computed from.
pub fn check_fixture_weights() {
    for (path, bytes, pinned) in FIXTURE_WEIGHTS {
        let found = ego4o::weights::fnv1a64(bytes);
        assert_eq!(
            found, pinned,
            "{path} changed (fingerprint {found:#x}): regenerate tests/fixtures with `eval capture-reference` and `eval decode-reference`, pin the new fingerprint here, and say so in the change"
        );
    }
}

#[derive(serde::Deserialize)]
pub struct Reference {
    pub fps: f32,
    pub slots: String,
    pub acceleration: Vec<f32>,
    pub orientation: Vec<f32>,
    pub codes: Vec<u32>,
    pub joints: Vec<f32>,
    pub refined_iterations: usize,
    pub refined_energy: f64,
    pub refined_joints: Vec<f32>,
    /// Present when the shipped encoder reads text.
    #[serde(default)]
    pub described: Option<DescribedReference>,
}

#[derive(serde::Deserialize)]
pub struct DescribedReference {
    pub text: String,
    pub feature: Vec<f32>,
    pub codes: Vec<u32>,
    pub joints: Vec<f32>,
}

pub fn reference() -> (Reference, ImuWindow) {
    check_fixture_weights();
    let reference: Reference = serde_json::from_str(REFERENCE).unwrap();
    let window = ImuWindow::from_flat(reference.fps, &reference.slots, &reference.acceleration, &reference.orientation).unwrap();
    (reference, window)
}

const FRESH_MODEL_SEED: u64 = 5;
/// The backend's random generator is one for the whole process, and a test binary builds models
/// on several threads at once: without this, two fresh models draw each other's numbers.
static FRESH_MODEL_DRAW: std::sync::Mutex<()> = std::sync::Mutex::new(());

/// burn draws a parameter's initial values when it is first read, not when the module is built:
/// reading every one while the seed is held keeps the draw inside the lock.
struct DrawEveryParameter;

impl burn::module::ModuleVisitor for DrawEveryParameter {
    fn visit_float<const D: usize>(&mut self, param: &burn::module::Param<burn::tensor::Tensor<D>>) {
        param.val();
    }
}

/// A freshly initialised encoder (text and image projections included when their widths are
/// given) on the shipped VQ-VAE: for plumbing tests that must not depend on what the shipped
/// encoder reads.
pub fn fresh_model(text_width: Option<usize>, image_width: Option<usize>) -> ego4o::capture::CaptureModel {
    use burn::prelude::Device;
    let prior = ego4o::prior::VqVaeBundle::from_bytes(PRIOR).unwrap();
    let config = ego4o::encoder::EncoderConfig { text_width, image_width, ..ego4o::encoder::EncoderConfig::cpu(prior.config.codebook_size) };
    // Seeded, so a test's thresholds hold for the same weights every run, natively and in wasm.
    let device = Device::flex();
    let encoder = {
        let _drawing = FRESH_MODEL_DRAW.lock().unwrap_or_else(|poisoned| poisoned.into_inner());
        device.seed(FRESH_MODEL_SEED);
        let encoder = ego4o::encoder::SensorEncoder::new(&config, &device);
        burn::module::Module::visit(&encoder, &mut DrawEveryParameter);
        encoder
    };
    ego4o::capture::CaptureModel::new(config, encoder, prior, None)
}

/// A unit-length stand-in for a 384-number sentence feature, different for each `seed`.
pub fn stand_in_feature(seed: usize) -> Vec<f32> {
    stand_in_of_width(384, seed)
}

/// A unit-length stand-in feature of `width` numbers, different for each `seed`.
/// A stand-in for a camera frame's `width`-number image feature: entries 0 to 5.5, as the
/// image encoder's ReLU6 averages are, different for each `seed`.
pub fn stand_in_frame(width: usize, seed: usize) -> Vec<f32> {
    (0..width).map(|i| ((i * 7 + seed * 13) % 23) as f32 / 4.0).collect()
}

pub fn stand_in_of_width(width: usize, seed: usize) -> Vec<f32> {
    let raw: Vec<f32> = (0..width).map(|i| ((i * 7 + seed * 13) % 23) as f32 - 11.0).collect();
    let norm = raw.iter().map(|x| x * x).sum::<f32>().sqrt();
    raw.into_iter().map(|x| x / norm).collect()
}
