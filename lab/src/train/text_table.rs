//! `train text-table`: the offline sentence encoder ([`ego4o::text::StaticTextEncoder`]) fitted
//! to MiniLM. Each word piece of the training descriptions gets a vector, `[CLS]` and `[SEP]` one
//! shared vector, so that the mean over a description's positions matches MiniLM's sentence
//! feature: ridge regression in closed form, its strength chosen on the validation
//! descriptions. Everyday words the descriptions never use (a list written without reading the
//! held-out phrasings) get MiniLM's feature of the word alone, scaled like the fitted rows.

use std::collections::{BTreeSet, HashMap};
use std::path::PathBuf;
use std::time::Instant;

use ego4o::text::StaticTextEncoder;
use ego4o::text::wordpiece::Piece;
use ego4o::understanding::Phrasing;
use ego4o_text::TextEncoder;
use serde::Serialize;

use crate::Result;
use crate::linear::cholesky_solve;
use crate::data::dataset::load_windows;
use crate::data::described::{description_features, window_descriptions};
use crate::data::manifest::{DEFAULT_MANIFEST, Manifest, parse_parts};

/// Also its flags.
#[derive(Clone, Debug, clap::Args)]
pub struct TextTableOptions {
    #[arg(long, default_value = ego4o_text::DEFAULT_MODEL_DIR)]
    pub text_model: PathBuf,
    #[arg(long, default_value = DEFAULT_MANIFEST)]
    pub manifest: PathBuf,
    /// The motion whose descriptions the table fits (the encoder's training data).
    #[arg(long, default_value = "bandai:train,hdm05:train")]
    pub train: String,
    /// Whose held-out descriptions choose the ridge strength.
    #[arg(long, default_value = "bandai:val,hdm05:val")]
    pub val: String,
    /// Training phrasings drawn per window.
    #[arg(long, default_value_t = 3)]
    pub phrasings: u64,
    #[arg(long, value_delimiter = ',', default_value = "0.001,0.01,0.1,1")]
    pub ridge: Vec<f64>,
    /// Writes `<out>.bin` and its record `<out>.json`.
    #[arg(long, default_value = "weights/text-static")]
    pub out: PathBuf,
}

/// Everyday words for motion a person might type, given MiniLM's feature of the word alone.
const EVERYDAY_WORDS: &[&str] = &[
    "sit", "sits", "sitting", "sat", "seated", "chair", "sofa", "stand", "stands", "standing", "stood", "up", "down", "jump", "jumps",
    "jumping", "hop", "hopping", "skip", "skipping", "dance", "dances", "dancing", "squat", "squatting", "crouch", "crouching", "kneel",
    "kneeling", "lie", "lying", "lies", "floor", "ground", "bed", "climb", "climbing", "stairs", "steps", "upstairs", "downstairs", "cycle",
    "cycling", "bike", "ride", "riding", "swim", "swimming", "kick", "kicking", "punch", "punching", "throw", "throwing", "catch",
    "catching", "ball", "push", "pushing", "pull", "pulling", "lift", "lifting", "carry", "carrying", "pick", "picking", "reach",
    "reaching", "grab", "point", "pointing", "clap", "clapping", "wave", "waving", "raise", "raising", "lower", "lowering", "stretch",
    "stretching", "bend", "bending", "bow", "bowing", "nod", "nodding", "shake", "shaking", "look", "looking", "turn", "turning",
    "spin", "spinning", "rotate", "left", "right", "forward", "forwards", "backward", "backwards", "sideways", "around", "circle",
    "straight", "slowly", "quickly", "fast", "slow", "walk", "walking", "run", "running", "jog", "jogging", "sprint", "sprinting",
    "march", "marching", "sneak", "sneaking", "tiptoe", "limp", "limping", "stumble", "fall", "falling", "rest", "resting", "still",
    "idle", "waiting", "wait", "talk", "talking", "phone", "typing", "eating", "drinking", "cooking", "cleaning", "sweeping", "arm",
    "arms", "hand", "hands", "leg", "legs", "foot", "feet", "knee", "knees", "head", "body", "shoulder", "shoulders", "hip", "hips",
    "wrist", "both", "one", "other", "again", "twice", "repeatedly", "happy", "sad", "angry", "tired", "old", "young", "proud",
    "relaxed", "nervous", "excited", "exercise", "exercising", "workout", "yoga", "boxing", "tennis", "golf", "football", "basketball",
];

/// A description as the fit reads it: counts of its pieces that may get a vector, its length in
/// positions (`[CLS]` and `[SEP]` included), and MiniLM's feature.
struct Sample {
    counts: Vec<(usize, f64)>,
    positions: f64,
    target: Vec<f32>,
}

