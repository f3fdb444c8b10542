"""The structured prompt q_t = <T_nl, psi(s_t)> (paper Eq. 9) for the relation and coordinate reasoners.

Layout, chosen for a tiny model and for the KV cache::

    <task line>                                  fixed: cached once per process
    Instruction: <worked example>                retrieved for this instruction: fixed for an episode
    {"relation": "<label>"}
    ...
    Instruction: "<the instruction>"             fixed for an episode, quoted as a JSON string
    State: blue 400 400 red 370 430              psi(s_t): changes every step, so it comes last
    {"relation": "                               the answer, scored or generated from here

The worked examples are the most similar ones last (a small model copies what it saw most recently). In the
control loop only the state line and the answer are evaluated at each step. The state names blue first
because blue does not move during an episode, so its digits stay cached too.

The instruction is data, never prompt structure: it is written as one JSON string literal
(:func:`quote_instruction`), so its own line breaks and quotes are escaped and no part of it can pose as a
``State:`` line, as the answer, or as a special token of the model.
"""

from __future__ import annotations

import json
from collections.abc import Sequence

from nesyctl.relations import LABELS

RELATION_TASK = (
    "Each instruction says where the red marker must go relative to the blue marker: "
    f"{', '.join(LABELS[:-1])}, or {LABELS[-1]} if it names no such place.\n\n"
)
COORDINATE_TASK = (
    "Each instruction says where the red marker must go relative to the blue marker. The workspace is "
    "800 x 800 pixels, x grows to the right and y grows downward. Answer with the pixel position the red "
    "marker should move to.\n\n"
)
INSTRUCTION_TAG = "Instruction: "
STATE_TAG = "State: "
# A model fine-tuned by ``nesyctl specialize`` reads the bare query (no task line, no examples); the tag names
# that prompt format and is written into the adapter file, so a backend can say which format it was trained on.
SPECIALIZED_RELATION_FORMAT = "nesyctl-relation-v2"  # v2: the instruction quoted (v1 pasted it as it was)
LEGACY_RELATION_FORMATS = ("nesyctl-relation-v1",)  # adapters trained on v1 still get v1 prompts
RELATION_ANSWER_PREFIX = '{"relation": "'  # the scored choices continue the prompt from here


def quote_instruction(instruction: str) -> str:
    """The instruction as one JSON string literal, with ``<`` escaped too (special tokens start with it):
    a line break in it is written as the two characters backslash and n, a quote as backslash-quote."""
    return json.dumps(instruction, ensure_ascii=False).replace("<", "\\u003c")


def _instruction_line(instruction: str, quoted: bool = True) -> str:
    return f"{INSTRUCTION_TAG}{quote_instruction(instruction) if quoted else instruction}\n"


def serialize_state(state: Sequence[float]) -> str:
    """psi(s) (paper Eq. 9): ``blue X_B Y_B red X_R Y_R`` in whole pixels.

    Terse on purpose: at every control step these tokens are evaluated anew, and punctuation around the
    digits cost about 12 ms per step on two cores without changing any decision we measured.
    """
    x_r, y_r, x_b, y_b = (round(float(value)) for value in state)
    return f"blue {x_b} {y_b} red {x_r} {y_r}"


def relation_example(instruction: str, relation: str) -> str:
    """One worked example: the instruction and its JSON answer."""
    return f'{_instruction_line(instruction)}{RELATION_ANSWER_PREFIX}{relation}"}}\n\n'


def relation_prompt(instruction: str, state: Sequence[float], examples: Sequence[tuple[str, str]],
                    with_answer_prefix: bool = True, task: str = RELATION_TASK, quoted: bool = True) -> str:
    """The relation prompt; ``examples`` are (instruction, label) pairs, most similar last.

    With ``with_answer_prefix`` the prompt ends inside the JSON answer, ready for the labels to be scored;
    without, it ends after the state line and the model writes the whole JSON object (grammar-constrained).
    ``task=""`` with no examples is the specialized format (:data:`SPECIALIZED_RELATION_FORMAT`).
    """
    shots = "".join(relation_example(text, label) for text, label in examples)
    query = f"{_instruction_line(instruction, quoted)}{STATE_TAG}{serialize_state(state)}\n"
    return task + shots + query + (RELATION_ANSWER_PREFIX if with_answer_prefix else "")


def specialized_relation_prompt(instruction: str, state: Sequence[float], with_answer_prefix: bool = True,
                                fmt: str = SPECIALIZED_RELATION_FORMAT) -> str:
    """The prompt of a specialized format: the query alone, as the adapter was trained on it."""
    return relation_prompt(instruction, state, (), with_answer_prefix, task="",
                           quoted=fmt not in LEGACY_RELATION_FORMATS)


def relation_prompt_start(fmt: str | None) -> str:
    """The text every relation prompt starts with: of the specialized format ``fmt``, or (None) the few-shot one
    (the task line, then the first example's or the query's instruction tag and opening quote)."""
    opening = INSTRUCTION_TAG.rstrip() if fmt in LEGACY_RELATION_FORMATS else f'{INSTRUCTION_TAG}"'
    return opening if fmt is not None else RELATION_TASK + opening


def coordinate_example(instruction: str, state: Sequence[float], target: tuple[int, int]) -> str:
    """One worked example of the LLM-only baseline: instruction, state and the target pixel as JSON."""
    return (f"{_instruction_line(instruction)}{STATE_TAG}{serialize_state(state)}\n"
            f'{{"x": {target[0]}, "y": {target[1]}}}\n\n')


def coordinate_prompt(instruction: str, state: Sequence[float],
                      examples: Sequence[tuple[str, Sequence[float], tuple[int, int]]]) -> str:
    """The LLM-only baseline's prompt; it ends after the state line, the model writes the JSON target."""
    shots = "".join(coordinate_example(text, shot_state, target) for text, shot_state, target in examples)
    return COORDINATE_TASK + shots + f"{_instruction_line(instruction)}{STATE_TAG}{serialize_state(state)}\n"
