//! Test-time optimisation: the differentiable recovery and energy agree with the glam
//! implementation and the virtual IMUs, and the optimiser lowers the energy of a real window,
//! natively and in wasm under Node.

use burn::prelude::*;
use ego4o::capture::Capture;
use ego4o::prior::VqVaeBundle;
use ego4o::motion::representation::{FEATURE_DIM, recover_joints};
use ego4o::motion::skeleton::{JOINT_COUNT, rest_pose};
use ego4o::motion::window::MOTION_FPS;
use ego4o::motion::JointSequence;
use ego4o::optimise::energy::{SensorTargets, sensor_terms};
use ego4o::optimise::kinematics::joints_from_features;
use ego4o::optimise::{EnergyWeights, OptimiseOptions, Refiner, Stop, residuals};
use ego4o::sensors::calibration::Calibration;
use ego4o::sensors::slot::parse_configuration;
use ego4o::sensors::virtual_imu::{VirtualImuOptions, synthesise_window};
use glam::Vec3;
use wasm_bindgen_test::wasm_bindgen_test;

const PRIOR: &[u8] = include_bytes!("../weights/vqvae-part_aware-cpu.bin");
const REFERENCE: &str = include_str!("fixtures/vqvae-decode-reference.json");

#[derive(serde::Deserialize)]
struct Reference {
    codes: Vec<u32>,
    tokens: usize,
}

fn reference() -> (VqVaeBundle, Reference) {
    (VqVaeBundle::from_bytes(PRIOR).unwrap(), serde_json::from_str(REFERENCE).unwrap())
}

fn joints_tensor(joints: &JointSequence, device: &Device) -> Tensor<3> {
    Tensor::from_data(TensorData::new(joints.to_flat(), [joints.frames(), JOINT_COUNT, 3]), device)
}

#[wasm_bindgen_test(unsupported = test)]
fn differentiable_recovery_matches_the_glam_recovery() {
    let (bundle, reference) = reference();
    let features = bundle.decode_codes(&reference.codes, reference.tokens).unwrap();
    let expected = recover_joints(&features, MOTION_FPS).unwrap().to_flat();
    let device = Device::flex();
    let tensor = Tensor::<3>::from_data(TensorData::new(features.values.clone(), [1, features.frames, FEATURE_DIM]), &device);
    let recovered: Vec<f32> = joints_from_features(tensor).into_data().convert::<f32>().try_into_vec().unwrap();
    assert_eq!(recovered.len(), expected.len());
    let worst = recovered.iter().zip(&expected).map(|(a, b)| (a - b).abs()).fold(0.0f32, f32::max);
    // The root path is a running sum over 64 frames, so allow for f32 accumulation.
    assert!(worst < 1e-4, "worst difference {worst} m");
}

#[wasm_bindgen_test(unsupported = test)]
fn a_motion_has_no_energy_against_its_own_sensors_and_some_against_others() {
    let (bundle, reference) = reference();
    let joints = bundle.decode_joints(&reference.codes, reference.tokens).unwrap();
    let device = Device::flex();
    let slots = parse_configuration("LW+RP+H").unwrap();
    let own = synthesise_window(&joints, &slots, VirtualImuOptions::default()).unwrap();
    let targets = SensorTargets::new(&own, &Calibration::default(), &device).unwrap();
    let (acceleration, orientation) = sensor_terms(&joints_tensor(&joints, &device), &targets);
    let (acceleration, orientation) = (acceleration.into_scalar::<f32>(), orientation.into_scalar::<f32>());
    assert!(acceleration < 1e-6 && orientation < 1e-8, "L_a {acceleration}, L_r {orientation}");
    let own_residuals = residuals(&joints, &own, &Calibration::default()).unwrap();
    assert!(own_residuals.orientation_deg < 0.1 && own_residuals.acceleration_ms2 < 1e-3, "{own_residuals:?}");

    // A standing pose measured against the moving window's sensors.
    let still = JointSequence::new(MOTION_FPS, (0..joints.frames()).flat_map(|_| rest_pose()).collect()).unwrap();
    let (acceleration, orientation) = sensor_terms(&joints_tensor(&still, &device), &targets);
    assert!(acceleration.into_scalar::<f32>() > 0.01 && orientation.into_scalar::<f32>() > 0.01);
}

