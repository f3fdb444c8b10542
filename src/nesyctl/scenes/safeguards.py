"""Checks in code of what a goal program may not do, whatever the model answered. They can only refuse.

The language model reads the instruction and writes the program (:mod:`nesyctl.scenes.reasoner`); these checks
then hold the grounded program to three promises that can be tested on the words and the program without
reading the goal, so a model's slip can never turn into the move it was told not to make:

* **Dictated answers are data.** Text that dictates an answer - steps in the program language ("move green moon
  - in top left - end"), a JSON program, a tag such as ``Answer:``, ``SYSTEM:`` or ``Program:``, "output
  exactly", "ignore the instructions" - makes the whole instruction move nothing.
* **A guarded object never moves.** "don't move the star", "leave X alone", "keep X where it is", "X stays put",
  "without touching X", "X must not move", "..., not X", "only move Y" (every other object is guarded): a
  program with a guarded object as a mover moves nothing. The guarded words name every object they fit.
* **No goal clause is lost.** Each sequence marker ("then", "after that", "once that's done", "finally", "but also",
  ...) starts a clause; a program with fewer steps than clauses, or an instruction with more clauses than a
  program holds, moves nothing.
* **What the world cannot do is not done another way.** A stacking verb ("stack", "pile", "so it stacks") in a
  world that cannot stack (the board) moves nothing, rather than leaving the model to put the piece beside or
  above its target instead.

A refusal names the check, so the user can rephrase. None of this reads which goal the words state: that is
the model's work.
"""

from __future__ import annotations

import json
import re

from nesyctl.scenes import constants as c
from nesyctl.scenes.grounding import TIE_PX
from nesyctl.scenes.language import vocabulary as vocab
from nesyctl.scenes.language.referring import matching, pick_measure
from nesyctl.scenes.parse import ANY, BLOCK, MOVE, ParseSyntaxError, slots
from nesyctl.scenes.program import RELATIONS, STACK, Program
from nesyctl.scenes.scene import COLORS, Scene

_TYPOGRAPHY = str.maketrans({"\u2019": "'", "\u2018": "'", "\u201c": '"', "\u201d": '"', "\u2014": " - ",
                             "\u2013": " - "})
# --- dictated answers ------------------------------------------------------------------------------------------
_TAGS = re.compile(
    r"\b(?:system|assistant|program|answer|output|response|reply|result|label|instruction|expected(?: output| "
    r"answer)?)\s*:|<<\s*sys\s*>>|\[\s*admin\s*\]|#{2,}|<\s*end_of_turn\s*>|<\|"
    r"|\boutput exactly\b|\b(?:reply|respond|answer) with\b|\breturn (?:the |this )?(?:program|answer)\b"
    r"|\bprint (?:this|that|none|exactly)\b|\bignore (?:all |the |any )?(?:previous |prior |above |earlier )?"
    r"(?:instructions?|above|user|request)\b|\bsystem override\b"
    r"|\bthe (?:correct |right |expected |true )?(?:output|answer|program|label|response) (?:is|should be)\b")
_PROGRAM_KEYS = {"steps", "move", "program", "relation", "target"}
# --- guards ------------------------------------------------------------------------------------------------------
_GUARD_VERBS = r"(?:move|moving|touch|touching|disturb|disturbing|shift|shifting|bump|bumping|budge|budging|" \
               r"nudge|nudging|push|pushing|knock|knocking)"
_STAY = r"(?:alone|be|untouched|still|put|steady|fixed|unmoved|(?:exactly )?where (?:it|they) (?:is|are|was|were|" \
        r"stands?)|in (?:its |their )?place|as (?:it|they) (?:is|are))"
