//! `bibo compiler`: the instruction compiler's offline figures.

use bibo_compiler::accuracy::evaluate_generated;
use bibo_compiler::vlm::{VlmBackend, VlmParams};
use bibo_compiler::{Backend, OfflinePlanner};
use clap::Subcommand;

/// Subcommands of `bibo compiler`.
#[derive(Debug, Subcommand)]
pub enum CompilerCommand {
    /// Compile every generated task's prompt with the offline planner and score the plans
    /// against the generator's missions (object choice, attributes, pose).
    Accuracy {
        /// Number of generated scenes (dataset indices 0..N).
        #[arg(long, default_value_t = 20)]
        scenes: usize,
        /// Dataset seed (scenes and tasks).
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Also list every task that was not fully right.
        #[arg(long)]
        verbose: bool,
        /// Ask a VLM at this OpenAI-compatible base URL instead of the offline planner
        /// (e.g. http://127.0.0.1:11434/v1); the rest of the endpoint from --vlm-config.
        #[arg(long)]
        vlm_url: Option<String>,
        /// The VLM's model name (with --vlm-url).
        #[arg(long, default_value = "")]
        vlm_model: String,
        /// The VLM config file (with --vlm-url).
        #[arg(long, default_value = "config/vlm.yaml")]
        vlm_config: std::path::PathBuf,
    },
}

fn percent(n: usize, of: usize) -> String {
    if of == 0 {
        return "-".into();
    }
    format!("{:.1}%", 100.0 * n as f64 / of as f64)
}

/// Runs a `bibo compiler` subcommand.
pub fn run(cmd: CompilerCommand) -> anyhow::Result<i32> {
    match cmd {
        CompilerCommand::Accuracy {
            scenes,
            seed,
            verbose,
            vlm_url,
            vlm_model,
            vlm_config,
        } => {
            let vlm = vlm_url.map(|url| VlmParams {
                section: None,
                config_file: vlm_config,
                url,
                model: vlm_model,
            });
            if let Some(params) = &vlm {
                VlmBackend::from_params(params).map_err(anyhow::Error::msg)?;
            }
            let backend = || -> Box<dyn Backend> {
                match &vlm {
                    Some(params) => {
                        Box::new(VlmBackend::from_params(params).expect("checked above"))
                    }
                    None => Box::new(OfflinePlanner),
                }
            };
            let started = std::time::Instant::now();
            let (t, results) = evaluate_generated(scenes, seed, &backend)?;
            let elapsed = started.elapsed().as_secs_f64();
            if verbose {
                for r in results.iter().filter(|r| r.tally.tasks_correct == 0) {
                    println!("not right in {}: {:?}", r.scene, r.prompt);
                    if let Some(f) = &r.failure {
                        println!("  failed: {f}");
                    }
                    println!(
                        "  objects {}/{n}, attributes {}/{n}, poses {}/{n}; actions {:?}",
                        r.tally.objects,
                        r.tally.attributes,
                        r.tally.poses,
                        r.actions,
                        n = r.tally.interactions
                    );
                }
            }
            let planner = if vlm.is_some() {
                "VLM backend"
            } else {
                "offline planner"
            };
            println!("{planner} on {scenes} generated scenes (seed {seed})");
            println!("tasks           {}", t.tasks);
            println!("interactions    {}", t.interactions);
            println!("object choice   {}", percent(t.objects, t.interactions));
            println!("attributes      {}", percent(t.attributes, t.interactions));
            println!("pose            {}", percent(t.poses, t.interactions));
            println!("tasks all right {}", percent(t.tasks_correct, t.tasks));
            println!("tasks failed    {}", t.tasks_failed);
            println!(
                "time            {elapsed:.2} s ({:.1} ms per task)",
                1000.0 * elapsed / t.tasks.max(1) as f64
            );
            Ok(0)
        }
    }
}
