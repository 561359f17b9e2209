//! Training the sensor encoder against the frozen part-aware VQ-VAE: code classification plus
//! a weighted reconstruction through Gumbel-softmax selection and the frozen decoder, with each
//! sample keeping one of the protocol's 24 sensor configurations and, for a share of samples,
//! the noise model of real devices. Optionally the decoder is fine-tuned alongside (the
//! codebooks stay frozen), so it learns to decode the encoder's soft latents.

use std::path::Path;
use std::time::Instant;

use burn::module::Module;
use burn::nn::loss::CrossEntropyLossConfig;
use burn::optim::{AdamConfig, GradientsParams, ModuleOptimizer};
use burn::prelude::*;
use burn::tensor::activation::softmax;
use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};
use serde::{Deserialize, Serialize};

use super::checkpoint::{Checkpoint, LoopState, learning_rate};
use super::loss::{feature_loss, finite_value};
use crate::data::dataset::WindowSet;
use crate::data::described::window_codes;
use super::record::{DataFacts, TrainRecord};
use super::validation::{ValidationPoint, ValidationSets, validate};
use crate::eval::capture::{ContextCapture, FeatureSource, rotating_configuration_mpjpe};
use crate::eval::feedback::GeneratedPool;
use crate::eval::real::SensorPairs;
use ego4o::capture::model::{CaptureModel, CodeSelection, EncoderWithDecoder};
use ego4o::encoder::gumbel::{gumbel_softmax, mix_codes};
use ego4o::encoder::input::token_inputs;
use ego4o::encoder::{EncoderConfig, Modality, ModalityFeatures, PART_ROWS, SensorEncoder};
use ego4o::prior::VqVaeBundle;
use ego4o::weights::Precision;
use ego4o::motion::JointSequence;
use ego4o::motion::representation::{FEATURE_DIM, Features};
use ego4o::sensors::noise::NoiseModel;
use ego4o::sensors::slot::{CONFIGURATIONS, parse_configuration};
use ego4o::sensors::ImuWindow;
use ego4o::sensors::virtual_imu::sensed_window;
use crate::data::read_file;
use ego4o::{Error, Result};

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct EncoderTrainConfig {
    pub model: EncoderConfig,
    pub size: String,
    pub steps: usize,
    pub batch: usize,
    pub learning_rate: f64,
    pub warmup_steps: usize,
    /// Weight of the code classification (the paper's 1).
    #[serde(default = "unit_weight")]
    pub classification_weight: f64,
    /// lambda of the paper's loss: weight of the L1 reconstruction of normalised features.
    pub reconstruction_weight: f64,
    /// Extra weight on the joint-position features within the reconstruction (the baseline's
    /// loss, so both learn the same target).
    #[serde(default)]
    pub position_weight: f64,
    /// Encoder weights to start from instead of a fresh initialisation (a fine-tune).
    #[serde(default)]
    pub init_from: Option<String>,
    /// Train the decoder with the encoder (it then ships in the encoder's weight file).
    #[serde(default)]
    pub tune_decoder: bool,
    /// With `init_from`: start from the prior's decoder, not the init file's tuned one (the
    /// prior was retrained and its codes moved).
    #[serde(default)]
    pub decoder_from_prior: bool,
    pub gumbel_tau: f64,
    /// Gumbel noise on the logits before selection. Off, soft selection trains exactly the
    /// expected code that [`CodeSelection::Expected`] decodes at test time.
    #[serde(default = "gumbel_noise_on")]
    pub gumbel_noise: bool,
    /// Share of training samples given the noise model.
    pub noisy_fraction: f32,
    pub noise: NoiseModel,
    /// UTD-MHAD subjects whose real sensor windows train beside the virtual ones.
    #[serde(default)]
    pub real_subjects: Vec<u32>,
    /// Share of each batch drawn from those real windows.
    #[serde(default)]
    pub real_fraction: f32,
    /// Share of virtual samples given their window's label + fact description as the text token;
    /// the rest keep the "missing" one (the paper's random text masking). Needs a model with a
    /// `text_width`.
    #[serde(default)]
    pub text_fraction: f32,
    /// The sentence encoder of those descriptions (all-MiniLM-L6-v2's folder).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub text_model: Option<String>,
    /// Training windows described from the `init_from` encoder's codes (the paper's fine-tune on
    /// generated descriptions), one configuration each.
    #[serde(default)]
    pub generated_windows: usize,
    /// Share of each batch drawn from them, in their configuration, with their description.
    #[serde(default)]
    pub generated_fraction: f32,
    /// Share of virtual samples given their window's rendered egocentric view as the image token,
    /// drawn apart from the text (the paper masks each modality independently). Needs a model
    /// with an `image_width`.
    #[serde(default)]
    pub image_fraction: f32,
    /// The image encoder's add-on file the views went through.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub image_model: Option<String>,
    /// The image token's projection learns at this multiple of the learning rate: it starts at
    /// zero beside a trained encoder, and a frame's feature says less per number than a
    /// description's.
    #[serde(default = "one")]
    pub image_rate_factor: f64,
    pub seed: u64,
    pub validate_every: usize,
    pub checkpoint_every: usize,
}

