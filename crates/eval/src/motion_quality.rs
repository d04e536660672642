//! The text–motion metrics of the paper's Table 3, computed on evaluator embeddings in the
//! manner of the standard HumanML3D evaluation (Guo et al. 2022): R-precision top-1/2/3 over
//! batches of 32 (one matching text among 31 others), matching distance (text to its motion),
//! Fréchet distance between the real and the evaluated motions' embeddings, and diversity
//! (mean distance between random pairs).

use nalgebra::{DMatrix, DVector, SymmetricEigen};
use serde::{Deserialize, Serialize};

/// Texts per R-precision batch (the standard evaluation's 32).
pub const R_PRECISION_BATCH: usize = 32;
/// Random pairs for diversity (the standard evaluation's 300).
pub const DIVERSITY_PAIRS: usize = 300;

/// One row of Table 3.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MotionQuality {
    /// Fraction of texts whose own motion is the nearest, second-nearest or third-nearest
    /// of their batch: top-1, top-2, top-3; `None` with fewer samples than one batch.
    pub r_precision: Option<[f64; 3]>,
    /// Mean distance between each text's embedding and its motion's.
    pub matching_distance: f64,
    /// Fréchet distance between the real motions' embeddings and these.
    pub fid: f64,
    /// Mean distance between random pairs of these motions.
    pub diversity: f64,
    /// Motions evaluated.
    pub samples: usize,
}

fn distance(a: &[f32], b: &[f32]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (*x as f64 - *y as f64).powi(2))
        .sum::<f64>()
        .sqrt()
}

/// Table 3's row for `motions` (embeddings) described by `texts` (their captions'
/// embeddings, index-aligned), against the `real` motions' embeddings. `seed` picks the
/// diversity pairs. Batches are consecutive runs of [`R_PRECISION_BATCH`] samples; a last
/// partial batch is left out of R-precision. Errors on mismatched lengths or empty input.
pub fn motion_quality(
    texts: &[Vec<f32>],
    motions: &[Vec<f32>],
    real: &[Vec<f32>],
    seed: u64,
) -> Result<MotionQuality, String> {
    if texts.len() != motions.len() {
        return Err(format!(
            "{} texts for {} motions: each motion needs its text",
            texts.len(),
            motions.len()
        ));
    }
    if motions.len() < 2 || real.len() < 2 {
        return Err(format!(
            "{} motions and {} real ones: at least two of each are needed",
            motions.len(),
            real.len()
        ));
    }
    Ok(MotionQuality {
        r_precision: r_precision(texts, motions),
        matching_distance: texts
            .iter()
            .zip(motions)
            .map(|(t, m)| distance(t, m))
            .sum::<f64>()
            / texts.len() as f64,
        fid: frechet_distance(real, motions)?,
        diversity: diversity(motions, seed),
        samples: motions.len(),
    })
}

/// Top-1/2/3 retrieval accuracy of each text's own motion within its batch of 32; `None`
/// when there is no whole batch.
pub fn r_precision(texts: &[Vec<f32>], motions: &[Vec<f32>]) -> Option<[f64; 3]> {
    let mut hits = [0usize; 3];
    let mut total = 0usize;
    for (tb, mb) in texts
        .chunks_exact(R_PRECISION_BATCH)
        .zip(motions.chunks_exact(R_PRECISION_BATCH))
    {
        for (i, t) in tb.iter().enumerate() {
            let own = distance(t, &mb[i]);
            let closer = mb
                .iter()
                .enumerate()
                .filter(|&(j, m)| j != i && distance(t, m) < own)
                .count();
            for (k, hit) in hits.iter_mut().enumerate() {
                if closer <= k {
                    *hit += 1;
                }
            }
            total += 1;
        }
    }
    (total > 0).then(|| hits.map(|h| h as f64 / total as f64))
}

/// Mean distance between [`DIVERSITY_PAIRS`] seeded random pairs of distinct samples.
pub fn diversity(motions: &[Vec<f32>], seed: u64) -> f64 {
    let n = motions.len() as u64;
    if n < 2 {
        return 0.0;
    }
    let mut state = seed ^ 0x9E37_79B9_7F4A_7C15;
    let mut next = move || {
        // SplitMix64: a fixed, dependency-free pair sampler.
        state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    };
    let mut sum = 0.0;
    for _ in 0..DIVERSITY_PAIRS {
        let a = next() % n;
        let b = (a + 1 + next() % (n - 1)) % n;
        sum += distance(&motions[a as usize], &motions[b as usize]);
    }
    sum / DIVERSITY_PAIRS as f64
}

fn mean_and_covariance(samples: &[Vec<f32>]) -> Result<(DVector<f64>, DMatrix<f64>), String> {
    let dim = samples[0].len();
    if samples.iter().any(|s| s.len() != dim) {
        return Err("embeddings of different lengths".into());
    }
    let n = samples.len();
    let data = DMatrix::from_fn(n, dim, |i, j| samples[i][j] as f64);
    let mean = DVector::from_fn(dim, |j, _| data.column(j).mean());
    let centred = DMatrix::from_fn(n, dim, |i, j| data[(i, j)] - mean[j]);
    let cov = centred.transpose() * &centred / (n as f64 - 1.0);
    Ok((mean, cov))
}

