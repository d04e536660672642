//! Furniture placement by rules: large pieces against walls facing into the room with free
//! floor in front of them, companions next to their anchors (coffee table before the sofa,
//! nightstands beside the bed head, chairs around tables), and small objects on tables and
//! shelves. Every placement is checked against the floor polygon and everything placed so far.

use crate::catalog::{Category, Model, Surface};
use crate::floor::{floor_polygon, walls, Wall};
use bibo_core::rng::Rng;
use bibo_core::scene::{bounds, Placement, RoomType};
use geo::{Contains, Intersects, Polygon};
use std::f32::consts::{FRAC_PI_2, PI};

/// Gap kept between a wall and the back of furniture standing against it, m.
const WALL_GAP: f32 = 0.05;
/// Attempts per placement before a rule gives up on an object.
const TRIES: usize = 40;
/// Height of the free walking space that clearances keep, m.
const CLEARANCE_HEIGHT: f32 = 2.0;

/// One object the layout placed.
#[derive(Debug, Clone)]
pub struct Placed {
    /// Its category.
    pub category: Category,
    /// Its shape.
    pub model: Model,
    /// Where it stands.
    pub placement: Placement,
}

struct Entry {
    placed: Placed,
    footprint: Polygon<f64>,
    z: [f32; 2],
    /// Floor in front of the object that must stay free for a person.
    clearance: Option<Polygon<f64>>,
}

/// A room being furnished.
pub struct Layout<'r> {
    floor: Polygon<f64>,
    /// Smallest and largest corner of the floor.
    extent: ([f32; 2], [f32; 2]),
    walls: Vec<Wall>,
    rng: &'r mut Rng,
    entries: Vec<Entry>,
}

/// A polygon for the rectangle `x × y` of an object frame placed at `p`.
fn rect(p: &Placement, x: [f32; 2], y: [f32; 2]) -> Polygon<f64> {
    let corners = [[x[1], y[1]], [x[0], y[1]], [x[0], y[0]], [x[1], y[0]]].map(|[lx, ly]| {
        let w = p.to_world([lx, ly, 0.0]);
        [w[0], w[1]]
    });
    floor_polygon(&corners)
}

fn half(v: f32) -> [f32; 2] {
    [-v / 2.0, v / 2.0]
}

fn overlap(a: [f32; 2], b: [f32; 2]) -> bool {
    a[0] < b[1] && b[0] < a[1]
}

impl<'r> Layout<'r> {
    /// Starts furnishing the room with floor polygon `floor`.
    pub fn new(floor: &[[f32; 2]], rng: &'r mut Rng) -> Self {
        Self {
            floor: floor_polygon(floor),
            extent: bounds(floor.iter().copied()).unwrap_or(([0.0; 2], [0.0; 2])),
            walls: walls(floor),
            rng,
            entries: Vec::new(),
        }
    }

    /// Everything placed, in placement order.
    pub fn into_placed(self) -> Vec<Placed> {
        self.entries.into_iter().map(|e| e.placed).collect()
    }

    fn footprint(model: &Model, p: &Placement) -> Polygon<f64> {
        rect(p, half(model.size[0]), half(model.size[1]))
    }

    /// Whether `model` at `p`, keeping `clear` metres free in front, fits the floor and stays
    /// clear of everything placed, except the entries in `ignore`.
    fn fits(
        &self,
        category: Category,
        model: &Model,
        p: &Placement,
        clear: f32,
        ignore: &[usize],
    ) -> Option<Entry> {
        let footprint = Self::footprint(model, p);
        let z = [p.position[2], p.position[2] + model.size[2]];
        if !self.floor.contains(&footprint) {
            return None;
        }
        let clearance = (clear > 0.0).then(|| {
            let x0 = model.size[0] / 2.0;
            rect(p, [x0, x0 + clear], half(model.size[1]))
        });
        if let Some(c) = &clearance {
            if !self.floor.contains(c) {
                return None;
            }
        }
        for (i, e) in self.entries.iter().enumerate() {
            if ignore.contains(&i) {
                continue;
            }
            if overlap(z, e.z) && e.footprint.intersects(&footprint) {
                return None;
            }
            let walk = [0.0, CLEARANCE_HEIGHT];
            if let Some(c) = &e.clearance {
                if overlap(z, walk) && c.intersects(&footprint) {
                    return None;
                }
            }
            if let Some(c) = &clearance {
                if overlap(e.z, walk) && e.footprint.intersects(c) {
                    return None;
                }
            }
        }
        Some(Entry {
            placed: Placed {
                category,
                model: model.clone(),
                placement: *p,
            },
            footprint,
            z,
            clearance,
        })
    }

