"""Sensor wrappers: noise statistics, bias, quantization, dropout repeats, pixels; info judged on the true state;
Gymnasium's checker through every wrapper with warnings as errors; seeded reproducibility."""

from __future__ import annotations

import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import nesyctl
from nesyctl import relations as rel
from nesyctl.env import make_env
from nesyctl.errors import ConfigError
from nesyctl.rendering import GOAL, PATH, draw_workspace
from nesyctl.rollout import run_episode
from nesyctl.wrappers import (
    TRUE_STATE_KEY,
    BiasObservation,
    DropoutObservation,
    GaussianNoiseObservation,
    PixelObservation,
    QuantizeObservation,
    SensorConfig,
)

# The one warning check_env gives for *any* wrapped env ("... is different from the unwrapped version ...
# We recommend using the raw environment"); every other warning stays an error.
WRAPPED_ENV_NOTICE = ".*is different from the unwrapped version.*"
SENSORS = {
    "noise": SensorConfig(noise=10.0),
    "bias": SensorConfig(bias=7.0),
    "quantization": SensorConfig(quantization=25.0),
    "dropout": SensorConfig(dropout=0.5),
    "everything": SensorConfig(noise=5.0, bias=3.0, quantization=10.0, dropout=0.3),
    "pixels": SensorConfig(obs="pixels"),
    "noisy pixels": SensorConfig(obs="pixels", pixel_noise=20.0, blur=1.0, dropout=0.2),
}


