//! FABRIK on a shoulder–elbow–wrist chain with the shoulder fixed (paper D.5).
//!
//! Unlike textbook FABRIK, the target is the wrist itself: the wrist is placed at the
//! target, then backward and forward passes restore the segment lengths measured from the
//! input pose. The hand is then put a fixed distance beyond the wrist along the forearm.
//! An unreachable target gets the arm fully stretched and pointed at it. [`solve_hand`]
//! puts the hand on the target instead (for a hand that presses on something).

/// Vector helpers on `[f32; 3]` (also the knee placement of `root` and the lying pose of `lie`).
pub(crate) fn sub(a: [f32; 3], b: [f32; 3]) -> [f32; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

pub(crate) fn add_scaled(a: [f32; 3], d: [f32; 3], s: f32) -> [f32; 3] {
    [a[0] + d[0] * s, a[1] + d[1] * s, a[2] + d[2] * s]
}

pub(crate) fn norm(a: [f32; 3]) -> f32 {
    (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt()
}

pub(crate) fn cross(a: [f32; 3], b: [f32; 3]) -> [f32; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// `v` scaled to length 1, or `None` when it has next to none.
pub(crate) fn unit(v: [f32; 3]) -> Option<[f32; 3]> {
    let n = norm(v);
    (n > 1e-6).then(|| v.map(|c| c / n))
}

/// Distance between two points.
pub fn distance(a: [f32; 3], b: [f32; 3]) -> f32 {
    norm(sub(a, b))
}

/// The point `len` from `from` towards `to` (or `from` itself when they coincide).
fn towards(from: [f32; 3], to: [f32; 3], len: f32) -> [f32; 3] {
    let d = sub(to, from);
    let n = norm(d);
    if n < 1e-9 {
        from
    } else {
        add_scaled(from, d, len / n)
    }
}

/// Solver settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FabrikParams {
    /// Iteration cap (the paper: 50).
    pub max_iterations: usize,
    /// Wrist-to-target tolerance, metres (the paper: 1e-3).
    pub tolerance: f32,
    /// Distance of the hand beyond the wrist along the forearm, metres.
    pub hand_offset: f32,
}

impl Default for FabrikParams {
    fn default() -> Self {
        FabrikParams {
            max_iterations: 50,
            tolerance: 1e-3,
            hand_offset: bibo_core::skeleton::HAND_BEYOND_WRIST,
        }
    }
}

/// One arm's joints.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArmChain {
    /// The fixed root.
    pub shoulder: [f32; 3],
    /// The middle joint.
    pub elbow: [f32; 3],
    /// The end of the chain, which the target pulls.
    pub wrist: [f32; 3],
}

/// A solved arm.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Solution {
    /// The solved chain (shoulder unchanged).
    pub chain: ArmChain,
    /// The reconstructed hand point, `hand_offset` beyond the wrist along the forearm.
    pub hand: [f32; 3],
    /// Whether the target was within reach.
    pub reachable: bool,
    /// Passes used.
    pub iterations: usize,
}

/// The hand: `hand_offset` beyond the wrist along the forearm.
pub fn hand_point(c: ArmChain, p: &FabrikParams) -> [f32; 3] {
    let dir = sub(c.wrist, c.elbow);
    let n = norm(dir).max(1e-9);
    add_scaled(c.wrist, dir, p.hand_offset / n)
}

/// Solves the chain towards `target` for the wrist.
pub fn solve(arm: ArmChain, target: [f32; 3], p: &FabrikParams) -> Solution {
    let upper = distance(arm.shoulder, arm.elbow);
    let fore = distance(arm.elbow, arm.wrist);
    let hand = |c: &ArmChain| hand_point(*c, p);
    if distance(arm.shoulder, target) >= upper + fore {
        let elbow = towards(arm.shoulder, target, upper);
        let wrist = towards(arm.shoulder, target, upper + fore);
        let chain = ArmChain {
            shoulder: arm.shoulder,
            elbow,
            wrist,
        };
        return Solution {
            chain,
            hand: hand(&chain),
            reachable: false,
            iterations: 0,
        };
    }
    let mut c = arm;
    let mut iterations = 0;
    while iterations < p.max_iterations {
        iterations += 1;
        // Backward pass: wrist on the target, elbow back along the forearm.
        c.wrist = target;
        c.elbow = towards(c.wrist, c.elbow, fore);
        // Forward pass: shoulder fixed, elbow and wrist at their lengths again.
        c.elbow = towards(c.shoulder, c.elbow, upper);
        c.wrist = towards(c.elbow, c.wrist, fore);
        if distance(c.wrist, target) <= p.tolerance {
            break;
        }
    }
    Solution {
        chain: c,
        hand: hand(&c),
        reachable: true,
        iterations,
    }
}

