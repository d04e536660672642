//! The object categories: each builds a randomly proportioned model out of named box parts,
//! with its front on +X, and tells where smaller things can stand on it.

use bibo_core::rng::Rng;
use bibo_core::scene::{parts_bounds, BoxPart};

/// Density of dynamic objects, kg/m³ (the paper: about that of wooden boxes).
pub const DYNAMIC_DENSITY: f32 = 50.0;

/// Every object category the generator makes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[allow(missing_docs)]
pub enum Category {
    Sofa,
    Armchair,
    Chair,
    Bed,
    Desk,
    DiningTable,
    CoffeeTable,
    SideTable,
    Nightstand,
    TvStand,
    Tv,
    Monitor,
    WallPainting,
    FloorLamp,
    DeskLamp,
    Bookshelf,
    BookStack,
    LargePlantContainer,
    SmallPlantContainer,
    Trinket,
    Cup,
    StorageBox,
    Cabinet,
}

impl Category {
    /// All categories, in a fixed order.
    pub const ALL: [Category; 23] = [
        Category::Sofa,
        Category::Armchair,
        Category::Chair,
        Category::Bed,
        Category::Desk,
        Category::DiningTable,
        Category::CoffeeTable,
        Category::SideTable,
        Category::Nightstand,
        Category::TvStand,
        Category::Tv,
        Category::Monitor,
        Category::WallPainting,
        Category::FloorLamp,
        Category::DeskLamp,
        Category::Bookshelf,
        Category::BookStack,
        Category::LargePlantContainer,
        Category::SmallPlantContainer,
        Category::Trinket,
        Category::Cup,
        Category::StorageBox,
        Category::Cabinet,
    ];

