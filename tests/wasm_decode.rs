//! The shipped part-aware decoder gives the reference joints (written by the native
//! `eval decode-reference`) to 1e-4, natively and in wasm under Node.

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
    assert!(VqVaeBundle::from_bytes(&common::PRIOR[..common::PRIOR.len() / 2]).is_err());
    assert!(VqVaeBundle::from_bytes(b"not weights").is_err());
}
