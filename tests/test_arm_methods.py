"""The arm world's methods and tools on real MuJoCo: the shipped controller, the camera's error, the real
embedded model writing a stacking program, `nesyctl run --env arm --json`, the suite and its report, and the
controller's recipe rebuilding the same bytes."""

from __future__ import annotations

import json
from dataclasses import asdict, replace

import gymnasium as gym
import numpy as np
import pytest

from nesyctl.arm import ARM_ENV_ID
from nesyctl.arm.controller import DEFAULT_ARM_CHECKPOINT, ArmControllerConfig, load_arm_controller
from nesyctl.arm.pixels import ArmPixelsObservation
from nesyctl.arm.policies import ArmDLPolicy, ArmLLMDLPolicy, board_scene
from nesyctl.arm.program import ArmProgram
from nesyctl.arm.rollout import run_arm_episode
from nesyctl.arm.training import DEFAULT_ARM_TRAIN, train_arm_controller
from nesyctl.cli import main
from nesyctl.controller.checkpoint import read_header, sha256
from nesyctl.errors import CheckpointError, ConfigError


@pytest.fixture(scope="module")
def env():
    environment = gym.make(ARM_ENV_ID)
    yield environment
    environment.close()


def test_the_shipped_controller_carries_out_a_one_step_program(env):
    record = run_arm_episode(env, ArmDLPolicy(load_arm_controller()), seed=1, options={"family": "pair"})
    assert record.success and record.failure is None, record.failure


def test_a_checkpoint_of_another_kind_is_refused(tmp_path):
    with pytest.raises(CheckpointError, match="not found"):
        load_arm_controller(tmp_path / "missing.npz")
    from nesyctl.controller.checkpoint import DEFAULT_CHECKPOINT

    with pytest.raises(CheckpointError, match="not an arm controller"):
        load_arm_controller(DEFAULT_CHECKPOINT)


def test_the_camera_finds_every_object_within_a_few_millimetres():
    environment = ArmPixelsObservation(gym.make(ARM_ENV_ID))
    try:
        errors = []
        for seed in range(4):
            observation, info = environment.reset(seed=seed, options={"objects": 6})
            seen = observation["positions"][:6]
            true = info["true_state"]["positions"][:6]
            errors += list(np.linalg.norm(seen - true, axis=1) * 1000)
        assert max(errors) < 5.0 and np.median(errors) < 3.0, errors  # mm; measured median 1.5
    finally:
        environment.close()


def test_an_object_the_camera_cannot_find_at_reset_is_an_error(monkeypatch):
    # No scene the env accepts hides an object at reset (objects start apart, every one in view), so a stand-in
    # camera that misses the first object checks that it is refused rather than taken from the true state.
    from nesyctl.arm.perception import TablePerception

    locate = TablePerception.locate

    def misses_the_first(self, rgb, depth, previous=None):
        found = locate(self, rgb, depth, previous)
        found[0] = np.nan
        return found

    monkeypatch.setattr(TablePerception, "locate", misses_the_first)
    environment = ArmPixelsObservation(gym.make(ARM_ENV_ID))
    try:
        _, info = environment.env.reset(seed=0)
        first = f'{info["objects"][0]["color"]}_{info["objects"][0]["shape"]}'
        with pytest.raises(ConfigError, match=f"cannot find {first} at reset"):
            environment.reset(seed=0)
    finally:
        environment.close()


def test_the_camera_keeps_track_of_what_the_hand_carries_and_lets_go():
    # Sequences from pixels: each mover is hidden under the hand while carried and just after it is let go;
    # while the fingers hold it, it is at the grip site (before any such rule, seeds 0 and 2 ended in a drop and
    # a missed grasp, 15 and 30 mm off; seed 0 also failed while the controller rose before the fingers let go,
    # lifting the piece again where the camera cannot see it).
    environment = ArmPixelsObservation(gym.make(ARM_ENV_ID))
    try:
        for seed in (0, 2):
            record = run_arm_episode(environment, ArmDLPolicy(load_arm_controller()), seed=seed,
                                     options={"family": "sequence"})
            assert record.success, (seed, record.failure, record.reading_error_mm)
            assert record.reading_error_mm < 3.0, (seed, record.reading_error_mm)  # mm; measured 1.4-2.0
    finally:
        environment.close()


