//! `bibo eval evaluator` trains the text–motion evaluator on a corpus's train split;
//! `bibo eval motion` writes the paper's Table 3 on its held-out split: R-precision,
//! matching distance, FID and diversity for the real motion, the executor's generated
//! motion (online extension, kinematic) and, with `--physics`, the motion bibo_sim executed,
//! with the PhysDiff plausibility of the executed motion.

use std::io::Write as _;
use std::path::PathBuf;

use anyhow::Context as _;
use bibo_eval::motion_quality::{motion_quality, MotionQuality};
use bibo_eval::physics::frame_weighted;
use bibo_eval::text_motion::{first_captions, train, EvaluatorConfig, TextMotionEvaluator};
use bibo_eval::{plausibility, Plausibility, PlausibilityThresholds};
use bibo_executor::dataset::MotionCorpus;
use bibo_executor::online::{feature_rows, Command, OnlineExtender, OnlineParams};
use bibo_executor::ExecutorModel;
use candle_core::Device;
use clap::Args;
use serde::Serialize;

use crate::executor::Lockstep;
use crate::train::{corpus_dir, set_threads, text_encoder, DataArgs};

/// `bibo eval evaluator`: train the text–motion evaluator.
#[derive(Debug, Clone, Args)]
pub struct EvaluatorArgs {
    #[command(flatten)]
    pub data: DataArgs,
    /// Where the evaluator is written.
    #[arg(long, default_value = "models/evaluator/default.safetensors")]
    pub out: PathBuf,
    /// Training steps.
    #[arg(long, default_value_t = EvaluatorConfig::default().steps)]
    pub steps: usize,
    /// Clips per batch.
    #[arg(long, default_value_t = EvaluatorConfig::default().batch)]
    pub batch: usize,
    /// Seed of the batches.
    #[arg(long, default_value_t = EvaluatorConfig::default().seed)]
    pub seed: u64,
    /// CPU threads (sets RAYON_NUM_THREADS).
    #[arg(long)]
    pub threads: Option<usize>,
}

/// `bibo eval motion`: Table 3 on the held-out split.
#[derive(Debug, Clone, Args)]
pub struct MotionArgs {
    #[command(flatten)]
    pub data: DataArgs,
    /// The text–motion evaluator (`bibo eval evaluator`).
    #[arg(long, default_value = "models/evaluator/default.safetensors")]
    pub evaluator: PathBuf,
    /// The executor checkpoint.
    #[arg(long, default_value = "models/executor/default.safetensors")]
    pub checkpoint: PathBuf,
    /// Test clips evaluated (default: all).
    #[arg(long)]
    pub clips: Option<usize>,
    /// Also execute the generated motion in bibo_sim (rapier, empty room).
    #[arg(long)]
    pub physics: bool,
    /// Seed of the generations and the diversity pairs.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Output directory: motion_quality.json and motion_quality.md.
    #[arg(long)]
    pub out: PathBuf,
    /// CPU threads (sets RAYON_NUM_THREADS).
    #[arg(long)]
    pub threads: Option<usize>,
}

/// Trains and saves the evaluator; prints its report as JSON.
pub fn train_evaluator(args: &EvaluatorArgs, stop: &bibo_runtime::Shutdown) -> anyhow::Result<i32> {
    set_threads(args.threads);
    let device = Device::Cpu;
    let dir = corpus_dir(&args.data)?;
    let text = text_encoder(&args.data, &device)?;
    let train_split = MotionCorpus::load(&dir, Some("train"), 2).context("the train split")?;
    let val_split = MotionCorpus::load(&dir, Some("val"), 2).context("the val split")?;
    let config = EvaluatorConfig {
        steps: args.steps,
        batch: args.batch,
        seed: args.seed,
        ..EvaluatorConfig::default()
    };
    let (mean, std) = (train_split.mean.clone(), train_split.std.clone());
    let evaluator = TextMotionEvaluator::new(config, mean, std, text.dim(), &device)?;
    let report = train(&evaluator, &train_split, &val_split, &text, |step, loss| {
        if step % 50 == 0 || step == args.steps {
            eprint!("\revaluator {step}/{} loss {loss:.4}", args.steps);
            let _ = std::io::stderr().flush();
        }
        !stop.requested()
    })?;
    eprintln!();
    evaluator.save(&args.out)?;
    println!("{}", serde_json::to_string(&report)?);
    eprintln!("wrote {}", args.out.display());
    Ok(if report.steps < args.steps { 130 } else { 0 })
}

/// One row of the written table.
#[derive(Debug, Clone, Serialize)]
struct Row {
    motion: &'static str,
    quality: MotionQuality,
    plausibility: Option<Plausibility>,
}

