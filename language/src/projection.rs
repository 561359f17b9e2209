//! A linear projection without bias (every matrix of a llama block, and the head).

use std::sync::Arc;

use candle_core::quantized::{GgmlDType, QMatMul, QTensor};
use candle_core::{Device, Module, Tensor};

use crate::Result;

/// Rows from which a quantized projection multiplies by its weights in f32: candle's quantized
/// product takes every row's dot products one by one, while the dense product of a prompt's rows
/// reuses each weight across them (a 36-position prompt read 3 times faster;
/// docs/understanding.md).
const DENSE_FROM_ROWS: usize = 8;

#[derive(Debug)]
pub(crate) enum Projection {
    /// Q8_0 blocks for a token at a time: candle's CPU kernels have SIMD code for Q8_0 and none
    /// for the file's Q4_1, whose 16 levels Q8_0 holds within 1/254 of a block's largest weight.
    /// And the same weights expanded to f32 for a prompt's rows, kept rather than expanded at
    /// each prompt (that was half of a description's first token: docs/understanding.md); none
    /// for the head, which generation asks for one position at a time.
    Quantized { blocks: Arc<QTensor>, dense: Option<Tensor> },
    /// f32, `out x in`: what training needs, since gradients reach the inputs only through
    /// ordinary matrix products.
    Dense(Tensor),
}

impl Projection {
    /// `weights` as Q8_0 blocks, with their f32 expansion for prompts when `for_prompts`.
    pub(crate) fn quantized(weights: QTensor, device: &Device, for_prompts: bool) -> Result<Self> {
        let blocks = if weights.dtype() == GgmlDType::Q8_0 { weights } else { QTensor::quantize(&weights.dequantize(device)?, GgmlDType::Q8_0)? };
        let dense = if for_prompts { Some(blocks.dequantize(device)?) } else { None };
        Ok(Self::Quantized { blocks: Arc::new(blocks), dense })
    }

    pub(crate) fn forward(&self, x: &Tensor) -> Result<Tensor> {
        let rows = x.elem_count() / x.dims().last().copied().unwrap_or(1).max(1);
        Ok(match self {
            Self::Quantized { dense: Some(dense), .. } if rows >= DENSE_FROM_ROWS => QMatMul::Tensor(dense.clone()).forward(x)?,
            Self::Quantized { blocks, .. } => x.apply_op1_no_bwd(blocks.as_ref())?,
            Self::Dense(weights) => QMatMul::Tensor(weights.clone()).forward(x)?,
        })
    }
}
