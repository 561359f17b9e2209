//! The VQ-VAE training loop: Adam on reconstruction + commitment, EMA codebooks, periodic
//! validation, resumable checkpoints, fixed seeds.

use std::path::Path;
use std::time::Instant;

use burn::module::Module;
use burn::optim::{AdamConfig, GradientsParams, ModuleOptimizer};
use burn::prelude::*;
use indicatif::{ProgressBar, ProgressStyle};
use rand::rngs::SmallRng;
use rand::SeedableRng;
use serde::{Deserialize, Serialize};

use super::checkpoint::{Checkpoint, learning_rate};
use super::codebook_ema::CodebookEma;
use super::loss::{feature_loss, finite_value};
use crate::data::dataset::WindowSet;
use super::record::{DataFacts, TrainRecord};
use super::validation::{ValidationPoint, ValidationSets, validate};
use crate::eval::vqvae::score_reconstruction;
use ego4o::prior::{VqVae, VqVaeBundle, VqVaeConfig};
use ego4o::motion::normalise::{Normaliser, StdScope};
use ego4o::motion::representation::FEATURE_DIM;
use ego4o::motion::window::WINDOW_FRAMES;
use ego4o::{Error, Result};

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct TrainConfig {
    pub model: VqVaeConfig,
    /// Name of the size (`cpu`, `paper`).
    pub size: String,
    pub steps: usize,
    pub batch: usize,
    pub learning_rate: f64,
    pub warmup_steps: usize,
    /// Weight of the commitment loss (beta).
    pub commitment: f64,
    /// Extra weight on the root-relative joint position dims, which the metrics read.
    pub position_weight: f64,
    pub ema_decay: f32,
    /// A code is re-seeded when its average count falls below this fraction of the mean.
    pub dead_fraction: f32,
    pub seed: u64,
    pub validate_every: usize,
    pub checkpoint_every: usize,
    /// Training windows start every this many frames.
    pub hop: usize,
    /// How a fresh normaliser shares its std (fitted on the training draws).
    #[serde(default)]
    pub std_scope: StdScope,
}

#[derive(Serialize, Deserialize)]
struct CheckpointState {
    step: usize,
    emas: Vec<CodebookEma>,
    validation: Vec<(usize, f64)>,
    #[serde(default)]
    validation_by_set: Vec<ValidationPoint>,
    seconds: f64,
}

/// What a VQ-VAE trains on and from.
pub struct TrainInputs<'a> {
    pub train_set: &'a WindowSet,
    pub validation_sets: &'a ValidationSets,
    pub data: &'a DataFacts,
    /// Weights to fine-tune (their path for the record): their normaliser stays, so models
    /// trained against them still read its features.
    pub init: Option<(String, VqVaeBundle)>,
}

fn batch_tensor(set: &WindowSet, normaliser: &Normaliser, picks: &[usize], device: &Device) -> Tensor<3> {
    let mut values = Vec::with_capacity(picks.len() * WINDOW_FRAMES * FEATURE_DIM);
    for &i in picks {
        values.extend_from_slice(&set.windows[i].values);
    }
    normaliser.normalise(&mut values);
    Tensor::from_data(TensorData::new(values, [picks.len(), WINDOW_FRAMES, FEATURE_DIM]), device)
}

fn host_vec<T: burn::tensor::Element>(tensor: TensorData) -> Result<Vec<T>> {
    tensor.convert::<T>().try_into_vec().map_err(|e| Error::Model(format!("{e:?}")))
}

/// Mean reconstruction MPJPE (mm) of the first `limit` windows.
pub fn validation_mpjpe(bundle: &VqVaeBundle, set: &WindowSet, limit: usize) -> Result<f64> {
    let count = limit.min(set.windows.len());
    Ok(score_reconstruction(bundle, &set.windows[..count], &set.valid[..count])?.mpjpe_mm)
}

