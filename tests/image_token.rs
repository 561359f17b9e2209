//! The encoder's image token: an encoder whose config has an `image_width` projects a window's
//! camera-frame feature into it where one is given and keeps the "missing" token where none is,
//! beside the text token and independent of it; its weight file keeps the projection; an encoder
//! without one refuses frames, and bad features are errors. The projections here are freshly
//! initialised: this checks the plumbing, not what a frame teaches. Natively and in wasm under
//! Node.

use burn::prelude::*;
use ego4o::capture::{CaptureModel, WindowContext};
use ego4o::encoder::{Modality, ModalityFeatures, PART_ROWS};
use ego4o::weights::Precision;
use wasm_bindgen_test::wasm_bindgen_test;

mod common;

use common::{PRIOR, fresh_model, reference, stand_in_frame, stand_in_of_width};

const TEXT_WIDTH: usize = 384;
const IMAGE_WIDTH: usize = 5120;

fn largest_difference(a: &[f32], b: &[f32]) -> f32 {
    a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f32::max)
}

fn reading_both() -> CaptureModel {
    fresh_model(Some(TEXT_WIDTH), Some(IMAGE_WIDTH))
}

#[wasm_bindgen_test(unsupported = test)]
fn a_frame_reaches_the_image_token_apart_from_the_description() {
    let model = reading_both();
    let (_, window) = reference();
    let windows = [window.clone(), window.clone(), window.clone(), window];
    let (frame, text) = (stand_in_frame(IMAGE_WIDTH, 1), stand_in_of_width(TEXT_WIDTH, 2));
    let contexts = [
        WindowContext::default(),
        WindowContext { image: Some(&frame), text: None },
        WindowContext { image: None, text: Some(&text) },
        WindowContext { image: Some(&frame), text: Some(&text) },
    ];
    let captured = model.capture_in_context(&windows, &contexts).unwrap();
    let plain = model.capture(&windows[..1]).unwrap().remove(0);
    assert!(largest_difference(&captured[0].latent, &plain.latent) < 1e-6, "nothing given: the plain capture");
    // Each modality moves the code logits, and the two move them differently.
    let config = &model.config;
    let device = Device::flex();
    let imu = || Tensor::<4>::zeros([1, PART_ROWS, config.tokens, config.token_inputs()], &device);
    let present = || Tensor::<2>::ones([1, PART_ROWS], &device);
    let given = |feature: &[f32]| Some(ModalityFeatures::new(&[Some(feature)], feature.len(), &device));
    let logits = |text: Option<ModalityFeatures>, image: Option<ModalityFeatures>| -> Vec<f32> {
        model.encoder.forward(imu(), present(), text, image).into_iter().flat_map(|l| l.into_data().try_to_vec::<f32>().unwrap()).collect()
    };
    let each = [logits(None, None), logits(None, given(&frame)), logits(given(&text), None), logits(given(&text), given(&frame))];
    for (i, j) in [(0, 1), (0, 2), (1, 2), (1, 3), (2, 3)] {
        assert!(largest_difference(&each[i], &each[j]) > 1e-3, "contexts {i} and {j} give other logits");
    }
    // Only text given: the capture described as before.
    let described = model.capture_described(&windows[..1], &[Some(&text)]).unwrap().remove(0);
    assert!(largest_difference(&described.latent, &captured[2].latent) < 1e-6);

    let reloaded = CaptureModel::from_bytes(&model.encoder_bytes(Precision::Full).unwrap(), PRIOR).unwrap();
    let reloaded_logits: Vec<f32> = reloaded.encoder.forward(imu(), present(), given(&text), given(&frame)).into_iter().flat_map(|l| l.into_data().try_to_vec::<f32>().unwrap()).collect();
    assert!(largest_difference(&reloaded_logits, &each[3]) < 1e-5, "the weight file keeps the projection");
}

