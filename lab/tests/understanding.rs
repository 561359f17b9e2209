//! The kinematic facts agree with Bandai's labels on real clips: a walk goes forward, a walk back
//! backwards, a left turn turns left, raised and waving hands are the labelled ones. Each check
//! is over every take of one content in every style (windows of 3.2 s from 1 s in, or from the
//! start of a shorter clip), and must hold in most windows.

use std::path::PathBuf;

use ego4o::motion::window::MOTION_FPS;
use ego4o::understanding::MotionFacts;
use ego4o::understanding::facts::{Direction, Hands, Travel};
use ego4o_lab::data::files::load_bvh;

fn windows_of(content: &str) -> Vec<MotionFacts> {
    let mut facts = Vec::new();
    for set in 1..=2 {
        let folder = PathBuf::from(format!("{}/../data/bandai/Bandai-Namco-Research-Motiondataset-{set}/data", env!("CARGO_MANIFEST_DIR")));
        let prefix = format!("dataset-{set}_{content}_");
        let Ok(entries) = std::fs::read_dir(&folder) else { continue };
        for path in entries.filter_map(|e| e.ok().map(|e| e.path())) {
            let name = path.file_name().unwrap().to_string_lossy().into_owned();
            if !name.starts_with(&prefix) || !name.ends_with(".bvh") {
                continue;
            }
            let joints = load_bvh(&path).unwrap().resample(MOTION_FPS).unwrap();
            let starts = if joints.frames() >= 84 { vec![20] } else if joints.frames() >= 64 { vec![0] } else { vec![] };
            for start in starts {
                facts.push(MotionFacts::measure(&joints.slice(start, start + 64)).unwrap());
            }
        }
    }
    assert!(!facts.is_empty(), "no clips of {content}");
    facts
}

/// The share of windows of which `holds` is true.
fn share(facts: &[MotionFacts], holds: impl Fn(&MotionFacts) -> bool) -> f32 {
    facts.iter().filter(|f| holds(f)).count() as f32 / facts.len() as f32
}

#[test]
fn facts_agree_with_bandai_labels() {
    let checks: [(&str, &str, Box<dyn Fn(&MotionFacts) -> bool>); 7] = [
        ("walk", "walks forward", Box::new(|f| f.travel == Travel::Walking && f.direction == Some(Direction::Forward))),
        ("walk-back", "walks backwards", Box::new(|f| f.direction == Some(Direction::Backward))),
        ("run", "runs", Box::new(|f| f.travel == Travel::Running)),
        ("walk-turn-left", "turns left", Box::new(|f| f.turn_degrees > 30.0)),
        ("raise-up-both-hands", "raises both hands", Box::new(|f| f.raised == Some(Hands::Both))),
        ("wave-right-hand", "waves the right hand", Box::new(|f| f.waving == Some(Hands::Right))),
        ("bow", "bows", Box::new(|f| f.bow)),
    ];
    let mut failures = Vec::new();
    for (clips, what, holds) in &checks {
        let facts = windows_of(clips);
        let agree = share(&facts, holds);
        eprintln!("{clips}: {what} in {:.0}% of {} windows", agree * 100.0, facts.len());
        if agree < 0.6 {
            failures.push(format!("{clips}: {what} in only {:.0}% of windows ({:?})", agree * 100.0, facts[0]));
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}
