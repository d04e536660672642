//! The fused kernels (`bibo_executor::fused`): their values and gradients equal the
//! composed candle ops, and their gradients match central finite differences.

use bibo_executor::attention_kernel::{attention, composed};
use bibo_executor::fused::{add_trailing, gelu, layer_norm, scaled_softmax, tanh_approx};
use bibo_executor::rng::SeededRng;
use candle_core::{Device, Tensor, Var, D};

fn randn(rng: &mut SeededRng, dims: &[usize], scale: f32) -> Tensor {
    let t = rng.randn(dims, &Device::Cpu).unwrap();
    (t * scale as f64).unwrap()
}

fn values(t: &Tensor) -> Vec<f32> {
    t.flatten_all().unwrap().to_vec1().unwrap()
}

fn assert_close(what: &str, a: &[f32], b: &[f32], tol: f32) {
    assert_eq!(a.len(), b.len(), "{what}: lengths");
    let scale = b.iter().fold(0f32, |m, v| m.max(v.abs())).max(1e-6);
    for (i, (x, y)) in a.iter().zip(b).enumerate() {
        assert!(
            (x - y).abs() <= tol * scale,
            "{what}[{i}]: {x} against {y} (tolerance {} of max {scale})",
            tol
        );
    }
}

/// Central differences of `loss` with respect to each element of `inputs[which]`, compared
/// with the gradient that backward gives.
fn check_gradient(name: &str, inputs: &[Tensor], which: usize, loss: &dyn Fn(&[Tensor]) -> Tensor) {
    let vars: Vec<Var> = inputs
        .iter()
        .map(|t| Var::from_tensor(t).unwrap())
        .collect();
    let tensors: Vec<Tensor> = vars.iter().map(|v| v.as_tensor().clone()).collect();
    let grads = loss(&tensors).backward().unwrap();
    let analytic = values(grads.get(vars[which].as_tensor()).expect("a gradient"));
    let base = values(&inputs[which]);
    let h = 1e-2f32;
    let mut numeric = Vec::with_capacity(base.len());
    for i in 0..base.len() {
        let at = |delta: f32| -> f64 {
            let mut v = base.clone();
            v[i] += delta;
            let mut shifted = inputs.to_vec();
            shifted[which] = Tensor::from_vec(v, inputs[which].shape(), &Device::Cpu).unwrap();
            let l = loss(&shifted).to_dtype(candle_core::DType::F64).unwrap();
            l.to_scalar::<f64>().unwrap()
        };
        numeric.push(((at(h) - at(-h)) / (2.0 * h as f64)) as f32);
    }
    assert_close(
        &format!("{name}: d/d input {which}"),
        &analytic,
        &numeric,
        2e-2,
    );
}

/// A weighted sum, so every output element has its own gradient.
fn weighted(y: &Tensor, w: &Tensor) -> Tensor {
    (y * w).unwrap().sum_all().unwrap()
}

#[test]
fn tanh_approx_is_within_1e_6_of_tanh() {
    let mut worst = 0f64;
    for i in -200_000..=200_000 {
        let x = i as f32 * 1e-4;
        let e = (tanh_approx(x) as f64 - (x as f64).tanh()).abs();
        worst = worst.max(e);
    }
    for x in [-50f32, -9.0, 9.0, 50.0] {
        assert!((tanh_approx(x) - x.signum()).abs() < 1e-6, "tanh({x})");
    }
    assert!(worst < 1e-6, "worst absolute error {worst}");
}

