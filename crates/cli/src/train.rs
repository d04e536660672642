//! `bibo train vae|denoiser`: trains the executor's stages on a HumanML3D-format corpus (the
//! procedural corpus by default, generated from its seed when missing), and
//! `bibo executor metrics`: reconstruction and control errors of a checkpoint.

use std::io::{IsTerminal, Write};
use std::ops::ControlFlow;
use std::path::PathBuf;

use anyhow::{bail, Context as _};
use bibo_executor::data::HumanMl3dDir;
use bibo_executor::dataset::WindowOptions;
use bibo_executor::guidance::Guidance;
use bibo_executor::metrics::{control_errors, reconstruction_mpjpe, MetricsOptions};
use bibo_executor::text::TextEncoder;
use bibo_executor::training::{
    load_mixture, load_split, Progress, RunOptions, SplitData, Stage, TrainingRun,
};
use bibo_executor::{ExecutorConfig, ExecutorModel};
use bibo_runtime::Shutdown;
use candle_core::Device;
use clap::{Args, Subcommand, ValueEnum};

/// The stage argument of `bibo train`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum StageArg {
    /// The causal VAE.
    Vae,
    /// The latent denoiser (needs a trained VAE checkpoint).
    Denoiser,
}

/// Where the corpus comes from: a directory, or the procedural corpus of a seed.
#[derive(Debug, Clone, Args)]
pub struct DataArgs {
    /// HumanML3D-format directory; default: the procedural corpus runs/corpus-<clips>-seed<seed>,
    /// generated when missing. `bibo train` takes it more than once to mix corpora (say the
    /// procedural corpus and `bibo motion import`ed mocap); the first one's Mean/Std
    /// normalise them all.
    #[arg(long)]
    pub data: Vec<PathBuf>,
    /// With several `--data`: each one's share of the training windows, comma-separated in
    /// the same order (need not sum to 1); default: in proportion to their windows.
    #[arg(long, value_delimiter = ',')]
    pub data_weights: Vec<f64>,
    /// Clips of the default procedural corpus.
    #[arg(long, default_value_t = 3000)]
    pub corpus_clips: usize,
    /// Seed of the default procedural corpus.
    #[arg(long, default_value_t = 0)]
    pub corpus_seed: u64,
    /// MiniLM model directory (default: BIBO_TEXT_ENCODER_DIR, else the .venv package).
    #[arg(long)]
    pub text_encoder: Option<PathBuf>,
}

/// Arguments of `bibo train`.
#[derive(Debug, Clone, Args)]
pub struct TrainArgs {
    /// Which stage to train.
    #[arg(value_enum)]
    pub stage: StageArg,
    #[command(flatten)]
    pub data: DataArgs,
    /// Model and optimiser configuration (ignored when resuming or training the denoiser:
    /// the checkpoint carries its config).
    #[arg(long, default_value = "config/executor/default.yaml")]
    pub config: PathBuf,
    /// Total steps of the stage (default: training.total_steps of the config).
    #[arg(long)]
    pub steps: Option<usize>,
    /// Windows per batch.
    #[arg(long, default_value_t = 64)]
    pub batch: usize,
    /// Output directory of checkpoints.
    #[arg(long, default_value = "runs/executor")]
    pub out: PathBuf,
    /// Continue from this checkpoint (its .state.safetensors must be next to it).
    #[arg(long)]
    pub resume: Option<PathBuf>,
    /// Warm start: take this checkpoint's weights, normalisation and config, with a fresh
    /// optimiser and a new schedule from step 0 (for a checkpoint without its state file).
    /// With `--vae` (denoiser stage) only its denoiser is taken, behind that VAE.
    #[arg(long, conflicts_with = "resume")]
    pub init: Option<PathBuf>,
    /// The trained VAE for the denoiser stage (default: OUT/vae.safetensors).
    #[arg(long)]
    pub vae: Option<PathBuf>,
    /// Seed of initialisation, noise and data sampling (default: training.seed of the config).
    #[arg(long)]
    pub seed: Option<u64>,
    /// CPU threads (sets RAYON_NUM_THREADS).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Validate every this many steps.
    #[arg(long, default_value_t = 250)]
    pub validate_every: usize,
    /// Batches in a validation.
    #[arg(long, default_value_t = 4)]
    pub validation_batches: usize,
    /// Checkpoint every this many steps.
    #[arg(long, default_value_t = 500)]
    pub checkpoint_every: usize,
}

