//! `bibo train vae|denoiser` and `bibo executor metrics` end to end on a tiny corpus and
//! model: the written checkpoints load, and bad inputs fail with an error naming them.

use std::path::Path;
use std::process::{Command, Output};

use bibo_executor::ExecutorModel;
use candle_core::Device;

const TINY: &str = "\
model:
  feature_dim: 263
  frames_per_token: 4
  latent_dim: 8
  text_dim: 384
  prefix_frames: 20
  future_frames: 40
  kl_weight: 1.0e-4
  vae: {hidden: 16, ffn: 32, heads: 2, layers: 1}
  denoiser: {hidden: 16, ffn: 32, heads: 2, layers: 1}
  diffusion: {train_timesteps: 1000, beta_start: 0.00085, beta_end: 0.012, sample_steps: 2, guidance_scale: 7.5, cond_dropout: 0.1}
training: {learning_rate: 1.0e-3, warmup_steps: 1, total_steps: 10, grad_clip: 1.0, seed: 3}
";

fn root() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn bibo(args: &[&str]) -> Output {
    let out = Command::new(env!("CARGO_BIN_EXE_bibo"))
        .args(args)
        .current_dir(root())
        .env("RAYON_NUM_THREADS", "2")
        .output()
        .unwrap();
    eprintln!("bibo {args:?}\n{}", String::from_utf8_lossy(&out.stderr));
    out
}

fn ok(args: &[&str]) -> serde_json::Value {
    let out = bibo(args);
    assert!(out.status.success(), "bibo {args:?} failed");
    serde_json::from_slice(&out.stdout).unwrap()
}

/// A 24-clip procedural corpus with one caption per clip in `dir`.
fn tiny_corpus(dir: &Path) {
    ok(&[
        "motion",
        "corpus",
        "--clips",
        "24",
        "--seed",
        "11",
        "--captions",
        "1",
        "--out",
        dir.to_str().unwrap(),
    ]);
}

#[test]
fn train_both_stages_then_measure_the_checkpoint() {
    let tmp = tempfile::tempdir().unwrap();
    let (corpus, run, config) = (
        tmp.path().join("corpus"),
        tmp.path().join("run"),
        tmp.path().join("tiny.yaml"),
    );
    std::fs::write(&config, TINY).unwrap();
    let s = |p: &Path| p.to_str().unwrap().to_string();
    tiny_corpus(&corpus);
    let common = ["--data", &s(&corpus), "--batch", "4", "--out", &s(&run)];
    let vae = ok(&[
        &["train", "vae", "--config", &s(&config), "--steps", "3"],
        &common[..],
    ]
    .concat());
    assert_eq!(vae["steps"], 3);
    let model = ExecutorModel::load(run.join("vae.safetensors"), &Device::Cpu).unwrap();
    assert_eq!(model.config.training.total_steps, 3);
    assert_eq!(model.config.model.vae.hidden, 16);

    let den = ok(&[&["train", "denoiser", "--steps", "2"], &common[..]].concat());
    assert_eq!(den["steps"], 2);
    assert!(den["final_loss"].as_f64().unwrap().is_finite());
    let ckpt = run.join("denoiser.safetensors");
    ExecutorModel::load(&ckpt, &Device::Cpu).unwrap();

    let resumed = ok(&[
        &[
            "train",
            "denoiser",
            "--steps",
            "3",
            "--resume",
            &s(&run.join("denoiser-000002.safetensors")),
        ],
        &common[..],
    ]
    .concat());
    assert_eq!(resumed["steps"], 3);

    let metrics = ok(&[
        "executor",
        "metrics",
        "--checkpoint",
        &s(&ckpt),
        "--data",
        &s(&corpus),
        "--windows",
        "2",
    ]);
    assert!(metrics["vae_reconstruction_mpjpe_mm"].as_f64().unwrap() > 0.0);
    for key in ["location_m", "facing_rad", "speed_mps"] {
        assert!(
            metrics["control_mae"][key].as_f64().unwrap().is_finite(),
            "{key}"
        );
    }
    assert_eq!(
        metrics["control_mae"]["key_joints_m"]
            .as_object()
            .unwrap()
            .len(),
        6
    );
}

#[test]
fn bad_inputs_are_errors_naming_them() {
    let tmp = tempfile::tempdir().unwrap();
    let missing = tmp.path().join("no-corpus");
    let out = bibo(&["train", "vae", "--data", missing.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && err.contains("no-corpus"), "{err}");

    let bad = tmp.path().join("bad.safetensors");
    std::fs::write(&bad, b"not a checkpoint").unwrap();
    let out = bibo(&["executor", "metrics", "--checkpoint", bad.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success() && err.contains("bad.safetensors"),
        "{err}"
    );
}

/// Where `scripts/install-test-deps.sh` (Debian's `assimp-testmodels`) puts two real CMU clips.
const CMU_DIR: &str = "/usr/share/assimp/models/BVH";

#[test]
fn training_mixes_the_procedural_corpus_with_imported_cmu_mocap_by_weight() {
    let tmp = tempfile::tempdir().unwrap();
    let s = |p: &Path| p.to_str().unwrap().to_string();
    let (corpus, mocap, imported, run, config) = (
        tmp.path().join("corpus"),
        tmp.path().join("mocap"),
        tmp.path().join("imported"),
        tmp.path().join("run"),
        tmp.path().join("tiny.yaml"),
    );
    std::fs::write(&config, TINY).unwrap();
    std::fs::create_dir_all(&mocap).unwrap();
    for clip in ["01_01.bvh", "01_03.bvh"] {
        let from = Path::new(CMU_DIR).join(clip);
        assert!(
            from.exists(),
            "{}: run scripts/install-test-deps.sh",
            from.display()
        );
        std::fs::copy(&from, mocap.join(clip)).unwrap();
    }
    tiny_corpus(&corpus);
    let out = bibo(&[
        "motion",
        "import",
        &s(&mocap),
        "--out",
        &s(&imported),
        "--caption",
        "A person moves about.",
    ]);
    assert!(out.status.success());
    let mix = [
        "--data",
        &s(&corpus),
        "--data",
        &s(&imported),
        "--batch",
        "4",
        "--out",
        &s(&run),
    ];
    let out = bibo(
        &[
            &["train", "vae", "--config", &s(&config), "--steps", "2"],
            &mix[..],
            &["--data-weights", "3,1"],
        ]
        .concat(),
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert!(err.contains("mixing") && err.contains("weight 3"), "{err}");
    // Both CMU clips hash into train: validation comes from the corpus alone, and says so.
    assert!(err.contains("no val clips"), "{err}");
    let summary: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(summary["steps"], 2);
    ExecutorModel::load(run.join("vae.safetensors"), &Device::Cpu).unwrap();
    // Unweighted, the directories share by their windows; the denoiser mixes the same way.
    let den = ok(&[&["train", "denoiser", "--steps", "1"], &mix[..]].concat());
    assert_eq!(den["steps"], 1);

    for (args, named) in [
        (
            vec!["--data-weights", "1"],
            "--data-weights has 1 values for 2",
        ),
        (vec!["--data-weights", "1,0"], "--data-weights 0"),
    ] {
        let out = bibo(&[&["train", "vae", "--steps", "1"], &mix[..], &args[..]].concat());
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success() && err.contains(named), "{err}");
    }
    let out = bibo(&[
        "executor",
        "metrics",
        "--checkpoint",
        &s(&run.join("vae.safetensors")),
        "--data",
        &s(&corpus),
        "--data",
        &s(&imported),
    ]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success() && err.contains("give --data once"),
        "{err}"
    );
}
