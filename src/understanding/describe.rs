//! Descriptions from labels and measured facts: "A person walks happily, moving forward and
//! turning left by about 90 degrees." Every part has several phrasings; training descriptions
//! draw from all but the last, which only the test references use, so a model scored on them
//! cannot have memorised the exact words.

use super::facts::{Direction, Hands, MotionFacts, TURN_FROM_DEGREES, Travel};
use super::labels::ClipLabels;

/// Which phrasings a description uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Phrasing {
    /// One of the training phrasings of each part, picked by the seed.
    Training(u64),
    /// The held-out phrasing of each part.
    Reference,
}

impl Phrasing {
    /// The phrasing of part `part` among `choices` (the last held out).
    fn pick<'a>(self, choices: &[&'a str], part: u64) -> &'a str {
        match self {
            Phrasing::Reference => choices[choices.len() - 1],
            Phrasing::Training(seed) => {
                let mixed = (seed ^ part.wrapping_mul(0x9E37_79B9_7F4A_7C15)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
                choices[(mixed >> 33) as usize % (choices.len() - 1).max(1)]
            }
        }
    }
}

const IN_PLACE: &[&str] = &["stays in place", "stands in one spot", "remains on the spot", "stays where they are"];
pub(super) const MOVING: [(Direction, &[&str]); 4] = [
    (Direction::Forward, &["moving forward", "heading forward", "going straight ahead", "advancing forward"]),
    (Direction::Backward, &["moving backwards", "going backwards", "heading backwards", "retreating backwards"]),
    (Direction::Left, &["moving to the left", "drifting left", "going to their left", "travelling leftwards"]),
    (Direction::Right, &["moving to the right", "drifting right", "going to their right", "travelling rightwards"]),
];
const TRAVELS: [(Travel, &[&str]); 2] = [
    (Travel::Walking, &["walks", "is walking", "walks along", "goes on foot"]),
    (Travel::Running, &["runs", "is running", "runs along", "moves at a run"]),
];
const TURNS: &[&str] = &["turning {side} by about {degrees} degrees", "turning about {degrees} degrees to the {side}", "while turning {side} about {degrees} degrees", "swinging round {degrees} degrees to the {side}"];
const RAISED: &[&str] = &["with {hand} raised", "holding {hand} up", "with {hand} in the air", "keeping {hand} above the head"];
const WAVING: &[&str] = &["waving {hand}", "with {hand} waving", "giving a wave with {hand}", "shaking {hand} in a wave"];
const KICK: &[&str] = &["kicking", "with a kick", "lifting a leg to kick", "throwing out a kick"];
const PUNCH: &[&str] = &["punching forward", "with a punch", "striking forward", "throwing a punch"];
const CROUCH: &[&str] = &["crouching low", "bending the knees deeply", "squatting down", "getting low to the ground"];
const BOW: &[&str] = &["bending forward", "leaning the upper body forward", "tilting forward at the waist", "bowing the upper body"];

fn hand_words(hands: Hands) -> &'static str {
    match hands {
        Hands::Left => "the left hand",
        Hands::Right => "the right hand",
        Hands::Both => "both hands",
    }
}

/// A description of one window: the clip's labels when known (Bandai), then the facts the labels
/// do not already say.
pub fn describe(labels: Option<&ClipLabels>, facts: &MotionFacts, phrasing: Phrasing) -> String {
    let content = labels.map_or("", |l| l.content.key);
    let mentions = |word: &str| content.contains(word);
    let verb = match labels {
        Some(labels) => phrasing.pick(labels.content.phrasings, 1).to_string(),
        None => match facts.travel {
            Travel::InPlace => phrasing.pick(IN_PLACE, 1).to_string(),
            travel => phrasing.pick(TRAVELS.iter().find(|(t, _)| *t == travel).map_or(IN_PLACE, |(_, p)| p), 1).to_string(),
        },
    };
    let style = labels.map_or("", |l| phrasing.pick(l.style.phrasings, 2));
    let mut extras: Vec<String> = Vec::new();
    if let Some(direction) = facts.direction
        && !["walk-back", "walk-left", "walk-right"].contains(&content)
    {
        extras.push(phrasing.pick(MOVING.iter().find(|(d, _)| *d == direction).map_or(IN_PLACE, |(_, p)| p), 3).to_string());
    }
    if facts.turn_degrees.abs() >= TURN_FROM_DEGREES && !mentions("turn") {
        let side = if facts.turn_degrees > 0.0 { "left" } else { "right" };
        let degrees = ((facts.turn_degrees.abs() / 45.0).round() * 45.0) as i32;
        extras.push(phrasing.pick(TURNS, 4).replace("{side}", side).replace("{degrees}", &degrees.to_string()));
    }
    if let Some(hands) = facts.waving.filter(|_| !mentions("wave") && !mentions("bye")) {
        extras.push(phrasing.pick(WAVING, 5).replace("{hand}", hand_words(hands)));
    } else if let Some(hands) = facts.raised.filter(|_| !mentions("raise")) {
        extras.push(phrasing.pick(RAISED, 6).replace("{hand}", hand_words(hands)));
    }
    for (shown, said, choices, part) in [(facts.kick, "kick", KICK, 7), (facts.punch, "punch", PUNCH, 8), (facts.crouch, "crouch", CROUCH, 9), (facts.bow, "bow", BOW, 10)] {
        if shown && !mentions(said) {
            extras.push(phrasing.pick(choices, part).to_string());
        }
    }
    let mut text = format!("A person {verb}");
    if !style.is_empty() {
        text += &format!(" {style}");
    }
    match extras.len() {
        0 => {}
        1 => text += &format!(", {}", extras[0]),
        n => text += &format!(", {} and {}", extras[..n - 1].join(", "), extras[n - 1]),
    }
    text + "."
}
