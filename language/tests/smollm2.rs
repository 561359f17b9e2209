//! SmolLM2-135M-Instruct through this crate's forward as a chat model (tests/parity.rs holds it
//! against candle-transformers' llama). Needs the GGUF that
//! scripts/setup unpacks (models/, or EGO4O_LANGUAGE_MODEL).

use std::ops::ControlFlow;
use std::path::PathBuf;
use std::sync::OnceLock;

use candle_core::{D, Device, Tensor, Var};
use ego4o_language::chat::{DEFAULT_SYSTEM, Segment, chat_prompt};
use ego4o_language::generate::{GenerationOptions, Stop, embed_prompt, generate, generate_from};
use ego4o_language::model::{Cache, LanguageModel, Precision};
use ego4o_language::tokenizer::ChatTokenizer;
use ego4o_language::Error;

fn model_path() -> PathBuf {
    std::env::var_os("EGO4O_LANGUAGE_MODEL").map(PathBuf::from).unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../models/SmolLM2-135M-Instruct.Q4_1.gguf"))
}

fn quantized() -> &'static (LanguageModel, ChatTokenizer) {
    static LOADED: OnceLock<(LanguageModel, ChatTokenizer)> = OnceLock::new();
    LOADED.get_or_init(|| {
        let path = model_path();
        let model = LanguageModel::load(&path, Precision::Quantized).unwrap_or_else(|e| panic!("{e} (scripts/fetch-language-model unpacks it)"));
        (model, ChatTokenizer::load(&path).unwrap())
    })
}

fn ask(question: &str) -> Vec<Segment> {
    chat_prompt(DEFAULT_SYSTEM, vec![Segment::Text(question.into())])
}

const OPTIONS: GenerationOptions = GenerationOptions::within(24);

#[test]
fn the_file_is_smollm2_135m() {
    let (model, tokenizer) = quantized();
    let config = model.config();
    assert_eq!((config.blocks, config.width, config.feed_forward, config.heads, config.kv_heads), (30, 576, 1536, 9, 3));
    assert_eq!(model.vocabulary_size(), 49152);
    assert_eq!(tokenizer.vocabulary_size(), 49152);
    assert_eq!((tokenizer.turn_start(), tokenizer.turn_end()), (1, 2));
}

#[test]
fn the_tokenizer_splits_digits_keeps_control_tokens_and_round_trips() {
    let (_, tokenizer) = quantized();
    assert_eq!(tokenizer.encode("<|im_start|>user").unwrap()[0], 1);
    // Digits are pieces of their own: "2024" is four tokens, whatever BPE would merge.
    let year = tokenizer.encode("2024").unwrap();
    assert_eq!(year.len(), 4, "{year:?}");
    for text in ["The person walks forward, then turns left by 90 degrees.", "  two spaces, a tab\tand a line\nend", "überraschend – ein Satz mit Umlauten 😀"] {
        let tokens = tokenizer.encode(text).unwrap();
        assert_eq!(tokenizer.decode(&tokens).unwrap(), text);
    }
    // No space is added before the text: " walks" and "walks" are different tokens.
    assert_ne!(tokenizer.encode("walks").unwrap(), tokenizer.encode(" walks").unwrap());
}

#[test]
fn an_instruction_gets_a_sensible_answer() {
    let (model, tokenizer) = quantized();
    let mut streamed = String::new();
    let answer = generate(model, tokenizer, &ask("Which planet is the largest in the solar system?"), OPTIONS, |piece| streamed.push_str(piece)).unwrap();
    assert!(answer.text.contains("Jupiter"), "{:?}", answer.text);
    assert_eq!(streamed, answer.text, "the streamed pieces make the answer");
    assert!(answer.tokens.len() <= OPTIONS.max_tokens);
    let done = generate(model, tokenizer, &ask("What is 2 + 2? Answer with the number only."), OPTIONS, |_| {}).unwrap();
    assert_eq!(done.stop, Stop::EndOfTurn, "{:?}", done.text);
    assert!(done.text.contains('4'), "{:?}", done.text);
    // A floor on the length keeps the same question going past where it closed.
    let floor = done.tokens.len() + 6;
    let held = generate(model, tokenizer, &ask("What is 2 + 2? Answer with the number only."), GenerationOptions { min_tokens: floor, ..GenerationOptions::within(floor) }, |_| {}).unwrap();
    assert_eq!((held.stop, held.tokens.len()), (Stop::TokenLimit, floor), "{:?}", held.text);
    // A reader that stops after two pieces stops the generation there.
    let mut pieces = 0;
    let left = generate_from(model, tokenizer, &ask("Write a long story about a dragon."), OPTIONS, Cache::default(), |_| {
        pieces += 1;
        if pieces == 2 { ControlFlow::Break(()) } else { ControlFlow::Continue(()) }
    })
    .unwrap();
    assert_eq!((left.stop, pieces), (Stop::Cancelled, 2), "{:?}", left.text);
    assert!(left.tokens.len() < OPTIONS.max_tokens);
    let short = generate(model, tokenizer, &ask("Write a long story about a dragon."), GenerationOptions::within(3), |_| {}).unwrap();
    assert_eq!((short.stop, short.tokens.len()), (Stop::TokenLimit, 3));
    let late = generate(model, tokenizer, &ask("Write a long story."), GenerationOptions { deadline: Some(std::time::Instant::now()), ..GenerationOptions::within(50) }, |_| {}).unwrap();
    assert_eq!((late.stop, late.tokens.len()), (Stop::Deadline, 0));
}

