//! Fuzzes the parsers with mutants of real files.
//!
//! `cargo run --release -p ego4o-lab --bin fuzz -- run --cases 3000 --out runs/fuzz.json`
//! `cargo run --release -p ego4o-lab --bin fuzz -- case --target bvh --seed 23 --case 17 --write case.bvh`

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::{Duration, Instant};

use clap::{Parser, Subcommand};
use ego4o_lab::fuzz::isolated::{finished_line, run_isolated, started_line};
use ego4o_lab::fuzz::{Seeds, Target, mutant, run_case};

#[derive(Parser)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Every target (or one) in child processes; prints and writes the figures per target.
    Run {
        #[arg(long, value_enum)]
        target: Option<Target>,
        #[arg(long, default_value_t = 3000)]
        cases: u64,
        #[arg(long, default_value_t = 23)]
        seed: u64,
        /// A case silent for longer is a hang.
        #[arg(long, default_value_t = 10)]
        hang_after_s: u64,
        /// The project root (data/ and weights/ under it).
        #[arg(long, default_value = ".")]
        root: PathBuf,
        /// JSON of the figures, `{"<target>": {...}}`.
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Writes the mutant of one case, to reproduce a finding.
    Case {
        #[arg(long, value_enum)]
        target: Target,
        #[arg(long)]
        seed: u64,
        #[arg(long)]
        case: u64,
        #[arg(long, default_value = ".")]
        root: PathBuf,
        #[arg(long)]
        write: PathBuf,
    },
    /// The child of `run` (one target, cases `from..to`, a line per case start and end).
    #[command(hide = true)]
    Worker {
        #[arg(long, value_enum)]
        target: Target,
        #[arg(long)]
        seed: u64,
        #[arg(long)]
        from: u64,
        #[arg(long)]
        to: u64,
        #[arg(long)]
        root: PathBuf,
    },
}

fn main() -> ego4o_lab::Result<()> {
    match Cli::parse().command {
        Command::Run { target, cases, seed, hang_after_s, root, out } => {
            let exe = std::env::current_exe()?;
            let mut figures = BTreeMap::new();
            for target in target.map_or(Target::ALL.to_vec(), |t| vec![t]) {
                let started = Instant::now();
                let result = run_isolated(&exe, &root, target, seed, cases, Duration::from_secs(hang_after_s))?;
                println!(
                    "{}: {} cases, {} panics, {} aborts, {} hangs, slowest {:.0} ms, peak {} MB, {:.0} s",
                    target.key(),
                    result.cases,
                    result.panics,
                    result.aborts,
                    result.hangs,
                    result.slowest_case_ms,
                    result.peak_rss_bytes.unwrap_or(0) >> 20,
                    started.elapsed().as_secs_f64()
                );
                figures.insert(target.key(), result);
            }
            if let Some(out) = out {
                std::fs::write(&out, serde_json::to_string_pretty(&figures)? + "\n")?;
                println!("wrote {}", out.display());
            }
        }
        Command::Case { target, seed, case, root, write } => {
            std::fs::write(&write, mutant(&Seeds::load(&root)?, target, seed, case))?;
            println!("wrote {}", write.display());
        }
        Command::Worker { target, seed, from, to, root } => {
            let seeds = Arc::new(Seeds::load(&root)?);
            std::panic::set_hook(Box::new(|_| {}));
            for case in from..to {
                let bytes = mutant(&seeds, target, seed, case);
                println!("{}", started_line(case));
                let started = Instant::now();
                let outcome = run_case(&seeds, target, &bytes);
                println!("{}", finished_line(case, outcome, started.elapsed()));
            }
        }
    }
    Ok(())
}
