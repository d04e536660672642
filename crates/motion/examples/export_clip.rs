//! Writes one corpus clip's raw joints and its features in both codec modes as `.npy`, for
//! the cross-check `scripts/check_codec_numpy.py`:
//! `cargo run -p bibo_motion --example export_clip -- OUT_DIR SEED INDEX`
use bibo_motion::corpus::generate_clip;
use bibo_motion::npy::write_f32;
use bibo_motion::{encode, CodecMode, FEATURE_DIM};
use std::path::Path;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let out = Path::new(&args[0]);
    let clip = generate_clip(args[1].parse()?, args[2].parse()?, 5);
    std::fs::create_dir_all(out)?;
    let flat: Vec<f32> = clip.joints.iter().flatten().flatten().copied().collect();
    write_f32(
        &out.join("joints.npy"),
        &[clip.joints.len() as u64, 22, 3],
        &flat,
    )?;
    for (name, mode) in [
        ("dataset", CodecMode::DatasetExact),
        ("causal", CodecMode::Causal { floor_height: 0.0 }),
    ] {
        let enc = encode(&clip.joints, mode)?;
        write_f32(
            &out.join(format!("features_{name}.npy")),
            &[enc.features.rows() as u64, FEATURE_DIM as u64],
            enc.features.as_flat(),
        )?;
    }
    println!("{:?}: {} frames", clip.kind, clip.joints.len());
    Ok(())
}