    /// The category's name as used in object names and task files.
    pub fn name(self) -> &'static str {
        match self {
            Category::Sofa => "sofa",
            Category::Armchair => "armchair",
            Category::Chair => "chair",
            Category::Bed => "bed",
            Category::Desk => "desk",
            Category::DiningTable => "dining table",
            Category::CoffeeTable => "coffee table",
            Category::SideTable => "side table",
            Category::Nightstand => "nightstand",
            Category::TvStand => "tv stand",
            Category::Tv => "tv",
            Category::Monitor => "monitor",
            Category::WallPainting => "wall painting",
            Category::FloorLamp => "floor lamp",
            Category::DeskLamp => "desk lamp",
            Category::Bookshelf => "bookshelf",
            Category::BookStack => "book stack",
            Category::LargePlantContainer => "large plant container",
            Category::SmallPlantContainer => "small plant container",
            Category::Trinket => "trinket",
            Category::Cup => "cup",
            Category::StorageBox => "storage box",
            Category::Cabinet => "cabinet",
        }
    }

    /// The category with this name, if it is one.
    pub fn from_name(name: &str) -> Option<Category> {
        Category::ALL.into_iter().find(|c| c.name() == name)
    }

    /// Whether physics moves objects of this category (small items) or holds them static.
    pub fn is_dynamic(self) -> bool {
        matches!(
            self,
            Category::DeskLamp
                | Category::BookStack
                | Category::LargePlantContainer
                | Category::SmallPlantContainer
                | Category::Trinket
                | Category::Cup
                | Category::StorageBox
        )
    }

    /// Builds one randomly proportioned instance.
    pub fn build(self, rng: &mut Rng) -> Model {
        let mut b = Builder::default();
        match self {
            Category::Sofa => seat_with_arms(&mut b, rng, [1.6, 2.4]),
            Category::Armchair => seat_with_arms(&mut b, rng, [0.75, 1.0]),
            Category::Chair => {
                let (w, seat_h, t) = (rng.range(0.4, 0.5), rng.range(0.42, 0.48), 0.05);
                let back_h = seat_h + rng.range(0.35, 0.5);
                legs(&mut b, w, w, seat_h - t, 0.04);
                b.part(
                    "seat",
                    [-w / 2.0, w / 2.0],
                    [-w / 2.0, w / 2.0],
                    [seat_h - t, seat_h],
                );
                b.part(
                    "backrest",
                    [-w / 2.0, -w / 2.0 + 0.05],
                    [-w / 2.0, w / 2.0],
                    [seat_h, back_h],
                );
            }
            Category::Bed => {
                let (l, w) = (rng.range(1.95, 2.2), rng.choose([0.9, 1.2, 1.4, 1.6, 1.8]));
                let (frame_h, mat_h, hb) = (rng.range(0.2, 0.3), rng.range(0.18, 0.25), 0.08);
                let top = frame_h + mat_h;
                let x0 = -l / 2.0 + hb;
                b.part(
                    "headboard",
                    [-l / 2.0, x0],
                    [-w / 2.0, w / 2.0],
                    [0.0, top + rng.range(0.4, 0.7)],
                );
                b.part("frame", [x0, l / 2.0], [-w / 2.0, w / 2.0], [0.0, frame_h]);
                b.part(
                    "mattress",
                    [x0, l / 2.0],
                    [-w / 2.0, w / 2.0],
                    [frame_h, top],
                );
                let pillow_x = [x0 + 0.05, x0 + 0.45];
                if w >= 1.4 {
                    b.part(
                        "left pillow",
                        pillow_x,
                        [0.05, w / 2.0 - 0.08],
                        [top, top + 0.12],
                    );
                    b.part(
                        "right pillow",
                        pillow_x,
                        [-w / 2.0 + 0.08, -0.05],
                        [top, top + 0.12],
                    );
                } else {
                    b.part(
                        "pillow",
                        pillow_x,
                        [-w / 2.0 + 0.1, w / 2.0 - 0.1],
                        [top, top + 0.12],
                    );
                }
            }
            Category::Desk => table(
                &mut b,
                rng.range(0.55, 0.75),
                rng.range(1.0, 1.6),
                rng.range(0.72, 0.78),
            ),
            Category::DiningTable => table(
                &mut b,
                rng.range(0.8, 1.0),
                rng.range(1.2, 1.9),
                rng.range(0.72, 0.78),
            ),
            Category::CoffeeTable => table(
                &mut b,
                rng.range(0.5, 0.7),
                rng.range(0.9, 1.3),
                rng.range(0.38, 0.48),
            ),
            Category::SideTable => {
                let s = rng.range(0.4, 0.55);
                table(&mut b, s, s, rng.range(0.5, 0.65))
            }
            Category::Nightstand => {
                let (d, w, h) = (
                    rng.range(0.38, 0.5),
                    rng.range(0.4, 0.55),
                    rng.range(0.45, 0.6),
                );
                cabinet_body(&mut b, d, w, h, "drawer", 1);
            }
            Category::TvStand => {
                let (d, w, h) = (
                    rng.range(0.35, 0.5),
                    rng.range(1.2, 1.9),
                    rng.range(0.4, 0.6),
                );
                cabinet_body(&mut b, d, w, h, "door", 2);
            }
            Category::Cabinet => {
                let (d, w, h) = (
                    rng.range(0.4, 0.55),
                    rng.range(0.6, 1.2),
                    rng.range(0.8, 1.2),
                );
                cabinet_body(&mut b, d, w, h, "door", 2);
            }
            Category::Tv => screen(&mut b, rng.range(0.9, 1.5), 0.05, 0.32),
            Category::Monitor => screen(&mut b, rng.range(0.5, 0.7), 0.03, 0.2),
            Category::WallPainting => {
                let (w, h) = (rng.range(0.4, 1.2), rng.range(0.3, 0.9));
                b.part("frame", [-0.015, 0.015], [-w / 2.0, w / 2.0], [0.0, h]);
                b.part(
                    "canvas",
                    [0.015, 0.02],
                    [-w / 2.0 + 0.04, w / 2.0 - 0.04],
                    [0.04, h - 0.04],
                );
            }
            Category::FloorLamp => lamp(
                &mut b,
                rng.range(0.25, 0.35),
                rng.range(1.3, 1.8),
                rng.range(0.3, 0.45),
            ),
            Category::DeskLamp => lamp(
                &mut b,
                rng.range(0.1, 0.15),
                rng.range(0.25, 0.4),
                rng.range(0.14, 0.22),
            ),
            Category::Bookshelf => {
                let (d, w, h) = (
                    rng.range(0.28, 0.4),
                    rng.range(0.6, 1.2),
                    rng.range(1.2, 2.0),
                );
                let (t, boards) = (0.02, rng.int(3, 5));
                b.part(
                    "back",
                    [-d / 2.0, -d / 2.0 + t],
                    [-w / 2.0, w / 2.0],
                    [0.0, h],
                );
                b.part(
                    "left side",
                    [-d / 2.0, d / 2.0],
                    [w / 2.0 - t, w / 2.0],
                    [0.0, h],
                );
                b.part(
                    "right side",
                    [-d / 2.0, d / 2.0],
                    [-w / 2.0, -w / 2.0 + t],
                    [0.0, h],
                );
                let gap = (h - t) / (boards - 1) as f32;
                for i in 0..boards {
                    let z = i as f32 * gap;
                    b.part(
                        &format!("board{}", i + 1),
                        [-d / 2.0 + t, d / 2.0],
                        [-w / 2.0 + t, w / 2.0 - t],
                        [z, z + t],
                    );
                    if i + 1 < boards {
                        b.surface(
                            [-d / 2.0 + t, d / 2.0],
                            [-w / 2.0 + t, w / 2.0 - t],
                            z + t,
                            gap - t,
                        );
                    }
                }
            }
            Category::BookStack => {
                let (d, w) = (rng.range(0.15, 0.22), rng.range(0.2, 0.28));
                let mut z = 0.0;
                for i in 0..rng.int(2, 5) {
                    let (dd, ww, th) = (
                        d * rng.range(0.85, 1.0),
                        w * rng.range(0.85, 1.0),
                        rng.range(0.02, 0.05),
                    );
                    b.part(
                        &format!("book{}", i + 1),
                        [-dd / 2.0, dd / 2.0],
                        [-ww / 2.0, ww / 2.0],
                        [z, z + th],
                    );
                    z += th;
                }
            }
            Category::LargePlantContainer => plant(
                &mut b,
                rng.range(0.3, 0.45),
                rng.range(0.3, 0.5),
                rng.range(0.4, 0.8),
            ),
            Category::SmallPlantContainer => plant(
                &mut b,
                rng.range(0.1, 0.16),
                rng.range(0.08, 0.14),
                rng.range(0.1, 0.2),
            ),
            Category::Trinket => {
                let (s, h) = (rng.range(0.06, 0.14), rng.range(0.06, 0.2));
                b.part(
                    "base",
                    [-s / 2.0, s / 2.0],
                    [-s / 2.0, s / 2.0],
                    [0.0, 0.02],
                );
                b.part("body", [-s / 3.0, s / 3.0], [-s / 3.0, s / 3.0], [0.02, h]);
            }
            Category::Cup => {
                let (s, h) = (rng.range(0.07, 0.09), rng.range(0.08, 0.12));
                b.part("body", [-s / 2.0, s / 2.0], [-s / 2.0, s / 2.0], [0.0, h]);
                b.part(
                    "handle",
                    [-0.01, 0.01],
                    [s / 2.0, s / 2.0 + 0.025],
                    [h * 0.25, h * 0.75],
                );
            }
            Category::StorageBox => {
                let (d, w, h) = (
                    rng.range(0.25, 0.4),
                    rng.range(0.3, 0.5),
                    rng.range(0.2, 0.35),
                );
                b.part(
                    "box",
                    [-d / 2.0, d / 2.0],
                    [-w / 2.0, w / 2.0],
                    [0.0, h - 0.02],
                );
                b.part(
                    "lid",
                    [-d / 2.0, d / 2.0],
                    [-w / 2.0, w / 2.0],
                    [h - 0.02, h],
                );
            }
        }
        b.finish()
    }
}

