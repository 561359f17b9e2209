//! Per-dimension normalisation of feature frames for the networks: (x - mean) / std.

use serde::{Deserialize, Serialize};

use super::representation::{FEATURE_DIM, Features};
use crate::{Error, Result};

/// Smallest std used, so near-constant dims do not blow up.
const MIN_STD: f32 = 1e-2;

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

    /// Mean and std of every dim over all the given frames.
    pub fn fit<'a>(sets: impl IntoIterator<Item = &'a Features>) -> Result<Self> {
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
        let std = sum
            .iter()
            .zip(&square)
            .map(|(s, q)| (((q / n) - (s / n).powi(2)).max(0.0).sqrt() as f32).max(MIN_STD))
            .collect();
        Self::new(mean, std)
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
