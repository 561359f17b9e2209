//! Capture with the shipped encoder and prior gives the native reference (written by
//! `eval capture-reference`) to 1e-4, and test-time optimisation gives the native refined joints,
//! natively and in wasm under Node; the decoder tuned with the encoder travels in its file; bad
//! sensor input is a clear error.

use ego4o::capture::{CaptureModel, Pipeline};
use ego4o::prior::VqVaeBundle;
use ego4o::weights::Precision;
use ego4o::optimise::OptimiseOptions;
use ego4o::sensors::{ImuWindow, Slot};
use wasm_bindgen_test::wasm_bindgen_test;

mod common;

use common::{ENCODER, PRIOR, reference};

fn worst_difference(a: &[f32], b: &[f32]) -> f32 {
    assert_eq!(a.len(), b.len());
    a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0f32, f32::max)
}

#[wasm_bindgen_test(unsupported = test)]
fn capture_matches_the_native_reference() {
    let (reference, window) = reference();
    let model = CaptureModel::from_bytes(ENCODER, PRIOR).unwrap();
    let capture = model.capture(&[window]).unwrap().remove(0);
    assert_eq!(capture.codes, reference.codes);
    let worst = worst_difference(&capture.joints.to_flat(), &reference.joints);
    assert!(worst <= 1e-4, "worst difference {worst}");
}

#[wasm_bindgen_test(unsupported = test)]
fn described_capture_matches_the_native_reference() {
    let (reference, window) = reference();
    let model = CaptureModel::from_bytes(ENCODER, PRIOR).unwrap();
    match (&reference.described, model.config.text_width) {
        (Some(described), Some(_)) => {
            let capture = model.capture_described(&[window], &[Some(&described.feature)]).unwrap().remove(0);
            assert_eq!(capture.codes, described.codes, "codes with \"{}\"", described.text);
            let worst = worst_difference(&capture.joints.to_flat(), &described.joints);
            assert!(worst <= 1e-4, "worst difference {worst}");
        }
        (None, None) => {}
        _ => panic!("the fixture's described capture and the shipped encoder disagree on reading text: regenerate the fixture"),
    }
}

#[wasm_bindgen_test(unsupported = test)]
fn refinement_matches_the_native_reference() {
    let (reference, window) = reference();
    let pipeline = Pipeline::from_bytes(ENCODER, PRIOR).unwrap();
    let options = OptimiseOptions { iterations: reference.refined_iterations, ..OptimiseOptions::default() };
    let captured = pipeline.capture_window(&window, Some(&options)).unwrap();
    let refined = captured.refinement.expect("optimisation was asked for");
    assert!(refined.energy_after < refined.energy_before);
    // Float sums round differently under wasm SIMD, and a line search can branch on the last
    // bit, so L-BFGS may take a slightly different path: the same energy to 1% and the same
    // motion to a centimetre (the capture itself agrees to 1e-4, above).
    let relative = (refined.energy_after - reference.refined_energy).abs() / reference.refined_energy.max(1e-9);
    assert!(relative <= 1e-2, "energy {} here, {} native", refined.energy_after, reference.refined_energy);
    let worst = worst_difference(&refined.joints.to_flat(), &reference.refined_joints);
    assert!(worst <= 1e-2, "worst difference {worst} m");
}

#[wasm_bindgen_test(unsupported = test)]
fn the_tuned_decoder_travels_in_the_encoder_file() {
    let (_, window) = reference();
    let joints = |model: &CaptureModel| model.capture(std::slice::from_ref(&window)).unwrap().remove(0).joints.to_flat();
    let shipped = CaptureModel::from_bytes(ENCODER, PRIOR).unwrap();
    assert!(shipped.has_tuned_decoder());
    let reloaded = CaptureModel::from_bytes(&shipped.encoder_bytes(Precision::Full).unwrap(), PRIOR).unwrap();
    assert_eq!(joints(&reloaded), joints(&shipped));
    // The same encoder with the prior's own decoder: other joints, and a file without a decoder.
    let frozen = CaptureModel::new(shipped.config.clone(), shipped.encoder.clone(), VqVaeBundle::from_bytes(PRIOR).unwrap(), None);
    let apart = worst_difference(&joints(&frozen), &joints(&shipped));
    assert!(apart > 1e-2, "the tuned decoder changed nothing ({apart} m)");
    let frozen_file = frozen.encoder_bytes(Precision::Full).unwrap();
    assert!(frozen_file.len() < ENCODER.len());
    let reloaded = CaptureModel::from_bytes(&frozen_file, PRIOR).unwrap();
    assert!(!reloaded.has_tuned_decoder());
    assert_eq!(joints(&reloaded), joints(&frozen));
}

#[wasm_bindgen_test(unsupported = test)]
fn bad_sensor_input_gets_a_clear_error() {
    let (_, window) = reference();
    let model = CaptureModel::from_bytes(ENCODER, PRIOR).unwrap();
    let message = |window: ImuWindow| model.capture(&[window]).unwrap_err().to_string();

    assert!(Slot::from_code("LK").unwrap_err().to_string().contains("unknown sensor slot 'LK'"));

    let mut none = window.clone();
    none.signals = Default::default();
    assert!(message(none).contains("no sensor slot"), "zero slots");

    let mut four = window.clone();
    let worn = window.signals[Slot::LeftWrist].clone();
    for slot in [Slot::RightWrist, Slot::Head] {
        four.signals[slot] = worn.clone();
    }
    assert!(message(four).contains("4 sensor slots"), "four slots");

    let mut nan = window.clone();
    nan.signals[Slot::LeftWrist].as_mut().unwrap().acceleration[10].y = f32::NAN;
    let text = message(nan);
    assert!(text.contains("slot LW") && text.contains("frame 10"), "{text}");

    let mut short = window.clone();
    short.frames = 40;
    for signal in short.signals.values_mut().flatten() {
        signal.acceleration.truncate(40);
        signal.orientation.truncate(40);
    }
    let text = message(short);
    assert!(text.contains("40 frames") && text.contains("takes 64"), "{text}");

    let flat = |slots: &str, acceleration: &[f32], orientation: &[f32]| {
        ImuWindow::from_flat(20.0, slots, acceleration, orientation).unwrap_err().to_string()
    };
    let (a, q) = (&reference().0.acceleration, &reference().0.orientation);
    assert!(flat("LW+RP", &a[..a.len() - 1], q).contains("need frames x 2 x 3"));
    assert!(flat("LW+LK", a, q).contains("unknown sensor slot 'LK'"));
    assert!(flat("LW+LW", a, q).contains("twice"));
    assert!(flat("LW+RP", a, &vec![0.0; q.len()]).contains("quaternion of length 0"));

    let mut ragged = window.clone();
    ragged.signals[Slot::RightHip].as_mut().unwrap().orientation.pop();
    assert!(message(ragged).contains("slot RP has 64 acceleration and 63 orientation"), "ragged");
}