/// An area on top of (or inside) an object where smaller objects can stand, in the object frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Surface {
    /// Extent along the object's X axis.
    pub x: [f32; 2],
    /// Extent along the object's Y axis.
    pub y: [f32; 2],
    /// Height of the surface.
    pub z: f32,
    /// Free height above the surface.
    pub clear_height: f32,
}

/// One built object: its bounding size, parts and support surfaces, origin at the bottom
/// centre of the bounding box.
#[derive(Debug, Clone, PartialEq)]
pub struct Model {
    /// Full extents of the bounding box.
    pub size: [f32; 3],
    /// The named boxes.
    pub parts: Vec<BoxPart>,
    /// Where smaller objects may stand.
    pub surfaces: Vec<Surface>,
}

impl Model {
    /// Total volume of the parts, m³ (parts do not overlap by construction).
    pub fn volume(&self) -> f32 {
        self.parts
            .iter()
            .map(|p| p.size[0] * p.size[1] * p.size[2])
            .sum()
    }
}

#[derive(Default)]
struct Builder {
    parts: Vec<BoxPart>,
    surfaces: Vec<Surface>,
}

impl Builder {
    fn part(&mut self, name: &str, x: [f32; 2], y: [f32; 2], z: [f32; 2]) {
        self.parts.push(BoxPart {
            name: name.to_string(),
            center: [
                (x[0] + x[1]) / 2.0,
                (y[0] + y[1]) / 2.0,
                (z[0] + z[1]) / 2.0,
            ],
            size: [x[1] - x[0], y[1] - y[0], z[1] - z[0]],
        });
    }

