"""The Gymnasium environment: the checker with warnings as errors, seeded determinism, presets, options, render."""

import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import nesyctl
from nesyctl import relations as rel
from nesyctl.env import PlanarRelationEnv, make_env
from nesyctl.errors import ConfigError


@pytest.mark.parametrize("preset", ["benchmark", "paper"])
def test_env_checker_passes_with_warnings_as_errors(preset):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        env = gym.make(nesyctl.ENV_ID, preset=preset, render_mode="rgb_array")
        check_env(env.unwrapped)


def _rollout(seed):
    env = make_env()
    observation, info = env.reset(seed=seed)
    env.action_space.seed(seed)
    trace = [observation]
    for _ in range(25):
        observation, reward, terminated, truncated, info = env.step(env.action_space.sample())
        trace.append(observation)
        if terminated or truncated:
            break
    return np.array(trace), info


def test_seeded_rollouts_are_identical_and_different_seeds_differ():
    first, info_a = _rollout(7)
    second, info_b = _rollout(7)
    np.testing.assert_array_equal(first, second)
    assert info_a == info_b
    assert not np.array_equal(first[0], _rollout(8)[0][0])


def test_benchmark_starts_are_feasible_and_unsatisfied():
    env = make_env("benchmark")
    for seed in range(300):
        _, info = env.reset(seed=seed)
        assert info["feasible"] and not info["initially_satisfied"] and info["optimal_steps"] >= 1


def test_paper_preset_samples_satisfied_and_infeasible_starts():
    env = make_env("paper")
    infos = [env.reset(seed=seed, options={"relation": "right_of"})[1] for seed in range(400)]
    assert any(info["initially_satisfied"] for info in infos)
    assert any(not info["feasible"] and info["optimal_steps"] is None for info in infos)


def test_start_state_depends_only_on_seed_relation_and_preset():
    a = make_env("benchmark").reset(seed=3, options={"relation": "below", "instruction": "x"})[0]
    b = make_env("benchmark", delta_max=50.0).reset(seed=3, options={"relation": "below"})[0]
    np.testing.assert_array_equal(a, b)


def test_step_moves_red_by_scaled_action_and_clips_to_workspace():
    env = make_env()
    env.reset(seed=0, options={"relation": "right_of", "state": [10.0, 790.0, 400.0, 400.0]})
    observation, reward, terminated, _, info = env.step(np.array([1.0, 1.0]))
    np.testing.assert_allclose(observation, [110.0, 800.0, 400.0, 400.0])
    assert reward == -1.0 and not terminated and info["step"] == 1
    assert info["distance"] == pytest.approx(340.0)


def test_reaching_the_goal_terminates_with_zero_reward():
    env = make_env()
    env.reset(seed=0, options={"relation": "above", "state": [400.0, 400.0, 400.0, 420.0]})
    _, reward, terminated, _, info = env.step(np.array([0.0, -0.3]))
    assert terminated and reward == 0.0 and info["success"] and info["normalized_distance"] == 0.0


def test_horizon_truncates_through_registration():
    env = make_env(horizon=3)
    env.reset(seed=1, options={"relation": "left_of"})
    results = [env.step(np.zeros(2)) for _ in range(3)]
    assert [r[3] for r in results] == [False, False, True]


def test_unbounded_variant_scales_actions_by_the_workspace():
    env = make_env(bounded=False)
    _, info = env.reset(seed=0, options={"relation": "right_of", "state": [0.0, 0.0, 400.0, 0.0]})
    assert info["action_scale"] == rel.WORKSPACE_SIZE
    observation, *_ = env.step(np.array([0.6, 0.0]))
    assert observation[0] == pytest.approx(480.0)


def test_render_draws_markers_goal_region_and_path():
    env = make_env(render_mode="rgb_array")
    env.reset(seed=0, options={"relation": "right_of", "state": [100.0, 400.0, 400.0, 400.0]})
    env.step(np.array([1.0, 0.0]))
    image = env.render()
    assert image.shape == (400, 400, 3) and image.dtype == np.uint8
    assert tuple(image[200, 50]) == (220, 40, 40) or tuple(image[200, 100]) == (220, 40, 40)  # red at x=200 px
    assert tuple(image[200, 200]) == (40, 80, 220)  # blue at (400, 400) -> (200, 200)
    assert tuple(image[10, 390]) == (214, 240, 214)  # right of x_b + m = 450 -> goal region
    assert tuple(image[10, 10]) == (255, 255, 255)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [({"preset": "uniform"}, "unknown preset"), ({"delta_max": 0.0}, "delta_max"),
     ({"render_mode": "human"}, "render_mode")],
)
def test_bad_configuration_is_a_clear_error(kwargs, message):
    with pytest.raises(ConfigError, match=message):
        PlanarRelationEnv(**kwargs)


def test_bad_start_state_and_relation_are_clear_errors():
    env = make_env()
    with pytest.raises(ConfigError, match="options"):
        env.reset(seed=0, options={"state": [1.0, 2.0]})
    with pytest.raises(rel.UnknownRelationError):
        env.reset(seed=0, options={"relation": "diagonal"})


@pytest.mark.parametrize("action", [[np.nan, 0.0], [0.0, np.inf], [0.1, 0.2, 0.3], [], "left", None])
def test_non_finite_or_misshaped_actions_are_refused_and_change_nothing(action):
    env = make_env()
    observation, _ = env.reset(seed=3)
    with pytest.raises(ConfigError, match="action must be"):
        env.step(action)
    _, _, _, _, info = env.step([0.0, 0.0])
    assert np.isfinite(info["distance"]) and info["distance"] > 0
    assert np.array_equal(env.unwrapped._state, observation)


def test_step_before_reset_is_a_clear_error():
    with pytest.raises(ConfigError, match="reset"):
        PlanarRelationEnv().step([0.0, 0.0])


@pytest.mark.parametrize("seed, options, message", [
    (0, {"relation": "behind"}, "unknown relation"),
    (0, {"state": [1, 2, 3]}, "options\\['state'\\]"),
    (-1, None, "seed must be"),
    (0, {"relaton": "above"}, "unknown reset option"),
    (0, {"instruction": 5}, "must be a string"),
])
def test_a_failed_reset_leaves_the_env_usable_through_gym_make(seed, options, message):
    env = make_env()
    with pytest.raises(ConfigError, match=message):
        env.reset(seed=seed, options=options)
    observation, info = env.reset(seed=4, options={"relation": "above"})
    observation, _, _, _, info = env.step([0.0, -1.0])
    assert info["relation"] == "above" and info["step"] == 1


def test_policies_refuse_to_act_before_reset_and_llm_only_refuses_a_bounded_env():
    from nesyctl.policies import make_policy
    from nesyctl.policies.llm_only import LLMOnlyPolicy

    env = make_env()
    observation, info = env.reset(seed=0)
    policy = make_policy("dl")
    with pytest.raises(ConfigError, match="reset"):
        policy.act(observation)
    with pytest.raises(ConfigError, match="bounded=False"):
        LLMOnlyPolicy(reasoner=None, model_spec="-").reset(info)  # refused before any model is asked