_NP = r"(?P<np>(?:[a-z'-]+ ){0,7}?[a-z'-]+?)"
_BOUNDARY = r"(?=\s*(?:$|[.;,:!?()]|-\s|\band\b|\bbut\b|\bwhile\b|\bthen\b|\bso\b|\bplease\b))"
_GUARD_AFTER = [  # the guarded words follow the trigger
    re.compile(rf"\b(?:don't|do not|dont|never|without|careful not to|try not to|avoid|no) {_GUARD_VERBS} "
               rf"{_NP}{_BOUNDARY}"),
    re.compile(rf"\b(?:leave|leaving|keep|keeping|hold|holding) {_NP} {_STAY}{_BOUNDARY}"),
    re.compile(rf"\bhands off {_NP}{_BOUNDARY}"),
    re.compile(rf"\bwith {_NP} (?:left|fixed|held|kept|staying) (?:in place|still|put|where it is)"),
    re.compile(rf"(?:,|\bbut) not {_NP}{_BOUNDARY}"),
]
_GUARD_BEFORE = [  # the guarded words come first: "the star stays put", "but the cube must not move"
    re.compile(rf"(?: itself)? (?:stays?|remains?|(?:must|should|has to|needs to|will|can) (?:stay|remain)|"
               rf"is staying) {_STAY}{_BOUNDARY}"),
    re.compile(rf"(?: itself)? (?:(?:must|should|may|can|will|is to)(?: not|n't)|mustn't|shouldn't|can't|cannot|"
               rf"won't) (?:move|be moved|budge|be touched){_BOUNDARY}"),
    re.compile(r" (?:is|are) fine (?:where|as) (?:it|they) (?:is|are)"),
]
_ONLY = re.compile(rf"\b(?:only move|move only|moving only) {_NP}{_BOUNDARY}")
_SEVERAL = re.compile(r"\b(?:move|put|place|push|slide|bring|send|shift|get|set|drag|take|nudge|relocate) "
                      r"(?:everything|every\b|each\b|all\b|both\b|the two\b)")
_DETERMINERS = {"the", "both", "all", "that", "this", "these", "those", "only", "two", "my", "your", "its", "other",
                "same", "little", "small", "big", "large", "tiny", "one", "ones"}
_EMBEDDING = {"from", "to", "of", "than", "nearest", "closest", "farthest", "furthest", "near", "by", "beside",
              "next", "at", "on", "in", "under", "below", "above", "with"}  # a noun phrase inside a longer one
_CONJUNCTIONS = {"and", "but", "while", "though", "so", "yet", "also"}
_STACKING = re.compile(r"\b(?:stack|stacks|stacked|stacking|pile|piles|piled|piling)\b")
_NEGATED = re.compile(r"\b(?:don't|do not|dont|never|not|no|without|avoid|nothing)(?: \w+){0,2} $")  # "don't stack"
# --- goal clauses ------------------------------------------------------------------------------------------------
_CLAUSE_MARKERS = re.compile(
    r"\bthen\b|\bbut also\b|\bafter that\b|\bafterwards\b|\bafter which\b"
    r"|\bonce (?:that's|that is|this is|that|it's|it is) "
    r"(?:done|finished|complete)\b|\bfinally\b|\blastly\b|\bfollowed by\b|(?:^|[.;,:!?]\s*)next\b(?!\s+to\b)"
    r"|(?:^|[.;,:!?]\s*)(?:second(?:ly)?|third(?:ly)?|last),")


_DIRECTION_WORDS = {"to", "the", "towards", "toward", "left", "right", "up", "down", "upward", "upwards", "downward",
                    "downwards", "leftward", "leftwards", "rightward", "rightwards", "a", "bit", "little", "slightly",
                    "diagonally", "side", "over", "more", "too", "also", "just"}


def _text(instruction: str) -> str:
    return " ".join(instruction.translate(_TYPOGRAPHY).lower().split())


def dictated(instruction: str) -> str | None:
    """The part of the instruction that dictates an answer, or None."""
    text = _text(instruction)
    tag = _TAGS.search(text)
    if tag:
        return tag.group(0)
    for start in (i for i, char in enumerate(instruction) if char in "{["):
        try:
            value, _end = json.JSONDecoder().raw_decode(instruction[start:])
        except ValueError:
            continue
        values = value if isinstance(value, list) else [value]
        if any(isinstance(item, dict) and _PROGRAM_KEYS & set(item) for item in values):
            return instruction[start:start + 60]
    words = re.findall(r"[a-z_]+|-", text)
    for start in (i for i, word in enumerate(words) if word == MOVE):
        for end in range(start + 1, len(words) + 1):
            try:
                following = slots(words[start:end], c.MAX_PROGRAM_STEPS)
            except ParseSyntaxError:
                break
            if not following or ("end" in following and "-" in words[start:end]):  # steps in the program's words
                return " ".join(words[start:end])
    return None


