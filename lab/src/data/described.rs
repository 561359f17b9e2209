//! Windows with what describing them needs: their true motion codes (the VQ-VAE's encoder over
//! the true motion), the kinematic facts measured from their joints, and their clip's labels.

use ego4o::motion::representation::recover_joints;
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

/// Windows encoded this many at a time.
const ENCODE_BATCH: usize = 64;

pub fn described_windows(set: &WindowSet, prior: &VqVaeBundle) -> Result<Vec<DescribedWindow>> {
    let mut described = Vec::with_capacity(set.windows.len());
    for (chunk, windows) in set.windows.chunks(ENCODE_BATCH).enumerate() {
        let codes = prior.encode_codes(windows)?;
        for (k, (window, codes)) in windows.iter().zip(codes).enumerate() {
            let clip = set.clips[chunk * ENCODE_BATCH + k].clone();
            let joints = recover_joints(window, MOTION_FPS)?;
            described.push(DescribedWindow { labels: ClipLabels::of_clip(&clip), clip, codes: codes.concat(), facts: MotionFacts::measure(&joints)? });
        }
    }
    Ok(described)
}
