//! 2-D drawing on images: bitmap text (8×8 font, scaled), numbered badges, discs, lines and
//! arrows. Everything clips at the image border.

use crate::palette::contrasting;
use font8x8::legacy::BASIC_LEGACY;
use image::{Rgb, RgbImage};

/// Width and height in pixels of `text` drawn at `scale`.
pub fn text_size(text: &str, scale: u32) -> (u32, u32) {
    (text.chars().count() as u32 * 8 * scale, 8 * scale)
}

/// Draws `text` with its top-left corner at `(x, y)`; characters outside ASCII become `?`.
pub fn text(img: &mut RgbImage, x: i32, y: i32, text: &str, scale: u32, colour: Rgb<u8>) {
    for (k, ch) in text.chars().enumerate() {
        let code = if ch.is_ascii() {
            ch as usize
        } else {
            '?' as usize
        };
        let glyph = BASIC_LEGACY[code];
        for (row, bits) in glyph.iter().enumerate() {
            for col in 0..8 {
                if bits >> col & 1 == 1 {
                    let gx = x + ((k as u32 * 8 + col) * scale) as i32;
                    let gy = y + (row as u32 * scale) as i32;
                    rect(img, gx, gy, scale, scale, colour);
                }
            }
        }
    }
}

/// Fills the `w × h` rectangle whose top-left corner is `(x, y)`.
pub fn rect(img: &mut RgbImage, x: i32, y: i32, w: u32, h: u32, colour: Rgb<u8>) {
    for yy in y.max(0)..(y + h as i32).min(img.height() as i32) {
        for xx in x.max(0)..(x + w as i32).min(img.width() as i32) {
            img.put_pixel(xx as u32, yy as u32, colour);
        }
    }
}

/// The box a badge for `label` at `scale` covers, centred on `(cx, cy)`: (x, y, w, h).
pub fn badge_box(cx: f64, cy: f64, label: &str, scale: u32) -> (i32, i32, u32, u32) {
    let (tw, th) = text_size(label, scale);
    let (w, h) = (tw + 4 * scale + 2, th + 2 * scale + 2);
    (
        (cx - w as f64 / 2.0).round() as i32,
        (cy - h as f64 / 2.0).round() as i32,
        w,
        h,
    )
}

/// A numbered badge centred on `(cx, cy)`: `fill` with a one-pixel border in the colour
/// that contrasts with it, and the label in that colour.
pub fn badge(img: &mut RgbImage, cx: f64, cy: f64, label: &str, scale: u32, fill: Rgb<u8>) {
    let ink = contrasting(fill);
    let (x, y, w, h) = badge_box(cx, cy, label, scale);
    rect(img, x, y, w, h, ink);
    rect(img, x + 1, y + 1, w - 2, h - 2, fill);
    text(
        img,
        x + 1 + 2 * scale as i32,
        y + 1 + scale as i32,
        label,
        scale,
        ink,
    );
}

/// A filled disc of radius `r` with a `ring`-coloured rim one pixel wide.
pub fn disc(img: &mut RgbImage, cx: f64, cy: f64, r: f64, fill: Rgb<u8>, ring: Rgb<u8>) {
    let ri = r.ceil() as i32 + 1;
    let (x0, y0) = (cx.floor() as i32, cy.floor() as i32);
    for dy in -ri..=ri {
        for dx in -ri..=ri {
            let (px, py) = (x0 + dx, y0 + dy);
            let d = ((px as f64 + 0.5 - cx).powi(2) + (py as f64 + 0.5 - cy).powi(2)).sqrt();
            if d <= r {
                let c = if d > r - 1.2 { ring } else { fill };
                plot(img, px, py, c);
            }
        }
    }
}

/// A numbered disc marker: a disc of radius `r` with the label centred in it.
pub fn numbered_disc(
    img: &mut RgbImage,
    cx: f64,
    cy: f64,
    r: f64,
    label: &str,
    scale: u32,
    fill: Rgb<u8>,
) {
    let ink = contrasting(fill);
    disc(img, cx, cy, r, fill, ink);
    let (tw, th) = text_size(label, scale);
    text(
        img,
        (cx - tw as f64 / 2.0).round() as i32,
        (cy - th as f64 / 2.0).round() as i32,
        label,
        scale,
        ink,
    );
}

/// A line `width` pixels thick from `a` to `b`.
pub fn line(img: &mut RgbImage, a: (f64, f64), b: (f64, f64), width: f64, colour: Rgb<u8>) {
    let steps = ((b.0 - a.0).abs().max((b.1 - a.1).abs()).ceil() as i32).max(1);
    let r = (width / 2.0).max(0.5);
    for i in 0..=steps {
        let t = i as f64 / steps as f64;
        let (x, y) = (a.0 + (b.0 - a.0) * t, a.1 + (b.1 - a.1) * t);
        if r <= 0.75 {
            plot(img, x.floor() as i32, y.floor() as i32, colour);
        } else {
            disc(img, x, y, r, colour, colour);
        }
    }
}

/// An arrow from `a` to `b` with a head `head` pixels long.
pub fn arrow(
    img: &mut RgbImage,
    a: (f64, f64),
    b: (f64, f64),
    width: f64,
    head: f64,
    colour: Rgb<u8>,
) {
    line(img, a, b, width, colour);
    let ang = (b.1 - a.1).atan2(b.0 - a.0);
    for side in [-1.0, 1.0] {
        let t = ang + std::f64::consts::PI + side * 0.5;
        line(
            img,
            b,
            (b.0 + head * t.cos(), b.1 + head * t.sin()),
            width,
            colour,
        );
    }
}

/// Sets one pixel if it lies in the image.
pub fn plot(img: &mut RgbImage, x: i32, y: i32, colour: Rgb<u8>) {
    if x >= 0 && y >= 0 && (x as u32) < img.width() && (y as u32) < img.height() {
        img.put_pixel(x as u32, y as u32, colour);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_badge_inks_its_digits_in_the_contrasting_colour() {
        let mut img = RgbImage::from_pixel(60, 40, Rgb([255, 255, 255]));
        badge(&mut img, 30.0, 20.0, "12", 2, Rgb([20, 20, 30]));
        let white = img.pixels().filter(|p| p.0 == [255, 255, 255]).count();
        let dark = img.pixels().filter(|p| p.0 == [20, 20, 30]).count();
        let (x, y, w, h) = badge_box(30.0, 20.0, "12", 2);
        // Inside the badge: both fill and ink present; outside untouched.
        assert!(dark > 100 && white > 60 * 40 - (w * h) as usize);
        assert!(x > 0 && y > 0 && x + (w as i32) < 60 && y + (h as i32) < 40);
    }
}
