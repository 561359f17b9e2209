//! The paper's motion understanding training. Stage 1 ("motion pre-training"): the motion
//! embedding E_M alone learns to make SmolLM2 say a window's description from the window's motion
//! codes; the language model stays frozen. Stage 2 (`adapters`): LoRA adapters on the language
//! model's query and value projections learn beside E_M, from stage 1's weights. Adam, the
//! answer's teacher-forced cross-entropy; the checkpoint kept, the start's own included, is the
//! one with the lowest validation loss (held-out phrasings of validation windows) or, with
//! [`DescribeSelection::Content`], the one whose validation descriptions name the most contents.

use std::path::{Path, PathBuf};
use std::time::Instant;

use candle_nn::{AdamW, Optimizer, ParamsAdamW};
use ego4o::understanding::{Phrasing, read_back};
use ego4o_language::describe::{DESCRIPTION_TOKENS, Example, QUESTIONS, answer_loss, describe_prompt};
use ego4o_language::generate::{GenerationOptions, generate};
use ego4o_language::model::LanguageModel;
use ego4o_language::motion_embedding::{MotionEmbedding, MotionEmbeddingConfig};
use ego4o_language::tokenizer::ChatTokenizer;
use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};
use serde::{Deserialize, Serialize};

use super::record::TrainRecord;
use crate::Result;
use crate::data::described::DescribedWindow;

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct DescribeTrainConfig {
    pub parts: usize,
    pub codebook_size: usize,
    pub width: usize,
    pub steps: usize,
    pub batch: usize,
    pub learning_rate: f64,
    pub seed: u64,
    pub validate_every: usize,
    /// Validation windows scored (evenly spaced over the validation split).
    pub validation_windows: usize,
    /// The language model E_M feeds, by file name.
    pub language_model: String,
    /// How E_M's rows start (records made before this field started at random).
    #[serde(default)]
    pub start: DescribeStart,
    /// Weights E_M (and the adapters, if the file has them) start from instead of `start`.
    #[serde(default)]
    pub init: Option<String>,
    /// Stage 2: LoRA adapters on the language model's query and value projections, trained
    /// beside E_M. None: stage 1, E_M alone.
    #[serde(default)]
    pub adapters: Option<AdapterTraining>,
    /// What picks the checkpoint kept (records made before this field: the loss).
    #[serde(default)]
    pub selection: DescribeSelection,
}

/// What picks the checkpoint kept.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum DescribeSelection {
    /// The lowest validation loss (the answers' cross-entropy in the held-out phrasing).
    #[default]
    Loss,
    /// The most validation windows whose generated description names their content (read back),
    /// then the lowest loss: the loss rewards phrasing as much as content, and in stage 2 it rises
    /// as the adapters grow sure of the training phrasings while the content they name may not
    /// fall.
    Content,
}

/// The second stage's adapters and how fast they learn.
#[derive(Clone, Copy, Debug, Serialize, Deserialize)]
pub struct AdapterTraining {
    pub rank: usize,
    pub alpha: f64,
    pub learning_rate: f64,
}

/// How E_M's rows start.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum DescribeStart {
    /// Drawn at random at a word embedding's spread.
    #[default]
    Random,
    /// Fitted so that each training window's motion features average to the mean word embedding
    /// of its training descriptions (ridge regression from the window's code counts, rescaled to
    /// a word's spread): each motion feature starts among the words its motion is described by,
    /// which the frozen model already reads, instead of where nothing means anything. Prompt
    /// tuning starts soft prompts from vocabulary embeddings for the same reason.
    Vocabulary,
}

impl DescribeTrainConfig {
    pub fn embedding(&self) -> MotionEmbeddingConfig {
        MotionEmbeddingConfig { parts: self.parts, codebook_size: self.codebook_size, width: self.width }
    }
}

pub struct DescribeInputs<'a> {
    pub model: &'a LanguageModel,
    pub tokenizer: &'a ChatTokenizer,
    pub train: &'a [DescribedWindow],
    pub validation: &'a [DescribedWindow],
    pub run_dir: &'a Path,
}

/// The validation windows scored: every `len / count`-th.
fn validation_windows(windows: &[DescribedWindow], count: usize) -> Vec<&DescribedWindow> {
    let stride = (windows.len() / count.max(1)).max(1);
    windows.iter().step_by(stride).take(count).collect()
}

