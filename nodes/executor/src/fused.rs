//! Fused CPU kernels with their own backward pass: GELU, layer norm, the masked, scaled
//! softmax of attention, and a bias add over leading dimensions.
//!
//! Why: a training step of the composed candle ops spent most of its time outside the
//! matrix products (perf, VAE batch 16: 10 % in gemm, 18 % in `tanhf`/`expm1f` of GELU and
//! its backward, 22 % in the reduction behind broadcast adds, the rest in elementwise
//! passes and page faults of their fresh buffers). Each kernel here is one pass forward
//! and one pass backward over contiguous f32 rows, in fixed blocks of rows on the current
//! rayon pool. Off the CPU, or for other dtypes, the functions fall back to the composed
//! ops, which compute the same values. `tests/fused.rs` checks every kernel against the
//! composed ops and its gradients against finite differences.

use candle_core::{CpuStorage, CustomOp1, CustomOp2, CustomOp3, DType, Layout, Shape, Tensor, D};
use rayon::prelude::*;

pub(crate) fn rows<'a>(s: &'a CpuStorage, l: &Layout, op: &str) -> candle_core::Result<&'a [f32]> {
    let data = s.as_slice::<f32>()?;
    match l.contiguous_offsets() {
        Some((a, b)) => Ok(&data[a..b]),
        None => candle_core::bail!("{op}: the input must be contiguous"),
    }
}

pub(crate) fn fused_ok(t: &Tensor) -> bool {
    t.device().is_cpu() && t.dtype() == DType::F32
}

/// Rows per parallel task. Fixed, so that sums over rows add in the same order whatever
/// the thread count: a run repeats bit for bit on one or two threads.
const ROWS_PER_TASK: usize = 64;

/// Calls `f(first_row, block)` for blocks of [`ROWS_PER_TASK`] rows of `row` elements of
/// `out`, on the current rayon pool when there is more than one block.
fn for_row_blocks(out: &mut [f32], row: usize, f: impl Fn(usize, &mut [f32]) + Sync) {
    let block = ROWS_PER_TASK * row;
    if block == 0 || out.len() <= block {
        f(0, out);
        return;
    }
    out.par_chunks_mut(block)
        .enumerate()
        .for_each(|(i, chunk)| f(i * ROWS_PER_TASK, chunk));
}

/// As [`for_row_blocks`], where `f` also adds into a partial sum of `width` values per
/// block; returns the partial sums added up in block order.
fn for_row_blocks_summing(
    out: &mut [f32],
    row: usize,
    width: usize,
    f: impl Fn(usize, &mut [f32], &mut [f32]) + Sync,
) -> Vec<f32> {
    let block = ROWS_PER_TASK * row;
    let partials: Vec<Vec<f32>> = if block == 0 || out.len() <= block {
        let mut p = vec![0f32; width];
        f(0, out, &mut p);
        vec![p]
    } else {
        out.par_chunks_mut(block)
            .enumerate()
            .map(|(i, chunk)| {
                let mut p = vec![0f32; width];
                f(i * ROWS_PER_TASK, chunk, &mut p);
                p
            })
            .collect()
    };
    add_in_order(partials, width)
}

/// The element-wise sum of `partials`, added in their order.
fn add_in_order(partials: Vec<Vec<f32>>, width: usize) -> Vec<f32> {
    let mut total = vec![0f32; width];
    for p in partials {
        for (t, v) in total.iter_mut().zip(p) {
            *t += v;
        }
    }
    total
}

/// Elements per task row of the elementwise kernels.
const ELEMENTWISE_ROW: usize = 256;

// ---------------------------------------------------------------------------------------
// tanh and GELU

/// tanh(x) as a rational function (odd degree-13 numerator over even degree-6
/// denominator), clamped where float tanh is ±1; under 5e-7 absolute error, and
/// branch-free, so the compiler vectorises the loops that call it.
#[inline(always)]
pub fn tanh_approx(x: f32) -> f32 {
    const CLAMP: f32 = 7.905_311;
    let x = x.clamp(-CLAMP, CLAMP);
    let x2 = x * x;
    let p = x2 * -2.760_768_5e-16 + 2.000_188e-13;
    let p = x2 * p - 8.604_672e-11;
    let p = x2 * p + 5.122_297e-8;
    let p = x2 * p + 1.485_722_4e-5;
    let p = x2 * p + 6.372_619_3e-4;
    let p = x2 * p + 4.893_524_6e-3;
    let q = x2 * 1.198_258_4e-6 + 1.185_347e-4;
    let q = x2 * q + 2.268_434_6e-3;
    let q = x2 * q + 4.893_525e-3;
    x * p / q
}