#[test]
fn embeddings_in_a_prompt_read_as_the_words_they_embed() {
    // What the motion prefix relies on: a run of embeddings is read like any other input.
    let (model, tokenizer) = quantized();
    let words = ask("Which planet is the largest in the solar system?");
    let embedded = chat_prompt(DEFAULT_SYSTEM, vec![Segment::Text("Which planet is the largest in the".into()), Segment::Embeddings(model.embed(&tokenizer.encode(" solar system").unwrap()).unwrap()), Segment::Text("?".into())]);
    let a = generate(model, tokenizer, &words, OPTIONS, |_| {}).unwrap();
    let b = generate(model, tokenizer, &embedded, OPTIONS, |_| {}).unwrap();
    assert_eq!(a.tokens, b.tokens);
}

#[test]
fn gradients_reach_the_input_embeddings_through_float32_weights() {
    let path = model_path();
    let model = LanguageModel::load(&path, Precision::Float32).unwrap();
    let tokenizer = &quantized().1;
    let prompt = embed_prompt(&model, tokenizer, &ask("Say yes.")).unwrap();
    // A prefix of four learnable embeddings before the prompt, as the motion tokens will be.
    let prefix = Var::from_tensor(&model.embed(&tokenizer.encode(" walking forward").unwrap()).unwrap().unsqueeze(0).unwrap()).unwrap();
    let input = Tensor::cat(&[prefix.as_tensor(), &prompt], 1).unwrap();
    let hidden = model.hidden(&input, &mut Cache::default()).unwrap();
    let last = hidden.narrow(1, hidden.dim(1).unwrap() - 1, 1).unwrap();
    let logits = model.logits(&last).unwrap().flatten_all().unwrap();
    // The quantized and the expanded weights agree on the next token.
    let quantized_prompt = Tensor::cat(&[prefix.as_tensor(), &embed_prompt(&quantized().0, tokenizer, &ask("Say yes.")).unwrap()], 1).unwrap();
    let q_hidden = quantized().0.hidden(&quantized_prompt, &mut Cache::default()).unwrap();
    let q_logits = quantized().0.logits(&q_hidden.narrow(1, q_hidden.dim(1).unwrap() - 1, 1).unwrap()).unwrap().flatten_all().unwrap();
    assert_eq!(logits.argmax(D::Minus1).unwrap().to_scalar::<u32>().unwrap(), q_logits.argmax(D::Minus1).unwrap().to_scalar::<u32>().unwrap());
    let target = tokenizer.encode("Yes").unwrap()[0];
    let loss = logits.narrow(0, target as usize, 1).unwrap().neg().unwrap().sum_all().unwrap();
    let gradients = loss.backward().unwrap();
    let gradient = gradients.get(prefix.as_tensor()).expect("the prefix has a gradient");
    let values = gradient.flatten_all().unwrap().to_vec1::<f32>().unwrap();
    assert!(values.iter().all(|v| v.is_finite()) && values.iter().any(|v| v.abs() > 1e-6), "the gradient is zero or not finite");
}

