//! The key-joint grid's geometry without a renderer: an orthographic view of the object from
//! the agent's stand point at the renderer's 30° depression, the 8×8 [`GridLabel`] grid over
//! the object's projected bounding box, and cell ↔ surface point by casting view rays onto the
//! object's parts. The offline planner picks cells with [`ObjectGrid::label_of`]; the pipeline
//! turns any backend's cell back into a point with [`ObjectGrid::cell_point`].

use bibo_core::labels::GridLabel;
use bibo_core::scene::SceneObject;
use bibo_state_machine::geometry::{local_boxes, nearest_on_boxes as nearest_on};

/// Depression of the view, as the renderer's cameras (30° down).
const DEPRESSION: f32 = std::f32::consts::FRAC_PI_6;

fn dot(a: [f32; 3], b: [f32; 3]) -> f32 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn add(a: [f32; 3], b: [f32; 3], s: f32) -> [f32; 3] {
    [a[0] + s * b[0], a[1] + s * b[1], a[2] + s * b[2]]
}

/// Entry distance of the ray `o + t d` into the box, if it hits it at `t ≥ 0`.
fn ray_box(o: [f32; 3], d: [f32; 3], (lo, hi): ([f32; 3], [f32; 3])) -> Option<f32> {
    let (mut t0, mut t1) = (0.0f32, f32::INFINITY);
    for k in 0..3 {
        if d[k].abs() < 1e-9 {
            if o[k] < lo[k] || o[k] > hi[k] {
                return None;
            }
            continue;
        }
        let (a, b) = ((lo[k] - o[k]) / d[k], (hi[k] - o[k]) / d[k]);
        t0 = t0.max(a.min(b));
        t1 = t1.min(a.max(b));
    }
    (t0 <= t1).then_some(t0)
}

/// The grid over one object as seen from a stand point.
#[derive(Debug, Clone)]
pub struct ObjectGrid<'o> {
    object: &'o SceneObject,
    boxes: Vec<([f32; 3], [f32; 3])>,
    /// Floor view direction, object frame (from the viewer towards the object).
    view: [f32; 2],
    ray: [f32; 3],
    right: [f32; 3],
    up: [f32; 3],
    /// Centre of the bounding box, object frame; screen coordinates are relative to it.
    center: [f32; 3],
    across: (f32, f32),
    height: (f32, f32),
}

impl<'o> ObjectGrid<'o> {
    /// The grid over `object` viewed from the world floor point `stand`.
    pub fn new(object: &'o SceneObject, stand: [f32; 2]) -> Self {
        let local = object.placement.to_local([stand[0], stand[1], 0.0]);
        let n = local[0].hypot(local[1]);
        // From the stand point towards the object; straight at its front when on top of it.
        let view = if n > 1e-4 {
            [-local[0] / n, -local[1] / n]
        } else {
            [-1.0, 0.0]
        };
        let (s, c) = DEPRESSION.sin_cos();
        let ray = [view[0] * c, view[1] * c, -s];
        let right = [view[1], -view[0], 0.0];
        // up = right × ray
        let up = [
            right[1] * ray[2] - right[2] * ray[1],
            right[2] * ray[0] - right[0] * ray[2],
            right[0] * ray[1] - right[1] * ray[0],
        ];
        let center = [0.0, 0.0, object.size[2] / 2.0];
        let [sx, sy, sz] = object.size;
        let mut across = (f32::INFINITY, f32::NEG_INFINITY);
        let mut height = (f32::INFINITY, f32::NEG_INFINITY);
        for x in [-sx / 2.0, sx / 2.0] {
            for y in [-sy / 2.0, sy / 2.0] {
                for z in [0.0, sz] {
                    let q = [x - center[0], y - center[1], z - center[2]];
                    let (a, b) = (dot(q, right), dot(q, up));
                    across = (across.0.min(a), across.1.max(a));
                    height = (height.0.min(b), height.1.max(b));
                }
            }
        }
        ObjectGrid {
            object,
            boxes: local_boxes(object),
            view,
            ray,
            right,
            up,
            center,
            across,
            height,
        }
    }

    /// The floor view direction in the world (from the viewer into the image).
    pub fn view_world(&self) -> [f32; 2] {
        let (s, c) = self.object.placement.yaw.sin_cos();
        let v = self.view;
        [c * v[0] - s * v[1], s * v[0] + c * v[1]]
    }

    /// The cell a world point falls in.
    pub fn label_of(&self, world: [f32; 3]) -> GridLabel {
        let p = self.object.placement.to_local(world);
        let q = [
            p[0] - self.center[0],
            p[1] - self.center[1],
            p[2] - self.center[2],
        ];
        let frac = |v: f32, (lo, hi): (f32, f32)| {
            if hi - lo < 1e-6 {
                0.5
            } else {
                (v - lo) / (hi - lo)
            }
        };
        GridLabel::nearest([
            frac(dot(q, self.right), self.across),
            1.0 - frac(dot(q, self.up), self.height),
        ])
    }