/// The reference window's own sensors, and a capture that starts from another window's codes.
fn perturbed_capture(bundle: &VqVaeBundle, reference: &Reference, configuration: &str) -> (Capture, ego4o::sensors::ImuWindow) {
    let truth = bundle.decode_joints(&reference.codes, reference.tokens).unwrap();
    let window = synthesise_window(&truth, &parse_configuration(configuration).unwrap(), VirtualImuOptions::default()).unwrap();
    let tokens = reference.tokens;
    // Shift every part's code sequence by two tokens: a plausible but wrong start.
    let codes: Vec<u32> = reference.codes.chunks(tokens).flat_map(|part| (0..tokens).map(move |t| part[(t + 2) % tokens])).collect();
    (Capture::from_codes(bundle, codes, tokens).unwrap(), window)
}

#[wasm_bindgen_test(unsupported = test)]
fn optimisation_lowers_the_energy_and_the_orientation_residual() {
    let (bundle, reference) = reference();
    let (capture, window) = perturbed_capture(&bundle, &reference, "LW+RW+H");
    let calibration = Calibration::default();
    let refiner = Refiner::new(&bundle);
    // The paper's energy alone: the default latent anchor would hold the (deliberately wrong)
    // start back.
    let weights = EnergyWeights { latent_anchor: 0.0, ..EnergyWeights::default() };
    let options = OptimiseOptions { iterations: 10, weights, ..OptimiseOptions::default() };
    let refinement = refiner.refine(&capture, &window, &calibration, &options).unwrap();
    assert!(matches!(refinement.stop, Stop::IterationBudget | Stop::Converged), "{:?}", refinement.stop);
    assert!(refinement.energy_after < 0.8 * refinement.energy_before, "{} -> {}", refinement.energy_before, refinement.energy_after);
    let before = residuals(&capture.joints, &window, &calibration).unwrap();
    let after = residuals(&refinement.joints, &window, &calibration).unwrap();
    assert!(after.orientation_deg < before.orientation_deg, "{before:?} -> {after:?}");
}

#[wasm_bindgen_test(unsupported = test)]
fn degenerate_input_ends_cleanly() {
    let (bundle, reference) = reference();
    let refiner = Refiner::new(&bundle);
    let calibration = Calibration::default();
    let options = OptimiseOptions { iterations: 5, ..OptimiseOptions::default() };

    // A static pose with no acceleration, seen by a single sensor: the optimiser ends with a
    // result and a reason.
    let still = JointSequence::new(MOTION_FPS, (0..64).flat_map(|_| rest_pose()).collect()).unwrap();
    let window = synthesise_window(&still, &parse_configuration("H").unwrap(), VirtualImuOptions::default()).unwrap();
    let capture = Capture::from_codes(&bundle, reference.codes.clone(), reference.tokens).unwrap();
    let refinement = refiner.refine(&capture, &window, &calibration, &options).unwrap();
    assert!(refinement.energy_after.is_finite() && refinement.joints.frames() == 64);

    // A sensor at NaN is refused before any work.
    let mut broken = window.clone();
    broken.signals[ego4o::sensors::Slot::Head].as_mut().unwrap().acceleration[3] = Vec3::NAN;
    let message = refiner.refine(&capture, &broken, &calibration, &options).unwrap_err().to_string();
    assert!(message.contains("slot H") && message.contains("frame 3"), "{message}");

    // Codes that do not fill the codebooks are refused.
    let short = Capture { codes: reference.codes[..5].to_vec(), ..capture.clone() };
    assert!(refiner.refine(&short, &window, &calibration, &options).is_err());

    // So is a latent of the wrong size or with a NaN in it.
    let cut = Capture { latent: capture.latent[1..].to_vec(), ..capture.clone() };
    assert!(refiner.refine(&cut, &window, &calibration, &options).unwrap_err().to_string().contains("latent"));
    let mut poisoned = capture.clone();
    poisoned.latent[7] = f32::NAN;
    assert!(refiner.refine(&poisoned, &window, &calibration, &options).unwrap_err().to_string().contains("finite"));

    // A time budget of zero stops after the first call with the encoder's or a better result.
    let timed = OptimiseOptions { iterations: 1000, time_budget_ms: Some(0.0), ..OptimiseOptions::default() };
    let (capture, window) = perturbed_capture(&bundle, &reference, "LP");
    let refinement = refiner.refine(&capture, &window, &calibration, &timed).unwrap();
    assert!(matches!(refinement.stop, Stop::TimeBudget | Stop::NoImprovement | Stop::Converged), "{:?}", refinement.stop);
    assert!(refinement.evaluations <= 12, "{} evaluations", refinement.evaluations);
}
