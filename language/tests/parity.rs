//! This crate's llama forward against candle-transformers' `quantized_llama` (an independent
//! implementation) over the same GGUF file. Alone in its binary: it sets candle's
//! `CANDLE_DEQUANTIZE_ALL` before any thread reads it.

use std::path::PathBuf;

use candle_core::quantized::gguf_file::Content;
use candle_core::{D, Device, Tensor};
use candle_transformers::models::quantized_llama::ModelWeights;
use ego4o_language::model::{Cache, LanguageModel, Precision};
use ego4o_language::tokenizer::ChatTokenizer;

fn model_path() -> PathBuf {
    std::env::var_os("EGO4O_LANGUAGE_MODEL").map(PathBuf::from).unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../models/SmolLM2-135M-Instruct.Q4_1.gguf"))
}

fn reference() -> ModelWeights {
    let mut file = std::fs::File::open(model_path()).unwrap();
    let content = Content::read(&mut file).unwrap();
    ModelWeights::from_gguf(content, &mut file, &Device::Cpu).unwrap()
}

fn reference_logits(model: &mut ModelWeights, tokens: &[u32], first: usize) -> Vec<f32> {
    let input = Tensor::new(tokens, &Device::Cpu).unwrap().unsqueeze(0).unwrap();
    model.forward(&input, first).unwrap().flatten_all().unwrap().to_vec1().unwrap()
}

fn last_logits(model: &LanguageModel, tokens: &[u32], cache: &mut Cache) -> Vec<f32> {
    let hidden = model.hidden(&model.embed(tokens).unwrap().unsqueeze(0).unwrap(), cache).unwrap();
    model.logits(&hidden.narrow(1, tokens.len() - 1, 1).unwrap()).unwrap().flatten_all().unwrap().to_vec1().unwrap()
}

fn worst_difference(a: &[f32], b: &[f32]) -> f32 {
    assert_eq!(a.len(), b.len());
    a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f32::max)
}

fn argmax(logits: &[f32]) -> usize {
    Tensor::new(logits, &Device::Cpu).unwrap().argmax(D::Minus1).unwrap().to_scalar::<u32>().unwrap() as usize
}

#[test]
fn the_forward_matches_candle_transformers_llama() {
    let path = model_path();
    let tokenizer = ChatTokenizer::load(&path).unwrap();
    let tokens = tokenizer.encode("<|im_start|>user\nDescribe how a person walks.<|im_end|>\n<|im_start|>assistant\n").unwrap();
    let next = tokenizer.encode("A").unwrap();

    // Quantized, as both ship: the activations are quantized to 8 bits inside each product, so
    // operations ordered differently round differently; the two agree on the answer and to a
    // few percent of the logits' range. On a thread of its own: candle reads
    // CANDLE_DEQUANTIZE_ALL once per thread.
    let quantized_tokens = tokens.clone();
    let expected = std::thread::spawn(move || reference_logits(&mut reference(), &quantized_tokens, 0)).join().unwrap();
    let ours = last_logits(&LanguageModel::load(&path, Precision::Quantized).unwrap(), &tokens, &mut Cache::default());
    let range = expected.iter().fold(0.0f32, |m, v| m.max(v.abs()));
    assert!(worst_difference(&ours, &expected) < 0.05 * range, "quantized logits differ by {} of {range}", worst_difference(&ours, &expected));
    assert_eq!(argmax(&ours), argmax(&expected));

    // With every weight expanded to f32 the two must agree to rounding, through the caches too.
    // SAFETY: the one test of this binary, and its other thread has ended.
    unsafe { std::env::set_var("CANDLE_DEQUANTIZE_ALL", "1") };
    let mut reference = reference();
    let model = LanguageModel::load(&path, Precision::Float32).unwrap();
    let mut cache = Cache::default();
    let (expected, ours) = (reference_logits(&mut reference, &tokens, 0), last_logits(&model, &tokens, &mut cache));
    assert!(worst_difference(&ours, &expected) < 1e-3, "f32 logits differ by {}", worst_difference(&ours, &expected));
    let (expected, ours) = (reference_logits(&mut reference, &next, tokens.len()), last_logits(&model, &next, &mut cache));
    assert!(worst_difference(&ours, &expected) < 1e-3, "after the cache, f32 logits differ by {}", worst_difference(&ours, &expected));
    assert_eq!(cache.positions(), tokens.len() + next.len());
}