fn gumbel_noise_on() -> bool {
    true
}

fn unit_weight() -> f64 {
    1.0
}

/// Windows with their joints (the real frames), clean virtual signals of all five slots and target codes.
pub struct EncoderData {
    pub features: Vec<Features>,
    pub joints: Vec<JointSequence>,
    pub signals: Vec<ImuWindow>,
    /// `codes[window][part * tokens + token]` from the frozen VQ-VAE encoder.
    pub codes: Vec<Vec<u32>>,
}

/// Real sensor windows with their truth's features and target codes.
struct RealData<'a> {
    pairs: &'a SensorPairs,
    codes: Vec<Vec<u32>>,
}

fn prepare_real<'a>(pairs: &'a SensorPairs, prior: &VqVaeBundle) -> Result<RealData<'a>> {
    Ok(RealData { pairs, codes: window_codes(&pairs.features, prior)? })
}

pub fn prepare(set: &WindowSet, prior: &VqVaeBundle) -> Result<EncoderData> {
    let mut data = EncoderData { features: Vec::new(), joints: Vec::new(), signals: Vec::new(), codes: window_codes(&set.windows, prior)? };
    for (window, &valid) in set.windows.iter().zip(&set.valid) {
        let (joints, signals) = sensed_window(window)?;
        data.signals.push(signals);
        // Validation scores a padded window's real frames only.
        data.joints.push(joints.slice(0, valid.min(joints.frames())));
        data.features.push(window.clone());
    }
    Ok(data)
}

struct Batch {
    imu: Tensor<4>,
    present: Tensor<2>,
    text: Option<ModalityFeatures>,
    image: Option<ModalityFeatures>,
    targets: Vec<Tensor<1, Int>>,
    features: Tensor<3>,
}

/// Sentence features of the windows' descriptions: the train set's, drawn for `text_fraction` of
/// the virtual samples, each validation set's, for its described figure, and the training
/// windows described from their first capture, drawn for `generated_fraction` of each batch.
pub struct Descriptions {
    pub train: Vec<Vec<f32>>,
    pub validation: Vec<Vec<Vec<f32>>>,
    pub generated: Option<GeneratedPool>,
}

/// Image features of the windows' rendered egocentric views: the train set's, drawn for
/// `image_fraction` of the virtual samples, and each validation set's, for its figure with views.
pub struct Views {
    pub train: Vec<Vec<f32>>,
    pub validation: Vec<Vec<Vec<f32>>>,
}

