//! The paper's motion embedding E_M: a linear layer from the motion codes of one token time (one
//! code per body part, each a one-hot over the part's codebook) to the language model's
//! word-embedding width. One row per part and code, summed over the parts, plus a bias: the
//! motion features that stand before the words of a prompt.

use std::collections::HashMap;
use std::path::Path;

use candle_core::{DType, Device, Tensor, Var};
use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};

use crate::{Error, Result};

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MotionEmbeddingConfig {
    /// Body parts with a code each per token time (the part-aware VQ-VAE's six).
    pub parts: usize,
    /// Codes per part's codebook.
    pub codebook_size: usize,
    /// The language model's embedding width.
    pub width: usize,
}

#[derive(Debug)]
pub struct MotionEmbedding {
    config: MotionEmbeddingConfig,
    /// `(parts x codebook_size) x width`: part `p`'s code `c` is row `p * codebook_size + c`.
    table: Var,
    bias: Var,
}

impl MotionEmbedding {
    /// Rows drawn at `scale` times the spread the language model's own word embeddings have,
    /// shrunk by the square root of the parts summed, so a motion feature starts as large as a
    /// word's.
    pub fn initial(config: MotionEmbeddingConfig, word_spread: f32, seed: u64) -> Result<Self> {
        let mut rng = SmallRng::seed_from_u64(seed);
        let std = word_spread / (config.parts as f32).sqrt();
        let rows = config.parts * config.codebook_size;
        let values: Vec<f32> = (0..rows * config.width).map(|_| std * standard_normal(&mut rng)).collect();
        Self::from_rows(config, values, vec![0.0; config.width])
    }

    /// Given rows (`(parts x codebook_size) x width`, row-major) and bias, e.g. a start fitted
    /// from the training descriptions.
    pub fn from_rows(config: MotionEmbeddingConfig, table: Vec<f32>, bias: Vec<f32>) -> Result<Self> {
        let rows = config.parts * config.codebook_size;
        if table.len() != rows * config.width || bias.len() != config.width {
            return Err(Error::Codes(format!("{} rows and a bias of {} do not fit {rows} x {}", table.len(), bias.len(), config.width)));
        }
        let table = Var::from_tensor(&Tensor::from_vec(table, (rows, config.width), &Device::Cpu)?)?;
        let bias = Var::from_tensor(&Tensor::from_vec(bias, config.width, &Device::Cpu)?)?;
        Ok(Self { config, table, bias })
    }

    pub fn config(&self) -> MotionEmbeddingConfig {
        self.config
    }

    /// The trainable tensors.
    pub fn vars(&self) -> Vec<Var> {
        vec![self.table.clone(), self.bias.clone()]
    }

    /// Motion features of one window's codes, laid out as the capture gives them
    /// (`codes[part * token_times + token]`), `token_times x width`.
    pub fn forward(&self, codes: &[u32]) -> Result<Tensor> {
        let MotionEmbeddingConfig { parts, codebook_size, width } = self.config;
        if codes.is_empty() || !codes.len().is_multiple_of(parts) {
            return Err(Error::Codes(format!("{} codes are not whole token times of {parts} parts", codes.len())));
        }
        let times = codes.len() / parts;
        let rows = (0..times)
            .flat_map(|t| (0..parts).map(move |p| (t, p)))
            .map(|(t, p)| {
                let code = codes[p * times + t];
                if (code as usize) < codebook_size {
                    Ok((p * codebook_size) as u32 + code)
                } else {
                    Err(Error::Codes(format!("code {code} of part {p} is outside its codebook of {codebook_size}")))
                }
            })
            .collect::<Result<Vec<u32>>>()?;
        let picked = self.table.as_tensor().index_select(&Tensor::new(rows, &Device::Cpu)?, 0)?;
        Ok(picked.reshape((times, parts, width))?.sum(1)?.broadcast_add(self.bias.as_tensor())?)
    }

    /// Writes the weights as safetensors, with `adapters` (the language model's, if tuned
    /// with it: [`crate::model::LanguageModel::adapter_tensors`]) in the same file.
    pub fn save(&self, path: &Path, adapters: Vec<(String, Tensor)>) -> Result<()> {
        let tensors = [("table".to_string(), self.table.as_tensor().clone()), ("bias".to_string(), self.bias.as_tensor().clone())];
        let all: std::collections::HashMap<String, Tensor> = tensors.into_iter().chain(adapters).collect();
        candle_core::safetensors::save(&all, path).map_err(|e| Error::Format { path: path.to_path_buf(), message: e.to_string() })
    }

