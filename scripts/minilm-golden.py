"""The golden values of text/tests/golden.rs: all-MiniLM-L6-v2's forward in plain numpy (float64),
written from the BERT equations, independent of burn. Dev only; needs numpy and tokenizers:

    python3 -m venv /tmp/refenv && /tmp/refenv/bin/pip install numpy tokenizers
    /tmp/refenv/bin/python scripts/minilm-golden.py models/all-MiniLM-L6-v2 > text/tests/golden.json
"""
import json
import math
import struct
import sys

import numpy as np
from tokenizers import Tokenizer

SENTENCES = [
    "a person walks forward slowly.",
    "Someone raises the right hand and waves!",
    "the person sits down on a chair, then stands up again",
    "jogging in place",
]
TOKEN_SENTENCE = 1  # whose per-token features are checked too


def load_safetensors(path):
    with open(path, "rb") as f:
        header_len = struct.unpack("<Q", f.read(8))[0]
        header = json.loads(f.read(header_len))
        data = f.read()
    tensors = {}
    for name, entry in header.items():
        if name == "__metadata__" or entry["dtype"] != "F32":
            continue
        start, end = entry["data_offsets"]
        tensors[name] = np.frombuffer(data[start:end], dtype="<f4").reshape(entry["shape"]).astype(np.float64)
    return tensors


def layer_norm(x, weight, bias, eps):
    mean = x.mean(-1, keepdims=True)
    var = ((x - mean) ** 2).mean(-1, keepdims=True)
    return (x - mean) / np.sqrt(var + eps) * weight + bias


def gelu(x):
    erf = np.vectorize(math.erf)
    return 0.5 * x * (1.0 + erf(x / math.sqrt(2.0)))


def forward(w, config, ids):
    eps = config["layer_norm_eps"]
    heads = config["num_attention_heads"]
    n = len(ids)
    x = w["embeddings.word_embeddings.weight"][ids] + w["embeddings.position_embeddings.weight"][:n] + w["embeddings.token_type_embeddings.weight"][0]
    x = layer_norm(x, w["embeddings.LayerNorm.weight"], w["embeddings.LayerNorm.bias"], eps)
    for i in range(config["num_hidden_layers"]):
        p = f"encoder.layer.{i}."
        lin = lambda v, name: v @ w[p + name + ".weight"].T + w[p + name + ".bias"]
        q, k, v = (lin(x, "attention.self." + s).reshape(n, heads, -1).transpose(1, 0, 2) for s in ("query", "key", "value"))
        scores = q @ k.transpose(0, 2, 1) / math.sqrt(q.shape[-1])
        scores = np.exp(scores - scores.max(-1, keepdims=True))
        attended = (scores / scores.sum(-1, keepdims=True)) @ v
        attended = attended.transpose(1, 0, 2).reshape(n, -1)
        x = layer_norm(lin(attended, "attention.output.dense") + x, w[p + "attention.output.LayerNorm.weight"], w[p + "attention.output.LayerNorm.bias"], eps)
        x = layer_norm(lin(gelu(lin(x, "intermediate.dense")), "output.dense") + x, w[p + "output.LayerNorm.weight"], w[p + "output.LayerNorm.bias"], eps)
    return x


def unit(x):
    return x / np.linalg.norm(x, axis=-1, keepdims=True)


def main(folder):
    config = json.load(open(f"{folder}/config.json"))
    weights = load_safetensors(f"{folder}/model.safetensors")
    tokenizer = Tokenizer.from_file(f"{folder}/tokenizer.json")
    tokenizer.no_padding()
    cases = []
    for index, sentence in enumerate(SENTENCES):
        ids = tokenizer.encode(sentence).ids
        hidden = forward(weights, config, ids)
        case = {"text": sentence, "ids": ids, "sentence_feature": unit(hidden.mean(0)).round(7).tolist()}
        if index == TOKEN_SENTENCE:
            case["token_features"] = unit(hidden[1:-1]).round(7).tolist()
        cases.append(case)
    json.dump({"model": "all-MiniLM-L6-v2", "reference": "scripts/minilm-golden.py (numpy, float64)", "cases": cases}, sys.stdout)


if __name__ == "__main__":
    main(sys.argv[1])
