//! The offline text table shipped in `weights/text-static.bin` gives the native features of the
//! fixture's sentences (written by `eval static-text`), natively and in wasm under Node; bad text
//! and damaged files are clear errors; its feature reaches the capture like MiniLM's.

use ego4o::capture::CaptureModel;
use ego4o::text::StaticTextEncoder;
use wasm_bindgen_test::wasm_bindgen_test;

mod common;

use common::{ENCODER, PRIOR, reference};

const TABLE: &[u8] = include_bytes!("../weights/text-static.bin");
const FIXTURE: &str = include_str!("fixtures/static-text-reference.json");

#[derive(serde::Deserialize)]
struct StaticTextReference {
    texts: Vec<String>,
    features: Vec<Vec<f32>>,
    known: Vec<usize>,
}

#[wasm_bindgen_test(unsupported = test)]
fn the_table_gives_the_native_features() {
    let table = StaticTextEncoder::from_bytes(TABLE).unwrap();
    let reference: StaticTextReference = serde_json::from_str(FIXTURE).unwrap();
    for ((text, expected), known) in reference.texts.iter().zip(&reference.features).zip(&reference.known) {
        let feature = table.feature(text).unwrap();
        assert_eq!(feature.known, *known, "{text:?}");
        let worst = feature.feature.iter().zip(expected).map(|(a, b)| (a - b).abs()).fold(0.0f32, f32::max);
        assert!(worst <= 1e-5, "{text:?}: worst difference {worst}");
        let norm = feature.feature.iter().map(|v| v * v).sum::<f32>().sqrt();
        assert!((norm - 1.0).abs() < 1e-4, "{text:?}: norm {norm}");
    }
}

#[wasm_bindgen_test(unsupported = test)]
fn bad_text_and_damaged_tables_are_errors() {
    let table = StaticTextEncoder::from_bytes(TABLE).unwrap();
    for text in ["", " \t\n", "\u{0}\u{1}", &"a person walks ".repeat(400), "zzzqqqxxyy"] {
        assert!(table.feature(text).is_err(), "{:?} was accepted", &text[..text.len().min(40)]);
    }
    for cut in [0, 7, 12, 100, TABLE.len() / 2, TABLE.len() - 1] {
        assert!(StaticTextEncoder::from_bytes(&TABLE[..cut]).is_err(), "a table cut at {cut} bytes was accepted");
    }
    let mut flipped = TABLE.to_vec();
    let last = flipped.len() - 1;
    flipped[last] ^= 0x40;
    assert!(StaticTextEncoder::from_bytes(&flipped).is_err());
}

#[wasm_bindgen_test(unsupported = test)]
fn the_tables_feature_of_the_reference_description_reaches_the_capture() {
    let (reference, window) = reference();
    let model = CaptureModel::from_bytes(ENCODER, PRIOR).unwrap();
    let (Some(described), Some(_)) = (&reference.described, model.config.text_width) else {
        panic!("the shipped encoder reads text; the fixture should hold a described capture");
    };
    let feature = StaticTextEncoder::from_bytes(TABLE).unwrap().feature(&described.text).unwrap().feature;
    let with_table = model.capture_described(std::slice::from_ref(&window), &[Some(&feature)]).unwrap().remove(0);
    let without = model.capture(std::slice::from_ref(&window)).unwrap().remove(0);
    let moved = with_table.joints.to_flat().iter().zip(without.joints.to_flat()).map(|(a, b)| (a - b).abs()).fold(0.0f32, f32::max);
    assert!(moved > 0.0 && moved.is_finite(), "the description changed nothing");
}
