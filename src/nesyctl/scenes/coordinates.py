"""LLM-only on scenes: the language model writes, for each step, which object moves and to which pixel.

The paper's LLM-only baseline predicts the target coordinates itself (Sec. 4.1.3); on a scene it must also
say which object. The prompt shows the scene (ids and whole-pixel positions) and worked examples whose
targets are correct (each step's nominal end, :func:`nesyctl.scenes.families.nominal_run`)::

    Scene: red_star 100 76, blue_moon 515 374
    Instruction: "put the star next to the moon"
    Moves: red_star 409 298 end

Generation is constrained by a GBNF grammar over the scene's own ids (or a JSON schema with the ids as an
enum), greedy; the reply is validated (ids of the scene, pixels in [0, 800]) and retried once.
"""

from __future__ import annotations

import json
import re
import time
from dataclasses import dataclass

import numpy as np

from nesyctl.caching import computed_once
from nesyctl.llm import Backend, Request
from nesyctl.scenes import constants as c
from nesyctl.scenes.families import nominal_run, sample_task
from nesyctl.scenes.language.bank import load_scene_normalizer
from nesyctl.scenes.language.generator import verbalize
from nesyctl.scenes.scene import Scene
from nesyctl.symbolic.prompt import INSTRUCTION_TAG, quote_instruction

TASK = ("Each instruction asks to move objects on an 800 x 800 pixel board (x grows to the right, y downward). "
        "Write, for each object to move, its id and the pixel it should move to; 'none' if nothing should move."
        "\n\n")
EXAMPLE_FAMILIES = ("next_to", "pair", "region", "shift", "sequence")
EXAMPLE_SEED = 7
MAX_TOKENS = 72
MAX_ATTEMPTS = 2
_MOVE = re.compile(r"([a-z]+_[a-z]+) (\d{1,3}) (\d{1,3})")


@dataclass(frozen=True)
class MovesDecision:
    moves: tuple[tuple[int, np.ndarray], ...]  # (object index, target pixel) per step, in order
    valid: bool
    latency_ms: float
    attempts: int
    raw: str


def serialize_scene(scene: Scene) -> str:
    return "Scene: " + ", ".join(f"{item.id} {round(item.x)} {round(item.y)}" for item in scene.objects)


def _query(scene: Scene, instruction: str) -> str:
    return f"{serialize_scene(scene)}\n{INSTRUCTION_TAG}{quote_instruction(instruction)}\nMoves:"


@computed_once(maxsize=1)
def worked_examples() -> str:
    rng = np.random.default_rng(EXAMPLE_SEED)
    shots = []
    for family in EXAMPLE_FAMILIES:
        task = sample_task(family, rng, 100.0, n_objects=4)
        text, _ = verbalize(task.scene, task.program, style="canonical")
        ends = nominal_run(task.scene, task.program, 100.0).end_positions
        moves = "; ".join(f"{step.move} {round(ends[task.scene.index(step.move)][0])} "
                          f"{round(ends[task.scene.index(step.move)][1])}" for step in task.program.steps)
        shots.append(f"{_query(task.scene, load_scene_normalizer()(text))} {moves} end\n\n")
    return "".join(shots)


def moves_grammar(scene: Scene) -> str:
    ids = " | ".join(f'"{object_id}"' for object_id in scene.ids)
    return "\n".join([
        f'root ::= " " ("none" | move ("; " move){{0,{c.MAX_PROGRAM_STEPS - 1}}} " end")',
        'move ::= id " " num " " num',
        f"id ::= {ids}",
        'num ::= [0-9] | [1-9] [0-9] | [1-7] [0-9] [0-9] | "800"',
    ]) + "\n"


def moves_schema(scene: Scene) -> dict:
    move = {"type": "object", "properties": {"move": {"enum": list(scene.ids)}, "x": {"type": "integer"},
                                             "y": {"type": "integer"}}, "required": ["move", "x", "y"]}
    return {"type": "object", "properties": {"moves": {"type": "array", "items": move,
                                                       "maxItems": c.MAX_PROGRAM_STEPS}}, "required": ["moves"]}


def parse_moves(text: str, scene: Scene) -> tuple[tuple[int, np.ndarray], ...] | None:
    """The moves of a reply (grammar text or JSON), or None when it is not valid for this scene."""
    text = text.strip()
    if text.startswith("{"):
        try:
            rows = [(row["move"], row["x"], row["y"]) for row in json.loads(text)["moves"]]
        except (ValueError, KeyError, TypeError):
            return None
    elif text.split()[:1] == ["none"]:
        return ()
    else:
        rows = _MOVE.findall(text.split(" end")[0])
        if not rows:
            return None
    moves = []
    for object_id, x, y in rows:
        try:
            x, y = int(x), int(y)
        except (TypeError, ValueError):
            return None
        if object_id not in scene.ids or not (0 <= x <= c.WORKSPACE_SIZE and 0 <= y <= c.WORKSPACE_SIZE):
            return None
        moves.append((scene.index(object_id), np.array([x, y], dtype=np.float64)))
    return tuple(moves)


class SceneCoordinateReasoner:
    """LLM-only's model call: (instruction, scene) -> the moves it writes."""

    def __init__(self, backend: Backend, seed: int = 0) -> None:
        self.backend, self.seed = backend, seed

    def predict(self, instruction: str, scene: Scene) -> MovesDecision:
        start = time.perf_counter()
        prompt = TASK + worked_examples() + _query(scene, load_scene_normalizer()(instruction))
        constraint = ({"grammar": moves_grammar(scene)} if self.backend.supports_grammar
                      else {"json_schema": moves_schema(scene)})
        raw = ""
        for attempt in range(1, MAX_ATTEMPTS + 1):
            raw = self.backend.execute(Request(prompt=prompt, max_tokens=MAX_TOKENS, temperature=0.0,
                                               seed=self.seed, stop=("\n",), **constraint)).text
            moves = parse_moves(raw, scene)
            if moves is not None:
                return MovesDecision(moves, True, (time.perf_counter() - start) * 1e3, attempt, raw.strip())
        return MovesDecision((), False, (time.perf_counter() - start) * 1e3, MAX_ATTEMPTS, raw.strip())
