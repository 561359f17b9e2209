//! The llama forward over SmolLM2's GGUF tensors. Its input is a sequence of embeddings, so a
//! prompt can mix embedded words with embeddings that are no word (the motion tokens).

use std::collections::HashMap;
use std::path::Path;
use candle_core::quantized::QTensor;
use candle_core::{Device, Tensor, Var};

use crate::adapter::{AdapterConfig, LowRank, SCALE_TENSOR};
use crate::attention::{Attention, KeyValues};
use crate::block::Block;
use crate::config::LlamaConfig;
use crate::feed_forward::FeedForward;
use crate::gguf;
use crate::norm::RmsNorm;
use crate::projection::Projection;
use crate::rope::Rope;
use crate::{Error, Result};

/// How the projections are held.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Precision {
    /// Eight-bit (Q8_0, re-stored from the file's Q4_1 on loading): the fast path for
    /// generation, through which no gradient passes.
    Quantized,
    /// Expanded to f32: four times the memory, and what training needs, since gradients reach
    /// the input embeddings only through ordinary matrix products.
    Float32,
}

#[derive(Debug)]
pub struct LanguageModel {
    config: LlamaConfig,
    /// The token embedding, `vocabulary x width`.
    embedding: Tensor,
    blocks: Vec<Block>,
    final_norm: RmsNorm,
    /// The output head: the token embedding again (SmolLM2 ties them).
    head: Projection,
    rope: Rope,
}

/// The keys and values of every block for the positions read so far.
#[derive(Debug, Default)]
pub struct Cache {
    blocks: Vec<KeyValues>,
    /// Read without the adapters, as the file's model (any prompt that is not a motion's).
    plain: bool,
}

impl Cache {
    /// A cache for reading as the file's model, the adapters (if any) left out.
    pub fn without_adapters() -> Self {
        Self { blocks: Vec::new(), plain: true }
    }

    /// Positions the cache holds.
    pub fn positions(&self) -> usize {
        self.blocks.first().and_then(|kv| kv.as_ref()).map_or(0, |(k, _)| k.dim(2).unwrap_or(0))
    }
}

impl LanguageModel {
    /// Reads a llama GGUF file (SmolLM2-135M-Instruct's) onto the CPU.
    pub fn load(path: &Path, precision: Precision) -> Result<Self> {
        let device = Device::Cpu;
        let (content, mut reader) = gguf::open(path)?;
        let format = |message: String| Error::Format { path: path.to_path_buf(), message };
        let config = LlamaConfig::from_header(&content, path)?;
        let mut tensor = |name: &str, shape: &[usize]| -> Result<QTensor> {
            let tensor = content.tensor(&mut reader, name, &device).map_err(|e| format(format!("tensor {name}: {e}")))?;
            // GGUF lists dimensions innermost first; candle turns them to row-major.
            if tensor.shape().dims() != shape {
                return Err(format(format!("tensor {name} is {:?}, expected {shape:?}", tensor.shape().dims())));
            }
            Ok(tensor)
        };
        let projection = |q: QTensor| -> Result<Projection> {
            Ok(match precision {
                Precision::Quantized => Projection::quantized(q, &device, true)?,
                Precision::Float32 => Projection::Dense(q.dequantize(&device)?),
            })
        };
        let (width, kv_width, hidden) = (config.width, config.kv_heads * config.head_width(), config.feed_forward);
        // The vocabulary's size is the file's own.
        let vocabulary = content.tensor_infos.get("token_embd.weight").map(|info| info.shape.dims()[0]).ok_or_else(|| format("no token_embd.weight".into()))?;
        let token_embedding = tensor("token_embd.weight", &[vocabulary, width])?;
        let embedding = token_embedding.dequantize(&device)?;
        let head = match precision {
            Precision::Quantized => Projection::quantized(token_embedding, &device, false)?,
            Precision::Float32 => Projection::Dense(embedding.clone()),
        };
        // Generation takes candle's fused kernels; training needs operations gradients pass through.
        let fused = precision == Precision::Quantized;
        let norm = |q: QTensor| -> Result<RmsNorm> { Ok(RmsNorm::new(q.dequantize(&device)?, config.norm_epsilon, fused)) };
        let mut blocks = Vec::with_capacity(config.blocks);
        for b in 0..config.blocks {
            let name = |part: &str| format!("blk.{b}.{part}.weight");
            blocks.push(Block {
                attention_norm: norm(tensor(&name("attn_norm"), &[width])?)?,
                attention: Attention {
                    query: projection(tensor(&name("attn_q"), &[width, width])?)?,
                    key: projection(tensor(&name("attn_k"), &[kv_width, width])?)?,
                    value: projection(tensor(&name("attn_v"), &[kv_width, width])?)?,
                    output: projection(tensor(&name("attn_output"), &[width, width])?)?,
                    heads: config.heads,
                    kv_heads: config.kv_heads,
                    head_width: config.head_width(),
                    adapters: None,
                    fused,
                },
                feed_forward_norm: norm(tensor(&name("ffn_norm"), &[width])?)?,
                feed_forward: FeedForward {
                    gate: projection(tensor(&name("ffn_gate"), &[hidden, width])?)?,
                    up: projection(tensor(&name("ffn_up"), &[hidden, width])?)?,
                    down: projection(tensor(&name("ffn_down"), &[width, hidden])?)?,
                },
            });
        }
        let final_norm = norm(tensor("output_norm.weight", &[width])?)?;
        let rope = Rope::new(config.head_width(), config.rope_base, config.context, &device, fused)?;
        Ok(Self { config, embedding, blocks, final_norm, head, rope })
    }

