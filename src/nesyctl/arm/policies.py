"""The paper's three methods on the arm: DL-only (oracle program), LLM+DL (the model's program), LLM-only.

An arm policy drops into a Gymnasium loop as the scene world's do (``policy.reset(info)``, then
``env.step(policy.act(obs))``) and returns Fetch actions. DL-only and LLM+DL run their program with the arm's
executor over what they observe, compute each step's place point with the scene world's geometry
(:mod:`nesyctl.arm.place`) and move with the learned controller. LLM+DL asks the scene world's program
reasoner once per episode, on the board the table maps onto (:func:`board_scene`), with the arm's program
type, so it may stack; a ``none`` program holds still. LLM-only asks the scene world's coordinate reasoner for
each mover's target pixel and carries it there with the scripted pick-and-place rule (no learned part).

A policy judges a step done as the env does, from what it sees: the predicate holds and the mover is out of
the hand (the fingers opened past an object's width, or the grip site more than ``HAND_RADIUS_M`` away).
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from nesyctl.arm import constants as c
from nesyctl.arm.expert import HELD_OPENING_M, expert_action
from nesyctl.arm.place import step_place
from nesyctl.arm.predicates import ArmExecutor
from nesyctl.arm.program import ArmProgram, parse_arm_program
from nesyctl.arm.table import from_board, to_board
from nesyctl.errors import BackendTimeoutError, ConfigError
from nesyctl.policies.base import PolicyStats
from nesyctl.scenes import constants as scene_constants
from nesyctl.scenes.policies import check_retries, decide_program, require_instruction
from nesyctl.scenes.scene import Scene, SceneObject

METHODS = ("dl", "llm", "llm+dl")
HOLD_STILL = np.zeros(4)
REPLACE_AFTER_PX = 20.0  # recompute a place point when its anchor moved this far (1 cm)


def board_scene(info: dict[str, Any], positions_m: np.ndarray) -> Scene:
    """The scene world's Scene of the objects at table positions (n, 3) m: the fixed table-to-board map."""
    pixels = np.clip(to_board(positions_m[: len(info["objects"])]), 0.0, scene_constants.WORKSPACE_SIZE)
    return Scene(objects=tuple(SceneObject(**item, x=float(x), y=float(y))
                               for item, (x, y) in zip(info["objects"], pixels, strict=True)))


def _out_of_hand(gripper: np.ndarray, mover_m: np.ndarray) -> bool:
    return bool(gripper[3] > HELD_OPENING_M or np.linalg.norm(gripper[:3] - mover_m) > c.HAND_RADIUS_M)


class ArmPolicy:
    """Maps an arm observation to a Fetch action (4,)."""

    name = "policy"
    model_spec = "-"
    bounded = True

    def __init__(self) -> None:
        self.stats = PolicyStats()
        self.info: dict[str, Any] = {}
        self.instruction = ""
        self.started = False
        self.program: ArmProgram | None = None
        self.decision = None

    def reset(self, info: dict[str, Any]) -> None:
        self.stats, self.info, self.started = PolicyStats(), info, True
        self.instruction = str(info.get("instruction", ""))
        self.program, self.decision = None, None

    def act(self, observation: dict[str, np.ndarray]) -> np.ndarray:
        raise NotImplementedError

    def reading_failure(self, asked: ArmProgram) -> str | None:
        """Why an episode failed, where the failure began in reading the instruction (``no_program``: nothing
        to carry out; ``wrong_program``: not ``asked``); None for a policy that reads nothing."""
        return None

    def _positions(self, observation: dict[str, np.ndarray]) -> np.ndarray:
        if not self.started:
            raise ConfigError(f"call {type(self).__name__}.reset(info) with the env's reset info before act()")
        return np.asarray(observation["positions"], dtype=np.float64)[: len(self.info["objects"])]


class ArmProgramPolicy(ArmPolicy):
    """Executes a program with the learned controller (``controller=None``: with the scripted expert)."""

    def __init__(self, controller: Any) -> None:
        super().__init__()
        self.controller = controller
        self.executor: ArmExecutor | None = None
        self.chosen = False
        self._place: tuple[int, np.ndarray, np.ndarray] | None = None  # (step, anchor px, place m)

    def reset(self, info: dict[str, Any]) -> None:
        super().reset(info)
        self.executor, self.chosen, self._place = None, False, None

    def choose_program(self, positions_m: np.ndarray) -> ArmProgram | None:
        raise NotImplementedError

    def act(self, observation: dict[str, np.ndarray]) -> np.ndarray:
        positions_m = self._positions(observation)
        gripper = np.asarray(observation["gripper"], dtype=np.float64)
        board = positions_m * c.PX_PER_M
        if not self.chosen:
            self.chosen, self.program = True, self.choose_program(positions_m)
            if self.program is not None:
                self.executor = ArmExecutor(self.program, tuple(o["id"] for o in self.info["objects"]))
                self.executor.reset(board, [True] * len(board))
        executor = self.executor
        if executor is not None and not executor.done:
            mover = executor.movers[executor.active]
            executor.update(board, [_out_of_hand(gripper, p) if k == mover else True
                                    for k, p in enumerate(positions_m)])
        if executor is None or executor.done:
            self.stats.relations.append("none" if executor is None else "done")
            return HOLD_STILL.copy()
        step, mover = executor.step, executor.movers[executor.active]
        self.stats.relations.append(step.relation)
        place = self._place_point(board)
        if place is None:  # no room in the goal region: hold still rather than put it anywhere
            return HOLD_STILL.copy()
        if self.controller is None:
            return expert_action(gripper, positions_m[mover], place)[0]
        return self.controller.predict(gripper, positions_m[mover], place)

    def _place_point(self, board: np.ndarray) -> np.ndarray | None:
        executor = self.executor
        index, step = executor.active, executor.step
        anchor = executor.anchor(board)
        cached = self._place
        if cached is not None and cached[0] == index and np.linalg.norm(cached[1][:2] - anchor[:2]) < REPLACE_AFTER_PX:
            return cached[2]
        target = executor.targets[index]
        shape = self.info["objects"][target]["shape"] if target is not None else None
        self._place = (index, anchor.copy(), step_place(step.relation, board, executor.movers[index], target,
                                                        anchor, shape))
        return self._place[2]