const GELU_C: f32 = 0.797_884_6; // sqrt(2/π)
const GELU_A: f32 = 0.044_715;

struct Gelu;

impl CustomOp1 for Gelu {
    fn name(&self) -> &'static str {
        "fused-gelu"
    }

    fn cpu_fwd(&self, s: &CpuStorage, l: &Layout) -> candle_core::Result<(CpuStorage, Shape)> {
        let x = rows(s, l, self.name())?;
        let mut y = vec![0f32; x.len()];
        for_row_blocks(&mut y, ELEMENTWISE_ROW, |first, out| {
            let x = &x[first * ELEMENTWISE_ROW..][..out.len()];
            for (y, &v) in out.iter_mut().zip(x) {
                *y = 0.5 * v * (1.0 + tanh_approx(GELU_C * (v + GELU_A * v * v * v)));
            }
        });
        Ok((CpuStorage::F32(y), l.shape().clone()))
    }

    fn bwd(&self, x: &Tensor, _y: &Tensor, g: &Tensor) -> candle_core::Result<Option<Tensor>> {
        Ok(Some(x.apply_op2_no_bwd(&g.contiguous()?, &GeluGrad)?))
    }
}

/// dx = g · GELU'(x).
struct GeluGrad;

impl CustomOp2 for GeluGrad {
    fn name(&self) -> &'static str {
        "fused-gelu-grad"
    }

    fn cpu_fwd(
        &self,
        sx: &CpuStorage,
        lx: &Layout,
        sg: &CpuStorage,
        lg: &Layout,
    ) -> candle_core::Result<(CpuStorage, Shape)> {
        let x = rows(sx, lx, self.name())?;
        let g = rows(sg, lg, self.name())?;
        let mut dx = vec![0f32; x.len()];
        for_row_blocks(&mut dx, ELEMENTWISE_ROW, |first, out| {
            let at = first * ELEMENTWISE_ROW;
            let (x, g) = (&x[at..][..out.len()], &g[at..][..out.len()]);
            for ((d, &v), &g) in out.iter_mut().zip(x).zip(g) {
                let t = tanh_approx(GELU_C * (v + GELU_A * v * v * v));
                let du = GELU_C * (1.0 + 3.0 * GELU_A * v * v);
                *d = g * (0.5 * (1.0 + t) + 0.5 * v * (1.0 - t * t) * du);
            }
        });
        Ok((CpuStorage::F32(dx), lx.shape().clone()))
    }
}

/// GELU with the tanh approximation (as candle's `gelu` and PyTorch's
/// `gelu(approximate="tanh")`).
pub fn gelu(x: &Tensor) -> candle_core::Result<Tensor> {
    if !fused_ok(x) {
        return x.gelu();
    }
    x.contiguous()?.apply_op1(Gelu)
}

// ---------------------------------------------------------------------------------------
// Layer norm

struct LayerNorm {
    eps: f32,
}

/// Mean and 1/sqrt(var + eps) of one row.
#[inline]
fn moments(row: &[f32], eps: f32) -> (f32, f32) {
    let n = row.len() as f32;
    let mean = row.iter().sum::<f32>() / n;
    let var = row.iter().map(|v| (v - mean) * (v - mean)).sum::<f32>() / n;
    (mean, 1.0 / (var + eps).sqrt())
}

impl CustomOp3 for LayerNorm {
    fn name(&self) -> &'static str {
        "fused-layer-norm"
    }

    fn cpu_fwd(
        &self,
        sx: &CpuStorage,
        lx: &Layout,
        sg: &CpuStorage,
        lg: &Layout,
        sb: &CpuStorage,
        lb: &Layout,
    ) -> candle_core::Result<(CpuStorage, Shape)> {
        let x = rows(sx, lx, self.name())?;
        let gamma = rows(sg, lg, self.name())?;
        let beta = rows(sb, lb, self.name())?;
        let d = gamma.len();
        let mut y = vec![0f32; x.len()];
        for_row_blocks(&mut y, d, |first, out| {
            let x = &x[first * d..][..out.len()];
            for (xr, yr) in x.chunks_exact(d).zip(out.chunks_exact_mut(d)) {
                let (mean, r) = moments(xr, self.eps);
                for i in 0..d {
                    yr[i] = (xr[i] - mean) * r * gamma[i] + beta[i];
                }
            }
        });
        Ok((CpuStorage::F32(y), lx.shape().clone()))
    }

    fn bwd(
        &self,
        x: &Tensor,
        gamma: &Tensor,
        _beta: &Tensor,
        _y: &Tensor,
        g: &Tensor,
    ) -> candle_core::Result<(Option<Tensor>, Option<Tensor>, Option<Tensor>)> {
        let d = gamma.dim(0)?;
        let n = x.elem_count() / d;
        // One pass writes dx (n rows), then dγ and dβ as two more rows.
        let packed =
            x.apply_op3_no_bwd(gamma, &g.contiguous()?, &LayerNormGrad { eps: self.eps })?;
        let dx = packed.narrow(0, 0, n)?.reshape(x.shape())?;
        let dgamma = packed.get(n)?;
        let dbeta = packed.get(n + 1)?;
        Ok((Some(dx), Some(dgamma), Some(dbeta)))
    }
}