    pub fn config(&self) -> &LlamaConfig {
        &self.config
    }

    pub fn vocabulary_size(&self) -> usize {
        self.embedding.dims()[0]
    }

    pub fn device(&self) -> &Device {
        self.embedding.device()
    }

    /// The embeddings of `tokens`, `tokens x width`.
    pub fn embed(&self, tokens: &[u32]) -> Result<Tensor> {
        let ids = Tensor::new(tokens, self.device())?;
        Ok(self.embedding.index_select(&ids, 0)?)
    }

    /// The final hidden states of `inputs` (`batch x positions x width`), read after what `cache`
    /// holds, which then holds them too.
    pub fn hidden(&self, inputs: &Tensor, cache: &mut Cache) -> Result<Tensor> {
        let (_, positions, width) = inputs.dims3()?;
        if width != self.config.width {
            return Err(Error::EmbeddingWidth { got: width, expected: self.config.width });
        }
        let total = cache.positions() + positions;
        if total > self.config.context {
            return Err(Error::PromptTooLong { tokens: total, limit: self.config.context });
        }
        cache.blocks.resize_with(self.blocks.len(), || None);
        let mut x = inputs.clone();
        for (block, kv) in self.blocks.iter().zip(&mut cache.blocks) {
            x = block.forward(&x, &self.rope, kv, !cache.plain)?;
        }
        self.final_norm.forward(&x)
    }

    /// Widths of the query and value projections: (in, query out, value out).
    fn adapted_widths(&self) -> (usize, usize, usize) {
        (self.config.width, self.config.width, self.config.kv_heads * self.config.head_width())
    }

    /// Attaches fresh LoRA adapters to every block's query and value projections (the model's
    /// outputs are unchanged until they are trained).
    pub fn adapt(&mut self, config: AdapterConfig, seed: u64) -> Result<()> {
        let (input, query, value) = self.adapted_widths();
        let mut rng = <rand::rngs::SmallRng as rand::SeedableRng>::seed_from_u64(seed);
        for block in &mut self.blocks {
            block.attention.adapters = Some([LowRank::initial(input, query, config, &mut rng)?, LowRank::initial(input, value, config, &mut rng)?]);
        }
        Ok(())
    }

    /// Attaches the adapters held in `tensors` (as [`LanguageModel::adapter_tensors`] names
    /// them), if they hold any; whether they did.
    pub fn load_adapters(&mut self, tensors: &HashMap<String, Tensor>) -> Result<bool> {
        let Some(scale) = tensors.get(SCALE_TENSOR) else { return Ok(false) };
        let scale = scale.to_dtype(candle_core::DType::F64)?.flatten_all()?.to_vec1::<f64>()?.first().copied().ok_or_else(|| crate::Error::Adapter(format!("{SCALE_TENSOR} is empty")))?;
        let (input, query, value) = self.adapted_widths();
        for (b, block) in self.blocks.iter_mut().enumerate() {
            block.attention.adapters = Some([
                LowRank::from_tensors(tensors, &format!("blk.{b}.attn_q"), input, query, scale)?,
                LowRank::from_tensors(tensors, &format!("blk.{b}.attn_v"), input, value, scale)?,
            ]);
        }
        Ok(true)
    }

    /// The adapters' trainable tensors (none before [`LanguageModel::adapt`]).
    pub fn adapter_vars(&self) -> Vec<Var> {
        self.blocks.iter().filter_map(|b| b.attention.adapters.as_ref()).flat_map(|pair| pair.iter().flat_map(|a| a.vars())).collect()
    }

    /// The adapters by name, and their scale, for a weights file.
    pub fn adapter_tensors(&self) -> Result<Vec<(String, Tensor)>> {
        let mut named = Vec::new();
        for (b, block) in self.blocks.iter().enumerate() {
            if let Some([query, value]) = &block.attention.adapters {
                named.extend(query.named_tensors(&format!("blk.{b}.attn_q")));
                named.extend(value.named_tensors(&format!("blk.{b}.attn_v")));
                if b == 0 {
                    named.push((SCALE_TENSOR.to_string(), Tensor::new(&[query.scale() as f32], self.device())?));
                }
            }
        }
        Ok(named)
    }

    /// Next-token logits of hidden states, `... x vocabulary`.
    pub fn logits(&self, hidden: &Tensor) -> Result<Tensor> {
        self.head.forward(hidden)
    }
}
