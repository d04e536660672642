//! The text–motion evaluator: a motion encoder and a text encoder trained contrastively on
//! the project's corpus, in the manner of the standard HumanML3D evaluator (Guo et al. 2022)
//! whose embeddings Table 3's metrics are computed on ([`crate::motion_quality`]).
//!
//! * Motion encoder: normalised 263-d feature rows (a whole clip, zero-padded to
//!   [`EvaluatorConfig::max_frames`] with a mask) → per-frame linear + GELU → two temporal
//!   convolutions (kernel 5) + GELU → masked mean over time → MLP → unit-norm embedding.
//! * Text encoder: the caption's MiniLM sentence embedding (the executor's caption encoder)
//!   → MLP → unit-norm embedding.
//! * Loss: symmetric InfoNCE over the batch (each caption against every motion of the batch
//!   and back) at temperature [`EvaluatorConfig::temperature`].
//!
//! Log-softmax is written out from elementary ops, which all have gradients (candle's fused
//! softmax has none).

use std::collections::HashMap;
use std::path::Path;

use bibo_executor::checkpoint::assign;
use bibo_executor::dataset::MotionCorpus;
use bibo_executor::text::TextEncoder;
use bibo_executor::train::sorted_vars;
use bibo_motion::FEATURE_DIM;
use candle_core::{DType, Device, Module, Tensor, Var, D};
use candle_nn::{conv1d, linear, Conv1d, Conv1dConfig, Linear, Optimizer, VarBuilder, VarMap};
use serde::{Deserialize, Serialize};

/// Sizes and training settings of the evaluator.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EvaluatorConfig {
    /// Longest clip, frames; longer motion is cut, shorter zero-padded and masked.
    pub max_frames: usize,
    /// Channels of the per-frame layer and the convolutions.
    pub hidden: usize,
    /// Embedding width.
    pub embed: usize,
    /// InfoNCE temperature.
    pub temperature: f64,
    /// AdamW learning rate.
    pub learning_rate: f64,
    /// Clips per batch.
    pub batch: usize,
    /// Training steps.
    pub steps: usize,
    /// Seed of the batches.
    pub seed: u64,
}

impl Default for EvaluatorConfig {
    fn default() -> Self {
        Self {
            max_frames: 208,
            hidden: 64,
            embed: 128,
            temperature: 0.1,
            learning_rate: 1e-3,
            batch: 32,
            steps: 1500,
            seed: 5,
        }
    }
}

const CONV_KERNEL: usize = 5;

/// Feature rows → embedding.
struct MotionEncoder {
    input: Linear,
    conv1: Conv1d,
    conv2: Conv1d,
    head1: Linear,
    head2: Linear,
}

impl MotionEncoder {
    fn new(c: &EvaluatorConfig, vb: VarBuilder) -> candle_core::Result<Self> {
        let conv = Conv1dConfig {
            padding: CONV_KERNEL / 2,
            ..Default::default()
        };
        Ok(Self {
            input: linear(FEATURE_DIM, c.hidden, vb.pp("input"))?,
            conv1: conv1d(c.hidden, c.hidden, CONV_KERNEL, conv, vb.pp("conv1"))?,
            conv2: conv1d(c.hidden, c.hidden, CONV_KERNEL, conv, vb.pp("conv2"))?,
            head1: linear(c.hidden, 2 * c.embed, vb.pp("head1"))?,
            head2: linear(2 * c.embed, c.embed, vb.pp("head2"))?,
        })
    }

    /// `x` (B, T, 263) normalised rows, `mask` (B, T) 1 on real frames.
    fn forward(&self, x: &Tensor, mask: &Tensor) -> candle_core::Result<Tensor> {
        let h = self
            .input
            .forward(x)?
            .gelu()?
            .transpose(1, 2)?
            .contiguous()?;
        let h = self.conv1.forward(&h)?.gelu()?;
        let h = self.conv2.forward(&h)?.gelu()?; // (B, H, T)
        let m = mask.unsqueeze(1)?; // (B, 1, T)
        let pooled = h.broadcast_mul(&m)?.sum(2)?.broadcast_div(&m.sum(2)?)?;
        unit(&self.head2.forward(&self.head1.forward(&pooled)?.gelu()?)?)
    }
}

/// Caption embedding → embedding.
struct TextHead {
    layer1: Linear,
    layer2: Linear,
}

