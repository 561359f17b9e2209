//! The shipped part-aware decoder gives the reference joints (written by the native
//! `eval decode-reference`) to 1e-4, natively and in wasm under Node.

use ego4o::capture::CaptureModel;
use ego4o::prior::VqVaeBundle;
use wasm_bindgen_test::wasm_bindgen_test;

mod common;

const REFERENCE: &str = include_str!("fixtures/vqvae-decode-reference.json");

#[derive(serde::Deserialize)]
struct Reference {
    codes: Vec<u32>,
    tokens: usize,
    joints: Vec<f32>,
}

#[wasm_bindgen_test(unsupported = test)]
fn decoding_fixed_codes_matches_the_native_reference() {
    common::check_fixture_weights();
    let reference: Reference = serde_json::from_str(REFERENCE).unwrap();
    let bundle = VqVaeBundle::from_bytes(common::PRIOR).unwrap();
    let joints = bundle.decode_joints(&reference.codes, reference.tokens).unwrap().to_flat();
    assert_eq!(joints.len(), reference.joints.len());
    let worst = joints.iter().zip(&reference.joints).map(|(a, b)| (a - b).abs()).fold(0.0f32, f32::max);
    assert!(worst <= 1e-4, "worst difference {worst}");
}

#[wasm_bindgen_test(unsupported = test)]
fn bad_codes_and_weights_are_errors_not_panics() {
    let bundle = VqVaeBundle::from_bytes(common::PRIOR).unwrap();
    let size = bundle.model.codebooks[0].size() as u32;
    assert!(bundle.decode_joints(&[0; 6 * 16 - 1], 16).is_err());
    assert!(bundle.decode_joints(&vec![size; 6 * 16], 16).is_err());
    assert!(bundle.decode_joints(&[], 0).is_err());
    // Found by fuzzing: 2^31 tokens wrapped `books * tokens` in 32-bit wasm and panicked, and
    // 200,000 tokens held the page for over 10 s.
    let message = bundle.decode_joints(&[], 1 << 31).unwrap_err().to_string();
    assert!(message.contains("one decode takes 1 to 1024"), "{message}");
    assert!(bundle.decode_joints(&vec![0; 6 * 200_000], 200_000).is_err());
    assert!(VqVaeBundle::from_bytes(&common::PRIOR[..common::PRIOR.len() / 2]).is_err());
    assert!(VqVaeBundle::from_bytes(b"not weights").is_err());
}

/// A weight file with one field of its JSON header's config replaced by `value`.
fn with_config_field(file: &[u8], field: &str, value: serde_json::Value) -> Vec<u8> {
    let length = u32::from_le_bytes(file[8..12].try_into().unwrap()) as usize;
    let mut header: serde_json::Value = serde_json::from_slice(&file[12..12 + length]).unwrap();
    header["config"][field] = value;
    let header = serde_json::to_vec(&header).unwrap();
    let mut out = file[..8].to_vec();
    out.extend((header.len() as u32).to_le_bytes());
    out.extend(header);
    out.extend(&file[12 + length..]);
    out
}

#[wasm_bindgen_test(unsupported = test)]
fn a_weight_header_out_of_range_is_refused_before_any_module_is_built() {
    // Found by fuzzing: these panicked in burn's asserts or ran out of memory (poisoning a wasm
    // instance for every later model).
    for (field, value) in [("heads", 0.into()), ("heads", 3.into()), ("heads", 256.into()), ("dropout", 2.0.into())] {
        let encoder = with_config_field(common::ENCODER, field, value);
        let message = CaptureModel::from_bytes(&encoder, common::PRIOR).unwrap_err().to_string();
        assert!(message.contains(field), "{field}: {message}");
    }
    for (field, value) in [("dilation_growth", 0u64), ("decoder_width", 4_294_967_295)] {
        let prior = with_config_field(common::PRIOR, field, value.into());
        let message = VqVaeBundle::from_bytes(&prior).unwrap_err().to_string();
        assert!(message.contains(field), "{field}: {message}");
    }
    // Found by fuzzing: a flipped bit in the record loaded silently. Files carry its checksum.
    let mut damaged = VqVaeBundle::from_bytes(common::PRIOR).unwrap().to_bytes().unwrap();
    let at = damaged.len() - 1000;
    damaged[at] ^= 4;
    let message = VqVaeBundle::from_bytes(&damaged).unwrap_err().to_string();
    assert!(message.contains("the file is damaged"), "{message}");
    // The instance still works after the refusals.
    assert!(CaptureModel::from_bytes(common::ENCODER, common::PRIOR).is_ok());
}
