//! `eval describe`: descriptions of Bandai windows scored against held-out references (made from
//! the clips' labels and facts measured from the true joints, in the phrasings training never
//! saw), by four routes side by side: the trained motion embedding E_M before SmolLM2
//! (`motion_tokens`), the description of the nearest training window by its codes
//! (`retrieval`), SmolLM2 asked with no motion (`no_motion`, the floor), and SmolLM2 given the
//! measured facts as text (`facts_prompt`); each from the true codes and from Ego4o-IMU's codes
//! with 1, 2 and 3 virtual IMUs (`imu_k`: window `i` takes the `i mod n`-th of the `n`
//! configurations of `k` sensors). Metrics: [`text_metrics`], and the content, style and
//! direction read back from the text ([`ego4o::understanding::read_back`]).

pub mod bertscore;
pub mod folder;
pub mod text_metrics;

use std::path::{Path, PathBuf};
use std::time::Instant;

use ego4o::prior::bundle::VqVaeBundle;
use ego4o::sensors::slot::{CONFIGURATIONS, parse_configuration};
use ego4o::understanding::{MotionFacts, Phrasing, read_back};
use ego4o_language::chat::{Segment, user_turn};
use ego4o_language::describe::{DESCRIPTION_TOKENS, DescriptionModel, QUESTIONS, facts_question};
use ego4o_language::generate::{GenerationOptions, keep_reading};
use rand::SeedableRng;
use rand::rngs::SmallRng;
use serde::Serialize;

use super::capture::sensor_count;
use super::inputs::{CaptureWeights, sensed, spread};
use crate::Result;
use crate::data::dataset::load_windows;
use crate::data::described::{DESCRIBE_HOP, DescribedWindow, described_windows};
use crate::data::manifest::{DEFAULT_MANIFEST, Manifest, Part, Split};
use crate::plot::grouped_bars;
use crate::report::{OrderedMap, command, table, write_plot, write_report};
use bertscore::{bertscore_f1, reference_pieces};
use ego4o_text::TextEncoder;
use text_metrics::{cider, corpus_bleu, rouge_l, words};

/// Also the `eval describe` flags.
#[derive(Clone, Debug, clap::Args)]
pub struct DescribeEvalOptions {
    /// The trained motion embedding (`train describe`).
    #[arg(long, default_value = "weights/describe-cpu.safetensors")]
    pub embedding: PathBuf,
    #[command(flatten)]
    pub weights: CaptureWeights,
    #[arg(long, default_value = ego4o_language::DEFAULT_MODEL)]
    pub language_model: PathBuf,
    /// MiniLM, for the BERTScore-style F1.
    #[arg(long, default_value = ego4o_text::DEFAULT_MODEL_DIR)]
    pub text_model: PathBuf,
    #[arg(long, default_value = DEFAULT_MANIFEST)]
    pub manifest: PathBuf,
    /// `test`, or `val` to choose settings without looking at the test set.
    #[arg(long, value_enum, default_value = "test")]
    pub part: Split,
    /// Windows described, evenly spread over the split (generation is the slow part).
    #[arg(long, default_value_t = 100)]
    pub windows: usize,
    /// The inputs scored.
    #[arg(long, value_enum, value_delimiter = ',', default_value = "true_codes,imu_1,imu_2,imu_3")]
    pub inputs: Vec<DescribeInput>,
    #[arg(long, default_value_t = DESCRIPTION_TOKENS)]
    pub max_tokens: usize,
    /// Describe every clip of this folder of motion files instead (unscored:
    /// `reports/describe-folder.*`).
    #[arg(long)]
    pub folder: Option<PathBuf>,
    #[arg(long, default_value = "reports")]
    pub reports: PathBuf,
}

/// Where a description comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Route {
    /// E_M's motion features before the question, through SmolLM2.
    MotionTokens,
    /// The description of the nearest training window by its codes.
    Retrieval,
    /// SmolLM2 asked with no motion: the floor.
    NoMotion,
    /// SmolLM2 given the facts measured from the motion at hand, as text.
    FactsPrompt,
}

impl Route {
    pub const ALL: [Route; 4] = [Route::MotionTokens, Route::Retrieval, Route::NoMotion, Route::FactsPrompt];

