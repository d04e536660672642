//! What the labels shown to the planner mean (paper C.2, agent pose reasoning and key-joint
//! generation): one definition shared by the renderer that draws them, the VLM backend that
//! reads the chosen label back and the offline planner that picks one by rule.
//!
//! All geometry is in the anchor object's frame (origin bottom-centre, +X its front, +Y its
//! left, Z up) unless a function says otherwise.
//!
//! - [`DirectionLabel`] 1–8: directions around the anchor at 45° steps, counter-clockwise seen
//!   from above, starting in front: 1 front, 2 front-left, 3 left, 4 back-left, 5 back,
//!   6 back-right, 7 right, 8 front-right. The marker stands [`DIRECTION_GAP`] beyond the
//!   anchor's footprint along that direction (a non-distal action's stand point).
//! - [`DistanceLabel`] 1..: distal stand points along a direction, [`FIRST_DISTANCE`] beyond the
//!   footprint, then [`DISTANCE_STEP`] further per label (0.5 m, 1.5 m, 2.5 m, ...).
//! - [`FacingLabel`] 1–8: facing arrows at a stand point, 45° steps counter-clockwise from the
//!   direction towards the target (the anchor when the action has no other target): 1 faces
//!   it, 3 has it on the right, 5 faces away, 7 has it on the left.
//! - [`GridLabel`] 1–64: an 8×8 grid over the target object as seen in a view, row-major from
//!   the top-left cell (1) to the bottom-right (64).
//! - [`JointDirection`]: the fixed list of directions of a key joint from its target point.

use serde::{Deserialize, Serialize};
use std::f32::consts::FRAC_PI_4;
use std::fmt;

/// Metres between the anchor's footprint and a direction marker (a non-distal stand point).
pub const DIRECTION_GAP: f32 = 0.4;
/// Metres between the anchor's footprint and distance label 1.
pub const FIRST_DISTANCE: f32 = 0.5;
/// Metres between consecutive distance labels.
pub const DISTANCE_STEP: f32 = 1.0;
/// Rows and columns of the key-joint grid.
pub const GRID_SIDE: u8 = 8;

/// A direction marker around the anchor, 1–8 (see the module docs for the order).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(transparent)]
pub struct DirectionLabel(u8);

impl DirectionLabel {
    /// Every label, 1 to 8.
    pub fn all() -> impl Iterator<Item = DirectionLabel> {
        (1..=8).map(DirectionLabel)
    }

    /// The label numbered `n`, if it is 1–8.
    pub fn new(n: u8) -> Option<Self> {
        (1..=8).contains(&n).then_some(DirectionLabel(n))
    }

    /// Its number, 1–8.
    pub fn number(self) -> u8 {
        self.0
    }

    /// Angle from the anchor's +X front, counter-clockwise, radians.
    pub fn angle(self) -> f32 {
        f32::from(self.0 - 1) * FRAC_PI_4
    }

    /// Unit direction on the floor, anchor frame.
    pub fn unit(self) -> [f32; 2] {
        let (s, c) = self.angle().sin_cos();
        [c, s]
    }

    /// The label whose direction is nearest to the floor direction `v` (anchor frame).
    pub fn nearest(v: [f32; 2]) -> DirectionLabel {
        let a = v[1].atan2(v[0]).rem_euclid(std::f32::consts::TAU);
        DirectionLabel(((a / FRAC_PI_4).round() as u8 % 8) + 1)
    }

    /// How the marker relates to the anchor, for label descriptions: "front", "front-left", ...
    pub fn side(self) -> &'static str {
        [
            "front",
            "front-left",
            "left",
            "back-left",
            "back",
            "back-right",
            "right",
            "front-right",
        ][usize::from(self.0 - 1)]
    }

    /// The marker's point: `gap` metres beyond a footprint of `size_xy` (centred on the
    /// origin) along this direction, anchor frame.
    pub fn point(self, size_xy: [f32; 2], gap: f32) -> [f32; 2] {
        let u = self.unit();
        let t = footprint_exit(size_xy, u) + gap;
        [u[0] * t, u[1] * t]
    }

    /// The non-distal stand point: [`DIRECTION_GAP`] beyond the footprint.
    pub fn stand_point(self, size_xy: [f32; 2]) -> [f32; 2] {
        self.point(size_xy, DIRECTION_GAP)
    }
}

