//! Z-buffered software rasterisation of a scene: every box part of every object, the floor
//! polygon and the walls, flat-shaded by face normal in category colours, with dark outlines
//! where faces meet so boxes stay readable at small sizes.

use crate::camera::{add, dot, normalize, sub, wide, Camera, NEAR};
use crate::palette::{category_colour, shade, FLOOR_COLOUR, OUTLINE_DARKEN, WALL_COLOUR};
use crate::walk::{inside_polygon, segment_distance};
use bibo_core::scene::{Placement, Scene, SceneObject};
use image::{Rgb, RgbImage};

/// What a pixel of a [`View`] shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Surface {
    /// Nothing: the background.
    Empty,
    /// The floor.
    Floor,
    /// The wall along floor edge `i` (from corner `i` to corner `i + 1`).
    Wall(usize),
    /// The object with this id.
    Object(u32),
}

// Per-pixel surface codes: object ids as they are, the rest at the top of the range.
const EMPTY_CODE: u32 = u32::MAX;
const FLOOR_CODE: u32 = u32::MAX - 1;
const WALL_CODE_BASE: u32 = 0xFFFF_0000;

impl Surface {
    fn code(self) -> u32 {
        match self {
            Surface::Empty => EMPTY_CODE,
            Surface::Floor => FLOOR_CODE,
            Surface::Wall(i) => WALL_CODE_BASE + i as u32,
            Surface::Object(id) => id,
        }
    }

    fn from_code(code: u32) -> Self {
        match code {
            EMPTY_CODE => Surface::Empty,
            FLOOR_CODE => Surface::Floor,
            c if c >= WALL_CODE_BASE => Surface::Wall((c - WALL_CODE_BASE) as usize),
            id => Surface::Object(id),
        }
    }
}

/// What to draw.
#[derive(Debug, Clone, PartialEq)]
pub struct RenderOptions {
    /// Draw the floor polygon.
    pub floor: bool,
    /// Draw the walls: seen from inside the room all of them; from outside only those whose
    /// inner face looks at the camera, so the walls nearest an outside camera are culled.
    pub walls: bool,
    /// Draw only these objects (all when `None`).
    pub only: Option<Vec<u32>>,
    /// Darken the edges between faces.
    pub outlines: bool,
    /// Background colour.
    pub background: Rgb<u8>,
}

impl Default for RenderOptions {
    fn default() -> Self {
        Self {
            floor: true,
            walls: true,
            only: None,
            outlines: true,
            background: Rgb([255, 255, 255]),
        }
    }
}

/// A rendered image with its per-pixel surface and depth buffers.
#[derive(Debug, Clone)]
pub struct View {
    /// The camera it was rendered with.
    pub camera: Camera,
    /// The colour image.
    pub image: RgbImage,
    surface: Vec<u32>,
    depth: Vec<f32>,
}

impl View {
    /// What pixel `(x, y)` shows ([`Surface::Empty`] outside the image).
    pub fn surface_at(&self, x: u32, y: u32) -> Surface {
        self.index(x, y)
            .map_or(Surface::Empty, |i| Surface::from_code(self.surface[i]))
    }

    /// The id of the object at pixel `(x, y)`, if an object is there.
    pub fn object_at(&self, x: u32, y: u32) -> Option<u32> {
        match self.surface_at(x, y) {
            Surface::Object(id) => Some(id),
            _ => None,
        }
    }

    /// Depth at pixel `(x, y)`, m along the viewing direction; `None` for the background.
    pub fn depth_at(&self, x: u32, y: u32) -> Option<f64> {
        let d = self.depth[self.index(x, y)?];
        d.is_finite().then_some(d as f64)
    }

    /// The world point seen at the centre of pixel `(x, y)`, `None` for the background.
    pub fn world_at(&self, x: u32, y: u32) -> Option<[f64; 3]> {
        let d = self.depth_at(x, y)?;
        Some(self.camera.unproject(x as f64 + 0.5, y as f64 + 0.5, d))
    }