/// Trains and returns the bundle and its record; resumes from `run_dir` when a checkpoint is there.
pub fn train(config: &TrainConfig, inputs: TrainInputs, run_dir: &Path, command: &str) -> Result<(VqVaeBundle, TrainRecord<TrainConfig>)> {
    let TrainInputs { train_set, validation_sets, data, init } = inputs;
    let checkpoint = Checkpoint::in_dir(run_dir)?;
    let device = Device::flex().autodiff();
    device.seed(config.seed);
    let (books, size, dim) = config.model.codebooks();
    let mut emas: Vec<CodebookEma> = (0..books).map(|_| CodebookEma::new(size, dim, config.ema_decay, config.dead_fraction)).collect();
    let (normaliser, mut model, init_path) = match init {
        Some((path, bundle)) => {
            if bundle.config != config.model {
                return Err(Error::Model(format!("{path} is another VQ-VAE configuration than this run's")));
            }
            // The moving averages start at the trained codes, as if each had been used evenly.
            for (ema, book) in emas.iter_mut().zip(&bundle.model.codebooks) {
                ema.start_from(&host_vec::<f32>(book.codes.val().into_data())?);
            }
            (bundle.normaliser, bundle.model.to_device(&device).train(), Some(path))
        }
        // Fitted on what training draws, so a set drawn more often than its size counts as often.
        None => (Normaliser::fit(train_set.draws(), config.std_scope)?, VqVae::new(&config.model, &device), None),
    };
    let mut optimizer: ModuleOptimizer = AdamConfig::new().init();
    let mut state = CheckpointState { step: 0, emas, validation: Vec::new(), validation_by_set: Vec::new(), seconds: 0.0 };
    if checkpoint.exists() {
        let (saved, loaded_optimizer, loaded_state) = checkpoint.load(optimizer)?;
        model = VqVaeBundle::from_bytes(&saved)?.model.to_device(&device).train();
        (optimizer, state) = (loaded_optimizer, loaded_state);
        println!("resumed at step {}", state.step);
    }
    let progress = ProgressBar::new(config.steps as u64).with_position(state.step as u64);
    progress.set_style(
        ProgressStyle::with_template("{bar:40} {pos}/{len} {elapsed}<{eta} {msg}").expect("template"),
    );
    let started = Instant::now() - std::time::Duration::from_secs_f64(state.seconds);
    while state.step < config.steps {
        let step = state.step;
        let mut rng = SmallRng::seed_from_u64(config.seed.wrapping_mul(1_000_003).wrapping_add(step as u64));
        let picks: Vec<usize> = (0..config.batch).map(|_| train_set.draw(&mut rng)).collect();
        let input = batch_tensor(train_set, &normaliser, &picks, &device);
        let output = model.forward(input.clone());
        let loss = feature_loss(output.reconstruction, input, config.position_weight) + output.commitment.mul_scalar(config.commitment);
        let loss_value = finite_value(&loss, step)?;
        let grads = GradientsParams::from_grads(loss.backward(), &model);
        let rate = learning_rate(config.learning_rate, config.warmup_steps, config.steps, step);
        model = optimizer.step(rate, model, grads);
        let mut reseeded = 0;
        let mut books_now = Vec::new();
        for ((ema, latents), indices) in state.emas.iter_mut().zip(output.latents).zip(output.indices) {
            let latents: Vec<f32> = host_vec(latents.into_data())?;
            let indices: Vec<usize> = host_vec::<i64>(indices.into_data())?.into_iter().map(|i| i as usize).collect();
            let (codes, fresh) = ema.update(&latents, &indices, &mut rng);
            reseeded += fresh;
            books_now.push(Tensor::<2>::from_data(TensorData::new(codes, [size, dim]), &device));
        }
        model.codebooks = model
            .codebooks
            .into_iter()
            .zip(books_now)
            .map(|(book, codes)| book.with_codes(codes))
            .collect();
        state.step += 1;
        progress.inc(1);
        progress.set_message(format!("loss {loss_value:.4} reseeded {reseeded}"));
        let done = state.step == config.steps;
        if state.step.is_multiple_of(config.validate_every) || done {
            let bundle = VqVaeBundle::new(config.model.clone(), normaliser.clone(), model.clone());
            let point = validate(state.step, validation_sets, |set| validation_mpjpe(&bundle, set, 512))?;
            // Plain println: logs of runs under nohup keep it, where a hidden bar would not.
            println!(
                "step {} loss {loss_value:.4} reseeded {reseeded} val MPJPE {} ({:.0} s)",
                state.step,
                point.describe(),
                started.elapsed().as_secs_f64()
            );
            state.validation.push((point.step, point.mean()));
            state.validation_by_set.push(point);
        }
        if state.step.is_multiple_of(config.checkpoint_every) || done {
            state.seconds = started.elapsed().as_secs_f64();
            let bundle = VqVaeBundle::new(config.model.clone(), normaliser.clone(), model.clone());
            checkpoint.save(&bundle.to_bytes()?, &optimizer, &state)?;
        }
    }
    progress.finish();
    let mut record = TrainRecord::new(config.clone(), command, data, train_set);
    record.init = init_path;
    record.steps_done = state.step;
    record.seconds = started.elapsed().as_secs_f64();
    record.validation = state.validation;
    record.validation_by_set = state.validation_by_set;
    Ok((VqVaeBundle::new(config.model.clone(), normaliser, model), record))
}
