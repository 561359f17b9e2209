//! The test command's short fuzzing run: mutants of real files through every parser, none may
//! panic or take more than 10 s (`fuzz run` is the long run, with aborts and memory measured).

use std::path::Path;
use std::sync::Arc;
use std::time::Duration;

use ego4o_lab::fuzz::{Seeds, Target, run_in_process};

#[test]
fn mutants_of_real_files_never_panic_or_hang() {
    let seeds = Arc::new(Seeds::load(Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))).unwrap());
    for target in Target::ALL {
        let cases = match target {
            // A weight file's load builds a model: slower cases.
            Target::PriorWeights | Target::EncoderWeights => 40,
            _ => 300,
        };
        let figures = run_in_process(Arc::clone(&seeds), target, 2026, cases, Duration::from_secs(10));
        eprintln!("{target:?}: {} accepted, {} refused, slowest {:.0} ms", figures.accepted, figures.refused, figures.slowest_case_ms);
        assert_eq!(figures.cases, cases);
        assert!(figures.panics == 0 && figures.hangs == 0, "{target:?}: {figures:?} (remake with `fuzz case --target ... --seed 2026 --case K`)");
        // Mutants are mostly refused, and some still parse: the mutations reach past the first check.
        assert!(figures.refused > 0, "{target:?}: {figures:?}");
    }
}
