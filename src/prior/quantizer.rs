//! A codebook and nearest-code quantisation. The codes are not trained by gradients: the trainer
//! moves them by exponential moving averages and re-seeds unused ones (`train::codebook_ema`).

use burn::module::{Param, ParamId};
use burn::prelude::*;
use burn::tensor::Distribution;

#[derive(Module, Debug)]
pub struct Codebook {
    pub codes: Param<Tensor<2>>,
}

impl Codebook {
    /// Codes start near the scale of normalised latents: `scale` per element. Drawn when first
    /// read, as burn's layers are, so a codebook about to be loaded draws nothing.
    pub fn new(size: usize, dim: usize, scale: f64, device: &Device) -> Self {
        let draw = move |device: &Device, _: bool| Tensor::random([size, dim], Distribution::Normal(0.0, scale), device);
        Self { codes: Param::uninitialized(ParamId::new(), draw, device.clone(), false, Shape::new([size, dim])) }
    }

    pub fn size(&self) -> usize {
        self.codes.dims()[0]
    }

    pub fn dim(&self) -> usize {
        self.codes.dims()[1]
    }

    /// Index of the nearest code (Euclidean) for each row of `[n, dim]`.
    pub fn nearest(&self, latents: Tensor<2>) -> Tensor<1, Int> {
        let codes = self.codes.val().detach();
        let n = latents.dims()[0];
        let latent_norms = latents.clone().powf_scalar(2.0).sum_dim(1);
        let code_norms = codes.clone().powf_scalar(2.0).sum_dim(1).transpose();
        let distances = latent_norms - latents.matmul(codes.transpose()).mul_scalar(2.0) + code_norms;
        distances.argmin(1).reshape([n])
    }

    /// The codes at `indices`, `[n, dim]`.
    pub fn lookup(&self, indices: Tensor<1, Int>) -> Tensor<2> {
        self.codes.val().detach().select(0, indices)
    }

    /// A copy of this codebook with other code values (same parameter id).
    pub fn with_codes(self, codes: Tensor<2>) -> Self {
        let (id, _, _) = self.codes.consume();
        Self { codes: Param::initialized(id, codes).set_require_grad(false) }
    }
}
