//! BERT's input embeddings: word + position + segment (always the first), then a layer norm.

use burn::nn::{Embedding, EmbeddingConfig, LayerNorm, LayerNormConfig};
use burn::prelude::*;

use crate::config::MiniLmConfig;

#[derive(Module, Debug)]
pub struct Embeddings {
    word_embeddings: Embedding,
    position_embeddings: Embedding,
    token_type_embeddings: Embedding,
    layer_norm: LayerNorm,
}

impl Embeddings {
    pub fn new(config: &MiniLmConfig, device: &Device) -> Self {
        Self {
            word_embeddings: EmbeddingConfig::new(config.vocab_size, config.hidden_size).init(device),
            position_embeddings: EmbeddingConfig::new(config.max_position_embeddings, config.hidden_size).init(device),
            token_type_embeddings: EmbeddingConfig::new(config.type_vocab_size, config.hidden_size).init(device),
            layer_norm: LayerNormConfig::new(config.hidden_size).with_epsilon(config.layer_norm_eps).init(device),
        }
    }

    /// `ids`: [batch, positions] token ids; gives [batch, positions, width].
    pub fn forward(&self, ids: Tensor<2, Int>) -> Tensor<3> {
        let [batch, positions] = ids.dims();
        let device = ids.device();
        let position_ids = Tensor::<1, Int>::arange(0..positions as i64, &device).unsqueeze::<2>().repeat_dim(0, batch);
        let segment_ids = Tensor::<2, Int>::zeros([batch, positions], &device);
        let summed = self.word_embeddings.forward(ids) + self.position_embeddings.forward(position_ids) + self.token_type_embeddings.forward(segment_ids);
        self.layer_norm.forward(summed)
    }
}
