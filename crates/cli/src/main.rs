//! `bibo`: launch the graph, inspect topics and record or play bags, without a ROS install.

use anyhow::Context as _;
use bibo::bag::{play, record, BagReader};
use bibo::launch::{supervisor, LaunchFile};
use bibo::{nodes, topic};
use bibo_runtime::{BiboNode, NodeArgs, Shutdown};
use clap::{Parser, Subcommand};
use std::collections::BTreeMap;
use std::path::PathBuf;
use std::time::Duration;

#[derive(Parser)]
#[command(
    name = "bibo",
    version,
    about = "A VLM-driven physics humanoid as a graph of ROS 2 nodes"
)]
struct Cli {
    /// bibo's share directory (launch_yaml/, config/, models/); default: $BIBO_HOME, else
    /// the tree above the bibo binary, else the working directory.
    #[arg(long, global = true, value_name = "DIR")]
    share: Option<PathBuf>,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Start the nodes of a ROS 2 YAML launch file.
    Launch {
        /// The launch file, e.g. launch_yaml/demo.launch.yaml.
        file: PathBuf,
        /// Launch arguments as NAME:=VALUE.
        args: Vec<String>,
        /// Run all nodes as threads of this process instead of separate processes.
        #[arg(long)]
        in_process: bool,
    },
    /// Run one of bibo's nodes in this process (what `bibo launch` starts per node).
    Node {
        /// The node's executable name; `--list` shows them.
        #[arg(required_unless_present = "list")]
        exec: Option<String>,
        /// List the nodes.
        #[arg(long)]
        list: bool,
        /// ROS arguments: --ros-args -r __node:=NAME -p NAME:=VALUE --params-file FILE.
        #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
        ros_args: Vec<String>,
    },
    /// Inspect and publish topics.
    #[command(subcommand)]
    Topic(TopicCommand),
    /// Record, play and inspect rosbag2 (MCAP) bags.
    #[command(subcommand)]
    Bag(BagCommand),
    /// Generate, describe and check the procedural scene dataset.
    #[command(subcommand)]
    Scene(bibo::scene::SceneCommand),
    /// Motion data: the procedural training corpus.
    #[command(subcommand)]
    Motion(MotionCommand),
    /// Run an instruction through the whole graph: plan, walk, act, record, summarise.
    Run(bibo::run::RunArgs),
    /// Draw the VLM's labelled views of a scene, or an episode video from a bag.
    #[command(subcommand)]
    Render(bibo::render::RenderCommand),
    /// The instruction compiler: offline accuracy figures.
    #[command(subcommand)]
    Compiler(bibo::compiler::CompilerCommand),
    /// The executor's online extension: transition discontinuity per mode, closed-loop walk.
    #[command(subcommand)]
    Online(bibo::executor::ExecutorTool),
    /// Train the executor's VAE or denoiser.
    Train(bibo::train::TrainArgs),
    /// Executor model tools: metrics of a checkpoint.
    #[command(subcommand)]
    Executor(bibo::train::ExecutorCommand),
    /// The evaluation suite: every task of a scene set as lockstep episodes, Table 1 report.
    Eval(bibo::eval::EvalArgs),
}

#[derive(Subcommand)]
enum MotionCommand {
    /// Synthesise the procedural motion corpus in the HumanML3D directory format.
    Corpus {
        /// Number of clips.
        #[arg(long, default_value_t = 2000)]
        clips: usize,
        /// Random seed; the same seed gives byte-identical output.
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Output directory.
        #[arg(long)]
        out: PathBuf,
        /// Captions per clip.
        #[arg(long, default_value_t = 5)]
        captions: usize,
    },
    /// Import a folder of BVH files (CMU, Mixamo, Biovision rigs) into the HumanML3D
    /// directory format; each clip's captions come from `<name>.txt` beside it (one per
    /// line), else from `--caption`.
    Import {
        /// The folder searched recursively for `*.bvh`.
        input: PathBuf,
        /// Output directory.
        #[arg(long)]
        out: PathBuf,
        /// Caption for clips without a sidecar file (repeatable).
        #[arg(long)]
        caption: Vec<String>,
        /// The files' up axis.
        #[arg(long, value_enum, default_value = "y")]
        up: UpArg,
        /// Metres per file unit (default: detected from the rest pose).
        #[arg(long)]
        metres_per_unit: Option<f64>,
    },
}

/// `--up` of `bibo motion import`.
#[derive(Clone, Copy, clap::ValueEnum)]
enum UpArg {
    Y,
    Z,
}

