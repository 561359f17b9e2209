//! Training the IMUPoser-style baseline on the same windows, configurations and noise as the
//! sensor encoder, so the comparison is side by side.

use std::path::Path;
use std::time::Instant;

use burn::module::Module;
use burn::optim::{AdamConfig, GradientsParams, ModuleOptimizer};
use burn::prelude::*;
use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};
use serde::{Deserialize, Serialize};

use super::checkpoint::{Checkpoint, LoopState, learning_rate};
use super::loss::{feature_loss, finite_value};
use super::encoder::EncoderData;
use super::record::TrainRecord;
use super::validation::validate;
use crate::data::dataset::WindowSet;
use crate::eval::capture::rotating_configuration_mpjpe;
use crate::baselines::imuposer::{FRAME_INPUTS, ImuPoser, ImuPoserBundle, ImuPoserConfig, frame_inputs};
use ego4o::motion::normalise::Normaliser;
use ego4o::motion::representation::FEATURE_DIM;
use ego4o::sensors::noise::NoiseModel;
use ego4o::sensors::slot::{CONFIGURATIONS, parse_configuration};
use ego4o::Result;

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct ImuPoserTrainConfig {
    pub model: ImuPoserConfig,
    pub size: String,
    pub steps: usize,
    pub batch: usize,
    pub learning_rate: f64,
    pub warmup_steps: usize,
    pub position_weight: f64,
    pub noisy_fraction: f32,
    pub noise: NoiseModel,
    pub seed: u64,
    pub validate_every: usize,
    pub checkpoint_every: usize,
}

/// What the baseline trains on and from.
pub struct TrainInputs<'a> {
    /// The VQ-VAE's normaliser: the baseline predicts the same normalised features.
    pub normaliser: Normaliser,
    pub train_set: &'a WindowSet,
    pub train_data: &'a EncoderData,
    pub validation_data: &'a [(String, EncoderData)],
    /// The weight file of a baseline to fine-tune.
    pub init: Option<Vec<u8>>,
}

pub fn train(
    config: &ImuPoserTrainConfig,
    inputs: TrainInputs,
    run_dir: &Path,
    record: TrainRecord<ImuPoserTrainConfig>,
) -> Result<(Vec<u8>, TrainRecord<ImuPoserTrainConfig>)> {
    let TrainInputs { normaliser, train_set, train_data, validation_data, init } = inputs;
    let checkpoint = Checkpoint::in_dir(run_dir)?;
    let device = Device::flex().autodiff();
    device.seed(config.seed);
    let mut model = match init {
        Some(bytes) => ImuPoserBundle::from_bytes(&bytes)?.model.to_device(&device).train(),
        None => ImuPoser::new(&config.model, &device),
    };
    let mut optimizer: ModuleOptimizer = AdamConfig::new().init();
    let mut state = LoopState::default();
    if checkpoint.exists() {
        let (saved, loaded_optimizer, loaded_state) = checkpoint.load(optimizer)?;
        model = ImuPoserBundle::from_bytes(&saved)?.model.to_device(&device).train();
        (optimizer, state) = (loaded_optimizer, loaded_state);
        println!("resumed at step {}", state.step);
    }
    let started = Instant::now() - std::time::Duration::from_secs_f64(state.seconds);
    let frames = train_data.features[0].frames;
    while state.step < config.steps {
        let step = state.step;
        let mut rng = SmallRng::seed_from_u64(config.seed.wrapping_mul(1_000_003).wrapping_add(step as u64));
        let mut inputs = Vec::with_capacity(config.batch * frames * FRAME_INPUTS);
        let mut targets = Vec::with_capacity(config.batch * frames * FEATURE_DIM);
        for _ in 0..config.batch {
            let pick = train_set.draw(&mut rng);
            let slots = parse_configuration(CONFIGURATIONS[rng.random_range(0..CONFIGURATIONS.len())])?;
            let noisy = rng.random::<f32>() < config.noisy_fraction;
            let window = train_data.signals[pick].keep(&slots, noisy.then_some(&config.noise), &mut rng)?;
            inputs.extend(frame_inputs(&window)?);
            targets.extend_from_slice(&train_data.features[pick].values);
        }
        normaliser.normalise(&mut targets);
        let inputs = Tensor::<3>::from_data(TensorData::new(inputs, [config.batch, frames, FRAME_INPUTS]), &device);
        let targets = Tensor::<3>::from_data(TensorData::new(targets, [config.batch, frames, FEATURE_DIM]), &device);
        let loss = feature_loss(model.forward(inputs), targets, config.position_weight);
        let loss_value = finite_value(&loss, step)?;
        let grads = GradientsParams::from_grads(loss.backward(), &model);
        model = optimizer.step(learning_rate(config.learning_rate, config.warmup_steps, config.steps, step), model, grads);
        state.step += 1;
        let done = state.step == config.steps;
        if state.step % config.validate_every == 0 || done {
            let bundle = ImuPoserBundle::new(config.model.clone(), normaliser.clone(), model.clone());
            let point = validate(state.step, validation_data, |data| rotating_configuration_mpjpe(&bundle, &data.joints, &data.signals))?;
            println!("step {} loss {loss_value:.4} val MPJPE {} ({:.0} s)", state.step, point.describe(), started.elapsed().as_secs_f64());
            state.validated(point);
        }
        if state.step % config.checkpoint_every == 0 || done {
            state.seconds = started.elapsed().as_secs_f64();
            let bundle = ImuPoserBundle::new(config.model.clone(), normaliser.clone(), model.clone());
            checkpoint.save(&bundle.to_bytes()?, &optimizer, &state)?;
        }
    }
    let mut record = record;
    record.steps_done = state.step;
    record.seconds = started.elapsed().as_secs_f64();
    record.validation = state.validation;
    record.validation_by_set = state.validation_by_set;
    Ok((ImuPoserBundle::new(config.model.clone(), normaliser, model).to_bytes()?, record))
}