#[test]
fn fused_gelu_matches_candle_and_its_gradient_matches_finite_differences() {
    let mut rng = SeededRng::new(1);
    let x = randn(&mut rng, &[3, 5, 7], 2.0);
    let w = randn(&mut rng, &[3, 5, 7], 1.0);
    assert_close(
        "gelu",
        &values(&gelu(&x).unwrap()),
        &values(&x.gelu().unwrap()),
        1e-6,
    );
    let var = Var::from_tensor(&x).unwrap();
    let fused = weighted(&gelu(var.as_tensor()).unwrap(), &w)
        .backward()
        .unwrap();
    let composed = weighted(&var.as_tensor().gelu().unwrap(), &w)
        .backward()
        .unwrap();
    assert_close(
        "gelu gradient",
        &values(fused.get(var.as_tensor()).unwrap()),
        &values(composed.get(var.as_tensor()).unwrap()),
        1e-5,
    );
    check_gradient("gelu", &[x], 0, &|t| weighted(&gelu(&t[0]).unwrap(), &w));
}

#[test]
fn fused_layer_norm_matches_layer_norm_slow_and_finite_differences() {
    let mut rng = SeededRng::new(2);
    let x = (randn(&mut rng, &[2, 3, 8], 1.5) + 0.7).unwrap();
    let gamma = (randn(&mut rng, &[8], 0.3) + 1.0).unwrap();
    let beta = randn(&mut rng, &[8], 0.3);
    let w = randn(&mut rng, &[2, 3, 8], 1.0);
    let slow = candle_nn::ops::layer_norm_slow(&x, &gamma, &beta, 1e-5).unwrap();
    assert_close(
        "layer norm",
        &values(&layer_norm(&x, &gamma, &beta, 1e-5).unwrap()),
        &values(&slow),
        1e-5,
    );
    let vars: Vec<Var> = [&x, &gamma, &beta]
        .iter()
        .map(|t| Var::from_tensor(t).unwrap())
        .collect();
    let [vx, vg, vb] = [0, 1, 2].map(|i| vars[i].as_tensor().clone());
    let fused = weighted(&layer_norm(&vx, &vg, &vb, 1e-5).unwrap(), &w)
        .backward()
        .unwrap();
    let composed = weighted(
        &candle_nn::ops::layer_norm_slow(&vx, &vg, &vb, 1e-5).unwrap(),
        &w,
    )
    .backward()
    .unwrap();
    for (i, t) in [&vx, &vg, &vb].into_iter().enumerate() {
        assert_close(
            &format!("layer norm gradient {i}"),
            &values(fused.get(t).unwrap()),
            &values(composed.get(t).unwrap()),
            1e-4,
        );
    }
    let inputs = [x, gamma, beta];
    for which in 0..3 {
        check_gradient("layer norm", &inputs, which, &|t| {
            weighted(&layer_norm(&t[0], &t[1], &t[2], 1e-5).unwrap(), &w)
        });
    }
}

#[test]
fn fused_masked_softmax_matches_the_composed_softmax_and_finite_differences() {
    let mut rng = SeededRng::new(3);
    let (tq, tk) = (4, 6);
    let scores = randn(&mut rng, &[2, 3, tq, tk], 3.0);
    let w = randn(&mut rng, &[2, 3, tq, tk], 1.0);
    // A causal-style mask: query q sees keys 0..=q+2.
    let mask: Vec<f32> = (0..tq * tk)
        .map(|i| if i % tk <= i / tk + 2 { 0.0 } else { -1e9 })
        .collect();
    let mask = Tensor::from_vec(mask, (tq, tk), &Device::Cpu).unwrap();
    let scale = 0.35;
    let composed = |s: &Tensor, m: Option<&Tensor>| {
        let s = (s * scale).unwrap();
        let s = match m {
            Some(m) => s.broadcast_add(m).unwrap(),
            None => s,
        };
        candle_nn::ops::softmax(&s, D::Minus1).unwrap()
    };
    for m in [Some(&mask), None] {
        let fused = scaled_softmax(&scores, scale, m).unwrap();
        assert_close(
            "softmax",
            &values(&fused),
            &values(&composed(&scores, m)),
            1e-6,
        );
        let var = Var::from_tensor(&scores).unwrap();
        let gf = weighted(&scaled_softmax(var.as_tensor(), scale, m).unwrap(), &w)
            .backward()
            .unwrap();
        let gc = weighted(&composed(var.as_tensor(), m), &w)
            .backward()
            .unwrap();
        assert_close(
            "softmax gradient",
            &values(gf.get(var.as_tensor()).unwrap()),
            &values(gc.get(var.as_tensor()).unwrap()),
            1e-5,
        );
        check_gradient("softmax", std::slice::from_ref(&scores), 0, &|t| {
            weighted(&scaled_softmax(&t[0], scale, m).unwrap(), &w)
        });
    }
    let blocked = values(&scaled_softmax(&scores, scale, Some(&mask)).unwrap());
    assert_eq!(blocked[tk - 1], 0.0, "a blocked key gets no weight");
}

