//! The HumanML3D reader against small directories written in the dataset's exact formats.

use std::fs;
use std::path::Path;

use bibo_motion::controls::control_labels;
use bibo_motion::features::{Features, Pose, FEATURE_DIM};
use bibo_motion::humanml3d::{Caption, DatasetError, DatasetWriter, HumanMl3d, Split};
use bibo_motion::npy::write_f32;
use bibo_motion::MeanStd;

fn temp_dir(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("bibo_motion_{name}_{}", std::process::id()));
    let _ = fs::remove_dir_all(&dir);
    fs::create_dir_all(&dir).unwrap();
    dir
}

/// A motion whose every value encodes (frame, joint, axis), so cuts can be checked.
fn tagged_motion(frames: usize) -> (Vec<Pose>, Features) {
    let joints: Vec<Pose> = (0..frames)
        .map(|t| {
            let mut p = [[0.0; 3]; 22];
            for (j, v) in p.iter_mut().enumerate() {
                *v = [t as f32, j as f32 * 0.01, 1.0];
            }
            p
        })
        .collect();
    let feats = (0..frames * FEATURE_DIM)
        .map(|i| (i / FEATURE_DIM) as f32 + 0.5)
        .collect();
    (joints, Features::from_flat(feats).unwrap())
}

fn caption(text: &str, start: f32, end: f32) -> Caption {
    Caption {
        text: text.into(),
        tokens: text.split(' ').map(|w| format!("{w}/X")).collect(),
        start_s: start,
        end_s: end,
    }
}

fn write_dataset(root: &Path) {
    let w = DatasetWriter::create(root).unwrap();
    let (joints, feats) = tagged_motion(150);
    w.write_motion(
        "000001",
        &joints,
        &feats,
        &[
            caption("a person walks forward", 0.0, 0.0),
            caption("someone strolls ahead", 0.0, 0.0),
            caption("the person waves", 1.0, 4.5),
            caption("a too short span", 1.0, 2.0),
        ],
        None,
    )
    .unwrap();
    let (short, short_feats) = tagged_motion(30);
    w.write_motion(
        "000002",
        &short,
        &short_feats,
        &[caption("too short", 0.0, 0.0)],
        None,
    )
    .unwrap();
    let mut stats = MeanStd {
        mean: vec![0.0; FEATURE_DIM],
        std: vec![1.0; FEATURE_DIM],
    };
    stats.mean[3] = 0.9;
    w.write_stats(&stats).unwrap();
    w.write_split(Split::Train, &["000001".into(), "000002".into()])
        .unwrap();
    w.write_split(Split::Test, &["000002".into()]).unwrap();
}

#[test]
fn reads_clips_cut_by_caption_spans() {
    let root = temp_dir("read");
    write_dataset(&root);
    let ds = HumanMl3d::open(&root).unwrap();
    assert_eq!(ds.stats().mean[3], 0.9);
    assert_eq!(
        ds.split_ids(Split::Test).unwrap(),
        vec!["000002".to_string()]
    );
    let clips = ds.load_split(Split::Train).unwrap();
    // 000001 whole (two captions) + its 1.0–4.5 s span; the 20-frame span and the
    // 30-frame motion are shorter than 40 frames and dropped.
    assert_eq!(clips.len(), 2);
    let whole = &clips[0];
    assert_eq!(whole.id, "000001");
    assert_eq!(whole.captions.len(), 2);
    assert_eq!(whole.captions[1].text, "someone strolls ahead");
    assert_eq!(whole.captions[0].tokens[0], "a/X");
    assert_eq!(whole.joints.len(), 150);
    let span = &clips[1];
    assert_eq!(span.joints.len(), 70);
    assert_eq!(
        span.joints[0][0][0], 20.0,
        "span starts at frame 1.0 s × 20"
    );
    assert_eq!(span.features.rows(), 70);
    assert_eq!(span.features.row(0)[0], 20.5);
    assert_eq!(span.captions[0].text, "the person waves");
    fs::remove_dir_all(&root).unwrap();
}

