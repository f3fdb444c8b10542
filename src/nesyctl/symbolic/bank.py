"""The example bank behind the few-shot prompt: labelled paraphrases from the generator's ``bank`` split.

Only the ``bank`` split goes into prompts; ``eval`` is disjoint from it and kept for measuring, so accuracy on
``eval`` measures generalisation to unseen phrasings, not recall. A bank is built once per process (and per
size and seed): generating it, fitting the normalizer's vocabulary and indexing it take about a second.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

from nesyctl.language import generate
from nesyctl.symbolic.normalize import Normalizer
from nesyctl.symbolic.retrieval import Example, ExampleIndex

BANK_SPLIT = "bank"
DEFAULT_BANK_SIZE = 3000
DEFAULT_BANK_SEED = 0
NOISY_CATEGORIES = frozenset({"noisy"})  # their typos must not enter the normalizer's vocabulary


@dataclass(frozen=True)
class ExampleBank:
    """Normalized, labelled bank examples, their retrieval index and the normalizer fitted on them."""

    examples: tuple[Example, ...]
    index: ExampleIndex
    normalizer: Normalizer

    def nearest(self, normalized_instruction: str, k: int) -> list[tuple[str, str]]:
        """The k most similar examples as (instruction, label), most similar LAST (the prompt's order)."""
        found = self.index.nearest(normalized_instruction, k)
        return [(example.instruction, example.relation) for example, _ in reversed(found)]


@functools.lru_cache(maxsize=4)
def load_bank(size: int = DEFAULT_BANK_SIZE, seed: int = DEFAULT_BANK_SEED) -> ExampleBank:
    """The bank of ``size`` generated examples (split ``bank``, ``seed``), normalized and indexed."""
    items = generate(size, seed, split=BANK_SPLIT)
    normalizer = Normalizer(item["instruction"] for item in items if item["category"] not in NOISY_CATEGORIES)
    examples: dict[str, Example] = {}
    for item in items:  # normalization can merge near-duplicates; keep the first of each
        text = normalizer(item["instruction"])
        examples.setdefault(text, Example(text, item["relation"]))
    unique = tuple(examples.values())
    return ExampleBank(unique, ExampleIndex(unique), normalizer)