    fn surface(&mut self, x: [f32; 2], y: [f32; 2], z: f32, clear_height: f32) {
        self.surfaces.push(Surface {
            x,
            y,
            z,
            clear_height,
        });
    }

    /// Moves everything so the bounding box's bottom centre is the origin.
    fn finish(self) -> Model {
        let (lo, hi) = parts_bounds(&self.parts).unwrap_or(([0.0; 3], [0.0; 3]));
        let shift = [(lo[0] + hi[0]) / 2.0, (lo[1] + hi[1]) / 2.0, lo[2]];
        let parts = self
            .parts
            .into_iter()
            .map(|mut p| {
                p.center = std::array::from_fn(|k| p.center[k] - shift[k]);
                p
            })
            .collect();
        let surfaces = self
            .surfaces
            .into_iter()
            .map(|s| Surface {
                x: [s.x[0] - shift[0], s.x[1] - shift[0]],
                y: [s.y[0] - shift[1], s.y[1] - shift[1]],
                z: s.z - shift[2],
                clear_height: s.clear_height,
            })
            .collect();
        Model {
            size: [hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]],
            parts,
            surfaces,
        }
    }
}

/// Sofa or armchair: a seat between two armrests with a backrest at -X.
fn seat_with_arms(b: &mut Builder, rng: &mut Rng, widths: [f32; 2]) {
    let width = rng.range(widths[0], widths[1]);
    let (d, h) = (rng.range(0.8, 1.0), rng.range(0.75, 0.95));
    let (seat_h, arm_h, arm_w, back_t) = (
        rng.range(0.4, 0.48),
        rng.range(0.55, 0.68),
        rng.range(0.12, 0.2),
        rng.range(0.15, 0.25),
    );
    let (y0, y1) = (-width / 2.0 + arm_w, width / 2.0 - arm_w);
    b.part(
        "left armrest",
        [-d / 2.0, d / 2.0],
        [y1, width / 2.0],
        [0.0, arm_h],
    );
    b.part(
        "right armrest",
        [-d / 2.0, d / 2.0],
        [-width / 2.0, y0],
        [0.0, arm_h],
    );
    b.part(
        "backrest",
        [-d / 2.0, -d / 2.0 + back_t],
        [y0, y1],
        [0.0, h],
    );
    b.part(
        "seat",
        [-d / 2.0 + back_t, d / 2.0],
        [y0, y1],
        [0.0, seat_h],
    );
}

/// Four legs of `thickness` under a `d × w` top, reaching height `h`.
fn legs(b: &mut Builder, d: f32, w: f32, h: f32, t: f32) {
    for (i, (sx, sy)) in [(1.0, 1.0), (-1.0, 1.0), (-1.0, -1.0), (1.0, -1.0)]
        .into_iter()
        .enumerate()
    {
        let (cx, cy) = (sx * (d / 2.0 - t / 2.0), sy * (w / 2.0 - t / 2.0));
        b.part(
            &format!("leg{}", i + 1),
            [cx - t / 2.0, cx + t / 2.0],
            [cy - t / 2.0, cy + t / 2.0],
            [0.0, h],
        );
    }
}

/// A table top on four legs; the top is a support surface.
fn table(b: &mut Builder, d: f32, w: f32, h: f32) {
    let t = 0.03;
    legs(b, d, w, h - t, 0.05);
    b.part("top", [-d / 2.0, d / 2.0], [-w / 2.0, w / 2.0], [h - t, h]);
    b.surface([-d / 2.0, d / 2.0], [-w / 2.0, w / 2.0], h, 1.0);
}

