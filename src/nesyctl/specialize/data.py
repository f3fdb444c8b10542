"""Training examples for the relation adapter: generated ``bank`` instructions in the specialized prompt.

Each example is the prompt the symbolic layer sends to a specialized model (normalized instruction, a random
state) and the answer it must continue with, e.g.::

    Instruction: tuck the red chip under the blue chip        <- normalized as at decision time
    State: blue 612 85 red 40 733                             <- random: the relation does not depend on it
    {"relation": "                                            <- prompt ends here
    below"}                                                   <- target tokens

Only the ``bank`` split is used, so ``eval`` (and data/eval_varied.jsonl) stays unseen.
"""

from __future__ import annotations

import random
from dataclasses import dataclass

from nesyctl.language import generate
from nesyctl.relations import WORKSPACE_SIZE
from nesyctl.symbolic.bank import BANK_SPLIT, load_bank
from nesyctl.symbolic.prompt import specialized_relation_prompt

ANSWER_SUFFIX = '"}'  # closes the JSON object after the label


@dataclass(frozen=True)
class TrainingExample:
    prompt: str
    answer: str  # label + '"}'
    relation: str
    category: str


def training_examples(n: int, seed: int) -> list[TrainingExample]:
    """``n`` examples from the bank split drawn with ``seed``, each with its own random state (same seed)."""
    rng = random.Random(seed)
    normalizer = load_bank().normalizer
    examples = []
    for item in generate(n, seed, split=BANK_SPLIT):
        state = [rng.randint(0, int(WORKSPACE_SIZE)) for _ in range(4)]
        prompt = specialized_relation_prompt(normalizer(item["instruction"]), state)
        examples.append(TrainingExample(prompt, item["relation"] + ANSWER_SUFFIX, item["relation"],
                                        item["category"]))
    return examples