/// The record beside the table.
#[derive(Serialize)]
struct TextTableRecord {
    command: String,
    source: String,
    data: String,
    licence: String,
    train_descriptions: usize,
    fitted_pieces: usize,
    everyday_pieces: usize,
    /// Mean cosine to MiniLM on the validation descriptions at each ridge strength.
    validation_cosine: Vec<(f64, f64)>,
    ridge: f64,
    tokenizer_disagreements: usize,
    bytes: usize,
    seconds: f64,
}

/// Unit-length copy.
fn unit(v: &[f64]) -> Vec<f64> {
    let norm = v.iter().map(|x| x * x).sum::<f64>().sqrt().max(1e-12);
    v.iter().map(|x| x / norm).collect()
}

pub fn cosine(a: &[f32], b: &[f32]) -> f64 {
    let dot: f64 = a.iter().zip(b).map(|(x, y)| *x as f64 * *y as f64).sum();
    let norm = |v: &[f32]| v.iter().map(|x| (*x as f64).powi(2)).sum::<f64>().sqrt().max(1e-12);
    dot / (norm(a) * norm(b))
}

/// Solves `(G + ridge * I_rows) X = R`; the last unknown (the ends' vector) is not regularised.
/// `g` is `n x n` row-major, `r` is `n x width`.
fn ridge_solve(g: &[f64], r: &[f64], n: usize, width: usize, ridge: f64) -> Result<Vec<f64>> {
    let mut a = g.to_vec();
    for i in 0..n - 1 {
        a[i * n + i] += ridge;
    }
    // A tiny jitter keeps the ends' row positive if no sample had it (none lacks it).
    a[(n - 1) * n + n - 1] += 1e-9;
    cholesky_solve(&a, r, n, width).ok_or_else(|| "the text table's normal equations are not positive definite".into())
}

