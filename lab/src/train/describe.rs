//! Stage 1 of the paper's motion understanding ("motion pre-training"): the motion embedding E_M
//! alone learns to make SmolLM2 say a window's description from the window's motion codes; the
//! language model stays frozen. Adam, the answer's teacher-forced cross-entropy; the checkpoint
//! kept is the one with the lowest validation loss (held-out phrasings of validation windows).

use std::path::{Path, PathBuf};
use std::time::Instant;

use candle_nn::{AdamW, Optimizer, ParamsAdamW};
use ego4o::understanding::Phrasing;
use ego4o_language::describe::{Example, QUESTIONS, answer_loss, describe_prompt};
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

/// The validation examples: every `len / count`-th window, the first question, the held-out
/// phrasing.
fn validation_examples(embedding: &MotionEmbedding, windows: &[DescribedWindow], count: usize) -> Result<Vec<Example>> {
    let stride = (windows.len() / count.max(1)).max(1);
    windows
        .iter()
        .step_by(stride)
        .take(count)
        .map(|w| Ok(Example { prompt: describe_prompt(embedding.forward(&w.codes)?, QUESTIONS[0]), answer: w.description(Phrasing::Reference) }))
        .collect()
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
    let embedding = MotionEmbedding::initial(config.embedding(), word_spread, config.seed)?;
    let mut optimizer = AdamW::new(embedding.vars(), ParamsAdamW { lr: config.learning_rate, weight_decay: 0.0, ..ParamsAdamW::default() })?;
    let mut rng = SmallRng::seed_from_u64(config.seed);
    let mut best = f64::INFINITY;
    for step in 1..=config.steps {
        let examples = (0..config.batch)
            .map(|_| {
                let window = &inputs.train[rng.random_range(0..inputs.train.len())];
                let question = QUESTIONS[rng.random_range(0..QUESTIONS.len())];
                Ok(Example { prompt: describe_prompt(embedding.forward(&window.codes)?, question), answer: window.description(Phrasing::Training(rng.random())) })
            })
            .collect::<Result<Vec<_>>>()?;
        let loss = answer_loss(inputs.model, inputs.tokenizer, &examples)?;
        optimizer.backward_step(&loss)?;
        if step % 10 == 0 {
            println!("step {step}: loss {:.3} ({:.1} s/step)", loss.to_scalar::<f32>()?, started.elapsed().as_secs_f64() / step as f64);
        }
        if step % config.validate_every == 0 || step == config.steps {
            let examples = validation_examples(&embedding, inputs.validation, config.validation_windows)?;
            let loss = validation_loss(&inputs, &examples, config.batch)?;
            println!("step {step}: validation loss {loss:.4}");
            record.validation.push((step, loss));
            if loss < best {
                best = loss;
                embedding.save(&best_path)?;
            }
        }
        record.steps_done = step;
    }
    record.seconds = started.elapsed().as_secs_f64();
    Ok((best_path, record))
}