struct LayerNormGrad {
    eps: f32,
}

impl CustomOp3 for LayerNormGrad {
    fn name(&self) -> &'static str {
        "fused-layer-norm-grad"
    }

    fn cpu_fwd(
        &self,
        sx: &CpuStorage,
        lx: &Layout,
        sgamma: &CpuStorage,
        lgamma: &Layout,
        sg: &CpuStorage,
        lg: &Layout,
    ) -> candle_core::Result<(CpuStorage, Shape)> {
        let x = rows(sx, lx, self.name())?;
        let gamma = rows(sgamma, lgamma, self.name())?;
        let g = rows(sg, lg, self.name())?;
        let d = gamma.len();
        let n = x.len() / d;
        let mut out = vec![0f32; (n + 2) * d];
        let (dx, params) = out.split_at_mut(n * d);
        // Partial sums per block of rows: dγ in the first d values, dβ in the next d.
        let sums = for_row_blocks_summing(dx, d, 2 * d, |first, dx, sums| {
            let (dgamma, dbeta) = sums.split_at_mut(d);
            let (x, g) = (&x[first * d..][..dx.len()], &g[first * d..][..dx.len()]);
            let mut xhat = vec![0f32; d];
            for ((xr, gr), dxr) in x
                .chunks_exact(d)
                .zip(g.chunks_exact(d))
                .zip(dx.chunks_exact_mut(d))
            {
                let (mean, r) = moments(xr, self.eps);
                let (mut a, mut b) = (0f32, 0f32);
                for i in 0..d {
                    xhat[i] = (xr[i] - mean) * r;
                    let gg = gr[i] * gamma[i];
                    a += gg;
                    b += gg * xhat[i];
                    dgamma[i] += gr[i] * xhat[i];
                    dbeta[i] += gr[i];
                }
                let (a, b) = (a / d as f32, b / d as f32);
                for i in 0..d {
                    dxr[i] = r * (gr[i] * gamma[i] - a - xhat[i] * b);
                }
            }
        });
        params.copy_from_slice(&sums);
        Ok((CpuStorage::F32(out), Shape::from((n + 2, d))))
    }
}

/// Layer norm of `x` (…, D) over its last dimension with scale `gamma` and shift `beta` (D).
pub fn layer_norm(
    x: &Tensor,
    gamma: &Tensor,
    beta: &Tensor,
    eps: f32,
) -> candle_core::Result<Tensor> {
    if !(fused_ok(x) && fused_ok(gamma) && fused_ok(beta)) {
        return candle_nn::ops::layer_norm_slow(x, gamma, beta, eps);
    }
    x.contiguous()?
        .apply_op3(&gamma.contiguous()?, &beta.contiguous()?, LayerNorm { eps })
}

// ---------------------------------------------------------------------------------------
// Attention softmax

/// softmax(scale · scores + mask) over the last dimension; the mask (Tq, Tk) is broadcast
/// over the leading dimensions of the scores (…, Tq, Tk) and gets no gradient.
struct ScaledSoftmax {
    scale: f32,
}

impl ScaledSoftmax {
    fn forward(&self, s: &[f32], tk: usize, mask: Option<&[f32]>) -> Vec<f32> {
        let mut y = vec![0f32; s.len()];
        for_row_blocks(&mut y, tk, |first, out| {
            self.rows(&s[first * tk..][..out.len()], out, first, tk, mask)
        });
        y
    }

