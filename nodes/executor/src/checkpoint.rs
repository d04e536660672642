//! Checkpoints: one safetensors file with the VAE (`vae.*`) and denoiser (`denoiser.*`)
//! weights, the normalisation statistics (`norm.mean`, `norm.std`) and the configuration
//! as JSON metadata, so a checkpoint alone rebuilds the model.

use std::collections::HashMap;
use std::path::Path;

use candle_core::{DType, Device, Tensor};
use candle_nn::VarMap;

use crate::config::ExecutorConfig;
use crate::model::ExecutorModel;
use crate::{ExecutorError, Result};

/// Metadata key holding the configuration JSON.
pub const CONFIG_KEY: &str = "bibo_executor_config";
/// Metadata key holding the format tag.
pub const FORMAT_KEY: &str = "format";
/// The format tag of this checkpoint layout.
pub const FORMAT: &str = "bibo_executor/1";

const VAE_PREFIX: &str = "vae.";
const DENOISER_PREFIX: &str = "denoiser.";
const MEAN_KEY: &str = "norm.mean";
const STD_KEY: &str = "norm.std";

impl ExecutorModel {
    /// Writes the checkpoint to `path`.
    pub fn save(&self, path: impl AsRef<Path>) -> Result<()> {
        let path = path.as_ref();
        let fail = |message: String| ExecutorError::Checkpoint {
            path: path.to_path_buf(),
            message,
        };
        let mut tensors: Vec<(String, Tensor)> = Vec::new();
        for (prefix, vars) in [
            (VAE_PREFIX, &self.vae_vars),
            (DENOISER_PREFIX, &self.denoiser_vars),
        ] {
            let data = vars.data().lock().expect("var map mutex poisoned");
            tensors.extend(
                data.iter()
                    .map(|(k, v)| (format!("{prefix}{k}"), v.as_tensor().clone())),
            );
        }
        let (mean, std) = self.normalisation();
        tensors.push((MEAN_KEY.into(), mean.flatten_all()?));
        tensors.push((STD_KEY.into(), std.flatten_all()?));
        let config = serde_json::to_string(&self.config)
            .map_err(|e| fail(format!("serialising the config: {e}")))?;
        let metadata = HashMap::from([
            (CONFIG_KEY.to_string(), config),
            (FORMAT_KEY.to_string(), FORMAT.to_string()),
        ]);
        safetensors::tensor::serialize_to_file(tensors, Some(metadata), path)
            .map_err(|e| fail(e.to_string()))
    }

    /// Loads a checkpoint written by [`ExecutorModel::save`], rebuilding the model from the
    /// configuration stored in it.
    pub fn load(path: impl AsRef<Path>, device: &Device) -> Result<Self> {
        let path = path.as_ref();
        let fail = |message: String| ExecutorError::Checkpoint {
            path: path.to_path_buf(),
            message,
        };
        let bytes = std::fs::read(path).map_err(|source| ExecutorError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let (_, header) = safetensors::SafeTensors::read_metadata(&bytes)
            .map_err(|e| fail(format!("not a safetensors file: {e}")))?;
        let metadata = header.metadata().clone().unwrap_or_default();
        match metadata.get(FORMAT_KEY) {
            Some(f) if f == FORMAT => {}
            other => {
                return Err(fail(format!(
                    "metadata {FORMAT_KEY} is {other:?}, expected {FORMAT:?}"
                )))
            }
        }
        let config_json = metadata
            .get(CONFIG_KEY)
            .ok_or_else(|| fail(format!("metadata {CONFIG_KEY} is missing")))?;
        let config: ExecutorConfig = serde_json::from_str(config_json)
            .map_err(|e| fail(format!("metadata {CONFIG_KEY}: {e}")))?;
        config.validate(&format!("checkpoint {}", path.display()))?;
        let tensors = candle_core::safetensors::load_buffer(&bytes, device)
            .map_err(|e| fail(e.to_string()))?;
        let mut model = ExecutorModel::new(config, device)?;
        for (prefix, vars) in [
            (VAE_PREFIX, &model.vae_vars),
            (DENOISER_PREFIX, &model.denoiser_vars),
        ] {
            assign(vars, prefix, &tensors).map_err(fail)?;
        }
        let stat = |key: &str| -> Result<Vec<f32>> {
            let t = tensors
                .get(key)
                .ok_or_else(|| fail(format!("tensor {key} is missing")))?;
            Ok(t.to_dtype(DType::F32)?.flatten_all()?.to_vec1::<f32>()?)
        };
        let (mean, std) = (stat(MEAN_KEY)?, stat(STD_KEY)?);
        model
            .set_normalisation(&mean, &std)
            .map_err(|e| fail(e.to_string()))?;
        Ok(model)
    }
}

/// Sets every variable of `vars` from `tensors[prefix + name]`; names a missing or
/// mis-shaped tensor. (Also loads the evaluator's weights, `crates/eval`.)
pub fn assign(
    vars: &VarMap,
    prefix: &str,
    tensors: &HashMap<String, Tensor>,
) -> std::result::Result<(), String> {
    let data = vars.data().lock().expect("var map mutex poisoned");
    for (name, var) in data.iter() {
        let key = format!("{prefix}{name}");
        let value = tensors
            .get(&key)
            .ok_or_else(|| format!("tensor {key} is missing"))?;
        if value.shape() != var.shape() {
            return Err(format!(
                "tensor {key} has shape {:?}, the config needs {:?}",
                value.dims(),
                var.dims()
            ));
        }
        let value = value
            .to_dtype(DType::F32)
            .map_err(|e| format!("tensor {key}: {e}"))?;
        var.set(&value).map_err(|e| format!("tensor {key}: {e}"))?;
    }
    Ok(())
}
