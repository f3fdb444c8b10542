"""The arm world on real MuJoCo, headless: env contract, seeded resets, predicates both ways, families, place
points, "nothing else moved", a scripted pick-and-place episode, and the program type that stacks."""

from __future__ import annotations

import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from nesyctl.arm import ARM_ENV_ID
from nesyctl.arm import constants as c
from nesyctl.arm.families import FAMILIES, nominal_run, sample_task
from nesyctl.arm.place import free, place_point
from nesyctl.arm.policies import ArmDLPolicy
from nesyctl.arm.predicates import HEIGHT_PX, REST_Z_PX, ArmExecutor, holds
from nesyctl.arm.program import ArmProgram, ArmStep
from nesyctl.arm.rollout import run_arm_episode
from nesyctl.errors import ConfigError
from nesyctl.scenes.grounding import ground
from nesyctl.scenes.parse import parse_text
from nesyctl.scenes.program import Program
from nesyctl.scenes.scene import Scene, SceneObject

PX = c.PX_PER_M


def obj(object_id: str, x: float, y: float) -> SceneObject:
    color, shape = object_id.split("_")
    return SceneObject(id=object_id, color=color, shape=shape, x=x, y=y)


@pytest.fixture(scope="module")
def env():
    environment = gym.make(ARM_ENV_ID)
    yield environment
    environment.close()


def test_arm_env_passes_the_checker_with_warnings_as_errors():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        environment = gym.make(ARM_ENV_ID, render_mode="rgb_array", render_size=64)
        try:
            check_env(environment.unwrapped)
            frame = environment.unwrapped.render()
            assert frame.shape == (64, 64, 3) and frame.std() > 1.0  # a real picture, not a blank buffer
        finally:
            environment.close()


def test_seeded_resets_and_steps_are_reproducible(env):
    actions = np.random.default_rng(0).uniform(-1, 1, (15, 4)).astype(np.float32)
    runs = []
    for _ in range(2):
        observation, info = env.reset(seed=11, options={"family": "sequence"})
        trace = [observation["positions"].copy()]
        for action in actions:
            observation, *_ = env.step(action)
            trace.append(observation["positions"].copy())
        runs.append((info["program"], np.array(trace)))
    assert runs[0][0] == runs[1][0] and np.array_equal(runs[0][1], runs[1][1])
    other, _ = env.reset(seed=12, options={"family": "sequence"})
    assert not np.array_equal(other["positions"], runs[0][1][0])


@pytest.mark.parametrize("family", FAMILIES)
def test_every_family_samples_feasible_tasks(env, family):
    _, info = env.reset(seed=3, options={"family": family})
    assert info["family"] == family and info["feasible"] and info["optimal_steps"] > 0
    assert c.MIN_OBJECTS <= len(info["objects"]) <= c.MAX_OBJECTS
    assert not info["success"] and info["completed"] == [False] * len(info["program"]["steps"])


def test_predicates_hold_and_fail_as_the_table_says():
    target = np.array([400.0, 400.0, REST_Z_PX])
    rest = REST_Z_PX
    cases = [  # (relation, mover (x, y, z) in board units, holds)
        ("right_of", (460, 300, rest), True), ("right_of", (440, 400, rest), False),  # margin 2.5 cm = 50 px
        ("above_left_of", (340, 340, rest), True), ("above_left_of", (340, 420, rest), False),
        ("next_to", (400, 505, rest), True), ("next_to", (400, 515, rest), False),  # 5.5 cm = 110 px
        ("right_of", (460, 400, rest + 20), False),  # held 1 cm up, not resting on the table
        ("on", (410, 395, REST_Z_PX + HEIGHT_PX), True), ("on", (430, 400, REST_Z_PX + HEIGHT_PX), False),
        ("on", (400, 400, REST_Z_PX), False),  # beside it on the table, not on it
    ]
    for relation, mover, expected in cases:
        assert holds(relation, np.array(mover, dtype=float), target) is expected, (relation, mover)
    region = np.array([133.3, 133.3])  # top_left's centre; radius 5 cm = 100 px (Fetch's threshold)
    assert holds("in", np.array([200.0, 133.3, rest]), region)
    assert not holds("in", np.array([240.0, 133.3, rest]), region)


def test_a_step_completes_only_on_a_settled_mover():
    program = ArmProgram(steps=(ArmStep(move="red_cube", relation="left_of", target="blue_star"),))
    positions = np.array([[300.0, 400.0, REST_Z_PX], [400.0, 400.0, REST_Z_PX]])
    executor = ArmExecutor(program, ("red_cube", "blue_star"))
    executor.reset(positions, [False, True])
    assert not executor.done  # holds, but the mover is still in the hand
    executor.update(positions, [True, True])
    assert executor.done and executor.success(positions) and executor.partial_credit() == 1.0


def test_place_points_keep_the_fingers_clear_or_say_none():
    # the scene world's point for next_to lies on the line to the target, inside the fingers' box: moved
    point = place_point("next_to", np.array([330.0, 400.0]), np.array([400.0, 400.0]), np.array([[400.0, 400.0]]))
    assert point is not None and free(point, np.array([[400.0, 400.0]]))[0]
    assert np.linalg.norm(point - [400.0, 400.0]) <= 110.0 - c.PLACE_INSET_PX + 1e-6
    crowded = np.array([[400.0, 400.0], [400.0, 490.0], [400.0, 310.0]])
    assert place_point("next_to", np.array([100.0, 100.0]), np.array([400.0, 400.0]), crowded) is None
    assert place_point("on", np.array([100.0, 100.0]), np.array([400.0, 400.0]), np.array([[420.0, 410.0]]),
                       "cube") is None