impl fmt::Display for DirectionLabel {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.0)
    }
}

/// Distance from the centre of a `size_xy` footprint to its edge along the unit vector `u`.
pub fn footprint_exit(size_xy: [f32; 2], u: [f32; 2]) -> f32 {
    let along = |half: f32, c: f32| {
        if c.abs() < 1e-6 {
            f32::INFINITY
        } else {
            half / c.abs()
        }
    };
    along(size_xy[0] / 2.0, u[0]).min(along(size_xy[1] / 2.0, u[1]))
}

/// A distal stand point along a direction, 1.. (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(transparent)]
pub struct DistanceLabel(u8);

impl DistanceLabel {
    /// The label numbered `n`, if it is at least 1.
    pub fn new(n: u8) -> Option<Self> {
        (n >= 1).then_some(DistanceLabel(n))
    }

    /// Labels 1 to `count`.
    pub fn first(count: u8) -> impl Iterator<Item = DistanceLabel> {
        (1..=count).map(DistanceLabel)
    }

    /// Its number.
    pub fn number(self) -> u8 {
        self.0
    }

    /// Metres beyond the anchor's footprint.
    pub fn gap(self) -> f32 {
        FIRST_DISTANCE + f32::from(self.0 - 1) * DISTANCE_STEP
    }

    /// The stand point along `direction` around a footprint of `size_xy`, anchor frame.
    pub fn point(self, direction: DirectionLabel, size_xy: [f32; 2]) -> [f32; 2] {
        direction.point(size_xy, self.gap())
    }
}

impl fmt::Display for DistanceLabel {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.0)
    }
}

/// A facing arrow at a stand point, 1–8 (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(transparent)]
pub struct FacingLabel(u8);

impl FacingLabel {
    /// Facing the target (or anchor).
    pub const TOWARDS: FacingLabel = FacingLabel(1);
    /// Facing away from the target (e.g. to sit down on it).
    pub const AWAY: FacingLabel = FacingLabel(5);

    /// Every label, 1 to 8.
    pub fn all() -> impl Iterator<Item = FacingLabel> {
        (1..=8).map(FacingLabel)
    }

    /// The label numbered `n`, if it is 1–8.
    pub fn new(n: u8) -> Option<Self> {
        (1..=8).contains(&n).then_some(FacingLabel(n))
    }

    /// Its number, 1–8.
    pub fn number(self) -> u8 {
        self.0
    }

    /// Degrees counter-clockwise from the direction towards the anchor: 0, 45, ..., 315.
    pub fn degrees(self) -> u16 {
        u16::from(self.0 - 1) * 45
    }

    /// Unit facing on the floor, for a stand point at `stand` looking at `towards` (same frame).
    pub fn facing(self, stand: [f32; 2], towards: [f32; 2]) -> [f32; 2] {
        let base = (towards[1] - stand[1]).atan2(towards[0] - stand[0]);
        let (s, c) = (base + f32::from(self.0 - 1) * FRAC_PI_4).sin_cos();
        [c, s]
    }
}

impl fmt::Display for FacingLabel {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.0)
    }
}

/// A cell of the 8×8 key-joint grid, 1–64, row-major from the top-left.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(transparent)]
pub struct GridLabel(u8);

impl GridLabel {
    /// The label numbered `n`, if it is 1–64.
    pub fn new(n: u8) -> Option<Self> {
        (1..=GRID_SIDE * GRID_SIDE)
            .contains(&n)
            .then_some(GridLabel(n))
    }

