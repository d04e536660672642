//! The bird's-eye map of the pose-reasoning stages (appendix C.2): walkable floor and
//! obstacles from the floor polygon and object footprints, numbered object markers (the
//! target red, others blue), candidate standing points at growing distances from the anchor
//! along a chosen direction, and candidate facing arrows around a standing point.

use crate::draw::{arrow, disc, line, numbered_disc, rect};
use crate::labels::object_number;
use crate::palette::{BLACK, BLUE, GREEN, RED, WHITE};
use crate::views::{direction_markers, MARKER_CLEARANCE, MARKER_DISTANCE};
use crate::walk::{blocks_walking, footprint_distance, inside_polygon, is_free};
use crate::RenderError;
use bibo_core::scene::Scene;
use image::{Rgb, RgbImage};

/// Distance of the first standing point from the anchor's footprint, m (the paper's 0.5 m).
pub const FIRST_DISTANCE: f64 = 0.5;
/// Spacing of the standing points, m (the paper's 1 m).
pub const DISTANCE_STEP: f64 = 1.0;
/// Number of facing arrows, 45° apart.
pub const FACING_ARROWS: u32 = 8;

const OUTSIDE: Rgb<u8> = Rgb([255, 255, 255]);
const WALKABLE: Rgb<u8> = Rgb([226, 236, 222]);
const OBSTACLE: Rgb<u8> = Rgb([150, 150, 150]);
const AGENT: Rgb<u8> = Rgb([240, 140, 20]);
const MARGIN_PX: f64 = 28.0;

/// What to draw on the map.
#[derive(Debug, Clone, PartialEq)]
pub struct BirdsEyeOptions {
    /// The larger image side, pixels.
    pub size: u32,
    /// The target object, drawn red.
    pub target: Option<u32>,
    /// The anchor the standing points are measured from.
    pub anchor: Option<u32>,
    /// Direction label (1–8, see [`crate::DIRECTION_NAMES`]) along which to place the
    /// standing points; needs `anchor`.
    pub direction: Option<u32>,
    /// Farthest standing point from the anchor's footprint, m.
    pub max_distance: f64,
    /// Where the facing arrows start (a chosen standing point), world floor frame.
    pub standing: Option<[f64; 2]>,
    /// The agent's position and yaw (radians), drawn as an orange disc with a heading.
    pub agent: Option<([f64; 2], f64)>,
}

impl Default for BirdsEyeOptions {
    fn default() -> Self {
        Self {
            size: 512,
            target: None,
            anchor: None,
            direction: None,
            max_distance: 6.0,
            standing: None,
            agent: None,
        }
    }
}

/// A numbered object marker on the map.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MapLabel {
    /// The number drawn (see [`object_number`]).
    pub number: u32,
    /// The object's id.
    pub object_id: u32,
    /// Marker pixel.
    pub pixel: (f64, f64),
}

/// A candidate standing point at a distance from the anchor.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DistanceLabel {
    /// Label drawn, 1 upwards.
    pub label: u32,
    /// Distance from the anchor's footprint, m.
    pub distance: f64,
    /// The point on the floor, world frame.
    pub world: [f64; 2],
    /// Marker pixel.
    pub pixel: (f64, f64),
}

/// A candidate facing direction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FacingArrow {
    /// Label drawn, 1–8; 1 faces the target (or the anchor), then counter-clockwise.
    pub label: u32,
    /// World yaw of the direction, radians.
    pub yaw: f64,
    /// Angle from arrow 1, degrees counter-clockwise (0, 45, ... 315).
    pub relative_deg: f64,
    /// Pixel of the arrow's label.
    pub pixel: (f64, f64),
}

/// The drawn map and what each of its labels means.
#[derive(Debug, Clone)]
pub struct BirdsEyeMap {
    /// The picture.
    pub image: RgbImage,
    /// Pixels per metre.
    pub pixels_per_metre: f64,
    /// World point at the image's left edge (x) and bottom edge (y), m.
    pub origin: [f64; 2],
    /// Object markers.
    pub object_labels: Vec<MapLabel>,
    /// Standing points, nearest first.
    pub distance_labels: Vec<DistanceLabel>,
    /// Facing arrows.
    pub facing_arrows: Vec<FacingArrow>,
}

impl BirdsEyeMap {
    /// Pixel of a world floor point (+X right, +Y up).
    pub fn to_pixel(&self, p: [f64; 2]) -> (f64, f64) {
        Frame {
            origin: self.origin,
            ppm: self.pixels_per_metre,
            height: self.image.height(),
        }
        .to_pixel(p)
    }

    /// World floor point at a pixel.
    pub fn to_world(&self, x: f64, y: f64) -> [f64; 2] {
        Frame {
            origin: self.origin,
            ppm: self.pixels_per_metre,
            height: self.image.height(),
        }
        .to_world(x, y)
    }

