//! Selecting codes: Gumbel-softmax (Jang et al.), a differentiable one-hot over a codebook, and
//! the decoder input a set of selection weights makes.

use burn::prelude::*;
use burn::tensor::Distribution;
use burn::tensor::activation::softmax;

/// Soft (or, with `hard`, straight-through one-hot) selection weights over the last dim of
/// `logits` at temperature `tau`.
pub fn gumbel_softmax(logits: Tensor<3>, tau: f64, hard: bool) -> Tensor<3> {
    let shape = logits.dims();
    let uniform = Tensor::<3>::random(shape, Distribution::Uniform(1e-6, 1.0 - 1e-6), &logits.device());
    let gumbel = uniform.log().neg().log().neg();
    let soft = softmax((logits + gumbel).div_scalar(tau), 2);
    if !hard {
        return soft;
    }
    let [batch, tokens, codes] = shape;
    let chosen = soft.clone().argmax(2).reshape([batch * tokens]);
    let one_hot: Tensor<2> = chosen.one_hot(codes).float();
    one_hot.reshape([batch, tokens, codes]) - soft.clone().detach() + soft
}

/// The decoder's input for one part, `[batch, code_dim, tokens]`, from selection weights
/// `[batch, tokens, codebook_size]` over `codebook` `[codebook_size, code_dim]`.
pub fn mix_codes(weights: Tensor<3>, codebook: Tensor<2>) -> Tensor<3> {
    let [batch, tokens, codes] = weights.dims();
    let dim = codebook.dims()[1];
    weights.reshape([batch * tokens, codes]).matmul(codebook).reshape([batch, tokens, dim]).swap_dims(1, 2)
}
