//! Colours: one per object category, flat shading by face orientation, and the fixed
//! colours of floor, walls and markers.

use image::Rgb;

/// Floor colour (light wood).
pub const FLOOR_COLOUR: Rgb<u8> = Rgb([214, 196, 168]);
/// Wall colour (off-white).
pub const WALL_COLOUR: Rgb<u8> = Rgb([232, 230, 222]);
/// Factor applied to pixels on face edges.
pub const OUTLINE_DARKEN: f32 = 0.55;
/// Badge fill of object labels.
pub const BADGE: Rgb<u8> = Rgb([20, 20, 30]);
/// Red of direction markers and target objects.
pub const RED: Rgb<u8> = Rgb([215, 30, 30]);
/// Blue of object markers on the bird's-eye map.
pub const BLUE: Rgb<u8> = Rgb([30, 80, 210]);
/// Green of candidate standing points and facing arrows.
pub const GREEN: Rgb<u8> = Rgb([20, 150, 60]);
/// White.
pub const WHITE: Rgb<u8> = Rgb([255, 255, 255]);
/// Black.
pub const BLACK: Rgb<u8> = Rgb([0, 0, 0]);

/// Distinct, mid-brightness colours; categories not listed take one by name hash.
const NAMED: [(&str, [u8; 3]); 23] = [
    ("sofa", [70, 110, 170]),
    ("armchair", [95, 140, 190]),
    ("chair", [150, 100, 60]),
    ("bed", [120, 90, 160]),
    ("desk", [165, 120, 75]),
    ("dining table", [140, 95, 55]),
    ("coffee table", [120, 80, 50]),
    ("side table", [175, 135, 90]),
    ("nightstand", [160, 110, 80]),
    ("tv stand", [90, 90, 100]),
    ("tv", [45, 45, 55]),
    ("monitor", [60, 60, 75]),
    ("wall painting", [200, 150, 40]),
    ("floor lamp", [230, 200, 90]),
    ("desk lamp", [240, 210, 100]),
    ("bookshelf", [130, 85, 45]),
    ("book stack", [190, 60, 60]),
    ("large plant container", [60, 150, 70]),
    ("small plant container", [80, 175, 90]),
    ("trinket", [200, 90, 170]),
    ("cup", [80, 190, 200]),
    ("storage box", [170, 150, 110]),
    ("cabinet", [110, 120, 95]),
];

/// The colour of an object category.
pub fn category_colour(category: &str) -> Rgb<u8> {
    if let Some((_, c)) = NAMED.iter().find(|(n, _)| *n == category) {
        return Rgb(*c);
    }
    // FNV-1a: stable across runs and platforms.
    let h = category.bytes().fold(0xcbf2_9ce4_8422_2325u64, |h, b| {
        (h ^ b as u64).wrapping_mul(0x100_0000_01b3)
    });
    Rgb([
        60 + (h % 150) as u8,
        60 + ((h >> 8) % 150) as u8,
        60 + ((h >> 16) % 150) as u8,
    ])
}

/// A face's colour lit by `cos_light` (cosine between its normal and the light).
pub fn shade(base: Rgb<u8>, cos_light: f64) -> Rgb<u8> {
    let k = 0.55 + 0.45 * cos_light.max(0.0);
    Rgb(base.0.map(|c| (c as f64 * k).min(255.0) as u8))
}

/// Black or white, whichever reads better on `bg`.
pub fn contrasting(bg: Rgb<u8>) -> Rgb<u8> {
    let [r, g, b] = bg.0.map(f32::from);
    if 0.299 * r + 0.587 * g + 0.114 * b > 140.0 {
        BLACK
    } else {
        WHITE
    }
}
