//! Bandai-Namco's clip labels (content and style, from a clip's name such as
//! `dataset-1_walk-back_happy_001`), each with several phrasings. No motion-text corpus is
//! available here, so descriptions are made from these labels and measured facts; the last
//! phrasing of every entry is held out of training for the test references.

/// A label and the ways a description may say it.
#[derive(Debug, PartialEq, Eq)]
pub struct Label {
    pub key: &'static str,
    pub phrasings: &'static [&'static str],
}

/// What a Bandai clip shows (both data sets' `cfg/content_label.txt`), as verb phrases.
pub const CONTENTS: &[Label] = &[
    Label { key: "walk", phrasings: &["walks", "is walking", "walks along", "goes for a walk"] },
    Label { key: "run", phrasings: &["runs", "is running", "jogs along", "runs ahead"] },
    Label { key: "dash", phrasings: &["dashes", "sprints", "runs at full speed", "dashes off"] },
    Label { key: "walk-back", phrasings: &["walks backwards", "is walking backwards", "steps back", "walks back"] },
    Label { key: "walk-left", phrasings: &["walks to the left", "steps sideways to the left", "moves to the left", "walks leftwards"] },
    Label { key: "walk-right", phrasings: &["walks to the right", "steps sideways to the right", "moves to the right", "walks rightwards"] },
    Label { key: "walk-turn-left", phrasings: &["walks and turns left", "walks, turning to the left", "turns left while walking", "walks round to the left"] },
    Label { key: "walk-turn-right", phrasings: &["walks and turns right", "walks, turning to the right", "turns right while walking", "walks round to the right"] },
    Label { key: "bow", phrasings: &["bows", "takes a bow", "bends forward in a bow", "bows politely"] },
    Label { key: "bye", phrasings: &["says goodbye", "waves goodbye", "gestures a farewell", "bids farewell"] },
    Label { key: "byebye", phrasings: &["waves bye-bye", "waves goodbye again and again", "says bye-bye with a wave", "keeps waving farewell"] },
    Label { key: "guide", phrasings: &["guides someone", "points the way", "shows the way with a hand", "gestures to lead the way"] },
    Label { key: "respond", phrasings: &["responds", "answers with a gesture", "reacts to someone", "replies with a gesture"] },
    Label { key: "call", phrasings: &["calls someone over", "beckons", "calls out to someone", "waves someone over"] },
    Label { key: "punch", phrasings: &["punches", "throws punches", "punches forward", "strikes with a fist"] },
    Label { key: "kick", phrasings: &["kicks", "kicks out", "throws a kick", "kicks forward"] },
    Label { key: "slash", phrasings: &["slashes", "swings as if with a sword", "makes slashing moves", "cuts through the air"] },
    Label { key: "dance-long", phrasings: &["dances", "is dancing", "moves to music", "dances around"] },
    Label { key: "dance-short", phrasings: &["dances briefly", "does a short dance", "dances for a moment", "breaks into a short dance"] },
    Label { key: "wave-both-hands", phrasings: &["waves both hands", "waves with both hands", "waves both arms", "waves with two hands"] },
    Label { key: "wave-left-hand", phrasings: &["waves the left hand", "waves with the left hand", "waves the left arm", "gives a wave with the left hand"] },
    Label { key: "wave-right-hand", phrasings: &["waves the right hand", "waves with the right hand", "waves the right arm", "gives a wave with the right hand"] },
    Label { key: "raise-up-both-hands", phrasings: &["raises both hands", "puts both hands up", "lifts both arms", "raises both arms high"] },
    Label { key: "raise-up-left-hand", phrasings: &["raises the left hand", "puts the left hand up", "lifts the left arm", "raises the left arm high"] },
    Label { key: "raise-up-right-hand", phrasings: &["raises the right hand", "puts the right hand up", "lifts the right arm", "raises the right arm high"] },
];