    /// The object-frame point a cell centre's view ray first hits on the parts (or, when it
    /// misses them, the parts' point nearest to the cell centre on the view plane).
    fn local_cell_point(&self, label: GridLabel) -> [f32; 3] {
        let [fa, fd] = label.fraction();
        let a = self.across.0 + fa * (self.across.1 - self.across.0);
        let b = self.height.1 - fd * (self.height.1 - self.height.0);
        let on_plane = add(add(self.center, self.right, a), self.up, b);
        let back = 20.0;
        let origin = add(on_plane, self.ray, -back);
        self.boxes
            .iter()
            .filter_map(|&bx| ray_box(origin, self.ray, bx))
            .min_by(f32::total_cmp)
            .map(|t| add(origin, self.ray, t))
            .unwrap_or_else(|| nearest_on(&self.boxes, on_plane))
    }

    /// The world point on the object's surface a cell means.
    pub fn cell_point(&self, label: GridLabel) -> [f32; 3] {
        self.object.placement.to_world(self.local_cell_point(label))
    }

    /// The outward unit normal of the object's surface at (or nearest to) a world point, and
    /// the unit vector from the point to the object's centre, both in the world.
    pub fn normal_and_inward(&self, world: [f32; 3]) -> ([f32; 3], [f32; 3]) {
        let p = self.object.placement.to_local(world);
        let on = nearest_on(&self.boxes, p);
        // The face of the nearest box the point lies closest to.
        let (lo, hi) = self
            .boxes
            .iter()
            .copied()
            .min_by(|x, y| {
                let d = |(lo, hi): ([f32; 3], [f32; 3])| {
                    (0..3)
                        .map(|k| (lo[k] - on[k]).max(on[k] - hi[k]).max(0.0).powi(2))
                        .sum::<f32>()
                };
                d(*x).total_cmp(&d(*y))
            })
            .unwrap_or(([0.0; 3], [0.0; 3]));
        let mut best = (f32::INFINITY, [0.0f32, 0.0, 1.0]);
        for k in 0..3 {
            for (face, sign) in [(lo[k], -1.0f32), (hi[k], 1.0)] {
                let d = (on[k] - face).abs();
                if d < best.0 {
                    let mut n = [0.0; 3];
                    n[k] = sign;
                    best = (d, n);
                }
            }
        }
        let rotate = |v: [f32; 3]| {
            let (s, c) = self.object.placement.yaw.sin_cos();
            [c * v[0] - s * v[1], s * v[0] + c * v[1], v[2]]
        };
        let inward = {
            let d = [
                self.center[0] - on[0],
                self.center[1] - on[1],
                self.center[2] - on[2],
            ];
            let n = dot(d, d).sqrt();
            if n < 1e-6 {
                [0.0, 0.0, -1.0]
            } else {
                [d[0] / n, d[1] / n, d[2] / n]
            }
        };
        (rotate(best.1), rotate(inward))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use bibo_core::scene::{BoxPart, Placement};

    /// A 1 m wide, 0.6 m deep sofa-like object: a seat and a back at its rear, turned 90°.
    fn sofa() -> SceneObject {
        SceneObject {
            id: 3,
            name: "sofa1".into(),
            category: "sofa".into(),
            placement: Placement {
                position: [2.0, 1.0, 0.0],
                yaw: std::f32::consts::FRAC_PI_2,
            },
            size: [0.6, 1.0, 0.9],
            parts: vec![
                BoxPart {
                    name: "seat".into(),
                    center: [0.05, 0.0, 0.225],
                    size: [0.5, 1.0, 0.45],
                },
                BoxPart {
                    name: "back".into(),
                    center: [-0.25, 0.0, 0.45],
                    size: [0.1, 1.0, 0.9],
                },
            ],
            dynamic: false,
            parent: None,
        }
    }

    #[test]
    fn a_cell_picked_for_a_seat_point_resolves_onto_the_seat_top() {
        let s = sofa();
        // Standing 1 m in front of it (its +X is world +Y).
        let stand = [2.0, 2.0];
        let grid = ObjectGrid::new(&s, stand);
        let seat_top = s.placement.to_world([0.05, 0.0, 0.45]);
        let label = grid.label_of(seat_top);
        let p = s.placement.to_local(grid.cell_point(label));
        assert!((p[2] - 0.45).abs() < 1e-4, "on the seat's top: {p:?}");
        assert!(p[0] > -0.2 && p[0] < 0.3 && p[1].abs() < 0.13, "{p:?}");
        let (normal, inward) = grid.normal_and_inward(grid.cell_point(label));
        assert!((normal[2] - 1.0).abs() < 1e-5, "{normal:?}");
        assert!((dot(inward, inward) - 1.0).abs() < 1e-4, "{inward:?}");
        // The view runs from the stand point towards the object: world -Y.
        let v = grid.view_world();
        assert!((v[1] + 1.0).abs() < 1e-5 && v[0].abs() < 1e-5, "{v:?}");
    }

    #[test]
    fn top_row_hits_the_back_and_corners_map_to_corner_cells() {
        let s = sofa();
        let grid = ObjectGrid::new(&s, [2.0, 2.0]);
        // The top middle cells' rays hit the backrest (x near -0.2, high up).
        let p = s
            .placement
            .to_local(grid.cell_point(GridLabel::new(4).unwrap()));
        assert!(p[2] > 0.6, "{p:?}");
        // Facing the sofa, the viewer's right is the sofa's own left (+Y).
        let right_end = s.placement.to_world([0.3, 0.5, 0.0]);
        assert_eq!(grid.label_of(right_end).row_column().1, 7);
    }
}
