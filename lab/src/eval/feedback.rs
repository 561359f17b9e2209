//! The paper's "Ego4o-LLM descriptions for better MoCap": capture from the IMUs alone, describe
//! the captured codes as the server's `/api/describe` does (E_M's motion tokens through
//! SmolLM2, greedy), and give that text's MiniLM feature back to the encoder's text token.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::Instant;

use ego4o::capture::CaptureModel;
use ego4o::sensors::ImuWindow;
use ego4o::sensors::slot::{CONFIGURATIONS, parse_configuration};
use ego4o::sensors::virtual_imu::sensed_window;
use ego4o_language::describe::{DESCRIPTION_TOKENS, DescriptionModel};
use ego4o_language::generate::{GenerationOptions, keep_reading};
use ego4o_text::TextEncoder;
use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};
use serde::{Deserialize, Serialize};

use super::capture::FeatureSource;
use super::describe::description_model;
use crate::Result;
use crate::data::dataset::WindowSet;
use crate::data::described::description_features;
use crate::data::read_file;

/// The `eval capture` and `train encoder` flags of the generated descriptions.
#[derive(Clone, Debug, clap::Args)]
pub struct GenerationFlags {
    #[arg(long, default_value = ego4o_language::DEFAULT_MODEL)]
    pub language_model: PathBuf,
    /// The trained motion embedding (`train describe`).
    #[arg(long, default_value = "weights/describe-cpu.safetensors")]
    pub motion_embedding: PathBuf,
    /// The token limit of a description.
    #[arg(long, default_value_t = DESCRIPTION_TOKENS)]
    pub max_tokens: usize,
}

/// Descriptions generated from a first capture's codes, as sentence features.
pub struct GeneratedDescriptions<'a> {
    first_pass: &'a CaptureModel,
    describer: DescriptionModel,
    text_encoder: &'a TextEncoder,
    generation: GenerationOptions,
    /// Text and feature by the codes described: generation is greedy, so equal codes get equal
    /// text, and every method given generated descriptions reads the same ones.
    memo: Mutex<HashMap<Vec<u32>, (String, Vec<f32>)>>,
    seconds: Mutex<f64>,
    from_cache: usize,
    /// Where the texts are kept between runs, if anywhere.
    cache: Option<PathBuf>,
}

/// One generated description as a cache file keeps it.
#[derive(Serialize, Deserialize)]
struct CachedDescription {
    codes: Vec<u32>,
    text: String,
}

/// How many descriptions were generated, how long it took, and a few to read.
#[derive(Clone, Debug, Serialize)]
pub struct GenerationFacts {
    pub language_model: String,
    pub motion_embedding: String,
    pub max_tokens: usize,
    /// Distinct first captures described (equal codes share one description).
    pub descriptions: usize,
    /// Of those, the ones read from `--descriptions-cache` rather than generated in this run.
    pub from_cache: usize,
    /// Generating and encoding the others.
    pub seconds: f64,
    pub examples: Vec<String>,
}

impl<'a> GeneratedDescriptions<'a> {
    /// Captures through `first_pass` (the IMUs alone, no optimisation) and describes with the
    /// models `flags` name. Texts in `cache` (codes and text, from an earlier run with the same
    /// models: generation is deterministic) are not generated again; new ones are added to it.
    pub fn new(first_pass: &'a CaptureModel, text_encoder: &'a TextEncoder, flags: &GenerationFlags, cache: Option<&Path>) -> Result<Self> {
        let mut memo = HashMap::new();
        if let Some(path) = cache.filter(|p| p.exists()) {
            let cached: Vec<CachedDescription> = serde_json::from_slice(&read_file(path)?)?;
            let texts: Vec<String> = cached.iter().map(|c| c.text.clone()).collect();
            for (entry, feature) in cached.into_iter().zip(description_features(text_encoder, &texts)?) {
                memo.insert(entry.codes, (entry.text, feature));
            }
            println!("{} generated descriptions read from {}", memo.len(), path.display());
        }
        Ok(Self {
            first_pass,
            describer: description_model(&flags.language_model, &flags.motion_embedding, &first_pass.prior)?,
            text_encoder,
            generation: GenerationOptions::within(flags.max_tokens),
            from_cache: memo.len(),
            memo: Mutex::new(memo),
            seconds: Mutex::default(),
            cache: cache.map(Path::to_path_buf),
        })
    }

    fn save(&self) -> Result<()> {
        let Some(path) = &self.cache else { return Ok(()) };
        let memo = self.memo.lock().expect("memo lock");
        let cached: Vec<CachedDescription> = memo.iter().map(|(codes, (text, _))| CachedDescription { codes: codes.clone(), text: text.clone() }).collect();
        std::fs::write(path, serde_json::to_vec(&cached)?)?;
        Ok(())
    }

