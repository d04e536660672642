//! The control token: optional location, facing, speed and key-joint targets, each encoded
//! by its own MLP, masked, and summed into one token of the denoiser's width.

use bibo_core::skeleton::KEY_JOINTS;
use candle_core::{Device, Module, Tensor};
use candle_nn::VarBuilder;

use crate::layers::{linear, Linear};
use crate::{ExecutorError, Result};

/// Number of key joints with a target slot (pelvis, head, wrists, feet).
pub const KEY_JOINT_COUNT: usize = KEY_JOINTS.len();

/// Width of each control signal, in the order of the packed value vector.
const SIGNAL_WIDTHS: [usize; 3 + KEY_JOINT_COUNT] = [2, 2, 1, 3, 3, 3, 3, 3, 3];

/// Total width of the packed control values.
pub const CONTROL_VALUES: usize = 2 + 2 + 1 + 3 * KEY_JOINT_COUNT;

/// Number of control signals (one mask each).
pub const CONTROL_SIGNALS: usize = SIGNAL_WIDTHS.len();

/// Control parameters of one command, all relative to the agent's current root: metres in
/// the root's heading frame (Z up, +X forward), radians, metres per second.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ControlInput {
    /// Target root location (x, y).
    pub location: Option<[f32; 2]>,
    /// Target facing angle relative to the current facing.
    pub facing: Option<f32>,
    /// Target root speed.
    pub speed: Option<f32>,
    /// Targets of the key joints in `bibo_core::skeleton::KEY_JOINTS` order.
    pub key_joints: [Option<[f32; 3]>; KEY_JOINT_COUNT],
}

impl ControlInput {
    /// Packs the signals into values (CONTROL_VALUES) and masks (CONTROL_SIGNALS); errors
    /// on a non-finite value, naming `field` (e.g. `control[2]`).
    pub fn pack(&self, field: &str) -> Result<(Vec<f32>, Vec<f32>)> {
        let mut values = Vec::with_capacity(CONTROL_VALUES);
        let mut masks = Vec::with_capacity(CONTROL_SIGNALS);
        let facing = self.facing.map(|a| [a.sin(), a.cos()]);
        let mut push = |name: String, value: Option<&[f32]>, width: usize| -> Result<()> {
            match value {
                Some(v) => {
                    if let Some(bad) = v.iter().find(|x| !x.is_finite()) {
                        return Err(ExecutorError::input(
                            format!("{field}.{name}"),
                            format!("non-finite value {bad}"),
                        ));
                    }
                    values.extend_from_slice(v);
                    masks.push(1.0);
                }
                None => {
                    values.extend(std::iter::repeat_n(0.0, width));
                    masks.push(0.0);
                }
            }
            Ok(())
        };
        push("location".into(), self.location.as_ref().map(|v| &v[..]), 2)?;
        push("facing".into(), facing.as_ref().map(|v| &v[..]), 2)?;
        push(
            "speed".into(),
            self.speed.as_ref().map(std::slice::from_ref),
            1,
        )?;
        for (joint, target) in KEY_JOINTS.iter().zip(&self.key_joints) {
            push(
                format!("key_joints.{joint:?}"),
                target.as_ref().map(|v| &v[..]),
                3,
            )?;
        }
        Ok((values, masks))
    }
}

/// Packs a batch of controls into tensors: values (B, CONTROL_VALUES), masks (B, CONTROL_SIGNALS).
pub fn pack_batch(controls: &[ControlInput], device: &Device) -> Result<(Tensor, Tensor)> {
    let mut values = Vec::with_capacity(controls.len() * CONTROL_VALUES);
    let mut masks = Vec::with_capacity(controls.len() * CONTROL_SIGNALS);
    for (i, c) in controls.iter().enumerate() {
        let (v, m) = c.pack(&format!("control[{i}]"))?;
        values.extend(v);
        masks.extend(m);
    }
    let b = controls.len();
    Ok((
        Tensor::from_vec(values, (b, CONTROL_VALUES), device)?,
        Tensor::from_vec(masks, (b, CONTROL_SIGNALS), device)?,
    ))
}

/// One MLP per control signal; the token is a learned bias plus the masked sum.
#[derive(Debug, Clone)]
pub struct ControlEncoder {
    mlps: Vec<(Linear, Linear)>,
    bias: Tensor,
}

impl ControlEncoder {
    /// Creates the MLPs producing width `hidden`.
    pub fn new(hidden: usize, vb: VarBuilder) -> Result<Self> {
        let mlps = SIGNAL_WIDTHS
            .iter()
            .enumerate()
            .map(|(i, &w)| {
                Ok((
                    linear(w, hidden, vb.pp(format!("signal{i}.0")))?,
                    linear(hidden, hidden, vb.pp(format!("signal{i}.1")))?,
                ))
            })
            .collect::<Result<Vec<_>>>()?;
        Ok(Self {
            mlps,
            bias: vb.get_with_hints(hidden, "bias", candle_nn::Init::Const(0.0))?,
        })
    }

    /// Encodes packed values (B, CONTROL_VALUES) and masks (B, CONTROL_SIGNALS) into (B, H).
    pub fn forward(&self, values: &Tensor, masks: &Tensor) -> Result<Tensor> {
        let mut token = self
            .bias
            .unsqueeze(0)?
            .broadcast_as((values.dim(0)?, self.bias.dim(0)?))?;
        let mut offset = 0;
        for (i, ((l1, l2), &w)) in self.mlps.iter().zip(&SIGNAL_WIDTHS).enumerate() {
            let v = values.narrow(1, offset, w)?;
            let encoded = l2.forward(&l1.forward(&v)?.silu()?)?;
            token = (token + encoded.broadcast_mul(&masks.narrow(1, i, 1)?)?)?;
            offset += w;
        }
        Ok(token)
    }
}