    /// Reads weights written by [`MotionEmbedding::save`] for `config`.
    pub fn load(path: &Path, config: MotionEmbeddingConfig) -> Result<Self> {
        Self::from_tensors(&read_weights(path)?, config, path)
    }

    /// E_M from the tensors of a weights file read from `path`.
    pub fn from_tensors(tensors: &HashMap<String, Tensor>, config: MotionEmbeddingConfig, path: &Path) -> Result<Self> {
        let format = |message: String| Error::Format { path: path.to_path_buf(), message };
        let take = |name: &str, shape: &[usize]| -> Result<Var> {
            let tensor = tensors.get(name).ok_or_else(|| format(format!("no tensor {name}")))?;
            if tensor.dims() != shape || tensor.dtype() != DType::F32 {
                return Err(format(format!("{name} is {:?} {:?}, expected f32 {shape:?}", tensor.dtype(), tensor.dims())));
            }
            Ok(Var::from_tensor(tensor)?)
        };
        let table = take("table", &[config.parts * config.codebook_size, config.width])?;
        let bias = take("bias", &[config.width])?;
        Ok(Self { config, table, bias })
    }
}

/// Every tensor of a description weights file (E_M's, and the adapters' if it has them).
pub fn read_weights(path: &Path) -> Result<HashMap<String, Tensor>> {
    let bytes = std::fs::read(path).map_err(|source| Error::Io { path: path.to_path_buf(), source })?;
    candle_core::safetensors::load_buffer(&bytes, &Device::Cpu).map_err(|e| Error::Format { path: path.to_path_buf(), message: e.to_string() })
}

/// One draw of N(0, 1) (Box-Muller).
fn standard_normal(rng: &mut SmallRng) -> f32 {
    let (u, v): (f32, f32) = (rng.random::<f32>().max(f32::MIN_POSITIVE), rng.random());
    (-2.0 * u.ln()).sqrt() * (std::f32::consts::TAU * v).cos()
}

#[cfg(test)]
mod tests {
    use super::*;

    const CONFIG: MotionEmbeddingConfig = MotionEmbeddingConfig { parts: 3, codebook_size: 4, width: 8 };

    #[test]
    fn a_token_time_sums_its_parts_rows() {
        let embedding = MotionEmbedding::initial(CONFIG, 1.0, 1).unwrap();
        let table = embedding.table.as_tensor().to_vec2::<f32>().unwrap();
        let features = embedding.forward(&[0, 3, 1, 3, 2, 3]).unwrap().to_vec2::<f32>().unwrap();
        assert_eq!(features.len(), 2);
        for (time, rows) in [(0, [0, 5, 10]), (1, [3, 7, 11])] {
            for d in 0..CONFIG.width {
                let sum: f32 = rows.iter().map(|&r| table[r][d]).sum();
                assert!((features[time][d] - sum).abs() < 1e-6);
            }
        }
    }

    #[test]
    fn codes_out_of_range_or_partial_are_refused_and_weights_round_trip() {
        let embedding = MotionEmbedding::initial(CONFIG, 1.0, 2).unwrap();
        assert!(matches!(embedding.forward(&[0, 1]), Err(Error::Codes(_))));
        assert!(matches!(embedding.forward(&[]), Err(Error::Codes(_))));
        let message = embedding.forward(&[0, 4, 0]).unwrap_err().to_string();
        assert!(message.contains("code 4 of part 1"), "{message}");
        let path = std::env::temp_dir().join(format!("ego4o-motion-embedding-{}.safetensors", std::process::id()));
        embedding.save(&path, Vec::new()).unwrap();
        let loaded = MotionEmbedding::load(&path, CONFIG).unwrap();
        assert_eq!(loaded.forward(&[1, 2, 3]).unwrap().to_vec2::<f32>().unwrap(), embedding.forward(&[1, 2, 3]).unwrap().to_vec2::<f32>().unwrap());
        let other = MotionEmbeddingConfig { codebook_size: 5, ..CONFIG };
        assert!(matches!(MotionEmbedding::load(&path, other), Err(Error::Format { .. })));
        std::fs::remove_file(&path).unwrap();
    }
}
