//! Writes a procedural corpus: `cargo run --release -p bibo_motion --example generate_corpus -- CLIPS SEED OUT_DIR`
//! (the `bibo motion corpus` CLI calls the same library entry).
use bibo_motion::corpus::{generate_corpus, CorpusOptions};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let opts = CorpusOptions {
        clips: args.first().map_or(Ok(2000), |s| s.parse())?,
        seed: args.get(1).map_or(Ok(0), |s| s.parse())?,
        ..CorpusOptions::default()
    };
    let out = std::path::PathBuf::from(args.get(2).map_or("corpus", String::as_str));
    let started = std::time::Instant::now();
    let report = generate_corpus(&opts, &out)?;
    eprintln!(
        "{} clips in {:.1} s",
        report.clips,
        started.elapsed().as_secs_f64()
    );
    println!("{}", serde_json::to_string_pretty(&report)?);
    Ok(())
}
