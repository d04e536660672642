//! Root refinement towards a pelvis target: the chunk is moved on the floor, from none at
//! its first frame to the full offset at its last, so that the pelvis ends on the target.
//!
//! Why: the shipped executor sits down about 0.4 m behind its hips target whatever the
//! target (`bibo online sit`), so the humanoid sat on the seat's back or climbed the sofa.
//! The target is the pelvis at a chunk's last frame (the executor's training convention),
//! which is where the offset is full; the ramp keeps the chunk continuous with the motion
//! already executed.

/// Moves `frames` frames of `joints` joints (`positions`, row-major xyz) on the floor so the
/// pelvis (joint 0) of the last frame lies at `target`; the offset is capped at `max_shift`
/// metres. Returns the offset applied.
pub fn shift_to_pelvis_target(
    positions: &mut [f32],
    frames: usize,
    joints: usize,
    target: [f32; 2],
    max_shift: f32,
) -> [f32; 2] {
    let stride = joints * 3;
    if frames < 2 || positions.len() < frames * stride {
        return [0.0, 0.0];
    }
    let last = (frames - 1) * stride;
    let mut offset = [target[0] - positions[last], target[1] - positions[last + 1]];
    let length = offset[0].hypot(offset[1]);
    if length > max_shift {
        let scale = max_shift / length;
        offset = [offset[0] * scale, offset[1] * scale];
    }
    for f in 0..frames {
        let t = f as f32 / (frames - 1) as f32;
        let w = t * t * (3.0 - 2.0 * t);
        for j in 0..joints {
            let at = f * stride + j * 3;
            positions[at] += w * offset[0];
            positions[at + 1] += w * offset[1];
        }
    }
    offset
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two joints per frame, the pelvis walking back along −X from the origin.
    fn chunk(frames: usize) -> Vec<f32> {
        (0..frames)
            .flat_map(|f| {
                let x = -0.02 * f as f32;
                [x, 0.0, 0.9, x, 0.1, 1.4]
            })
            .collect()
    }

    #[test]
    fn the_last_pelvis_lands_on_the_target_and_the_first_frame_stays() {
        let mut p = chunk(40);
        let before = p.clone();
        let offset = shift_to_pelvis_target(&mut p, 40, 2, [-0.4, 0.1], 1.0);
        let last = 39 * 6;
        assert!((p[last] + 0.4).abs() < 1e-5 && (p[last + 1] - 0.1).abs() < 1e-5);
        assert!((offset[0] - 0.38).abs() < 1e-5, "{offset:?}");
        assert_eq!(&p[..6], &before[..6], "frame 0 joins the executed motion");
        // Every joint moves with the pelvis; heights are untouched.
        assert!((p[last + 3] - p[last] - (before[last + 3] - before[last])).abs() < 1e-6);
        assert_eq!(p[last + 5], before[last + 5]);
    }

    #[test]
    fn the_offset_is_capped_and_ramps_monotonically() {
        let mut p = chunk(40);
        let offset = shift_to_pelvis_target(&mut p, 40, 2, [5.0, 0.0], 0.5);
        assert!((offset[0] - 0.5).abs() < 1e-6 && offset[1].abs() < 1e-6);
        let shifts: Vec<f32> = (0..40).map(|f| p[f * 6] + 0.02 * f as f32).collect();
        assert!(shifts.windows(2).all(|w| w[1] >= w[0] - 1e-6), "{shifts:?}");
    }
}