#[test]
fn stored_controls_are_read_back() {
    let root = temp_dir("controls");
    let w = DatasetWriter::create(&root).unwrap();
    let (joints, feats) = tagged_motion(60);
    let labels = control_labels(&joints, &[10]).unwrap();
    w.write_motion(
        "c1",
        &joints,
        &feats,
        &[caption("x", 0.0, 0.0)],
        Some(&labels),
    )
    .unwrap();
    w.write_stats(&MeanStd {
        mean: vec![0.0; FEATURE_DIM],
        std: vec![1.0; FEATURE_DIM],
    })
    .unwrap();
    let ds = HumanMl3d::open(&root).unwrap();
    let clip = &ds.clips("c1").unwrap()[0];
    assert_eq!(clip.controls, labels);
    assert!(clip.controls.key_joints.iter().any(|k| k.frame == 10));
    fs::remove_dir_all(&root).unwrap();
}

#[test]
fn float64_arrays_are_accepted() {
    // HumanML3D's own new_joint_vecs are saved from float64 numpy arrays.
    let root = temp_dir("f64");
    write_dataset(&root);
    let path = root.join("new_joint_vecs").join("000001.npy");
    let file = std::io::BufWriter::new(fs::File::create(&path).unwrap());
    use npyz::WriterBuilder;
    let mut w = npyz::WriteOptions::<f64>::new()
        .default_dtype()
        .shape(&[150, FEATURE_DIM as u64])
        .writer(file)
        .begin_nd()
        .unwrap();
    w.extend((0..150 * FEATURE_DIM).map(|i| (i / FEATURE_DIM) as f64 + 0.25))
        .unwrap();
    w.finish().unwrap();
    let ds = HumanMl3d::open(&root).unwrap();
    assert_eq!(ds.read_features("000001").unwrap().row(3)[7], 3.25);
    fs::remove_dir_all(&root).unwrap();
}

#[test]
fn malformed_files_give_errors_naming_the_file() {
    let root = temp_dir("bad");
    write_dataset(&root);
    let ds = HumanMl3d::open(&root).unwrap();

    let joints = root.join("new_joints").join("000001.npy");
    write_f32(&joints, &[10, 21, 3], &vec![0.0; 630]).unwrap();
    let err = ds.clips("000001").unwrap_err().to_string();
    assert!(
        err.contains("000001.npy") && err.contains("(T, 22, 3)"),
        "{err}"
    );

    fs::write(&joints, b"\x93NUMPY garbage").unwrap();
    let err = ds.clips("000001").unwrap_err().to_string();
    assert!(err.contains("new_joints/000001.npy"), "{err}");

    let texts = root.join("texts").join("000002.txt");
    fs::write(&texts, "fine#a/X#0.0#0.0\nbroken line without fields\n").unwrap();
    let err = ds.read_captions("000002").unwrap_err();
    assert!(
        matches!(err, DatasetError::Caption { line: 2, .. }),
        "{err}"
    );
    assert!(err.to_string().contains("000002.txt:2"), "{err}");

    fs::write(&texts, "bad time#a/X#zero#0.0\n").unwrap();
    assert!(ds
        .read_captions("000002")
        .unwrap_err()
        .to_string()
        .contains("start time"));

    let err = ds.read_features("missing").unwrap_err().to_string();
    assert!(err.contains("missing.npy"), "{err}");

    write_f32(
        &root.join("Std.npy"),
        &[FEATURE_DIM as u64],
        &vec![0.0; FEATURE_DIM],
    )
    .unwrap();
    let err = HumanMl3d::open(&root).unwrap_err().to_string();
    assert!(err.contains("Std.npy") && err.contains("column 0"), "{err}");
    fs::remove_dir_all(&root).unwrap();
}
