//! Samples where the agent starts: inside the floor polygon, away from walls, and outside
//! every object's footprint padded by a margin, reproducibly from a seed.

use bibo_core::scene::Scene;

use crate::config::StartPose;
use crate::error::SimError;
use crate::scene_build::polygon_area;

/// How many candidate positions are tried before giving up.
const ATTEMPTS: usize = 10_000;

/// Clearance from the walls, metres (about the body's half width).
const WALL_CLEARANCE: f32 = 0.3;

/// A small deterministic generator (SplitMix64), so samples are the same on every platform.
struct SplitMix64(u64);

impl SplitMix64 {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1).
    fn unit(&mut self) -> f32 {
        (self.next_u64() >> 40) as f32 / (1u64 << 24) as f32
    }
}

/// Samples a start pose from `seed`: a floor point at least `padding` metres outside every
/// object's footprint and clear of the walls, with a uniformly random facing.
pub fn sample_start_pose(scene: &Scene, seed: u64, padding: f32) -> Result<StartPose, SimError> {
    crate::scene_build::validate_scene(scene)?;
    let (mut lo, mut hi) = ([f32::MAX; 2], [f32::MIN; 2]);
    for p in &scene.floor {
        for a in 0..2 {
            lo[a] = lo[a].min(p[a]);
            hi[a] = hi[a].max(p[a]);
        }
    }
    let mut rng = SplitMix64(seed);
    for _ in 0..ATTEMPTS {
        let p = [
            lo[0] + rng.unit() * (hi[0] - lo[0]),
            lo[1] + rng.unit() * (hi[1] - lo[1]),
        ];
        let yaw = (rng.unit() * 2.0 - 1.0) * std::f32::consts::PI;
        if is_free(scene, p, padding) {
            return Ok(StartPose { position: p, yaw });
        }
    }
    Err(SimError::NoFreeStartPose {
        scene: scene.name.clone(),
        attempts: ATTEMPTS,
    })
}

/// Whether a floor point is inside the room, clear of the walls and of padded footprints.
pub fn is_free(scene: &Scene, p: [f32; 2], padding: f32) -> bool {
    if !inside_polygon(&scene.floor, p) || distance_to_boundary(&scene.floor, p) < WALL_CLEARANCE {
        return false;
    }
    scene.objects.iter().all(|o| {
        let local = o.placement.to_local([p[0], p[1], 0.0]);
        local[0].abs() > o.size[0] / 2.0 + padding || local[1].abs() > o.size[1] / 2.0 + padding
    })
}

/// Even-odd point-in-polygon test.
fn inside_polygon(poly: &[[f32; 2]], p: [f32; 2]) -> bool {
    let mut inside = false;
    let n = poly.len();
    for i in 0..n {
        let (a, b) = (poly[i], poly[(i + n - 1) % n]);
        if (a[1] > p[1]) != (b[1] > p[1]) {
            let x = a[0] + (p[1] - a[1]) / (b[1] - a[1]) * (b[0] - a[0]);
            if p[0] < x {
                inside = !inside;
            }
        }
    }
    inside && polygon_area(poly) != 0.0
}

/// Distance from a point to the nearest polygon edge.
fn distance_to_boundary(poly: &[[f32; 2]], p: [f32; 2]) -> f32 {
    let n = poly.len();
    (0..n)
        .map(|i| {
            let (a, b) = (poly[i], poly[(i + 1) % n]);
            let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
            let len2 = dx * dx + dy * dy;
            let t = if len2 > 0.0 {
                (((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / len2).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let (cx, cy) = (a[0] + t * dx - p[0], a[1] + t * dy - p[1]);
            (cx * cx + cy * cy).sqrt()
        })
        .fold(f32::MAX, f32::min)
}
