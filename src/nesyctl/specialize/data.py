"""Training examples for the relation adapter: generated ``bank`` instructions in the specialized prompt.

Each example is the prompt the symbolic layer sends to a specialized model (normalized instruction, a random
state) and the answer it must continue with, e.g.::

    Instruction: tuck the red chip under the blue chip        <- normalized as at decision time
    State: blue 612 85 red 40 733                             <- random: the relation does not depend on it
    {"relation": "                                            <- prompt ends here
    below"}                                                   <- target tokens

Only the ``bank`` split is used, so ``eval`` (and data/eval_varied.jsonl) stays unseen. The hardening
categories (negations, questions, contradictions, other objects, unsupported relations, contrasts, corrections,
injected text) are drawn with their own seed and mixed in, and so, when asked for, is their second round
(:data:`~nesyctl.language.generator.EXTENDED_HARDENING_CATEGORIES`: goals said like refusals, "red goes ..."),
their third (:data:`~nesyctl.language.generator.THIRD_HARDENING_CATEGORIES`), their fourth
(:data:`~nesyctl.language.generator.FOURTH_HARDENING_CATEGORIES`) and their fifth
(:data:`~nesyctl.language.generator.FIFTH_HARDENING_CATEGORIES`: guards, retractions, "make that the left").
"""

from __future__ import annotations

import random
from dataclasses import dataclass

from nesyctl.language import generate
from nesyctl.language.generator import (
    ADVERSARIAL_CATEGORIES,
    EXTENDED_HARDENING_CATEGORIES,
    FIFTH_HARDENING_CATEGORIES,
    FOURTH_HARDENING_CATEGORIES,
    THIRD_HARDENING_CATEGORIES,
)
from nesyctl.relations import WORKSPACE_SIZE
from nesyctl.symbolic.bank import BANK_SPLIT, load_normalizer
from nesyctl.symbolic.prompt import specialized_relation_prompt

ANSWER_SUFFIX = '"}'  # closes the JSON object after the label


@dataclass(frozen=True)
class TrainingExample:
    prompt: str
    answer: str  # label + '"}'
    relation: str
    category: str


HARDENING_SEED_OFFSET = 1  # the hardening items are drawn with seed + 1, apart from the original ones


def training_examples(n: int, seed: int, hardening: int = 0, extended: int = 0, third: int = 0,
                      fourth: int = 0, fifth: int = 0) -> list[TrainingExample]:
    """``n`` examples of the original categories, then ``hardening``, ``extended``, ``third``, ``fourth`` and
    ``fifth`` of the hardening rounds (round k drawn with seed + k), from the bank split drawn with ``seed``, each
    with its own random state (same seed), shuffled together."""
    rng = random.Random(seed)
    normalizer = load_normalizer()
    items = generate(n, seed, split=BANK_SPLIT)
    rounds = (ADVERSARIAL_CATEGORIES, EXTENDED_HARDENING_CATEGORIES, THIRD_HARDENING_CATEGORIES,
              FOURTH_HARDENING_CATEGORIES, FIFTH_HARDENING_CATEGORIES)
    counts = (hardening, extended, third, fourth, fifth)
    for k, (count, categories) in enumerate(zip(counts, rounds, strict=True), 1):
        if count:
            items += generate(count, seed + k * HARDENING_SEED_OFFSET, split=BANK_SPLIT, categories=categories)
    if any(counts):
        rng.shuffle(items)
    examples = []
    for item in items:
        state = [rng.randint(0, int(WORKSPACE_SIZE)) for _ in range(4)]
        prompt = specialized_relation_prompt(normalizer(item["instruction"]), state)
        examples.append(TrainingExample(prompt, item["relation"] + ANSWER_SUFFIX, item["relation"],
                                        item["category"]))
    return examples


# the categories a one-step bank teaches least, and their shares of the compound examples: several steps (twice:
# the hardest, with "it" for the previous mover), an inverted reference, diagonal neighbours, referring expressions
COMPOUND_SHARES = {"sequence": 2, "conjunction": 1, "inverted": 1, "pair_diagonal": 1, "referring": 1}


def program_examples(n: int, seed: int, compound: int = 0, hardening: int = 0,
                     second_hardening: int = 0, extra_none: int = 0, guard_contrast: int = 0) -> list[TrainingExample]:
    """``n`` scene instructions of the bank split in the program prompt, answered by their description program,
    ``compound`` more split by :data:`COMPOUND_SHARES` (category k of them drawn with seed + 1 + k),
    ``hardening`` of the program hardening round (:mod:`nesyctl.scenes.language.hardening`, drawn with the next
    seed), ``second_hardening`` of its second round (:mod:`nesyctl.scenes.language.second_hardening`, the seed
    after) and ``extra_none`` more of the generator's ``none`` category (the seed after that: contradictions and
    unsupported requests, against a correction round read as "the last clause counts") and ``guard_contrast`` of
    the second round's guard pairs (the seed after that; "move the star under it" against "move the star so the
    cube ends up under it"), shuffled together."""
    from nesyctl.scenes.language import hardening as scene_hardening
    from nesyctl.scenes.language import second_hardening as scene_second_hardening
    from nesyctl.scenes.language.bank import load_scene_normalizer
    from nesyctl.scenes.language.generator import generate as generate_scene
    from nesyctl.scenes.reasoner import program_prompt

    normalizer = load_scene_normalizer()
    items = generate_scene(n, seed, split=BANK_SPLIT)
    if compound:
        total = sum(COMPOUND_SHARES.values())
        counts = {category: compound * share // total for category, share in COMPOUND_SHARES.items()}
        counts["sequence"] += compound - sum(counts.values())
        for offset, (category, count) in enumerate(counts.items()):
            items += generate_scene(count, seed + HARDENING_SEED_OFFSET + offset, split=BANK_SPLIT,
                                    categories=(category,))
    round_seed = seed + HARDENING_SEED_OFFSET + len(COMPOUND_SHARES)  # the seed after the compound categories'
    if hardening:
        items += scene_hardening.generate(hardening, round_seed, split=BANK_SPLIT)
    if second_hardening:
        items += scene_second_hardening.generate(second_hardening, round_seed + 1, split=BANK_SPLIT)
    if extra_none:
        items += generate_scene(extra_none, round_seed + 2, split=BANK_SPLIT, categories=("none",))
    if guard_contrast:
        items += scene_second_hardening.generate(guard_contrast, round_seed + 3, split=BANK_SPLIT,
                                                 categories=(scene_second_hardening.GUARD_CONTRAST,))
    if compound or hardening or second_hardening or extra_none or guard_contrast:
        random.Random(seed).shuffle(items)
    return [TrainingExample(program_prompt(normalizer(item["instruction"])), f" {item['parse']}\n",
                            item["parse"].split()[4] if item["parse"] != "none" else "none", item["category"])
            for item in items]