#[test]
fn a_mask_that_does_not_fit_the_scores_is_an_error_naming_it() {
    let scores = Tensor::zeros((1, 2, 3, 4), candle_core::DType::F32, &Device::Cpu).unwrap();
    let mask = Tensor::zeros((3, 5), candle_core::DType::F32, &Device::Cpu).unwrap();
    let err = scaled_softmax(&scores, 1.0, Some(&mask))
        .unwrap_err()
        .to_string();
    assert!(err.contains("attention mask"), "{err}");
}

#[test]
fn fused_add_trailing_matches_broadcast_add_and_finite_differences() {
    let mut rng = SeededRng::new(4);
    let x = randn(&mut rng, &[3, 4, 5], 1.0);
    let w = randn(&mut rng, &[3, 4, 5], 1.0);
    for b_dims in [vec![5], vec![4, 5], vec![1, 4, 5]] {
        let b = randn(&mut rng, &b_dims, 1.0);
        let composed = x.broadcast_add(&b).unwrap();
        assert_close(
            "add",
            &values(&add_trailing(&x, &b).unwrap()),
            &values(&composed),
            1e-7,
        );
        let (vx, vb) = (Var::from_tensor(&x).unwrap(), Var::from_tensor(&b).unwrap());
        let (tx, tb) = (vx.as_tensor(), vb.as_tensor());
        let gf = weighted(&add_trailing(tx, tb).unwrap(), &w)
            .backward()
            .unwrap();
        let gc = weighted(&tx.broadcast_add(tb).unwrap(), &w)
            .backward()
            .unwrap();
        for t in [tx, tb] {
            assert_eq!(gf.get(t).unwrap().dims(), t.dims());
            assert_close(
                "add gradient",
                &values(gf.get(t).unwrap()),
                &values(gc.get(t).unwrap()),
                1e-6,
            );
        }
        let inputs = [x.clone(), b];
        for which in 0..2 {
            check_gradient("add", &inputs, which, &|t| {
                weighted(&add_trailing(&t[0], &t[1]).unwrap(), &w)
            });
        }
    }
    let wrong = randn(&mut rng, &[4], 1.0);
    let err = add_trailing(&x, &wrong).unwrap_err().to_string();
    assert!(err.contains("broadcast add"), "{err}");
}

#[test]
fn the_executor_linear_layer_equals_candle_nn_linear_with_the_same_parameters() {
    let mut rng = SeededRng::new(5);
    let vars = candle_nn::VarMap::new();
    let vb = candle_nn::VarBuilder::from_varmap(&vars, candle_core::DType::F32, &Device::Cpu);
    let ours = bibo_executor::layers::linear(6, 3, vb.pp("l")).unwrap();
    let data = vars.data().lock().unwrap();
    let (w, b) = (
        data["l.weight"].as_tensor().clone(),
        data["l.bias"].as_tensor().clone(),
    );
    drop(data);
    let theirs = candle_nn::Linear::new(w, Some(b));
    let x = randn(&mut rng, &[2, 4, 6], 1.0);
    use candle_core::Module;
    assert_close(
        "linear",
        &values(&ours.forward(&x).unwrap()),
        &values(&theirs.forward(&x).unwrap()),
        1e-6,
    );
    assert_eq!(ours.forward(&x).unwrap().dims(), &[2, 4, 3]);
}

