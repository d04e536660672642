//! PNG bar charts of an evaluation: success by task type, by room size, failure reasons.
//! Drawn with bibo_render's bitmap-font helpers.

use crate::results::Failure;
use crate::table::{Table, TABLE_COLUMNS};
use bibo_render::draw::{rect, text, text_size};
use image::{Rgb, RgbImage};
use std::path::Path;

const WIDTH: u32 = 720;
const HEIGHT: u32 = 360;
const MARGIN: u32 = 40;
const BACKGROUND: Rgb<u8> = Rgb([255, 255, 255]);
const INK: Rgb<u8> = Rgb([30, 30, 30]);
const BAR: Rgb<u8> = Rgb([60, 110, 190]);
const AXIS: Rgb<u8> = Rgb([160, 160, 160]);

/// One bar: its label, its value and the text written above it.
#[derive(Debug, Clone, PartialEq)]
pub struct Bar {
    /// Under the bar.
    pub label: String,
    /// Height, in units of the chart's maximum; `None` draws no bar (nothing measured).
    pub value: Option<f64>,
    /// Above the bar.
    pub caption: String,
}

/// A bar chart with a title; bar heights scale to `max`.
pub fn bar_chart(title: &str, bars: &[Bar], max: f64) -> RgbImage {
    let mut img = RgbImage::from_pixel(WIDTH, HEIGHT, BACKGROUND);
    text(&mut img, MARGIN as i32, 10, title, 2, INK);
    let (x0, y_base) = (MARGIN, HEIGHT - MARGIN);
    let plot_h = HEIGHT - 3 * MARGIN;
    rect(
        &mut img,
        x0 as i32,
        y_base as i32,
        WIDTH - 2 * MARGIN,
        1,
        AXIS,
    );
    let slot = (WIDTH - 2 * MARGIN) / bars.len().max(1) as u32;
    for (k, bar) in bars.iter().enumerate() {
        let x = x0 + k as u32 * slot;
        let h = bar.value.map_or(0, |v| {
            (plot_h as f64 * (v / max.max(f64::MIN_POSITIVE)).clamp(0.0, 1.0)).round() as u32
        });
        if bar.value.is_some() {
            rect(
                &mut img,
                (x + slot / 6) as i32,
                (y_base - h) as i32,
                slot * 2 / 3,
                h,
                BAR,
            );
        }
        let (cw, ch) = text_size(&bar.caption, 1);
        let cx = x as i32 + (slot as i32 - cw as i32) / 2;
        text(
            &mut img,
            cx,
            (y_base - h) as i32 - ch as i32 - 3,
            &bar.caption,
            1,
            INK,
        );
        let (lw, _) = text_size(&bar.label, 1);
        let lx = x as i32 + (slot as i32 - lw as i32) / 2;
        text(&mut img, lx, y_base as i32 + 8, &bar.label, 1, INK);
    }
    img
}

fn percent_bar(label: &str, r: crate::table::Rate) -> Bar {
    Bar {
        label: label.to_string(),
        value: r.percent(),
        caption: r
            .percent()
            .map_or("-".to_string(), |p| format!("{p:.0}% n={}", r.episodes)),
    }
}

/// The three charts of a table: (file name, image).
pub fn charts(table: &Table) -> Vec<(&'static str, RgbImage)> {
    let by_type: Vec<Bar> = TABLE_COLUMNS
        .iter()
        .map(|&c| percent_bar(c.heading(), table.rate(c)))
        .collect();
    let by_size: Vec<Bar> = table
        .by_room_size
        .iter()
        .map(|(bin, r)| percent_bar(bin, *r))
        .collect();
    let max_failures = table.failures.values().copied().max().unwrap_or(0).max(1) as f64;
    let failures: Vec<Bar> = Failure::ALL
        .iter()
        .map(|f| {
            let n = table.failures.get(f).copied().unwrap_or(0);
            Bar {
                label: f.name().to_string(),
                value: Some(n as f64),
                caption: n.to_string(),
            }
        })
        .collect();
    vec![
        (
            "success_by_type.png",
            bar_chart("Success by task type (%)", &by_type, 100.0),
        ),
        (
            "success_by_room_size.png",
            bar_chart("Success by room size (%)", &by_size, 100.0),
        ),
        (
            "failure_reasons.png",
            bar_chart("Failure reasons (episodes)", &failures, max_failures),
        ),
    ]
}

/// Writes the charts into `dir`; returns their file names.
pub fn write_charts(table: &Table, dir: &Path) -> anyhow::Result<Vec<String>> {
    let mut names = Vec::new();
    for (name, img) in charts(table) {
        bibo_render::save_png(&img, &dir.join(name))?;
        names.push(name.to_string());
    }
    Ok(names)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bar_heights_follow_the_values() {
        let bars = [
            Bar {
                label: "a".into(),
                value: Some(100.0),
                caption: "100".into(),
            },
            Bar {
                label: "b".into(),
                value: Some(25.0),
                caption: "25".into(),
            },
            Bar {
                label: "c".into(),
                value: None,
                caption: "-".into(),
            },
        ];
        let img = bar_chart("t", &bars, 100.0);
        let column_height = |k: u32| {
            let slot = (WIDTH - 2 * MARGIN) / 3;
            let x = MARGIN + k * slot + slot / 2;
            (0..HEIGHT).filter(|&y| *img.get_pixel(x, y) == BAR).count() as f64
        };
        let full = column_height(0);
        assert!(
            (full - f64::from(HEIGHT - 3 * MARGIN)).abs() <= 1.0,
            "{full}"
        );
        assert!((column_height(1) / full - 0.25).abs() < 0.02);
        assert_eq!(column_height(2), 0.0);
    }
}