/// The network argument of `bibo executor engine-time`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum NetworkArg {
    /// The causal VAE.
    Vae,
    /// The denoiser, behind the frozen VAE encoder.
    Denoiser,
}

/// `bibo executor ...` sub-commands.
#[derive(Debug, Clone, Subcommand)]
pub enum ExecutorCommand {
    /// Writes fixed VAE and denoiser training problems with freshly initialised weights,
    /// their losses and gradients, and the losses of `--steps` updates, for another engine
    /// to reproduce (scripts/engine_vs_torch.py).
    EngineExport {
        /// Model configuration.
        #[arg(long, default_value = "config/executor/default.yaml")]
        config: PathBuf,
        /// Samples per problem.
        #[arg(long, default_value_t = 16)]
        batch: usize,
        /// AdamW updates on each problem whose losses are recorded.
        #[arg(long, default_value_t = 200)]
        steps: usize,
        /// Seed of the problems (the weights use the config's training seed).
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Output directory.
        #[arg(long)]
        out: PathBuf,
    },
    /// Times full training steps on random data and the matmul peak; one JSON line per batch.
    EngineTime {
        /// Model configuration.
        #[arg(long, default_value = "config/executor/default.yaml")]
        config: PathBuf,
        /// The trained network.
        #[arg(long, value_enum, default_value_t = NetworkArg::Vae)]
        network: NetworkArg,
        /// Batch sizes.
        #[arg(long, value_delimiter = ',', default_value = "16,64,256")]
        batch: Vec<usize>,
        /// Timed steps per batch size.
        #[arg(long, default_value_t = 10)]
        steps: usize,
        /// Untimed steps first.
        #[arg(long, default_value_t = 2)]
        warmup: usize,
        /// CPU threads (sets RAYON_NUM_THREADS).
        #[arg(long)]
        threads: Option<usize>,
    },
    /// VAE reconstruction MPJPE and control errors (paper Table 9) of a checkpoint on the
    /// held-out (test) split.
    Metrics {
        /// The checkpoint.
        #[arg(long)]
        checkpoint: PathBuf,
        #[command(flatten)]
        data: DataArgs,
        /// Held-out windows per measured signal.
        #[arg(long, default_value_t = 64)]
        windows: usize,
        /// Seed of the window choice and generation noise.
        #[arg(long, default_value_t = 7)]
        seed: u64,
        #[command(flatten)]
        guidance: GuidanceArgs,
        /// CPU threads (sets RAYON_NUM_THREADS).
        #[arg(long)]
        threads: Option<usize>,
    },
}

/// Control guidance of generation (`bibo_executor::guidance`); on by default, as in the
/// executor node; `--guidance-iterations 0` is the paper's sampler.
#[derive(Debug, Clone, clap::Args)]
pub struct GuidanceArgs {
    /// Gradient steps of control guidance per guided DDIM step (0: none, the paper's sampler).
    #[arg(long, default_value_t = Guidance::DEFAULT.iterations)]
    pub guidance_iterations: usize,
    /// Fraction of the linearised control error each guidance step removes.
    #[arg(long, default_value_t = Guidance::DEFAULT.rate)]
    pub guidance_rate: f64,
    /// Longest guidance step in latent space.
    #[arg(long, default_value_t = Guidance::DEFAULT.max_step)]
    pub guidance_max_step: f64,
    /// How many of the last DDIM steps are guided.
    #[arg(long, default_value_t = Guidance::DEFAULT.last_steps)]
    pub guidance_last_steps: usize,
}

impl GuidanceArgs {
    /// The guidance these flags ask for; errors name the flag.
    pub fn guidance(&self) -> anyhow::Result<Guidance> {
        for (flag, v) in [
            ("--guidance-rate", self.guidance_rate),
            ("--guidance-max-step", self.guidance_max_step),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                anyhow::bail!("{flag} {v}: must be a non-negative number");
            }
        }
        Ok(Guidance {
            iterations: self.guidance_iterations,
            rate: self.guidance_rate,
            max_step: self.guidance_max_step,
            last_steps: self.guidance_last_steps,
        })
    }
}

pub(crate) fn set_threads(threads: Option<usize>) {
    if let Some(n) = threads {
        // Read by candle's CPU backend when its thread pool starts, which is later.
        std::env::set_var("RAYON_NUM_THREADS", n.to_string());
    }
}

