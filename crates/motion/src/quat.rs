//! Small f64 vector and quaternion helpers in HumanML3D's conventions: quaternions are
//! `[w, x, y, z]`, rotations act on column vectors, `qmul(a, b)` applies `b` first.

/// A 3-vector.
pub type V3 = [f64; 3];
/// A unit quaternion `[w, x, y, z]`.
pub type Quat = [f64; 4];

/// The identity rotation.
pub const IDENTITY: Quat = [1.0, 0.0, 0.0, 0.0];

/// `a + b`.
pub fn add(a: V3, b: V3) -> V3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

/// `a - b`.
pub fn sub(a: V3, b: V3) -> V3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

/// `a * s`.
pub fn scale(a: V3, s: f64) -> V3 {
    [a[0] * s, a[1] * s, a[2] * s]
}

/// Dot product.
pub fn dot(a: V3, b: V3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// Cross product.
pub fn cross(a: V3, b: V3) -> V3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// Euclidean length.
pub fn norm(a: V3) -> f64 {
    dot(a, a).sqrt()
}

/// `a` scaled to unit length (returned unchanged when it is zero).
pub fn normalize(a: V3) -> V3 {
    let n = norm(a);
    if n > 0.0 {
        scale(a, 1.0 / n)
    } else {
        a
    }
}

/// Linear interpolation `a + (b - a) t`.
pub fn lerp(a: V3, b: V3, t: f64) -> V3 {
    add(a, scale(sub(b, a), t))
}

/// Hamilton product: the rotation `b` followed by `a`.
pub fn qmul(a: Quat, b: Quat) -> Quat {
    [
        a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3],
        a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
        a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1],
        a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0],
    ]
}

/// The inverse of a unit quaternion (its conjugate).
pub fn qinv(q: Quat) -> Quat {
    [q[0], -q[1], -q[2], -q[3]]
}

/// Rotates `v` by the unit quaternion `q`.
pub fn qrot(q: Quat, v: V3) -> V3 {
    let u = [q[1], q[2], q[3]];
    let uv = cross(u, v);
    let uuv = cross(u, uv);
    add(v, scale(add(scale(uv, q[0]), uuv), 2.0))
}

/// The shortest rotation taking direction `v0` to direction `v1`.
///
/// Matches HumanML3D's `qbetween` (`w = |v0||v1| + v0·v1`, `xyz = v0 × v1`, normalised);
/// where the two are opposite that formula is 0/0, and this picks the half turn about +Y
/// (the only case the codec meets: horizontal facing directions).
pub fn qbetween(v0: V3, v1: V3) -> Quat {
    let c = cross(v0, v1);
    let w = (dot(v0, v0) * dot(v1, v1)).sqrt() + dot(v0, v1);
    let q = [w, c[0], c[1], c[2]];
    let n = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]).sqrt();
    if n < 1e-12 * (dot(v0, v0) * dot(v1, v1)).sqrt().max(1e-300) {
        return [0.0, 0.0, 1.0, 0.0];
    }
    [q[0] / n, q[1] / n, q[2] / n, q[3] / n]
}

/// Rotation about +Y (HumanML3D's up axis) by `angle` radians.
pub fn yaw_quat(angle: f64) -> Quat {
    [(angle * 0.5).cos(), 0.0, (angle * 0.5).sin(), 0.0]
}

/// Rotation about the unit `axis` by `angle` radians.
pub fn axis_angle(axis: V3, angle: f64) -> Quat {
    let s = (angle * 0.5).sin();
    [(angle * 0.5).cos(), axis[0] * s, axis[1] * s, axis[2] * s]
}

/// Four-component dot product (used for sign continuity).
pub fn qdot(a: Quat, b: Quat) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3]
}

/// The first two columns of the rotation matrix of `q` (the "continuous 6D" rotation
/// representation, column 0 then column 1, as HumanML3D's `quaternion_to_cont6d`).
pub fn cont6d(q: Quat) -> [f64; 6] {
    let [w, x, y, z] = q;
    let col0 = [
        1.0 - 2.0 * (y * y + z * z),
        2.0 * (x * y + w * z),
        2.0 * (x * z - w * y),
    ];
    let col1 = [
        2.0 * (x * y - w * z),
        1.0 - 2.0 * (x * x + z * z),
        2.0 * (y * z + w * x),
    ];
    [col0[0], col0[1], col0[2], col1[0], col1[1], col1[2]]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: V3, b: V3) -> bool {
        norm(sub(a, b)) < 1e-12
    }

    #[test]
    fn qbetween_maps_the_first_direction_onto_the_second() {
        let a = normalize([0.3, -0.2, 0.9]);
        let b = normalize([-0.5, 0.4, 0.1]);
        assert!(close(qrot(qbetween(a, b), a), b));
        // Opposite horizontal directions: the half turn about +Y.
        assert!(close(
            qrot(
                qbetween([0.0, 0.0, -1.0], [0.0, 0.0, 1.0]),
                [0.0, 0.0, -1.0]
            ),
            [0.0, 0.0, 1.0]
        ));
    }

    #[test]
    fn qmul_applies_the_right_factor_first() {
        let a = yaw_quat(0.7);
        let b = axis_angle([1.0, 0.0, 0.0], 0.4);
        let v = [0.1, 0.2, 0.3];
        assert!(close(qrot(qmul(a, b), v), qrot(a, qrot(b, v))));
        assert!(close(qrot(qinv(a), qrot(a, v)), v));
    }

    #[test]
    fn cont6d_holds_the_images_of_x_and_y() {
        let q = qmul(yaw_quat(0.3), axis_angle(normalize([1.0, 1.0, 0.0]), 1.1));
        let c = cont6d(q);
        assert!(close([c[0], c[1], c[2]], qrot(q, [1.0, 0.0, 0.0])));
        assert!(close([c[3], c[4], c[5]], qrot(q, [0.0, 1.0, 0.0])));
    }
}
