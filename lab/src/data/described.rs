//! Windows with what describing them needs: their true motion codes (the VQ-VAE's encoder over
//! the true motion), the kinematic facts measured from their joints, and their clip's labels.

use ego4o::motion::representation::{Features, recover_joints};
use ego4o::motion::window::MOTION_FPS;
use ego4o::prior::bundle::VqVaeBundle;
use ego4o::understanding::{ClipLabels, MotionFacts, Phrasing, describe};

use super::dataset::WindowSet;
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
        .zip(&set.clips)
        .map(|((window, codes), clip)| {
            let joints = recover_joints(window, MOTION_FPS)?;
            Ok(DescribedWindow { labels: ClipLabels::of_clip(clip), clip: clip.clone(), codes, facts: MotionFacts::measure(&joints)? })
        })
        .collect()
}
