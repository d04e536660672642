//! Exact Euclidean distance transform of a binary obstacle grid.
//!
//! Felzenszwalb & Huttenlocher's lower envelope of parabolas, one pass over columns and
//! one over rows. The paper iterates morphological dilations instead, which measures a
//! chessboard-like distance; the exact transform is cheaper and isotropic.

/// Distance in cells from every cell centre to the nearest obstacle cell centre
/// (0 on obstacles, infinity when the grid has no obstacle), row-major `side × side`.
pub fn distance_transform(obstacle: &[bool], side: usize) -> Vec<f32> {
    assert_eq!(
        obstacle.len(),
        side * side,
        "obstacle grid must be side × side"
    );
    // Column pass: squared distance to the nearest obstacle in the same column.
    let mut squared = vec![f64::INFINITY; side * side];
    for col in 0..side {
        let mut last: Option<usize> = None;
        for row in 0..side {
            if obstacle[row * side + col] {
                last = Some(row);
            }
            if let Some(r) = last {
                squared[row * side + col] = ((row - r) as f64).powi(2);
            }
        }
        last = None;
        for row in (0..side).rev() {
            if obstacle[row * side + col] {
                last = Some(row);
            }
            if let Some(r) = last {
                let d = ((r - row) as f64).powi(2);
                let cell = &mut squared[row * side + col];
                *cell = cell.min(d);
            }
        }
    }
    // Row pass: lower envelope of the parabolas (x - q)² + f(q) over finite f(q).
    let mut out = vec![f32::INFINITY; side * side];
    let mut sites: Vec<usize> = Vec::with_capacity(side);
    let mut bounds: Vec<f64> = Vec::with_capacity(side + 1);
    for row in 0..side {
        let f = &squared[row * side..(row + 1) * side];
        sites.clear();
        bounds.clear();
        for q in (0..side).filter(|&q| f[q].is_finite()) {
            loop {
                let Some(&p) = sites.last() else {
                    sites.push(q);
                    bounds.push(f64::NEG_INFINITY);
                    break;
                };
                let s = intersection(f, p, q);
                if s <= *bounds.last().expect("one bound per site") {
                    sites.pop();
                    bounds.pop();
                } else {
                    sites.push(q);
                    bounds.push(s);
                    break;
                }
            }
        }
        if sites.is_empty() {
            continue;
        }
        let mut k = 0;
        for x in 0..side {
            while k + 1 < sites.len() && bounds[k + 1] < x as f64 {
                k += 1;
            }
            let q = sites[k];
            let dx = x as f64 - q as f64;
            out[row * side + x] = (dx * dx + f[q]).sqrt() as f32;
        }
    }
    out
}

/// Abscissa where the parabolas rooted at sites `p < q` meet.
fn intersection(f: &[f64], p: usize, q: usize) -> f64 {
    let (p, q) = (p as f64, q as f64);
    ((f[q as usize] + q * q) - (f[p as usize] + p * p)) / (2.0 * (q - p))
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn brute_force(obstacle: &[bool], side: usize) -> Vec<f32> {
        (0..side * side)
            .map(|i| {
                let (r, c) = ((i / side) as f64, (i % side) as f64);
                (0..side * side)
                    .filter(|&j| obstacle[j])
                    .map(|j| {
                        let (rj, cj) = ((j / side) as f64, (j % side) as f64);
                        ((r - rj).powi(2) + (c - cj).powi(2)).sqrt()
                    })
                    .fold(f64::INFINITY, f64::min) as f32
            })
            .collect()
    }

    #[test]
    fn grid_without_obstacles_is_infinitely_far() {
        assert!(distance_transform(&[false; 9], 3)
            .iter()
            .all(|d| d.is_infinite()));
    }

    #[test]
    fn single_obstacle_gives_euclidean_distances() {
        let mut obstacle = vec![false; 25];
        obstacle[0] = true;
        let d = distance_transform(&obstacle, 5);
        assert_eq!(d[0], 0.0);
        assert!((d[4 * 5 + 3] - 5.0).abs() < 1e-6);
        assert!((d[5 + 1] - 2f32.sqrt()).abs() < 1e-6);
    }

    proptest! {
        #[test]
        fn matches_brute_force(side in 1usize..12, bits in proptest::collection::vec(0u8..10, 144)) {
            let obstacle: Vec<bool> = bits[..side * side].iter().map(|&b| b == 0).collect();
            let fast = distance_transform(&obstacle, side);
            let slow = brute_force(&obstacle, side);
            for (a, b) in fast.iter().zip(&slow) {
                prop_assert!((a == b) || (a - b).abs() < 1e-4, "{a} vs {b}");
            }
        }
    }
}
