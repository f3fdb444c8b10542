"""A Fetch arm, a table and 2-6 objects under a goal program: ``nesyctl/ArmTable-v0``."""

from __future__ import annotations

import copy
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from nesyctl.arm import constants as c
from nesyctl.arm.families import FAMILIES, nominal_run, sample_task
from nesyctl.arm.monitor import EpisodeMonitor
from nesyctl.arm.place import step_place
from nesyctl.arm.predicates import ArmExecutor
from nesyctl.arm.program import ArmProgram, parse_arm_program
from nesyctl.arm.simulation import ArmSimulation
from nesyctl.arm.table import from_board, to_board
from nesyctl.errors import ConfigError
from nesyctl.scenes.scene import Scene, parse_scene

RESET_OPTIONS = ("scene", "program", "instruction", "family", "objects")
RENDER_SIZE = 240  # px of the top camera's rgb_array (the workspace and 5 cm around it)


class ArmTableEnv(gym.Env):
    """
    ## Description

    Fetch's arm (gymnasium-robotics' model) at a table with 2-6 objects in MuJoCo: contacts, friction,
    gravity. Each object is one of the scene world's kinds (red, blue, green, yellow x cube, star, moon,
    pentagon; id `colour_shape`) as a 2.5 cm prism. A goal program (`nesyctl.arm.program`: the scene world's
    language plus `on`) says which object goes where; the arm must pick each one up and put it down there.
    The table reads like the scene world's board (`nesyctl.arm.table`): x to the right, y towards the robot
    ("above" is the far side), 1 px of the board = 0.5 mm.

    ## Action Space

    `Box(-1, 1, (4,))`, Fetch's: the end effector moves by 5 cm x (dx, dy, dz) in table axes (the paper's
    bounded delta), and the fingers' position targets are their positions plus the 4th value (+1 opens, -1
    squeezes). The end effector never goes below the height where its fingertips touch the table.

    ## Observation Space

    `Dict(gripper=Box(5,), positions=Box(6, 3), present=MultiBinary(6), achieved_goal=Box(3,),
    desired_goal=Box(3,))`, table metres: the grip site, the finger opening and its rate (m/s); object centres
    in the order of `info["objects"]` (absent slots 0); as Fetch's, the active step's mover and its place point (the
    oracle program's; the package's policies never read them).

    ## Rewards

    0 on the step that completes the program, -1 on every other step; `compute_reward` is Fetch's sparse one.

    ## Starting State

    `options={"family": F}` (default: drawn from the five families) samples a feasible task of F
    (`nesyctl.arm.families`) with `options["objects"]` objects; `options={"scene": ..., "program": ...}` sets
    both (board px, as the scene world's; feasibility is reported, not required). The arm starts clear of the
    camera's view, fingers open. `options["instruction"]` is any text (default: the program's compact form).

    ## Episode End

    Terminates when every step has completed on settled positions (`nesyctl.arm.predicates`), or when an
    object no step names moved more than 2 cm or any object fell over or off the table (a failure);
    truncates after 100 steps per program step. A step after either is a `ConfigError`.

    ## Arguments

    `render_mode` (`"rgb_array"`: the top camera), `render_size` (px, square). `info`: objects, program,
    instruction, family, success, completed, active_step, partial_credit, must_hold_at_end, displaced, fallen,
    failure (missed_grasp, drop, collision, timeout or None), held, distance (L-inf px of the board to the
    active goal), optimal_steps (a travel bound), feasible, step, sim_time_s, action_scale (0.05 m).

    ## Version History

    * v0: initial version.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": int(1 / (c.N_SUBSTEPS * c.TIMESTEP_S))}

    def __init__(self, render_mode: str | None = None, render_size: int = RENDER_SIZE) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ConfigError(f"unknown render_mode {render_mode!r}; choose rgb_array or None")
        if isinstance(render_size, bool) or not isinstance(render_size, int) or not 16 <= render_size <= 640:
            raise ConfigError(f"render_size must be an integer in [16, 640] px, got {render_size!r}")
        self.render_mode, self.render_size = render_mode, render_size
        self.action_space = spaces.Box(-1.0, 1.0, shape=(4,), dtype=np.float32)
        box = spaces.Box(-2.0, 2.0, shape=(3,), dtype=np.float64)
        self.observation_space = spaces.Dict({
            "gripper": spaces.Box(-2.0, 2.0, shape=(5,), dtype=np.float64),
            "positions": spaces.Box(-2.0, 2.0, shape=(c.MAX_OBJECTS, 3), dtype=np.float64),
            "present": spaces.MultiBinary(c.MAX_OBJECTS),
            "achieved_goal": box, "desired_goal": copy.deepcopy(box)})
        self.action_scale = c.MAX_DELTA_M
        self.sim = ArmSimulation()
        self.scene: Scene | None = None
        self.program: ArmProgram | None = None
        self._executor: ArmExecutor | None = None
        self._monitor: EpisodeMonitor | None = None
        self._start: dict[str, Any] = {}
        self._place: np.ndarray = np.zeros(3)
        self._steps, self._ended, self._started_at = 0, False, 0.0

    # ---- the API --------------------------------------------------------------------------------------

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        options = self._checked_options(seed, options)
        super().reset(seed=seed)
        scene, program, family = self._task(options)
        self.scene, self.program = scene, program
        self.sim.reset(scene.ids, from_board(scene.positions()))
        for _ in range(2):  # contacts settle
            self.sim.step(np.zeros(3), 0.0)
        run = nominal_run(scene, program)
        self._start = {"family": family, "instruction": str(options.get("instruction") or program.compact()),
                       "feasible": run.feasible, "optimal_steps": run.optimal_steps}
        positions = self._board_positions()
        self._executor = ArmExecutor(program, scene.ids)
        self._executor.reset(positions, [True] * len(scene.ids))
        self._monitor = EpisodeMonitor(self.sim, self._executor, positions)
        self._steps, self._ended, self._started_at = 0, False, self.sim.time
        self._update_place(positions)
        return self._observation(), self._info()

    def step(self, action):
        if self._executor is None:
            raise ConfigError("call reset() before step()")
        if self._ended:
            raise ConfigError("the episode has ended (terminated or truncated); call reset() before stepping again")
        action = self._checked_action(action)
        active = self._executor.active
        self.sim.step(action[:3], float(action[3]))
        self._steps += 1
        positions = self._board_positions()
        self._executor.update(positions, self._monitor.settled())
        self._monitor.observe(positions, active, self._place)
        if self._executor.active != active:
            self._update_place(positions)
        terminated = self._executor.done or self._monitor.broken
        truncated = not terminated and self._steps >= c.HORIZON_PER_STEP * len(self.program.steps)
        self._ended = bool(terminated or truncated)
        if self._ended:
            self._monitor.finish(self._executor.success(positions) and not self._monitor.broken)
        reward = 0.0 if self._executor.done and not self._monitor.broken else -1.0
        return self._observation(), reward, terminated, truncated, self._info()

    def render(self) -> np.ndarray | None:
        if self.render_mode != "rgb_array":
            return None
        return self.sim.render(self.render_size, self.render_size)

    def close(self) -> None:
        self.sim.close_renderer()

    def compute_reward(self, achieved_goal, desired_goal, info) -> np.ndarray:
        """Fetch's sparse reward: -1 unless the achieved goal is within 5 cm of the desired one."""
        gap = np.linalg.norm(np.asarray(achieved_goal) - np.asarray(desired_goal), axis=-1)
        return -(gap > c.FETCH_DISTANCE_THRESHOLD_M).astype(np.float32)

    # ---- internals -------------------------------------------------------------------------------------

    def _task(self, options: dict[str, Any]) -> tuple[Scene, ArmProgram, str]:
        if "scene" in options or "program" in options:
            if "scene" not in options or "program" not in options:
                raise ConfigError("reset options 'scene' and 'program' go together; pass both, or a 'family'")
            scene = parse_scene(options["scene"], "reset option 'scene'")
            if len(scene.objects) > c.MAX_OBJECTS:
                raise ConfigError(f"bad reset option 'scene': the arm world takes {c.MIN_OBJECTS}-{c.MAX_OBJECTS} "
                                  f"objects, got {len(scene.objects)}")
            program = parse_arm_program(options["program"], "reset option 'program'")
            if program is None:
                raise ConfigError("reset option 'program' is null; the env needs a goal program (policies may "
                                  "decide none)")
            return scene, program.check_scene(scene), str(options.get("family") or "custom")
        family = options.get("family") or FAMILIES[int(self.np_random.integers(len(FAMILIES)))]
        task = sample_task(family, self.np_random, options.get("objects"))
        return task.scene, task.program, family

    def _board_positions(self) -> np.ndarray:
        return self.sim.positions() * c.PX_PER_M

    def _update_place(self, positions: np.ndarray) -> None:
        executor = self._executor
        if executor.done:
            return
        step, target = executor.step, executor.targets[executor.active]
        point = step_place(step.relation, positions, executor.movers[executor.active], target,
                           executor.anchor(positions), self.scene.objects[target].shape if target is not None else None)
        self._place = np.zeros(3) if point is None else point

    def _observation(self) -> dict[str, np.ndarray]:
        count = len(self.scene.objects)
        positions = np.zeros((c.MAX_OBJECTS, 3))
        positions[:count] = self.sim.positions()
        present = np.zeros(c.MAX_OBJECTS, dtype=np.int8)
        present[:count] = 1
        mover = positions[self._executor.movers[self._executor.active]] if not self._executor.done else np.zeros(3)
        return {"gripper": self.sim.gripper(), "positions": positions, "present": present,
                "achieved_goal": mover.copy(), "desired_goal": self._place.copy()}

    def _info(self) -> dict[str, Any]:
        executor, monitor = self._executor, self._monitor
        positions = self._board_positions()
        success = executor.success(positions) and not monitor.broken
        return {
            "objects": [{"id": o.id, "color": o.color, "shape": o.shape} for o in self.scene.objects],
            "program": self.program.model_dump(), **self._start, "success": success,
            "completed": list(executor.completed), "active_step": executor.active,
            "partial_credit": executor.partial_credit(), "must_hold_at_end": executor.must_hold_at_end(),
            "displaced": monitor.displaced(), "fallen": monitor.fallen(), "failure": monitor.failure,
            "held": monitor.held_id(), "distance": executor.distance(positions), "step": self._steps,
            "sim_time_s": round(self.sim.time - self._started_at, 4), "action_scale": self.action_scale,
            "board_positions": to_board(positions / c.PX_PER_M).tolist(),
        }

    def _checked_options(self, seed: Any, options: dict[str, Any] | None) -> dict[str, Any]:
        if seed is not None and (isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0):
            raise ConfigError(f"seed must be a non-negative integer or None, got {seed!r}")
        if options is not None and not isinstance(options, dict):
            raise ConfigError(f"options must be a dict with keys {', '.join(RESET_OPTIONS)}, got {options!r}")
        options = dict(options or {})
        unknown = sorted(set(options) - set(RESET_OPTIONS))
        if unknown:
            raise ConfigError(f"unknown reset option(s) {', '.join(unknown)}; known: {', '.join(RESET_OPTIONS)}")
        family = options.get("family")
        if family is not None and family not in FAMILIES:
            raise ConfigError(f"unknown arm task family {family!r}; choose one of {', '.join(FAMILIES)}")
        count = options.get("objects")
        if count is not None and (isinstance(count, bool) or not isinstance(count, (int, np.integer))):
            raise ConfigError(f"reset option 'objects' must be an integer, got {count!r}")
        return options

    @staticmethod
    def _checked_action(action: Any) -> np.ndarray:
        try:
            values = np.asarray(action, dtype=np.float64).reshape(-1)
        except (TypeError, ValueError):
            raise ConfigError(f"action must be 4 finite numbers (dx, dy, dz, gripper), got {action!r}") from None
        if values.size != 4 or not np.all(np.isfinite(values)):
            raise ConfigError(f"action must be 4 finite numbers (dx, dy, dz, gripper), got {action!r}")
        return np.clip(values, -1.0, 1.0)


def make_arm_env(render_mode: str | None = None, render_size: int = RENDER_SIZE) -> gym.Env:
    """The registered env, as ``gymnasium.make`` builds it."""
    import nesyctl.arm  # noqa: F401  (registers the id)

    return gym.make("nesyctl/ArmTable-v0", render_mode=render_mode, render_size=render_size)