impl TextHead {
    fn new(text_dim: usize, c: &EvaluatorConfig, vb: VarBuilder) -> candle_core::Result<Self> {
        Ok(Self {
            layer1: linear(text_dim, 2 * c.embed, vb.pp("layer1"))?,
            layer2: linear(2 * c.embed, c.embed, vb.pp("layer2"))?,
        })
    }

    fn forward(&self, t: &Tensor) -> candle_core::Result<Tensor> {
        unit(&self.layer2.forward(&self.layer1.forward(t)?.gelu()?)?)
    }
}

fn unit(x: &Tensor) -> candle_core::Result<Tensor> {
    x.broadcast_div(&(x.sqr()?.sum_keepdim(D::Minus1)? + 1e-8)?.sqrt()?)
}

/// Row-wise log-softmax from elementary ops (all with gradients).
fn log_softmax(x: &Tensor) -> candle_core::Result<Tensor> {
    let shifted = x.broadcast_sub(&x.max_keepdim(D::Minus1)?.detach())?;
    shifted.broadcast_sub(&shifted.exp()?.sum_keepdim(D::Minus1)?.log()?)
}

/// The evaluator: both encoders, the corpus normalisation and the config.
pub struct TextMotionEvaluator {
    /// Sizes and training settings.
    pub config: EvaluatorConfig,
    motion: MotionEncoder,
    text: TextHead,
    mean: Vec<f32>,
    std: Vec<f32>,
    text_dim: usize,
    vars: VarMap,
    device: Device,
}

impl TextMotionEvaluator {
    /// A freshly initialised evaluator for a corpus with these normalisation statistics.
    pub fn new(
        config: EvaluatorConfig,
        mean: Vec<f32>,
        std: Vec<f32>,
        text_dim: usize,
        device: &Device,
    ) -> anyhow::Result<Self> {
        anyhow::ensure!(
            mean.len() == FEATURE_DIM && std.len() == FEATURE_DIM,
            "normalisation statistics of {} and {} values, expected {FEATURE_DIM}",
            mean.len(),
            std.len()
        );
        let vars = VarMap::new();
        let vb = VarBuilder::from_varmap(&vars, DType::F32, device);
        Ok(Self {
            motion: MotionEncoder::new(&config, vb.pp("motion"))?,
            text: TextHead::new(text_dim, &config, vb.pp("text"))?,
            config,
            mean,
            std,
            text_dim,
            vars,
            device: device.clone(),
        })
    }

    /// Loads an evaluator saved by [`TextMotionEvaluator::save`]; errors name the file.
    pub fn load(path: &Path, device: &Device) -> anyhow::Result<Self> {
        let fail = |m: String| anyhow::anyhow!("evaluator checkpoint {}: {m}", path.display());
        let bytes = std::fs::read(path).map_err(|e| fail(e.to_string()))?;
        let (_, header) = safetensors::SafeTensors::read_metadata(&bytes)
            .map_err(|e| fail(format!("not a safetensors file: {e}")))?;
        let meta = header.metadata().clone().unwrap_or_default();
        let config: EvaluatorConfig = serde_json::from_str(
            meta.get("config")
                .ok_or_else(|| fail("metadata config is missing".into()))?,
        )
        .map_err(|e| fail(format!("metadata config: {e}")))?;
        let text_dim: usize = meta
            .get("text_dim")
            .and_then(|s| s.parse().ok())
            .ok_or_else(|| fail("metadata text_dim is missing".into()))?;
        let mut tensors = candle_core::safetensors::load_buffer(&bytes, device)
            .map_err(|e| fail(e.to_string()))?;
        let mut stat = |name: &str| -> anyhow::Result<Vec<f32>> {
            tensors
                .remove(name)
                .ok_or_else(|| fail(format!("tensor {name} is missing")))?
                .to_vec1::<f32>()
                .map_err(|e| fail(format!("{name}: {e}")))
        };
        let (mean, std) = (stat("norm.mean")?, stat("norm.std")?);
        let evaluator =
            Self::new(config, mean, std, text_dim, device).map_err(|e| fail(e.to_string()))?;
        assign(&evaluator.vars, "", &tensors).map_err(fail)?;
        Ok(evaluator)
    }

