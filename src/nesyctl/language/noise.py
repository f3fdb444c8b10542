"""The ``noisy`` category: how people really type an instruction - typos, casing, politeness, terse forms.

A noisy instruction starts from a clean imperative ("Move the red object to the left of the blue one") or a
terse form ("red -> left of blue") and receives at least one surface change: a typo (two letters swapped,
one dropped, one doubled, "teh"), a change of case, "to" written "2", doubled spaces, or polite words
around it ("would you mind moving ...?"). Eval-only changes (a neighbouring key hit, two words run
together) are marked as held out, like eval-only vocabulary. None of them changes the relation.
"""

from __future__ import annotations

import re
from collections.abc import Callable

from nesyctl.language import vocabulary as vocab
from nesyctl.language.sampling import Draw, Fields, capitalize, markers, phrase

MIN_TYPO_WORD = 4  # shorter words ("red", "of") stay intact so the sentence remains readable
MAX_TYPOS = 2
EXTRA_NOISE_RATE = 0.35  # chance of each further change after the first
SIMPLE_NOUN_RATE = 0.5  # noisy forms often say just "the red object"

# a few neighbouring keys on a QWERTY keyboard, for eval-only substitution typos
_NEIGHBOURS = {"a": "s", "e": "r", "i": "o", "o": "p", "t": "r", "h": "j", "l": "k", "r": "t", "s": "d",
               "g": "h", "b": "v", "v": "b", "u": "y", "n": "m", "w": "e", "f": "g"}


def _typo(draw: Draw, text: str) -> str:
    words = text.split(" ")
    candidates = [i for i, word in enumerate(words) if word.isalpha() and len(word) >= MIN_TYPO_WORD]
    if not candidates:
        return text
    index = draw.rng.choice(candidates)
    word = words[index]
    kinds = ("swap", "drop", "double", "neighbour") if draw.split == "eval" else ("swap", "drop", "double")
    kind = draw.rng.choice(kinds)
    position = draw.rng.randrange(1, len(word) - 1)
    if kind == "swap":
        word = word[:position] + word[position + 1] + word[position] + word[position + 2:]
    elif kind == "drop":
        word = word[:position] + word[position + 1:]
    elif kind == "double":
        word = word[:position] + word[position] + word[position:]
    else:
        letter = word[position].lower()
        draw.mark_novel()
        word = word[:position] + _NEIGHBOURS.get(letter, letter + letter) + word[position + 1:]
    if word.lower() in vocab.HELD_OUT_WORDS:  # "blue" misspelt "bleu", an eval-only word
        draw.mark_novel()
    words[index] = word
    return " ".join(words)


def _teh(draw: Draw, text: str) -> str:
    return re.sub(r"\bthe\b", "teh", text, count=1)


def _casing(draw: Draw, text: str) -> str:
    return text.upper() if draw.chance(0.5) else text.lower()


def _texting(draw: Draw, text: str) -> str:
    return re.sub(r"\bto\b", "2", text)


def _spacing(draw: Draw, text: str) -> str:
    words = text.split(" ")
    if len(words) < 3:
        return text
    index = draw.rng.randrange(len(words) - 1)
    if draw.split == "eval" and draw.chance(0.3):
        draw.mark_novel()
        return " ".join(words[:index] + [words[index] + words[index + 1]] + words[index + 2:])
    return " ".join(words[:index + 1]) + "  " + " ".join(words[index + 1:])


_SURFACE_CHANGES: tuple[Callable[[Draw, str], str], ...] = (
    _typo, _typo, _typo, _teh, _casing, _texting, _spacing)


def _clean_imperative(draw: Draw, relation: str) -> tuple[str, str]:
    """A plain instruction split into its verb and the rest: ("move", "the red object to the left of ...")."""
    if draw.chance(SIMPLE_NOUN_RATE):
        fields = Fields(red="the red object", blue=draw.rng.choice(("the blue object", "the blue one")))
    else:
        fields = markers(draw, bare_rate=0.3)
    pools = [vocab.TEMPLATE_DESTINATION, vocab.TEMPLATE_DESTINATION, vocab.LEXICAL_STATIVE]
    rest = f"{fields['red']} {phrase(draw, pools, relation, fields['blue'])}"
    return draw.pick(vocab.TEMPLATE_VERBS), rest


def _polite(draw: Draw, relation: str) -> str:
    verb, rest = _clean_imperative(draw, relation)
    if draw.chance(0.6):
        prefix = draw.pick(vocab.POLITE_PREFIXES)
        if prefix == "would you mind ":
            return capitalize(f"{prefix}{vocab.GERUNDS[verb]} {rest}?")
        text = f"{prefix}{verb} {rest}"
        return capitalize(text) + ("?" if prefix.startswith(("could", "can")) else "")
    return capitalize(f"{verb} {rest}") + draw.pick(vocab.POLITE_SUFFIXES)


def _terse(draw: Draw, relation: str) -> str:
    return draw.pick(vocab.TERSE_CARRIERS).format(
        r=draw.pick(vocab.TERSE_MARKERS), b=draw.pick(vocab.TERSE_REFERENCES),
        rel=draw.pick(vocab.TERSE_RELATIONS[relation]))


def noisy_instruction(draw: Draw, relation: str) -> str:
    """One noisy instruction stating ``relation``; every one differs from its clean form somehow."""
    kind = draw.rng.choice(("plain", "plain", "polite", "terse"))
    if kind == "terse":
        return _terse(draw, relation) if draw.chance(0.6) else _typo(draw, _terse(draw, relation))
    if kind == "polite":
        text, changes = _polite(draw, relation), 0  # politeness is the change; more is optional
    else:
        verb, rest = _clean_imperative(draw, relation)
        clean = text = capitalize(f"{verb} {rest}")
        while text == clean:  # some changes do not apply to every sentence (no "to" to write as "2")
            text = draw.rng.choice(_SURFACE_CHANGES)(draw, text)
        changes = 1
    for _ in range(MAX_TYPOS + 1 - changes):
        if draw.chance(EXTRA_NOISE_RATE):
            text = draw.rng.choice(_SURFACE_CHANGES)(draw, text)
    return text
