//! The core of multi-head attention, `softmax(scale · Q Kᵀ + mask) V` for every head at
//! once, as one CPU kernel with its own backward pass.
//!
//! Why: composed of candle ops, the core is a head split (three transposed copies), a
//! batched product for the scores, the softmax, a batched product with V and a merge copy,
//! and backprop allocates and accumulates a gradient for each of them. At the executor's
//! sizes (tokens 15–60, head width 16–32) those products are too small for gemm to pay off,
//! and only gemm used the second core. Here each batch row is one task: its heads are read
//! in place from the (B, T, H) projections, its weights live in one scratch matrix, and
//! the backward recomputes them instead of keeping them (flash-attention style).
//! Each head's products are gemm calls on strided views of the projections (no copies),
//! on the calling thread.
//!
//! Sums run in a fixed order per batch row, so results repeat bit for bit whatever the
//! thread count. `tests/fused.rs` checks values and gradients against the composed ops and
//! the gradients against finite differences.

use std::sync::Arc;

use candle_core::{CpuStorage, CustomOp3, Layout, Shape, Storage, Tensor};
use rayon::prelude::*;

use crate::fused::{fused_ok, rows};

/// Softmax over one row of scores, in place. A blocked pair (−1e9) underflows; below
/// e^-87 the weight is set to 0 directly, since glibc's expf takes a slow path there.
fn softmax_row(s: &mut [f32]) {
    let max = s.iter().fold(f32::NEG_INFINITY, |m, &v| m.max(v));
    let mut sum = 0f32;
    for v in s.iter_mut() {
        let d = *v - max;
        *v = if d < -87.0 { 0.0 } else { d.exp() };
        sum += *v;
    }
    let inv = 1.0 / sum;
    for v in s.iter_mut() {
        *v *= inv;
    }
}

/// Sizes of one call: `b` batch rows, `tq` queries, `tk` keys, width `hidden` split into
/// `heads` of `hd`.
#[derive(Debug, Clone, Copy)]
struct Dims {
    b: usize,
    tq: usize,
    tk: usize,
    hidden: usize,
    heads: usize,
    hd: usize,
}

/// A strided matrix view into a slice: element (r, c) is `data[r·rs + c·cs]`.
#[derive(Clone, Copy)]
struct View<'a> {
    data: &'a [f32],
    rows: usize,
    cols: usize,
    rs: usize,
    cs: usize,
}

impl<'a> View<'a> {
    /// Row-major `rows × cols` with row stride `rs`, from element `offset` on.
    fn rows(data: &'a [f32], offset: usize, rows: usize, cols: usize, rs: usize) -> Self {
        Self {
            data: &data[offset..],
            rows,
            cols,
            rs,
            cs: 1,
        }
    }

    fn t(self) -> Self {
        Self {
            rows: self.cols,
            cols: self.rows,
            rs: self.cs,
            cs: self.rs,
            ..self
        }
    }

    /// The index one past the last element the view reads.
    fn extent(&self) -> usize {
        if self.rows == 0 || self.cols == 0 {
            0
        } else {
            (self.rows - 1) * self.rs + (self.cols - 1) * self.cs + 1
        }
    }
}

/// `dst = scale · a b` (or `dst += scale · a b` with `accumulate`), `dst` row-major with
/// row stride `dst_rs`, on the calling thread.
fn matmul(dst: &mut [f32], dst_rs: usize, a: View, b: View, scale: f32, accumulate: bool) {
    let (m, k, n) = (a.rows, a.cols, b.cols);
    assert_eq!(k, b.rows, "attention: inner sizes of a product");
    // The bounds gemm reads and writes, checked once here.
    assert!(a.extent() <= a.data.len() && b.extent() <= b.data.len());
    assert!(m == 0 || n == 0 || (m - 1) * dst_rs + n <= dst.len());
    // SAFETY: every index gemm touches lies inside the slices (checked above), `dst` is
    // borrowed mutably and so aliases neither input.
    unsafe {
        gemm::gemm(
            m,
            n,
            k,
            dst.as_mut_ptr(),
            1,
            dst_rs as isize,
            accumulate,
            a.data.as_ptr(),
            a.cs as isize,
            a.rs as isize,
            b.data.as_ptr(),
            b.cs as isize,
            b.rs as isize,
            1.0,
            scale,
            false,
            false,
            false,
            gemm::Parallelism::None,
        );
    }
}