def test_llm_dl_reads_a_stacking_instruction_with_the_arm_program(env):
    from nesyctl.llm import get_task_backend
    from nesyctl.scenes.reasoner import ProgramReasoner

    reasoner = ProgramReasoner(get_task_backend(None, "program"), program_type=ArmProgram)
    policy = ArmLLMDLPolicy(None, reasoner, "gemma3-270m-nesy")  # None: the scripted expert moves
    observation, info = env.reset(seed=2, options={"family": "stack"})
    step = info["program"]["steps"][0]
    scene = board_scene(info, observation["positions"])
    words = [f"the {o['color']} {o['shape']}" for o in info["objects"] if o["id"] in (step["move"], step["target"])]
    assert len(words) == 2
    decision = reasoner.decide(f"Put {words[0]} on top of {words[1]}", scene)
    assert decision.valid  # a program, or none with a reason: either way the model's words were a program
    record = run_arm_episode(env, policy, seed=2, options={"family": "stack", "instruction": "Do not move anything"})
    assert record.decided_program is None and not record.success and record.failure == "no_program"
    assert np.allclose(record.positions[-1], record.positions[0], atol=2.0)  # none moves nothing (px)


def test_run_json_has_the_scene_keys_and_a_families_object(capsys):
    assert main(["run", "--env", "arm", "--method", "dl", "--task", "region", "--episodes", "1", "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    for key in ("env", "method", "model", "task", "episodes_per_task", "episodes_total", "success_rate",
                "success_ci95", "partial_credit", "steps_over_optimal", "failures", "knocked_off_rate",
                "mean_env_steps", "mean_wall_s", "families"):
        assert key in summary, key
    assert summary["env"] == "arm" and set(summary["families"]) == {"region"}


@pytest.mark.parametrize("argv, words", [
    (["--delta-max", "50"], "Fetch's bound"),
    (["--noise", "3"], "does not apply to --env arm"),
    (["--task", "shift"], "not a arm family"),
])
def test_run_refuses_what_the_arm_does_not_read(capsys, argv, words):
    assert main(["run", "--env", "arm", "--method", "dl", "--episodes", "1", *argv]) == 2
    error = capsys.readouterr().err
    assert words in error and error.count("\n") == 1


def test_the_suite_resumes_and_reports(tmp_path):
    from nesyctl.experiments.arm_report import write_arm_report
    from nesyctl.experiments.arm_suite import ArmSweepConfig, run_arm_sweep

    config = ArmSweepConfig(methods=("dl",), families=("stack",), episodes=1)
    first = run_arm_sweep(config, tmp_path)
    again = run_arm_sweep(config, tmp_path)
    assert (first.ran, first.skipped) == (1, 0) and (again.ran, again.skipped) == (0, 1)
    files = write_arm_report(tmp_path)
    text = files.index.read_text(encoding="utf-8")
    assert "Arm results by family" in text and "| stack |" in text
    assert {path.name for path in files.figures} >= {"arm_success_by_family.png", "arm_paths_stack.png"}


def test_the_recipe_gives_the_same_bytes_twice_and_the_shipped_file_names_it(tmp_path):
    small = replace(DEFAULT_ARM_TRAIN, samples=4096, epochs=1)
    paths = []
    for name in ("a.npz", "b.npz"):
        result = train_arm_controller(ArmControllerConfig(hidden_sizes=(32, 32)), small)
        from nesyctl.arm.controller import save_arm_controller

        paths.append(save_arm_controller(result.controller, tmp_path / name, {"train_config": asdict(small)}))
    assert sha256(paths[0]) == sha256(paths[1])
    header = read_header(DEFAULT_ARM_CHECKPOINT)  # the shipped file was trained by the defaults
    assert header["metadata"]["train_config"] == asdict(DEFAULT_ARM_TRAIN)
    assert ArmControllerConfig(**header["config"]).as_dict() == ArmControllerConfig().as_dict()
