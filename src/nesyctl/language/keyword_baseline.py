"""``KeywordRelationParser``: a hand-written rule baseline that maps an instruction to a relation label.

This is the ``rule+dl`` baseline and a reference point in parse reports; the LLM methods never use it
(there the relation comes from the language model). Its rules, in order:

1. Split the instruction into clauses (at . ; , ! ? and "then"); drop clauses that are negated
   ("not above it", "do not put red left of blue").
2. Answer ``none`` when neither marker is named (red, blue or a common shade) or when a cue for a goal
   outside the four relations appears: diagonals, proximity (near, next to), containment (onto, into),
   colour changes, questions.
3. Find relation keywords (right/east, left/west, above/top/over/higher/north/up, below/under/beneath/
   lower/south/down/bottom), tolerating one swapped, missing or extra letter; the *last* one wins, since
   a correction or the goal usually comes after a description of the current state.
4. Inversion rule: if blue is the subject of that clause ("blue should be left of red", "so that blue ends
   up on red's right", "it has blue below it"), return the inverse relation.

It is deliberately simple; it is meant to be beaten.
"""

from __future__ import annotations

import re

from nesyctl.language.generator import INVERSE
from nesyctl.relations import NO_RELATION

RED_WORDS = frozenset({"red", "crimson", "scarlet"})
BLUE_WORDS = frozenset({"blue", "navy", "azure"})
KEYWORDS: dict[str, str] = {
    "right": "right_of", "east": "right_of", "rightward": "right_of", "rightwards": "right_of",
    "left": "left_of", "west": "left_of", "leftward": "left_of", "leftwards": "left_of",
    "above": "above", "top": "above", "over": "above", "higher": "above", "north": "above", "up": "above",
    "upward": "above", "upwards": "above", "atop": "above",
    "below": "below", "under": "below", "beneath": "below", "underneath": "below", "lower": "below",
    "south": "below", "down": "below", "downward": "below", "downwards": "below", "bottom": "below",
}
FUZZY_MIN_LENGTH = 4  # typo tolerance only for words this long ("lfet"), never for "up" or "top"
# phrases that use a keyword without meaning a relation to blue
_FALSE_KEYWORDS = re.compile(r"\b(over to|pick(ed)? up|it over|flip (\w+ ){0,3}over|upside down|set it down|"
                             r"start over|right now)\b")
_NONE_CUES = re.compile(
    r"\b(diagonal\w*|next to|near|close to|beside|onto|into|inside|around|between|away|toward\w*|touching|"
    r"north-?east|north-?west|south-?east|south-?west|upper|same height|level with|in line with|"
    r"paint|colou?r|green|yellow|purple|orange|black|white|pink|grey|gray|corner|middle|cent(er|re)|"
    r"exactly where|and to the)\b")
_QUESTION = re.compile(r"^\s*(is|are|where|what|which|how|who|why|when|can you see)\b.*\?\s*$")
_NEGATION = re.compile(r"^\s*(not|do not|don't|never|but not)\b")
_CLAUSE_BREAK = re.compile(r"[.;,!?]|\bthen\b")
_BLUE_SUBJECT = re.compile(r"\b(is|be|end up|ends up|sits|sit|lies|lie|appears|remains|stays|will be)\b")
_RED_POSSESSIVE = re.compile(r"\b(" + "|".join(sorted(RED_WORDS)) + r")( \w+)?'s\b")  # "red's", "red cube's"
_HAS_BLUE = re.compile(r"\b(has|have|with) (the )?(\w+ )?(" + "|".join(sorted(BLUE_WORDS)) + r")\b")


def _near(word: str, keyword: str) -> bool:
    """Equal, or one adjacent swap, one missing or one extra letter apart ("lfet", "rigt", "abovve")."""
    if word == keyword:
        return True
    if len(keyword) < FUZZY_MIN_LENGTH or abs(len(word) - len(keyword)) > 1:
        return False
    if len(word) == len(keyword):
        diffs = [i for i, (a, b) in enumerate(zip(word, keyword, strict=True)) if a != b]
        return (len(diffs) == 2 and diffs[1] == diffs[0] + 1
                and word[diffs[0]] == keyword[diffs[1]] and word[diffs[1]] == keyword[diffs[0]])
    shorter, longer = sorted((word, keyword), key=len)
    return any(longer[:i] + longer[i + 1:] == shorter for i in range(len(longer)))


def _relation_of(word: str) -> str | None:
    if word in KEYWORDS:
        return KEYWORDS[word]
    if len(word) >= FUZZY_MIN_LENGTH:
        for keyword, relation in KEYWORDS.items():
            if _near(word, keyword):
                return relation
    return None


class KeywordRelationParser:
    """Keyword rules with an inversion rule; ``parse(instruction)`` returns one of LABELS."""

    def parse(self, instruction: str) -> str:
        text = instruction.lower().replace("->", " ").replace("=>", " ")
        words = set(re.findall(r"[a-z]+", text))
        if not words & (RED_WORDS | BLUE_WORDS) or _QUESTION.match(text) or _NONE_CUES.search(text):
            return NO_RELATION
        chosen: tuple[str, str, int] | None = None  # (relation, clause, position of the keyword)
        for clause in _CLAUSE_BREAK.split(_FALSE_KEYWORDS.sub(" ", text)):
            if _NEGATION.match(clause):
                continue
            for match in re.finditer(r"[a-z]+", clause):
                relation = _relation_of(match.group())
                if relation is not None:
                    chosen = (relation, clause, match.start())
        if chosen is None:
            return NO_RELATION
        relation, clause, position = chosen
        return INVERSE[relation] if _blue_is_subject(clause, position) else relation

    __call__ = parse


def _blue_is_subject(clause: str, keyword_position: int) -> bool:
    """Whether the clause places blue relative to red ("blue ends up on red's right") rather than red."""
    before = clause[:keyword_position]
    if _HAS_BLUE.search(before):
        return True
    blue_positions = [m.end() for m in re.finditer(r"[a-z]+", before) if m.group() in BLUE_WORDS]
    if not blue_positions:
        return False
    between = _RED_POSSESSIVE.sub(" ", before[blue_positions[-1]:])  # "on red's right" keeps blue the subject
    names_red = any(word in RED_WORDS for word in re.findall(r"[a-z]+", between))
    return bool(_BLUE_SUBJECT.search(between)) and not names_red
