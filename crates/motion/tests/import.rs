//! `bibo motion import` on the real CMU clips of Debian's `assimp-testmodels`
//! (`scripts/install-test-deps.sh` installs it): the HumanML3D directory it writes reads
//! back, captions come from sidecars or the fallback, and bad folders are named.

mod common;
use common::*;

use std::path::Path;

use bibo_motion::import::{import_bvh, ImportError, ImportOptions};
use bibo_motion::{BvhOptions, HumanMl3d, Split};

fn options(input: &Path, captions: &[&str]) -> ImportOptions {
    ImportOptions {
        input: input.to_path_buf(),
        captions: captions.iter().map(|c| c.to_string()).collect(),
        bvh: BvhOptions::default(),
    }
}

#[test]
fn two_cmu_clips_import_into_a_dataset_that_reads_back() {
    let tmp = tempfile::tempdir().unwrap();
    let input = tmp.path().join("mocap");
    std::fs::create_dir_all(input.join("subject01")).unwrap();
    std::fs::copy(cmu_clip("01_01.bvh"), input.join("subject01/01_01.bvh")).unwrap();
    std::fs::copy(cmu_clip("01_03.bvh"), input.join("01_03.bvh")).unwrap();
    std::fs::write(
        input.join("subject01/01_01.txt"),
        "A person climbs and jumps.\n\nSomeone plays on a playground.\n",
    )
    .unwrap();
    let out = tmp.path().join("dataset");
    let report = import_bvh(&options(&input, &["A person moves about."]), &out).unwrap();
    assert_eq!(report.clips, 2);
    assert_eq!(report.rigs.get("CMU"), Some(&2));
    assert_eq!(report.splits.iter().sum::<usize>(), 2);
    let ids: Vec<&String> = report.sources.keys().collect();
    assert_eq!(ids, ["01_03", "subject01_01_01"]);

    let data = HumanMl3d::open(&out).unwrap();
    let listed: usize = [Split::Train, Split::Val, Split::Test]
        .iter()
        .map(|s| data.split_ids(*s).unwrap().len())
        .sum();
    assert_eq!(listed, 2);
    // 2752 frames at 120 fps: 459 frames at 20 fps, 458 feature rows.
    let features = data.read_features("subject01_01_01").unwrap();
    assert_eq!(features.rows(), 458);
    assert_eq!(
        report.frames,
        features.rows() + data.read_features("01_03").unwrap().rows()
    );
    let joints = data.read_joints("subject01_01_01").unwrap();
    assert_eq!(joints.len(), 458);
    let sidecar: Vec<String> = data
        .read_captions("subject01_01_01")
        .unwrap()
        .into_iter()
        .map(|c| c.text)
        .collect();
    assert_eq!(
        sidecar,
        [
            "A person climbs and jumps.",
            "Someone plays on a playground."
        ]
    );
    let fallback = data.read_captions("01_03").unwrap();
    assert_eq!(fallback.len(), 1);
    assert_eq!(fallback[0].text, "A person moves about.");
    assert!(data.read_controls("01_03").unwrap().is_some());
    // The statistics are positive and finite.
    assert!(data.stats().std.iter().all(|s| s.is_finite() && *s > 0.0));
}

#[test]
fn a_clip_without_captions_and_an_empty_folder_are_named() {
    let tmp = tempfile::tempdir().unwrap();
    let input = tmp.path().join("mocap");
    std::fs::create_dir_all(&input).unwrap();
    let out = tmp.path().join("dataset");
    match import_bvh(&options(&input, &[]), &out) {
        Err(ImportError::Empty(p)) => assert_eq!(p, input),
        other => panic!("expected Empty, got {other:?}"),
    }
    std::fs::copy(cmu_clip("01_01.bvh"), input.join("01_01.bvh")).unwrap();
    let err = import_bvh(&options(&input, &[]), &out)
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("01_01.bvh") && err.contains("01_01.txt"),
        "{err}"
    );
    std::fs::write(input.join("broken.bvh"), "HIERARCHY\nROOT Hips {").unwrap();
    let err = import_bvh(&options(&input, &["A person moves."]), &out)
        .unwrap_err()
        .to_string();
    assert!(err.contains("broken.bvh"), "{err}");
}
