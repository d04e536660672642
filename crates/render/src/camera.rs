//! A pinhole camera in the Z-up world: where a world point lands in the image, and the
//! world point behind a pixel at a given depth.

/// Nearest depth a camera sees, m; geometry closer than this is clipped.
pub const NEAR: f64 = 0.02;

/// A pinhole camera. Pixel (0, 0) is the top-left corner of the image; pixel centres are at
/// half-integer coordinates. Depth is the distance along the viewing direction, not along
/// the ray.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    /// Eye position in the world, m.
    pub eye: [f64; 3],
    /// Unit viewing direction.
    pub forward: [f64; 3],
    /// Unit image-right direction, perpendicular to `forward`.
    pub right: [f64; 3],
    /// Unit image-up direction, perpendicular to `forward` and `right`.
    pub up: [f64; 3],
    /// Vertical field of view, radians.
    pub fov_y: f64,
    /// Image width, pixels.
    pub width: u32,
    /// Image height, pixels.
    pub height: u32,
}

impl Camera {
    /// A camera at `eye` looking at `target`, its image upright (world +Z up on screen).
    /// Looking straight down, image-up is world +X.
    pub fn look_at(
        eye: [f64; 3],
        target: [f64; 3],
        fov_y_deg: f64,
        width: u32,
        height: u32,
    ) -> Self {
        let forward = normalize(sub(target, eye));
        let mut right = cross(forward, [0.0, 0.0, 1.0]);
        if norm(right) < 1e-9 {
            right = cross(forward, [1.0, 0.0, 0.0]);
        }
        let right = normalize(right);
        let up = cross(right, forward);
        Self {
            eye,
            forward,
            right,
            up,
            fov_y: fov_y_deg.to_radians(),
            width,
            height,
        }
    }

    /// A camera at `eye` looking along world yaw `yaw` (radians about +Z, 0 = +X), tilted
    /// down by `depression` radians.
    pub fn from_angles(
        eye: [f64; 3],
        yaw: f64,
        depression: f64,
        fov_y_deg: f64,
        width: u32,
        height: u32,
    ) -> Self {
        let (sy, cy) = yaw.sin_cos();
        let (sp, cp) = depression.sin_cos();
        let target = add(eye, [cy * cp, sy * cp, -sp]);
        Self::look_at(eye, target, fov_y_deg, width, height)
    }

    /// Focal length in pixels.
    pub fn focal(&self) -> f64 {
        self.height as f64 / 2.0 / (self.fov_y / 2.0).tan()
    }

    /// A world point in camera coordinates: (right, up, depth).
    pub fn to_camera(&self, p: [f64; 3]) -> [f64; 3] {
        let d = sub(p, self.eye);
        [dot(d, self.right), dot(d, self.up), dot(d, self.forward)]
    }

    /// Camera coordinates back in the world.
    pub fn to_world(&self, c: [f64; 3]) -> [f64; 3] {
        std::array::from_fn(|k| {
            self.eye[k] + c[0] * self.right[k] + c[1] * self.up[k] + c[2] * self.forward[k]
        })
    }

    /// Where a world point lands: `(x, y, depth)` in pixels and metres, `None` when it lies
    /// behind the near plane. Points outside the image are still returned; see
    /// [`Camera::in_image`].
    pub fn project(&self, world: [f64; 3]) -> Option<(f64, f64, f64)> {
        let c = self.to_camera(world);
        (c[2] >= NEAR).then(|| {
            let (x, y) = self.camera_to_pixel(c);
            (x, y, c[2])
        })
    }

    /// Pixel coordinates of a point in camera coordinates (depth must be positive).
    pub fn camera_to_pixel(&self, c: [f64; 3]) -> (f64, f64) {
        let f = self.focal();
        (
            self.width as f64 / 2.0 + f * c[0] / c[2],
            self.height as f64 / 2.0 - f * c[1] / c[2],
        )
    }

    /// The world point seen at pixel `(x, y)` at `depth` metres.
    pub fn unproject(&self, x: f64, y: f64, depth: f64) -> [f64; 3] {
        let f = self.focal();
        let cx = (x - self.width as f64 / 2.0) / f * depth;
        let cy = (self.height as f64 / 2.0 - y) / f * depth;
        self.to_world([cx, cy, depth])
    }

    /// Whether pixel coordinates fall inside the image.
    pub fn in_image(&self, x: f64, y: f64) -> bool {
        x >= 0.0 && y >= 0.0 && x < self.width as f64 && y < self.height as f64
    }
}

pub(crate) fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

pub(crate) fn add(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

pub(crate) fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

pub(crate) fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

pub(crate) fn norm(a: [f64; 3]) -> f64 {
    dot(a, a).sqrt()
}

pub(crate) fn normalize(a: [f64; 3]) -> [f64; 3] {
    let n = norm(a).max(1e-12);
    [a[0] / n, a[1] / n, a[2] / n]
}

/// An `f32` point widened to `f64`.
pub(crate) fn wide(p: [f32; 3]) -> [f64; 3] {
    p.map(f64::from)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn project_and_unproject_round_trip() {
        let cam = Camera::look_at([1.0, -2.0, 2.0], [0.0, 1.0, 0.5], 75.0, 512, 384);
        let p = [0.3, 0.7, 0.9];
        let (x, y, d) = cam.project(p).unwrap();
        let back = cam.unproject(x, y, d);
        for k in 0..3 {
            assert!((back[k] - p[k]).abs() < 1e-9, "{back:?} vs {p:?}");
        }
        // The look-at target is the image centre.
        let (cx, cy, _) = cam.project([0.0, 1.0, 0.5]).unwrap();
        assert!((cx - 256.0).abs() < 1e-9 && (cy - 192.0).abs() < 1e-9);
    }

    #[test]
    fn points_behind_the_camera_do_not_project() {
        let cam = Camera::from_angles([0.0, 0.0, 1.0], 0.0, 0.0, 60.0, 100, 100);
        assert!(cam.project([-1.0, 0.0, 1.0]).is_none());
        // Up in the world is up in the image; +Y (left of a camera looking along +X) is left.
        let (_, y_high, _) = cam.project([2.0, 0.0, 1.5]).unwrap();
        let (x_left, _, _) = cam.project([2.0, 0.5, 1.0]).unwrap();
        assert!(y_high < 50.0 && x_left < 50.0);
    }
}
