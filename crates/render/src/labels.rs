//! Where to put an object's label in a view: the deepest interior point of its visible mask,
//! found with an exact Euclidean distance transform, and the numbering objects get.

use crate::draw::{badge, badge_box};
use crate::palette::BADGE;
use crate::raster::View;
use bibo_core::scene::Scene;
use image::RgbImage;

/// Objects with fewer visible pixels than this get no label.
pub const MIN_LABEL_PIXELS: usize = 30;

/// One object's label position in a view.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ObjectLabel {
    /// The object's id.
    pub object_id: u32,
    /// The label's pixel: the mask pixel farthest from the mask's border.
    pub pixel: (u32, u32),
    /// Distance from that pixel to the mask's border, pixels (how much room the label has).
    pub clearance: u32,
}

/// The number an object is shown with in every image and prompt: its 1-based position in
/// `scene.objects`, so one object keeps one number across all views of a scene.
pub fn object_number(scene: &Scene, object_id: u32) -> Option<u32> {
    scene
        .objects
        .iter()
        .position(|o| o.id == object_id)
        .map(|i| i as u32 + 1)
}

/// The object with number `number` (see [`object_number`]).
pub fn object_with_number(scene: &Scene, number: u32) -> Option<u32> {
    let i = number.checked_sub(1)? as usize;
    scene.objects.get(i).map(|o| o.id)
}

/// Each visible object's label position (objects of at least [`MIN_LABEL_PIXELS`] pixels),
/// ordered by object id.
pub fn label_positions(view: &View) -> Vec<ObjectLabel> {
    let (w, h) = (view.camera.width as usize, view.camera.height as usize);
    let ids: Vec<Option<u32>> = view.object_ids().collect();
    // Squared distance of every pixel to the nearest pixel outside its own mask: the sites
    // are pixels next to a different surface, or on the image border.
    let mut sites = vec![false; w * h];
    for y in 0..h {
        for x in 0..w {
            let i = y * w + x;
            let border = x == 0 || y == 0 || x + 1 == w || y + 1 == h;
            sites[i] = border
                || ids[i - 1] != ids[i]
                || ids[i + 1] != ids[i]
                || ids[i - w] != ids[i]
                || ids[i + w] != ids[i];
        }
    }
    let dist = squared_distance_transform(&sites, w, h);
    let mut best: std::collections::BTreeMap<u32, (u64, usize, usize)> = Default::default();
    for (i, id) in ids.iter().enumerate() {
        if let Some(id) = *id {
            let e = best.entry(id).or_insert((0, i, 0));
            e.2 += 1;
            if dist[i] > e.0 {
                e.0 = dist[i];
                e.1 = i;
            }
        }
    }
    best.into_iter()
        .filter(|(_, (_, _, count))| *count >= MIN_LABEL_PIXELS)
        .map(|(object_id, (d2, i, _))| ObjectLabel {
            object_id,
            pixel: ((i % w) as u32, (i / w) as u32),
            clearance: ((d2 as f64).sqrt() as u32) + 1,
        })
        .collect()
}

/// Draws numbered badges at label positions, largest masks first; a badge that would cover
/// one already drawn moves to the nearest free spot a few badge heights away, or is drawn
/// where it is if none is free. Returns the pixel each badge was drawn at.
pub fn draw_labels(
    img: &mut RgbImage,
    labels: &[(u32, (u32, u32), u32)],
    scale: u32,
) -> Vec<(u32, (f64, f64))> {
    let mut order: Vec<usize> = (0..labels.len()).collect();
    order.sort_by_key(|&k| std::cmp::Reverse(labels[k].2));
    let mut placed: Vec<(i32, i32, u32, u32)> = Vec::new();
    let mut drawn = vec![(0, (0.0, 0.0)); labels.len()];
    let (iw, ih) = (img.width() as f64, img.height() as f64);
    for k in order {
        let (number, (px, py), _) = labels[k];
        let text = number.to_string();
        let (_, _, bw, bh) = badge_box(0.0, 0.0, &text, scale);
        let clamp = |cx: f64, cy: f64| {
            (
                cx.clamp(bw as f64 / 2.0 + 1.0, iw - bw as f64 / 2.0 - 1.0),
                cy.clamp(bh as f64 / 2.0 + 1.0, ih - bh as f64 / 2.0 - 1.0),
            )
        };
        let home = clamp(px as f64 + 0.5, py as f64 + 0.5);
        let free = |c: (f64, f64)| {
            let b = badge_box(c.0, c.1, &text, scale);
            placed.iter().all(|p| !overlaps(*p, b))
        };
        let step = bh as f64 + 1.0;
        let candidates = (0..=3).flat_map(|r| {
            let r = r as f64 * step;
            [(0.0, 0.0), (0.0, r), (0.0, -r), (r, 0.0), (-r, 0.0)]
        });
        let at = candidates
            .map(|(dx, dy)| clamp(home.0 + dx, home.1 + dy))
            .find(|&c| free(c))
            .unwrap_or(home);
        badge(img, at.0, at.1, &text, scale, BADGE);
        placed.push(badge_box(at.0, at.1, &text, scale));
        drawn[k] = (number, at);
    }
    drawn
}

