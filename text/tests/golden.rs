//! MiniLM in burn against an independent numpy forward of the same file
//! (`scripts/minilm-golden.py`, float64), to 1e-4.

use std::path::{Path, PathBuf};

use ego4o_text::{DEFAULT_MODEL_DIR, Error, FEATURE_WIDTH, TextEncoder};
use serde::Deserialize;

#[derive(Deserialize)]
struct Golden {
    cases: Vec<Case>,
}

#[derive(Deserialize)]
struct Case {
    text: String,
    ids: Vec<u32>,
    sentence_feature: Vec<f32>,
    token_features: Option<Vec<Vec<f32>>>,
}

fn model_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..").join(DEFAULT_MODEL_DIR)
}

fn golden() -> Golden {
    serde_json::from_str(include_str!("golden.json")).unwrap()
}

fn largest_difference(a: &[f32], b: &[f32]) -> f32 {
    assert_eq!(a.len(), b.len());
    a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f32::max)
}

#[test]
fn sentence_and_token_features_match_the_reference() {
    let encoder = TextEncoder::load(&model_dir()).unwrap();
    let golden = golden();
    let texts: Vec<&str> = golden.cases.iter().map(|case| case.text.as_str()).collect();
    // One padded batch of texts of 5 to 14 tokens: padding must not change any text's feature.
    let features = encoder.sentence_features(&texts).unwrap();
    for (case, feature) in golden.cases.iter().zip(&features) {
        assert_eq!(feature.len(), FEATURE_WIDTH);
        let difference = largest_difference(feature, &case.sentence_feature);
        assert!(difference < 1e-4, "{:?}: sentence feature off by {difference}", case.text);
        if let Some(reference) = &case.token_features {
            let tokens = encoder.token_features(&case.text).unwrap();
            assert_eq!(tokens.len(), case.ids.len() - 2, "one feature per word piece, without [CLS] and [SEP]");
            for (token, expected) in tokens.iter().zip(reference) {
                let difference = largest_difference(token, expected);
                assert!(difference < 1e-4, "{:?}: token feature off by {difference}", case.text);
            }
        }
    }
}

#[test]
fn similar_descriptions_are_closer_than_different_ones() {
    let encoder = TextEncoder::load(&model_dir()).unwrap();
    let features = encoder.sentence_features(&["a person walks forward", "someone is walking ahead", "a person waves the left hand"]).unwrap();
    let cosine = |a: &[f32], b: &[f32]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f32>();
    assert!(cosine(&features[0], &features[1]) > cosine(&features[0], &features[2]) + 0.1);
}

#[test]
fn empty_text_and_broken_files_are_refused_by_name() {
    let encoder = TextEncoder::load(&model_dir()).unwrap();
    assert!(matches!(encoder.sentence_features(&["  "]), Err(Error::EmptyText)));
    assert!(matches!(encoder.token_features("\u{0}"), Err(Error::EmptyText)));
    assert!(encoder.sentence_features(&[]).unwrap().is_empty());

    let scratch = std::env::temp_dir().join(format!("ego4o-text-{}", std::process::id()));
    std::fs::create_dir_all(&scratch).unwrap();
    for name in ["config.json", "tokenizer.json"] {
        std::fs::copy(model_dir().join(name), scratch.join(name)).unwrap();
    }
    let weights = std::fs::read(model_dir().join("model.safetensors")).unwrap();
    std::fs::write(scratch.join("model.safetensors"), &weights[..weights.len() / 2]).unwrap();
    let message = TextEncoder::load(&scratch).unwrap_err().to_string();
    assert!(message.contains("model.safetensors"), "{message}");
    std::fs::remove_file(scratch.join("model.safetensors")).unwrap();
    let message = TextEncoder::load(&scratch).unwrap_err().to_string();
    assert!(message.contains("model.safetensors"), "{message}");
    std::fs::remove_dir_all(&scratch).unwrap();
}