    /// Number of pixels showing object `id`.
    pub fn pixel_count(&self, id: u32) -> usize {
        self.surface.iter().filter(|&&c| c == id).count()
    }

    /// The per-pixel object ids, row-major; `None` where no object is.
    pub fn object_ids(&self) -> impl Iterator<Item = Option<u32>> + '_ {
        self.surface.iter().map(|&c| match Surface::from_code(c) {
            Surface::Object(id) => Some(id),
            _ => None,
        })
    }

    fn index(&self, x: u32, y: u32) -> Option<usize> {
        (x < self.camera.width && y < self.camera.height)
            .then(|| (y * self.camera.width + x) as usize)
    }
}

/// Renders `scene` through `camera`.
pub fn render(scene: &Scene, camera: &Camera, opts: &RenderOptions) -> View {
    let mut r = Raster::new(*camera);
    if opts.floor {
        let floor: Vec<[f64; 3]> = scene
            .floor
            .iter()
            .map(|p| [p[0] as f64, p[1] as f64, 0.0])
            .collect();
        for tri in triangulate(&scene.floor) {
            let [a, b, c] = tri.map(|k| floor[k]);
            r.triangle([a, b, c], [0.0, 0.0, 1.0], Surface::Floor, FLOOR_COLOUR);
        }
        r.end_face();
    }
    // From inside the room every wall is solid, both faces (an L-shaped room's inner corner
    // hides what is behind it). From outside, walls whose outer face looks at the camera are
    // cut away, and what hangs on them goes with them, so the room shows through.
    let inside = inside_polygon(&scene.floor, [camera.eye[0], camera.eye[1]]);
    let walls = wall_quads(scene);
    let cut: Vec<usize> = (0..walls.len())
        .filter(|&i| !inside && dot(sub(camera.eye, walls[i].0[0]), walls[i].1) <= 0.0)
        .collect();
    if opts.walls {
        for (i, (q, inward)) in walls.iter().enumerate() {
            if cut.contains(&i) {
                continue;
            }
            r.quad(*q, *inward, Surface::Wall(i), WALL_COLOUR);
            if inside {
                let back = [q[1], q[0], q[3], q[2]];
                r.quad(back, inward.map(|v| -v), Surface::Wall(i), WALL_COLOUR);
            }
        }
    }
    for o in &scene.objects {
        if opts.only.as_ref().is_some_and(|only| !only.contains(&o.id)) {
            continue;
        }
        if cut.iter().any(|&i| hangs_on(o, &walls[i].0)) {
            continue;
        }
        let colour = category_colour(&o.category);
        for part in &o.parts {
            for (quad, normal) in box_faces(&o.placement, part.center, part.size) {
                r.quad(quad, normal, Surface::Object(o.id), colour);
            }
        }
    }
    r.finish(opts)
}

/// Each wall as a quad along its floor edge (counter-clockwise seen from the room) and
/// its inward normal.
fn wall_quads(scene: &Scene) -> Vec<([[f64; 3]; 4], [f64; 3])> {
    let h = scene.wall_height as f64;
    let n = scene.floor.len();
    (0..n)
        .map(|i| {
            let (a, b) = (scene.floor[i], scene.floor[(i + 1) % n]);
            let (a, b) = ([a[0] as f64, a[1] as f64], [b[0] as f64, b[1] as f64]);
            let inward = normalize([-(b[1] - a[1]), b[0] - a[0], 0.0]);
            (
                [
                    [a[0], a[1], 0.0],
                    [b[0], b[1], 0.0],
                    [b[0], b[1], h],
                    [a[0], a[1], h],
                ],
                inward,
            )
        })
        .collect()
}

/// Whether an object hangs on a wall: it stands on nothing, its bottom is off the floor,
/// and its centre is within a hand's breadth of the wall.
fn hangs_on(o: &SceneObject, wall: &[[f64; 3]; 4]) -> bool {
    let c = o.center();
    o.parent.is_none()
        && o.placement.position[2] > HUNG_MIN_HEIGHT
        && segment_distance(
            [wall[0][0], wall[0][1]],
            [wall[1][0], wall[1][1]],
            [c[0] as f64, c[1] as f64],
        ) < HUNG_MAX_GAP
}

