"""Surface normalization of instructions before they reach the language model: casing, spacing, typos.

Normalization only: nothing here decides a relation. Tiny models read ``PUT THE RED OBJECT ABOVE`` or
``to the lfet of`` as different words from the ones in their examples, so words outside a known vocabulary are
repaired to the closest known word (optimal-string-alignment distance 1, or 2 for long words). The vocabulary
is the words of the example bank plus a list of common spatial and object words.
"""

from __future__ import annotations

import re
from collections.abc import Iterable

_WORD = re.compile(r"[a-z]+")
LONG_WORD = 7  # words this long may be two edits away from the intended one
MIN_REPAIR_LENGTH = 4  # shorter words are only repaired by swapping letters ("teh"), never by new letters

BASE_VOCABULARY = frozenset(
    """
    move put place bring push slide shift set drag carry take get go send position reposition keep stay
    red blue object objects marker markers block cube ball dot circle square piece item one
    the a an of to on in at so that it its is be should ends end up side hand
    left right above below over under beneath underneath top bottom upper lower higher lower north south east west
    please pls could would you mind can make sure then and but not no still stays does
    """.split()
)


def edit_distance(first: str, second: str, limit: int) -> int:
    """Optimal-string-alignment distance (insert, delete, substitute, swap neighbours), capped at limit + 1."""
    if abs(len(first) - len(second)) > limit:
        return limit + 1
    previous2: list[int] = []
    previous = list(range(len(second) + 1))
    for i, char_a in enumerate(first, start=1):
        current = [i] + [0] * len(second)
        for j, char_b in enumerate(second, start=1):
            cost = 0 if char_a == char_b else 1
            current[j] = min(previous[j] + 1, current[j - 1] + 1, previous[j - 1] + cost)
            if i > 1 and j > 1 and char_a == second[j - 2] and first[i - 2] == char_b:
                current[j] = min(current[j], previous2[j - 2] + 1)
        if min(current) > limit:
            return limit + 1
        previous2, previous = previous, current
    return previous[-1]


class Normalizer:
    """Lower-cases, splits punctuation off words and repairs misspelt words against a vocabulary."""

    def __init__(self, texts: Iterable[str] = ()) -> None:
        vocabulary = set(BASE_VOCABULARY)
        for text in texts:
            vocabulary.update(_WORD.findall(text.lower()))
        self.vocabulary = frozenset(vocabulary)
        self._by_length: dict[int, list[str]] = {}
        for word in sorted(self.vocabulary):
            self._by_length.setdefault(len(word), []).append(word)
        self._cache: dict[str, str] = {}

    def repair(self, word: str) -> str:
        """The vocabulary word closest to ``word`` if it is unknown and one is close enough, else ``word``."""
        if word in self.vocabulary:
            return word
        if len(word) < MIN_REPAIR_LENGTH:
            anagrams = [known for known in self._by_length.get(len(word), ()) if sorted(known) == sorted(word)]
            return anagrams[0] if len(anagrams) == 1 else word
        if word not in self._cache:
            limit = 2 if len(word) >= LONG_WORD else 1
            best, best_distance = word, limit + 1
            for length in range(len(word) - limit, len(word) + limit + 1):
                for candidate in self._by_length.get(length, ()):
                    distance = edit_distance(word, candidate, limit)
                    if distance < best_distance:
                        best, best_distance = candidate, distance
            self._cache[word] = best
        return self._cache[word]

    def __call__(self, instruction: str) -> str:
        """``"move teh red obect  to the LFET"`` -> ``"move the red object to the left"``; punctuation stays."""
        text = " ".join(instruction.lower().split())
        return _WORD.sub(lambda match: self.repair(match.group(0)), text)