/// The attention weights P (Tq, Tk) of head `h` of one batch row: softmax over rows of
/// scale · Q_h K_hᵀ + mask. `q` is the batch row's (Tq, H), `k` its (Tk, H).
fn weights(
    q: &[f32],
    k: &[f32],
    mask: Option<&[f32]>,
    scale: f32,
    d: Dims,
    h: usize,
    p: &mut [f32],
) {
    let qh = View::rows(q, h * d.hd, d.tq, d.hd, d.hidden);
    let kh = View::rows(k, h * d.hd, d.tk, d.hd, d.hidden);
    match mask {
        // The mask is added after the scaled product, as in the composed ops.
        Some(m) => {
            p.copy_from_slice(m);
            matmul(p, d.tk, qh, kh.t(), scale, true);
        }
        None => matmul(p, d.tk, qh, kh.t(), scale, false),
    }
    for row in p.chunks_exact_mut(d.tk) {
        softmax_row(row);
    }
}

/// softmax(scale · Q Kᵀ + mask) V with Q (B, Tq, H), K and V (B, Tk, H), heads split from
/// H; the mask (Tq, Tk) is shared by every batch row and head and gets no gradient.
struct AttentionCore {
    heads: usize,
    scale: f32,
    mask: Option<Arc<[f32]>>,
}

impl AttentionCore {
    fn dims(&self, lq: &Layout, lk: &Layout) -> candle_core::Result<Dims> {
        let (b, tq, hidden) = lq.shape().dims3()?;
        let (bk, tk, hk) = lk.shape().dims3()?;
        if bk != b || hk != hidden || hidden % self.heads != 0 {
            candle_core::bail!(
                "attention: queries {:?} and keys {:?} do not fit {} heads",
                lq.shape(),
                lk.shape(),
                self.heads
            );
        }
        if let Some(m) = &self.mask {
            if m.len() != tq * tk {
                candle_core::bail!("attention mask of {} values for ({tq}, {tk})", m.len());
            }
        }
        Ok(Dims {
            b,
            tq,
            tk,
            hidden,
            heads: self.heads,
            hd: hidden / self.heads,
        })
    }

    fn forward(&self, q: &[f32], k: &[f32], v: &[f32], d: Dims) -> Vec<f32> {
        let (nq, nk) = (d.tq * d.hidden, d.tk * d.hidden);
        let mut out = vec![0f32; d.b * nq];
        let mask = self.mask.as_deref();
        out.par_chunks_mut(nq).enumerate().for_each(|(b, out)| {
            let (q, k, v) = (&q[b * nq..][..nq], &k[b * nk..][..nk], &v[b * nk..][..nk]);
            let mut p = vec![0f32; d.tq * d.tk];
            for h in 0..d.heads {
                weights(q, k, mask, self.scale, d, h, &mut p);
                let vh = View::rows(v, h * d.hd, d.tk, d.hd, d.hidden);
                let pv = View::rows(&p, 0, d.tq, d.tk, d.tk);
                matmul(&mut out[h * d.hd..], d.hidden, pv, vh, 1.0, false);
            }
        });
        out
    }

    /// dQ, dK, dV from the output's gradient `g` (B, Tq, H); the weights are recomputed.
    fn backward(
        &self,
        q: &[f32],
        k: &[f32],
        v: &[f32],
        g: &[f32],
        d: Dims,
    ) -> (Vec<f32>, Vec<f32>, Vec<f32>) {
        let (nq, nk) = (d.tq * d.hidden, d.tk * d.hidden);
        let mut dq = vec![0f32; d.b * nq];
        let mut dk = vec![0f32; d.b * nk];
        let mut dv = vec![0f32; d.b * nk];
        let mask = self.mask.as_deref();
        dq.par_chunks_mut(nq)
            .zip(dk.par_chunks_mut(nk))
            .zip(dv.par_chunks_mut(nk))
            .enumerate()
            .for_each(|(b, ((dq, dk), dv))| {
                let (q, k, v, g) = (
                    &q[b * nq..][..nq],
                    &k[b * nk..][..nk],
                    &v[b * nk..][..nk],
                    &g[b * nq..][..nq],
                );
                let mut p = vec![0f32; d.tq * d.tk];
                let mut dp = vec![0f32; d.tq * d.tk];
                for h in 0..d.heads {
                    let col = h * d.hd;
                    let head = |x, t| View::rows(x, col, t, d.hd, d.hidden);
                    weights(q, k, mask, self.scale, d, h, &mut p);
                    let pv = View::rows(&p, 0, d.tq, d.tk, d.tk);
                    // dV_h = Pᵀ G_h and dP = G_h V_hᵀ.
                    matmul(&mut dv[col..], d.hidden, pv.t(), head(g, d.tq), 1.0, false);
                    matmul(&mut dp, d.tk, head(g, d.tq), head(v, d.tk).t(), 1.0, false);
                    // Through the softmax, row by row: dS = P ⊙ (dP − Σ_k P·dP).
                    for (pr, dr) in p.chunks_exact(d.tk).zip(dp.chunks_exact_mut(d.tk)) {
                        let dot: f32 = pr.iter().zip(dr.iter()).map(|(a, b)| a * b).sum();
                        for (dv, &pv) in dr.iter_mut().zip(pr) {
                            *dv = pv * (*dv - dot);
                        }
                    }
                    // Scores are scale · Q Kᵀ: dQ_h = scale · dS K_h, dK_h = scale · dSᵀ Q_h.
                    let ds = View::rows(&dp, 0, d.tq, d.tk, d.tk);
                    matmul(
                        &mut dq[col..],
                        d.hidden,
                        ds,
                        head(k, d.tk),
                        self.scale,
                        false,
                    );
                    matmul(
                        &mut dk[col..],
                        d.hidden,
                        ds.t(),
                        head(q, d.tq),
                        self.scale,
                        false,
                    );
                }
            });
        (dq, dk, dv)
    }
}

