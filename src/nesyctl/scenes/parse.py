"""What the language model writes for a scene instruction: a program over *descriptions* of objects.

The model reads only the instruction and writes, word by word, a small program in which objects are named by
what the words say (colour, shape, which one) rather than by id; :mod:`nesyctl.scenes.grounding` then runs it
over the scene, as CLEVR's programs filter, pick a unique object and relate (filter -> unique -> relate).
"the yellow moon a bit to the left, then put the star under it" becomes::

    move yellow moon - shift_left then move any star - below yellow moon - end

A description is ``COLOUR SHAPE PICK``: COLOUR in red / blue / green / yellow, SHAPE in moon / cube / star /
pentagon ("block", "box", "square" name a cube; "crescent" a moon; "five-sided" a pentagon), ``any`` where
the words name none ("the blue one", "the object") and ``other`` where they name one the board cannot have
("the pink cylinder"). PICK is ``-`` (the description alone must fit one object), an extreme ``top``,
``bottom``, ``left``, ``right``, ``center`` (the one nearest the board's centre), or ``nearest`` / ``farthest``
followed by a second ``COLOUR SHAPE`` ("the cube nearest the star": ``any cube nearest any star``).
An instruction that states no goal is ``none``.

:data:`GRAMMAR` lists, slot by slot, what may come next; a backend that scores choices fills the slots one
at a time (:mod:`nesyctl.scenes.reasoner`), so the text is valid by construction.
"""

from __future__ import annotations

from dataclasses import dataclass

from nesyctl.scenes.program import IN_REGION, OBJECT_RELATIONS, REGIONS, RELATIONS, target_kind
from nesyctl.scenes.scene import COLORS, SHAPES

ANY, OTHER, NO_PICK = "any", "other", "-"
PARSE_COLORS = (*COLORS, ANY, OTHER)
PARSE_SHAPES = (*SHAPES, ANY, OTHER)
EXTREMES = ("top", "bottom", "left", "right", "center")
RELATIVE_PICKS = ("nearest", "farthest")
PICKS = (NO_PICK, *EXTREMES, *RELATIVE_PICKS)
NONE_WORD, MOVE, THEN, END = "none", "move", "then", "end"


@dataclass(frozen=True)
class Description:
    """Which object the words mean: ``any cube nearest any star``."""

    color: str = ANY
    shape: str = ANY
    pick: str = NO_PICK
    relative_to: Description | None = None  # for nearest / farthest

    def words(self) -> list[str]:
        words = [self.color, self.shape, self.pick]
        if self.relative_to is not None:
            words += [self.relative_to.color, self.relative_to.shape]
        return words

    def text(self) -> str:
        return " ".join(self.words())


@dataclass(frozen=True)
class ParsedStep:
    move: Description
    relation: str
    target: Description | str | None  # a description, a region name, or None for shifts


@dataclass(frozen=True)
class ParsedProgram:
    steps: tuple[ParsedStep, ...]  # empty: "none", the instruction states no goal

    @property
    def is_none(self) -> bool:
        return not self.steps

    def text(self) -> str:
        if self.is_none:
            return NONE_WORD
        parts = []
        for index, step in enumerate(self.steps):
            parts.append(MOVE if index == 0 else f"{THEN} {MOVE}")
            parts += step.move.words() + [step.relation]
            if isinstance(step.target, Description):
                parts += step.target.words()
            elif isinstance(step.target, str):
                parts.append(step.target)
        return " ".join([*parts, END])


NONE_PROGRAM = ParsedProgram(())


class ParseSyntaxError(ValueError):
    """Text that is not a program of this grammar."""


def slots(words: list[str], max_steps: int) -> tuple[str, ...]:
    """The words that may follow ``words`` (a valid prefix); () when the program is complete."""
    state = _walk(words, max_steps)
    return state


def _walk(words: list[str], max_steps: int) -> tuple[str, ...]:
    position, steps = 0, 0
    if not words:
        return (MOVE, NONE_WORD)
    if words[0] == NONE_WORD:
        if len(words) > 1:
            raise ParseSyntaxError("nothing may follow 'none'")
        return ()
    while True:
        if words[position] not in (MOVE, THEN):
            raise ParseSyntaxError(f"expected {MOVE!r} or {THEN!r} at word {position + 1}")
        if words[position] == THEN:
            position += 1
            if position == len(words):
                return (MOVE,)
            if words[position] != MOVE:
                raise ParseSyntaxError(f"expected {MOVE!r} after {THEN!r}")
        position += 1
        steps += 1
        position, expected = _description(words, position)
        if expected:
            return expected
        if position == len(words):
            return RELATIONS
        relation = words[position]
        if relation not in RELATIONS:
            raise ParseSyntaxError(f"unknown relation {relation!r}")
        position += 1
        kind = target_kind(relation)
        if kind == "object":
            position, expected = _description(words, position)
            if expected:
                return expected
        elif kind == "region":
            if position == len(words):
                return tuple(REGIONS)
            if words[position] not in REGIONS:
                raise ParseSyntaxError(f"unknown region {words[position]!r}")
            position += 1
        if position == len(words):
            return (THEN, END) if steps < max_steps else (END,)
        if words[position] == END:
            if position + 1 != len(words):
                raise ParseSyntaxError("nothing may follow 'end'")
            return ()


def _description(words: list[str], position: int) -> tuple[int, tuple[str, ...]]:
    """Consume a description from ``position``; (new position, ()) or (position, what may come next)."""
    for options in (PARSE_COLORS, PARSE_SHAPES, PICKS):
        if position == len(words):
            return position, options
        if words[position] not in options:
            raise ParseSyntaxError(f"{words[position]!r} is not one of {', '.join(options)}")
        position += 1
    if words[position - 1] in RELATIVE_PICKS:
        for options in (PARSE_COLORS, PARSE_SHAPES):
            if position == len(words):
                return position, options
            if words[position] not in options:
                raise ParseSyntaxError(f"{words[position]!r} is not one of {', '.join(options)}")
            position += 1
    return position, ()


def parse_text(text: str, max_steps: int) -> ParsedProgram:
    """The ParsedProgram of complete program text; ParseSyntaxError otherwise."""
    words = text.split()
    if slots(words, max_steps) != () or not words:
        raise ParseSyntaxError(f"incomplete program {text!r}")
    if words == [NONE_WORD]:
        return NONE_PROGRAM
    steps, position = [], 0
    while words[position] != END:
        position += 2 if words[position] == THEN else 1  # "then move" / "move"
        move, position = _read_description(words, position)
        relation = words[position]
        position += 1
        target: Description | str | None = None
        if relation in OBJECT_RELATIONS:
            target, position = _read_description(words, position)
        elif relation == IN_REGION:
            target, position = words[position], position + 1
        steps.append(ParsedStep(move, relation, target))
    return ParsedProgram(tuple(steps))


def _read_description(words: list[str], position: int) -> tuple[Description, int]:
    color, shape, pick = words[position:position + 3]
    position += 3
    relative = None
    if pick in RELATIVE_PICKS:
        relative = Description(words[position], words[position + 1])
        position += 2
    return Description(color, shape, pick, relative), position