    fn commit(&mut self, entry: Entry) -> usize {
        self.entries.push(entry);
        self.entries.len() - 1
    }

    /// Places a new `category` object with its back against a wall, keeping `clear` metres of
    /// floor free in front. `facing` puts first the walls whose inward normal points most
    /// along it; `prefer` is a point whose projection on the wall is the preferred position.
    fn against_wall(
        &mut self,
        category: Category,
        clear: f32,
        prefer: Option<[f32; 2]>,
        facing: Option<[f32; 2]>,
    ) -> Option<usize> {
        let model = category.build(self.rng);
        self.wall_spot(category, model, clear, prefer, facing, None)
    }

    /// [`Self::against_wall`] for an already built model; with `height`, the object hangs flush
    /// on the wall at that height (paintings) instead of standing on the floor.
    fn wall_spot(
        &mut self,
        category: Category,
        model: Model,
        clear: f32,
        prefer: Option<[f32; 2]>,
        facing: Option<[f32; 2]>,
        height: Option<f32>,
    ) -> Option<usize> {
        let (depth, width) = (model.size[0], model.size[1]);
        let mut order: Vec<usize> = (0..self.walls.len())
            .filter(|&i| self.walls[i].length() > width + 0.1)
            .collect();
        if let Some(f) = facing {
            // Walls whose inward normal points most along `f` first.
            order.sort_by(|&a, &b| {
                let da = dot(self.walls[a].inward(), f);
                let db = dot(self.walls[b].inward(), f);
                db.total_cmp(&da)
            });
        }
        for attempt in 0..TRIES {
            let wi = if facing.is_some() && attempt < TRIES / 2 {
                // The two most preferred walls, in turn.
                order.get(attempt % order.len().clamp(1, 2)).copied()
            } else {
                self.rng.pick(&order).copied()
            };
            let wall = self.walls[wi?];
            let margin = width / 2.0 + 0.02;
            let t = match prefer {
                Some(target) if attempt < TRIES / 2 => {
                    let d = wall.direction();
                    let along = dot([target[0] - wall.a[0], target[1] - wall.a[1]], d);
                    (along + self.rng.range(-0.3, 0.3)).clamp(margin, wall.length() - margin)
                }
                _ => self.rng.range(margin, wall.length() - margin),
            };
            let n = wall.inward();
            let base = wall.at(t);
            let off = depth / 2.0 + if height.is_some() { 0.0 } else { WALL_GAP };
            let p = Placement {
                position: [
                    base[0] + n[0] * off,
                    base[1] + n[1] * off,
                    height.unwrap_or(0.0),
                ],
                yaw: n[1].atan2(n[0]),
            };
            if let Some(e) = self.fits(category, &model, &p, clear, &[]) {
                return Some(self.commit(e));
            }
        }
        None
    }

    /// Places a new `category` object where `place` says: given the anchor's and the new
    /// model, a spot in the anchor's frame and a yaw relative to it. The anchor's own
    /// clearance is ignored (the companion belongs in it).
    fn companion(
        &mut self,
        anchor: usize,
        category: Category,
        place: impl Fn(&Model, &Model) -> ([f32; 2], f32),
    ) -> Option<usize> {
        let model = category.build(self.rng);
        let a = &self.entries[anchor].placed;
        let (local, yaw) = place(&a.model, &model);
        let w = a.placement.to_world([local[0], local[1], 0.0]);
        let p = Placement {
            position: [w[0], w[1], 0.0],
            yaw: a.placement.yaw + yaw,
        };
        let e = self.fits(category, &model, &p, 0.0, &[anchor])?;
        Some(self.commit(e))
    }

