"""The paper's three methods on scenes: DL-only (oracle program), LLM+DL (the model's program), LLM-only.

A scene policy is dropped into a Gymnasium loop as the paper task's policies are::

    obs, info = env.reset(seed=0, options={"family": "sequence"})
    policy.reset(info)
    while True:
        obs, reward, terminated, truncated, info = env.step(policy.act(obs))
        if terminated or truncated:
            break

DL-only and LLM+DL run their program with a :class:`~nesyctl.scenes.executor.ProgramExecutor` and move the
active step's object with the scene controller; LLM+DL asks the language model once per episode, from the
instruction and the start scene (the objects an instruction names are the ones on the board when it was
given). A ``none`` program holds still. LLM-only writes each step's target coordinates and jumps there.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from nesyctl.errors import ConfigError
from nesyctl.policies.base import PolicyStats
from nesyctl.scenes import constants as c
from nesyctl.scenes.controller import SceneController
from nesyctl.scenes.executor import ProgramExecutor
from nesyctl.scenes.program import Program, parse_program
from nesyctl.scenes.scene import Scene, SceneObject

METHODS = ("dl", "llm", "llm+dl")


def scene_from(info: dict[str, Any], positions: np.ndarray) -> Scene:
    """The scene of an env's info (ids, colours, shapes) at ``positions``."""
    objects = [SceneObject(**item, x=float(x), y=float(y))
               for item, (x, y) in zip(info["objects"], positions[: len(info["objects"])], strict=True)]
    return Scene(objects=tuple(objects))


class ScenePolicy:
    """Maps a scene observation to {"object": index, "delta": (dx, dy)}."""

    name = "policy"
    bounded = True
    model_spec = "-"

    def __init__(self) -> None:
        self.stats = PolicyStats()
        self.instruction = ""
        self.info: dict[str, Any] = {}
        self.started = False

    def reset(self, info: dict[str, Any]) -> None:
        self.stats = PolicyStats()
        self.instruction, self.info, self.started = str(info.get("instruction", "")), info, True

    def act(self, observation: dict[str, np.ndarray]) -> dict[str, Any]:
        raise NotImplementedError

    def require_reset(self) -> None:
        if not self.started:
            raise ConfigError(f"call {type(self).__name__}.reset(info) with the env's reset info before act()")


class ProgramPolicy(ScenePolicy):
    """Executes a program with the scene controller; :meth:`choose_program` says where it comes from. The
    program is chosen at the first step, from the start positions (shift anchors are read there too)."""

    def __init__(self, controller: SceneController) -> None:
        super().__init__()
        self.controller = controller
        self.program: Program | None = None
        self.executor: ProgramExecutor | None = None
        self.chosen = False
        self.action_scale = controller.config.delta_max

    def reset(self, info: dict[str, Any]) -> None:
        super().reset(info)
        self.action_scale = float(info.get("action_scale", self.controller.config.delta_max))
        self.program, self.executor, self.chosen = None, None, False

    def choose_program(self, positions: np.ndarray) -> Program | None:
        raise NotImplementedError

    def act(self, observation: dict[str, np.ndarray]) -> dict[str, Any]:
        self.require_reset()
        positions = np.asarray(observation["positions"], dtype=np.float64)[: len(self.info["objects"])]
        if not self.chosen:
            self.chosen, self.program = True, self.choose_program(positions)
            if self.program is not None:
                self.executor = ProgramExecutor(self.program, tuple(o["id"] for o in self.info["objects"]))
                self.executor.reset(positions)
        executor = self.executor
        if executor is not None:
            executor.update(positions)
        if executor is None or executor.done:
            self.stats.relations.append("none" if executor is None else "done")
            return {"object": 0, "delta": np.zeros(2)}
        step = executor.step
        self.stats.relations.append(step.relation)
        mover = executor.movers[executor.active]
        delta = self.controller.predict(positions[mover], executor.anchor(positions), step.relation)
        return {"object": mover, "delta": delta / self.action_scale}


