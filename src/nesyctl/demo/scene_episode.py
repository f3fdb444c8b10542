"""One page's episode in the scene world (``world="scene"``), with the same interface as :class:`LiveEpisode`.

1. the scene is ``env.reset(seed=seed)``'s (a task of a family drawn by the seed), the one the page showed;
2. the selected model reads the instruction on that scene (``ProgramReasoner.decide``): a ``null`` program ends
   the episode there with its reason, nothing moves;
3. the env is reset to the same scene with the model's program as its goal; LLM+DL (and DL-only, whose oracle
   is that program: a typed instruction has no other) executes it with the scene controller, LLM-only jumps to
   the coordinates the model writes, until the program completes or the horizon truncates. A program that
   already holds in the scene (its objects name this scene's, so no other scene can be drawn for it) ends the
   episode there, with a status line that says so.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from nesyctl.animation import outcome_line
from nesyctl.demo.episode import EpisodeSettings, Message, frame_data_url, scene_objects
from nesyctl.scenes.env import make_scene_env
from nesyctl.scenes.language.generator import verbalize
from nesyctl.scenes.policies import SceneDLPolicy, make_scene_policy


def scene_start_preview(seed: int, delta_max: float) -> Message:
    env = make_scene_env(delta_max=delta_max, render_mode="rgb_array")
    env.reset(seed=seed)
    text, _ = verbalize(env.unwrapped.scene, env.unwrapped.program, seed=seed, style="canonical")
    message = {"seed": seed, "world": "scene", "instruction": text, "relation": env.unwrapped.program.compact(),
               "objects": env.unwrapped.objects(), "frame": frame_data_url(env.unwrapped.render_frame())}
    env.close()
    return message


class LiveSceneEpisode:
    """The scene episode of one request: :meth:`begin` reads the program, then :meth:`advance` until done."""

    def __init__(self, settings: EpisodeSettings, reader: Any) -> None:
        self.settings, self.reader = settings, reader
        method = "dl" if settings.method == "llm+dl" else settings.method
        self.policy = make_scene_policy(method, model=settings.model, delta_max=settings.delta_max)
        if isinstance(self.policy, SceneDLPolicy):
            self.policy.name = settings.method
        self.env = make_scene_env(delta_max=settings.delta_max, bounded=self.policy.bounded,
                                  render_mode="rgb_array")
        self.observation: dict[str, np.ndarray] = {}
        self.info: dict[str, Any] = {}
        self.done, self.steps, self.status = False, 0, ""

    def begin(self) -> Message:
        settings = self.settings
        self.env.reset(seed=settings.seed)
        scene = self.env.unwrapped.scene
        decision = self.reader.decide(settings.instruction, scene)
        goal = program_goal(decision)
        message: Message = {"seed": settings.seed, "world": "scene", "method": settings.method,
                            "model": settings.model, "instruction": settings.instruction, "goal": goal,
                            "objects": self.env.unwrapped.objects(), "step": 0}
        if decision.program is None:
            self.done, self.status = True, f"nothing moved: {decision.reason}"
            return {**message, "status": self.status}
        options = {"scene": scene.model_dump(mode="json"), "program": decision.program.model_dump(mode="json"),
                   "instruction": settings.instruction}
        self.observation, self.info = self.env.reset(seed=settings.seed, options=options)
        self.policy.reset(self.info)
        self.status = f"the model's program: {decision.program.compact()}; moving"
        if self.info["success"]:
            self.done = True
            self.status = (f"the model's program ({decision.program.compact()}) already holds in this scene; "
                           "nothing moved (New start draws another scene)")
        return {**message, **self._state_message(), "optimal_steps": self.info["optimal_steps"],
                "feasible": self.info["feasible"], "status": self.status}

    def advance(self) -> Message:
        if self.done:
            raise RuntimeError("advance() after the episode ended")
        action = self.policy.act(self.observation)
        self.observation, _, terminated, truncated, self.info = self.env.step(action)
        self.steps += 1
        step = self.info["active_step"]
        decision = {"relation": self.policy.stats.relations[-1],
                    "source": f"step {step + 1} of the program" if step is not None else "program done"}
        if terminated or truncated:
            self.done = True
            self.status = outcome_line(bool(self.info["success"]), self.steps, self.info["optimal_steps"],
                                       self.info["feasible"])
        else:
            self.status = f"step {self.steps}"
        moved = int(action["object"])
        return {**self._state_message(), "decision": decision, "status": self.status,
                "action_px": (np.asarray(action["delta"], dtype=float) * self.info["action_scale"]).tolist(),
                "moved": moved}

    @property
    def steps_call_model(self) -> bool:
        """Whether :meth:`advance` may call a language model (LLM-only; LLM+DL executes the program read)."""
        return not isinstance(self.policy, SceneDLPolicy)

    def close(self) -> None:
        self.env.close()

    def _state_message(self) -> Message:
        return {"step": self.steps, "objects": scene_objects(self.env, self.observation),
                "distance": self.info["distance"], "normalized_distance": self.info["normalized_distance"],
                "success": self.info["success"], "done": self.done, "frame": frame_data_url(self.env.render())}


def program_goal(decision: Any) -> Message:
    """The ``goal`` of a start event for a program decision (scene and arm worlds): what the model wrote, the
    program (or "none"), its confidence, latency and validity."""
    return {"raw": decision.parse, "relation": decision.program.compact() if decision.program else "none",
            "confidence": decision.confidence, "latency_ms": decision.latency_ms, "valid": decision.valid}
