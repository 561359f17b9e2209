#!/usr/bin/env python3
"""Golden values for lab/src/eval/describe/text_metrics.rs from independent implementations:
nltk's corpus_bleu, rouge-score's ROUGE-L and pycocoevalcap's CIDEr (the COCO caption toolkit's
CIDEr-D). Dev-only: `pip install nltk rouge-score pycocoevalcap`, then run it from the repository
root; it writes lab/tests/fixtures/text-metrics-golden.json, which lab/tests/text_metrics.rs reads.
"""
import json
import re

from nltk.translate.bleu_score import corpus_bleu
from pycocoevalcap.cider.cider import Cider
from rouge_score import rouge_scorer

PAIRS = [
    ("A person walks forward happily.", "A person is walking forward in a happy way."),
    ("A person runs, turning left by about 90 degrees.", "Someone runs along, swinging round 90 degrees to the left."),
    ("A person stands in one spot, waving the right hand.", "A person stays where they are, shaking the right hand in a wave."),
    ("A person walks backwards.", "A person walks backwards."),
    ("The person bows.", "A person stays in place, bowing the upper body."),
    ("Jumping.", "A person kicks with the left leg while standing."),
    ("A person walks walks walks forward forward.", "A person walks forward."),
    ("A person raises both hands, then walks forward and turns right by about 45 degrees.", "A person walks forward with both hands in the air, turning right by about 45 degrees."),
]


def words(text):
    return [w for w in re.split(r"[^0-9a-z]", text.lower()) if w]


def main():
    candidates = [words(c) for c, _ in PAIRS]
    references = [words(r) for _, r in PAIRS]
    bleu1 = corpus_bleu([[r] for r in references], candidates, weights=(1.0,))
    bleu4 = corpus_bleu([[r] for r in references], candidates, weights=(0.25, 0.25, 0.25, 0.25))
    scorer = rouge_scorer.RougeScorer(["rougeL"])
    rouge_l = sum(scorer.score(" ".join(r), " ".join(c))["rougeL"].fmeasure for c, r in zip(candidates, references)) / len(PAIRS)
    gts = {i: [" ".join(r)] for i, r in enumerate(references)}
    res = {i: [" ".join(c)] for i, c in enumerate(candidates)}
    cider, _ = Cider().compute_score(gts, res)
    golden = {"pairs": [list(p) for p in PAIRS], "bleu1": bleu1, "bleu4": bleu4, "rouge_l": rouge_l, "cider": float(cider)}
    with open("lab/tests/fixtures/text-metrics-golden.json", "w") as out:
        json.dump(golden, out, indent=2)
        out.write("\n")
    print(json.dumps({k: v for k, v in golden.items() if k != "pairs"}))


if __name__ == "__main__":
    main()
