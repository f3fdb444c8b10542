"""Surface normalization of instructions before they reach the language model: casing, spacing, typos.

Normalization only: nothing here decides a relation. Tiny models read ``PUT THE RED OBJECT ABOVE`` or
``to the lfet of`` as different words from the ones in their examples, so words outside a known vocabulary are
repaired to the closest known word (optimal-string-alignment distance 1, or 2 for long words). The vocabulary
is the words of the example bank plus a list of common spatial and object words.
"""

from __future__ import annotations

import re
from collections.abc import Iterable

from rapidfuzz.distance import OSA

from nesyctl.caching import computed_once

_WORD = re.compile(r"[a-z0-9]+(?:'[a-z]+)?")  # "shouldn't" is one word, never repaired into "should"
LONG_WORD = 7  # words this long may be two edits away from the intended one
MIN_REPAIR_LENGTH = 4  # shorter words are only repaired by swapping letters ("teh"), never by new letters

BASE_VOCABULARY = frozenset([  # words every instruction may use, whatever the bank holds
    "move", "put", "place", "bring", "push", "slide", "shift", "set", "drag", "carry", "take", "get", "go",
    "send", "position", "reposition", "keep", "stay", "red", "blue", "object", "objects", "marker",
    "markers", "block", "cube", "ball", "dot", "circle", "square", "piece", "item", "one", "the", "a", "an",
    "of", "to", "on", "in", "at", "so", "that", "it", "its", "is", "be", "should", "ends", "end", "up",
    "side", "hand", "left", "right", "above", "below", "over", "under", "beneath", "underneath", "top",
    "bottom", "upper", "lower", "higher", "north", "south", "east", "west", "please", "pls", "could",
    "would", "you", "mind", "can", "make", "sure", "then", "and", "but", "not", "no", "still", "stays",
    "does",
])

# Words that carry a negation: never repaired, whatever a dictionary says ("dont" is no slip of "done").
NEGATIONS = frozenset(["not", "no", "nor", "never", "none", "nothing", "nowhere", "neither", "without", "dont",
                       "cant", "wont", "isnt", "arent", "wasnt", "werent", "doesnt", "didnt", "shouldnt",
                       "wouldnt", "couldnt", "mustnt", "aint", "except", "but"])

# Single-word shades of the two marker colours, read as the colour itself (general English, not a list of
# the generator's words): the model and the retrieval then see "red"/"blue" whatever shade was named.
SHADES = {
    **dict.fromkeys(("crimson", "scarlet", "ruby", "vermilion", "vermillion", "carmine", "maroon"), "red"),
    **dict.fromkeys(("navy", "azure", "cobalt", "sapphire", "cerulean", "ultramarine"), "blue"),
}


MARKER_COLOURS = ("red", "blue")


def marker_slip(word: str) -> str | None:
    """The marker colour that an unknown word is one edit from, with the colour's first letter ("ble", "bkue",
    "buue", "rde", "rred"), so that a misspelt colour never reads as one the board lacks (the model would then
    rightly answer ``none``). "red" is too short to lose or change a letter safely ("rad"): only a swap or an
    added letter counts for it."""
    for colour in MARKER_COLOURS:
        if word[0] != colour[0] or edit_distance(word, colour, 1) != 1:
            continue
        if len(colour) > 3 or len(word) > len(colour) or sorted(word) == sorted(colour):
            return colour
    return None


def edit_distance(first: str, second: str, limit: int) -> int:
    """Optimal-string-alignment distance (insert, delete, substitute, swap two), capped at limit + 1."""
    return int(OSA.distance(first, second, score_cutoff=limit))


@computed_once(maxsize=1)
def english_words() -> frozenset[str]:
    """Words of pyspellchecker's English frequency list (160k): a real word is never "repaired"."""
    from spellchecker import SpellChecker

    return frozenset(SpellChecker(language="en").word_frequency.dictionary)


TARGET_SHARE = 0.005  # a word is a repair target if it occurs in this share of the vocabulary texts


