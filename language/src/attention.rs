//! Grouped-query causal self-attention with a cache of the keys and values already seen.

use candle_core::{D, Tensor};

use crate::Result;
use crate::adapter::LowRank;
use crate::projection::Projection;
use crate::rope::Rope;

#[derive(Debug)]
pub(crate) struct Attention {
    pub(crate) query: Projection,
    pub(crate) key: Projection,
    pub(crate) value: Projection,
    pub(crate) output: Projection,
    pub(crate) heads: usize,
    pub(crate) kv_heads: usize,
    pub(crate) head_width: usize,
    /// LoRA's adapters of the query and value projections, once the model is adapted.
    pub(crate) adapters: Option<[LowRank; 2]>,
    /// candle's fused softmax (generation) rather than plain operations (training).
    pub(crate) fused: bool,
}

/// One block's keys and values so far, `batch x kv_heads x positions x head_width`.
pub(crate) type KeyValues = Option<(Tensor, Tensor)>;

impl Attention {
    /// `x` is `batch x positions x width`, its positions following the `cache`'s; the adapters
    /// (if any) add theirs when `adapted`.
    pub(crate) fn forward(&self, x: &Tensor, rope: &Rope, cache: &mut KeyValues, adapted: bool) -> Result<Tensor> {
        let (batch, positions, width) = x.dims3()?;
        let first = cache.as_ref().map_or(Ok(0), |(k, _)| k.dim(2))?;
        let heads_of = |t: Tensor, heads: usize| -> Result<Tensor> { Ok(t.reshape((batch, positions, heads, self.head_width))?.transpose(1, 2)?.contiguous()?) };
        let (mut query, mut value) = (self.query.forward(x)?, self.value.forward(x)?);
        if let Some([query_adapter, value_adapter]) = self.adapters.as_ref().filter(|_| adapted) {
            query = (query + query_adapter.forward(x)?)?;
            value = (value + value_adapter.forward(x)?)?;
        }
        let query = rope.rotate(&heads_of(query, self.heads)?, first)?;
        let key = rope.rotate(&heads_of(self.key.forward(x)?, self.kv_heads)?, first)?;
        let value = heads_of(value, self.kv_heads)?;
        let (key, value) = match cache.take() {
            Some((k, v)) => (Tensor::cat(&[&k, &key], 2)?, Tensor::cat(&[&v, &value], 2)?),
            None => (key, value),
        };
        *cache = Some((key.clone(), value.clone()));
        let seen = key.dim(2)?;
        // Each key-value head serves heads / kv_heads query heads.
        let repeat = |t: &Tensor| -> Result<Tensor> {
            let group = self.heads / self.kv_heads;
            Ok(t.unsqueeze(2)?.expand((batch, self.kv_heads, group, seen, self.head_width))?.reshape((batch, self.heads, seen, self.head_width))?)
        };
        let (key, value) = (repeat(&key)?, repeat(&value)?);
        let scores = (query.matmul(&key.t()?)? / (self.head_width as f64).sqrt())?;
        let scores = scores.broadcast_add(&causal_mask(positions, first, x.device())?)?;
        let weights = if self.fused { candle_nn::ops::softmax_last_dim(&scores)? } else { softmax_last(&scores)? };
        let mixed = weights.matmul(&value)?.transpose(1, 2)?.reshape((batch, positions, width))?;
        self.output.forward(&mixed)
    }
}

/// `positions x (first + positions)`: 0 where query `i` (at `first + i`) may see key `j`, minus
/// infinity after it.
fn causal_mask(positions: usize, first: usize, device: &candle_core::Device) -> Result<Tensor> {
    let seen = first + positions;
    let mask: Vec<f32> = (0..positions).flat_map(|i| (0..seen).map(move |j| if j > first + i { f32::NEG_INFINITY } else { 0.0 })).collect();
    Ok(Tensor::from_vec(mask, (positions, seen), device)?)
}

/// Softmax over the last axis from plain operations (gradients pass through).
fn softmax_last(x: &Tensor) -> Result<Tensor> {
    let shifted = x.broadcast_sub(&x.max_keepdim(D::Minus1)?)?.exp()?;
    Ok(shifted.broadcast_div(&shifted.sum_keepdim(D::Minus1)?)?)
}