    /// The label of `row` and `column`, both 0-based from the top-left; `None` off the grid.
    pub fn at(row: u8, column: u8) -> Option<Self> {
        (row < GRID_SIDE && column < GRID_SIDE).then_some(GridLabel(row * GRID_SIDE + column + 1))
    }

    /// Its number, 1–64.
    pub fn number(self) -> u8 {
        self.0
    }

    /// Row and column, 0-based from the top-left.
    pub fn row_column(self) -> (u8, u8) {
        ((self.0 - 1) / GRID_SIDE, (self.0 - 1) % GRID_SIDE)
    }

    /// The cell centre as fractions of the grid's width and height from its top-left, in (0, 1).
    pub fn fraction(self) -> [f32; 2] {
        let (r, c) = self.row_column();
        let side = f32::from(GRID_SIDE);
        [(f32::from(c) + 0.5) / side, (f32::from(r) + 0.5) / side]
    }

    /// The cell whose centre is nearest to the fractions `[across, down]` of the grid.
    pub fn nearest(fraction: [f32; 2]) -> GridLabel {
        let side = f32::from(GRID_SIDE);
        let cell = |f: f32| ((f * side).floor().clamp(0.0, side - 1.0)) as u8;
        GridLabel(cell(fraction[1]) * GRID_SIDE + cell(fraction[0]) + 1)
    }
}

impl fmt::Display for GridLabel {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.0)
    }
}

/// Direction of a key joint from its target point (paper C.2), as seen in the grid's view.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum JointDirection {
    /// World up.
    Up,
    /// World down.
    Down,
    /// To the left in the image.
    Left,
    /// To the right in the image.
    Right,
    /// Away from the viewer, into the image.
    IntoImage,
    /// Towards the viewer, out of the image.
    OutOfImage,
    /// Towards the target object's centre.
    TowardsCenter,
    /// Along the surface normal at the target point.
    SurfaceNormal,
}

impl JointDirection {
    /// Every option, in the order prompts list them.
    pub const ALL: [JointDirection; 8] = [
        JointDirection::Up,
        JointDirection::Down,
        JointDirection::Left,
        JointDirection::Right,
        JointDirection::IntoImage,
        JointDirection::OutOfImage,
        JointDirection::TowardsCenter,
        JointDirection::SurfaceNormal,
    ];

    /// The words prompts use for it.
    pub fn phrase(self) -> &'static str {
        match self {
            JointDirection::Up => "up",
            JointDirection::Down => "down",
            JointDirection::Left => "left",
            JointDirection::Right => "right",
            JointDirection::IntoImage => "directed into the image",
            JointDirection::OutOfImage => "directed out of the image",
            JointDirection::TowardsCenter => "toward the object center",
            JointDirection::SurfaceNormal => "along the surface normal",
        }
    }

    /// The option a phrase names (case and surrounding space ignored); also accepts
    /// "forward"/"backward" for into/out of the image.
    pub fn parse(text: &str) -> Option<Self> {
        let t = text.trim().trim_end_matches('.').to_ascii_lowercase();
        match t.as_str() {
            "forward" | "into the image" => return Some(JointDirection::IntoImage),
            "backward" | "out of the image" => return Some(JointDirection::OutOfImage),
            _ => {}
        }
        Self::ALL.into_iter().find(|d| d.phrase() == t)
    }

    /// The unit vector it means, given the view's unit floor direction `view` (from the viewer
    /// into the image), the unit surface normal at the target point and the unit vector from
    /// the point to the object's centre (all in one frame, Z up).
    pub fn vector(self, view: [f32; 2], normal: [f32; 3], to_center: [f32; 3]) -> [f32; 3] {
        // Viewer's right: the view direction turned -90° about Z.
        let right = [view[1], -view[0], 0.0];
        match self {
            JointDirection::Up => [0.0, 0.0, 1.0],
            JointDirection::Down => [0.0, 0.0, -1.0],
            JointDirection::Left => [-right[0], -right[1], 0.0],
            JointDirection::Right => right,
            JointDirection::IntoImage => [view[0], view[1], 0.0],
            JointDirection::OutOfImage => [-view[0], -view[1], 0.0],
            JointDirection::TowardsCenter => to_center,
            JointDirection::SurfaceNormal => normal,
        }
    }
}

