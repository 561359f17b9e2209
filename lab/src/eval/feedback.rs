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
use ego4o_language::describe::DescriptionModel;
use ego4o_language::generate::GenerationOptions;
use ego4o_text::TextEncoder;
use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};
use serde::Serialize;

use super::capture::DescriptionSource;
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
    /// The server's default token limit for a description.
    #[arg(long, default_value_t = 40)]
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
#[derive(Serialize, serde::Deserialize)]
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
            generation: GenerationOptions { max_tokens: flags.max_tokens, deadline: None },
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

    /// The description of each window's first capture, and its feature.
    pub fn describe(&self, windows: &[ImuWindow]) -> Result<Vec<(String, Vec<f32>)>> {
        let captures = self.first_pass.capture(windows)?;
        let mut described = Vec::with_capacity(windows.len());
        let mut generated = false;
        for capture in captures {
            let known = self.memo.lock().expect("memo lock").get(&capture.codes).cloned();
            let entry = match known {
                Some(entry) => entry,
                None => {
                    let started = Instant::now();
                    let text = self.describer.describe(std::slice::from_ref(&capture.codes), self.generation, |_| {})?.text.trim().to_string();
                    let feature = self.text_encoder.sentence_features(&[text.as_str()])?.remove(0);
                    *self.seconds.lock().expect("timing lock") += started.elapsed().as_secs_f64();
                    let entry = (text, feature);
                    self.memo.lock().expect("memo lock").insert(capture.codes, entry.clone());
                    generated = true;
                    entry
                }
            };
            described.push(entry);
        }
        if generated {
            self.save()?;
        }
        Ok(described)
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

impl DescriptionSource for GeneratedDescriptions<'_> {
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

/// One generated description of the pool, as its cache file keeps it.
#[derive(Clone, Debug, PartialEq, Serialize, serde::Deserialize)]
struct PoolEntry {
    window: usize,
    configuration: String,
    text: String,
}

/// `count` windows of `set` drawn with `seed`, each with a configuration drawn likewise, described
/// from `first_pass`'s codes. Texts are kept in `cache` as they are made (about 0.8 s each), so
/// a stopped run goes on where it was.
pub fn generated_pool(first_pass: &CaptureModel, set: &WindowSet, count: usize, seed: u64, text_encoder: &TextEncoder, flags: &GenerationFlags, cache: &Path) -> Result<GeneratedPool> {
    let mut rng = SmallRng::seed_from_u64(seed);
    let count = count.min(set.windows.len());
    let windows: Vec<usize> = rand::seq::index::sample(&mut rng, set.windows.len(), count).into_vec();
    let configurations: Vec<&'static str> = windows.iter().map(|_| CONFIGURATIONS[rng.random_range(0..CONFIGURATIONS.len())]).collect();
    let mut entries: Vec<PoolEntry> = match cache.exists() {
        true => serde_json::from_slice(&read_file(cache)?)?,
        false => Vec::new(),
    };
    let drawn = |i: usize| (windows[i], configurations[i]);
    if entries.iter().enumerate().any(|(i, e)| i >= count || (e.window, e.configuration.as_str()) != drawn(i)) {
        return Err(format!("{} holds descriptions of other windows than this run draws: remove it", cache.display()).into());
    }
    if entries.len() < count {
        let describer = GeneratedDescriptions::new(first_pass, text_encoder, flags, None)?;
        let started = Instant::now();
        let done = entries.len();
        for chunk in (done..count).collect::<Vec<_>>().chunks(50) {
            let sensed = chunk
                .iter()
                .map(|&i| {
                    let (_, signals) = sensed_window(&set.windows[windows[i]])?;
                    signals.keep(&parse_configuration(configurations[i])?, None, &mut rng)
                })
                .collect::<ego4o::Result<Vec<_>>>()?;
            for (&i, (text, _)) in chunk.iter().zip(describer.describe(&sensed)?) {
                entries.push(PoolEntry { window: windows[i], configuration: configurations[i].to_string(), text });
            }
            std::fs::write(cache, serde_json::to_vec_pretty(&entries)?)?;
            let made = entries.len() - done;
            println!("generated {} of {count} training descriptions ({:.2} s each): {:?}", entries.len(), started.elapsed().as_secs_f64() / made as f64, entries.last().map(|e| &e.text));
        }
    }
    let texts: Vec<String> = entries.into_iter().map(|e| e.text).collect();
    Ok(GeneratedPool { windows, configurations, features: description_features(text_encoder, &texts)? })
}
