"""The symbolic output space Z (paper Eq. 10) as JSON: schemas, GBNF grammars and strict validators.

The language model may only answer ``{"relation": LABEL}`` with LABEL one of the four relations or ``none``
(for the LLM-only baseline: ``{"x": INT, "y": INT}`` inside the workspace). Three views of the same space
live here so they cannot drift apart: a JSON schema (for servers that take one), a GBNF grammar (for
llama.cpp, which constrains decoding token by token) and a validator that every reply passes through,
constrained or not.
"""

from __future__ import annotations

import json
import math

from nesyctl.relations import LABELS, WORKSPACE_SIZE

RELATION_KEY = "relation"
COORDINATE_KEYS = ("x", "y")
COORDINATE_MAX = int(WORKSPACE_SIZE)  # targets are integer pixels in [0, C]

RELATION_SCHEMA: dict = {
    "type": "object",
    "properties": {RELATION_KEY: {"type": "string", "enum": list(LABELS)}},
    "required": [RELATION_KEY],
    "additionalProperties": False,
}

COORDINATE_SCHEMA: dict = {
    "type": "object",
    "properties": {key: {"type": "integer", "minimum": 0, "maximum": COORDINATE_MAX}
                   for key in COORDINATE_KEYS},
    "required": list(COORDINATE_KEYS),
    "additionalProperties": False,
}


def relation_json(label: str) -> str:
    """The canonical JSON text of one decision, e.g. ``{"relation": "above"}``."""
    return json.dumps({RELATION_KEY: label})


def relation_grammar() -> str:
    """GBNF for exactly ``{"relation": "<label>"}``: the answer cannot leave Z."""
    alternatives = " | ".join(f'"\\"{label}\\""' for label in LABELS)
    return f'root ::= "{{\\"{RELATION_KEY}\\": " label "}}"\nlabel ::= {alternatives}\n'


def coordinate_grammar() -> str:
    """GBNF for ``{"x": N, "y": N}`` with N an integer of at most three digits without leading zeros.

    A grammar cannot express 0..800 compactly, so it bounds the digits and the validator checks the range.
    """
    return (
        'root ::= "{\\"x\\": " int ", \\"y\\": " int "}"\n'
        'int ::= "0" | [1-9] | [1-9] [0-9] | [1-8] [0-9] [0-9]\n'
    )


def _strict_object(text: str) -> dict | None:
    """The JSON object in ``text``, or None if the text is anything but one well-formed object."""
    try:
        value = json.loads(text.strip(), parse_constant=lambda constant: None)
    except (json.JSONDecodeError, ValueError):
        return None
    return value if isinstance(value, dict) else None


def parse_relation(text: str) -> str | None:
    """The label of a reply that is exactly ``{"relation": LABEL}`` with LABEL in Z; None otherwise."""
    value = _strict_object(text)
    if value is None or set(value) != {RELATION_KEY}:
        return None
    label = value[RELATION_KEY]
    return label if isinstance(label, str) and label in LABELS else None


def parse_coordinates(text: str) -> tuple[float, float] | None:
    """The (x, y) of a reply that is exactly ``{"x": int, "y": int}`` inside the workspace; None otherwise."""
    value = _strict_object(text)
    if value is None or set(value) != set(COORDINATE_KEYS):
        return None
    numbers = [value[key] for key in COORDINATE_KEYS]
    for number in numbers:
        if isinstance(number, bool) or not isinstance(number, (int, float)) or not math.isfinite(number):
            return None
        if number != int(number) or not 0 <= number <= COORDINATE_MAX:
            return None
    return float(numbers[0]), float(numbers[1])