    /// Saves weights, normalisation and config as one safetensors file.
    pub fn save(&self, path: &Path) -> anyhow::Result<()> {
        let mut tensors: Vec<(String, Tensor)> = self
            .parameters()
            .into_iter()
            .map(|(k, v)| (k, v.as_tensor().clone()))
            .collect();
        tensors.push((
            "norm.mean".into(),
            Tensor::new(self.mean.as_slice(), &self.device)?,
        ));
        tensors.push((
            "norm.std".into(),
            Tensor::new(self.std.as_slice(), &self.device)?,
        ));
        let meta = HashMap::from([
            ("config".to_string(), serde_json::to_string(&self.config)?),
            ("text_dim".to_string(), self.text_dim.to_string()),
        ]);
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir)?;
        }
        safetensors::tensor::serialize_to_file(tensors, Some(meta), path)
            .map_err(|e| anyhow::anyhow!("writing {}: {e}", path.display()))
    }

    /// The trainable parameters, by name.
    pub fn parameters(&self) -> Vec<(String, Var)> {
        sorted_vars(&self.vars)
    }

    /// A padded, normalised batch of raw feature clips (each rows × 263, row-major).
    fn motion_batch(&self, clips: &[&[f32]]) -> anyhow::Result<(Tensor, Tensor)> {
        let t = self.config.max_frames;
        let mut data = vec![0f32; clips.len() * t * FEATURE_DIM];
        let mut mask = vec![0f32; clips.len() * t];
        for (b, clip) in clips.iter().enumerate() {
            anyhow::ensure!(
                clip.len() % FEATURE_DIM == 0 && !clip.is_empty(),
                "motion {b}: {} values is not whole rows of {FEATURE_DIM}",
                clip.len()
            );
            for (r, row) in clip.chunks_exact(FEATURE_DIM).take(t).enumerate() {
                anyhow::ensure!(
                    row.iter().all(|v| v.is_finite()),
                    "motion {b}: row {r} is not finite"
                );
                let out = &mut data[(b * t + r) * FEATURE_DIM..(b * t + r + 1) * FEATURE_DIM];
                for (k, v) in row.iter().enumerate() {
                    out[k] = (v - self.mean[k]) / self.std[k].max(1e-6);
                }
                mask[b * t + r] = 1.0;
            }
        }
        Ok((
            Tensor::from_vec(data, (clips.len(), t, FEATURE_DIM), &self.device)?,
            Tensor::from_vec(mask, (clips.len(), t), &self.device)?,
        ))
    }

    fn motion_tensor(&self, clips: &[&[f32]]) -> anyhow::Result<Tensor> {
        let (x, mask) = self.motion_batch(clips)?;
        Ok(self.motion.forward(&x, &mask)?)
    }

    /// Unit-norm embeddings of raw (un-normalised) feature clips.
    pub fn embed_motions(&self, clips: &[&[f32]]) -> anyhow::Result<Vec<Vec<f32>>> {
        let mut out = Vec::with_capacity(clips.len());
        for batch in clips.chunks(64) {
            out.extend(self.motion_tensor(batch)?.detach().to_vec2::<f32>()?);
        }
        Ok(out)
    }

    /// Unit-norm embeddings of MiniLM caption embeddings (each `text_dim` long).
    pub fn embed_texts(&self, captions: &[Vec<f32>]) -> anyhow::Result<Vec<Vec<f32>>> {
        let mut out = Vec::with_capacity(captions.len());
        for batch in captions.chunks(64) {
            out.extend(self.text_tensor(batch)?.detach().to_vec2::<f32>()?);
        }
        Ok(out)
    }

    fn text_tensor(&self, captions: &[Vec<f32>]) -> anyhow::Result<Tensor> {
        let flat: Vec<f32> = captions.iter().flatten().copied().collect();
        anyhow::ensure!(
            flat.len() == captions.len() * self.text_dim,
            "caption embeddings must be {} values each",
            self.text_dim
        );
        let t = Tensor::from_vec(flat, (captions.len(), self.text_dim), &self.device)?;
        Ok(self.text.forward(&t)?)
    }

    /// The symmetric InfoNCE loss of matching pairs (caption i describes motion i).
    pub fn loss(&self, clips: &[&[f32]], captions: &[Vec<f32>]) -> anyhow::Result<Tensor> {
        let m = self.motion_tensor(clips)?;
        let t = self.text_tensor(captions)?;
        let logits = (t.matmul(&m.t()?)? / self.config.temperature)?;
        let n = clips.len();
        let eye = Tensor::eye(n, DType::F32, &self.device)?;
        let text_to_motion = (log_softmax(&logits)? * &eye)?.sum_all()?;
        let motion_to_text = (log_softmax(&logits.t()?)? * &eye)?.sum_all()?;
        Ok(((text_to_motion + motion_to_text)? / (-2.0 * n as f64))?)
    }
}

