#!/usr/bin/env python3
"""The executor's engine against PyTorch on the same model (issue: the executor's engine).

1. Agreement. `bibo executor engine-export` writes freshly initialised weights, a fixed VAE
   problem and a fixed denoiser problem (every random input drawn by bibo), bibo's losses
   and gradients, and bibo's losses over 200 AdamW updates on each problem. This script
   restates the VAE and the denoiser in PyTorch (below, following nodes/executor/src:
   layers.rs, vae.rs, causal.rs, denoiser.rs, control.rs, train.rs), loads the same weights
   and compares: loss and every gradient (relative error ||a - b|| / ||b||), then the 200
   losses.
2. Speed. Full training steps (loss, backward, clipping, AdamW; the denoiser behind the
   frozen VAE encoder) on random data at each batch size and thread count, PyTorch in this
   process and bibo through `bibo executor engine-time`, one after the other, with each
   engine's f32 512^3 matmul peak from the same run.

Run through scripts/bench-engine.sh, which installs PyTorch into .venv-torch first.
"""

import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
import time

import torch
import torch.nn.functional as F
from safetensors.torch import load_file

BLOCKED = -1e9
SIGNAL_WIDTHS = [2, 2, 1, 3, 3, 3, 3, 3, 3]


# --- the model, restated -----------------------------------------------------------------

def linear(p, name, x):
    w = p[name + ".weight"]
    y = x.to(w.dtype) @ w.T
    b = p.get(name + ".bias")
    return y if b is None else y + b


def norm(p, name, x):
    return F.layer_norm(x, x.shape[-1:], p[name + ".weight"], p[name + ".bias"], 1e-5)


def attention(p, name, x, memory, mask, heads):
    b, tq, h = x.shape
    tk = memory.shape[1]
    hd = h // heads
    q = linear(p, name + ".q", x).view(b, tq, heads, hd).transpose(1, 2)
    k = linear(p, name + ".k", memory).view(b, tk, heads, hd).transpose(1, 2)
    v = linear(p, name + ".v", memory).view(b, tk, heads, hd).transpose(1, 2)
    scores = (q @ k.transpose(-1, -2)) * (1.0 / math.sqrt(hd))
    if mask is not None:
        scores = scores + mask
    mixed = torch.softmax(scores, dim=-1) @ v
    return linear(p, name + ".out", mixed.transpose(1, 2).reshape(b, tq, h))


def transformer_layer(p, name, x, cfg, self_mask, cross):
    n = norm(p, name + ".self_norm", x)
    x = x + attention(p, name + ".self_attn", n, n, self_mask, cfg["heads"])
    if cross is not None:
        memory, mask = cross
        x = x + attention(p, name + ".cross_attn", norm(p, name + ".cross_norm", x), memory, mask,
                          cfg["heads"])
    up = linear(p, name + ".ffn.up", norm(p, name + ".ffn_norm", x))
    return x + linear(p, name + ".ffn.down", F.gelu(up, approximate="tanh"))


def skip_transformer(p, name, x, cfg, self_mask=None, cross=None):
    half = cfg["layers"] // 2
    skips = []
    for i in range(half):
        x = transformer_layer(p, f"{name}.in{i}", x, cfg, self_mask, cross)
        skips.append(x)
    if cfg["layers"] % 2 == 1:
        x = transformer_layer(p, f"{name}.mid", x, cfg, self_mask, cross)
    for i in range(half):
        x = linear(p, f"{name}.skip{i}", torch.cat([x, skips.pop()], dim=-1))
        x = transformer_layer(p, f"{name}.out{i}", x, cfg, self_mask, cross)
    return norm(p, name + ".final_norm", x)


