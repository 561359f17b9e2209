//! The shipped weights and the native capture fixture (written by `eval capture-reference`),
//! shared by the capture tests.

use ego4o::sensors::ImuWindow;

pub const ENCODER: &[u8] = include_bytes!("../../weights/encoder-cpu.bin");
pub const PRIOR: &[u8] = include_bytes!("../../weights/vqvae-part_aware-cpu.bin");
const REFERENCE: &str = include_str!("../fixtures/capture-reference.json");

/// The first test window's LW+RP signals with what native capture and refinement make of them.
#[derive(serde::Deserialize)]
#[allow(dead_code)] // each test binary reads the fields it checks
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
    let reference: Reference = serde_json::from_str(REFERENCE).unwrap();
    let window = ImuWindow::from_flat(reference.fps, &reference.slots, &reference.acceleration, &reference.orientation).unwrap();
    (reference, window)
}