class ArmDLPolicy(ArmProgramPolicy):
    """DL-only: the oracle program from the env's info."""

    name = "dl"

    def choose_program(self, positions_m: np.ndarray) -> ArmProgram | None:
        return parse_arm_program(self.info["program"])


class ArmLLMDLPolicy(ArmProgramPolicy):
    """LLM+DL: the scene world's program reasoner writes the program from the instruction, once."""

    name = "llm+dl"

    def __init__(self, controller: Any, reasoner: Any, model_spec: str, retries: int = 0) -> None:
        super().__init__(controller)
        self.reasoner, self.model_spec, self.retries = reasoner, model_spec, check_retries(retries)

    def reset(self, info: dict[str, Any]) -> None:
        require_instruction(info, self.name, parse_arm_program)
        super().reset(info)

    def reading_failure(self, asked: ArmProgram) -> str | None:
        if self.decision is None:  # never asked (the episode ended first)
            return None
        if self.program is None:
            return "no_program"
        return None if self.program.compact() == asked.compact() else "wrong_program"

    def choose_program(self, positions_m: np.ndarray) -> ArmProgram | None:
        self.decision = decide_program(self.reasoner, self.instruction, board_scene(self.info, positions_m),
                                       self.retries, self.stats)
        program = self.decision.program
        return None if program is None else parse_arm_program(program)


class ArmLLMOnlyPolicy(ArmPolicy):
    """LLM-only: the model writes each mover's target pixel; the scripted rule carries it there."""

    name = "llm"

    def __init__(self, reasoner: Any, model_spec: str, retries: int = 0) -> None:
        super().__init__()
        self.reasoner, self.model_spec, self.retries = reasoner, model_spec, check_retries(retries)
        self.moves: list[tuple[int, np.ndarray]] = []
        self.asked = False
        self.planned = 0  # moves the model wrote

    def reset(self, info: dict[str, Any]) -> None:
        require_instruction(info, self.name, parse_arm_program)
        super().reset(info)
        self.moves, self.asked, self.planned = [], False, 0

    def act(self, observation: dict[str, np.ndarray]) -> np.ndarray:
        positions_m = self._positions(observation)
        gripper = np.asarray(observation["gripper"], dtype=np.float64)
        while self.moves:
            index, target = self.moves[0]
            arrived = np.linalg.norm(positions_m[index, :2] - target[:2]) < 0.004 and abs(
                positions_m[index, 2] - target[2]) < 0.004
            if not (arrived and _out_of_hand(gripper, positions_m[index])):
                break
            self.moves.pop(0)
        if not self.moves and not self.asked:  # ask once; what it wrote is then carried out
            self.asked = True
            self.moves = self._ask(board_scene(self.info, positions_m))
            self.planned = len(self.moves)
        if not self.moves:
            self.stats.relations.append("none")
            return HOLD_STILL.copy()
        index, target = self.moves[0]
        self.stats.relations.append("coordinates")
        return expert_action(gripper, positions_m[index], target)[0]

    def reading_failure(self, asked: ArmProgram) -> str | None:
        return "no_program" if self.asked and not self.planned else None

    def _ask(self, scene: Scene) -> list[tuple[int, np.ndarray]]:
        for _ in range(1 + self.retries):
            started = time.perf_counter()
            try:
                decision = self.reasoner.predict(self.instruction, scene)
            except BackendTimeoutError:
                self.stats.count_decision(1, False, (time.perf_counter() - started) * 1000.0)
                continue
            self.stats.count_decision(decision.attempts, decision.valid, decision.latency_ms)
            if decision.valid:
                return [(index, np.append(from_board(pixel), c.OBJECT_HEIGHT_M / 2)) for index, pixel in decision.moves]
        return []


def make_arm_policy(method: str, model: str | None = None, checkpoint: str | None = None,
                    model_options: dict | None = None, retries: int = 0) -> ArmPolicy:
    """An arm policy by method name (``dl``, ``llm``, ``llm+dl``); ``model`` a backend spec (default: the
    embedded default, with its program adapter)."""
    if method not in METHODS:
        raise ConfigError(f"unknown arm method {method!r}; choose one of {', '.join(METHODS)}")
    check_retries(retries)
    if method == "dl":
        from nesyctl.arm.controller import load_arm_controller

        return ArmDLPolicy(load_arm_controller(checkpoint))
    from nesyctl.llm import DEFAULT_MODEL, get_task_backend

    spec = model or DEFAULT_MODEL
    backend = get_task_backend(spec, "program", **(model_options or {}))
    if method == "llm":
        from nesyctl.scenes.coordinates import SceneCoordinateReasoner

        return ArmLLMOnlyPolicy(SceneCoordinateReasoner(backend), spec, retries=retries)
    from nesyctl.arm.controller import load_arm_controller
    from nesyctl.scenes.reasoner import ProgramReasoner

    return ArmLLMDLPolicy(load_arm_controller(checkpoint), ProgramReasoner(backend, program_type=ArmProgram), spec,
                          retries=retries)