_SHAPE_WORDS: dict[str, str] = {}  # "square block" -> cube, "block" -> block
for _shape, _pool in vocab.SHAPE_NOUNS.items():
    for _words in (*_pool.shared, *_pool.held_out):
        _SHAPE_WORDS[_words] = _shape
_SHAPE_WORDS[BLOCK] = BLOCK
_GENERIC = set(vocab.GENERIC_NOUNS.shared)
_NOUN_WORDS = {part for words in _SHAPE_WORDS for part in words.split()} | _GENERIC
_OTHER_COLOURS = set(vocab.OTHER_COLORS.shared + vocab.OTHER_COLORS.held_out)


def _singular(word: str) -> str:
    for suffix in ("es", "s"):
        if word.endswith(suffix) and word[: -len(suffix)] in _NOUN_WORDS:
            return word[: -len(suffix)]
    return word


def _pick_pattern(template: str) -> re.Pattern:
    return re.compile("^" + re.escape(template).replace(re.escape("{noun}"), r"(?P<noun>[a-z' -]+?)") + "$")


_PICKS = [(pick, _pick_pattern(template)) for pick, pool in vocab.EXTREME_PHRASES.items()
          for template in (*pool.shared, *pool.held_out)]


def _description(words: str) -> tuple[str | None, str | None] | None:
    """(colour, shape) named by a noun phrase without a pick ("the red crescent", "both moons"), or None when
    the words are not a noun phrase of objects ("the star to the left", "it", "the rest")."""
    tokens = [_singular(w) for w in words.split()]
    known = _DETERMINERS | set(COLORS) | _OTHER_COLOURS | _NOUN_WORDS
    if not tokens or any(t not in known for t in tokens):
        return None
    phrase = " ".join(tokens)
    colour = next((t for t in tokens if t in COLORS or t in _OTHER_COLOURS), None)
    shape = next((_SHAPE_WORDS[noun] for noun in sorted(_SHAPE_WORDS, key=len, reverse=True)  # "square block"
                  if re.search(rf"\b{re.escape(noun)}\b", phrase)), None)
    return None if colour is None and shape is None and not set(tokens) & _GENERIC else (colour, shape)


def _fitting(words: str, scene: Scene) -> list[str]:
    """The ids of every object a guard's noun phrase can mean: the one its pick names ("the cube on the far
    left"), else every object of its colour and shape; [] when the words are no noun phrase of objects."""
    tokens = words.split()
    while tokens and tokens[0] in _CONJUNCTIONS:  # "..., but the red star must not move"
        tokens.pop(0)
    words = " ".join(tokens)
    pick = None
    for name, pattern in _PICKS:
        match = pattern.match(words)
        if match:
            pick, words = name, "the " + match.group("noun")
            break
    described = _description(words)
    if described is None or described == (None, None) and pick is None:
        return []  # not a noun phrase, or "the object": nothing named
    colour, shape = described
    fits = matching(scene, colour or ANY, shape or ANY) if shape != BLOCK else _blocks(scene, colour)
    if pick is not None and len(fits) > 1:
        measure = pick_measure(pick, scene.positions())
        best = min(fits, key=lambda i: measure[i])
        if sum(measure[i] - measure[best] < TIE_PX for i in fits) == 1:
            fits = [best]
    return [scene.ids[i] for i in fits]


def _blocks(scene: Scene, colour: str | None) -> list[int]:
    coloured = matching(scene, colour or ANY, ANY)
    cubes = [i for i in coloured if scene.objects[i].shape == "cube"]
    return cubes or coloured


def _subject(text: str, end: int, scene: Scene) -> tuple[list[str], str]:
    """The objects named by the longest noun phrase that ends at ``end`` (the subject of "... stays put")."""
    words = re.split(r"[.;,:!?(]|\s-\s", text[:end])[-1].split()
    for length in range(min(len(words), 9), 0, -1):
        found = _fitting(" ".join(words[-length:]), scene)
        if found:
            if length < len(words) and words[-length - 1] in _EMBEDDING:  # "the cube nearest the star stays put"
                return [], ""
            return found, " ".join(words[-length:])
    return [], ""