/// Writes Table 3 for the held-out split.
pub fn motion(args: &MotionArgs) -> anyhow::Result<i32> {
    set_threads(args.threads);
    let device = Device::Cpu;
    let dir = corpus_dir(&args.data)?;
    let evaluator = TextMotionEvaluator::load(&args.evaluator, &device)
        .with_context(|| format!("--evaluator {}", args.evaluator.display()))?;
    let text = text_encoder(&args.data, &device)?;
    let mut test = MotionCorpus::load(&dir, Some("test"), 2).context("the test split")?;
    if let Some(n) = args.clips {
        anyhow::ensure!(n >= 2, "--clips must be at least 2");
        test.clips.truncate(n);
    }
    let reference = MotionCorpus::load(&dir, Some("val"), 2).context("the val split")?;
    let model = ExecutorModel::load(&args.checkpoint, &device)
        .with_context(|| format!("--checkpoint {}", args.checkpoint.display()))?;

    let embed = |clips: &[Vec<f32>]| -> anyhow::Result<Vec<Vec<f32>>> {
        evaluator.embed_motions(&clips.iter().map(Vec::as_slice).collect::<Vec<_>>())
    };
    let features = |c: &MotionCorpus| {
        c.clips
            .iter()
            .map(|c| c.features.clone())
            .collect::<Vec<_>>()
    };
    let real_reference = embed(&features(&reference))?;
    let texts = evaluator.embed_texts(&first_captions(&test, &text)?)?;
    // The caption encoder moves into the extender, its cache holding the captions above.
    let params = OnlineParams {
        seed: args.seed,
        ..OnlineParams::default()
    };
    let mut ex = OnlineExtender::new(model, text, params)?;
    let quality = |motions: &[Vec<f32>], seed| {
        motion_quality(&texts, motions, &real_reference, seed).map_err(anyhow::Error::msg)
    };

    let mut rows = vec![Row {
        motion: "real (test split)",
        quality: quality(&embed(&features(&test))?, args.seed)?,
        plausibility: None,
    }];
    let mut runs = vec![("generated (kinematic loop)", false)];
    if args.physics {
        runs.push(("executed (bibo_sim)", true));
    }
    for (name, physics) in runs {
        let mut motions = Vec::with_capacity(test.clips.len());
        let mut per_clip: Vec<Plausibility> = Vec::new();
        for (i, clip) in test.clips.iter().enumerate() {
            eprint!("\r{name}: clip {}/{}", i + 1, test.clips.len());
            let _ = std::io::stderr().flush();
            ex.restart(args.seed ^ i as u64);
            let mut run = Lockstep::new(&mut ex, physics)?;
            ex.set_command(Command {
                id: 1,
                caption: clip.captions.first().cloned().unwrap_or_default(),
                ..Command::default()
            })?;
            // As many frames as the clip has, up to the evaluator's longest.
            let frames = clip.rows().min(evaluator.config.max_frames);
            while run.executed.len() < frames + 1 {
                run.chunk(&mut ex)?;
            }
            // The motion after the standing start frame (kinematic: the reference itself).
            let poses = &run.executed[1..=frames];
            let rows = feature_rows(poses, name)?;
            motions.push(rows.iter().flatten().copied().collect::<Vec<f32>>());
            if physics {
                per_clip.extend(plausibility(poses, &PlausibilityThresholds::default()));
            }
        }
        eprintln!();
        rows.push(Row {
            motion: name,
            quality: quality(&embed(&motions)?, args.seed)?,
            // Each clip on its own: every clip starts at the origin, so one concatenated motion
            // would slide a foot at every boundary.
            plausibility: frame_weighted(&per_clip),
        });
    }
    std::fs::create_dir_all(&args.out).with_context(|| format!("--out {}", args.out.display()))?;
    let json = args.out.join("motion_quality.json");
    std::fs::write(&json, serde_json::to_string_pretty(&rows)?)
        .with_context(|| format!("writing {}", json.display()))?;
    let table = markdown(&rows, args, test.clips.len());
    let md = args.out.join("motion_quality.md");
    std::fs::write(&md, &table).with_context(|| format!("writing {}", md.display()))?;
    print!("{table}");
    eprintln!("wrote {} and {}", json.display(), md.display());
    Ok(0)
}

fn markdown(rows: &[Row], args: &MotionArgs, clips: usize) -> String {
    let mut s = format!(
        "Table 3 on the corpus's test split ({clips} clips; FID against the val split), evaluator {}, executor {}.\n\
         Embeddings are unit-norm, so distances lie in [0, 2]; not comparable with HumanML3D numbers.\n\n\
         | motion | R-precision top-1 | top-2 | top-3 | FID | matching distance | diversity |\n|---|---|---|---|---|---|---|\n",
        args.evaluator.display(),
        args.checkpoint.display()
    );
    for r in rows {
        let q = &r.quality;
        let r_precision = match q.r_precision {
            Some(r) => format!("{:.3} | {:.3} | {:.3}", r[0], r[1], r[2]),
            None => "– | – | –".into(),
        };
        s += &format!(
            "| {} | {r_precision} | {:.3} | {:.3} | {:.3} |\n",
            r.motion, q.fid, q.matching_distance, q.diversity
        );
    }
    for r in rows {
        if let Some(p) = &r.plausibility {
            s += &format!(
                "\nPhysDiff plausibility of the {} motion: {}\n",
                r.motion,
                serde_json::to_string(p).unwrap_or_default()
            );
        }
    }
    s
}
