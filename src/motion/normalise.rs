//! Per-dimension normalisation of feature frames for the networks: (x - mean) / std.

use serde::{Deserialize, Serialize};

use super::representation::{CONTACT_START, FEATURE_DIM, Features, RIC_START, ROT_START, VEL_START};
use crate::{Error, Result};

/// Smallest std used, so near-constant dims do not blow up.
const MIN_STD: f32 = 1e-2;

/// The feature groups of the 263 dims: root yaw velocity, root ground velocity, root height,
/// joint positions, joint rotations, joint velocities, foot contacts.
const FEATURE_GROUPS: [std::ops::Range<usize>; 7] =
    [0..1, 1..3, 3..RIC_START, RIC_START..ROT_START, ROT_START..VEL_START, VEL_START..CONTACT_START, CONTACT_START..FEATURE_DIM];

/// Over which dims one std is shared.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum StdScope {
    /// Each dim its own std: a dim that barely varies in the training data (a standing actor's
    /// heights) is magnified, and motion outside that data lands many stds out.
    #[default]
    PerDimension,
    /// One std per feature group, the mean of its dims' (HumanML3D's `mean_variance`): errors
    /// in every joint position weigh alike, in metres, as the metrics count them.
    PerGroup,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Normaliser {
    pub mean: Vec<f32>,
    pub std: Vec<f32>,
}

impl Normaliser {
    pub fn new(mean: Vec<f32>, std: Vec<f32>) -> Result<Self> {
        if mean.len() != FEATURE_DIM || std.len() != FEATURE_DIM {
            return Err(Error::Shape(format!(
                "normaliser needs {FEATURE_DIM} means and stds, got {} and {}",
                mean.len(),
                std.len()
            )));
        }
        if mean.iter().chain(&std).any(|v| !v.is_finite()) || std.iter().any(|s| *s <= 0.0) {
            return Err(Error::Model("normaliser has non-finite or non-positive values".into()));
        }
        Ok(Self { mean, std })
    }

    /// Mean and std of every dim over all the given frames, the std shared as `scope` says.
    pub fn fit<'a>(sets: impl IntoIterator<Item = &'a Features>, scope: StdScope) -> Result<Self> {
        let mut sum = vec![0f64; FEATURE_DIM];
        let mut square = vec![0f64; FEATURE_DIM];
        let mut count = 0usize;
        for features in sets {
            for row in features.values.chunks_exact(FEATURE_DIM) {
                for (d, &v) in row.iter().enumerate() {
                    sum[d] += v as f64;
                    square[d] += (v as f64) * (v as f64);
                }
                count += 1;
            }
        }
        if count == 0 {
            return Err(Error::TooShort { frames: 0, needed: 1 });
        }
        let n = count as f64;
        let mean: Vec<f32> = sum.iter().map(|s| (s / n) as f32).collect();
        let mut std: Vec<f64> = sum.iter().zip(&square).map(|(s, q)| ((q / n) - (s / n).powi(2)).max(0.0).sqrt()).collect();
        if scope == StdScope::PerGroup {
            for group in FEATURE_GROUPS {
                let shared = std[group.clone()].iter().sum::<f64>() / group.len() as f64;
                std[group].fill(shared);
            }
        }
        Self::new(mean, std.into_iter().map(|s| (s as f32).max(MIN_STD)).collect())
    }

    pub fn normalise(&self, values: &mut [f32]) {
        for (i, v) in values.iter_mut().enumerate() {
            let d = i % FEATURE_DIM;
            *v = (*v - self.mean[d]) / self.std[d];
        }
    }

    pub fn denormalise(&self, values: &mut [f32]) {
        for (i, v) in values.iter_mut().enumerate() {
            let d = i % FEATURE_DIM;
            *v = *v * self.std[d] + self.mean[d];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two frames: zeros, then each dim `d` at `spread * d`.
    fn frames(spread: f32) -> Features {
        let values = (0..2 * FEATURE_DIM).map(|i| if i < FEATURE_DIM { 0.0 } else { spread * (i - FEATURE_DIM) as f32 }).collect();
        Features::new(2, values).unwrap()
    }

    #[test]
    fn per_group_std_is_its_dims_mean_and_per_dimension_keeps_each() {
        let set = frames(0.1);
        let own = Normaliser::fit([&set], StdScope::PerDimension).unwrap();
        let shared = Normaliser::fit([&set], StdScope::PerGroup).unwrap();
        // Two frames 0.1 d apart: each dim's std is 0.05 d.
        assert!((own.std[RIC_START + 1] - 0.05 * (RIC_START + 1) as f32).abs() < 1e-5);
        let ric_mean = (RIC_START..ROT_START).map(|d| 0.05 * d as f32).sum::<f32>() / (ROT_START - RIC_START) as f32;
        for d in RIC_START..ROT_START {
            assert!((shared.std[d] - ric_mean).abs() < 1e-4, "dim {d}: {} vs {ric_mean}", shared.std[d]);
        }
        assert_eq!(shared.mean, own.mean);
        assert_eq!(shared.std[3], own.std[3], "root height is a group of its own");
        assert!(shared.std[0] >= MIN_STD, "a constant dim keeps the floor");
    }
}