/// Lowest bottom of an object hung on a wall, m.
const HUNG_MIN_HEIGHT: f32 = 0.3;
/// Farthest a hung object's centre stands from its wall, m.
const HUNG_MAX_GAP: f64 = 0.3;

/// The world-space bounding-box corners of an object's parts (8 per part).
pub fn object_corners(o: &SceneObject) -> Vec<[f64; 3]> {
    o.parts
        .iter()
        .flat_map(|p| box_faces(&o.placement, p.center, p.size))
        .flat_map(|(q, _)| q)
        .collect()
}

/// The six faces of a box in the world, each as four corners (counter-clockwise seen from
/// outside) and its outward normal.
fn box_faces(pl: &Placement, center: [f32; 3], size: [f32; 3]) -> [([[f64; 3]; 4], [f64; 3]); 6] {
    let corner = |sx: f32, sy: f32, sz: f32| {
        wide(pl.to_world([
            center[0] + sx * size[0] / 2.0,
            center[1] + sy * size[1] / 2.0,
            center[2] + sz * size[2] / 2.0,
        ]))
    };
    let (s, c) = (pl.yaw as f64).sin_cos();
    let (fx, fy) = ([c, s, 0.0], [-s, c, 0.0]);
    let neg = |v: [f64; 3]| v.map(|x| -x);
    [
        (
            [
                corner(1., -1., -1.),
                corner(1., 1., -1.),
                corner(1., 1., 1.),
                corner(1., -1., 1.),
            ],
            fx,
        ),
        (
            [
                corner(-1., 1., -1.),
                corner(-1., -1., -1.),
                corner(-1., -1., 1.),
                corner(-1., 1., 1.),
            ],
            neg(fx),
        ),
        (
            [
                corner(1., 1., -1.),
                corner(-1., 1., -1.),
                corner(-1., 1., 1.),
                corner(1., 1., 1.),
            ],
            fy,
        ),
        (
            [
                corner(-1., -1., -1.),
                corner(1., -1., -1.),
                corner(1., -1., 1.),
                corner(-1., -1., 1.),
            ],
            neg(fy),
        ),
        (
            [
                corner(-1., -1., 1.),
                corner(1., -1., 1.),
                corner(1., 1., 1.),
                corner(-1., 1., 1.),
            ],
            [0., 0., 1.],
        ),
        (
            [
                corner(-1., 1., -1.),
                corner(1., 1., -1.),
                corner(1., -1., -1.),
                corner(-1., -1., -1.),
            ],
            [0., 0., -1.],
        ),
    ]
}