/// Solves the chain so that the hand, `hand_offset` beyond the wrist along the forearm, is
/// on `target`: the hand continues the forearm, so it is the wrist of the same chain with
/// a forearm that much longer.
pub fn solve_hand(arm: ArmChain, target: [f32; 3], p: &FabrikParams) -> Solution {
    let fore = distance(arm.elbow, arm.wrist);
    let long = solve(
        ArmChain {
            wrist: hand_point(arm, p),
            ..arm
        },
        target,
        p,
    );
    Solution {
        chain: ArmChain {
            wrist: towards(long.chain.elbow, long.chain.wrist, fore),
            ..long.chain
        },
        hand: long.chain.wrist,
        ..long
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn arm() -> ArmChain {
        ArmChain {
            shoulder: [0.0, -0.2, 1.4],
            elbow: [0.0, -0.25, 1.12],
            wrist: [0.05, -0.25, 0.87],
        }
    }

    #[test]
    fn reachable_targets_are_met_with_segment_lengths_kept() {
        let a = arm();
        let (upper, fore) = (distance(a.shoulder, a.elbow), distance(a.elbow, a.wrist));
        for target in [[0.35, -0.3, 1.2], [0.2, -0.1, 1.0], [0.1, -0.45, 1.5]] {
            let s = solve(a, target, &FabrikParams::default());
            assert!(s.reachable);
            assert!(
                distance(s.chain.wrist, target) <= 1e-3,
                "{target:?}: {:?}",
                s.chain.wrist
            );
            assert_eq!(s.chain.shoulder, a.shoulder);
            assert!((distance(s.chain.shoulder, s.chain.elbow) - upper).abs() < 1e-4);
            assert!((distance(s.chain.elbow, s.chain.wrist) - fore).abs() < 1e-4);
            assert!((distance(s.hand, s.chain.wrist) - 0.08).abs() < 1e-4);
            assert!(s.iterations <= 50);
        }
    }

    #[test]
    fn unreachable_targets_stretch_the_arm_towards_them() {
        let a = arm();
        let target = [1.5, -0.2, 1.4];
        let s = solve(a, target, &FabrikParams::default());
        assert!(!s.reachable);
        let reach = distance(a.shoulder, a.elbow) + distance(a.elbow, a.wrist);
        assert!((distance(s.chain.shoulder, s.chain.wrist) - reach).abs() < 1e-4);
        // Shoulder, elbow, wrist and target on one line.
        let to_target = sub(target, a.shoulder);
        let to_wrist = sub(s.chain.wrist, a.shoulder);
        let cos =
            (to_target[0] * to_wrist[0] + to_target[1] * to_wrist[1] + to_target[2] * to_wrist[2])
                / (norm(to_target) * norm(to_wrist));
        assert!(cos > 0.9999, "{cos}");
        // The hand continues the forearm, so it is closer to the target than the wrist.
        assert!(distance(s.hand, target) < distance(s.chain.wrist, target));
    }
    #[test]
    fn a_hand_target_puts_the_hand_on_it_and_keeps_the_segments() {
        let a = arm();
        let (upper, fore) = (distance(a.shoulder, a.elbow), distance(a.elbow, a.wrist));
        let target = [0.3, -0.3, 1.0];
        let s = solve_hand(a, target, &FabrikParams::default());
        assert!(s.reachable);
        assert!(distance(s.hand, target) <= 1e-3, "{:?}", s.hand);
        assert!((distance(s.chain.shoulder, s.chain.elbow) - upper).abs() < 1e-4);
        assert!((distance(s.chain.elbow, s.chain.wrist) - fore).abs() < 1e-4);
        // The hand continues the forearm, 0.08 m past the wrist.
        let along = towards(s.chain.elbow, s.chain.wrist, fore + 0.08);
        assert!(distance(along, s.hand) < 1e-4);
        // The wrist stops short of the target by the hand.
        assert!((distance(s.chain.wrist, target) - 0.08).abs() < 2e-3);
    }
}
