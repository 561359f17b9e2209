//! The caption metrics against golden values from nltk, rouge-score and pycocoevalcap
//! (scripts/text-metrics-golden.py wrote the fixture).

use ego4o_lab::eval::describe::text_metrics::{cider, corpus_bleu, rouge_l, words};

#[test]
fn metrics_match_the_reference_implementations() {
    let golden: serde_json::Value = serde_json::from_str(include_str!("fixtures/text-metrics-golden.json")).unwrap();
    let pairs = golden["pairs"].as_array().unwrap();
    let candidates: Vec<Vec<String>> = pairs.iter().map(|p| words(p[0].as_str().unwrap())).collect();
    let references: Vec<Vec<String>> = pairs.iter().map(|p| words(p[1].as_str().unwrap())).collect();
    let close = |name: &str, ours: f64| {
        let expected = golden[name].as_f64().unwrap();
        assert!((ours - expected).abs() < 1e-9, "{name}: {ours} against {expected}");
    };
    close("bleu1", corpus_bleu(&candidates, &references, 1));
    close("bleu4", corpus_bleu(&candidates, &references, 4));
    close("rouge_l", rouge_l(&candidates, &references));
    close("cider", cider(&candidates, &references));
}

#[test]
fn identical_texts_score_full_marks_and_disjoint_ones_nothing() {
    let same = vec![words("A person walks forward, turning left.")];
    assert!((corpus_bleu(&same, &same, 4) - 1.0).abs() < 1e-12);
    assert!((rouge_l(&same, &same) - 1.0).abs() < 1e-12);
    let other = vec![words("Nothing here matches")];
    assert_eq!(corpus_bleu(&other, &same, 1), 0.0);
    assert_eq!(rouge_l(&other, &same), 0.0);
    assert_eq!(words("It's 90 degrees!"), ["it", "s", "90", "degrees"]);
}