#[derive(Subcommand)]
enum TopicCommand {
    /// List the topics DDS discovery finds.
    List {
        /// Show each topic's type.
        #[arg(short = 't', long)]
        show_types: bool,
        /// Seconds to listen for discovery.
        #[arg(long, default_value_t = 2.0)]
        wait: f64,
    },
    /// Print the messages on a topic.
    Echo {
        /// Topic name, e.g. /agent_status.
        topic: String,
        /// Message type, when the topic is neither bibo's nor discovered.
        #[arg(long = "type")]
        type_name: Option<String>,
        /// Stop after this many messages.
        #[arg(short = 'n', long)]
        count: Option<u64>,
        /// Stop after this many seconds.
        #[arg(long)]
        timeout: Option<f64>,
        /// Output format.
        #[arg(long, value_enum, default_value_t = topic::EchoFormat::Yaml)]
        format: topic::EchoFormat,
    },
    /// Publish a message given as YAML (fields left out take their defaults).
    Pub {
        /// Topic name, e.g. /instruction.
        topic: String,
        /// Message type, e.g. std_msgs/msg/String.
        type_name: String,
        /// The message as YAML, e.g. "{data: have a rest}".
        #[arg(default_value = "{}")]
        yaml: String,
        /// How many times to publish.
        #[arg(short = 't', long, default_value_t = 1)]
        times: u64,
        /// Publishing rate, Hz.
        #[arg(short = 'r', long, default_value_t = 1.0)]
        rate: f64,
        /// Seconds to wait for a subscriber before publishing.
        #[arg(long, default_value_t = 3.0)]
        wait_matched: f64,
    },
    /// Print the rate of messages on a topic.
    Hz {
        /// Topic name.
        topic: String,
        /// Message type, when the topic is neither bibo's nor discovered.
        #[arg(long = "type")]
        type_name: Option<String>,
        /// Stop after this many seconds.
        #[arg(long)]
        duration: Option<f64>,
    },
    /// List the message types bibo knows, or show one type's definition.
    Types {
        /// A type name, e.g. bibo_msgs/msg/MotionChunk.
        name: Option<String>,
    },
}

#[derive(Subcommand)]
enum BagCommand {
    /// Record topics into a new rosbag2 directory until Ctrl-C.
    Record {
        /// Output directory (must not exist); default bibo_bag_<time>.
        #[arg(short = 'o', long)]
        output: Option<PathBuf>,
        /// Topics to record.
        topics: Vec<String>,
        /// Record every discovered topic of a known type.
        #[arg(short = 'a', long)]
        all: bool,
        /// Stop after this many seconds.
        #[arg(long)]
        duration: Option<f64>,
        /// Stop after this many messages.
        #[arg(long)]
        max_messages: Option<u64>,
    },
    /// Republish a bag with its original timing.
    Play {
        /// The bag directory.
        dir: PathBuf,
        /// Time scale (2.0 = twice as fast).
        #[arg(short = 'r', long, default_value_t = 1.0)]
        rate: f64,
        /// Publish /clock from the bag's time stamps.
        #[arg(long)]
        clock: bool,
        /// Only these topics.
        #[arg(long, num_args = 1..)]
        topics: Vec<String>,
        /// Seconds to wait for subscribers before playing.
        #[arg(long, default_value_t = 2.0)]
        wait_matched: f64,
    },
    /// Describe a bag: duration, topics, types and message counts.
    Info {
        /// The bag directory.
        dir: PathBuf,
    },
    /// The root assist's and the furniture's forces of a recorded run, in body weights.
    Forces {
        /// The bag directory.
        dir: PathBuf,
    },
}

fn tool_node(shutdown: Shutdown) -> anyhow::Result<BiboNode> {
    let name = format!("bibo_cli_{}", std::process::id());
    Ok(BiboNode::new(&name, &NodeArgs::default(), shutdown)?)
}

fn secs(s: f64, what: &str) -> anyhow::Result<Duration> {
    Duration::try_from_secs_f64(s)
        .map_err(|_| anyhow::anyhow!("{what} must be a non-negative number of seconds, got {s}"))
}