impl fmt::Display for JointDirection {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.phrase())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: [f32; 2], b: [f32; 2]) -> bool {
        (a[0] - b[0]).abs() < 1e-5 && (a[1] - b[1]).abs() < 1e-5
    }

    #[test]
    fn direction_one_is_in_front_and_labels_go_counter_clockwise() {
        let size = [1.0, 2.0];
        // Front: 0.5 m to the face, 0.4 m beyond.
        assert!(close(DirectionLabel(1).stand_point(size), [0.9, 0.0]));
        // Left (+Y): 1 m to the face.
        assert!(close(DirectionLabel(3).stand_point(size), [0.0, 1.4]));
        assert!(close(DirectionLabel(5).stand_point(size), [-0.9, 0.0]));
        assert!(close(DirectionLabel(7).stand_point(size), [0.0, -1.4]));
        assert_eq!(DirectionLabel(2).side(), "front-left");
        // A diagonal leaves through the nearer face: x reaches 0.5 first.
        let p = DirectionLabel(2).stand_point(size);
        let exit = 0.5 * std::f32::consts::SQRT_2;
        assert!((p[0].hypot(p[1]) - (exit + 0.4)).abs() < 1e-5 && p[0] > 0.0 && p[1] > 0.0);
        for l in DirectionLabel::all() {
            assert_eq!(DirectionLabel::nearest(l.unit()), l);
        }
        assert_eq!(DirectionLabel::new(0), None);
        assert_eq!(DirectionLabel::new(9), None);
    }

    #[test]
    fn distances_start_at_half_a_metre_then_step_a_metre() {
        let gaps: Vec<f32> = DistanceLabel::first(3).map(|d| d.gap()).collect();
        assert_eq!(gaps, vec![0.5, 1.5, 2.5]);
        let p = DistanceLabel(2).point(DirectionLabel(1), [1.0, 1.0]);
        assert!(close(p, [2.0, 0.0]));
    }

    #[test]
    fn facing_one_looks_at_the_anchor_five_away_three_keeps_it_right() {
        let stand = [2.0, 0.0];
        let anchor = [0.0, 0.0];
        assert!(close(
            FacingLabel::TOWARDS.facing(stand, anchor),
            [-1.0, 0.0]
        ));
        assert!(close(FacingLabel::AWAY.facing(stand, anchor), [1.0, 0.0]));
        // Facing -X then turned 90° counter-clockwise: facing -Y, the anchor on the right.
        assert!(close(FacingLabel(3).facing(stand, anchor), [0.0, -1.0]));
        assert_eq!(FacingLabel(8).degrees(), 315);
    }

    #[test]
    fn grid_is_row_major_from_the_top_left() {
        assert_eq!(GridLabel::at(0, 0), GridLabel::new(1));
        assert_eq!(GridLabel::at(0, 7), GridLabel::new(8));
        assert_eq!(GridLabel::at(7, 7), GridLabel::new(64));
        assert_eq!(GridLabel::new(10).unwrap().row_column(), (1, 1));
        assert_eq!(GridLabel::new(65), None);
        for n in 1..=64 {
            let g = GridLabel::new(n).unwrap();
            assert_eq!(GridLabel::nearest(g.fraction()), g);
        }
    }

    #[test]
    fn joint_directions_parse_their_phrases_and_right_is_the_viewers_right() {
        for d in JointDirection::ALL {
            assert_eq!(JointDirection::parse(&d.phrase().to_uppercase()), Some(d));
        }
        assert_eq!(JointDirection::parse("sideways"), None);
        // Looking along +X, the viewer's right is -Y.
        let v = JointDirection::Right.vector([1.0, 0.0], [0.0; 3], [0.0; 3]);
        assert_eq!(v, [0.0, -1.0, 0.0]);
    }
}