class SceneDLPolicy(ProgramPolicy):
    """DL-only: the oracle program from the env's info."""

    name = "dl"

    def choose_program(self, positions: np.ndarray) -> Program | None:
        return parse_program(self.info["program"])


class SceneLLMDLPolicy(ProgramPolicy):
    """LLM+DL: the language model writes the program (once, at the first step), the controller executes it."""

    name = "llm+dl"

    def __init__(self, controller: SceneController, reasoner: Any, model_spec: str) -> None:
        super().__init__(controller)
        self.reasoner, self.model_spec = reasoner, model_spec
        self.decision = None

    def choose_program(self, positions: np.ndarray) -> Program | None:
        self.decision = self.reasoner.decide(self.instruction, scene_from(self.info, positions))
        self.stats.count_decision(self.decision.attempts, self.decision.valid, self.decision.latency_ms)
        return self.decision.program


class SceneLLMOnlyPolicy(ScenePolicy):
    """LLM-only: the model writes each step's mover and target point; the object jumps there (unbounded env)."""

    name = "llm"
    bounded = False

    def __init__(self, reasoner: Any, model_spec: str) -> None:
        super().__init__()
        self.reasoner, self.model_spec = reasoner, model_spec
        self.moves: list[tuple[int, np.ndarray]] = []
        self.action_scale = c.WORKSPACE_SIZE

    def reset(self, info: dict[str, Any]) -> None:
        super().reset(info)
        self.action_scale = float(info["action_scale"])
        if self.action_scale < c.WORKSPACE_SIZE:
            raise ConfigError("scene LLM-only jumps to the coordinates the model writes; make the env with "
                              "bounded=False (nesyctl.scenes.env.make_scene_env(bounded=False))")
        self.moves = []

    def act(self, observation: dict[str, np.ndarray]) -> dict[str, Any]:
        self.require_reset()
        positions = np.asarray(observation["positions"], dtype=np.float64)[: len(self.info["objects"])]
        if not self.moves:  # ask again once the written moves are used up (re-planning, as the paper's loop)
            decision = self.reasoner.predict(self.instruction, scene_from(self.info, positions))
            self.stats.count_decision(decision.attempts, decision.valid, decision.latency_ms)
            self.moves = list(decision.moves) if decision.valid else []
            if not self.moves:
                self.stats.relations.append("none")
                return {"object": 0, "delta": np.zeros(2)}
        index, target = self.moves.pop(0)
        self.stats.relations.append("coordinates")
        return {"object": index, "delta": np.clip((target - positions[index]) / self.action_scale, -1.0, 1.0)}


def make_scene_policy(method: str, model: str | None = None, checkpoint: str | None = None,
                      delta_max: float | None = None, model_options: dict | None = None) -> ScenePolicy:
    """A scene policy by method name (``dl``, ``llm``, ``llm+dl``); ``model`` a backend spec (default: the
    embedded default, with its program adapter for LLM+DL)."""
    if method not in METHODS:
        raise ConfigError(f"unknown scene method {method!r}; choose one of {', '.join(METHODS)}")
    from nesyctl.llm import DEFAULT_MODEL, get_task_backend

    spec = model or DEFAULT_MODEL
    if method == "llm":
        from nesyctl.scenes.coordinates import SceneCoordinateReasoner

        return SceneLLMOnlyPolicy(SceneCoordinateReasoner(get_task_backend(spec, "program", **(model_options or {}))),
                                  spec)
    from nesyctl.scenes.controller import load_scene_controller

    controller = load_scene_controller(checkpoint, expect_delta_max=delta_max)
    if method == "dl":
        return SceneDLPolicy(controller)
    from nesyctl.scenes.reasoner import ProgramReasoner

    backend = get_task_backend(spec, "program", **(model_options or {}))
    return SceneLLMDLPolicy(controller, ProgramReasoner(backend), spec)