    /// The world point of a distance label.
    pub fn distance_point(&self, label: u32) -> Option<[f64; 2]> {
        self.distance_labels
            .iter()
            .find(|d| d.label == label)
            .map(|d| d.world)
    }

    /// The world yaw of a facing arrow.
    pub fn facing_yaw(&self, label: u32) -> Option<f64> {
        self.facing_arrows
            .iter()
            .find(|a| a.label == label)
            .map(|a| a.yaw)
    }
}

#[derive(Clone, Copy)]
struct Frame {
    origin: [f64; 2],
    ppm: f64,
    height: u32,
}

impl Frame {
    fn to_pixel(self, p: [f64; 2]) -> (f64, f64) {
        (
            (p[0] - self.origin[0]) * self.ppm,
            self.height as f64 - (p[1] - self.origin[1]) * self.ppm,
        )
    }

    fn to_world(self, x: f64, y: f64) -> [f64; 2] {
        [
            self.origin[0] + x / self.ppm,
            self.origin[1] + (self.height as f64 - y) / self.ppm,
        ]
    }
}

/// Draws the bird's-eye map of `scene`.
pub fn birds_eye(scene: &Scene, opts: &BirdsEyeOptions) -> Result<BirdsEyeMap, RenderError> {
    let (lo, hi) = scene.floor_bounds().ok_or(RenderError::EmptyFloor)?;
    let (dx, dy) = ((hi[0] - lo[0]) as f64, (hi[1] - lo[1]) as f64);
    let inner = opts.size as f64 - 2.0 * MARGIN_PX;
    let ppm = (inner / dx.max(dy)).max(1.0);
    let (w, h) = (
        (dx * ppm + 2.0 * MARGIN_PX).ceil() as u32,
        (dy * ppm + 2.0 * MARGIN_PX).ceil() as u32,
    );
    let frame = Frame {
        origin: [
            lo[0] as f64 - MARGIN_PX / ppm,
            lo[1] as f64 - MARGIN_PX / ppm,
        ],
        ppm,
        height: h,
    };
    for id in [opts.target, opts.anchor].into_iter().flatten() {
        scene
            .object_by_id(id)
            .ok_or(RenderError::UnknownObject(id))?;
    }

    let mut img = RgbImage::from_pixel(w, h, OUTSIDE);
    let blocking: Vec<_> = scene.objects.iter().filter(|o| blocks_walking(o)).collect();
    for y in 0..h {
        for x in 0..w {
            let p = frame.to_world(x as f64 + 0.5, y as f64 + 0.5);
            if inside_polygon(&scene.floor, p) {
                let blocked = blocking.iter().any(|o| footprint_distance(o, p) == 0.0);
                img.put_pixel(x, y, if blocked { OBSTACLE } else { WALKABLE });
            }
        }
    }
    let n = scene.floor.len();
    for i in 0..n {
        let (a, b) = (scene.floor[i], scene.floor[(i + 1) % n]);
        let pa = frame.to_pixel([a[0] as f64, a[1] as f64]);
        let pb = frame.to_pixel([b[0] as f64, b[1] as f64]);
        line(&mut img, pa, pb, 3.0, BLACK);
    }
    for o in &blocking {
        let fp = o.footprint();
        for i in 0..4 {
            let (a, b) = (fp[i], fp[(i + 1) % 4]);
            line(
                &mut img,
                frame.to_pixel([a[0] as f64, a[1] as f64]),
                frame.to_pixel([b[0] as f64, b[1] as f64]),
                1.0,
                Rgb([90, 90, 90]),
            );
        }
    }

    let distance_labels = distance_points(scene, opts)?
        .into_iter()
        .enumerate()
        .map(|(k, (distance, world))| DistanceLabel {
            label: k as u32 + 1,
            distance,
            world,
            pixel: frame.to_pixel(world),
        })
        .collect::<Vec<_>>();

    // Objects on the floor get markers; what stands on them would only crowd the map,
    // except the target and anchor, which are always shown.
    let mut object_labels = Vec::new();
    for o in &scene.objects {
        let keep = o.parent.is_none() || Some(o.id) == opts.target || Some(o.id) == opts.anchor;
        let Some(number) = object_number(scene, o.id).filter(|_| keep) else {
            continue;
        };
        let c = o.center();
        object_labels.push(MapLabel {
            number,
            object_id: o.id,
            pixel: frame.to_pixel([c[0] as f64, c[1] as f64]),
        });
    }
    // The target last, so it is drawn on top.
    object_labels.sort_by_key(|l| Some(l.object_id) == opts.target);
    for l in &object_labels {
        let fill = if Some(l.object_id) == opts.target {
            RED
        } else {
            BLUE
        };
        numbered_disc(
            &mut img,
            l.pixel.0,
            l.pixel.1,
            11.0,
            &l.number.to_string(),
            1,
            fill,
        );
    }

    for d in &distance_labels {
        numbered_disc(
            &mut img,
            d.pixel.0,
            d.pixel.1,
            11.0,
            &d.label.to_string(),
            1,
            GREEN,
        );
    }

    let facing_arrows = match opts.standing {
        Some(s) => facing_arrows(scene, opts, s, &frame, &mut img),
        None => Vec::new(),
    };

    if let Some((p, yaw)) = opts.agent {
        let c = frame.to_pixel(p);
        let tip = (c.0 + 16.0 * yaw.cos(), c.1 - 16.0 * yaw.sin());
        arrow(&mut img, c, tip, 3.0, 6.0, AGENT);
        disc(&mut img, c.0, c.1, 7.0, AGENT, BLACK);
    }
    // A scale bar: 1 m, bottom left.
    let y = h as f64 - 10.0;
    rect(&mut img, 10, y as i32 - 1, ppm.round() as u32, 3, BLACK);
    crate::draw::text(
        &mut img,
        14 + ppm.round() as i32,
        y as i32 - 4,
        "1 m",
        1,
        BLACK,
    );

    Ok(BirdsEyeMap {
        image: img,
        pixels_per_metre: ppm,
        origin: frame.origin,
        object_labels,
        distance_labels,
        facing_arrows,
    })
}

