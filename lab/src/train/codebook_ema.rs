//! Codebook learning by exponential moving averages with re-seeding of unused codes (as T2M-GPT
//! and other motion VQ-VAEs do), so no code stays dead.
//!
//! T2M-GPT calls a code dead when its average count per batch falls below 1, which fits its
//! 4096 tokens per batch for 512 codes. Here a code is dead below `dead_fraction` of the mean
//! count per code (tokens per batch / codes), so codebooks larger than a batch (the holistic
//! one: 3072 codes for 1024 tokens) are not re-seeded wholesale every step.

use rand::Rng;
use rand::rngs::SmallRng;
use serde::{Deserialize, Serialize};

/// Moving averages of one codebook: how often each code was chosen and the sum of its latents.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct CodebookEma {
    size: usize,
    dim: usize,
    decay: f32,
    dead_fraction: f32,
    counts: Vec<f32>,
    sums: Vec<f32>,
    initialised: bool,
}

impl CodebookEma {
    pub fn new(size: usize, dim: usize, decay: f32, dead_fraction: f32) -> Self {
        Self { size, dim, decay, dead_fraction, counts: vec![0.0; size], sums: vec![0.0; size * dim], initialised: false }
    }

    /// Starts the averages at trained codes `[size, dim]` (a fine-tune), each counted once, as a
    /// fresh codebook's random seeds are.
    pub fn start_from(&mut self, codes: &[f32]) {
        self.sums.copy_from_slice(&codes[..self.size * self.dim]);
        self.counts.fill(1.0);
        self.initialised = true;
    }

    /// Folds in one batch of latents `[n, dim]` and their chosen codes; returns the new codes
    /// and how many were re-seeded from the batch.
    pub fn update(&mut self, latents: &[f32], indices: &[usize], rng: &mut SmallRng) -> (Vec<f32>, usize) {
        let n = indices.len();
        let random_row = |rng: &mut SmallRng| {
            let row = rng.random_range(0..n);
            &latents[row * self.dim..(row + 1) * self.dim]
        };
        if !self.initialised {
            for code in 0..self.size {
                let row = random_row(rng).to_vec();
                self.sums[code * self.dim..(code + 1) * self.dim].copy_from_slice(&row);
                self.counts[code] = 1.0;
            }
            self.initialised = true;
        }
        let mut counts = vec![0.0f32; self.size];
        let mut sums = vec![0.0f32; self.size * self.dim];
        for (row, &code) in indices.iter().enumerate() {
            counts[code] += 1.0;
            for d in 0..self.dim {
                sums[code * self.dim + d] += latents[row * self.dim + d];
            }
        }
        let keep = self.decay;
        for code in 0..self.size {
            self.counts[code] = keep * self.counts[code] + (1.0 - keep) * counts[code];
            for d in 0..self.dim {
                let i = code * self.dim + d;
                self.sums[i] = keep * self.sums[i] + (1.0 - keep) * sums[i];
            }
        }
        let mut codes = vec![0.0f32; self.size * self.dim];
        let mut reseeded = 0;
        let alive_count = self.dead_fraction * n as f32 / self.size as f32;
        for code in 0..self.size {
            let target = &mut codes[code * self.dim..(code + 1) * self.dim];
            if self.counts[code] >= alive_count {
                for d in 0..self.dim {
                    target[d] = self.sums[code * self.dim + d] / self.counts[code];
                }
            } else {
                target.copy_from_slice(random_row(rng));
                reseeded += 1;
            }
        }
        (codes, reseeded)
    }
}