impl Views {
    /// Each feature number's mean and standard deviation over the training views (each window
    /// once): what an encoder that learns to read images standardises them by.
    pub fn statistics(&self) -> (Vec<f32>, Vec<f32>) {
        let width = self.train.first().map_or(0, Vec::len);
        let count = self.train.len().max(1) as f64;
        let (mut sum, mut squares) = (vec![0.0f64; width], vec![0.0f64; width]);
        for feature in &self.train {
            for ((s, q), x) in sum.iter_mut().zip(&mut squares).zip(feature) {
                let x = *x as f64;
                *s += x;
                *q += x * x;
            }
        }
        let mean: Vec<f64> = sum.iter().map(|s| s / count).collect();
        let std = squares.iter().zip(&mean).map(|(q, m)| (q / count - m * m).max(0.0).sqrt() as f32).collect();
        (mean.into_iter().map(|m| m as f32).collect(), std)
    }
}

fn one() -> f64 {
    1.0
}

fn make_batch(config: &EncoderTrainConfig, set: &WindowSet, data: &EncoderData, real: Option<&RealData>, modalities: Modalities, prior: &VqVaeBundle, rng: &mut SmallRng, device: &Device) -> Result<Batch> {
    let Modalities { descriptions, views } = modalities;
    let (tokens, per_token) = (config.model.tokens, config.model.token_inputs());
    let mut values = Vec::new();
    let mut present = Vec::new();
    let mut targets = vec![Vec::new(); PART_ROWS];
    let mut features = Vec::new();
    let text_width = descriptions.and(config.model.text_width);
    let mut texts: Vec<Option<&[f32]>> = Vec::with_capacity(config.batch);
    let image_width = views.and(config.model.image_width);
    let mut images: Vec<Option<&[f32]>> = Vec::with_capacity(config.batch);
    for _ in 0..config.batch {
        // Drawn only with real windows to draw, so a virtual-only run keeps its old sequence.
        let real_pick = real.filter(|r| !r.codes.is_empty() && rng.random::<f32>() < config.real_fraction).map(|r| (r, rng.random_range(0..r.codes.len())));
        // Drawn only with a pool of generated descriptions, likewise.
        let generated_pick = match real_pick {
            None => descriptions.and_then(|d| d.generated.as_ref()).filter(|g| !g.windows.is_empty() && rng.random::<f32>() < config.generated_fraction),
            Some(_) => None,
        }
        .map(|g| (g, rng.random_range(0..g.windows.len())));
        let (window, codes, truth) = match (real_pick, generated_pick) {
            (Some((real, k)), _) => {
                texts.push(None);
                images.push(None);
                (real.pairs.inputs[k].clone(), &real.codes[k], &real.pairs.features[k])
            }
            // The configuration and clean sensors its description was generated from.
            (None, Some((pool, k))) => {
                let pick = pool.windows[k];
                texts.push(Some(pool.features[k].as_slice()));
                images.push(None);
                (data.signals[pick].keep(&parse_configuration(pool.configurations[k])?, None, rng)?, &data.codes[pick], &data.features[pick])
            }
            (None, None) => {
                let pick = set.draw(rng);
                let slots = parse_configuration(CONFIGURATIONS[rng.random_range(0..CONFIGURATIONS.len())])?;
                let noisy = rng.random::<f32>() < config.noisy_fraction;
                // Drawn only when descriptions train, so a run without keeps its old sequence.
                let described = text_width.is_some() && rng.random::<f32>() < config.text_fraction;
                texts.push(descriptions.filter(|_| described).map(|d| d.train[pick].as_slice()));
                // Likewise drawn only when views train.
                let viewed = image_width.is_some() && rng.random::<f32>() < config.image_fraction;
                images.push(views.filter(|_| viewed).map(|v| v.train[pick].as_slice()));
                (data.signals[pick].keep(&slots, noisy.then_some(&config.noise), rng)?, &data.codes[pick], &data.features[pick])
            }
        };
        let inputs = token_inputs(&window, tokens, config.model.frames_per_token)?;
        values.extend(inputs.values);
        present.extend(inputs.present);
        for (part, target) in targets.iter_mut().enumerate() {
            target.extend(codes[part * tokens..(part + 1) * tokens].iter().map(|&c| c as i64));
        }
        features.extend_from_slice(&truth.values);
    }
    prior.normaliser.normalise(&mut features);
    let batch = config.batch;
    let frames = features.len() / batch / FEATURE_DIM;
    let text = text_width.map(|width| ModalityFeatures::new(&texts, width, device));
    let image = image_width.map(|width| ModalityFeatures::new(&images, width, device));
    Ok(Batch {
        imu: Tensor::from_data(TensorData::new(values, [batch, PART_ROWS, tokens, per_token]), device),
        present: Tensor::from_data(TensorData::new(present, [batch, PART_ROWS]), device),
        text,
        image,
        targets: targets
            .into_iter()
            .map(|t| Tensor::from_data(TensorData::new(t.clone(), [t.len()]), device))
            .collect(),
        features: Tensor::from_data(TensorData::new(features, [batch, frames, FEATURE_DIM]), device),
    })
}

