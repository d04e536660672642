//! Transition discontinuity of generated motion, as the paper's ablation measures it: the
//! mean joint acceleration ā = E_j ‖p_j^{n+1} + p_j^{n−1} − 2 p_j^n‖ / t² at the first frame n
//! of each new chunk, with frame n−1 the latest earlier motion at that frame.

use bibo_core::skeleton::NUM_JOINTS;
use std::collections::BTreeMap;

/// One chunk of generated motion: its first frame's number and its frames.
#[derive(Debug, Clone, PartialEq)]
pub struct Chunk {
    /// Simulator frame of the chunk's first frame.
    pub start_frame: u32,
    /// Joint positions per frame.
    pub frames: Vec<[[f32; 3]; NUM_JOINTS]>,
}

/// Mean of ā over the chunk starts that have a frame before them and two frames of their own,
/// m/s²; `None` when no start qualifies. `fps` is the frame rate.
pub fn transition_discontinuity(chunks: &[Chunk], fps: f32) -> Option<f32> {
    let mut latest: BTreeMap<u32, [[f32; 3]; NUM_JOINTS]> = BTreeMap::new();
    let (mut sum, mut count) = (0.0f32, 0usize);
    for c in chunks {
        let before = c.start_frame.checked_sub(1).and_then(|n| latest.get(&n));
        if let (Some(prev), [first, second, ..]) = (before, c.frames.as_slice()) {
            let a: f32 = (0..NUM_JOINTS)
                .map(|j| {
                    let d: f32 = (0..3)
                        .map(|k| (second[j][k] + prev[j][k] - 2.0 * first[j][k]).powi(2))
                        .sum();
                    d.sqrt()
                })
                .sum::<f32>()
                / NUM_JOINTS as f32;
            sum += a * fps * fps;
            count += 1;
        }
        for (i, f) in c.frames.iter().enumerate() {
            latest.insert(c.start_frame + i as u32, *f);
        }
    }
    (count > 0).then(|| sum / count as f32)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(x: f32) -> [[f32; 3]; NUM_JOINTS] {
        [[x, 0.0, 1.0]; NUM_JOINTS]
    }

    fn chunk(start: u32, xs: &[f32]) -> Chunk {
        Chunk {
            start_frame: start,
            frames: xs.iter().map(|&x| at(x)).collect(),
        }
    }

    #[test]
    fn a_continuous_walk_has_no_discontinuity_and_a_jump_does() {
        // 0.05 m per frame, continued exactly by the second chunk.
        let smooth = [chunk(0, &[0.0, 0.05, 0.1]), chunk(3, &[0.15, 0.2, 0.25])];
        assert!(transition_discontinuity(&smooth, 20.0).unwrap().abs() < 1e-3);
        // The second chunk restarts 0.1 m back: |0.05 + 0.1 - 2*0.0| * 20^2 = 60 m/s^2.
        let jump = [chunk(0, &[0.0, 0.05, 0.1]), chunk(3, &[0.0, 0.05])];
        let a = transition_discontinuity(&jump, 20.0).unwrap();
        assert!((a - 60.0).abs() < 1e-3, "{a}");
    }

    #[test]
    fn a_chunk_overlapping_earlier_frames_is_measured_against_the_latest_motion() {
        // The second chunk replaces frames 2.. of the first; frame 1 is its predecessor.
        let c = [chunk(0, &[0.0, 0.05, 0.1, 0.15]), chunk(2, &[0.1, 0.15])];
        assert!(transition_discontinuity(&c, 20.0).unwrap().abs() < 1e-3);
        assert_eq!(transition_discontinuity(&c[..1], 20.0), None);
    }
}
