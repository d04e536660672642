#!/usr/bin/env python3
"""Independent numpy reference of the all-MiniLM-L6-v2 sentence embedding (BERT forward,
mean pooling over the attention mask, L2 norm), used to produce the reference values of
nodes/executor/tests/text.rs. Needs numpy, tokenizers and safetensors in the venv:
    .venv/bin/python scripts/minilm_reference.py MODEL_DIR "A person is walking."
"""
import json
import math
import sys

import numpy as np
from safetensors.numpy import load_file
from tokenizers import Tokenizer


def layer_norm(x, g, b, eps):
    mu = x.mean(-1, keepdims=True)
    var = ((x - mu) ** 2).mean(-1, keepdims=True)
    return (x - mu) / np.sqrt(var + eps) * g + b


def gelu(x):
    erf = np.vectorize(math.erf)
    return 0.5 * x * (1.0 + erf(x / math.sqrt(2.0)))


def embed(model_dir, sentence):
    cfg = json.load(open(f"{model_dir}/config.json"))
    w = {k: v.astype(np.float64) for k, v in load_file(f"{model_dir}/model.safetensors").items()}
    enc = Tokenizer.from_file(f"{model_dir}/tokenizer.json").encode(sentence)
    # tokenizer.json pads to 128; padded keys are masked, so dropping them is equivalent.
    ids = [i for i, m in zip(enc.ids, enc.attention_mask) if m]
    eps, heads = cfg["layer_norm_eps"], cfg["num_attention_heads"]
    t = len(ids)
    x = w["embeddings.word_embeddings.weight"][ids] + w["embeddings.position_embeddings.weight"][:t] \
        + w["embeddings.token_type_embeddings.weight"][0]
    x = layer_norm(x, w["embeddings.LayerNorm.weight"], w["embeddings.LayerNorm.bias"], eps)
    for i in range(cfg["num_hidden_layers"]):
        p = f"encoder.layer.{i}."
        lin = lambda h, n: h @ w[p + n + ".weight"].T + w[p + n + ".bias"]
        q, k, v = (lin(x, f"attention.self.{n}") for n in ("query", "key", "value"))
        hd = q.shape[1] // heads
        split = lambda m: m.reshape(t, heads, hd).transpose(1, 0, 2)
        s = split(q) @ split(k).transpose(0, 2, 1) / math.sqrt(hd)
        s = np.exp(s - s.max(-1, keepdims=True))
        s /= s.sum(-1, keepdims=True)
        ctx = (s @ split(v)).transpose(1, 0, 2).reshape(t, -1)
        x = layer_norm(x + lin(ctx, "attention.output.dense"),
                       w[p + "attention.output.LayerNorm.weight"], w[p + "attention.output.LayerNorm.bias"], eps)
        h = gelu(lin(x, "intermediate.dense"))
        x = layer_norm(x + lin(h, "output.dense"), w[p + "output.LayerNorm.weight"], w[p + "output.LayerNorm.bias"], eps)
    mean = x.mean(0)
    return mean / np.linalg.norm(mean)


if __name__ == "__main__":
    e = embed(sys.argv[1], sys.argv[2])
    print(", ".join(f"{v:.6f}" for v in e[:8]), "| sum", f"{e.sum():.6f}")
