//! A BERTScore-style F1 (Zhang et al. 2020) over all-MiniLM-L6-v2's last-layer word-piece
//! features: each candidate piece matched to its most similar reference piece by cosine
//! (precision), each reference piece to its most similar candidate piece (recall), their
//! harmonic mean per pair, averaged over pairs. No idf weighting and no baseline rescaling (the
//! paper's figure is rescaled, so the two are not on one scale); `[CLS]` and `[SEP]` are left
//! out as bert-score leaves them out. An empty candidate scores 0.

use ego4o_text::TextEncoder;

use crate::Result;

/// The word-piece features of each reference, computed once for every row they score.
pub fn reference_pieces(encoder: &TextEncoder, references: &[String]) -> Result<Vec<Vec<Vec<f32>>>> {
    references.iter().map(|reference| Ok(encoder.token_features(reference)?)).collect()
}

/// The mean F1 of `candidates` against the references' [`reference_pieces`], in order.
pub fn bertscore_f1(encoder: &TextEncoder, candidates: &[String], references: &[Vec<Vec<f32>>]) -> Result<f64> {
    let mut total = 0.0;
    for (candidate, reference) in candidates.iter().zip(references) {
        total += pair_f1(encoder, candidate, reference)?;
    }
    Ok(total / candidates.len().max(1) as f64)
}

fn pair_f1(encoder: &TextEncoder, candidate: &str, reference: &[Vec<f32>]) -> Result<f64> {
    let candidate = match encoder.token_features(candidate) {
        Ok(pieces) => pieces,
        Err(ego4o_text::Error::EmptyText) => return Ok(0.0),
        Err(e) => return Err(e.into()),
    };
    let cosine = |a: &[f32], b: &[f32]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f32>() as f64;
    let best_match = |from: &[Vec<f32>], to: &[Vec<f32>]| from.iter().map(|a| to.iter().map(|b| cosine(a, b)).fold(f64::MIN, f64::max)).sum::<f64>() / from.len() as f64;
    let precision = best_match(&candidate, reference);
    let recall = best_match(reference, &candidate);
    Ok(if precision + recall > 0.0 { 2.0 * precision * recall / (precision + recall) } else { 0.0 })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn encoder() -> TextEncoder {
        TextEncoder::load(&std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..").join(ego4o_text::DEFAULT_MODEL_DIR)).unwrap()
    }

    #[test]
    fn a_text_scores_one_against_itself_and_less_against_another() {
        let encoder = encoder();
        let reference = reference_pieces(&encoder, &["a person walks forward".into()]).unwrap();
        let same = bertscore_f1(&encoder, &["a person walks forward".into()], &reference).unwrap();
        assert!((same - 1.0).abs() < 1e-5, "{same}");
        let near = bertscore_f1(&encoder, &["someone walks ahead".into()], &reference).unwrap();
        let far = bertscore_f1(&encoder, &["the left hand waves twice".into()], &reference).unwrap();
        assert!(near < same && far < near, "near {near}, far {far}");
        assert_eq!(bertscore_f1(&encoder, &["".into()], &reference).unwrap(), 0.0);
    }
}