impl CustomOp3 for AttentionCore {
    fn name(&self) -> &'static str {
        "fused-attention"
    }

    fn cpu_fwd(
        &self,
        sq: &CpuStorage,
        lq: &Layout,
        sk: &CpuStorage,
        lk: &Layout,
        sv: &CpuStorage,
        lv: &Layout,
    ) -> candle_core::Result<(CpuStorage, Shape)> {
        let d = self.dims(lq, lk)?;
        if lv.shape() != lk.shape() {
            candle_core::bail!(
                "attention: values {:?} against keys {:?}",
                lv.shape(),
                lk.shape()
            );
        }
        let (q, k, v) = (
            rows(sq, lq, self.name())?,
            rows(sk, lk, self.name())?,
            rows(sv, lv, self.name())?,
        );
        Ok((
            CpuStorage::F32(self.forward(q, k, v, d)),
            lq.shape().clone(),
        ))
    }

    fn bwd(
        &self,
        q: &Tensor,
        k: &Tensor,
        v: &Tensor,
        _out: &Tensor,
        g: &Tensor,
    ) -> candle_core::Result<(Option<Tensor>, Option<Tensor>, Option<Tensor>)> {
        let g = g.contiguous()?;
        let (dq, dk, dv) = {
            let guards = [q, k, v, &g].map(|t| t.storage_and_layout());
            let mut slices = Vec::with_capacity(4);
            for (s, l) in &guards {
                match &**s {
                    Storage::Cpu(c) => slices.push(rows(c, l, self.name())?),
                    _ => candle_core::bail!("{}: the backward runs on the CPU only", self.name()),
                }
            }
            let d = self.dims(guards[0].1, guards[1].1)?;
            self.backward(slices[0], slices[1], slices[2], slices[3], d)
        };
        let dev = q.device();
        Ok((
            Some(Tensor::from_vec(dq, q.shape(), dev)?),
            Some(Tensor::from_vec(dk, k.shape(), dev)?),
            Some(Tensor::from_vec(dv, v.shape(), dev)?),
        ))
    }
}

/// Multi-head attention's core on projections `q` (B, Tq, H), `k` and `v` (B, Tk, H):
/// softmax(scale · q_h k_hᵀ + mask) v_h for each of `heads` heads, merged back to
/// (B, Tq, H). `mask` (Tq, Tk) is additive (0 allowed, a large negative number blocked).
/// Off the CPU or for other dtypes it falls back to the composed ops, which compute the
/// same values.
pub fn attention(
    q: &Tensor,
    k: &Tensor,
    v: &Tensor,
    heads: usize,
    scale: f64,
    mask: Option<&Tensor>,
) -> candle_core::Result<Tensor> {
    if !([q, k, v].iter().all(|t| fused_ok(t)) && mask.is_none_or(fused_ok)) {
        return composed(q, k, v, heads, scale, mask);
    }
    let mask = match mask {
        Some(m) => Some(Arc::<[f32]>::from(m.flatten_all()?.to_vec1::<f32>()?)),
        None => None,
    };
    let op = AttentionCore {
        heads,
        scale: scale as f32,
        mask,
    };
    q.contiguous()?
        .apply_op3(&k.contiguous()?, &v.contiguous()?, op)
}

/// The same attention composed of candle ops: heads split, scores, softmax, mix, merge.
pub fn composed(
    q: &Tensor,
    k: &Tensor,
    v: &Tensor,
    heads: usize,
    scale: f64,
    mask: Option<&Tensor>,
) -> candle_core::Result<Tensor> {
    let (b, tq, hidden) = q.dims3()?;
    let tk = k.dim(1)?;
    let hd = hidden / heads;
    let split = |t: &Tensor, len: usize| -> candle_core::Result<Tensor> {
        t.reshape((b, len, heads, hd))?
            .transpose(1, 2)?
            .contiguous()
    };
    let (q, k, v) = (split(q, tq)?, split(k, tk)?, split(v, tk)?);
    let weights = crate::fused::scaled_softmax(&q.matmul(&k.t()?)?, scale, mask)?;
    weights
        .matmul(&v)?
        .transpose(1, 2)?
        .reshape((b, tq, hidden))
}
