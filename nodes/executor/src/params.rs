//! Parameter creation with a seeded initialiser, so that a model built twice from the same
//! seed has identical weights (candle's own initialisers draw from an unseeded generator).

use std::sync::Mutex;

use candle_core::{DType, Device, Shape, Tensor, Var};
use candle_nn::init::{FanInOut, NormalOrUniform};
use candle_nn::var_builder::SimpleBackend;
use candle_nn::{Init, VarBuilder, VarMap};

use crate::rng::SeededRng;

/// A `VarBuilder` backend that creates trainable variables in a [`VarMap`], drawing initial
/// values from a [`SeededRng`].
pub struct SeededVars {
    map: VarMap,
    rng: Mutex<SeededRng>,
}

impl SeededVars {
    /// Wraps `map`; new variables are initialised from `seed`.
    pub fn new(map: VarMap, seed: u64) -> Self {
        Self {
            map,
            rng: Mutex::new(SeededRng::new(seed)),
        }
    }

    /// A `VarBuilder` over this backend.
    pub fn builder(self, device: &Device) -> VarBuilder<'static> {
        VarBuilder::from_backend(Box::new(self), DType::F32, device.clone())
    }

    fn sample(&self, shape: &Shape, init: Init, device: &Device) -> candle_core::Result<Tensor> {
        let mut rng = self.rng.lock().expect("rng mutex poisoned");
        let n = shape.elem_count();
        let data: Vec<f32> = match init {
            Init::Const(c) => vec![c as f32; n],
            Init::Randn { mean, stdev } => (0..n)
                .map(|_| (mean + stdev * rng.normal()) as f32)
                .collect(),
            Init::Uniform { lo, up } => (0..n)
                .map(|_| (lo + (up - lo) * rng.uniform()) as f32)
                .collect(),
            Init::Kaiming {
                dist,
                fan,
                non_linearity,
            } => {
                let dims = shape.dims();
                let receptive: usize = dims.iter().skip(2).product();
                let fan_n = match (fan, dims.len()) {
                    (_, 0) => 1,
                    (_, 1) => dims[0],
                    (FanInOut::FanIn, _) => dims[1] * receptive,
                    (FanInOut::FanOut, _) => dims[0] * receptive,
                };
                let std = non_linearity.gain() / (fan_n.max(1) as f64).sqrt();
                match dist {
                    NormalOrUniform::Normal => {
                        (0..n).map(|_| (std * rng.normal()) as f32).collect()
                    }
                    NormalOrUniform::Uniform => {
                        let bound = 3f64.sqrt() * std;
                        (0..n)
                            .map(|_| (bound * (2.0 * rng.uniform() - 1.0)) as f32)
                            .collect()
                    }
                }
            }
        };
        Tensor::from_vec(data, shape.clone(), device)
    }
}

impl SimpleBackend for SeededVars {
    fn get(
        &self,
        s: Shape,
        name: &str,
        h: Init,
        dtype: DType,
        dev: &Device,
    ) -> candle_core::Result<Tensor> {
        let mut vars = self.map.data().lock().expect("var map mutex poisoned");
        if let Some(var) = vars.get(name) {
            if var.shape() != &s {
                candle_core::bail!(
                    "parameter {name} has shape {:?}, expected {s:?}",
                    var.shape()
                );
            }
            return Ok(var.as_tensor().clone());
        }
        let value = self.sample(&s, h, dev)?.to_dtype(dtype)?;
        let var = Var::from_tensor(&value)?;
        let tensor = var.as_tensor().clone();
        vars.insert(name.to_string(), var);
        Ok(tensor)
    }

    fn get_unchecked(
        &self,
        name: &str,
        _dtype: DType,
        _dev: &Device,
    ) -> candle_core::Result<Tensor> {
        let vars = self.map.data().lock().expect("var map mutex poisoned");
        match vars.get(name) {
            Some(var) => Ok(var.as_tensor().clone()),
            None => candle_core::bail!("parameter {name} does not exist"),
        }
    }

    fn contains_tensor(&self, name: &str) -> bool {
        self.map
            .data()
            .lock()
            .expect("var map mutex poisoned")
            .contains_key(name)
    }
}