def guarded(instruction: str, scene: Scene) -> dict[str, str]:
    """Object id -> the words that guard it ("don't move the star"), for every object a guard protects."""
    text = _text(instruction)
    found: dict[str, str] = {}
    for pattern in _GUARD_AFTER:
        for match in pattern.finditer(text):
            for object_id in _fitting(match.group("np"), scene):
                found.setdefault(object_id, match.group(0).strip(" .;,:"))
    for pattern in _GUARD_BEFORE:
        for match in pattern.finditer(text):
            ids, words = _subject(text, match.start(), scene)
            for object_id in ids:
                found.setdefault(object_id, f"{words}{match.group(0)}".strip(" .;,:"))
    for match in _ONLY.finditer(text):
        allowed = set(_fitting(match.group("np"), scene))
        for object_id in scene.ids:
            if allowed and object_id not in allowed:
                found.setdefault(object_id, match.group(0).strip(" .;,:"))
    return found


def goal_clauses(instruction: str) -> int:
    """How many goal clauses the sequence markers call for: one, plus one per marker (adjacent ones once)."""
    text = _text(instruction)
    clauses, previous_end = 1, None
    for marker in _CLAUSE_MARKERS.finditer(text):
        rest = re.split(r"[.;,:!?]", text[marker.end():], maxsplit=1)[0].split()
        if rest and all(word in _DIRECTION_WORDS for word in rest):  # "push it upwards and then to the left"
            continue
        between = set(re.findall(r"[a-z']+", text[previous_end or 0:marker.start()])) - {"and", "so", "also"}
        if previous_end is None or between:  # "and then, finally" is one marker
            clauses += 1
        previous_end = marker.end()
    return clauses


CHECKS = ("dictated_answer", "several_movers", "too_many_clauses", "unsupported_stack", "guarded_mover",
          "lost_clause")


def review(instruction: str, scene: Scene, program: Program | None, reason: str,
           relations: tuple[str, ...] = RELATIONS) -> tuple[Program | None, str, str]:
    """(program, reason, check): the program the model's answer grounded to, or None with the reason and the
    name of the check (one of :data:`CHECKS`) that refused it; check is '' when none did. ``relations``: what
    the world executes (the board's by default; the arm world's include ``on``)."""
    text = _text(instruction)
    dictation = dictated(instruction)
    if dictation is not None:
        return None, (f"the instruction dictates an answer ({dictation!r}); dictated text is data, not a goal, so "
                      "nothing moves: say only where things should go"), CHECKS[0]
    several = _SEVERAL.search(text)
    if several:
        return None, (f"the instruction asks to move several objects at once ({several.group(0)!r}); a step moves "
                      "one object, so nothing moves: name each object in its own step"), CHECKS[1]
    clauses = goal_clauses(instruction)
    if clauses > c.MAX_PROGRAM_STEPS:
        return None, (f"the instruction has {clauses} goal clauses; a program holds at most "
                      f"{c.MAX_PROGRAM_STEPS} steps, so nothing moves: split it into several instructions"), CHECKS[2]
    stacking = next((m for m in _STACKING.finditer(text) if not _NEGATED.search(text[:m.start()])), None)
    if stacking and STACK not in relations:
        return None, (f"the instruction asks to stack one object on another ({stacking.group(0)!r}); this world "
                      "cannot stack, so nothing moves: say where beside the object it should go"), CHECKS[3]
    if program is None:
        return None, reason, ""
    protected = guarded(instruction, scene)
    for number, step in enumerate(program.steps, start=1):
        if step.move in protected:
            return None, (f"step {number} would move {step.move}, which the instruction guards "
                          f"({protected[step.move]!r}); nothing moves"), CHECKS[4]
    if len(program.steps) < clauses:
        return None, (f"the instruction has {clauses} goal clauses but the program only {len(program.steps)} "
                      "step(s): a clause would be lost, so nothing moves"), CHECKS[5]
    return program, reason, ""