/// How it is done (both data sets' `cfg/style_label.txt`; the two name some styles differently),
/// as adverbial phrases; "normal" is most often left unsaid.
pub const STYLES: &[Label] = &[
    Label { key: "normal", phrasings: &["", "normally", "", "in an ordinary way"] },
    Label { key: "happy", phrasings: &["happily", "in a happy way", "cheerfully", "joyfully"] },
    Label { key: "sad", phrasings: &["sadly", "in a sad way", "gloomily", "sorrowfully"] },
    Label { key: "angry", phrasings: &["angrily", "in an angry way", "furiously", "with anger"] },
    Label { key: "proud", phrasings: &["proudly", "in a proud way", "with pride", "haughtily"] },
    Label { key: "not-confident", phrasings: &["timidly", "without confidence", "hesitantly", "unsurely"] },
    Label { key: "masculinity", phrasings: &["in a masculine way", "manly", "in a masculine style", "with a masculine air"] },
    Label { key: "masculine", phrasings: &["in a masculine way", "manly", "in a masculine style", "with a masculine air"] },
    Label { key: "feminine", phrasings: &["in a feminine way", "femininely", "in a feminine style", "with a feminine air"] },
    Label { key: "childish", phrasings: &["childishly", "like a child", "in a childish way", "playfully like a child"] },
    Label { key: "youthful", phrasings: &["youthfully", "in a youthful way", "with youthful energy", "like a young person"] },
    Label { key: "old", phrasings: &["like an old person", "in an elderly way", "slowly like an old person", "with an old person's gait"] },
    Label { key: "elderly", phrasings: &["like an old person", "in an elderly way", "slowly like an old person", "with an old person's gait"] },
    Label { key: "tired", phrasings: &["tiredly", "in a tired way", "wearily", "with fatigue"] },
    Label { key: "exhausted", phrasings: &["exhaustedly", "as if exhausted", "wearily", "with exhaustion"] },
    Label { key: "active", phrasings: &["actively", "energetically", "in a lively way", "vigorously"] },
    Label { key: "musical", phrasings: &["musically", "like in a musical", "theatrically", "with a musical flair"] },
    Label { key: "giant", phrasings: &["like a giant", "heavily like a giant", "with a giant's steps", "in a giant's manner"] },
    Label { key: "chimpira", phrasings: &["like a thug", "with a swagger", "like a street punk", "in a thuggish way"] },
];

/// A Bandai clip's content and style.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ClipLabels {
    pub content: &'static Label,
    pub style: &'static Label,
}

impl ClipLabels {
    /// From a clip name, `dataset-<n>_<content>_<style>_<take>` (a path or extension is ignored);
    /// `None` for a clip of another naming or an unknown label.
    pub fn of_clip(name: &str) -> Option<Self> {
        let stem = name.rsplit(['/', '\\']).next()?.split('.').next()?;
        let mut parts = stem.split('_');
        if !parts.next()?.starts_with("dataset-") {
            return None;
        }
        let (content, style) = (parts.next()?, parts.next()?);
        Some(Self {
            content: CONTENTS.iter().find(|label| label.key == content)?,
            style: STYLES.iter().find(|label| label.key == style)?,
        })
    }

    /// The labels of the clip mirrored left to right: a content naming a side names the other.
    pub fn mirrored(self) -> Self {
        let swapped: String = self.content.key.split('-').map(|word| match word {
            "left" => "right",
            "right" => "left",
            word => word,
        }).collect::<Vec<_>>().join("-");
        let content = CONTENTS.iter().find(|label| label.key == swapped).unwrap_or(self.content);
        Self { content, style: self.style }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mirrored_labels_name_the_other_side() {
        let labels = |name: &str| ClipLabels::of_clip(name).unwrap();
        assert_eq!(labels("dataset-1_wave-left-hand_happy_001").mirrored().content.key, "wave-right-hand");
        assert_eq!(labels("dataset-2_walk-turn-right_normal_003").mirrored().content.key, "walk-turn-left");
        assert_eq!(labels("dataset-1_walk-back_sad_002").mirrored(), labels("dataset-1_walk-back_sad_002"));
    }
}