    /// Rows `first..` of the weights.
    fn rows(&self, s: &[f32], y: &mut [f32], first: usize, tk: usize, mask: Option<&[f32]>) {
        for (i, (sr, yr)) in s.chunks_exact(tk).zip(y.chunks_exact_mut(tk)).enumerate() {
            // Row r of the scores is query r mod Tq of the mask.
            let r = first + i;
            let mr = mask.map(|m| &m[(r % (m.len() / tk)) * tk..][..tk]);
            let mut max = f32::NEG_INFINITY;
            for k in 0..tk {
                let v = self.scale * sr[k] + mr.map_or(0.0, |m| m[k]);
                yr[k] = v;
                max = max.max(v);
            }
            let mut sum = 0f32;
            for v in yr.iter_mut() {
                // exp of a blocked pair (−1e9) underflows, and glibc's expf takes a slow
                // path for that (8 % of a VAE step); below e^-87 the weight is 0 anyway.
                let d = *v - max;
                *v = if d < -87.0 { 0.0 } else { d.exp() };
                sum += *v;
            }
            let inv = 1.0 / sum;
            for v in yr.iter_mut() {
                *v *= inv;
            }
        }
    }
}

impl CustomOp1 for ScaledSoftmax {
    fn name(&self) -> &'static str {
        "fused-softmax"
    }

    fn cpu_fwd(&self, s: &CpuStorage, l: &Layout) -> candle_core::Result<(CpuStorage, Shape)> {
        let scores = rows(s, l, CustomOp1::name(self))?;
        let tk = l.shape().dims().last().copied().unwrap_or(1).max(1);
        Ok((
            CpuStorage::F32(self.forward(scores, tk, None)),
            l.shape().clone(),
        ))
    }

    fn bwd(&self, _s: &Tensor, y: &Tensor, g: &Tensor) -> candle_core::Result<Option<Tensor>> {
        let grad = SoftmaxGrad { scale: self.scale };
        Ok(Some(y.apply_op2_no_bwd(&g.contiguous()?, &grad)?))
    }
}

impl CustomOp2 for ScaledSoftmax {
    fn name(&self) -> &'static str {
        "fused-masked-softmax"
    }

    fn cpu_fwd(
        &self,
        ss: &CpuStorage,
        ls: &Layout,
        sm: &CpuStorage,
        lm: &Layout,
    ) -> candle_core::Result<(CpuStorage, Shape)> {
        let scores = rows(ss, ls, CustomOp2::name(self))?;
        let mask = rows(sm, lm, CustomOp2::name(self))?;
        let tk = ls.shape().dims().last().copied().unwrap_or(1).max(1);
        Ok((
            CpuStorage::F32(self.forward(scores, tk, Some(mask))),
            ls.shape().clone(),
        ))
    }

    fn bwd(
        &self,
        _s: &Tensor,
        _m: &Tensor,
        y: &Tensor,
        g: &Tensor,
    ) -> candle_core::Result<(Option<Tensor>, Option<Tensor>)> {
        let grad = SoftmaxGrad { scale: self.scale };
        Ok((Some(y.apply_op2_no_bwd(&g.contiguous()?, &grad)?), None))
    }
}

/// ds = scale · y ⊙ (g − Σ_k g·y), row by row.
struct SoftmaxGrad {
    scale: f32,
}

impl CustomOp2 for SoftmaxGrad {
    fn name(&self) -> &'static str {
        "fused-softmax-grad"
    }

    fn cpu_fwd(
        &self,
        sy: &CpuStorage,
        ly: &Layout,
        sg: &CpuStorage,
        lg: &Layout,
    ) -> candle_core::Result<(CpuStorage, Shape)> {
        let y = rows(sy, ly, self.name())?;
        let g = rows(sg, lg, self.name())?;
        let tk = ly.shape().dims().last().copied().unwrap_or(1).max(1);
        let mut ds = vec![0f32; y.len()];
        for_row_blocks(&mut ds, tk, |first, out| {
            let (y, g) = (&y[first * tk..][..out.len()], &g[first * tk..][..out.len()]);
            for ((yr, gr), dr) in y
                .chunks_exact(tk)
                .zip(g.chunks_exact(tk))
                .zip(out.chunks_exact_mut(tk))
            {
                let dot: f32 = yr.iter().zip(gr).map(|(a, b)| a * b).sum();
                for k in 0..tk {
                    dr[k] = self.scale * yr[k] * (gr[k] - dot);
                }
            }
        });
        Ok((CpuStorage::F32(ds), ly.shape().clone()))
    }
}