    /// The description of each window's first capture, and its feature. Codes not met before are
    /// described one by one (generation is per prompt) and their texts encoded together.
    pub fn describe(&self, windows: &[ImuWindow]) -> Result<Vec<(String, Vec<f32>)>> {
        let captures = self.first_pass.capture(windows)?;
        let started = Instant::now();
        let mut new_codes: Vec<&Vec<u32>> = Vec::new();
        let mut new_texts: Vec<String> = Vec::new();
        for capture in &captures {
            let known = self.memo.lock().expect("memo lock").contains_key(&capture.codes) || new_codes.contains(&&capture.codes);
            if !known {
                let text = self.describer.describe(std::slice::from_ref(&capture.codes), self.generation, keep_reading)?.text;
                new_codes.push(&capture.codes);
                new_texts.push(text.trim().to_string());
            }
        }
        if !new_texts.is_empty() {
            let features = description_features(self.text_encoder, &new_texts)?;
            let mut memo = self.memo.lock().expect("memo lock");
            for ((codes, text), feature) in new_codes.into_iter().zip(new_texts).zip(features) {
                memo.insert(codes.clone(), (text, feature));
            }
            drop(memo);
            *self.seconds.lock().expect("timing lock") += started.elapsed().as_secs_f64();
            self.save()?;
        }
        let memo = self.memo.lock().expect("memo lock");
        Ok(captures.iter().map(|capture| memo[&capture.codes].clone()).collect())
    }

    pub fn facts(&self, flags: &GenerationFlags) -> GenerationFacts {
        let memo = self.memo.lock().expect("memo lock");
        let mut examples: Vec<String> = memo.values().map(|(text, _)| text.clone()).collect();
        examples.sort_unstable();
        examples.dedup();
        let step = examples.len().div_ceil(5).max(1);
        GenerationFacts {
            language_model: flags.language_model.display().to_string(),
            motion_embedding: flags.motion_embedding.display().to_string(),
            max_tokens: flags.max_tokens,
            descriptions: memo.len(),
            from_cache: self.from_cache,
            seconds: *self.seconds.lock().expect("timing lock"),
            examples: examples.into_iter().step_by(step).collect(),
        }
    }
}

impl FeatureSource for GeneratedDescriptions<'_> {
    fn features(&self, windows: &[ImuWindow], _first: usize) -> ego4o::Result<Vec<Vec<f32>>> {
        let described = self.describe(windows).map_err(|e| ego4o::Error::Model(format!("generating a description: {e}")))?;
        Ok(described.into_iter().map(|(_, feature)| feature).collect())
    }
}

/// Training windows with the description generated from their first capture in one
/// configuration (clean sensors): what the paper's fine-tune on generated descriptions reads.
pub struct GeneratedPool {
    /// Indices into the training set.
    pub windows: Vec<usize>,
    pub configurations: Vec<&'static str>,
    pub features: Vec<Vec<f32>>,
}

/// `count` windows of `set` drawn with `seed`, each with a configuration drawn likewise, described
/// from `first_pass`'s codes. The texts are kept in `cache` (by codes, as `--descriptions-cache`
/// keeps them) as they are made, about 0.8 s each, so a stopped run goes on where it was.
pub fn generated_pool(first_pass: &CaptureModel, set: &WindowSet, count: usize, seed: u64, text_encoder: &TextEncoder, flags: &GenerationFlags, cache: &Path) -> Result<GeneratedPool> {
    let mut rng = SmallRng::seed_from_u64(seed);
    let count = count.min(set.windows.len());
    let windows: Vec<usize> = rand::seq::index::sample(&mut rng, set.windows.len(), count).into_vec();
    let configurations: Vec<&'static str> = windows.iter().map(|_| CONFIGURATIONS[rng.random_range(0..CONFIGURATIONS.len())]).collect();
    let describer = GeneratedDescriptions::new(first_pass, text_encoder, flags, Some(cache))?;
    let started = Instant::now();
    let mut features = Vec::with_capacity(count);
    for chunk in (0..count).collect::<Vec<_>>().chunks(50) {
        let sensed = chunk
            .iter()
            .map(|&i| {
                let (_, signals) = sensed_window(&set.windows[windows[i]])?;
                signals.keep(&parse_configuration(configurations[i])?, None, &mut rng)
            })
            .collect::<ego4o::Result<Vec<_>>>()?;
        let described = describer.describe(&sensed)?;
        println!("described {} of {count} training windows ({:.0} s): {:?}", features.len() + described.len(), started.elapsed().as_secs_f64(), described.last().map(|(text, _)| text));
        features.extend(described.into_iter().map(|(_, feature)| feature));
    }
    Ok(GeneratedPool { windows, configurations, features })
}
