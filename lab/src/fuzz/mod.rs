//! Fuzzing every parser: mutants of real files ([`mutate`]) through each target's whole path
//! ([`targets`]). Case `k` of a run is fully determined by the run's seed and `k`, so any finding
//! can be remade and kept as a regression test.
//!
//! Two ways to run: [`run_in_process`] (the test command's short run: panics caught, hangs timed
//! on a watchdog), and `fuzz run`, which puts each target in a child process of the `fuzz` binary
//! so that an abort (an allocation the system refuses) or a hang is counted and the run goes on
//! after it, with the child's peak memory measured.

pub mod mutate;
pub mod isolated;
pub mod targets;

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::Arc;
use std::sync::mpsc;
use std::time::{Duration, Instant};

use rand::SeedableRng;
use rand::rngs::SmallRng;
use serde::Serialize;

pub use targets::{Seeds, Target};

/// What one case did.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Outcome {
    /// The mutant still parsed.
    Accepted,
    /// The parser refused it with an error: the wanted outcome for a bad file.
    Refused,
    Panicked,
}

/// The mutant of case `case` of a run seeded `seed`.
pub fn mutant(seeds: &Seeds, target: Target, seed: u64, case: u64) -> Vec<u8> {
    let mut rng = SmallRng::seed_from_u64(seed ^ case.wrapping_mul(0x9E37_79B9_7F4A_7C15));
    mutate::mutate(seeds.of(target), seeds.other_than(target, case as usize), &mut rng)
}

/// Runs one case, catching a panic.
pub fn run_case(seeds: &Seeds, target: Target, bytes: &[u8]) -> Outcome {
    match catch_unwind(AssertUnwindSafe(|| seeds.run(target, bytes))) {
        Ok(Ok(())) => Outcome::Accepted,
        Ok(Err(_)) => Outcome::Refused,
        Err(_) => Outcome::Panicked,
    }
}

/// The figures of one target, as `reports/reliability.json` keeps them under `fuzz.<target>`.
#[derive(Clone, Debug, Default, Serialize)]
pub struct TargetFigures {
    pub cases: u64,
    pub accepted: u64,
    pub refused: u64,
    pub panics: u64,
    /// The process died (an allocation refused, a stack overflow).
    pub aborts: u64,
    /// Cases that took longer than the hang limit.
    pub hangs: u64,
    pub slowest_case_ms: f64,
    /// The child process's peak resident memory (`fuzz run` only).
    pub peak_rss_bytes: Option<u64>,
    /// Cases that panicked, aborted or hung: remade by `fuzz case --target T --seed S --case K`.
    pub findings: Vec<u64>,
}

impl TargetFigures {
    pub fn count(&mut self, case: u64, outcome: Outcome, took: Duration) {
        self.cases += 1;
        self.slowest_case_ms = self.slowest_case_ms.max(took.as_secs_f64() * 1e3);
        match outcome {
            Outcome::Accepted => self.accepted += 1,
            Outcome::Refused => self.refused += 1,
            Outcome::Panicked => {
                self.panics += 1;
                self.findings.push(case);
            }
        }
    }
}

/// `cases` cases of `target` in this process, each watched for `hang_after`: a hung case is
/// counted and left running on its thread, and the run goes on with a fresh one.
pub fn run_in_process(seeds: Arc<Seeds>, target: Target, seed: u64, cases: u64, hang_after: Duration) -> TargetFigures {
    // Panics are counted, not printed for every mutant.
    let hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(|_| {}));
    let mut figures = TargetFigures::default();
    let mut case = 0;
    while case < cases {
        let (send, receive) = mpsc::channel();
        let (worker_seeds, first) = (Arc::clone(&seeds), case);
        std::thread::spawn(move || {
            for case in first..cases {
                let bytes = mutant(&worker_seeds, target, seed, case);
                let started = Instant::now();
                let outcome = run_case(&worker_seeds, target, &bytes);
                if send.send((case, outcome, started.elapsed())).is_err() {
                    return;
                }
            }
        });
        loop {
            match receive.recv_timeout(hang_after) {
                Ok((done, outcome, took)) => {
                    figures.count(done, outcome, took);
                    case = done + 1;
                }
                Err(mpsc::RecvTimeoutError::Timeout) => {
                    figures.cases += 1;
                    figures.hangs += 1;
                    figures.findings.push(case);
                    case += 1;
                    break;
                }
                Err(mpsc::RecvTimeoutError::Disconnected) => break,
            }
        }
    }
    std::panic::set_hook(hook);
    figures
}