/// Ear-clipping triangulation of a simple polygon (either winding), as index triples.
pub(crate) fn triangulate(poly: &[[f32; 2]]) -> Vec<[usize; 3]> {
    let area2: f64 = (0..poly.len())
        .map(|i| {
            let (p, q) = (poly[i], poly[(i + 1) % poly.len()]);
            p[0] as f64 * q[1] as f64 - q[0] as f64 * p[1] as f64
        })
        .sum();
    let mut idx: Vec<usize> = (0..poly.len()).collect();
    if area2 < 0.0 {
        idx.reverse();
    }
    let pt = |i: usize| [poly[i][0] as f64, poly[i][1] as f64];
    let cross2 = |a: [f64; 2], b: [f64; 2], c: [f64; 2]| {
        (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
    };
    let mut out = Vec::new();
    while idx.len() > 3 {
        let n = idx.len();
        let ear = (0..n).find(|&k| {
            let (a, b, c) = (pt(idx[(k + n - 1) % n]), pt(idx[k]), pt(idx[(k + 1) % n]));
            cross2(a, b, c) > 1e-12
                && idx.iter().all(|&j| {
                    let p = pt(j);
                    p == a
                        || p == b
                        || p == c
                        || !(cross2(a, b, p) >= 0.0
                            && cross2(b, c, p) >= 0.0
                            && cross2(c, a, p) >= 0.0)
                })
        });
        // A degenerate polygon has no ear left; stop rather than loop.
        let Some(k) = ear else { break };
        out.push([idx[(k + n - 1) % n], idx[k], idx[(k + 1) % n]]);
        idx.remove(k);
    }
    if idx.len() == 3 {
        out.push([idx[0], idx[1], idx[2]]);
    }
    out
}

/// The frame buffers being drawn into.
struct Raster {
    camera: Camera,
    colour: Vec<Rgb<u8>>,
    surface: Vec<u32>,
    depth: Vec<f32>,
    /// Which face each pixel shows, for outlines.
    face: Vec<u32>,
    next_face: u32,
    light: [f64; 3],
}

impl Raster {
    fn new(camera: Camera) -> Self {
        let n = (camera.width * camera.height) as usize;
        Self {
            camera,
            colour: vec![Rgb([0, 0, 0]); n],
            surface: vec![EMPTY_CODE; n],
            depth: vec![f32::INFINITY; n],
            face: vec![u32::MAX; n],
            next_face: 0,
            // Light from above, over the camera's shoulder, so the faces it sees differ.
            light: normalize(add(
                [0.0, 0.0, 1.6],
                add(
                    camera.right.map(|v| -0.5 * v),
                    camera.forward.map(|v| -0.8 * v),
                ),
            )),
        }
    }

    fn quad(&mut self, q: [[f64; 3]; 4], normal: [f64; 3], surface: Surface, base: Rgb<u8>) {
        // Back faces are never visible for closed boxes and one-sided walls and floor.
        if dot(sub(self.camera.eye, q[0]), normal) <= 0.0 {
            return;
        }
        let colour = shade(base, dot(normal, self.light));
        self.fill(&[q[0], q[1], q[2]], surface, colour);
        self.fill(&[q[0], q[2], q[3]], surface, colour);
        self.end_face();
    }

    /// Starts a new face: pixels drawn from now on get a new face number.
    fn end_face(&mut self) {
        self.next_face += 1;
    }

    /// One triangle of a face drawn in several pieces (the floor); call `end_face` after.
    fn triangle(&mut self, t: [[f64; 3]; 3], normal: [f64; 3], surface: Surface, base: Rgb<u8>) {
        if dot(sub(self.camera.eye, t[0]), normal) > 0.0 {
            let colour = shade(base, dot(normal, self.light));
            self.fill(&t, surface, colour);
        }
    }

    /// Clips a world triangle at the near plane and fills what remains.
    fn fill(&mut self, t: &[[f64; 3]; 3], surface: Surface, colour: Rgb<u8>) {
        let cam: Vec<[f64; 3]> = t.iter().map(|&p| self.camera.to_camera(p)).collect();
        let mut poly: Vec<[f64; 3]> = Vec::with_capacity(4);
        for i in 0..3 {
            let (a, b) = (cam[i], cam[(i + 1) % 3]);
            if a[2] >= NEAR {
                poly.push(a);
            }
            if (a[2] >= NEAR) != (b[2] >= NEAR) {
                let s = (NEAR - a[2]) / (b[2] - a[2]);
                poly.push([a[0] + s * (b[0] - a[0]), a[1] + s * (b[1] - a[1]), NEAR]);
            }
        }
        if poly.len() < 3 {
            return;
        }
        let screen: Vec<(f64, f64, f64)> = poly
            .iter()
            .map(|&c| {
                let (x, y) = self.camera.camera_to_pixel(c);
                (x, y, 1.0 / c[2])
            })
            .collect();
        for k in 1..screen.len() - 1 {
            self.fill_screen([screen[0], screen[k], screen[k + 1]], surface, colour);
        }
    }

    /// Fills a screen triangle of `(x, y, 1/depth)` vertices, depth-tested per pixel centre.
    fn fill_screen(&mut self, v: [(f64, f64, f64); 3], surface: Surface, colour: Rgb<u8>) {
        let (w, h) = (self.camera.width as f64, self.camera.height as f64);
        let area = (v[1].0 - v[0].0) * (v[2].1 - v[0].1) - (v[1].1 - v[0].1) * (v[2].0 - v[0].0);
        if area.abs() < 1e-12 {
            return;
        }
        let x0 = v
            .iter()
            .map(|p| p.0)
            .fold(f64::INFINITY, f64::min)
            .floor()
            .max(0.0);
        let x1 = v
            .iter()
            .map(|p| p.0)
            .fold(f64::NEG_INFINITY, f64::max)
            .ceil()
            .min(w);
        let y0 = v
            .iter()
            .map(|p| p.1)
            .fold(f64::INFINITY, f64::min)
            .floor()
            .max(0.0);
        let y1 = v
            .iter()
            .map(|p| p.1)
            .fold(f64::NEG_INFINITY, f64::max)
            .ceil()
            .min(h);
        if x0 >= x1 || y0 >= y1 {
            return;
        }
        let code = surface.code();
        let width = self.camera.width as usize;
        let edge = |a: (f64, f64, f64), b: (f64, f64, f64), x: f64, y: f64| {
            (b.0 - a.0) * (y - a.1) - (b.1 - a.1) * (x - a.0)
        };
        for py in y0 as usize..y1 as usize {
            let y = py as f64 + 0.5;
            for px in x0 as usize..x1 as usize {
                let x = px as f64 + 0.5;
                let w0 = edge(v[1], v[2], x, y) / area;
                let w1 = edge(v[2], v[0], x, y) / area;
                let w2 = 1.0 - w0 - w1;
                // Top-left-ish rule by a tiny tolerance: shared edges leave no cracks.
                if w0 < -1e-9 || w1 < -1e-9 || w2 < -1e-9 {
                    continue;
                }
                let inv_depth = w0 * v[0].2 + w1 * v[1].2 + w2 * v[2].2;
                let depth = (1.0 / inv_depth) as f32;
                let i = py * width + px;
                if depth < self.depth[i] {
                    self.depth[i] = depth;
                    self.surface[i] = code;
                    self.colour[i] = colour;
                    self.face[i] = self.next_face;
                }
            }
        }
    }

    fn finish(self, opts: &RenderOptions) -> View {
        let (w, h) = (self.camera.width, self.camera.height);
        let mut image = RgbImage::from_pixel(w, h, opts.background);
        for (i, px) in image.pixels_mut().enumerate() {
            if self.surface[i] != EMPTY_CODE {
                *px = self.colour[i];
            }
        }
        if opts.outlines {
            let (wu, hu) = (w as usize, h as usize);
            for y in 0..hu {
                for x in 0..wu {
                    let i = y * wu + x;
                    let differs = |j: usize| {
                        self.face[j] != self.face[i]
                            && (self.surface[j] != EMPTY_CODE || self.surface[i] != EMPTY_CODE)
                    };
                    let edge = (x + 1 < wu && differs(i + 1)) || (y + 1 < hu && differs(i + wu));
                    // The floor's triangulation is one face; wall joints stay unmarked too
                    // except where they meet other surfaces.
                    if edge && self.surface[i] != EMPTY_CODE {
                        let p = image.get_pixel_mut(x as u32, y as u32);
                        *p = Rgb(p.0.map(|c| (c as f32 * OUTLINE_DARKEN) as u8));
                    }
                }
            }
        }
        View {
            camera: self.camera,
            image,
            surface: self.surface,
            depth: self.depth,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_l_shaped_floor_triangulates_into_its_area() {
        let l = [
            [0.0, 0.0],
            [4.0, 0.0],
            [4.0, 2.0],
            [2.0, 2.0],
            [2.0, 4.0],
            [0.0, 4.0],
        ];
        let tris = triangulate(&l);
        assert_eq!(tris.len(), 4);
        let area: f32 = tris
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|k| l[k]);
                ((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])).abs() / 2.0
            })
            .sum();
        assert!((area - 12.0).abs() < 1e-5, "area {area}");
    }
}