    /// Places a new `category` object anywhere on the open floor.
    fn free_standing(&mut self, category: Category, ring: f32) -> Option<usize> {
        let model = category.build(self.rng);
        let (lo, hi) = self.extent;
        for _ in 0..TRIES {
            let p = Placement {
                position: [
                    self.rng.range(lo[0], hi[0]),
                    self.rng.range(lo[1], hi[1]),
                    0.0,
                ],
                yaw: self.rng.int(0, 3) as f32 * FRAC_PI_2,
            };
            // A free-standing piece keeps `ring` metres free on every side.
            let grown = Model {
                size: [
                    model.size[0] + 2.0 * ring,
                    model.size[1] + 2.0 * ring,
                    model.size[2],
                ],
                ..model.clone()
            };
            if self.fits(category, &grown, &p, 0.0, &[]).is_some() {
                if let Some(e) = self.fits(category, &model, &p, 0.0, &[]) {
                    let i = self.commit(e);
                    self.entries[i].clearance = Some(Self::footprint(&grown, &p));
                    return Some(i);
                }
            }
        }
        None
    }

    /// Puts a new small `category` object on one of `parent`'s surfaces; `align` keeps it
    /// facing the way the parent faces (screens, lamps), otherwise it is turned at random.
    fn on_top(&mut self, parent: usize, category: Category, align: bool) -> Option<usize> {
        let base = self.entries[parent].placed.placement;
        let mut model = category.build(self.rng);
        for attempt in 0..TRIES {
            // A fresh shape now and then: a wide TV may never fit a narrow stand.
            if attempt > 0 && attempt % 10 == 0 {
                model = category.build(self.rng);
            }
            let surfaces: Vec<Surface> = self.entries[parent]
                .placed
                .model
                .surfaces
                .iter()
                .copied()
                .filter(|s| s.clear_height > model.size[2])
                .collect();
            let Some(&s) = self.rng.pick(&surfaces) else {
                continue;
            };
            let yaw = if align { 0.0 } else { self.rng.range(-PI, PI) };
            let (sx, sy) = (s.x[1] - s.x[0], s.y[1] - s.y[0]);
            let local = if align {
                // Screens and lamps stand towards the back, centred sideways.
                [
                    s.x[0] + model.size[0] / 2.0 + 0.02,
                    (s.y[0] + s.y[1]) / 2.0 + self.rng.range(-0.1, 0.1) * sy,
                ]
            } else {
                [s.x[0] + self.rng.unit() * sx, s.y[0] + self.rng.unit() * sy]
            };
            let w = base.to_world([local[0], local[1], s.z]);
            let p = Placement {
                position: w,
                yaw: base.yaw + yaw,
            };
            if !rect(&base, s.x, s.y).contains(&Self::footprint(&model, &p)) {
                continue;
            }
            if let Some(e) = self.fits_on(category, &model, &p, parent) {
                return Some(self.commit(e));
            }
        }
        None
    }

    /// Like `fits` for an object standing on `parent`: only solid overlaps count.
    fn fits_on(
        &self,
        category: Category,
        model: &Model,
        p: &Placement,
        parent: usize,
    ) -> Option<Entry> {
        let footprint = Self::footprint(model, p);
        let z = [p.position[2], p.position[2] + model.size[2]];
        let clash = self
            .entries
            .iter()
            .enumerate()
            .any(|(i, e)| i != parent && overlap(z, e.z) && e.footprint.intersects(&footprint));
        (!clash).then(|| Entry {
            placed: Placed {
                category,
                model: model.clone(),
                placement: *p,
            },
            footprint,
            z,
            clearance: None,
        })
    }

    /// Hangs a painting on a wall, preferably above `above`.
    fn painting(&mut self, above: Option<usize>) -> Option<usize> {
        let model = Category::WallPainting.build(self.rng);
        let (prefer, facing) = match above {
            Some(i) => {
                let p = self.entries[i].placed.placement;
                (Some([p.position[0], p.position[1]]), Some(p.front()))
            }
            None => (None, None),
        };
        let bottom = self.rng.range(1.3, 1.6);
        self.wall_spot(
            Category::WallPainting,
            model,
            0.0,
            prefer,
            facing,
            Some(bottom),
        )
    }