/// The validation examples: the first question, the held-out phrasing.
fn validation_examples(embedding: &MotionEmbedding, windows: &[&DescribedWindow]) -> Result<Vec<Example>> {
    windows.iter().map(|w| Ok(Example { prompt: describe_prompt(embedding.forward(&w.codes)?, QUESTIONS[0]), answer: w.description(Phrasing::Reference) })).collect()
}

/// The share of `windows` whose description, generated greedily from their codes as `eval
/// describe` does (the first question, at most [`DESCRIPTION_TOKENS`]), names their content when read back.
fn content_named(inputs: &DescribeInputs, embedding: &MotionEmbedding, windows: &[&DescribedWindow]) -> Result<f64> {
    let options = GenerationOptions::within(DESCRIPTION_TOKENS);
    let mut named = 0usize;
    for window in windows {
        let prompt = describe_prompt(embedding.forward(&window.codes)?, QUESTIONS[0]);
        let text = generate(inputs.model, inputs.tokenizer, &prompt, options, |_| {})?.text;
        if read_back(&text).names_content_of(window.labels.as_ref()) {
            named += 1;
        }
    }
    Ok(named as f64 / windows.len().max(1) as f64)
}

/// Mean validation loss, in batches of `batch`.
fn validation_loss(inputs: &DescribeInputs, examples: &[Example], batch: usize) -> Result<f64> {
    let mut total = 0.0;
    for chunk in examples.chunks(batch) {
        total += answer_loss(inputs.model, inputs.tokenizer, chunk)?.to_scalar::<f32>()? as f64 * chunk.len() as f64;
    }
    Ok(total / examples.len() as f64)
}

/// Trains E_M; returns the best weights' path (in the run folder) and the finished record.
pub fn train(config: &DescribeTrainConfig, inputs: DescribeInputs, mut record: TrainRecord<DescribeTrainConfig>) -> Result<(PathBuf, TrainRecord<DescribeTrainConfig>)> {
    std::fs::create_dir_all(inputs.run_dir)?;
    let best_path = inputs.run_dir.join("best.safetensors");
    let started = Instant::now();
    let word_spread = inputs.model.embed(&(0..1000).collect::<Vec<u32>>())?.flatten_all()?.sqr()?.mean_all()?.sqrt()?.to_scalar::<f32>()?;
    let embedding = match (&config.init, config.start) {
        (Some(path), _) => MotionEmbedding::load(Path::new(path), config.embedding())?,
        (None, DescribeStart::Random) => MotionEmbedding::initial(config.embedding(), word_spread, config.seed)?,
        (None, DescribeStart::Vocabulary) => vocabulary_start(config.embedding(), &inputs, word_spread)?,
    };
    let mut best = validate(config, &inputs, &embedding, 0, &mut record, (f64::INFINITY, f64::INFINITY), &best_path)?;
    let adam = |vars: Vec<candle_core::Var>, lr: f64| AdamW::new(vars, ParamsAdamW { lr, weight_decay: 0.0, ..ParamsAdamW::default() });
    let mut optimizer = adam(embedding.vars(), config.learning_rate)?;
    let mut adapter_optimizer = match config.adapters {
        Some(adapters) => Some(adam(inputs.model.adapter_vars(), adapters.learning_rate)?),
        None => None,
    };
    let mut rng = SmallRng::seed_from_u64(config.seed);
    for step in 1..=config.steps {
        let examples = (0..config.batch)
            .map(|_| {
                let window = &inputs.train[rng.random_range(0..inputs.train.len())];
                let question = QUESTIONS[rng.random_range(0..QUESTIONS.len())];
                Ok(Example { prompt: describe_prompt(embedding.forward(&window.codes)?, question), answer: window.description(Phrasing::Training(rng.random())) })
            })
            .collect::<Result<Vec<_>>>()?;
        let loss = answer_loss(inputs.model, inputs.tokenizer, &examples)?;
        let gradients = loss.backward()?;
        optimizer.step(&gradients)?;
        if let Some(adapter_optimizer) = &mut adapter_optimizer {
            adapter_optimizer.step(&gradients)?;
        }
        if step % 10 == 0 {
            println!("step {step}: loss {:.3} ({:.1} s/step)", loss.to_scalar::<f32>()?, started.elapsed().as_secs_f64() / step as f64);
        }
        if step % config.validate_every == 0 || step == config.steps {
            best = validate(config, &inputs, &embedding, step, &mut record, best, &best_path)?;
        }
        record.steps_done = step;
    }
    record.seconds = started.elapsed().as_secs_f64();
    Ok((best_path, record))
}