/// The one corpus directory of a command that reads a single corpus: `--data`, or the
/// procedural corpus of the seed (generated if absent).
pub(crate) fn corpus_dir(args: &DataArgs) -> anyhow::Result<HumanMl3dDir> {
    match corpus_dirs(args)?.as_slice() {
        [(dir, _)] => Ok(dir.clone()),
        _ => bail!("this command reads one corpus: give --data once"),
    }
}

/// The corpus directories of `bibo train` with their weights: every `--data` (weighted by
/// `--data-weights`; `None`: by its window count), or the
/// procedural corpus of the seed (generated if absent).
pub(crate) fn corpus_dirs(args: &DataArgs) -> anyhow::Result<Vec<(HumanMl3dDir, Option<f64>)>> {
    if !args.data_weights.is_empty() && args.data_weights.len() != args.data.len() {
        bail!(
            "--data-weights has {} values for {} --data directories",
            args.data_weights.len(),
            args.data.len()
        );
    }
    if let Some(w) = args
        .data_weights
        .iter()
        .find(|w| !(w.is_finite() && **w > 0.0))
    {
        bail!("--data-weights {w}: each weight must be a positive number");
    }
    let mut out = Vec::new();
    for (k, dir) in args.data.iter().enumerate() {
        if !dir.is_dir() {
            bail!("--data {}: no such directory", dir.display());
        }
        let opened =
            HumanMl3dDir::open(dir).with_context(|| format!("--data {}", dir.display()))?;
        out.push((opened, args.data_weights.get(k).copied()));
    }
    if !out.is_empty() {
        return Ok(out);
    }
    let dir = PathBuf::from(format!(
        "runs/corpus-{}-seed{}",
        args.corpus_clips, args.corpus_seed
    ));
    if !dir.join("new_joint_vecs").is_dir() {
        eprintln!(
            "generating the procedural corpus ({} clips, seed {}) in {}",
            args.corpus_clips,
            args.corpus_seed,
            dir.display()
        );
        let opts = bibo_motion::CorpusOptions {
            clips: args.corpus_clips,
            seed: args.corpus_seed,
            ..Default::default()
        };
        bibo_motion::generate_corpus(&opts, &dir)
            .with_context(|| format!("generating the corpus in {}", dir.display()))?;
    }
    let opened = HumanMl3dDir::open(&dir).with_context(|| format!("--data {}", dir.display()))?;
    Ok(vec![(opened, None)])
}

/// One split of the sources, errors naming the directories. A source of several without
/// clips in the validation split (a small mocap import whose clips all hashed into train)
/// is left out of that split only, and said so.
fn load_sources(
    dirs: &[(HumanMl3dDir, Option<f64>)],
    split: &str,
    windows: WindowOptions,
    encoder: Option<&TextEncoder>,
) -> anyhow::Result<SplitData> {
    let mut used = Vec::with_capacity(dirs.len());
    for (dir, weight) in dirs {
        if split != "train" && dirs.len() > 1 && dir.ids(Some(split))?.is_empty() {
            eprintln!(
                "--data {}: no {split} clips; its {split} share comes from the other directories",
                dir.root().display()
            );
            continue;
        }
        used.push((dir, *weight));
    }
    if used.is_empty() {
        bail!("no --data directory has {split} clips");
    }
    load_mixture(&used, Some(split), windows, encoder).with_context(|| {
        let names: Vec<String> = used
            .iter()
            .map(|(d, _)| d.root().display().to_string())
            .collect();
        format!("loading the {split} split of {}", names.join(", "))
    })
}

pub(crate) fn text_encoder(args: &DataArgs, device: &Device) -> anyhow::Result<TextEncoder> {
    Ok(match &args.text_encoder {
        Some(dir) => TextEncoder::load(dir, device)?,
        None => TextEncoder::locate(&std::env::current_dir()?, device)?,
    })
}