    /// The object at `i`.
    fn get(&self, i: usize) -> &Placed {
        &self.entries[i].placed
    }
}

fn dot(a: [f32; 2], b: [f32; 2]) -> f32 {
    a[0] * b[0] + a[1] * b[1]
}

/// Local spot beside an anchor's back corner, on side `sign` (+1 left, -1 right).
fn beside(sign: f32) -> impl Fn(&Model, &Model) -> ([f32; 2], f32) {
    move |a, m| {
        (
            [
                -a.size[0] / 2.0 + m.size[0] / 2.0,
                sign * (a.size[1] / 2.0 + m.size[1] / 2.0 + 0.05),
            ],
            0.0,
        )
    }
}

/// Furnishes a room of the given type.
pub fn furnish(room: RoomType, floor: &[[f32; 2]], rng: &mut Rng) -> Vec<Placed> {
    let mut l = Layout::new(floor, rng);
    match room {
        RoomType::LivingRoom => living_room(&mut l),
        RoomType::Bedroom => bedroom(&mut l),
    }
    l.into_placed()
}

fn living_room(l: &mut Layout) {
    let sofa = l.against_wall(Category::Sofa, 0.45, None, None);
    let mut seats = Vec::new();
    if let Some(s) = sofa {
        seats.push(s);
        let table = l.companion(s, Category::CoffeeTable, |a, m| {
            ([a.size[0] / 2.0 + 0.45 + m.size[0] / 2.0, 0.0], 0.0)
        });
        if let Some(t) = table {
            for _ in 0..l.rng.int(1, 3) {
                let cat = l.rng.choose([
                    Category::Cup,
                    Category::BookStack,
                    Category::SmallPlantContainer,
                    Category::Trinket,
                ]);
                l.on_top(t, cat, false);
            }
        }
        let front = l.get(s).placement.front();
        let at = [
            l.get(s).placement.position[0],
            l.get(s).placement.position[1],
        ];
        if let Some(stand) = l.against_wall(
            Category::TvStand,
            1.0,
            Some(at),
            Some([-front[0], -front[1]]),
        ) {
            l.on_top(stand, Category::Tv, true);
            if l.rng.chance(0.5) {
                l.on_top(stand, Category::Trinket, false);
            }
        }
        for sign in [1.0, -1.0] {
            if l.rng.chance(0.6) {
                let cat = if l.rng.chance(0.5) {
                    Category::SideTable
                } else {
                    Category::FloorLamp
                };
                if let Some(i) = l.companion(s, cat, beside(sign)) {
                    if cat == Category::SideTable {
                        let small = l.rng.choose([
                            Category::DeskLamp,
                            Category::Cup,
                            Category::Trinket,
                            Category::SmallPlantContainer,
                        ]);
                        l.on_top(i, small, small == Category::DeskLamp);
                    }
                }
            }
        }
        l.painting(Some(s));
    }
    for _ in 0..l.rng.int(0, 2) {
        if let Some(a) = l.against_wall(Category::Armchair, 0.6, None, None) {
            seats.push(a);
        }
    }
    let area = geo::Area::unsigned_area(&l.floor) as f32;
    if area > 35.0 && l.rng.chance(0.7) {
        dining(l);
    }
    common_storage(l, 2);
    for _ in 0..l.rng.int(0, 2) {
        l.against_wall(Category::FloorLamp, 0.0, None, None);
    }
    for _ in 0..l.rng.int(1, 2) {
        l.painting(None);
    }
    if seats.is_empty() {
        l.against_wall(Category::Chair, 0.5, None, None);
    }
}