/// Scores `embedding` on the validation windows at `step` and keeps its weights if they beat
/// `best` (a key to minimise: the loss, or the content missed then the loss); returns the best key
/// so far.
fn validate(config: &DescribeTrainConfig, inputs: &DescribeInputs, embedding: &MotionEmbedding, step: usize, record: &mut TrainRecord<DescribeTrainConfig>, best: (f64, f64), best_path: &Path) -> Result<(f64, f64)> {
    let windows = validation_windows(inputs.validation, config.validation_windows);
    let loss = validation_loss(inputs, &validation_examples(embedding, &windows)?, config.batch)?;
    record.validation.push((step, loss));
    let key = match config.selection {
        DescribeSelection::Loss => {
            println!("step {step}: validation loss {loss:.4}");
            (loss, loss)
        }
        DescribeSelection::Content => {
            let content = content_named(inputs, embedding, &windows)?;
            println!("step {step}: validation loss {loss:.4}, content named {:.1}%", 100.0 * content);
            record.validation_content.push((step, content));
            (-content, loss)
        }
    };
    if key < best {
        embedding.save(best_path, inputs.model.adapter_tensors()?)?;
        return Ok(key);
    }
    Ok(best)
}

/// Training phrasings whose words make a window's target in [`DescribeStart::Vocabulary`].
const VOCABULARY_PHRASINGS: u64 = 4;
/// The ridge of that fit, in units of a window's code fractions (each part's sum to one).
const VOCABULARY_RIDGE: f64 = 1e-2;

/// E_M fitted to the words of the training descriptions (see [`DescribeStart::Vocabulary`]).
fn vocabulary_start(config: MotionEmbeddingConfig, inputs: &DescribeInputs, word_spread: f32) -> Result<MotionEmbedding> {
    let mut targets = Vec::with_capacity(inputs.train.len());
    for window in inputs.train {
        let mut mean = vec![0.0f64; config.width];
        let mut words = 0usize;
        for seed in 0..VOCABULARY_PHRASINGS {
            let tokens = inputs.tokenizer.encode(&window.description(Phrasing::Training(seed)))?;
            for row in inputs.model.embed(&tokens)?.to_vec2::<f32>()? {
                mean.iter_mut().zip(row).for_each(|(m, v)| *m += v as f64);
                words += 1;
            }
        }
        targets.push(mean.into_iter().map(|m| m / words.max(1) as f64).collect::<Vec<f64>>());
    }
    let codes: Vec<&[u32]> = inputs.train.iter().map(|w| w.codes.as_slice()).collect();
    let (table, bias, scale) = fit_vocabulary_rows(config, &codes, &targets, word_spread as f64)?;
    println!("vocabulary start: {} windows, {} rows, features scaled by {scale:.3}", codes.len(), config.parts * config.codebook_size);
    Ok(MotionEmbedding::from_rows(config, table, bias)?)
}

