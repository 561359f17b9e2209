//! Low-rank adapters (LoRA, Hu et al. 2021) on the attention's query and value projections: the
//! paper's second stage of motion understanding tunes the language model through them while its
//! own weights stay as the file has them. An adapter adds `scale * x Aᵀ Bᵀ` to a projection's
//! output; `B` starts at zero, so an adapted model starts exactly where the plain one is.

use std::collections::HashMap;

use candle_core::{DType, Device, Tensor, Var};
use rand::rngs::SmallRng;
use rand::Rng;

use crate::{Error, Result};

/// The adapters' shape: rank `r` and LoRA's alpha (the update is scaled by `alpha / r`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AdapterConfig {
    pub rank: usize,
    pub alpha: f64,
}

/// The name of the one-number tensor that holds the adapters' scale in a weights file.
pub(crate) const SCALE_TENSOR: &str = "lora.scale";

#[derive(Debug)]
pub(crate) struct LowRank {
    /// `A`, `rank x in`.
    down: Var,
    /// `B`, `out x rank`.
    up: Var,
    scale: f64,
}

impl LowRank {
    /// `A` drawn as LoRA draws it (uniform, Kaiming's bound for the input width), `B` zero.
    pub(crate) fn initial(input: usize, output: usize, config: AdapterConfig, rng: &mut SmallRng) -> Result<Self> {
        let bound = (1.0 / input as f32).sqrt();
        let down: Vec<f32> = (0..config.rank * input).map(|_| rng.random_range(-bound..bound)).collect();
        Ok(Self {
            down: Var::from_tensor(&Tensor::from_vec(down, (config.rank, input), &Device::Cpu)?)?,
            up: Var::zeros((output, config.rank), DType::F32, &Device::Cpu)?,
            scale: config.alpha / config.rank as f64,
        })
    }

    /// `name.lora_down` and `name.lora_up` from `tensors`, for a projection `input` wide in and
    /// `output` wide out.
    pub(crate) fn from_tensors(tensors: &HashMap<String, Tensor>, name: &str, input: usize, output: usize, scale: f64) -> Result<Self> {
        let take = |part: &str| -> Result<Var> {
            let key = format!("{name}.{part}");
            let tensor = tensors.get(&key).ok_or_else(|| Error::Adapter(format!("no tensor {key}")))?;
            Ok(Var::from_tensor(&tensor.to_dtype(DType::F32)?)?)
        };
        let (down, up) = (take("lora_down")?, take("lora_up")?);
        let (rank, down_input) = down.as_tensor().dims2()?;
        let (up_output, up_rank) = up.as_tensor().dims2()?;
        if down_input != input || up_output != output || up_rank != rank {
            return Err(Error::Adapter(format!("{name}'s adapter is {rank}x{down_input} and {up_output}x{up_rank}, expected rank x {input} and {output} x rank")));
        }
        Ok(Self { down, up, scale })
    }

    /// What the adapter adds to its projection's output for `x` (`... x in`).
    pub(crate) fn forward(&self, x: &Tensor) -> Result<Tensor> {
        let low = x.broadcast_matmul(&self.down.as_tensor().t()?)?;
        Ok((low.broadcast_matmul(&self.up.as_tensor().t()?)? * self.scale)?)
    }

    pub(crate) fn vars(&self) -> [Var; 2] {
        [self.down.clone(), self.up.clone()]
    }

    pub(crate) fn named_tensors(&self, name: &str) -> [(String, Tensor); 2] {
        [(format!("{name}.lora_down"), self.down.as_tensor().clone()), (format!("{name}.lora_up"), self.up.as_tensor().clone())]
    }

    pub(crate) fn scale(&self) -> f64 {
        self.scale
    }
}