fn bedroom(l: &mut Layout) {
    if let Some(bed) = l.against_wall(Category::Bed, 0.6, None, None) {
        for sign in [1.0, -1.0] {
            if l.rng.chance(0.75) {
                if let Some(n) = l.companion(bed, Category::Nightstand, beside(sign)) {
                    let small = l.rng.choose([
                        Category::DeskLamp,
                        Category::DeskLamp,
                        Category::Cup,
                        Category::BookStack,
                        Category::Trinket,
                    ]);
                    l.on_top(n, small, small == Category::DeskLamp);
                }
            }
        }
        l.painting(Some(bed));
        if l.rng.chance(0.35) {
            let p = l.get(bed).placement;
            let at = [p.position[0], p.position[1]];
            let front = p.front();
            if let Some(stand) = l.against_wall(
                Category::TvStand,
                1.0,
                Some(at),
                Some([-front[0], -front[1]]),
            ) {
                l.on_top(stand, Category::Tv, true);
            }
        }
    }
    if l.rng.chance(0.6) {
        if let Some(desk) = l.against_wall(Category::Desk, 0.9, None, None) {
            l.companion(desk, Category::Chair, |a, m| {
                ([a.size[0] / 2.0 + 0.05 + m.size[0] / 2.0, 0.0], PI)
            });
            l.on_top(desk, Category::Monitor, true);
            for _ in 0..l.rng.int(0, 2) {
                let cat = l.rng.choose([
                    Category::Cup,
                    Category::BookStack,
                    Category::DeskLamp,
                    Category::SmallPlantContainer,
                ]);
                l.on_top(desk, cat, cat == Category::DeskLamp);
            }
        }
    }
    if l.rng.chance(0.3) {
        l.against_wall(Category::Armchair, 0.6, None, None);
    }
    common_storage(l, 1);
    if l.rng.chance(0.5) {
        l.against_wall(Category::FloorLamp, 0.0, None, None);
    }
    if l.rng.chance(0.5) {
        l.painting(None);
    }
}

/// A dining table with chairs around it, free-standing.
fn dining(l: &mut Layout) {
    let Some(t) = l.free_standing(Category::DiningTable, 0.7) else {
        return;
    };
    // Chairs face the table: their front (+X) points back at it.
    let sides: [([f32; 2], f32); 4] = [
        ([1.0, 0.0], PI),
        ([-1.0, 0.0], 0.0),
        ([0.0, 1.0], -FRAC_PI_2),
        ([0.0, -1.0], FRAC_PI_2),
    ];
    for (dir, yaw) in sides {
        if l.rng.chance(0.85) {
            l.companion(t, Category::Chair, move |a, m| {
                let reach = if dir[0] != 0.0 { a.size[0] } else { a.size[1] } / 2.0
                    + m.size[0] / 2.0
                    + 0.05;
                ([dir[0] * reach, dir[1] * reach], yaw)
            });
        }
    }
    for _ in 0..l.rng.int(0, 2) {
        let cat = l.rng.choose([
            Category::Cup,
            Category::SmallPlantContainer,
            Category::Trinket,
        ]);
        l.on_top(t, cat, false);
    }
}

/// Shelves, cabinets, boxes and plants along the walls, with things on the shelves.
fn common_storage(l: &mut Layout, max_shelves: usize) {
    for _ in 0..l.rng.int(1, max_shelves) {
        if let Some(s) = l.against_wall(Category::Bookshelf, 0.6, None, None) {
            for _ in 0..l.rng.int(2, 5) {
                let cat = l.rng.choose([
                    Category::BookStack,
                    Category::BookStack,
                    Category::Trinket,
                    Category::SmallPlantContainer,
                    Category::StorageBox,
                ]);
                l.on_top(s, cat, false);
            }
        }
    }
    if l.rng.chance(0.6) {
        if let Some(c) = l.against_wall(Category::Cabinet, 0.6, None, None) {
            for _ in 0..l.rng.int(0, 2) {
                let cat = l.rng.choose([
                    Category::Trinket,
                    Category::SmallPlantContainer,
                    Category::Cup,
                    Category::BookStack,
                ]);
                l.on_top(c, cat, false);
            }
        }
    }
    for _ in 0..l.rng.int(1, 2) {
        l.against_wall(Category::LargePlantContainer, 0.0, None, None);
    }
    for _ in 0..l.rng.int(0, 2) {
        l.against_wall(Category::StorageBox, 0.3, None, None);
    }
}