/// Runs `bibo train`; a stop request (Ctrl-C, SIGTERM) ends it after the current step with
/// a resumable checkpoint.
pub fn train(args: TrainArgs, shutdown: &Shutdown) -> anyhow::Result<i32> {
    set_threads(args.threads);
    if args.batch == 0 {
        bail!("--batch must be positive");
    }
    let device = Device::Cpu;
    let stage = match args.stage {
        StageArg::Vae => Stage::Vae,
        StageArg::Denoiser => Stage::Denoiser,
    };
    let dirs = corpus_dirs(&args.data)?;
    let dir = &dirs[0].0;
    let mut model = match (&args.resume, &args.init, stage) {
        (Some(ckpt), _, _) => ExecutorModel::load(ckpt, &device)
            .with_context(|| format!("--resume {}", ckpt.display()))?,
        (None, Some(ckpt), _) => {
            let donor = ExecutorModel::load(ckpt, &device)
                .with_context(|| format!("--init {}", ckpt.display()))?;
            let mut model = match (&args.vae, stage) {
                (Some(vae), Stage::Denoiser) => {
                    let mut model = ExecutorModel::load(vae, &device)
                        .with_context(|| format!("--vae {}", vae.display()))?;
                    model
                        .copy_denoiser_from(&donor)
                        .with_context(|| format!("--init {}", ckpt.display()))?;
                    model
                }
                (Some(_), Stage::Vae) => bail!("--vae is for the denoiser stage"),
                (None, _) => donor,
            };
            if let Some(seed) = args.seed {
                model.config.training.seed = seed;
            }
            model
        }
        (None, None, Stage::Vae) => {
            let mut config = ExecutorConfig::from_file(&args.config)?;
            if let Some(seed) = args.seed {
                config.training.seed = seed;
            }
            let mut model = ExecutorModel::new(config, &device)?;
            let (mean, std) = dir.stats()?;
            model.set_normalisation(&mean, &std)?;
            model
        }
        (None, None, Stage::Denoiser) => {
            let vae = args
                .vae
                .clone()
                .unwrap_or_else(|| args.out.join("vae.safetensors"));
            let mut model = ExecutorModel::load(&vae, &device)
                .with_context(|| format!("the VAE checkpoint (--vae) {}", vae.display()))?;
            if let Some(seed) = args.seed {
                model.config.training.seed = seed;
            }
            model
        }
    };
    if let Some(steps) = args.steps {
        model.config.training.total_steps = steps;
    }
    let steps = model.config.training.total_steps;
    let m = &model.config.model;
    let windows = WindowOptions::new(m.prefix_frames, m.future_frames);
    let encoder = match stage {
        Stage::Denoiser => Some(text_encoder(&args.data, &device)?),
        Stage::Vae => None,
    };
    let started = std::time::Instant::now();
    let train_data = load_sources(&dirs, "train", windows.clone(), encoder.as_ref())?;
    let val_data = load_sources(&dirs, "val", windows, encoder.as_ref())?;
    if dirs.len() > 1 {
        let shares: Vec<String> = dirs
            .iter()
            .map(|(d, w)| {
                let w = w.map_or("its windows".to_string(), |w| format!("weight {w}"));
                format!("{} ({w})", d.root().display())
            })
            .collect();
        eprintln!("{}: mixing {}", stage.name(), shares.join(", "));
    }
    let n = train_data.sampler.counts();
    eprintln!(
        "{}: {} train clips ({} windows, {} moving, {} arriving, {} stance), {} val clips, loaded in {:.1} s",
        stage.name(),
        train_data.corpus.clips.len(),
        n.regular,
        n.moving,
        n.arriving,
        n.stance,
        val_data.corpus.clips.len(),
        started.elapsed().as_secs_f64()
    );
    let options = RunOptions {
        stage,
        steps,
        batch: args.batch,
        validate_every: args.validate_every,
        validation_batches: args.validation_batches,
        checkpoint_every: args.checkpoint_every,
        out_dir: args.out.clone(),
        data_seed: model.config.training.seed.wrapping_add(3),
    };
    let mut run = TrainingRun::new(&model, &train_data, &val_data, options)?;
    if let Some(ckpt) = &args.resume {
        run.resume_from(ckpt)?;
        eprintln!("resumed at step {}", run.step());
    }
    let tty = std::io::stderr().is_terminal();
    let network = match stage {
        Stage::Vae => bibo_executor::engine::Network::Vae,
        Stage::Denoiser => bibo_executor::engine::Network::Denoiser,
    };
    let gflop_per_step =
        bibo_executor::engine::training_flops_per_sample(&model.config.model, network) as f64
            * args.batch as f64
            / 1e9;
    let summary = run.run(|p| {
        print_progress(stage, p, gflop_per_step, tty);
        if shutdown.requested() {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    })?;
    if tty {
        eprintln!();
    }
    if summary.interrupted {
        eprintln!(
            "stopped at step {} of {}: continue with --resume {}",
            summary.steps,
            steps,
            summary.checkpoint.display()
        );
    }
    println!(
        "{}",
        serde_json::json!({
            "stage": stage.name(),
            "steps": summary.steps,
            "interrupted": summary.interrupted,
            "batch": args.batch,
            "final_loss": summary.final_loss,
            "validation_loss": summary.validation_loss,
            "wall_seconds": summary.wall_seconds,
            "checkpoint": summary.checkpoint,
        })
    );
    Ok(if summary.interrupted { 130 } else { 0 })
}

/// One progress line; GFLOP/s counts the matrix products of a step
/// (`engine::training_flops_per_sample` × batch).
fn print_progress(stage: Stage, p: &Progress, gflop_per_step: f64, tty: bool) {
    let val = p
        .validation_loss
        .map_or_else(|| "-".to_string(), |v| format!("{v:.4}"));
    let eta = p.eta_seconds as u64;
    let line = format!(
        "{} {}/{} loss {:.4} val {val} {:.2} steps/s {:.1} GFLOP/s ETA {}m{:02}s",
        stage.name(),
        p.step,
        p.total,
        p.loss,
        p.steps_per_second,
        p.steps_per_second * gflop_per_step,
        eta / 60,
        eta % 60
    );
    if tty {
        eprint!("\r{line}   ");
        let _ = std::io::stderr().flush();
    } else if p.step % 50 == 0 || p.step == p.total {
        eprintln!("{line}");
    }
}

/// Runs `bibo executor ...`.
pub fn executor(cmd: ExecutorCommand) -> anyhow::Result<i32> {
    match cmd {
        ExecutorCommand::EngineExport {
            config,
            batch,
            steps,
            seed,
            out,
        } => {
            use bibo_executor::engine::{export, DenoiserProblem, VaeProblem};
            let device = Device::Cpu;
            let model = ExecutorModel::new(ExecutorConfig::from_file(&config)?, &device)?;
            let mut rng = bibo_executor::rng::SeededRng::new(seed);
            let vae = VaeProblem::random(&model.config.model, batch, &mut rng, &device)?;
            let den = DenoiserProblem::random(&model, batch, &mut rng, &device)?;
            let summary = export(&model, &vae, &den, steps, &out)
                .with_context(|| format!("--out {}", out.display()))?;
            println!("{}", serde_json::to_string(&summary)?);
            Ok(0)
        }
        ExecutorCommand::EngineTime {
            config,
            network,
            batch,
            steps,
            warmup,
            threads,
        } => {
            use bibo_executor::engine::{matmul_peak, time_training, Network};
            set_threads(threads);
            let device = Device::Cpu;
            let model = ExecutorModel::new(ExecutorConfig::from_file(&config)?, &device)?;
            let network = match network {
                NetworkArg::Vae => Network::Vae,
                NetworkArg::Denoiser => Network::Denoiser,
            };
            let peak = matmul_peak(512, 10, &device)?;
            for b in batch {
                let timing = time_training(&model, network, b, warmup, steps, 0)?;
                println!(
                    "{}",
                    serde_json::json!({
                        "engine": "bibo",
                        "config": config,
                        "network": format!("{network:?}").to_lowercase(),
                        "batch": b,
                        "threads": threads,
                        "steps_per_second": timing.steps_per_second,
                        "gflops": timing.gflops,
                        "matmul_peak_gflops": peak,
                    })
                );
            }
            Ok(0)
        }
        ExecutorCommand::Metrics {
            checkpoint,
            data,
            windows,
            seed,
            guidance,
            threads,
        } => {
            set_threads(threads);
            let device = Device::Cpu;
            let model = ExecutorModel::load(&checkpoint, &device)
                .with_context(|| format!("--checkpoint {}", checkpoint.display()))?;
            let dir = corpus_dir(&data)?;
            let encoder = text_encoder(&data, &device)?;
            let m = &model.config.model;
            let split = load_split(
                &dir,
                Some("test"),
                WindowOptions::new(m.prefix_frames, m.future_frames),
                Some(&encoder),
            )
            .context("loading the test split")?;
            let guidance = guidance.guidance()?;
            let opts = MetricsOptions {
                windows,
                seed,
                guidance,
            };
            let mpjpe = reconstruction_mpjpe(&model, &split, &opts)?;
            let controls = control_errors(&model, &split, &opts)?;
            let report = serde_json::json!({
                "checkpoint": checkpoint,
                "data": dir.root(),
                "test_clips": split.corpus.clips.len(),
                "guidance": guidance,
                "vae_reconstruction_mpjpe_mm": mpjpe,
                "control_mae": controls,
            });
            println!("{}", serde_json::to_string_pretty(&report)?);
            Ok(0)
        }
    }
}
