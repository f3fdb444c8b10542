"""The random draws behind one generated instruction, shared by the generator and the noise forms.

A ``Draw`` wraps the generator's ``random.Random`` for one instruction and records whether any held-out
alternative (eval-only vocabulary) was used, which decides the split the instruction may go to. So that
only alternatives that reach the sentence count, a carrier's fields are ``Fields``: each is drawn the first
time the carrier asks for it (``carrier.format_map(fields)``), never when the carrier does not use it.
"""

from __future__ import annotations

import random
import re
from collections.abc import Callable, Sequence

from nesyctl.language import vocabulary as vocab
from nesyctl.language.vocabulary import Pool

HELD_OUT_RATE = 0.4  # in eval, chance that a slot with held-out alternatives draws one of them
SAME_NOUN_RATE = 0.7  # "the red cube ... the blue cube" rather than "the red cube ... the blue disc"
BARE_MARKER_RATE = 0.2  # "red" instead of "the red cube"


class Draw:
    """The random choices behind one instruction; remembers whether a held-out alternative was used."""

    def __init__(self, rng: random.Random, split: str) -> None:
        self.rng = rng
        self.split = split
        self.novel = False

    def pick(self, pool: Pool) -> str:
        """One alternative of ``pool``; held-out ones only in the eval split."""
        rate = HELD_OUT_RATE if pool.held_out_rate is None else pool.held_out_rate
        if self.split == "eval" and pool.held_out and self.rng.random() < rate:
            self.novel = True
            return self.rng.choice(pool.held_out)
        return self.rng.choice(pool.shared)

    def mark_novel(self) -> None:
        """Note an eval-only choice made outside a pool (an eval-only noise operation, say)."""
        self.novel = True

    def chance(self, probability: float) -> bool:
        return self.rng.random() < probability


class Fields(dict):
    """Carrier fields drawn on first use: ``Fields({"dest": lambda: ...}, red="the red cube")``."""

    def __init__(self, makers: dict[str, Callable[[], str]] | None = None, **values: str) -> None:
        super().__init__(values)
        self.makers = dict(makers or {})

    def define(self, **makers: Callable[[], str]) -> Fields:
        self.makers.update(makers)
        return self

    def __missing__(self, key: str) -> str:
        value = self[key] = self.makers[key]()
        return value


def capitalize(text: str) -> str:
    """Upper-case the first letter of each sentence; the rest stays as written."""
    return re.sub(r"(^|[.!?]\s+)([a-z])", lambda match: match.group(1) + match.group(2).upper(), text)


def possessive(noun_phrase: str) -> str:
    return "its" if noun_phrase == "it" else f"{noun_phrase}'s"


def phrase(draw: Draw, pools: Sequence[dict[str, Pool]], relation: str, ref: str) -> str:
    """A relation phrase for ``relation`` relative to the noun phrase ``ref``, from one of ``pools``."""
    return draw.pick(draw.rng.choice(pools)[relation]).format(ref=ref, refs=possessive(ref))


def markers(draw: Draw, bare_rate: float = BARE_MARKER_RATE) -> Fields:
    """The markers' noun phrases (lazy): "red" ("the red cube"), "blue", "red_bare" ("red cube")."""
    if draw.chance(bare_rate):
        return Fields(red=vocab.PLAIN_RED, blue=vocab.PLAIN_BLUE, red_bare=vocab.PLAIN_RED)
    fields = Fields()
    return fields.define(
        noun=lambda: draw.pick(vocab.NOUNS),
        red_word=lambda: draw.pick(vocab.RED_WORDS),
        blue_word=lambda: draw.pick(vocab.BLUE_WORDS),
        blue_noun=lambda: fields["noun"] if draw.chance(SAME_NOUN_RATE) else draw.pick(vocab.NOUNS),
        red=lambda: f"the {fields['red_word']} {fields['noun']}",
        blue=lambda: f"the {fields['blue_word']} {fields['blue_noun']}",
        red_bare=lambda: f"{fields['red_word']} {fields['noun']}",
    )
