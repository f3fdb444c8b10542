"""Nearest-example retrieval for the few-shot prompt: TF-IDF over character n-grams and words.

A 135M-parameter model does not reason its way from "blue ends up on red's right" to ``left_of``, but it
can follow the pattern of a worked example that reads almost the same. So for each instruction the prompt
shows the bank examples (labelled paraphrases from the generator's ``bank`` split, never ``eval``) most
similar to it. Similarity is cosine over TF-IDF weights of character 3- to 5-grams (robust to inflection and
typos), words, word bigrams and ordered word pairs up to SKIP_WINDOW apart ("left ... red" vs "left ...
blue": who is the reference). Each feature's IDF is scaled by how much it tells the labels apart in the bank,
so object nouns and verbs, which occur with every relation, do not decide which examples are shown.
"""

from __future__ import annotations

import math
import re
from collections import Counter, defaultdict
from collections.abc import Sequence
from dataclasses import dataclass

CHAR_NGRAM_SIZES = (3, 4, 5)
WORD_WEIGHT = 1.0  # weight of a word or word-bigram feature relative to one character n-gram
SKIP_WINDOW = 6  # ordered word pairs at most this many positions apart ("left ... red" vs "left ... blue")
_WORD = re.compile(r"[a-z]+")


@dataclass(frozen=True)
class Example:
    """One labelled instruction of the example bank."""

    instruction: str
    relation: str


def features(text: str) -> Counter[str]:
    """Bag of character n-grams (of the padded, lower-cased text) and of word unigrams and bigrams."""
    lowered = text.lower()
    words = _WORD.findall(lowered)
    padded = f" {' '.join(words)} "
    bag: Counter[str] = Counter()
    for size in CHAR_NGRAM_SIZES:
        bag.update(padded[i:i + size] for i in range(len(padded) - size + 1))
    for word in words:
        bag[f"w:{word}"] += WORD_WEIGHT
    for first, second in zip(words, words[1:], strict=False):
        bag[f"b:{first}_{second}"] += WORD_WEIGHT
    for i, first in enumerate(words):
        for second in words[i + 2:i + 1 + SKIP_WINDOW]:
            bag[f"s:{first}_{second}"] += 1.0
    return bag


LABEL_SMOOTHING = 3.0  # pseudo-count per label when estimating p(label | feature)


def _label_focus(counts: Counter[str], labels: Sequence[str]) -> float:
    """1 - H(label | feature) / log(#labels): 1 for a feature seen with one label only, 0 for an even spread.

    Object nouns and verbs occur with every relation and so stop steering the retrieval; words and letter
    sequences that decide the relation ("left", "red's right", "beneath") keep their full weight.
    """
    total = sum(counts.values()) + LABEL_SMOOTHING * len(labels)
    entropy = 0.0
    for label in labels:
        probability = (counts[label] + LABEL_SMOOTHING) / total
        entropy -= probability * math.log(probability)
    return max(0.0, 1.0 - entropy / math.log(len(labels))) if len(labels) > 1 else 1.0


class ExampleIndex:
    """An inverted TF-IDF index over the bank; ``nearest`` returns the most similar examples."""

    def __init__(self, examples: Sequence[Example]) -> None:
        if not examples:
            raise ValueError("the example index needs at least one example")
        self.examples = list(examples)
        bags = [features(example.instruction) for example in self.examples]
        document_frequency = Counter(feature for bag in bags for feature in bag)
        label_counts: dict[str, Counter[str]] = defaultdict(Counter)
        for bag, example in zip(bags, self.examples, strict=True):
            for feature in bag:
                label_counts[feature][example.relation] += 1
        labels = sorted({example.relation for example in self.examples})
        count = len(bags)
        self._idf = {
            feature: (math.log((1 + count) / (1 + df)) + 1.0) * _label_focus(label_counts[feature], labels)
            for feature, df in document_frequency.items()
        }
        self._postings: dict[str, list[tuple[int, float]]] = defaultdict(list)
        for position, bag in enumerate(bags):
            vector = self._weigh(bag)
            for feature, weight in vector.items():
                self._postings[feature].append((position, weight))

    def _weigh(self, bag: Counter[str]) -> dict[str, float]:
        vector = {feature: (1.0 + math.log(tf)) * self._idf.get(feature, 0.0) for feature, tf in bag.items()}
        norm = math.sqrt(sum(weight * weight for weight in vector.values())) or 1.0
        return {feature: weight / norm for feature, weight in vector.items() if weight > 0.0}

    def scores(self, text: str) -> dict[int, float]:
        """Cosine similarity of ``text`` to every bank example that shares a feature with it."""
        totals: dict[int, float] = defaultdict(float)
        for feature, weight in self._weigh(features(text)).items():
            for position, other in self._postings.get(feature, ()):
                totals[position] += weight * other
        return totals

    def nearest(self, text: str, k: int, exclude_exact: bool = False) -> list[tuple[Example, float]]:
        """The k most similar examples, most similar first (ties broken by bank order, so deterministic).

        ``exclude_exact`` drops examples whose instruction equals ``text`` (for leave-one-out checks).
        """
        ranked = sorted(self.scores(text).items(), key=lambda item: (-item[1], item[0]))
        chosen: list[tuple[Example, float]] = []
        for position, score in ranked:
            example = self.examples[position]
            if exclude_exact and example.instruction.lower() == text.lower():
                continue
            chosen.append((example, score))
            if len(chosen) == k:
                break
        return chosen
