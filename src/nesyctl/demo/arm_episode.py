"""One page's episode in the arm world (``world="arm"``), played as the scene world's is.

1. the table is ``env.reset(seed=seed)``'s (a task of a family drawn by the seed), the one the page showed;
2. the selected model reads the instruction on that table (the scene world's ``ProgramReasoner`` with the arm's
   program type, on the board the table maps onto: :func:`nesyctl.arm.policies.board_scene`, as arm LLM+DL
   reads it): a ``null`` program ends the episode there with its reason, nothing moves;
3. the env is reset to the same table with the model's program as its goal. LLM+DL (and DL-only, whose oracle is
   that program: a typed instruction has no other) executes it with the arm controller; LLM-only asks the model
   for each mover's target once and the scripted pick-and-place rule carries it there. The episode ends when the
   program completes, an object fails (displaced, fallen, dropped) or the env truncates (100 steps per program
   step). A program that already holds on this table ends the episode there, with a status line that says so.

Every step sends the frame the env renders from its fixed top camera (PNG, ``RENDER_SIZE`` px square: 10 KB)
and the step's info: success, each program step's completion, the active step, partial credit, what was
displaced or fell, the failure cause, what the hand holds.

MuJoCo renders through EGL, and an EGL context belongs to the thread that made it current: every job that
touches an arm env (creating, resetting, stepping, rendering, closing) runs on the worker's arm lane, one thread;
the model's work runs on the model's lane in between (:meth:`LiveArmEpisode.opening`). Envs are created on
first use and kept for the next episode (:class:`ArmEnvPool`): MuJoCo's import, the model's compilation and the
first frame's GL context take seconds on a busy CPU.
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from typing import Any

import gymnasium as gym
import numpy as np

from nesyctl.animation import outcome_line
from nesyctl.arm import constants as c
from nesyctl.arm.language import instruction as phrase
from nesyctl.arm.policies import ArmDLPolicy, ArmLLMOnlyPolicy, board_scene, make_arm_policy
from nesyctl.arm.table import to_board
from nesyctl.demo.episode import EpisodeSettings, Message, frame_data_url
from nesyctl.demo.scene_episode import program_goal
from nesyctl.errors import ConfigError

MODEL_JOB, ENV_JOB = "model", "env"  # which lane a job of the opening runs on: the model's, or the arm's
STEP_INTERVAL_S = c.N_SUBSTEPS * c.TIMESTEP_S  # 40 ms of simulated time per step: the page plays in real time
FAILURES = {"missed_grasp": "the grasp missed", "drop": "the hand dropped its object",
            "collision": "an object no step names was displaced or fell", "timeout": "out of steps"}


class ArmEnvPool:
    """Arm envs made on first use (``render_mode="rgb_array"``) and kept, at most ``size`` idle, for the next
    episode or preview. Used on the arm lane only; the lock guards the list all the same."""

    def __init__(self, size: int) -> None:
        self.size = size
        self._idle: list[gym.Env] = []
        self._lock = threading.Lock()

    def acquire(self) -> gym.Env:
        with self._lock:
            if self._idle:
                return self._idle.pop()
        from nesyctl.arm.env import make_arm_env  # imports MuJoCo: only once the arm world is asked for

        return make_arm_env(render_mode="rgb_array")

    def release(self, env: gym.Env) -> None:
        with self._lock:
            if len(self._idle) < self.size:
                self._idle.append(env)
                return
        env.close()

    def close(self) -> None:
        with self._lock:
            idle, self._idle = self._idle, []
        for env in idle:
            env.close()


def arm_objects(info: dict[str, Any]) -> list[dict[str, Any]]:
    """Every object's id, colour, shape and position on the board the table maps onto (px, y down), and
    whether the hand holds it (the page's positions table)."""
    return [{"id": item["id"], "color": item["color"], "shape": item["shape"], "x": float(x), "y": float(y),
             "held": item["id"] == info.get("held")}
            for item, (x, y) in zip(info["objects"], info["board_positions"], strict=False)]


def arm_horizon(program: Any) -> int:
    """The env's truncation: ``HORIZON_PER_STEP`` steps per program step."""
    return c.HORIZON_PER_STEP * len(program.steps)


def arm_start_preview(pool: ArmEnvPool, seed: int) -> Message:
    """The table ``env.reset(seed=seed)`` draws, its frame, its program and that program's canonical
    instruction. Runs on the arm lane."""
    env = pool.acquire()
    try:
        _, info = env.reset(seed=seed)
        table = env.unwrapped
        return {"seed": seed, "world": "arm", "family": info["family"],
                "instruction": phrase(table.scene, table.program, seed=seed, style="canonical"),
                "relation": table.program.compact(), "horizon": arm_horizon(table.program),
                "objects": arm_objects(info), "frame": frame_data_url(env.render())}
    finally:
        pool.release(env)


def arm_outcome(info: dict[str, Any], steps: int) -> str:
    """``success in 26 steps (optimal 18)``, or why not: ``not reached in 100 steps (the grasp missed)``."""
    if info["success"]:
        return outcome_line(True, steps, info["optimal_steps"])
    why = [FAILURES.get(info["failure"] or "timeout", str(info["failure"]))]
    why += [f"{label}: {', '.join(ids)}" for label, ids in (("displaced", info["displaced"]),
                                                            ("fallen", info["fallen"])) if ids]
    return f"{outcome_line(False, steps, info['optimal_steps'])} ({'; '.join(why)})"


class LiveArmEpisode:
    """The arm episode of one request: the jobs of :meth:`opening` in order, then :meth:`advance` until done.

    Made on the model's lane (an LLM method's policy loads its backend); it holds no env until
    :meth:`prepare`, which takes one from the pool, and :meth:`close` gives it back."""

    step_interval_s = STEP_INTERVAL_S

    def __init__(self, settings: EpisodeSettings, reader: Any, pool: ArmEnvPool) -> None:
        self.settings, self.reader, self.pool = settings, reader, pool
        method = "dl" if settings.method == "llm+dl" else settings.method
        self.policy = make_arm_policy(method, model=settings.model if method == "llm" else None)
        if isinstance(self.policy, ArmDLPolicy):
            self.policy.name = settings.method
        self.env: gym.Env | None = None
        self.observation: dict[str, np.ndarray] = {}
        self.info: dict[str, Any] = {}
        self.done, self.steps, self.status = False, 0, ""
        self._table: Any = None  # the seed's scene (board px), as the env drew it
        self._board: Any = None  # the scene the model reads: the settled table on the board
        self._decision: Any = None
        self._message: Message = {}
        self._first_action: np.ndarray | None = None  # LLM-only's first move, computed where the model runs
        self._reference: tuple[int | None, float] = (-1, 0.0)  # (active step, its distance then): normalized

    def opening(self) -> tuple[tuple[str, Callable[[], Message | None]], ...]:
        """The jobs before the first step, each with its lane: the last one's message is the ``start`` event."""
        return ((ENV_JOB, self.prepare), (MODEL_JOB, self.read), (ENV_JOB, self.begin), (MODEL_JOB, self.plan))

    def prepare(self) -> None:
        """An env from the pool, reset to the seed's table (arm lane)."""
        self.env = self.pool.acquire()
        observation, info = self.env.reset(seed=self.settings.seed)
        self._table = self.env.unwrapped.scene
        self._board = board_scene(info, np.asarray(observation["positions"]))
        self.info = info

    def read(self) -> None:
        """The model reads the instruction on the table (model lane)."""
        self._decision = self.reader.decide(self.settings.instruction, self._board)

    def begin(self) -> Message:
        """The env reset to the same table with the model's program as its goal, or the end (arm lane)."""
        settings, decision = self.settings, self._decision
        goal = program_goal(decision)
        message: Message = {"seed": settings.seed, "world": "arm", "method": settings.method,
                            "model": settings.model, "instruction": settings.instruction, "goal": goal,
                            "objects": arm_objects(self.info), "step": 0}
        if decision.program is None:
            self.done, self.status = True, f"nothing moved: {decision.reason}"
            self._message = {**message, "status": self.status}
            return self._message
        options = {"scene": self._table.model_dump(mode="json"), "program": decision.program.model_dump(mode="json"),
                   "instruction": settings.instruction}
        try:
            self.observation, self.info = self.env.reset(seed=settings.seed, options=options)
        except ConfigError as error:  # a program the arm cannot run here (the env says which part)
            self.done, self.status = True, f"nothing moved: the arm cannot run {goal['relation']} ({error})"
            self._message = {**message, "status": self.status}
            return self._message
        self.policy.reset(self.info)
        self.status = f"the model's program: {goal['relation']}; moving"
        if self.info["success"]:
            self.done = True
            self.status = (f"the model's program ({goal['relation']}) already holds on this table; nothing moved "
                           "(New start draws another table)")
        self._message = {**message, **self._state_message(), "horizon": arm_horizon(decision.program),
                         "optimal_steps": self.info["optimal_steps"], "feasible": self.info["feasible"],
                         "status": self.status}
        return self._message

    def plan(self) -> Message:
        """LLM-only asks the model for its moves, here on the model's lane, before the first step; the other
        methods asked what they need in :meth:`read`."""
        if not self.done and isinstance(self.policy, ArmLLMOnlyPolicy):
            self._first_action = np.asarray(self.policy.act(self.observation), dtype=np.float64)
            moves = [{"id": self.info["objects"][index]["id"], "x": float(x), "y": float(y)}
                     for index, (x, y) in ((index, to_board(target)) for index, target in self.policy.moves)]
            self._message = {**self._message, "moves": moves}
            if not moves:
                self.status = "the model wrote no move it could carry out; the arm holds still"
                self._message["status"] = self.status
        return self._message

    def advance(self) -> Message:
        """One control step (arm lane): the policy acts, MuJoCo steps, the camera renders."""
        if self.done:
            raise RuntimeError("advance() after the episode ended")
        action = self._first_action if self._first_action is not None else self.policy.act(self.observation)
        self._first_action = None
        self.observation, _, terminated, truncated, self.info = self.env.step(action)
        self.steps += 1
        active = _active_step(self.info)
        decision = {"relation": self.policy.stats.relations[-1],
                    "source": "program done" if active is None else
                    f"program step {active + 1} of {len(self.info['completed'])}"}
        if terminated or truncated:
            self.done = True
            self.status = arm_outcome(self.info, self.steps)
        else:
            self.status = f"step {self.steps}"
        return {**self._state_message(), "decision": decision, "status": self.status,
                "action": np.asarray(action, dtype=float).tolist()}

    @property
    def steps_call_model(self) -> bool:
        """False: no step calls a model (LLM-only's one question is asked in :meth:`plan`)."""
        return False

    def close(self) -> None:
        """Give the env back to the pool (arm lane)."""
        if self.env is not None:
            env, self.env = self.env, None
            self.pool.release(env)

    def _state_message(self) -> Message:
        info = self.info
        distance, active = float(info["distance"]), _active_step(info)
        if active != self._reference[0]:
            self._reference = (active, distance)
        reference = self._reference[1]
        return {"step": self.steps, "objects": arm_objects(info), "distance": distance,
                "normalized_distance": distance / reference if reference > 0 else 0.0,
                "success": bool(info["success"]), "done": self.done, "completed": list(info["completed"]),
                "active_step": active, "partial_credit": float(info["partial_credit"]),
                "displaced": list(info["displaced"]), "fallen": list(info["fallen"]), "failure": info["failure"],
                "held": info["held"], "sim_time_s": float(info["sim_time_s"]),
                "frame": frame_data_url(self.env.render())}


def _active_step(info: dict[str, Any]) -> int | None:
    """The index of the program step being worked on; None once every step has completed."""
    active = info["active_step"]
    return None if active is None or active >= len(info["completed"]) else int(active)