#[test]
fn bad_files_and_inputs_get_typed_errors() {
    let scratch = std::env::temp_dir().join(format!("ego4o-language-{}", std::process::id()));
    std::fs::create_dir_all(&scratch).unwrap();
    let text = scratch.join("not.gguf");
    std::fs::write(&text, b"this is not a model").unwrap();
    assert!(matches!(LanguageModel::load(&text, Precision::Quantized), Err(Error::Format { .. })));
    // The real file cut after its header: the tensors are missing.
    let bytes = std::fs::read(model_path()).unwrap();
    let truncated = scratch.join("truncated.gguf");
    std::fs::write(&truncated, &bytes[..bytes.len() / 2]).unwrap();
    let message = LanguageModel::load(&truncated, Precision::Quantized).unwrap_err().to_string();
    assert!(message.contains("truncated.gguf"), "{message}");
    assert!(matches!(LanguageModel::load(&scratch.join("absent.gguf"), Precision::Quantized), Err(Error::Io { .. })));
    std::fs::remove_dir_all(&scratch).unwrap();
    let (model, tokenizer) = quantized();
    let narrow = Tensor::zeros((2, 100), candle_core::DType::F32, &Device::Cpu).unwrap();
    let prompt = chat_prompt(DEFAULT_SYSTEM, vec![Segment::Embeddings(narrow)]);
    assert!(matches!(generate(model, tokenizer, &prompt, OPTIONS, |_| {}), Err(Error::EmbeddingWidth { got: 100, expected: 576 })));
    let long = Tensor::zeros((1, 9000, 576), candle_core::DType::F32, &Device::Cpu).unwrap();
    assert!(matches!(model.hidden(&long, &mut Cache::default()), Err(Error::PromptTooLong { tokens: 9000, limit: 8192 })));
}

#[test]
fn adapters_start_where_the_model_was_learn_and_travel_in_a_weights_file() {
    use ego4o_language::adapter::AdapterConfig;
    let path = model_path();
    let tokenizer = &quantized().1;
    let mut model = LanguageModel::load(&path, Precision::Float32).unwrap();
    let last_logits = |model: &LanguageModel| -> Tensor {
        let prompt = embed_prompt(model, tokenizer, &ask("Say yes.")).unwrap();
        let hidden = model.hidden(&prompt, &mut Cache::default()).unwrap();
        model.logits(&hidden.narrow(1, hidden.dim(1).unwrap() - 1, 1).unwrap()).unwrap().flatten_all().unwrap()
    };
    let plain = last_logits(&model).to_vec1::<f32>().unwrap();
    model.adapt(AdapterConfig { rank: 4, alpha: 8.0 }, 3).unwrap();
    assert_eq!(last_logits(&model).to_vec1::<f32>().unwrap(), plain, "fresh adapters change nothing");
    let vars = model.adapter_vars();
    assert_eq!(vars.len(), 30 * 2 * 2);
    // One step against "Yes" reaches the adapters and moves the answer towards it.
    let target = tokenizer.encode("Yes").unwrap()[0] as usize;
    let loss = last_logits(&model).narrow(0, target, 1).unwrap().neg().unwrap().sum_all().unwrap();
    let gradients = loss.backward().unwrap();
    for var in &vars {
        let step = gradients.get(var.as_tensor()).expect("every adapter has a gradient");
        var.set(&(var.as_tensor() - (step * 1e-2).unwrap()).unwrap()).unwrap();
    }
    let tuned = last_logits(&model);
    assert!(tuned.to_vec1::<f32>().unwrap()[target] > plain[target], "the step raised the target's logit");
    // Read without them, the tuned model is the file's again.
    let prompt = embed_prompt(&model, tokenizer, &ask("Say yes.")).unwrap();
    let hidden = model.hidden(&prompt, &mut Cache::without_adapters()).unwrap();
    let unadapted = model.logits(&hidden.narrow(1, hidden.dim(1).unwrap() - 1, 1).unwrap()).unwrap().flatten_all().unwrap();
    assert_eq!(unadapted.to_vec1::<f32>().unwrap(), plain);
    // The quantized model given the same adapters picks the same next token.
    let named: std::collections::HashMap<String, Tensor> = model.adapter_tensors().unwrap().into_iter().collect();
    let mut quantized_model = LanguageModel::load(&path, Precision::Quantized).unwrap();
    assert!(quantized_model.load_adapters(&named).unwrap());
    let argmax = |t: &Tensor| t.argmax(D::Minus1).unwrap().to_scalar::<u32>().unwrap();
    assert_eq!(argmax(&last_logits(&quantized_model)), argmax(&tuned));
    // A file without adapters loads none; one whose adapters do not fit is refused.
    assert!(!quantized_model.load_adapters(&std::collections::HashMap::new()).unwrap());
    let mut wrong = named.clone();
    wrong.insert("blk.3.attn_v.lora_up".into(), Tensor::zeros((7, 4), candle_core::DType::F32, &Device::Cpu).unwrap());
    assert!(matches!(quantized_model.load_adapters(&wrong), Err(Error::Adapter(_))));
}