    /// The key its rows are written under.
    pub fn key(self) -> &'static str {
        match self {
            Route::MotionTokens => "motion_tokens",
            Route::Retrieval => "retrieval",
            Route::NoMotion => "no_motion",
            Route::FactsPrompt => "facts_prompt",
        }
    }
}

impl Serialize for Route {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> std::result::Result<S::Ok, S::Error> {
        serializer.serialize_str(self.key())
    }
}

/// The codes a description is made from.
/// Its flag value is also the key its rows are written under.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum DescribeInput {
    /// The VQ-VAE encoder's codes of the true motion.
    #[value(name = "true_codes")]
    TrueCodes,
    /// Ego4o-IMU's codes from one virtual IMU.
    #[value(name = "imu_1")]
    Imu1,
    #[value(name = "imu_2")]
    Imu2,
    #[value(name = "imu_3")]
    Imu3,
}

impl DescribeInput {
    pub fn key(self) -> String {
        clap::ValueEnum::to_possible_value(&self).expect("no input is skipped").get_name().to_string()
    }

    /// Virtual IMUs worn, `None` for the true codes.
    fn sensors(self) -> Option<usize> {
        match self {
            DescribeInput::TrueCodes => None,
            DescribeInput::Imu1 => Some(1),
            DescribeInput::Imu2 => Some(2),
            DescribeInput::Imu3 => Some(3),
        }
    }
}

impl Serialize for DescribeInput {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> std::result::Result<S::Ok, S::Error> {
        serializer.serialize_str(&self.key())
    }
}

/// One route from one input over the windows.
#[derive(Clone, Debug, Serialize)]
pub struct RowScores {
    pub bleu1: f64,
    pub bleu4: f64,
    pub rouge_l: f64,
    pub cider: f64,
    /// [`bertscore::bertscore_f1`], in [0, 1].
    pub bertscore_minilm: f64,
    /// Share of windows whose text names the clip's content label (in any phrasing).
    pub content_acc: f64,
    pub style_acc: f64,
    /// Share whose text names the direction of travel the true motion has (or none, in place).
    pub direction_acc: f64,
    /// The first three texts, to read.
    pub examples: Vec<String>,
}

#[derive(Clone, Debug, Serialize)]
pub struct DescribeReport {
    pub command: String,
    pub source: String,
    pub references: &'static str,
    pub windows: usize,
    /// `rows.<route>.<input>`.
    pub rows: OrderedMap<Route, OrderedMap<DescribeInput, RowScores>>,
    pub seconds: f64,
    /// `bench describe`'s figures (`reports/describe-speed.json`), when it has run.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub speed: Option<serde_json::Value>,
}

impl DescribeReport {
    /// ROUGE-L and content accuracy of each route, by input.
    fn plot(&self) -> String {
        let inputs: Vec<DescribeInput> = self.rows.0.first().map(|(_, inputs)| inputs.0.iter().map(|(input, _)| *input).collect()).unwrap_or_default();
        let categories: Vec<String> = inputs.iter().flat_map(|input| [format!("{} ROUGE-L", input.key()), format!("{} content", input.key())]).collect();
        let series: Vec<(String, Vec<f64>)> = self
            .rows
            .0
            .iter()
            .map(|(route, scores)| (route.key().to_string(), scores.0.iter().flat_map(|(_, s)| [100.0 * s.rouge_l, 100.0 * s.content_acc]).collect()))
            .collect();
        grouped_bars("Descriptions: ROUGE-L and content read back, by input and route", "%", &categories, &series)
    }
}

/// `speed` of the last `bench describe`, if any.
fn last_speed(reports: &std::path::Path) -> Option<serde_json::Value> {
    let text = std::fs::read_to_string(reports.join("describe-speed.json")).ok()?;
    serde_json::from_str::<serde_json::Value>(&text).ok()?.get("speed").cloned()
}

const REFERENCES: &str = "derived from Bandai's content and style labels and kinematic facts measured from the true joints (lab/src/data/described.rs), in the held-out phrasings; not human-written";

/// What one input gives each window: codes, and the facts of the motion those codes came with.
struct InputCodes {
    input: DescribeInput,
    codes: Vec<Vec<u32>>,
    facts: Vec<MotionFacts>,
}

/// The windows' held-out reference descriptions, as words and as MiniLM word pieces: the same
/// for every route and input.
struct References {
    words: Vec<Vec<String>>,
    pieces: Vec<Vec<Vec<f32>>>,
}

