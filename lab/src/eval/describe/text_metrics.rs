//! Caption metrics over words (lowercased, split at every character that is not a letter or a
//! digit, as rouge-score tokenises): corpus BLEU@1 and BLEU@4 (Papineni et al.: clipped n-gram
//! precisions summed over the corpus, their geometric mean, the brevity penalty; no smoothing;
//! as nltk, a candidate with no n-gram of an order counts one missed),
//! ROUGE-L (the longest common subsequence's F1 per pair, averaged) and CIDEr-D (Vedantam et al.
//! as the COCO caption toolkit computes it: tf-idf n-gram vectors with document frequencies over
//! the references, clipped, a Gaussian length penalty of sigma 6, times 10). One reference per
//! candidate. `scripts/text-metrics-golden.py` computes the golden values with nltk, rouge-score
//! and pycocoevalcap.

use std::collections::HashMap;

/// The words of `text`.
pub fn words(text: &str) -> Vec<String> {
    text.to_lowercase().split(|c: char| !c.is_alphanumeric()).filter(|w| !w.is_empty()).map(str::to_string).collect()
}

fn ngrams(words: &[String], n: usize) -> HashMap<&[String], usize> {
    let mut counts = HashMap::new();
    for gram in words.windows(n) {
        *counts.entry(gram).or_insert(0) += 1;
    }
    counts
}

/// Corpus BLEU with n-grams up to `order`, uniformly weighted.
pub fn corpus_bleu(candidates: &[Vec<String>], references: &[Vec<String>], order: usize) -> f64 {
    let (mut candidate_length, mut reference_length) = (0usize, 0usize);
    let mut log_precision = 0.0;
    for n in 1..=order {
        let (mut matched, mut total) = (0usize, 0usize);
        for (candidate, reference) in candidates.iter().zip(references) {
            let reference_counts = ngrams(reference, n);
            let candidate_counts = ngrams(candidate, n);
            for (gram, count) in &candidate_counts {
                matched += (*count).min(reference_counts.get(gram).copied().unwrap_or(0));
            }
            // nltk counts a candidate too short for any n-gram as one that missed.
            total += candidate_counts.values().sum::<usize>().max(1);
        }
        if matched == 0 {
            return 0.0;
        }
        log_precision += (matched as f64 / total as f64).ln() / order as f64;
    }
    for (candidate, reference) in candidates.iter().zip(references) {
        candidate_length += candidate.len();
        reference_length += reference.len();
    }
    let brevity = if candidate_length >= reference_length { 1.0 } else { (1.0 - reference_length as f64 / candidate_length.max(1) as f64).exp() };
    brevity * log_precision.exp()
}

fn longest_common_subsequence(a: &[String], b: &[String]) -> usize {
    let mut row = vec![0usize; b.len() + 1];
    for x in a {
        let mut diagonal = 0;
        for (j, y) in b.iter().enumerate() {
            let above = row[j + 1];
            row[j + 1] = if x == y { diagonal + 1 } else { above.max(row[j]) };
            diagonal = above;
        }
    }
    row[b.len()]
}

/// Mean ROUGE-L F1 over the pairs.
pub fn rouge_l(candidates: &[Vec<String>], references: &[Vec<String>]) -> f64 {
    let scores: Vec<f64> = candidates
        .iter()
        .zip(references)
        .map(|(candidate, reference)| {
            let common = longest_common_subsequence(candidate, reference) as f64;
            if common == 0.0 {
                return 0.0;
            }
            let (precision, recall) = (common / candidate.len() as f64, common / reference.len() as f64);
            2.0 * precision * recall / (precision + recall)
        })
        .collect();
    scores.iter().sum::<f64>() / scores.len().max(1) as f64
}

/// The COCO toolkit's CIDEr (its CIDEr-D): n-grams 1 to 4, sigma 6.
pub fn cider(candidates: &[Vec<String>], references: &[Vec<String>]) -> f64 {
    const ORDER: usize = 4;
    const SIGMA: f64 = 6.0;
    let reference_grams: Vec<Vec<HashMap<&[String], usize>>> = references.iter().map(|r| (1..=ORDER).map(|n| ngrams(r, n)).collect()).collect();
    let mut document_frequency: HashMap<&[String], f64> = HashMap::new();
    for grams in &reference_grams {
        for by_order in grams {
            for gram in by_order.keys() {
                *document_frequency.entry(gram).or_insert(0.0) += 1.0;
            }
        }
    }
    let log_documents = (references.len() as f64).ln();
    // tf-idf vectors of one text's n-grams of each order, and their norms.
    let vectors = |grams: &[HashMap<&[String], usize>]| -> (Vec<HashMap<Vec<String>, f64>>, Vec<f64>) {
        let mut vectors = Vec::with_capacity(ORDER);
        let mut norms = Vec::with_capacity(ORDER);
        for by_order in grams {
            let vector: HashMap<Vec<String>, f64> = by_order
                .iter()
                .map(|(gram, &count)| (gram.to_vec(), count as f64 * (log_documents - document_frequency.get(gram).copied().unwrap_or(0.0).max(1.0).ln())))
                .collect();
            norms.push(vector.values().map(|v| v * v).sum::<f64>().sqrt());
            vectors.push(vector);
        }
        (vectors, norms)
    };
    let mut total = 0.0;
    for ((candidate, reference), reference_grams) in candidates.iter().zip(references).zip(&reference_grams) {
        let candidate_grams: Vec<HashMap<&[String], usize>> = (1..=ORDER).map(|n| ngrams(candidate, n)).collect();
        let (hypothesis, hypothesis_norms) = vectors(&candidate_grams);
        let (truth, truth_norms) = vectors(reference_grams);
        // The toolkit measures length in bigrams.
        let delta = candidate.len().saturating_sub(1) as f64 - reference.len().saturating_sub(1) as f64;
        let mut score = 0.0;
        for n in 0..ORDER {
            let overlap: f64 = hypothesis[n].iter().map(|(gram, &h)| truth[n].get(gram).map_or(0.0, |&t| h.min(t) * t)).sum();
            if hypothesis_norms[n] != 0.0 && truth_norms[n] != 0.0 {
                score += overlap / (hypothesis_norms[n] * truth_norms[n]) * (-(delta * delta) / (2.0 * SIGMA * SIGMA)).exp();
            }
        }
        total += score / ORDER as f64 * 10.0;
    }
    total / candidates.len().max(1) as f64
}
