//! Rotary position embedding as GGUF's llama weights expect it: consecutive pairs of a head's
//! channels rotate together (the converter permuted the query and key projections to that
//! layout). candle's fused kernel for generation; plain tensor operations, through which gradients
//! pass, for training.

use candle_core::{DType, Device, Tensor};

use crate::Result;

#[derive(Debug)]
pub(crate) struct Rope {
    /// Angles' cosines and sines, `context x head_width/2`.
    cos: Tensor,
    sin: Tensor,
    fused: bool,
}

impl Rope {
    pub(crate) fn new(head_width: usize, base: f32, context: usize, device: &Device, fused: bool) -> Result<Self> {
        let half = head_width / 2;
        let frequencies: Vec<f32> = (0..half).map(|i| base.powf(-((2 * i) as f32) / head_width as f32)).collect();
        let frequencies = Tensor::from_vec(frequencies, (1, half), device)?;
        let positions = Tensor::arange(0u32, context as u32, device)?.to_dtype(DType::F32)?.reshape((context, 1))?;
        let angles = positions.broadcast_mul(&frequencies)?;
        Ok(Self { cos: angles.cos()?, sin: angles.sin()?, fused })
    }

    /// Rotates `x` (`batch x heads x positions x head_width`) for positions from `first`.
    pub(crate) fn rotate(&self, x: &Tensor, first: usize) -> Result<Tensor> {
        let (batch, heads, positions, width) = x.dims4()?;
        if self.fused {
            let (cos, sin) = (self.cos.narrow(0, first, positions)?.contiguous()?, self.sin.narrow(0, first, positions)?.contiguous()?);
            return Ok(candle_nn::rotary_emb::rope_i(&x.contiguous()?, &cos, &sin)?);
        }
        let pairs = x.reshape((batch, heads, positions, width / 2, 2))?;
        let (even, odd) = (pairs.narrow(4, 0, 1)?, pairs.narrow(4, 1, 1)?);
        let cos = self.cos.narrow(0, first, positions)?.reshape((1, 1, positions, width / 2, 1))?;
        let sin = self.sin.narrow(0, first, positions)?.reshape((1, 1, positions, width / 2, 1))?;
        let rotated_even = (even.broadcast_mul(&cos)? - odd.broadcast_mul(&sin)?)?;
        let rotated_odd = (even.broadcast_mul(&sin)? + odd.broadcast_mul(&cos)?)?;
        Ok(Tensor::cat(&[rotated_even, rotated_odd], 4)?.reshape((batch, heads, positions, width))?)
    }
}
