//! The encoder's text token: an encoder whose config has a `text_width` projects a window's
//! description feature into it where one is given and keeps the "missing" token where none is;
//! its weight file keeps the projection; an encoder without one refuses descriptions, and bad
//! features are errors. The projection here is freshly initialised: this checks the plumbing,
//! not what a description teaches. Natively and in wasm under Node.

use burn::prelude::*;
use ego4o::capture::CaptureModel;
use ego4o::encoder::{Modality, ModalityFeatures, PART_ROWS};
use ego4o::weights::Precision;
use wasm_bindgen_test::wasm_bindgen_test;

mod common;

use common::{PRIOR, fresh_model, reference, stand_in_feature};

const WIDTH: usize = 384;

fn reading_text() -> CaptureModel {
    fresh_model(Some(WIDTH), None)
}

fn feature(seed: usize) -> Vec<f32> {
    stand_in_feature(seed)
}

fn largest_difference(a: &[f32], b: &[f32]) -> f32 {
    a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f32::max)
}

#[wasm_bindgen_test(unsupported = test)]
fn a_description_reaches_the_text_token_and_its_absence_changes_nothing() {
    let model = reading_text();
    let (_, window) = reference();
    let windows = [window.clone(), window];
    let plain = model.capture(&windows).unwrap();
    let (first, second) = (feature(1), feature(2));
    let described = model.capture_described(&windows, &[Some(&first), None]).unwrap();
    // No description: exactly the capture without text.
    assert!(largest_difference(&described[1].latent, &plain[1].latent) < 1e-6);

    // A description: other code logits, and another description others again.
    let config = &model.config;
    let device = Device::flex();
    let imu = || Tensor::<4>::zeros([1, PART_ROWS, config.tokens, config.token_inputs()], &device);
    let present = || Tensor::<2>::ones([1, PART_ROWS], &device);
    let text = |feature: &[f32]| ModalityFeatures::new(&[Some(feature)], WIDTH, &device);
    let logits = |text: Option<ModalityFeatures>| -> Vec<f32> { model.encoder.forward(imu(), present(), text, None).into_iter().flat_map(|l| l.into_data().try_to_vec::<f32>().unwrap()).collect() };
    let (none, with_first, with_second) = (logits(None), logits(Some(text(&first))), logits(Some(text(&second))));
    assert!(largest_difference(&none, &with_first) > 1e-3, "a description moves the logits");
    assert!(largest_difference(&with_first, &with_second) > 1e-3, "another description, other logits");

    // The weight file keeps the projection.
    let reloaded = CaptureModel::from_bytes(&model.encoder_bytes(Precision::Full).unwrap(), PRIOR).unwrap();
    let again = reloaded.capture_described(&windows, &[Some(&first), None]).unwrap();
    assert!(largest_difference(&again[0].latent, &described[0].latent) < 1e-5);
}

#[wasm_bindgen_test(unsupported = test)]
fn descriptions_an_encoder_cannot_read_are_refused() {
    let (_, window) = reference();
    let windows = [window];
    let not_reading = fresh_model(None, None);
    let message = not_reading.capture_described(&windows, &[Some(&feature(1))]).unwrap_err().to_string();
    assert!(message.contains("reads no text"), "{message}");

    let model = reading_text();
    let short = vec![0.1; WIDTH - 1];
    assert!(model.capture_described(&windows, &[Some(&short)]).unwrap_err().to_string().contains("384"));
    let mut broken = feature(1);
    broken[3] = f32::NAN;
    assert!(model.capture_described(&windows, &[Some(&broken)]).unwrap_err().to_string().contains("not finite"));
    assert!(model.capture_described(&windows, &[None, None]).unwrap_err().to_string().contains("2 descriptions for 1 windows"));
}

#[wasm_bindgen_test(unsupported = test)]
fn an_encoder_extended_to_read_text_starts_exactly_where_it_was() {
    let trained_without_text = fresh_model(None, None);
    let (_, window) = reference();
    let windows = [window];
    let before = trained_without_text.capture(&windows).unwrap();
    let extended = trained_without_text.reading(Modality::Text, WIDTH).unwrap();
    let described = extended.capture_described(&windows, &[Some(&feature(3))]).unwrap();
    assert!(largest_difference(&described[0].latent, &before[0].latent) < 1e-5, "a fresh text projection gives the missing token");
}