def _readings(env: gym.Env, steps: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Observations and true states of a still marker (zero action), across a few episodes."""
    observed, truth = [], []
    for episode in range(steps // 20):
        observation, info = env.reset(seed=seed + episode)
        for _ in range(20):
            observed.append(observation)
            truth.append(info[TRUE_STATE_KEY])
            observation, _, terminated, truncated, info = env.step(np.zeros(2))
            if terminated or truncated:
                break
    return np.array(observed), np.array(truth)


@pytest.mark.parametrize("name", sorted(SENSORS))
def test_env_checker_passes_through_the_wrappers_with_warnings_as_errors(name):
    env = SENSORS[name].apply(gym.make(nesyctl.ENV_ID, render_mode="rgb_array"))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        warnings.filterwarnings("ignore", message=WRAPPED_ENV_NOTICE)
        check_env(env)


def test_gaussian_noise_has_the_asked_mean_and_std_away_from_the_edges():
    env = GaussianNoiseObservation(make_env(), sigma=10.0)
    observed, truth = _readings(env, 4000)
    inside = np.all((truth > 60) & (truth < 740), axis=1)  # 6 sigma from the edges: no clipping
    error = (observed - truth)[inside]
    assert error.shape[0] > 1000
    assert np.all(np.abs(error.mean(axis=0)) < 1.0)
    assert np.all(np.abs(error.std(axis=0) - 10.0) < 0.8)
    assert np.all((observed >= 0) & (observed <= rel.WORKSPACE_SIZE))  # readings stay in the frame


def test_noise_is_reproducible_from_the_reset_seed_and_fresh_at_every_step():
    first = _readings(GaussianNoiseObservation(make_env(), sigma=5.0), 40, seed=3)[0]
    second = _readings(GaussianNoiseObservation(make_env(), sigma=5.0), 40, seed=3)[0]
    other = _readings(GaussianNoiseObservation(make_env(), sigma=5.0), 40, seed=4)[0]
    np.testing.assert_array_equal(first, second)
    assert not np.array_equal(first[0], other[0])
    assert not np.array_equal(first[1], first[2])  # the marker stood still, the reading did not


def test_bias_adds_a_constant_offset_and_quantization_snaps_to_the_grid():
    observed, truth = _readings(BiasObservation(make_env(), bias=[4.0, -3.0, 0.0, 2.0]), 40)
    inside = np.all((truth > 10) & (truth < 790), axis=1)
    np.testing.assert_allclose((observed - truth)[inside], np.tile([4.0, -3.0, 0.0, 2.0], (inside.sum(), 1)))
    observed, truth = _readings(QuantizeObservation(make_env(), step=25.0), 40)
    np.testing.assert_allclose(observed % 25.0, 0.0, atol=1e-9)
    assert np.all(np.abs(observed - truth) <= 12.5 + 1e-9)


def test_dropout_repeats_the_last_delivered_observation_at_the_asked_rate():
    env = DropoutObservation(GaussianNoiseObservation(make_env(), sigma=5.0), p=0.4)
    repeats, steps = 0, 0
    for seed in range(60):
        observation, _ = env.reset(seed=seed)
        previous = observation
        assert env.dropped == 0  # the first observation of an episode is always delivered
        for _ in range(20):
            observation, _, terminated, truncated, _ = env.step(np.zeros(2))
            steps += 1
            repeats += int(np.array_equal(observation, previous))
            assert observation is not previous
            previous = observation
            if terminated or truncated:
                break
    assert abs(repeats / steps - 0.4) < 0.06  # 1,200 steps: 4.5 standard errors


def test_info_is_judged_on_the_true_state_while_the_policy_sees_the_noisy_one():
    env = GaussianNoiseObservation(make_env(), sigma=40.0)
    observation, info = env.reset(seed=5, options={"relation": "right_of"})
    truth = info[TRUE_STATE_KEY]
    assert not np.allclose(observation, truth)
    assert info["distance"] == pytest.approx(rel.distance_to_goal(truth, "right_of"))
    for _ in range(8):
        observation, _, terminated, _, info = env.step(np.array([1.0, 0.0]))
        truth = info[TRUE_STATE_KEY]
        assert info["success"] == rel.goal_satisfied(truth, "right_of") == terminated
        if terminated:
            break
    assert terminated


def test_the_rollout_records_the_true_trajectory_and_hides_it_from_the_policy():
    from nesyctl.policies import make_policy
    from nesyctl.policies.sensing import SensingPolicy

    class Spy(SensingPolicy):
        def reset(self, info):
            assert TRUE_STATE_KEY not in info
            super().reset(info)

    policy = Spy(make_policy("dl"))
    record = run_episode(GaussianNoiseObservation(make_env(), sigma=20.0), policy, seed=2)
    plain = run_episode(make_env(), make_policy("dl"), seed=2)
    assert record.start_state == plain.start_state  # the true start, not a noisy one
    assert policy.readings[0].tolist() != record.start_state
    assert record.distances[-1] == pytest.approx(rel.distance_to_goal(
        [*record.trajectory[-1], *record.start_state[2:]], record.relation))


def test_the_camera_sees_the_scene_without_task_overlays_and_render_keeps_them():
    env = PixelObservation(make_env(render_mode="rgb_array"))
    image, _ = env.reset(seed=1, options={"relation": "below"})
    env.step(np.array([0.5, 0.5]))
    assert image.shape == (400, 400, 3) and image.dtype == np.uint8
    colours = {tuple(c) for c in image.reshape(-1, 3)}
    assert GOAL not in colours and PATH not in colours
    drawn = env.render()  # the env's own render for people: goal region and path are still drawn
    rendered = {tuple(c) for c in drawn.reshape(-1, 3)}
    assert GOAL in rendered and PATH in rendered
    state = np.array([100.0, 100.0, 600.0, 600.0])
    default = draw_workspace(state, "right_of", np.array([state[:2]]))
    assert np.array_equal(default, draw_workspace(state, "right_of", np.array([state[:2]]), annotations=True))


@pytest.mark.parametrize("bad", [
    {"noise": -1.0}, {"dropout": 1.0}, {"obs": "lidar"}, {"obs": "pixels", "noise": 5.0},
    {"obs": "state", "blur": 1.0}, {"quantization": -2.0},
])
def test_bad_sensor_settings_are_config_errors(bad):
    with pytest.raises(ConfigError):
        SensorConfig(**bad)


def test_state_wrappers_refuse_an_image_observation():
    with pytest.raises(ConfigError, match="apply it before PixelObservation"):
        GaussianNoiseObservation(PixelObservation(make_env()), sigma=3.0)