/// The frozen prior and the data an encoder trains on.
pub struct TrainInputs<'a> {
    pub prior: VqVaeBundle,
    pub prior_path: &'a Path,
    pub prior_bytes: &'a [u8],
    pub train_set: &'a WindowSet,
    pub validation_sets: &'a ValidationSets,
    pub data: &'a DataFacts,
    /// Real sensor windows with their truth, drawn for `real_fraction` of each batch.
    pub real_pairs: Option<&'a SensorPairs>,
    /// The windows' description features, when descriptions train the text token.
    pub descriptions: Option<&'a Descriptions>,
    /// The windows' view features, when views train the image token.
    pub views: Option<&'a Views>,
}

/// Each validation set's features of its windows (descriptions or views), when given.
type PerSet<'a> = Option<&'a Vec<Vec<Vec<f32>>>>;

/// What a batch may give beside the IMUs.
#[derive(Clone, Copy)]
struct Modalities<'a> {
    descriptions: Option<&'a Descriptions>,
    views: Option<&'a Views>,
}

/// Trains and returns the encoder's weight file and record; resumes from `run_dir`.
pub fn train(
    config: &EncoderTrainConfig,
    inputs: TrainInputs,
    run_dir: &Path,
    command: &str,
) -> Result<(Vec<u8>, TrainRecord<EncoderTrainConfig>)> {
    let TrainInputs { prior, prior_path, prior_bytes, train_set, validation_sets, data, real_pairs, descriptions, views } = inputs;
    if descriptions.is_some() != config.model.text_width.is_some() {
        return Err(Error::Model("descriptions train an encoder with a text_width, and only such an encoder".into()));
    }
    if views.is_some() != config.model.image_width.is_some() {
        return Err(Error::Model("views train an encoder with an image_width, and only such an encoder".into()));
    }
    let started_prep = Instant::now();
    let train_data = prepare(train_set, &prior)?;
    let real_data = real_pairs.map(|pairs| prepare_real(pairs, &prior)).transpose()?;
    let validation_data = validation_sets
        .iter()
        .map(|(name, set)| Ok((name.clone(), prepare(set, &prior)?)))
        .collect::<Result<Vec<_>>>()?;
    println!("prepared signals and target codes in {:.0} s", started_prep.elapsed().as_secs_f64());
    let checkpoint = Checkpoint::in_dir(run_dir)?;
    let device = Device::flex().autodiff();
    device.seed(config.seed);
    let codebooks: Vec<Tensor<2>> = prior.model.codebooks.iter().map(|b| b.codes.val().to_device(&device).detach()).collect();
    // Encoder and decoder as one module so one optimizer (and one checkpoint) holds both; a
    // frozen decoder has no gradients, so the optimizer leaves it as it is.
    let trainable = |start: CaptureModel| {
        let decoder = start.prior.model.decoder.to_device(&device);
        let decoder = if config.tune_decoder { decoder.train() } else { decoder.no_grad() };
        EncoderWithDecoder { encoder: start.encoder.to_device(&device).train(), decoder }
    };
    // What an encoder that starts reading images here standardises them by.
    let view_statistics = views.map(Views::statistics);
    let mut network = match &config.init_from {
        Some(path) => {
            let mut start = CaptureModel::from_bytes(&read_file(path)?, prior_bytes)?;
            if config.decoder_from_prior {
                start = CaptureModel::new(start.config.clone(), start.encoder, VqVaeBundle::from_bytes(prior_bytes)?, None);
            }
            // An encoder trained without text learns to read it from where it is.
            if let (Some(width), None) = (config.model.text_width, start.config.text_width) {
                start = start.reading(Modality::Text, width)?;
            }
            if let (Some(width), None, Some((mean, std))) = (config.model.image_width, start.config.image_width, &view_statistics) {
                start = start.reading(Modality::Image, width)?.standardising_images(mean, std)?;
            }
            if (EncoderConfig { selection: config.model.selection, ..start.config.clone() }) != config.model {
                return Err(Error::Model(format!("{path} has another encoder size than this run")));
            }
            if start.has_tuned_decoder() && !config.tune_decoder {
                return Err(Error::Model(format!("{path} carries a tuned decoder: keep tuning it (--tune-decoder)")));
            }
            trainable(start)
        }
        None => {
            let mut start = CaptureModel::new(config.model.clone(), SensorEncoder::new(&config.model, &device), VqVaeBundle::from_bytes(prior_bytes)?, None);
            if let Some((mean, std)) = &view_statistics {
                start = start.standardising_images(mean, std)?;
            }
            trainable(start)
        }
    };
    let hard_selection = config.model.selection == CodeSelection::Argmax;
    let mut optimizer: ModuleOptimizer = AdamConfig::new().init();
    let mut state = LoopState::default();
    if checkpoint.exists() {
        let (saved, loaded_optimizer, loaded_state) = checkpoint.load(optimizer)?;
        network = trainable(CaptureModel::from_bytes(&saved, prior_bytes)?);
        (optimizer, state) = (loaded_optimizer, loaded_state);
        println!("resumed at step {}", state.step);
    }
    let capture_model = |network: &EncoderWithDecoder| -> Result<CaptureModel> {
        let tuned = config.tune_decoder.then(|| network.decoder.clone());
        Ok(CaptureModel::new(config.model.clone(), network.encoder.clone(), VqVaeBundle::from_bytes(prior_bytes)?, tuned))
    };
    let cross_entropy = CrossEntropyLossConfig::new().init(&device);
    let started = Instant::now() - std::time::Duration::from_secs_f64(state.seconds);
    while state.step < config.steps {
        let step = state.step;
        let mut rng = SmallRng::seed_from_u64(config.seed.wrapping_mul(1_000_003).wrapping_add(step as u64));
        let batch = make_batch(config, train_set, &train_data, real_data.as_ref(), Modalities { descriptions, views }, &prior, &mut rng, &device)?;
        let logits = network.encoder.forward(batch.imu, batch.present, batch.text, batch.image);
        let mut classification = Vec::new();
        let mut selected = Vec::new();
        for ((part_logits, target), codebook) in logits.into_iter().zip(batch.targets).zip(&codebooks) {
            let [b, t, k] = part_logits.dims();
            classification.push(cross_entropy.forward(part_logits.clone().reshape([b * t, k]), target).reshape([1]));
            let weights = match config.gumbel_noise {
                true => gumbel_softmax(part_logits, config.gumbel_tau, hard_selection),
                false => softmax(part_logits.div_scalar(config.gumbel_tau), 2),
            };
            selected.push(mix_codes(weights, codebook.clone()));
        }
        let classification = Tensor::cat(classification, 0).mean();
        let decoded = network.decoder.decode_frames(Tensor::cat(selected, 1));
        let reconstruction = feature_loss(decoded, batch.features, config.position_weight);
        let loss = classification.clone().mul_scalar(config.classification_weight)
            + reconstruction.clone().mul_scalar(config.reconstruction_weight);
        let loss_value = finite_value(&loss, step)?;
        let mut gradients = loss.backward();
        // The image projection's gradients first, stepped at their own rate (one optimizer: its
        // state is per parameter).
        let image_grads = network.encoder.image_projection().map(|projection| GradientsParams::from_module(&mut gradients, projection));
        let grads = GradientsParams::from_grads(gradients, &network);
        let rate = learning_rate(config.learning_rate, config.warmup_steps, config.steps, step);
        network = optimizer.step(rate, network, grads);
        if let Some(image_grads) = image_grads {
            network = optimizer.step(rate * config.image_rate_factor, network, image_grads);
        }
        state.step += 1;
        let done = state.step == config.steps;
        if state.step % config.validate_every == 0 || done {
            let model = capture_model(&network)?;
            let point = validate(state.step, &validation_data, |data| rotating_configuration_mpjpe(&model, &data.joints, &data.signals))?;
            println!(
                "step {} loss {loss_value:.4} (codes {:.4}, reconstruction {:.4}) val MPJPE {} ({:.0} s)",
                state.step,
                classification.into_scalar::<f32>(),
                reconstruction.into_scalar::<f32>(),
                point.describe(),
                started.elapsed().as_secs_f64()
            );
            state.validated(point);
            // The same windows given each modality the encoder reads, and all of them.
            let mut contexts: Vec<(&str, &mut Vec<ValidationPoint>, PerSet, PerSet)> = Vec::new();
            if let Some(descriptions) = descriptions {
                contexts.push(("reference descriptions", &mut state.validation_described, Some(&descriptions.validation), None));
            }
            if let Some(views) = views {
                contexts.push(("views", &mut state.validation_viewed, None, Some(&views.validation)));
                if let Some(descriptions) = descriptions {
                    contexts.push(("views and reference descriptions", &mut state.validation_full, Some(&descriptions.validation), Some(&views.validation)));
                }
            }
            for (what, curve, texts, images) in contexts {
                let given: Vec<_> = validation_data.iter().enumerate().map(|(i, (name, data))| (name.clone(), (data, texts.map(|t| &t[i]), images.map(|v| &v[i])))).collect();
                let point = validate(state.step, &given, |(data, texts, images)| {
                    let capture = ContextCapture { model: &model, descriptions: texts.map(|t| t as &dyn FeatureSource), views: images.map(|v| v as &dyn FeatureSource) };
                    rotating_configuration_mpjpe(&capture, &data.joints, &data.signals)
                })?;
                println!("step {} val MPJPE with {what} {}", state.step, point.describe());
                curve.push(point);
            }
        }
        if state.step % config.checkpoint_every == 0 || done {
            state.seconds = started.elapsed().as_secs_f64();
            let model = capture_model(&network)?;
            checkpoint.save(&model.encoder_bytes(Precision::Full)?, &optimizer, &state)?;
        }
    }
    let model = capture_model(&network)?;
    let data = DataFacts { data: format!("{} (motion data as virtual IMUs)", data.data), licence: data.licence.clone() };
    let mut record = TrainRecord::new(config.clone(), command, &data, train_set);
    record.prior = Some(prior_path.display().to_string());
    record.init = config.init_from.clone();
    record.steps_done = state.step;
    record.seconds = started.elapsed().as_secs_f64();
    record.validation = state.validation;
    record.validation_by_set = state.validation_by_set;
    record.validation_described = state.validation_described;
    record.validation_viewed = state.validation_viewed;
    record.validation_full = state.validation_full;
    Ok((model.encoder_bytes(Precision::Full)?, record))
}

#[cfg(test)]
mod tests {
    use super::Views;

    #[test]
    fn view_statistics_are_each_numbers_mean_and_spread_over_the_training_views() {
        let views = Views { train: vec![vec![1.0, 5.0, 2.0], vec![3.0, 5.0, 2.0], vec![5.0, 5.0, 8.0]], validation: Vec::new() };
        let (mean, std) = views.statistics();
        assert_eq!(mean, vec![3.0, 5.0, 4.0]);
        let expected = [(8.0f32 / 3.0).sqrt(), 0.0, 8.0f32.sqrt()];
        assert!(std.iter().zip(expected).all(|(s, e)| (s - e).abs() < 1e-6), "{std:?}");
    }
}