fn run(cli: Cli) -> anyhow::Result<i32> {
    // Installed only by the commands that watch the flag: the others keep the default
    // action, so Ctrl-C ends them at once instead of being swallowed.
    let stop_flag = Shutdown::on_signals;
    if let Some(dir) = cli.share {
        bibo::share::set_flag(dir);
    }
    match cli.command {
        Command::Scene(cmd) => bibo::scene::run(cmd),
        Command::Run(args) => {
            let (ending, summary) = bibo::run::run(&args.options()?, &stop_flag()?)?;
            println!("{summary}");
            Ok(ending.exit_code())
        }
        Command::Render(cmd) => bibo::render::run(cmd),
        Command::Compiler(cmd) => bibo::compiler::run(cmd),
        Command::Online(cmd) => bibo::executor::run(cmd),
        Command::Train(args) => bibo::train::train(args, &stop_flag()?),
        Command::Executor(cmd) => bibo::train::executor(cmd),
        Command::Eval(args) => bibo::eval::run(&args, &stop_flag()?),
        Command::Launch {
            file,
            args,
            in_process,
        } => {
            let mut settings = BTreeMap::new();
            for a in args {
                let (k, v) = a
                    .split_once(":=")
                    .with_context(|| format!("launch argument '{a}' must be NAME:=VALUE"))?;
                settings.insert(k.to_string(), v.to_string());
            }
            let launch = LaunchFile::load(&file, &settings)?;
            let shutdown = stop_flag()?;
            if in_process {
                supervisor::run_in_process(&launch, &shutdown)?;
                Ok(0)
            } else {
                let failures = supervisor::run_processes(&launch, &shutdown)?;
                Ok(i32::from(failures > 0))
            }
        }
        Command::Node {
            exec,
            list,
            ros_args,
        } => {
            if list {
                for n in nodes::NODES {
                    println!("{:16} {}", n.exec, n.about);
                }
                return Ok(0);
            }
            let exec = exec.unwrap_or_default();
            let entry = nodes::find(&exec)
                .with_context(|| format!("no bibo node '{exec}' (see `bibo node --list`)"))?;
            let args = NodeArgs::parse(ros_args)?;
            let shutdown = stop_flag()?;
            supervisor::watch_parent(shutdown.clone(), entry.exec);
            if let Some(grace) = entry.stop_grace {
                exit_after_stop(shutdown.clone(), grace, entry.exec);
            }
            let node = BiboNode::new(entry.default_name, &args, shutdown)?;
            (entry.run)(node)?;
            Ok(0)
        }
        Command::Topic(cmd) => {
            let mut node = tool_node(stop_flag()?)?;
            match cmd {
                TopicCommand::List { show_types, wait } => {
                    topic::list(&node, secs(wait, "--wait")?, show_types)?
                }
                TopicCommand::Echo {
                    topic: t,
                    type_name,
                    count,
                    timeout,
                    format,
                } => {
                    let ty = topic::resolve_type(
                        &node,
                        &t,
                        type_name.as_deref(),
                        Duration::from_secs(3),
                    )?;
                    let timeout = timeout.map(|s| secs(s, "--timeout")).transpose()?;
                    let seen = topic::echo(&mut node, &t, &ty, count, timeout, format)?;
                    if count.is_some_and(|c| seen < c) {
                        anyhow::bail!(
                            "{t}: received {seen} of {} message(s) before stopping",
                            count.unwrap_or(0)
                        );
                    }
                }
                TopicCommand::Pub {
                    topic: t,
                    type_name,
                    yaml,
                    times,
                    rate,
                    wait_matched,
                } => {
                    let ty = topic::resolve_type(&node, &t, Some(&type_name), Duration::ZERO)?;
                    topic::publish(
                        &mut node,
                        &t,
                        &ty,
                        &yaml,
                        times,
                        rate,
                        secs(wait_matched, "--wait-matched")?,
                    )?
                }
                TopicCommand::Hz {
                    topic: t,
                    type_name,
                    duration,
                } => {
                    let ty = topic::resolve_type(
                        &node,
                        &t,
                        type_name.as_deref(),
                        Duration::from_secs(3),
                    )?;
                    topic::hz(
                        &mut node,
                        &t,
                        &ty,
                        duration.map(|d| secs(d, "--duration")).transpose()?,
                    )?
                }
                TopicCommand::Types { name } => topic::types(name.as_deref())?,
            }
            Ok(0)
        }
        Command::Motion(MotionCommand::Import {
            input,
            out,
            caption,
            up,
            metres_per_unit,
        }) => {
            let opts = bibo_motion::import::ImportOptions {
                input,
                captions: caption,
                bvh: bibo_motion::BvhOptions {
                    metres_per_unit,
                    up: match up {
                        UpArg::Y => bibo_motion::bvh::UpAxis::Y,
                        UpArg::Z => bibo_motion::bvh::UpAxis::Z,
                    },
                },
            };
            let report = bibo_motion::import::import_bvh(&opts, &out)?;
            print_written(&report, report.clips, report.frames, &out)?;
            Ok(0)
        }
        Command::Motion(MotionCommand::Corpus {
            clips,
            seed,
            out,
            captions,
        }) => {
            let opts = bibo_motion::CorpusOptions {
                clips,
                seed,
                captions_per_clip: captions,
                ..Default::default()
            };
            let report = bibo_motion::generate_corpus(&opts, &out)?;
            print_written(&report, report.clips, report.frames, &out)?;
            Ok(0)
        }
        Command::Bag(cmd) => match cmd {
            BagCommand::Forces { dir } => match bibo::bag::forces::bag_forces(&dir)? {
                Some(f) => {
                    print!("{}", bibo::run::summary::ForceLines(&f));
                    Ok(0)
                }
                None => anyhow::bail!(
                    "{}: no /feedback frame with its /sim/root_assist sample (recorded before \
                     the simulator published it?)",
                    dir.display()
                ),
            },
            BagCommand::Info { dir } => {
                let bag = BagReader::open(&dir)?;
                for note in bag.notes() {
                    println!("Note:              {note}");
                }
                let counts = bag.counts()?;
                let info = bag.info();
                println!("Files:             {}", info.relative_file_paths.join(", "));
                println!("Storage id:        {}", info.storage_identifier);
                println!(
                    "Duration:          {:.3} s",
                    info.duration.nanoseconds as f64 / 1e9
                );
                println!(
                    "Start:             {:.3} s",
                    info.starting_time.nanoseconds_since_epoch as f64 / 1e9
                );
                println!("Messages:          {}", info.message_count);
                println!("Topic information:");
                for t in &info.topics_with_message_count {
                    let found = counts.get(&t.topic_metadata.name).copied().unwrap_or(0);
                    println!(
                        "  Topic: {} | Type: {} | Count: {} | Serialization Format: {}",
                        t.topic_metadata.name,
                        t.topic_metadata.type_name,
                        t.message_count,
                        t.topic_metadata.serialization_format
                    );
                    if found != t.message_count {
                        anyhow::bail!(
                            "{}: metadata.yaml says {} message(s) on {}, the MCAP file holds {found}",
                            dir.display(),
                            t.message_count,
                            t.topic_metadata.name
                        );
                    }
                }
                Ok(0)
            }
            BagCommand::Record {
                output,
                topics,
                all,
                duration,
                max_messages,
            } => {
                if topics.is_empty() && !all {
                    anyhow::bail!("name the topics to record, or pass --all");
                }
                let out = output.unwrap_or_else(|| {
                    let t = std::time::SystemTime::now()
                        .duration_since(std::time::UNIX_EPOCH)
                        .unwrap_or_default();
                    PathBuf::from(format!("bibo_bag_{}", t.as_secs()))
                });
                let mut node = tool_node(stop_flag()?)?;
                let opts = record::RecordOptions {
                    topics,
                    all,
                    duration: duration.map(|d| secs(d, "--duration")).transpose()?,
                    max_messages,
                    discovery_wait: Duration::from_secs(3),
                };
                let n = record::record(&mut node, &out, &opts)?;
                eprintln!("recorded {n} message(s) into {}", out.display());
                Ok(0)
            }
            BagCommand::Play {
                dir,
                rate,
                clock,
                topics,
                wait_matched,
            } => {
                let mut node = tool_node(stop_flag()?)?;
                let opts = play::PlayOptions {
                    rate,
                    clock,
                    topics,
                    wait_matched: secs(wait_matched, "--wait-matched")?,
                };
                let n = play::play(&mut node, &dir, &opts)?;
                eprintln!("played {n} message(s) from {}", dir.display());
                Ok(0)
            }
        },
    }
}

