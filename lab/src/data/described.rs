//! Windows with what describing them needs: their true motion codes (the VQ-VAE's encoder over
//! the true motion), the kinematic facts measured from their joints, and their clip's labels.

use ego4o::motion::representation::{Features, recover_joints};
use ego4o::motion::window::MOTION_FPS;
use ego4o::prior::bundle::VqVaeBundle;
use ego4o::understanding::{ClipLabels, MotionFacts, Phrasing, describe};

use std::collections::HashMap;

use ego4o_text::TextEncoder;

use super::dataset::{WindowOrigin, WindowSet};
use crate::Result;

#[derive(Clone, Debug)]
pub struct DescribedWindow {
    pub clip: String,
    /// `codes[part * tokens + token]`, as the capture gives them.
    pub codes: Vec<u32>,
    pub facts: MotionFacts,
    pub labels: Option<ClipLabels>,
}

impl DescribedWindow {
    pub fn description(&self, phrasing: Phrasing) -> String {
        describe(self.labels.as_ref(), &self.facts, phrasing)
    }
}

/// Frames between the starts of the windows E_M trains on and retrieval remembers (not mirrored:
/// the labels name sides).
pub const DESCRIBE_HOP: usize = 32;

/// The frozen VQ-VAE encoder's codes of each window, `[part * tokens + token]`, encoded 256
/// windows at a time.
pub fn window_codes(windows: &[Features], prior: &VqVaeBundle) -> ego4o::Result<Vec<Vec<u32>>> {
    let mut codes = Vec::with_capacity(windows.len());
    for chunk in windows.chunks(256) {
        codes.extend(prior.encode_codes(chunk)?.into_iter().map(|c| c.into_iter().flatten().collect()));
    }
    Ok(codes)
}

pub fn described_windows(set: &WindowSet, prior: &VqVaeBundle) -> Result<Vec<DescribedWindow>> {
    let codes = window_codes(&set.windows, prior)?;
    set.windows
        .iter()
        .zip(codes)
        .enumerate()
        .map(|(i, (window, codes))| {
            let joints = recover_joints(window, MOTION_FPS)?;
            Ok(DescribedWindow { labels: window_labels(set, i), clip: set.clips[i].clone(), codes, facts: MotionFacts::measure(&joints)? })
        })
        .collect()
}

/// What window `i`'s clip labels say of it: side-swapped for a mirrored window, none for a
/// recombined or seated one (or a clip without Bandai's labels).
pub fn window_labels(set: &WindowSet, i: usize) -> Option<ClipLabels> {
    let labels = ClipLabels::of_clip(&set.clips[i])?;
    match set.origins[i] {
        WindowOrigin::Recorded => Some(labels),
        WindowOrigin::Mirrored => Some(labels.mirrored()),
        WindowOrigin::Recombined | WindowOrigin::Seated => None,
    }
}

/// A label + fact description of window `i` of `set`, its facts measured on its real frames.
pub fn window_description(set: &WindowSet, i: usize, phrasing: Phrasing) -> Result<String> {
    let joints = recover_joints(&set.windows[i], MOTION_FPS)?;
    let facts = MotionFacts::measure(&joints.slice(0, set.valid[i].min(joints.frames())))?;
    Ok(describe(window_labels(set, i).as_ref(), &facts, phrasing))
}

/// [`window_description`] of every window of `set`, phrased by `phrasing(i)`.
pub fn window_descriptions(set: &WindowSet, phrasing: impl Fn(usize) -> Phrasing) -> Result<Vec<String>> {
    (0..set.windows.len()).map(|i| window_description(set, i, phrasing(i))).collect()
}

/// The sentence feature of each of `texts`, each distinct text encoded once, 64 at a time.
pub fn description_features(encoder: &TextEncoder, texts: &[String]) -> Result<Vec<Vec<f32>>> {
    let mut distinct: Vec<&str> = texts.iter().map(String::as_str).collect();
    distinct.sort_unstable();
    distinct.dedup();
    let mut features = HashMap::with_capacity(distinct.len());
    for chunk in distinct.chunks(64) {
        features.extend(chunk.iter().copied().zip(encoder.sentence_features(chunk)?));
    }
    Ok(texts.iter().map(|text| features[text.as_str()].clone()).collect())
}