#[wasm_bindgen_test(unsupported = test)]
fn frames_an_encoder_cannot_read_are_refused() {
    let (_, window) = reference();
    let windows = [window];
    let frame = stand_in_frame(IMAGE_WIDTH, 1);
    let not_reading = fresh_model(Some(TEXT_WIDTH), None);
    let message = not_reading.capture_in_context(&windows, &[WindowContext { image: Some(&frame), text: None }]).unwrap_err().to_string();
    assert!(message.contains("reads no images"), "{message}");

    let model = reading_both();
    let short = vec![0.1; IMAGE_WIDTH - 1];
    let message = model.capture_in_context(&windows, &[WindowContext { image: Some(&short), text: None }]).unwrap_err().to_string();
    assert!(message.contains("5120"), "{message}");
    let mut broken = frame.clone();
    broken[7] = f32::INFINITY;
    let message = model.capture_in_context(&windows, &[WindowContext { image: Some(&broken), text: None }]).unwrap_err().to_string();
    assert!(message.contains("not finite"), "{message}");
    assert!(model.capture_in_context(&windows, &[]).is_err(), "one context per window");
}

/// The image features are standardised by the statistics the encoder keeps: a frame equal to the
/// kept mean reads as a frame of zeros read without statistics; the weight file keeps them; and
/// statistics of another width, non-finite ones, or for an encoder that reads no images are
/// refused.
#[wasm_bindgen_test(unsupported = test)]
fn image_features_are_standardised_by_the_kept_statistics() {
    let (_, window) = reference();
    let windows = [window];
    let frame = stand_in_frame(IMAGE_WIDTH, 5);
    let zeros = vec![0.0; IMAGE_WIDTH];
    let spread: Vec<f32> = (0..IMAGE_WIDTH).map(|i| 0.5 + (i % 5) as f32).collect();
    let raw = reading_both();
    let seeing = |model: &CaptureModel, image: &[f32]| model.capture_in_context(&windows, &[WindowContext { image: Some(image), text: None }]).unwrap().remove(0).latent;
    let zeros_raw = seeing(&raw, &zeros);
    let frame_raw = seeing(&raw, &frame);
    let standardised = reading_both().standardising_images(&frame, &spread).unwrap();
    assert!(largest_difference(&seeing(&standardised, &frame), &zeros_raw) < 1e-5, "the mean reads as zero");
    assert!(largest_difference(&frame_raw, &zeros_raw) > 1e-4);
    let unit_spread = reading_both().standardising_images(&frame, &vec![1.0; IMAGE_WIDTH]).unwrap();
    assert!(largest_difference(&seeing(&standardised, &zeros), &seeing(&unit_spread, &zeros)) > 1e-4, "the spread scales what a frame says");
    let reloaded = CaptureModel::from_bytes(&standardised.encoder_bytes(Precision::Full).unwrap(), PRIOR).unwrap();
    assert!(largest_difference(&seeing(&reloaded, &frame), &zeros_raw) < 1e-5, "the weight file keeps the statistics");

    let refused = |model: CaptureModel, mean: &[f32], std: &[f32]| model.standardising_images(mean, std).unwrap_err().to_string();
    assert!(refused(reading_both(), &frame[1..], &spread).contains("5119"));
    let mut broken = spread.clone();
    broken[3] = f32::NAN;
    assert!(refused(reading_both(), &frame, &broken).contains("non-finite"));
    assert!(refused(fresh_model(Some(TEXT_WIDTH), None), &frame, &spread).contains("reads no images"));
}

#[wasm_bindgen_test(unsupported = test)]
fn an_encoder_extended_to_read_images_starts_exactly_where_it_was() {
    let trained_without_images = fresh_model(Some(TEXT_WIDTH), None);
    let (_, window) = reference();
    let windows = [window];
    let text = stand_in_of_width(TEXT_WIDTH, 4);
    let before = trained_without_images.capture_described(&windows, &[Some(&text)]).unwrap();
    let extended = trained_without_images.reading(Modality::Image, IMAGE_WIDTH).unwrap();
    let frame = stand_in_frame(IMAGE_WIDTH, 3);
    let after = extended.capture_in_context(&windows, &[WindowContext { image: Some(&frame), text: Some(&text) }]).unwrap();
    assert!(largest_difference(&after[0].latent, &before[0].latent) < 1e-5, "a fresh image projection gives the missing token");
    assert!(extended.reading(Modality::Image, IMAGE_WIDTH).is_err(), "extended once");
}