/// A closed body with `n` door or drawer panels on its front; the top is a support surface.
fn cabinet_body(b: &mut Builder, d: f32, w: f32, h: f32, panel: &str, n: usize) {
    let t = 0.02;
    b.part(
        "body",
        [-d / 2.0, d / 2.0 - t],
        [-w / 2.0, w / 2.0],
        [0.0, h - t],
    );
    b.part("top", [-d / 2.0, d / 2.0], [-w / 2.0, w / 2.0], [h - t, h]);
    let pw = w / n as f32;
    for i in 0..n {
        let name = if n == 1 {
            panel.to_string()
        } else {
            format!("{panel}{}", i + 1)
        };
        let y0 = -w / 2.0 + i as f32 * pw;
        b.part(
            &name,
            [d / 2.0 - t, d / 2.0],
            [y0 + 0.005, y0 + pw - 0.005],
            [0.02, h - t - 0.02],
        );
    }
    b.surface([-d / 2.0, d / 2.0], [-w / 2.0, w / 2.0], h, 1.0);
}

/// A screen on a neck and foot, facing +X.
fn screen(b: &mut Builder, w: f32, t: f32, foot: f32) {
    let (h, neck_h) = (w * 9.0 / 16.0, w * 0.08);
    b.part(
        "base",
        [-foot / 2.0, foot / 2.0],
        [-foot * 0.75, foot * 0.75],
        [0.0, 0.02],
    );
    b.part("neck", [-0.03, 0.01], [-0.03, 0.03], [0.02, 0.02 + neck_h]);
    b.part(
        "screen",
        [-t / 2.0, t / 2.0],
        [-w / 2.0, w / 2.0],
        [0.02 + neck_h, 0.02 + neck_h + h],
    );
}

/// A lamp: base, pole and shade.
fn lamp(b: &mut Builder, base: f32, h: f32, shade: f32) {
    let pole = (base * 0.12).max(0.015);
    b.part(
        "base",
        [-base / 2.0, base / 2.0],
        [-base / 2.0, base / 2.0],
        [0.0, 0.03],
    );
    b.part(
        "pole",
        [-pole / 2.0, pole / 2.0],
        [-pole / 2.0, pole / 2.0],
        [0.03, h - shade * 0.7],
    );
    b.part(
        "shade",
        [-shade / 2.0, shade / 2.0],
        [-shade / 2.0, shade / 2.0],
        [h - shade * 0.7, h],
    );
}

/// A pot with foliage on top.
fn plant(b: &mut Builder, pot: f32, pot_h: f32, leaves_h: f32) {
    let leaves = pot * 1.2;
    b.part(
        "pot",
        [-pot / 2.0, pot / 2.0],
        [-pot / 2.0, pot / 2.0],
        [0.0, pot_h],
    );
    b.part(
        "plant",
        [-leaves / 2.0, leaves / 2.0],
        [-leaves / 2.0, leaves / 2.0],
        [pot_h, pot_h + leaves_h],
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_category_builds_a_centred_model_of_named_parts() {
        let mut rng = Rng::new(3);
        for c in Category::ALL {
            for _ in 0..20 {
                let m = c.build(&mut rng);
                assert!(
                    m.parts.len() >= 2,
                    "{} has {} parts",
                    c.name(),
                    m.parts.len()
                );
                for p in &m.parts {
                    assert!(
                        p.size.iter().all(|&s| s > 0.0),
                        "{} part {} has a flat side",
                        c.name(),
                        p.name
                    );
                }
                let (lo, hi) = parts_bounds(&m.parts).unwrap();
                for k in 0..2 {
                    assert!((lo[k] + hi[k]).abs() < 1e-5, "{} is not centred", c.name());
                }
                assert!(lo[2].abs() < 1e-6);
                for k in 0..3 {
                    assert!((hi[k] - lo[k] - m.size[k]).abs() < 1e-5);
                }
                let mut names: Vec<_> = m.parts.iter().map(|p| &p.name).collect();
                names.sort();
                names.dedup();
                assert_eq!(
                    names.len(),
                    m.parts.len(),
                    "{} repeats a part name",
                    c.name()
                );
            }
        }
    }

    #[test]
    fn names_round_trip_and_key_parts_exist() {
        let mut rng = Rng::new(1);
        for c in Category::ALL {
            assert_eq!(Category::from_name(c.name()), Some(c));
        }
        assert!(Category::Sofa
            .build(&mut rng)
            .parts
            .iter()
            .any(|p| p.name == "seat"));
        assert!(Category::Bed
            .build(&mut rng)
            .parts
            .iter()
            .any(|p| p.name == "mattress"));
        assert!(Category::Tv
            .build(&mut rng)
            .parts
            .iter()
            .any(|p| p.name == "screen"));
        assert!(Category::Bookshelf.build(&mut rng).surfaces.len() >= 2);
    }
}
