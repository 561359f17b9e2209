//! Reconstruction quality of the VQ-VAE on test windows: MPJPE, PA-MPJPE, per-part error and
//! codebook usage.

use std::collections::HashSet;

use serde::Serialize;

use super::metrics::{mean_over, pa_mpjpe, per_joint_errors, root_error};
use crate::Result;
use crate::models::vqvae::VqVaeBundle;
use crate::motion::representation::{BodyPart, Features, recover_joints};
use crate::motion::skeleton::JOINT_COUNT;
use crate::motion::window::MOTION_FPS;

#[derive(Clone, Debug, Serialize)]
pub struct ReconstructionScores {
    pub mpjpe_mm: f64,
    pub pa_mpjpe_mm: f64,
    /// Fraction of all codes chosen at least once over the test windows.
    pub codebook_usage: f64,
    /// Mean root-relative error of each part's joints (the root part: pelvis drift), mm.
    pub per_part_mm: Vec<(String, f64)>,
    pub windows: usize,
}

pub fn score_reconstruction(bundle: &VqVaeBundle, windows: &[Features]) -> Result<ReconstructionScores> {
    let (mut total, mut total_pa) = (0.0, 0.0);
    let mut parts = vec![0.0; BodyPart::ALL.len()];
    let books = bundle.model.codebooks.len();
    let mut used: Vec<HashSet<u32>> = vec![HashSet::new(); books];
    for chunk in windows.chunks(64) {
        let reconstructions = bundle.reconstruct(chunk)?;
        for codes in bundle.encode_codes(chunk)? {
            for (book, tokens) in codes.into_iter().enumerate() {
                used[book].extend(tokens);
            }
        }
        for (truth, recon) in chunk.iter().zip(&reconstructions) {
            let (truth, recon) = (recover_joints(truth, MOTION_FPS)?, recover_joints(recon, MOTION_FPS)?);
            let joints = per_joint_errors(&recon, &truth);
            total += mean_over(&joints, 0..JOINT_COUNT);
            total_pa += pa_mpjpe(&recon, &truth);
            for (p, part) in BodyPart::ALL.iter().enumerate() {
                parts[p] += match part {
                    BodyPart::Root => root_error(&recon, &truth),
                    _ => mean_over(&joints, part.joints().iter().copied()),
                };
            }
        }
    }
    let n = windows.len().max(1) as f64;
    let codes_total: usize = bundle.model.codebooks.iter().map(|b| b.size()).sum();
    Ok(ReconstructionScores {
        mpjpe_mm: total / n * 1000.0,
        pa_mpjpe_mm: total_pa / n * 1000.0,
        codebook_usage: used.iter().map(|u| u.len()).sum::<usize>() as f64 / codes_total as f64,
        per_part_mm: BodyPart::ALL
            .iter()
            .zip(parts)
            .map(|(part, e)| (part.name().to_string(), e / n * 1000.0))
            .collect(),
        windows: windows.len(),
    })
}