/// Inputs of many row blocks: x (5, 70, 24), γ, β, a bias, a causal mask, output weights.
fn many_rows_inputs() -> ([Var; 4], Tensor, Tensor) {
    let mut rng = SeededRng::new(6);
    let x = Var::from_tensor(&randn(&mut rng, &[5, 70, 24], 1.0)).unwrap();
    let gamma = Var::from_tensor(&(randn(&mut rng, &[24], 0.2) + 1.0).unwrap()).unwrap();
    let beta = Var::from_tensor(&randn(&mut rng, &[24], 0.2)).unwrap();
    let bias = Var::from_tensor(&randn(&mut rng, &[24], 1.0)).unwrap();
    let mask: Vec<f32> = (0..70 * 24)
        .map(|i| if i % 24 <= i / 24 { 0.0 } else { -1e9 })
        .collect();
    let mask = Tensor::from_vec(mask, (70, 24), &Device::Cpu).unwrap();
    let w = randn(&mut rng, &[5, 70, 24], 1.0);
    ([x, gamma, beta, bias], mask, w)
}

/// Gradients of every fused kernel on tensors of many row blocks, run on a pool of
/// `threads` threads.
fn many_rows_gradients(threads: usize) -> Vec<Vec<f32>> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| {
        let ([x, gamma, beta, bias], mask, w) = many_rows_inputs();
        let y = layer_norm(x.as_tensor(), gamma.as_tensor(), beta.as_tensor(), 1e-5).unwrap();
        let y = add_trailing(&gelu(&y).unwrap(), bias.as_tensor()).unwrap();
        let y = scaled_softmax(&y, 0.7, Some(&mask)).unwrap();
        let grads = weighted(&y, &w).backward().unwrap();
        [&x, &gamma, &beta, &bias]
            .iter()
            .map(|v| values(grads.get(v.as_tensor()).unwrap()))
            .chain([values(&y)])
            .collect()
    })
}

#[test]
fn fused_kernels_give_the_same_bits_on_one_and_two_threads() {
    let one = many_rows_gradients(1);
    let two = many_rows_gradients(2);
    assert_eq!(one, two);
    // And the same values as the composed ops.
    let ([x, gamma, beta, bias], mask, w) = many_rows_inputs();
    let y =
        candle_nn::ops::layer_norm_slow(x.as_tensor(), gamma.as_tensor(), beta.as_tensor(), 1e-5)
            .unwrap();
    let y = y.gelu().unwrap().broadcast_add(bias.as_tensor()).unwrap();
    let y = candle_nn::ops::softmax(&(y * 0.7).unwrap().broadcast_add(&mask).unwrap(), D::Minus1)
        .unwrap();
    let grads = weighted(&y, &w).backward().unwrap();
    for (i, v) in [&x, &gamma, &beta, &bias].iter().enumerate() {
        assert_close(
            &format!("gradient {i}"),
            &one[i],
            &values(grads.get(v.as_tensor()).unwrap()),
            1e-4,
        );
    }
    assert_close("output", &one[4], &values(&y), 1e-5);
}

/// Projections (B, Tq, H), (B, Tk, H), (B, Tk, H) and a causal-style mask (Tq, Tk) for
/// the attention kernel: query q sees keys 0..=q+1.
fn attention_inputs(rng: &mut SeededRng, b: usize, tq: usize, tk: usize, h: usize) -> [Tensor; 4] {
    let mask: Vec<f32> = (0..tq * tk)
        .map(|i| if i % tk <= i / tk + 1 { 0.0 } else { -1e9 })
        .collect();
    [
        randn(rng, &[b, tq, h], 1.5),
        randn(rng, &[b, tk, h], 1.5),
        randn(rng, &[b, tk, h], 1.0),
        Tensor::from_vec(mask, (tq, tk), &Device::Cpu).unwrap(),
    ]
}