/// The candidate standing points along the chosen direction from the anchor: 0.5 m from
/// its footprint, then every 1 m, keeping those a person could stand on and stopping at
/// the walls.
fn distance_points(
    scene: &Scene,
    opts: &BirdsEyeOptions,
) -> Result<Vec<(f64, [f64; 2])>, RenderError> {
    let (Some(anchor), Some(direction)) = (opts.anchor, opts.direction) else {
        return Ok(Vec::new());
    };
    if !(1..=8).contains(&direction) {
        return Err(RenderError::BadDirection(direction));
    }
    let a = scene
        .object_by_id(anchor)
        .ok_or(RenderError::UnknownObject(anchor))?;
    let m = direction_markers(scene, a)[(direction - 1) as usize];
    let base = [
        m.world[0] - MARKER_DISTANCE * m.outward[0],
        m.world[1] - MARKER_DISTANCE * m.outward[1],
    ];
    let mut out = Vec::new();
    let mut d = FIRST_DISTANCE;
    while d <= opts.max_distance + 1e-9 {
        let p = [base[0] + d * m.outward[0], base[1] + d * m.outward[1]];
        if !inside_polygon(&scene.floor, p) {
            break;
        }
        if is_free(scene, p, MARKER_CLEARANCE) {
            out.push((d, p));
        }
        d += DISTANCE_STEP;
    }
    Ok(out)
}

fn facing_arrows(
    scene: &Scene,
    opts: &BirdsEyeOptions,
    s: [f64; 2],
    frame: &Frame,
    img: &mut RgbImage,
) -> Vec<FacingArrow> {
    let towards = opts
        .target
        .or(opts.anchor)
        .and_then(|id| scene.object_by_id(id));
    let reference = towards.map_or(0.0, |o| {
        let c = o.center();
        (c[1] as f64 - s[1]).atan2(c[0] as f64 - s[0])
    });
    let start = frame.to_pixel(s);
    let len = (0.6 * frame.ppm).max(34.0);
    let arrows: Vec<FacingArrow> = (0..FACING_ARROWS)
        .map(|k| {
            let rel = k as f64 * 360.0 / FACING_ARROWS as f64;
            let yaw = wrap(reference + rel.to_radians());
            let (sn, cs) = yaw.sin_cos();
            FacingArrow {
                label: k + 1,
                yaw,
                relative_deg: rel,
                pixel: (start.0 + (len + 12.0) * cs, start.1 - (len + 12.0) * sn),
            }
        })
        .collect();
    for a in &arrows {
        let (sn, cs) = a.yaw.sin_cos();
        let tip = (start.0 + len * cs, start.1 - len * sn);
        arrow(img, start, tip, 2.0, 7.0, GREEN);
    }
    disc(img, start.0, start.1, 4.0, GREEN, WHITE);
    for a in &arrows {
        numbered_disc(
            img,
            a.pixel.0,
            a.pixel.1,
            9.0,
            &a.label.to_string(),
            1,
            GREEN,
        );
    }
    arrows
}

fn wrap(a: f64) -> f64 {
    let t = std::f64::consts::TAU;
    let r = a.rem_euclid(t);
    if r > std::f64::consts::PI {
        r - t
    } else {
        r
    }
}
