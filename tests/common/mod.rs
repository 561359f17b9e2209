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
    ("weights/encoder-cpu.bin", ENCODER, 0xa771_0309_325a_667a),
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
}

pub fn reference() -> (Reference, ImuWindow) {
    check_fixture_weights();
    let reference: Reference = serde_json::from_str(REFERENCE).unwrap();
    let window = ImuWindow::from_flat(reference.fps, &reference.slots, &reference.acceleration, &reference.orientation).unwrap();
    (reference, window)
}