/// Square root of a symmetric positive semi-definite matrix (negative eigenvalues from
/// rounding are clamped to 0).
fn sqrt_psd(m: &DMatrix<f64>) -> DMatrix<f64> {
    let eigen = SymmetricEigen::new(m.clone());
    let roots = eigen.eigenvalues.map(|v| v.max(0.0).sqrt());
    &eigen.eigenvectors * DMatrix::from_diagonal(&roots) * eigen.eigenvectors.transpose()
}

/// Fréchet distance between Gaussians fitted to two embedding sets:
/// |μ₁−μ₂|² + Tr(Σ₁ + Σ₂ − 2 (Σ₁^½ Σ₂ Σ₁^½)^½).
pub fn frechet_distance(a: &[Vec<f32>], b: &[Vec<f32>]) -> Result<f64, String> {
    let (mu_a, cov_a) = mean_and_covariance(a)?;
    let (mu_b, cov_b) = mean_and_covariance(b)?;
    if mu_a.len() != mu_b.len() {
        return Err(format!(
            "embeddings of {} and {} values",
            mu_a.len(),
            mu_b.len()
        ));
    }
    let root_a = sqrt_psd(&cov_a);
    let inner = &root_a * &cov_b * &root_a;
    // Symmetrise against rounding before the eigen-decomposition.
    let inner = (&inner + inner.transpose()) * 0.5;
    let cross = SymmetricEigen::new(inner)
        .eigenvalues
        .iter()
        .map(|v| v.max(0.0).sqrt())
        .sum::<f64>();
    Ok((&mu_a - &mu_b).norm_squared() + cov_a.trace() + cov_b.trace() - 2.0 * cross)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn gaussian(n: usize, dim: usize, shift: f32, scale: f32, seed: u64) -> Vec<Vec<f32>> {
        // Box–Muller over a SplitMix stream.
        let mut s = seed;
        let mut uniform = move || {
            s = s.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = s;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
        };
        (0..n)
            .map(|_| {
                (0..dim)
                    .map(|_| {
                        let (u, v) = (uniform().max(1e-12), uniform());
                        let g = (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos();
                        shift + scale * g as f32
                    })
                    .collect()
            })
            .collect()
    }

    #[test]
    fn frechet_distance_of_a_set_with_itself_is_zero_and_a_shift_adds_its_square() {
        let a = gaussian(400, 4, 0.0, 1.0, 1);
        assert!(frechet_distance(&a, &a).unwrap().abs() < 1e-6);
        let shifted: Vec<Vec<f32>> = a
            .iter()
            .map(|v| v.iter().map(|x| x + 2.0).collect())
            .collect();
        // Same covariance, mean moved by 2 in each of 4 dimensions: 4 · 2² = 16.
        assert!((frechet_distance(&a, &shifted).unwrap() - 16.0).abs() < 1e-6);
    }

    #[test]
    fn frechet_distance_of_scaled_gaussians_matches_the_closed_form() {
        // N(0, I) against N(0, 4 I) in 3 dimensions: tr(I + 4I − 2·2I) = 3.
        let a = gaussian(20000, 3, 0.0, 1.0, 2);
        let b = gaussian(20000, 3, 0.0, 2.0, 3);
        let fid = frechet_distance(&a, &b).unwrap();
        assert!((fid - 3.0).abs() < 0.15, "{fid}");
    }

    #[test]
    fn r_precision_is_perfect_when_each_text_sits_on_its_motion_and_chance_when_shuffled() {
        let motions = gaussian(64, 8, 0.0, 1.0, 4);
        let perfect = r_precision(&motions, &motions);
        assert_eq!(perfect, Some([1.0, 1.0, 1.0]));
        assert_eq!(r_precision(&motions[..31], &motions[..31]), None);
        // Texts from an unrelated set: about 1/32, 2/32, 3/32.
        let texts = gaussian(64 * 40, 8, 0.0, 1.0, 5);
        let many = gaussian(64 * 40, 8, 0.0, 1.0, 6);
        let chance = r_precision(&texts, &many).unwrap();
        for (k, r) in chance.iter().enumerate() {
            let expected = (k + 1) as f64 / 32.0;
            assert!((r - expected).abs() < 0.02, "top-{}: {r}", k + 1);
        }
    }

    #[test]
    fn diversity_measures_spread_and_mismatched_inputs_are_errors() {
        let narrow = gaussian(200, 8, 0.0, 0.1, 7);
        let wide = gaussian(200, 8, 0.0, 1.0, 7);
        assert!(diversity(&wide, 0) > 5.0 * diversity(&narrow, 0));
        let err = motion_quality(&narrow[..3], &narrow, &wide, 0).unwrap_err();
        assert!(err.contains("3 texts for 200 motions"), "{err}");
    }
}