def sinusoidal(values, dim):
    half = max(dim // 2, 1)
    i = torch.arange(dim, dtype=torch.float32)
    freq = torch.exp(-math.log(10_000.0) * (i % half) / half)
    angle = torch.as_tensor(values, dtype=torch.float32)[:, None] * freq[None, :]
    return torch.where(i < dim // 2, torch.sin(angle), torch.cos(angle))


def encoder_keys(frames, k):
    return [(f, 0) for f in range(frames)] + [((l + 1) * k - 1, 1) for l in range(frames // k)]


def decoder_keys(tokens, k):
    return [(l * k, 0) for l in range(tokens)] + [(f, 1) for f in range(tokens * k)]


def self_mask(keys):
    return torch.tensor([[0.0 if kk <= q else BLOCKED for kk in keys] for q in keys])


def window_mask(keys, tokens, k):
    return torch.tensor([[0.0 if m <= q[0] // k else BLOCKED for m in range(tokens)] for q in keys])


class Vae:
    def __init__(self, p, cfg):
        self.p, self.cfg = p, cfg
        self.h = cfg["vae"]["hidden"]
        self.k = cfg["frames_per_token"]
        self.ld = cfg["latent_dim"]
        self.masks = {}

    def positions(self, keys):
        pos = sinusoidal([t for t, _ in keys], self.h)
        ranks = torch.tensor([r for _, r in keys])
        return (pos + self.p["vae.type_embedding"][ranks]).unsqueeze(0)

    def encode(self, frames):
        p = {k[4:]: v for k, v in self.p.items() if k.startswith("vae.")}
        b, f, _ = frames.shape
        tokens = f // self.k
        keys = encoder_keys(f, self.k)
        queries = p["latent_query"].expand(b, tokens, self.h)
        x = torch.cat([linear(p, "frame_in", frames), queries], dim=1) + self.positions(keys)
        mask = self.masks.setdefault(("enc", f), self_mask(keys))
        y = skip_transformer(p, "encoder", x, self.cfg["vae"], self_mask=mask)
        stats = linear(p, "to_posterior", y[:, f:f + tokens])
        return stats[..., :self.ld], stats[..., self.ld:].clamp(-30.0, 20.0)

    def decode(self, latents):
        p = {k[4:]: v for k, v in self.p.items() if k.startswith("vae.")}
        b, tokens, _ = latents.shape
        frames = tokens * self.k
        keys = decoder_keys(tokens, self.k)
        pos = self.positions(keys)
        memory = linear(p, "latent_in", latents) + pos[:, :tokens]
        queries = p["frame_query"].expand(b, frames, self.h) + pos[:, tokens:]
        x = torch.cat([memory, queries], dim=1)
        mask = self.masks.setdefault(("dec", tokens), self_mask(keys))
        window = self.masks.setdefault(("win", tokens), window_mask(keys, tokens, self.k))
        y = skip_transformer(p, "decoder", x, self.cfg["vae"], self_mask=mask,
                             cross=(memory, window))
        return linear(p, "frame_out", y[:, tokens:])

    def loss(self, frames, eps, kl_weight):
        mean, logvar = self.encode(frames)
        z = mean + torch.exp(0.5 * logvar) * eps
        recon = F.mse_loss(self.decode(z), frames)
        kl = (0.5 * (mean.square() + logvar.exp() - logvar) - 0.5).mean()
        return recon + kl_weight * kl


class Denoiser:
    def __init__(self, p, cfg):
        self.p = {k[9:]: v for k, v in p.items() if k.startswith("denoiser.")}
        self.cfg = cfg
        self.h = cfg["denoiser"]["hidden"]

    def control(self, values, masks):
        p = self.p
        token = p["control.bias"].expand(values.shape[0], self.h)
        off = 0
        for i, w in enumerate(SIGNAL_WIDTHS):
            hidden = F.silu(linear(p, f"control.signal{i}.0", values[:, off:off + w]))
            token = token + linear(p, f"control.signal{i}.1", hidden) * masks[:, i:i + 1]
            off += w
        return token

    def forward(self, noisy, t, executed, caption, values, masks, keep):
        p = self.p
        la, lf = executed.shape[1], noisy.shape[1]
        keep = keep.view(-1, 1)

        def choose(c, null):
            return c * keep + null * (1.0 - keep)

        caption = choose(linear(p, "caption_in", caption), p["null_caption"])
        control = choose(self.control(values, masks), p["null_control"])
        pos = sinusoidal(list(range(la + lf)), self.h)
        time_emb = linear(p, "time_mlp.1", F.silu(linear(p, "time_mlp.0", sinusoidal(t, self.h))))
        x = linear(p, "latent_in", noisy) + pos[la:].unsqueeze(0) + (time_emb + control).unsqueeze(1)
        executed_tokens = linear(p, "executed_in", executed) + pos[:la].unsqueeze(0)
        memory = torch.cat([executed_tokens, caption.unsqueeze(1), control.unsqueeze(1)], dim=1)
        y = skip_transformer(p, "backbone", x, self.cfg["denoiser"], cross=(memory, None))
        return linear(p, "out", y)


def alphas_cumprod(d):
    n = d["train_timesteps"]
    a, b = math.sqrt(d["beta_start"]), math.sqrt(d["beta_end"])
    betas = [(a + (b - a) * (t / (n - 1) if n > 1 else 0.0)) ** 2 for t in range(n)]
    return torch.cumprod(1.0 - torch.tensor(betas, dtype=torch.float64), 0).float()


# --- the optimiser, as train.rs ------------------------------------------------------------

class ScheduledAdamW:
    def __init__(self, params, train_cfg):
        self.params = params
        self.cfg = train_cfg
        self.m = [torch.zeros_like(q) for q in params]
        self.v = [torch.zeros_like(q) for q in params]
        self.step_count = 0

    def learning_rate(self, step):
        c = self.cfg
        if step < c["warmup_steps"]:
            return c["learning_rate"] * (step + 1) / c["warmup_steps"]
        span = max(c["total_steps"] - c["warmup_steps"], 1)
        progress = min((step - c["warmup_steps"]) / span, 1.0)
        return c["learning_rate"] * 0.5 * (1.0 + math.cos(math.pi * progress))

    @torch.no_grad()
    def step(self):
        grads = [q.grad for q in self.params]
        total = sum(float(g.double().square().sum()) for g in grads if g is not None)
        norm_ = math.sqrt(total)
        scale = self.cfg["grad_clip"] / (norm_ + 1e-6) if norm_ > self.cfg["grad_clip"] else 1.0
        lr = self.learning_rate(self.step_count)
        self.step_count += 1
        t = self.step_count
        sm, sv = 1.0 / (1.0 - 0.9 ** t), 1.0 / (1.0 - 0.999 ** t)
        for q, g, m, v in zip(self.params, grads, self.m, self.v):
            if g is None:
                continue
            g = g * scale
            m.mul_(0.9).add_(g, alpha=0.1)
            v.mul_(0.999).add_(g.square(), alpha=0.001)
            q.sub_(lr * (m * sm) / ((v * sv).sqrt() + 1e-8))
            q.grad = None


# --- agreement -----------------------------------------------------------------------------

def rel(a, b):
    return float((a.double() - b.double()).norm() / b.double().norm().clamp_min(1e-30))


def fresh(params, prefix):
    return {k: v.clone().requires_grad_(k.startswith(prefix)) for k, v in params.items()}


def agreement(bibo, config, out_dir, batch, steps):
    subprocess.run([bibo, "executor", "engine-export", "--config", config, "--batch", str(batch),
                    "--steps", str(steps), "--out", out_dir], check=True, stdout=subprocess.DEVNULL)
    cfg = json.load(open(os.path.join(out_dir, "config.json")))
    params = load_file(os.path.join(out_dir, "params.safetensors"))
    prob = load_file(os.path.join(out_dir, "problem.safetensors"))
    ref = load_file(os.path.join(out_dir, "reference.safetensors"))
    m = cfg["model"]
    rows = {}

    def vae_loss(p):
        return Vae(p, m).loss(prob["vae.frames"], prob["vae.eps"], m["kl_weight"])

    def den_loss(p):
        eps = Denoiser(p, m).forward(prob["denoiser.noisy"], prob["denoiser.t"],
                                     prob["denoiser.executed"], prob["denoiser.caption"],
                                     prob["denoiser.control_values"],
                                     prob["denoiser.control_masks"], prob["denoiser.keep"])
        return F.mse_loss(eps, prob["denoiser.noise"])

    def grads(net, loss_fn, dtype):
        nonlocal prob
        saved = prob
        prob = {k: v.to(dtype) for k, v in saved.items()}
        p = fresh({k: v.to(dtype) for k, v in params.items()}, net + ".")
        loss = loss_fn(p)
        loss.backward()
        prob = saved
        return float(loss.detach()), {k[len(net) + 1:]: p[k].grad for k in p if k.startswith(net + ".")}

    for net, loss_fn in [("vae", vae_loss), ("denoiser", den_loss)]:
        loss, g32 = grads(net, loss_fn, torch.float32)
        _, g64 = grads(net, loss_fn, torch.float64)
        grad_errors = {k: rel(g, ref[f"{net}.grad.{k}"]) for k, g in g32.items()}
        bibo_vs_f64 = max(rel(ref[f"{net}.grad.{k}"], g) for k, g in g64.items())
        torch_vs_f64 = max(rel(g32[k], g) for k, g in g64.items())
        worst = max(grad_errors, key=grad_errors.get)
        p = fresh(params, net + ".")
        trained = [v for _, v in sorted((k, v) for k, v in p.items() if k.startswith(net + "."))]
        opt = ScheduledAdamW(trained, cfg["training"])
        losses = []
        for _ in range(steps):
            l = loss_fn(p)
            losses.append(float(l.detach()))
            l.backward()
            opt.step()
        ours = ref[f"{net}.losses"].tolist()
        curve = [abs(a - b) / abs(b) for a, b in zip(losses, ours)]
        rows[net] = {
            "loss_rel_error": abs(loss - float(ref[f"{net}.loss"])) / abs(float(ref[f"{net}.loss"])),
            "worst_gradient": worst,
            "worst_gradient_rel_error": grad_errors[worst],
            "bibo_vs_float64": bibo_vs_f64,
            "torch_vs_float64": torch_vs_f64,
            "parameters": len(grad_errors),
            "first_loss": [losses[0], ours[0]],
            "last_loss": [losses[-1], ours[-1]],
            "curve_max_rel_diff": max(curve),
            "curve_max_rel_diff_first_50": max(curve[:50]),
        }
    return rows


# --- speed ---------------------------------------------------------------------------------

def torch_matmul_peak(n=512, reps=10):
    a, b = torch.randn(n, n), torch.randn(n, n)
    best = float("inf")
    for _ in range(reps):
        t0 = time.perf_counter()
        (a @ b)[0, 0].item()
        best = min(best, time.perf_counter() - t0)
    return 2 * n ** 3 / best / 1e9


def torch_steps_per_second(params, cfg, network, batch, warmup, steps):
    m = cfg["model"]
    net = "vae" if network == "vae" else "denoiser"
    p = fresh(params, net + ".")
    opt = ScheduledAdamW([v for _, v in sorted((k, v) for k, v in p.items() if k.startswith(net + "."))],
                         cfg["training"])
    vae = Vae(p, m)
    frames = m["prefix_frames"] + m["future_frames"]
    k = m["frames_per_token"]
    acp = alphas_cumprod(m["diffusion"])
    data = {
        "frames": torch.randn(batch, frames, m["feature_dim"]),
        "executed": torch.randn(batch, m["prefix_frames"], m["feature_dim"]),
        "future": torch.randn(batch, m["future_frames"], m["feature_dim"]),
        "caption": F.normalize(torch.randn(batch, m["text_dim"]), dim=1),
        "values": torch.randn(batch, sum(SIGNAL_WIDTHS)),
        "masks": (torch.rand(batch, len(SIGNAL_WIDTHS)) < 0.5).float(),
    }

    def one():
        if network == "vae":
            eps = torch.randn(batch, frames // k, m["latent_dim"])
            loss = vae.loss(data["frames"], eps, m["kl_weight"])
        else:
            with torch.no_grad():
                executed = vae.encode(data["executed"])[0]
                x0 = vae.encode(data["future"])[0]
            t = torch.randint(0, len(acp), (batch,))
            noise = torch.randn_like(x0)
            a = acp[t].view(-1, 1, 1)
            noisy = a.sqrt() * x0 + (1 - a).sqrt() * noise
            keep = (torch.rand(batch) >= 0.1).float()
            eps = Denoiser(p, m).forward(noisy, t.float(), executed, data["caption"],
                                         data["values"], data["masks"], keep)
            loss = F.mse_loss(eps, noise)
        loss.backward()
        opt.step()

    for _ in range(warmup):
        one()
    t0 = time.perf_counter()
    for _ in range(steps):
        one()
    return steps / (time.perf_counter() - t0)


def bibo_timings(bibo, config, network, batches, threads, steps):
    out = subprocess.run([bibo, "executor", "engine-time", "--config", config, "--network", network,
                          "--batch", ",".join(map(str, batches)), "--threads", str(threads),
                          "--steps", str(steps)], check=True, capture_output=True, text=True).stdout
    return {r["batch"]: r for r in map(json.loads, out.strip().splitlines())}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--bibo", default="target/release/bibo")
    ap.add_argument("--configs", default="config/executor/default.yaml,config/executor/paper.yaml")
    ap.add_argument("--batches", default="16,64,256")
    ap.add_argument("--threads", default="1,2")
    ap.add_argument("--steps", type=int, default=10, help="timed steps per cell")
    ap.add_argument("--agreement-steps", type=int, default=200)
    ap.add_argument("--agreement-batch", type=int, default=16)
    ap.add_argument("--skip-agreement", action="store_true")
    ap.add_argument("--skip-timing", action="store_true")
    args = ap.parse_args()
    batches = [int(b) for b in args.batches.split(",")]
    print(f"# engine side by side: torch {torch.__version__}, {os.cpu_count()} CPUs, "
          f"{time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}")
    for config in args.configs.split(","):
        name = os.path.splitext(os.path.basename(config))[0]
        with tempfile.TemporaryDirectory() as d:
            if not args.skip_agreement:
                torch.set_num_threads(1)
                rows = agreement(args.bibo, config, d, args.agreement_batch, args.agreement_steps)
                print(f"\n## {name}: agreement (batch {args.agreement_batch}, "
                      f"{args.agreement_steps} updates)\n")
                print("| network | parameters | loss rel. error | worst gradient rel. error, torch vs bibo "
                      "(tensor) | worst vs float64 torch: bibo / torch f32 "
                      "| first / last loss, torch vs bibo | curve max rel. diff (first 50 / all) |")
                print("|---|---|---|---|---|---|---|")
                for net, r in rows.items():
                    print(f"| {net} | {r['parameters']} | {r['loss_rel_error']:.1e} | "
                          f"{r['worst_gradient_rel_error']:.1e} ({r['worst_gradient']}) | "
                          f"{r['bibo_vs_float64']:.1e} / {r['torch_vs_float64']:.1e} | "
                          f"{r['first_loss'][0]:.5f} / {r['last_loss'][0]:.5f} vs "
                          f"{r['first_loss'][1]:.5f} / {r['last_loss'][1]:.5f} | "
                          f"{r['curve_max_rel_diff_first_50']:.1e} / {r['curve_max_rel_diff']:.1e} |")
            if args.skip_timing:
                continue
            subprocess.run([args.bibo, "executor", "engine-export", "--config", config, "--batch", "1",
                            "--steps", "0", "--out", d], check=True, stdout=subprocess.DEVNULL)
            cfg = json.load(open(os.path.join(d, "config.json")))
            params = load_file(os.path.join(d, "params.safetensors"))
        print(f"\n## {name}: training steps per second (full step: loss, backward, clip, AdamW)\n")
        print("| network | threads | batch | torch steps/s | bibo steps/s | bibo / torch "
              "| bibo GFLOP/s (of its matmul peak) | torch GFLOP/s (of its peak) |")
        print("|---|---|---|---|---|---|---|---|")
        for network in ["vae", "denoiser"]:
            for threads in [int(t) for t in args.threads.split(",")]:
                torch.set_num_threads(threads)
                torch_peak = torch_matmul_peak()
                ours = bibo_timings(args.bibo, config, network, batches, threads, args.steps)
                for b in batches:
                    tps = torch_steps_per_second(params, cfg, network, b, 2, args.steps)
                    r = ours[b]
                    flops_per_step = r["gflops"] / r["steps_per_second"]
                    tg = tps * flops_per_step
                    print(f"| {network} | {threads} | {b} | {tps:.2f} | {r['steps_per_second']:.2f} | "
                          f"{r['steps_per_second'] / tps:.2f} | {r['gflops']:.1f} "
                          f"({100 * r['gflops'] / r['matmul_peak_gflops']:.0f} % of "
                          f"{r['matmul_peak_gflops']:.0f}) | {tg:.1f} ({100 * tg / torch_peak:.0f} % of "
                          f"{torch_peak:.0f}) |", flush=True)


if __name__ == "__main__":
    sys.exit(main())