impl References {
    fn of(windows: &[DescribedWindow], text_encoder: &TextEncoder) -> Result<Self> {
        let texts: Vec<String> = windows.iter().map(|w| w.description(Phrasing::Reference)).collect();
        Ok(Self { words: texts.iter().map(|t| words(t)).collect(), pieces: reference_pieces(text_encoder, &texts)? })
    }
}

fn score(texts: &[String], windows: &[DescribedWindow], references: &References, text_encoder: &TextEncoder) -> Result<RowScores> {
    let candidates: Vec<Vec<String>> = texts.iter().map(|t| words(t)).collect();
    let (pieces, references) = (&references.pieces, &references.words);
    let share = |hit: &dyn Fn(usize) -> bool| (0..texts.len()).filter(|&i| hit(i)).count() as f64 / texts.len().max(1) as f64;
    let read: Vec<_> = texts.iter().map(|t| read_back(t)).collect();
    Ok(RowScores {
        bleu1: corpus_bleu(&candidates, references, 1),
        bleu4: corpus_bleu(&candidates, references, 4),
        rouge_l: rouge_l(&candidates, references),
        cider: cider(&candidates, references),
        bertscore_minilm: bertscore_f1(text_encoder, texts, pieces)?,
        content_acc: share(&|i| read[i].names_content_of(windows[i].labels.as_ref())),
        style_acc: share(&|i| read[i].names_style_of(windows[i].labels.as_ref())),
        direction_acc: share(&|i| read[i].direction == windows[i].facts.direction),
        examples: texts.iter().take(3).cloned().collect(),
    })
}

/// SmolLM2 and the motion embedding at these paths, for `prior`'s codebooks.
pub fn description_model(language_model: &Path, embedding: &Path, prior: &VqVaeBundle) -> Result<DescriptionModel> {
    let (parts, codebook_size, _) = prior.config.codebooks();
    Ok(DescriptionModel::load(language_model, embedding, parts, codebook_size)?)
}

/// The nearest training window by the number of codes that differ.
fn nearest<'a>(codes: &[u32], memory: &'a [DescribedWindow]) -> &'a DescribedWindow {
    memory.iter().min_by_key(|m| m.codes.iter().zip(codes).filter(|(a, b)| a != b).count()).expect("a retrieval memory")
}

