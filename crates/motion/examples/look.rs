//! Renders the first clip of each named kind (seed 7) into one sheet, for eyeballing:
//! `cargo run -p bibo_motion --example look -- OUT.png VIEW_YAW Walk SitDown ...`
use bibo_motion::corpus::generate_clip;
use bibo_motion::render::filmstrip;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let out = &args[0];
    let yaw: f32 = args[1].parse().unwrap();
    let mut strips = Vec::new();
    for name in &args[2..] {
        let clip = (0..2000u64)
            .map(|i| generate_clip(7, i, 5))
            .find(|c| &format!("{:?}", c.kind) == name)
            .unwrap();
        let n = clip.joints.len();
        let picks: Vec<usize> = (0..8).map(|k| k * (n - 1) / 7).collect();
        println!("{name} {n} frames: {}", clip.captions[0]);
        strips.push(filmstrip(&clip.joints, &picks, yaw));
    }
    let w = strips.iter().map(|s| s.width()).max().unwrap();
    let h = strips.iter().map(|s| s.height()).sum();
    let mut sheet = image::RgbImage::from_pixel(w, h, image::Rgb([255, 255, 255]));
    let mut y = 0;
    for s in &strips {
        image::imageops::replace(&mut sheet, s, 0, y as i64);
        y += s.height();
    }
    sheet.save(out).unwrap();
}
