//! The data sets the lab trains and evaluates on (`lab/datasets.json`): where each is unpacked,
//! its licence, the frame rate of its AMC files and how its clips split into train, val and test;
//! and a choice such as `bandai:train,hdm05:train` resolved to motion files.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::str::FromStr;

use serde::{Deserialize, Serialize};

use super::dataset::{MotionFile, MotionFormat, WindowSet, load_windows, motion_files};
use ego4o::motion::window::WINDOW_FRAMES;
use ego4o::{Error, Result};

/// The manifest the commands read unless told otherwise.
pub const DEFAULT_MANIFEST: &str = "lab/datasets.json";

/// CMU's and HDM05's capture rate: AMC files do not store theirs.
pub const DEFAULT_AMC_FPS: f32 = 120.0;

/// A split of a data set.
// No doc comments on the variants: clap would print them in `--help`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Split {
    Train,
    Val,
    Test,
}

impl Split {
    pub fn name(self) -> &'static str {
        match self {
            Split::Train => "train",
            Split::Val => "val",
            Split::Test => "test",
        }
    }
}

impl FromStr for Split {
    type Err = Error;
    fn from_str(text: &str) -> Result<Self> {
        match text {
            "train" => Ok(Split::Train),
            "val" => Ok(Split::Val),
            "test" => Ok(Split::Test),
            other => Err(Error::Shape(format!("unknown split '{other}' (train, val, test)"))),
        }
    }
}

/// How a data set's clips are assigned to splits.
#[derive(Clone, Debug, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SplitRule {
    /// A `clip<TAB>split` file with a header line (Bandai's `split.tsv`).
    File(PathBuf),
    /// By the start of the file name (HDM05's actors: `HDM_bd_` is train).
    Prefixes(BTreeMap<String, Split>),
    /// By a part of the file name (UTD-MHAD's subjects: `_s1_` is train).
    Contains(BTreeMap<String, Split>),
}

/// One data set of the manifest.
#[derive(Clone, Debug, Deserialize)]
pub struct Dataset {
    pub title: String,
    /// Where it is unpacked (`scripts/unpack-data`), relative to the repository.
    pub root: PathBuf,
    pub licence: String,
    #[serde(default)]
    pub format: MotionFormat,
    #[serde(default = "default_amc_fps")]
    pub amc_fps: f32,
    pub split: SplitRule,
}

fn default_amc_fps() -> f32 {
    DEFAULT_AMC_FPS
}

/// One data set's split, written `hdm05:val`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Part {
    pub dataset: String,
    pub split: Split,
}

impl FromStr for Part {
    type Err = Error;
    fn from_str(text: &str) -> Result<Self> {
        let (dataset, split) = text
            .split_once(':')
            .ok_or_else(|| Error::Shape(format!("'{text}' is not <dataset>:<split>, e.g. hdm05:val")))?;
        Ok(Self { dataset: dataset.to_string(), split: split.parse()? })
    }
}

impl std::fmt::Display for Part {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}:{}", self.dataset, self.split.name())
    }
}

/// The data sets by name.
#[derive(Clone, Debug, Deserialize)]
#[serde(transparent)]
pub struct Manifest {
    pub datasets: BTreeMap<String, Dataset>,
}