/// Ends this process `grace` after a stop was asked for (SIGINT, SIGTERM) if the node's loop
/// has not returned by then (it returns into `main`, which exits first): a node blocked in
/// a call that cannot see the flag (the compiler in a VLM request) still stops in time.
fn exit_after_stop(shutdown: Shutdown, grace: Duration, exec: &'static str) {
    std::thread::spawn(move || {
        while !shutdown.requested() {
            std::thread::sleep(Duration::from_millis(20));
        }
        std::thread::sleep(grace);
        eprintln!(
            "bibo node {exec}: still busy {:.1} s after the stop signal (a request in flight); \
             exiting now",
            grace.as_secs_f64()
        );
        std::process::exit(0);
    });
}

/// Keeps freed buffers in the heap for reuse. glibc hands every block over its mmap
/// threshold back to the kernel when it is freed, so each training step's activations and
/// gradients came back as fresh pages to fault in and zero: with this, VAE training steps
/// run 15-25 % faster (docs/executor.md, "Engine").
fn tune_allocator() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    // SAFETY: mallopt only sets allocator parameters; it is called before any other thread
    // starts.
    unsafe {
        libc::mallopt(libc::M_MMAP_THRESHOLD, 256 << 20);
        libc::mallopt(libc::M_TRIM_THRESHOLD, 1 << 30);
    }
}

fn main() {
    tune_allocator();
    bibo_runtime::logging::init();
    let code = match run(Cli::parse()) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("bibo: error: {e:#}");
            1
        }
    };
    std::process::exit(code);
}

/// Prints what `bibo motion corpus` or `import` wrote: the report as JSON, a summary line.
fn print_written(
    report: &impl serde::Serialize,
    clips: usize,
    frames: usize,
    out: &std::path::Path,
) -> anyhow::Result<()> {
    println!("{}", serde_json::to_string_pretty(report)?);
    eprintln!("wrote {clips} clips ({frames} frames) to {}", out.display());
    Ok(())
}
