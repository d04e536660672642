//! Keyframed scalar and vector tracks with minimum-jerk easing between keys, so every
//! channel starts and ends each transition with zero velocity and acceleration.

use crate::quat::{lerp, V3};

/// Minimum-jerk easing of `u ∈ [0, 1]`: `10u³ − 15u⁴ + 6u⁵`.
pub fn ease(u: f64) -> f64 {
    let u = u.clamp(0.0, 1.0);
    u * u * u * (10.0 + u * (-15.0 + 6.0 * u))
}

/// A value over time given by keys `(time s, value)`, held constant outside them.
#[derive(Debug, Clone)]
pub struct Track<T> {
    keys: Vec<(f64, T)>,
}

/// Values a [`Track`] can interpolate.
pub trait Blend: Copy {
    /// `a` towards `b` by `t ∈ [0, 1]`.
    fn blend(a: Self, b: Self, t: f64) -> Self;
}

impl Blend for f64 {
    fn blend(a: f64, b: f64, t: f64) -> f64 {
        a + (b - a) * t
    }
}

impl Blend for V3 {
    fn blend(a: V3, b: V3, t: f64) -> V3 {
        lerp(a, b, t)
    }
}

impl<T: Blend> Track<T> {
    /// A track holding `value` from time 0.
    pub fn constant(value: T) -> Track<T> {
        Track {
            keys: vec![(0.0, value)],
        }
    }

    /// Adds a key: the value eases to `value`, arriving at `time`, from the previous key.
    pub fn to(mut self, time: f64, value: T) -> Track<T> {
        self.push(time, value);
        self
    }

    /// Holds the last value until `time`.
    pub fn hold(self, time: f64) -> Track<T> {
        let last = self.keys.last().expect("tracks are never empty").1;
        self.to(time, last)
    }

    /// Adds a key in place.
    pub fn push(&mut self, time: f64, value: T) {
        let last = self.keys.last().map_or(f64::NEG_INFINITY, |k| k.0);
        self.keys.push((time.max(last), value));
    }

    /// Time of the last key.
    pub fn end(&self) -> f64 {
        self.keys.last().expect("tracks are never empty").0
    }

    /// The value at `time`.
    pub fn at(&self, time: f64) -> T {
        let first = self.keys[0];
        if time <= first.0 {
            return first.1;
        }
        for pair in self.keys.windows(2) {
            let ((t0, v0), (t1, v1)) = (pair[0], pair[1]);
            if time <= t1 {
                let u = if t1 > t0 {
                    (time - t0) / (t1 - t0)
                } else {
                    1.0
                };
                return T::blend(v0, v1, ease(u));
            }
        }
        self.keys.last().expect("tracks are never empty").1
    }
}