fn overlaps(a: (i32, i32, u32, u32), b: (i32, i32, u32, u32)) -> bool {
    a.0 < b.0 + b.2 as i32
        && b.0 < a.0 + a.2 as i32
        && a.1 < b.1 + b.3 as i32
        && b.1 < a.1 + a.3 as i32
}

/// Exact squared Euclidean distance to the nearest site (Felzenszwalb–Huttenlocher, one
/// pass per axis).
pub(crate) fn squared_distance_transform(sites: &[bool], w: usize, h: usize) -> Vec<u64> {
    const FAR: u64 = u64::MAX / 4;
    let mut grid: Vec<u64> = sites.iter().map(|&s| if s { 0 } else { FAR }).collect();
    let mut line = vec![0u64; w.max(h)];
    let mut out = vec![0u64; w.max(h)];
    for x in 0..w {
        for y in 0..h {
            line[y] = grid[y * w + x];
        }
        transform_1d(&line[..h], &mut out[..h]);
        for y in 0..h {
            grid[y * w + x] = out[y];
        }
    }
    for y in 0..h {
        line[..w].copy_from_slice(&grid[y * w..(y + 1) * w]);
        transform_1d(&line[..w], &mut out[..w]);
        grid[y * w..(y + 1) * w].copy_from_slice(&out[..w]);
    }
    grid
}

/// 1-D squared distance transform of sampled function `f` (lower envelope of parabolas).
fn transform_1d(f: &[u64], d: &mut [u64]) {
    let n = f.len();
    let finite: Vec<usize> = (0..n).filter(|&q| f[q] < u64::MAX / 4).collect();
    if finite.is_empty() {
        d.iter_mut().for_each(|v| *v = u64::MAX / 4);
        return;
    }
    let fv = |q: usize| f[q] as f64;
    let mut v: Vec<usize> = Vec::with_capacity(finite.len());
    let mut z: Vec<f64> = Vec::with_capacity(finite.len() + 1);
    for &q in &finite {
        loop {
            match v.last() {
                None => {
                    v.push(q);
                    z.push(f64::NEG_INFINITY);
                    break;
                }
                Some(&p) => {
                    let s = ((fv(q) + (q * q) as f64) - (fv(p) + (p * p) as f64))
                        / (2.0 * (q as f64 - p as f64));
                    if s <= *z.last().unwrap() {
                        v.pop();
                        z.pop();
                    } else {
                        v.push(q);
                        z.push(s);
                        break;
                    }
                }
            }
        }
    }
    let mut k = 0;
    for (q, out) in d.iter_mut().enumerate() {
        while k + 1 < v.len() && z[k + 1] < q as f64 {
            k += 1;
        }
        let p = v[k];
        let dq = q.abs_diff(p) as u64;
        *out = dq * dq + f[p];
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn distance_transform_matches_brute_force() {
        let (w, h) = (23, 17);
        let mut rng = bibo_core::rng::Rng::new(5);
        let sites: Vec<bool> = (0..w * h).map(|_| rng.chance(0.05)).collect();
        let d = squared_distance_transform(&sites, w, h);
        for (i, &got) in d.iter().enumerate() {
            let (x, y) = ((i % w) as i64, (i / w) as i64);
            let brute = (0..w * h)
                .filter(|&j| sites[j])
                .map(|j| {
                    let (sx, sy) = ((j % w) as i64, (j / w) as i64);
                    ((sx - x).pow(2) + (sy - y).pow(2)) as u64
                })
                .min()
                .unwrap_or(u64::MAX / 4);
            assert_eq!(got, brute, "pixel {x},{y}");
        }
    }
}