/// What [`train`] reports.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TrainReport {
    /// Steps run.
    pub steps: usize,
    /// Mean loss of the last up-to-100 steps.
    pub final_loss: f32,
    /// Held-out R-precision top-1/2/3 of real motion with its captions, after training
    /// (`None` with fewer than 32 held-out clips).
    pub validation_r_precision: Option<[f64; 3]>,
    /// Wall time, seconds.
    pub wall_seconds: f64,
}

/// One caption embedding per clip (its first caption; the empty caption for none).
pub fn first_captions(corpus: &MotionCorpus, text: &TextEncoder) -> anyhow::Result<Vec<Vec<f32>>> {
    corpus
        .clips
        .iter()
        .map(|c| {
            let caption = c.captions.first().map(String::as_str).unwrap_or("");
            text.embed(caption).map_err(anyhow::Error::from)
        })
        .collect()
}

/// Trains `evaluator` on `train` (each step a seeded batch of clips with one of their
/// captions), then measures R-precision of real motion on `validation`. `progress` gets
/// (step, loss) every step; returning false stops early.
pub fn train(
    evaluator: &TextMotionEvaluator,
    train: &MotionCorpus,
    validation: &MotionCorpus,
    text: &TextEncoder,
    mut progress: impl FnMut(usize, f32) -> bool,
) -> anyhow::Result<TrainReport> {
    let started = std::time::Instant::now();
    let c = &evaluator.config;
    let captions: Vec<Vec<Vec<f32>>> = train
        .clips
        .iter()
        .map(|clip| {
            clip.captions
                .iter()
                .map(|s| text.embed(s).map_err(anyhow::Error::from))
                .collect::<anyhow::Result<Vec<_>>>()
        })
        .collect::<anyhow::Result<_>>()?;
    let usable: Vec<usize> = (0..train.clips.len())
        .filter(|&i| !captions[i].is_empty())
        .collect();
    anyhow::ensure!(
        usable.len() >= c.batch,
        "{} captioned training clips, a batch needs {}",
        usable.len(),
        c.batch
    );
    let params = candle_nn::ParamsAdamW {
        lr: c.learning_rate,
        weight_decay: 0.0,
        ..Default::default()
    };
    let vars: Vec<Var> = evaluator.parameters().into_iter().map(|(_, v)| v).collect();
    let mut optimiser = candle_nn::AdamW::new(vars, params)?;
    let mut rng = bibo_executor::rng::SeededRng::new(c.seed);
    let mut recent = Vec::new();
    let mut steps = 0;
    for step in 0..c.steps {
        // Distinct clips per batch, so no clip is its own negative.
        let mut picked: Vec<usize> = Vec::with_capacity(c.batch);
        while picked.len() < c.batch {
            let i = usable[rng.below(usable.len())];
            if !picked.contains(&i) {
                picked.push(i);
            }
        }
        let clips: Vec<&[f32]> = picked
            .iter()
            .map(|&i| train.clips[i].features.as_slice())
            .collect();
        let texts: Vec<Vec<f32>> = picked
            .iter()
            .map(|&i| captions[i][rng.below(captions[i].len())].clone())
            .collect();
        let loss = evaluator.loss(&clips, &texts)?;
        optimiser.backward_step(&loss)?;
        let value = loss.to_scalar::<f32>()?;
        anyhow::ensure!(
            value.is_finite(),
            "evaluator loss became {value} at step {step}"
        );
        recent.push(value);
        if recent.len() > 100 {
            recent.remove(0);
        }
        steps = step + 1;
        if !progress(steps, value) {
            break;
        }
    }
    let val_motions: Vec<&[f32]> = validation
        .clips
        .iter()
        .map(|c| c.features.as_slice())
        .collect();
    let motions = evaluator.embed_motions(&val_motions)?;
    let texts = evaluator.embed_texts(&first_captions(validation, text)?)?;
    Ok(TrainReport {
        steps,
        final_loss: recent.iter().sum::<f32>() / recent.len().max(1) as f32,
        validation_r_precision: crate::motion_quality::r_precision(&texts, &motions),
        wall_seconds: started.elapsed().as_secs_f64(),
    })
}