def _is_small_slip(word: str, candidate: str) -> bool:
    """Two neighbouring letters swapped or one letter doubled: slips that rarely turn a word into another."""
    if sorted(word) == sorted(candidate) and edit_distance(word, candidate, 1) == 1:
        return True
    return any(word[i] == word[i - 1] and word[:i] + word[i + 1:] == candidate for i in range(1, len(word)))


class Normalizer:
    """Lower-cases, collapses spaces, names shades by their colour and repairs misspelt words.

    A word is repaired only when it is unknown (to the bank and to an English dictionary, so "off", "touches"
    and "start" stay as written), carries no negation or apostrophe, and one frequent word of the vocabulary
    (a *target*: relation words, marker words, function words) is within a small slip of it, so rarer real
    words ("counter", "arrange") are not "repaired" into frequent ones ("corner", "orange").
    """

    def __init__(self, texts: Iterable[str] = ()) -> None:
        counts: dict[str, int] = dict.fromkeys(BASE_VOCABULARY, 0)
        documents = 0
        for text in texts:
            documents += 1
            for word in set(_WORD.findall(text.lower())):
                counts[word] = counts.get(word, 0) + 1
        threshold = TARGET_SHARE * documents
        targets = sorted((word for word, count in counts.items()
                          if word.isalpha() and (word in BASE_VOCABULARY or count >= threshold)),
                         key=lambda word: (-counts[word], word))  # most frequent first: it wins ties
        self._set(counts, targets)

    def _set(self, vocabulary: Iterable[str], targets: list[str]) -> None:
        self.vocabulary = frozenset(vocabulary)
        self.targets = list(targets)
        self._targets_by_length: dict[int, list[str]] = {}
        for word in targets:
            self._targets_by_length.setdefault(len(word), []).append(word)
        self._cache: dict[str, str] = {}

    def to_dict(self) -> dict[str, list[str]]:
        """What the normalizer learned from its texts, as plain JSON data (see :meth:`from_dict`)."""
        return {"vocabulary": sorted(self.vocabulary), "targets": self.targets}

    @classmethod
    def from_dict(cls, data: dict[str, list[str]]) -> Normalizer:
        """The normalizer :meth:`to_dict` described, without the texts it was fitted on."""
        normalizer = cls()
        normalizer._set(data["vocabulary"], data["targets"])
        return normalizer

    def repair(self, word: str) -> str:
        """The target word that ``word`` is a slip of, if ``word`` is unknown; otherwise ``word`` itself."""
        if word in SHADES:
            return SHADES[word]
        if (word in self.vocabulary or word in NEGATIONS or word.isdigit() or "'" in word
                or len(word) < MIN_REPAIR_LENGTH - 1):
            return word
        if word not in self._cache:
            self._cache[word] = word if word in english_words() else marker_slip(word) or self._closest(word)
        return self._cache[word]

    def _closest(self, word: str) -> str:
        has_digit = not word.isalpha()
        limit = 2 if len(word) >= LONG_WORD else 1
        best, best_distance = word, limit + 1
        for length in range(len(word) - limit, len(word) + limit + 1):
            for candidate in self._targets_by_length.get(length, ()):
                distance = edit_distance(word, candidate, limit)
                if distance >= best_distance:
                    continue
                slip = _is_small_slip(word, candidate)
                short = len(word) < MIN_REPAIR_LENGTH
                if short and not (slip or has_digit):
                    continue  # "teh" -> "the", "r3d" -> "red"; never "cup" -> "up"
                if distance == 1 and len(word) == MIN_REPAIR_LENGTH and not (slip or has_digit):
                    continue  # "rest" is no slip of "west"
                if distance == 2 and candidate[0] != word[0]:
                    continue
                best, best_distance = candidate, distance
        return best

    def __call__(self, instruction: str) -> str:
        """``"Move teh red obect  to the LFET"`` -> ``"move the red object to the left"``."""
        text = " ".join(instruction.lower().split())
        return _WORD.sub(lambda match: self.repair(match.group(0)), text)