impl Manifest {
    pub fn load(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::from(e).in_file(path))?;
        serde_json::from_str(&text).map_err(|e| Error::Shape(format!("dataset manifest: {e}")).in_file(path))
    }

    pub fn dataset(&self, name: &str) -> Result<&Dataset> {
        self.datasets.get(name).ok_or_else(|| {
            let known: Vec<&str> = self.datasets.keys().map(String::as_str).collect();
            Error::Shape(format!("no data set '{name}' in the manifest ({})", known.join(", ")))
        })
    }

    /// The windows one split is scored on (validation, evaluation): one every window length,
    /// not mirrored.
    pub fn scoring_windows(&self, part: &Part) -> Result<WindowSet> {
        load_windows(&self.files(part)?, WINDOW_FRAMES, false)
    }

    /// The motion files of one split, sorted by name.
    pub fn files(&self, part: &Part) -> Result<Vec<MotionFile>> {
        let dataset = self.dataset(&part.dataset)?;
        let available = motion_files(&dataset.root, dataset.format, dataset.amc_fps)?;
        let mut files: Vec<MotionFile> = match &dataset.split {
            SplitRule::File(split_file) => split_clips(split_file, part.split)?
                .into_iter()
                .map(|clip| {
                    available.get(&clip).cloned().ok_or_else(|| {
                        Error::Shape(format!("clip {clip} of {part} is not under {}", dataset.root.display()))
                    })
                })
                .collect::<Result<_>>()?,
            SplitRule::Prefixes(prefixes) => available
                .into_values()
                .filter(|file| {
                    prefixes.iter().any(|(prefix, split)| *split == part.split && file.name.starts_with(prefix.as_str()))
                })
                .collect(),
            SplitRule::Contains(parts) => available
                .into_values()
                .filter(|file| parts.iter().any(|(needle, split)| *split == part.split && file.name.contains(needle.as_str())))
                .collect(),
        };
        if files.is_empty() {
            return Err(Error::Shape(format!("{part} has no motion files under {}", dataset.root.display())));
        }
        files.sort_by(|a, b| a.name.cmp(&b.name));
        Ok(files)
    }

    /// The files of several parts, in the order given.
    pub fn files_of(&self, parts: &[Part]) -> Result<Vec<MotionFile>> {
        Ok(parts.iter().map(|p| self.files(p)).collect::<Result<Vec<_>>>()?.concat())
    }

    /// The titles and licences of the data sets `parts` draw on, for a record.
    pub fn describe(&self, parts: &[Part]) -> Result<(String, String)> {
        let mut titles = Vec::new();
        let mut licences = Vec::new();
        for part in parts {
            let dataset = self.dataset(&part.dataset)?;
            titles.push(format!("{} ({})", dataset.title, part));
            if !licences.contains(&dataset.licence) {
                licences.push(dataset.licence.clone());
            }
        }
        Ok((titles.join("; "), licences.join("; ")))
    }
}

/// The clip names of one split in a `clip<TAB>split` file.
fn split_clips(split_file: &Path, split: Split) -> Result<Vec<String>> {
    let text = std::fs::read_to_string(split_file).map_err(|e| Error::from(e).in_file(split_file))?;
    Ok(text
        .lines()
        .skip(1)
        .filter_map(|line| line.split_once('\t'))
        .filter(|(_, s)| s.trim() == split.name())
        .map(|(clip, _)| clip.to_string())
        .collect())
}

/// Parts written `bandai:train,hdm05:train`.
pub fn parse_parts(text: &str) -> Result<Vec<Part>> {
    text.split(',').map(|p| p.trim().parse()).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parts_read_as_dataset_and_split() {
        let parts = parse_parts("bandai:train, hdm05:val").unwrap();
        assert_eq!(parts[1], Part { dataset: "hdm05".into(), split: Split::Val });
        assert_eq!(parts[0].to_string(), "bandai:train");
        assert!(parse_parts("hdm05").is_err());
        assert!(parse_parts("hdm05:dev").unwrap_err().to_string().contains("unknown split 'dev'"));
    }

    #[test]
    fn the_shipped_manifest_names_both_data_sets() {
        let manifest = Manifest::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("datasets.json")).unwrap();
        assert!(matches!(manifest.dataset("bandai").unwrap().split, SplitRule::File(_)));
        let hdm05 = manifest.dataset("hdm05").unwrap();
        assert_eq!(hdm05.amc_fps, 120.0);
        let SplitRule::Prefixes(prefixes) = &hdm05.split else { panic!("hdm05 splits by actor") };
        assert_eq!(prefixes["HDM_dg_"], Split::Val);
        assert_eq!(prefixes.values().filter(|s| **s == Split::Test).count(), 2);
        let utd = manifest.dataset("utd").unwrap();
        assert_eq!(utd.format, MotionFormat::UtdMhad);
        let SplitRule::Contains(subjects) = &utd.split else { panic!("utd splits by subject") };
        assert_eq!((subjects["_s4_"], subjects["_s5_"]), (Split::Train, Split::Val));
    }
}