def test_a_stack_rests_on_the_footprint_not_over_the_moons_hollow():
    mover, anchor, nobody = np.array([100.0, 100.0]), np.array([400.0, 400.0]), np.zeros((0, 2))
    assert np.allclose(place_point("on", mover, anchor, nobody, "cube"), anchor)
    on_moon = place_point("on", mover, anchor, nobody, "moon")
    assert on_moon[0] == pytest.approx(400.0) and 10.0 < on_moon[1] - 400.0 < 12.0  # 5.5 mm to the near side
    with pytest.raises(ValueError, match="target_shape"):
        place_point("on", mover, anchor, nobody)


def test_nominal_run_refuses_stacking_on_a_stack():
    scene = Scene(objects=(obj("red_cube", 200, 200), obj("blue_cube", 500, 200), obj("green_cube", 200, 600)))
    program = ArmProgram(steps=(ArmStep(move="red_cube", relation="on", target="blue_cube"),
                                ArmStep(move="green_cube", relation="on", target="red_cube")))
    run = nominal_run(scene, program)
    assert not run.feasible and "table" in run.reason
    assert nominal_run(scene, ArmProgram(steps=program.steps[:1])).feasible


def test_the_arm_program_stacks_where_the_board_refuses():
    scene = Scene(objects=(obj("red_cube", 200, 200), obj("blue_star", 500, 200)))
    parsed = parse_text("move red cube - on blue star - end", 3)
    board, reason = ground(parsed, scene)
    assert board is None and "cannot execute 'on'" in reason
    arm, _ = ground(parsed, scene, program_type=ArmProgram)
    assert isinstance(arm, ArmProgram) and arm.compact() == "red_cube on blue_star"
    with pytest.raises(ValueError):
        Program.model_validate(arm.model_dump())


def test_a_scripted_pick_and_place_stacks_one_object_on_another(env):
    record = run_arm_episode(env, ArmDLPolicy(None), seed=0, options={"family": "stack"})
    assert record.success and record.failure is None and not record.displaced and not record.fallen
    assert record.positions[-1] != record.positions[0] and record.steps < c.HORIZON_PER_STEP


def test_nothing_else_may_move(env):
    _, info = env.reset(seed=4, options={"family": "pair", "objects": 4})
    sim = env.unwrapped.sim
    named = {step["move"] for step in info["program"]["steps"]} | {step["target"] for step in info["program"]["steps"]}
    bystander = next(item["id"] for item in info["objects"] if item["id"] not in named)
    address = sim.object_qpos[bystander]
    sim.data.qpos[address + 1] += 0.01  # a 1 cm nudge is within the 2 cm allowed
    _, _, terminated, _, info = env.step(np.zeros(4, dtype=np.float32))
    assert not terminated and info["displaced"] == []
    sim.data.qpos[address + 1] += 0.02  # now 3 cm from where it started
    _, reward, terminated, _, info = env.step(np.zeros(4, dtype=np.float32))
    assert terminated and not info["success"] and info["displaced"] == [bystander] and reward == -1.0
    assert info["failure"] == "collision"


def test_bad_options_and_actions_are_one_line_errors(env):
    with pytest.raises(ConfigError, match="unknown reset option"):
        env.reset(options={"colour": "red"})
    with pytest.raises(ConfigError, match="unknown arm task family"):
        env.reset(options={"family": "shift"})
    env.reset(seed=0)
    with pytest.raises(ConfigError, match="4 finite numbers"):
        env.step([0.0, 0.0, float("nan"), 0.0])
    scene = {"objects": [{"id": "red_cube", "color": "red", "shape": "cube", "x": 100.0, "y": 100.0},
                         {"id": "blue_star", "color": "blue", "shape": "star", "x": 600.0, "y": 100.0}]}
    with pytest.raises(ConfigError, match="names 'green_moon'"):
        env.reset(options={"scene": scene, "program": {"steps": [{"move": "green_moon", "relation": "on",
                                                                  "target": "blue_star"}]}})
    _, info = env.reset(options={"scene": scene, "program": {"steps": [{"move": "red_cube", "relation": "on",
                                                                       "target": "blue_star"}]}})
    assert info["family"] == "custom" and info["feasible"]


def test_sampled_tasks_do_not_depend_on_the_env():
    first = sample_task("sequence", np.random.default_rng(8))
    again = sample_task("sequence", np.random.default_rng(8))
    assert first.program == again.program and first.scene == again.scene


@pytest.mark.parametrize(("backend", "words"), [("nonsense", "MuJoCo would not start"),
                                                 ("osmesa", "MuJoCo cannot render here")])
def test_a_rendering_backend_that_cannot_work_ends_in_one_line(backend, words):
    import ctypes.util
    import os
    import subprocess
    import sys

    if backend == "osmesa" and ctypes.util.find_library("OSMesa") is not None:
        pytest.skip("OSMesa is installed here, so it can render")
    command = [sys.executable, "-m", "nesyctl", "run", "--env", "arm", "--method", "dl", "--task", "pair",
               "--episodes", "1", "--obs", "pixels"]
    environment = {key: value for key, value in os.environ.items() if key != "PYOPENGL_PLATFORM"}  # set by EGL
    done = subprocess.run(command, capture_output=True, text=True, timeout=300,
                          env={**environment, "MUJOCO_GL": backend})
    assert done.returncode == 2, done.stderr[-2000:]
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and words in lines[0] and "MUJOCO_GL" in lines[0], done.stderr[-2000:]