pub fn run(options: &DescribeEvalOptions) -> Result<DescribeReport> {
    let started = Instant::now();
    let manifest = Manifest::load(&options.manifest)?;
    let part = Part { dataset: "bandai".into(), split: options.part };
    let (set, source) = spread(manifest.scoring_windows(&part)?, part.to_string(), Some(options.windows));
    let model = options.weights.model()?;
    let windows = described_windows(&set, &model.prior)?;
    let train_part = Part { dataset: "bandai".into(), split: Split::Train };
    let memory = described_windows(&load_windows(&manifest.files(&train_part)?, DESCRIBE_HOP, false)?, &model.prior)?;
    let (_, signals) = sensed(&set)?;
    let mut inputs = Vec::new();
    for &input in &options.inputs {
        let input = match input.sensors() {
            None => InputCodes { input, codes: windows.iter().map(|w| w.codes.clone()).collect(), facts: windows.iter().map(|w| w.facts).collect() },
            Some(sensors) => {
                let configs = CONFIGURATIONS.iter().filter(|c| sensor_count(c) == sensors).map(|c| parse_configuration(c)).collect::<ego4o::Result<Vec<_>>>()?;
                let mut rng = SmallRng::seed_from_u64(sensors as u64);
                let kept = signals.iter().enumerate().map(|(i, s)| s.keep(&configs[i % configs.len()], None, &mut rng)).collect::<ego4o::Result<Vec<_>>>()?;
                let captures = model.capture(&kept)?;
                let facts = captures.iter().map(|c| MotionFacts::measure(&c.joints)).collect::<ego4o::Result<Vec<_>>>()?;
                InputCodes { input, codes: captures.into_iter().map(|c| c.codes).collect(), facts }
            }
        };
        inputs.push(input);
    }
    let describer = description_model(&options.language_model, &options.embedding, &model.prior)?;
    let text_encoder = TextEncoder::load(&options.text_model)?;
    let references = References::of(&windows, &text_encoder)?;
    let generation = GenerationOptions::within(options.max_tokens);
    let say = |segments: &[Segment]| -> Result<String> { Ok(describer.answer(segments, generation, keep_reading)?.text.trim().to_string()) };
    let ask = |text: String| user_turn(vec![Segment::Text(text)]);
    // The floor reads no motion: one answer serves every window and input.
    let no_motion = say(&ask(QUESTIONS[0].to_string()))?;
    let mut rows: Vec<(Route, OrderedMap<DescribeInput, RowScores>)> = Route::ALL.iter().map(|&r| (r, OrderedMap(Vec::new()))).collect();
    for input in &inputs {
        let mut texts: Vec<Vec<String>> = vec![Vec::new(); Route::ALL.len()];
        for (i, codes) in input.codes.iter().enumerate() {
            for (route, texts) in Route::ALL.iter().zip(&mut texts) {
                texts.push(match route {
                    Route::MotionTokens => describer.describe(std::slice::from_ref(codes), generation, keep_reading)?.text.trim().to_string(),
                    Route::Retrieval => nearest(codes, &memory).description(Phrasing::Training(0)),
                    Route::NoMotion => no_motion.clone(),
                    Route::FactsPrompt => say(&ask(facts_question(&[input.facts[i].as_prompt()])))?,
                });
            }
            if i % 10 == 0 {
                println!("{}: window {i} of {}: {:?}", input.input.key(), input.codes.len(), texts[0][i]);
            }
        }
        for ((_, row), texts) in rows.iter_mut().zip(&texts) {
            row.0.push((input.input, score(texts, &windows, &references, &text_encoder)?));
        }
    }
    let report = DescribeReport {
        command: command("eval", "describe"),
        source: format!("{source}; Ego4o-IMU {} + {}; language model {}; motion embedding {}", options.weights.encoder.display(), options.weights.prior.display(), options.language_model.display(), options.embedding.display()),
        references: REFERENCES,
        windows: windows.len(),
        rows: OrderedMap(rows),
        seconds: started.elapsed().as_secs_f64(),
        speed: last_speed(&options.reports),
    };
    write_report(&options.reports, "describe", &report, &markdown(&report))?;
    write_plot(&options.reports, "describe", &report.plot())?;
    println!("wrote {}", options.reports.join("describe.json").display());
    Ok(report)
}

/// A generated text as one markdown table cell: its line breaks and bars would end the cell.
pub fn table_cell(text: &str) -> String {
    text.replace('\n', " ").replace('|', "\\|")
}

fn markdown(report: &DescribeReport) -> String {
    let mut rows = Vec::new();
    for (route, inputs) in &report.rows.0 {
        for (input, s) in &inputs.0 {
            rows.push(vec![route.key().to_string(), input.key(), format!("{:.2}", 100.0 * s.bleu1), format!("{:.2}", 100.0 * s.bleu4), format!("{:.2}", 100.0 * s.rouge_l), format!("{:.3}", s.cider), format!("{:.2}", 100.0 * s.bertscore_minilm), format!("{:.0}%", 100.0 * s.content_acc), format!("{:.0}%", 100.0 * s.style_acc), format!("{:.0}%", 100.0 * s.direction_acc)]);
        }
    }
    let examples: Vec<Vec<String>> = report.rows.0.iter().flat_map(|(route, inputs)| inputs.0.iter().filter(|(input, _)| *input == DescribeInput::TrueCodes).map(move |(_, s)| vec![route.key().to_string(), table_cell(s.examples.first().map_or("", String::as_str))])).collect();
    format!(
        "# Motion descriptions\n\nGenerated by `{}` ({:.0} s): {}.\n\nReferences are {}. BLEU, ROUGE-L and BERTScore (an F1 over all-MiniLM-L6-v2's word pieces, not rescaled) in percent; CIDEr as the COCO toolkit's CIDEr-D; content, style and direction read back from the text.\n\n{}\nThe first window's description by each route, from the true codes:\n\n{}",
        report.command,
        report.seconds,
        report.source,
        report.references,
        table(&["route", "input", "BLEU@1", "BLEU@4", "ROUGE-L", "CIDEr", "BERTScore", "content", "style", "direction"], &rows),
        table(&["route", "description"], &examples)
    )
}