pub fn train_text_table(options: &TextTableOptions, command: &str) -> Result<()> {
    let started = Instant::now();
    let manifest = Manifest::load(&options.manifest)?;
    let encoder = TextEncoder::load(&options.text_model)?;
    let vocabulary = encoder.vocabulary();
    let provisional = StaticTextEncoder::new(vocabulary.clone(), &[], Vec::new(), vec![0.0; ego4o_text::FEATURE_WIDTH], serde_json::json!({}))?;
    let texts_of = |parts: &str, phrasings: &dyn Fn(usize) -> Vec<Phrasing>| -> Result<Vec<String>> {
        let set = load_windows(&manifest.files_of(&parse_parts(parts)?)?, 32, true)?;
        let mut texts = Vec::new();
        for k in 0..phrasings(0).len() {
            texts.extend(window_descriptions(&set, |i| phrasings(i)[k])?);
        }
        texts.sort_unstable();
        texts.dedup();
        Ok(texts)
    };
    let train_texts = texts_of(&options.train, &|i| (0..options.phrasings).map(|k| Phrasing::Training(i as u64 * options.phrasings + k)).collect())?;
    let val_texts = texts_of(&options.val, &|_| vec![Phrasing::Reference])?;
    println!("{} distinct training descriptions, {} validation", train_texts.len(), val_texts.len());
    // Our tokenisation must be MiniLM's: count where it is not.
    let mut disagreements = 0;
    let pieces_of = |text: &str| -> Vec<u32> { provisional.vocab().pieces(text).into_iter().map(|p| match p { Piece::Known(id) => id, Piece::Unknown => 100 }).collect() };
    for text in train_texts.iter().chain(&val_texts) {
        if pieces_of(text) != encoder.word_pieces(text)? {
            disagreements += 1;
        }
    }
    println!("tokenisation differs from the tokenizers crate on {disagreements} descriptions");
    let fitted: BTreeSet<u32> = train_texts.iter().flat_map(|t| pieces_of(t)).collect();
    let row_of: HashMap<u32, usize> = fitted.iter().enumerate().map(|(row, &id)| (id, row)).collect();
    let samples_of = |texts: &[String]| -> Result<Vec<Sample>> {
        let targets = description_features(&encoder, texts)?;
        Ok(texts
            .iter()
            .zip(targets)
            .map(|(text, target)| {
                let pieces = pieces_of(text);
                let mut counts: HashMap<usize, f64> = HashMap::new();
                for id in &pieces {
                    if let Some(&row) = row_of.get(id) {
                        *counts.entry(row).or_default() += 1.0;
                    }
                }
                Sample { counts: counts.into_iter().collect(), positions: pieces.len() as f64 + 2.0, target }
            })
            .collect())
    };
    let train = samples_of(&train_texts)?;
    let width = ego4o_text::FEATURE_WIDTH;
    let n = fitted.len() + 1;
    let ends = n - 1;
    let (mut g, mut r) = (vec![0.0; n * n], vec![0.0; n * width]);
    for sample in &train {
        // The mean over positions: each piece's count, and two ends, over the length.
        let mut a: Vec<(usize, f64)> = sample.counts.iter().map(|&(row, c)| (row, c / sample.positions)).collect();
        a.push((ends, 2.0 / sample.positions));
        for &(i, ai) in &a {
            for &(j, aj) in &a {
                g[i * n + j] += ai * aj;
            }
            for (c, &t) in sample.target.iter().enumerate() {
                r[i * width + c] += ai * t as f64;
            }
        }
    }
    let validation = samples_of(&val_texts)?;
    let pooled = |x: &[f64], sample: &Sample| -> Vec<f32> {
        let mut sum: Vec<f64> = x[ends * width..].iter().map(|v| 2.0 * v).collect();
        for &(row, count) in &sample.counts {
            sum.iter_mut().zip(&x[row * width..(row + 1) * width]).for_each(|(s, v)| *s += count * v);
        }
        unit(&sum).into_iter().map(|v| v as f32).collect()
    };
    let mut scored = Vec::new();
    for &ridge in &options.ridge {
        let x = ridge_solve(&g, &r, n, width, ridge)?;
        let mean = validation.iter().map(|s| cosine(&pooled(&x, s), &s.target)).sum::<f64>() / validation.len().max(1) as f64;
        println!("ridge {ridge}: validation cosine {mean:.4}");
        scored.push((ridge, mean, x));
    }
    let (ridge, _, x) = scored.iter().max_by(|a, b| a.1.total_cmp(&b.1)).ok_or("no ridge strength to try")?;
    let validation_cosine: Vec<(f64, f64)> = scored.iter().map(|(r, c, _)| (*r, *c)).collect();
    // Everyday words: MiniLM's feature of the word alone, at the fitted rows' mean length.
    let mean_norm = (0..fitted.len()).map(|row| x[row * width..(row + 1) * width].iter().map(|v| v * v).sum::<f64>().sqrt()).sum::<f64>() / fitted.len().max(1) as f64;
    let mut row_ids: Vec<u32> = fitted.iter().copied().collect();
    let mut table: Vec<f32> = x[..fitted.len() * width].iter().map(|&v| v as f32).collect();
    let mut everyday = 0;
    for word in EVERYDAY_WORDS {
        if let [Piece::Known(id)] = provisional.vocab().pieces(word)[..]
            && !row_of.contains_key(&id) && !row_ids.contains(&id) {
                let feature = encoder.sentence_features(&[word])?.remove(0);
                row_ids.push(id);
                table.extend(feature.iter().map(|v| (*v as f64 * mean_norm) as f32));
                everyday += 1;
            }
    }
    let ends_vector: Vec<f32> = x[ends * width..].iter().map(|&v| v as f32).collect();
    let facts = serde_json::json!({ "distilled_from": options.text_model.display().to_string(), "ridge": ridge, "fitted_pieces": fitted.len(), "everyday_pieces": everyday });
    let table = StaticTextEncoder::new(vocabulary, &row_ids, table, ends_vector, facts)?;
    let bytes = table.to_bytes()?;
    let out = options.out.with_extension("bin");
    if let Some(dir) = out.parent() {
        std::fs::create_dir_all(dir)?;
    }
    std::fs::write(&out, &bytes)?;
    let record = TextTableRecord {
        command: command.to_string(),
        source: format!("fitted to {} on the label + fact descriptions of {} (hop 32, mirrored), {} training phrasings each", options.text_model.display(), options.train, options.phrasings),
        data: format!("Bandai-Namco 1+2 and HDM05 training clips' labels and kinematic facts ({}); ridge strength chosen on {}'s held-out phrasing", options.train, options.val),
        licence: "Apache-2.0 (all-MiniLM-L6-v2, its vocabulary); descriptions from Bandai-Namco (CC BY-NC 4.0) and HDM05 (research use)".into(),
        train_descriptions: train_texts.len(),
        fitted_pieces: fitted.len(),
        everyday_pieces: everyday,
        validation_cosine,
        ridge: *ridge,
        tokenizer_disagreements: disagreements,
        bytes: bytes.len(),
        seconds: started.elapsed().as_secs_f64(),
    };
    std::fs::write(options.out.with_extension("json"), serde_json::to_vec_pretty(&record)?)?;
    println!("wrote {} ({} bytes, {} + {} pieces, ridge {ridge})", out.display(), bytes.len(), fitted.len(), everyday);
    Ok(())
}