/// Attention weights `softmax(scale · scores + mask)` over the last dimension of `scores`
/// (…, Tq, Tk); `mask` (Tq, Tk) is additive (0 allowed, a large negative number blocked).
pub fn scaled_softmax(
    scores: &Tensor,
    scale: f64,
    mask: Option<&Tensor>,
) -> candle_core::Result<Tensor> {
    let fused = fused_ok(scores) && mask.is_none_or(fused_ok);
    if !fused {
        let s = (scores * scale)?;
        let s = match mask {
            Some(m) => s.broadcast_add(m)?,
            None => s,
        };
        return candle_nn::ops::softmax(&s, D::Minus1);
    }
    let op = ScaledSoftmax {
        scale: scale as f32,
    };
    let scores = scores.contiguous()?;
    Ok(match mask {
        Some(m) => {
            let (tq, tk) = m.dims2()?;
            let dims = scores.dims();
            if dims.len() < 2 || dims[dims.len() - 2] != tq || dims[dims.len() - 1] != tk {
                candle_core::bail!("attention mask ({tq}, {tk}) does not fit the scores {dims:?}");
            }
            scores.apply_op2(&m.contiguous()?, op)?
        }
        None => scores.apply_op1(op)?,
    })
}

// ---------------------------------------------------------------------------------------
// Broadcast add over leading dimensions

/// x + b, with b's elements repeated over x's leading dimensions (b's shape is a suffix of
/// x's, or its flattening, e.g. a bias (out) under (…, out)). Its backward sums the
/// gradient over the leading dimensions row by row: candle's generic reduction over
/// leading dimensions, which a broadcast add backpropagates through, was 22 % of a VAE
/// step (a division per element).
struct AddTrailing;

impl CustomOp2 for AddTrailing {
    fn name(&self) -> &'static str {
        "fused-add-trailing"
    }

    fn cpu_fwd(
        &self,
        sx: &CpuStorage,
        lx: &Layout,
        sb: &CpuStorage,
        lb: &Layout,
    ) -> candle_core::Result<(CpuStorage, Shape)> {
        let x = rows(sx, lx, self.name())?;
        let b = rows(sb, lb, self.name())?;
        let mut y = x.to_vec();
        for_row_blocks(&mut y, b.len(), |_, out| {
            for row in out.chunks_exact_mut(b.len()) {
                for (v, bias) in row.iter_mut().zip(b) {
                    *v += bias;
                }
            }
        });
        Ok((CpuStorage::F32(y), lx.shape().clone()))
    }

    fn bwd(
        &self,
        _x: &Tensor,
        b: &Tensor,
        _y: &Tensor,
        g: &Tensor,
    ) -> candle_core::Result<(Option<Tensor>, Option<Tensor>)> {
        let db = g
            .contiguous()?
            .apply_op1_no_bwd(&SumLeading { n: b.elem_count() })?
            .reshape(b.shape())?;
        Ok((Some(g.clone()), Some(db)))
    }
}

/// Sums consecutive rows of `n` elements into one row.
struct SumLeading {
    n: usize,
}

impl CustomOp1 for SumLeading {
    fn name(&self) -> &'static str {
        "fused-sum-leading"
    }

    fn cpu_fwd(&self, s: &CpuStorage, l: &Layout) -> candle_core::Result<(CpuStorage, Shape)> {
        let g = rows(s, l, self.name())?;
        let n = self.n;
        let partial = |block: &[f32]| {
            let mut out = vec![0f32; n];
            for row in block.chunks_exact(n) {
                for (o, v) in out.iter_mut().zip(row) {
                    *o += v;
                }
            }
            out
        };
        // Fixed blocks, added in order, as in for_row_blocks_summing.
        let block = ROWS_PER_TASK * n;
        let partials: Vec<Vec<f32>> = if n == 0 || g.len() <= block {
            vec![partial(g)]
        } else {
            g.par_chunks(block).map(partial).collect()
        };
        Ok((CpuStorage::F32(add_in_order(partials, n)), Shape::from(n)))
    }
}

/// `x + b` where `b` repeats over the leading dimensions of `x`: b's dims are the trailing
/// dims of x (a leading 1 is allowed, as in a (1, T, H) position table).
pub fn add_trailing(x: &Tensor, b: &Tensor) -> candle_core::Result<Tensor> {
    let (xd, bd) = (x.dims(), b.dims());
    let bd = if bd.len() > 1 && bd[0] == 1 {
        &bd[1..]
    } else {
        bd
    };
    if bd.len() > xd.len() || xd[xd.len() - bd.len()..] != *bd {
        candle_core::bail!("broadcast add: {:?} does not repeat over {xd:?}", b.dims());
    }
    if !(fused_ok(x) && fused_ok(b)) {
        return x.broadcast_add(b);
    }
    x.contiguous()?.apply_op2(&b.contiguous()?, AddTrailing)
}
