"""The example bank behind the few-shot prompt: labelled paraphrases from the generator's ``bank`` split.

Only the ``bank`` split goes into prompts; ``eval`` is disjoint from it and kept for measuring, so accuracy on
``eval`` measures generalisation to unseen phrasings, not recall. A bank is built once per process (and per
size and seed): generating it, fitting the normalizer's vocabulary and indexing it take about a second.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

from nesyctl.caching import computed_once
from nesyctl.language import generate
from nesyctl.symbolic.normalize import Normalizer
from nesyctl.symbolic.retrieval import Example, ExampleIndex

BANK_SPLIT = "bank"
DEFAULT_BANK_SIZE = 3000
DEFAULT_BANK_SEED = 0
NOISY_CATEGORIES = frozenset({"noisy"})  # their typos must not enter the normalizer's vocabulary
# the default bank's normalizer, precomputed so that a specialized model's first decision needs no bank
# (tests/test_symbolic_schema.py checks that it equals a fresh fit); rebuild with write_default_normalizer()
SHIPPED_NORMALIZER = Path(__file__).parent / "data" / "normalizer.json"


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


def fit_normalizer(items: list[dict]) -> Normalizer:
    return Normalizer(item["instruction"] for item in items if item["category"] not in NOISY_CATEGORIES)


@computed_once(maxsize=4)
def load_normalizer(size: int = DEFAULT_BANK_SIZE, seed: int = DEFAULT_BANK_SEED) -> Normalizer:
    """The normalizer of the bank (``size``, ``seed``): the shipped one for the default bank, else fitted."""
    if (size, seed) == (DEFAULT_BANK_SIZE, DEFAULT_BANK_SEED) and SHIPPED_NORMALIZER.is_file():
        return Normalizer.from_dict(json.loads(SHIPPED_NORMALIZER.read_text(encoding="utf-8")))
    return load_bank(size, seed).normalizer


def write_default_normalizer() -> Path:
    """Fit the default bank's normalizer and write it to :data:`SHIPPED_NORMALIZER`."""
    normalizer = fit_normalizer(generate(DEFAULT_BANK_SIZE, DEFAULT_BANK_SEED, split=BANK_SPLIT))
    SHIPPED_NORMALIZER.parent.mkdir(exist_ok=True)
    SHIPPED_NORMALIZER.write_text(json.dumps(normalizer.to_dict(), separators=(",", ":")) + "\n", encoding="utf-8")
    return SHIPPED_NORMALIZER


@computed_once(maxsize=4)
def load_bank(size: int = DEFAULT_BANK_SIZE, seed: int = DEFAULT_BANK_SEED) -> ExampleBank:
    """The bank of ``size`` generated examples (split ``bank``, ``seed``), normalized and indexed."""
    items = generate(size, seed, split=BANK_SPLIT)
    normalizer = fit_normalizer(items)
    examples: dict[str, Example] = {}
    for item in items:  # normalization can merge near-duplicates; keep the first of each
        text = normalizer(item["instruction"])
        examples.setdefault(text, Example(text, item["relation"]))
    unique = tuple(examples.values())
    return ExampleBank(unique, ExampleIndex(unique), normalizer)