/// E_M's rows and bias such that a window's features (one per token time, the sum of its parts'
/// rows) average to its target (ridge regression from the window's code fractions to the centred
/// targets; the bias is the targets' mean), the rows then scaled so that the features spread as
/// much as `word_spread` allows beside the bias. Also the scale.
fn fit_vocabulary_rows(config: MotionEmbeddingConfig, codes: &[&[u32]], targets: &[Vec<f64>], word_spread: f64) -> Result<(Vec<f32>, Vec<f32>, f64)> {
    let MotionEmbeddingConfig { parts, codebook_size, width } = config;
    let rows = parts * codebook_size;
    let target_mean: Vec<f64> = (0..width).map(|d| targets.iter().map(|t| t[d]).sum::<f64>() / targets.len().max(1) as f64).collect();
    // Each window's code fractions per part: row index and weight, as sparse as the codes.
    let fractions = |codes: &[u32]| -> Vec<(usize, f64)> {
        let times = (codes.len() / parts).max(1);
        codes.iter().enumerate().map(|(i, &code)| ((i / times) * codebook_size + code as usize, 1.0 / times as f64)).collect()
    };
    let mut normal = vec![0.0f64; rows * rows];
    let mut right = vec![0.0f64; rows * width];
    for (window, target) in codes.iter().zip(targets) {
        let x = fractions(window);
        for &(i, a) in &x {
            for &(j, b) in &x {
                normal[i * rows + j] += a * b;
            }
            for d in 0..width {
                right[i * width + d] += a * (target[d] - target_mean[d]);
            }
        }
    }
    (0..rows).for_each(|i| normal[i * rows + i] += VOCABULARY_RIDGE);
    let weights = crate::linear::cholesky_solve(&normal, &right, rows, width).ok_or("the vocabulary start's normal equations are not positive definite")?;
    let (mut square, mut count) = (0.0f64, 0usize);
    for window in codes {
        let times = window.len() / parts;
        for t in 0..times {
            for d in 0..width {
                let value: f64 = (0..parts).map(|p| weights[(p * codebook_size + window[p * times + t] as usize) * width + d]).sum();
                square += value * value;
                count += 1;
            }
        }
    }
    let spread = (square / count.max(1) as f64).sqrt();
    let mean_square = target_mean.iter().map(|m| m * m).sum::<f64>() / width as f64;
    let wanted = (word_spread.powi(2) - mean_square).max(0.25 * word_spread.powi(2)).sqrt();
    let scale = if spread > 0.0 { wanted / spread } else { 0.0 };
    Ok((weights.iter().map(|w| (w * scale) as f32).collect(), target_mean.iter().map(|&m| m as f32).collect(), scale))
}

/// Readies the language model for training under `config`: the adapters of stage 2, from the
/// initial weights file if it holds them, fresh otherwise.
pub fn prepare_model(config: &DescribeTrainConfig, model: &mut LanguageModel) -> Result<()> {
    let Some(adapters) = config.adapters else { return Ok(()) };
    let loaded = match &config.init {
        Some(path) => model.load_adapters(&ego4o_language::motion_embedding::read_weights(Path::new(path))?)?,
        None => false,
    };
    if !loaded {
        model.adapt(ego4o_language::adapter::AdapterConfig { rank: adapters.rank, alpha: adapters.alpha }, config.seed)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_vocabulary_start_points_each_windows_features_at_its_target() {
        // Two kinds of window: part 0 code 0 with part 1 code 1 is described by (1, 0); part 0
        // code 2 with part 1 code 2 by (0, 1). Two token times each.
        let config = MotionEmbeddingConfig { parts: 2, codebook_size: 3, width: 2 };
        let first: &[u32] = &[0, 0, 1, 1];
        let second: &[u32] = &[2, 2, 2, 2];
        let codes = [first, second, first, second];
        let targets = [vec![1.0, 0.0], vec![0.0, 1.0], vec![1.0, 0.0], vec![0.0, 1.0]];
        let (table, bias, scale) = fit_vocabulary_rows(config, &codes, &targets, 2.0).unwrap();
        assert_eq!(bias, vec![0.5, 0.5]);
        assert!(scale > 0.0);
        let feature = |codes: &[u32]| -> Vec<f32> { (0..2).map(|d| table[codes[0] as usize * 2 + d] + table[(3 + codes[2] as usize) * 2 + d]).collect() };
        let (a, b) = (feature(first), feature(second));
        // Each points from the bias towards its own target, and the two are opposite.
        assert!(a[0] > 0.0 && a[1] < 0.0 && b[0] < 0.0 && b[1] > 0.0, "{a:?} {b:?}");
        assert!((a[0] + b[0]).abs() < 1e-5 && (a[0] + a[1]).abs() < 1e-5, "{a:?} {b:?}");
        // Spread to what the word spread leaves beside the bias: sqrt(4 - 0.25) per entry.
        let spread = ((a[0] * a[0] + a[1] * a[1] + b[0] * b[0] + b[1] * b[1]) / 4.0).sqrt();
        assert!((spread - 3.75f32.sqrt()).abs() < 1e-4, "{spread}");
    }
}