#[test]
fn fused_attention_matches_the_composed_heads_and_finite_differences() {
    let mut rng = SeededRng::new(6);
    // Cross-attention shapes (Tq ≠ Tk), 3 heads of width 4.
    let (b, tq, tk, h, heads) = (2, 5, 7, 12, 3);
    let [q, k, v, mask] = attention_inputs(&mut rng, b, tq, tk, h);
    let w = randn(&mut rng, &[b, tq, h], 1.0);
    let scale = 1.0 / 2.0;
    for m in [Some(&mask), None] {
        assert_close(
            "attention",
            &values(&attention(&q, &k, &v, heads, scale, m).unwrap()),
            &values(&composed(&q, &k, &v, heads, scale, m).unwrap()),
            1e-5,
        );
        let vars: Vec<Var> = [&q, &k, &v]
            .iter()
            .map(|t| Var::from_tensor(t).unwrap())
            .collect();
        let [vq, vk, vv] = [0, 1, 2].map(|i| vars[i].as_tensor().clone());
        let gf = weighted(&attention(&vq, &vk, &vv, heads, scale, m).unwrap(), &w)
            .backward()
            .unwrap();
        let gc = weighted(&composed(&vq, &vk, &vv, heads, scale, m).unwrap(), &w)
            .backward()
            .unwrap();
        for (i, t) in [&vq, &vk, &vv].into_iter().enumerate() {
            assert_close(
                &format!("attention gradient {i}"),
                &values(gf.get(t).unwrap()),
                &values(gc.get(t).unwrap()),
                1e-5,
            );
        }
        let inputs = [q.clone(), k.clone(), v.clone()];
        for which in 0..3 {
            check_gradient("attention", &inputs, which, &|t| {
                weighted(
                    &attention(&t[0], &t[1], &t[2], heads, scale, m).unwrap(),
                    &w,
                )
            });
        }
    }
}

#[test]
fn fused_attention_gives_the_same_bits_on_one_and_two_threads() {
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let mut rng = SeededRng::new(7);
            let [q, k, v, mask] = attention_inputs(&mut rng, 9, 16, 16, 32);
            let w = randn(&mut rng, &[9, 16, 32], 1.0);
            let vars: Vec<Var> = [&q, &k, &v]
                .iter()
                .map(|t| Var::from_tensor(t).unwrap())
                .collect();
            let y = attention(
                vars[0].as_tensor(),
                vars[1].as_tensor(),
                vars[2].as_tensor(),
                4,
                0.25,
                Some(&mask),
            )
            .unwrap();
            let grads = weighted(&y, &w).backward().unwrap();
            let mut out = vec![values(&y)];
            out.extend(
                vars.iter()
                    .map(|v| values(grads.get(v.as_tensor()).unwrap())),
            );
            out
        })
    };
    assert_eq!(run(1), run(2));
}

#[test]
fn an_attention_whose_keys_do_not_fit_its_queries_is_an_error_naming_it() {
    let mut rng = SeededRng::new(8);
    let q = randn(&mut rng, &[2, 3, 8], 1.0);
    let k = randn(&mut rng, &[2, 4, 6], 1.0);
    let err = attention(&q, &k, &k, 2, 1.0, None).unwrap_err().to_string();
    assert!(err.contains("attention"), "{err}");
    // A mask for other lengths.
    let k = randn(&mut rng, &[2, 4, 8], 1.0);
    let mask = Tensor::zeros((3, 5), candle_core::DType::F32, &Device::Cpu).unwrap();
    let err = attention(&q, &k, &k, 2, 1.0, Some(&mask))
        .unwrap_err()
        .to_string();
    assert!(err.contains("attention mask"), "{err}");
}
