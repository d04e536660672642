//! The HumanML3D directory reader on tiny files written by the test.

use std::path::Path;

use bibo_executor::data::{Caption, HumanMl3dDir};
use npyz::WriterBuilder;

fn write_npy(path: &Path, shape: &[u64], values: &[f32]) {
    let file = std::fs::File::create(path).unwrap();
    let mut writer = npyz::WriteOptions::new()
        .default_dtype()
        .shape(shape)
        .writer(file)
        .begin_nd()
        .unwrap();
    writer.extend(values.iter().copied()).unwrap();
    writer.finish().unwrap();
}

fn corpus() -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    let root = dir.path();
    std::fs::create_dir_all(root.join("new_joint_vecs")).unwrap();
    std::fs::create_dir_all(root.join("texts")).unwrap();
    let clip: Vec<f32> = (0..6 * 4).map(|i| i as f32 * 0.5).collect();
    write_npy(&root.join("new_joint_vecs/000002.npy"), &[6, 4], &clip);
    write_npy(&root.join("new_joint_vecs/000001.npy"), &[2, 4], &[0.0; 8]);
    write_npy(&root.join("Mean.npy"), &[4], &[0.1, 0.2, 0.3, 0.4]);
    write_npy(&root.join("Std.npy"), &[4], &[1.0, 2.0, 3.0, 4.0]);
    std::fs::write(
        root.join("texts/000002.txt"),
        "a person walks forward.#a/DET person/NOUN walk/VERB forward/ADV#0.0#0.0\na man sits down.#a/DET man/NOUN#1.5#3.0\n",
    )
    .unwrap();
    std::fs::write(root.join("train.txt"), "000002\n").unwrap();
    dir
}

#[test]
fn reads_clips_captions_stats_and_splits() {
    let dir = corpus();
    let data = HumanMl3dDir::open(dir.path()).unwrap();
    assert_eq!(data.ids(None).unwrap(), ["000001", "000002"]);
    assert_eq!(data.ids(Some("train")).unwrap(), ["000002"]);
    let clip = data.clip("000002").unwrap();
    assert_eq!((clip.frames, clip.feature_dim), (6, 4));
    assert_eq!(clip.features[5], 2.5);
    assert_eq!(
        clip.captions,
        [
            Caption {
                text: "a person walks forward.".into(),
                start: 0.0,
                end: 0.0
            },
            Caption {
                text: "a man sits down.".into(),
                start: 1.5,
                end: 3.0
            },
        ]
    );
    assert!(data.clip("000001").unwrap().captions.is_empty());
    let (mean, std) = data.stats().unwrap();
    assert_eq!(mean, [0.1, 0.2, 0.3, 0.4]);
    assert_eq!(std, [1.0, 2.0, 3.0, 4.0]);
    let t = clip.to_tensor(&candle_core::Device::Cpu).unwrap();
    assert_eq!(t.dims(), &[1, 6, 4]);
}

#[test]
fn a_missing_feature_directory_is_an_error_naming_it() {
    let dir = tempfile::tempdir().unwrap();
    let err = HumanMl3dDir::open(dir.path()).unwrap_err().to_string();
    assert!(err.contains("new_joint_vecs"), "{err}");
}

#[test]
fn a_malformed_npy_file_is_an_error_naming_it() {
    let dir = corpus();
    std::fs::write(dir.path().join("new_joint_vecs/000003.npy"), b"garbage").unwrap();
    let err = HumanMl3dDir::open(dir.path())
        .unwrap()
        .clip("000003")
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("000003.npy") && err.contains("not a .npy file"),
        "{err}"
    );
}

#[test]
fn a_one_dimensional_clip_is_an_error() {
    let dir = corpus();
    write_npy(
        &dir.path().join("new_joint_vecs/000004.npy"),
        &[8],
        &[0.0; 8],
    );
    let err = HumanMl3dDir::open(dir.path())
        .unwrap()
        .clip("000004")
        .unwrap_err()
        .to_string();
    assert!(err.contains("000004.npy") && err.contains("2-D"), "{err}");
}

#[test]
fn a_bad_caption_time_names_the_line() {
    let dir = corpus();
    std::fs::write(
        dir.path().join("texts/000001.txt"),
        "ok#t#0#0\nbad#t#soon#2\n",
    )
    .unwrap();
    let err = HumanMl3dDir::open(dir.path())
        .unwrap()
        .clip("000001")
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("000001.txt") && err.contains("line 2"),
        "{err}"
    );
}
