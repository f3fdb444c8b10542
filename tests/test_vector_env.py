"""The native vector env against SyncVectorEnv and the single env, and batched DL-only evaluation."""

import re
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import data_equivalence
from gymnasium.vector import AutoresetMode, SyncVectorEnv, VectorEnv
from gymnasium.vector.utils import batch_space

import nesyctl
from nesyctl import relations as rel
from nesyctl.env import PlanarRelationEnv, make_env
from nesyctl.errors import ConfigError
from nesyctl.vector_env import PlanarRelationVectorEnv, make_vector_env


def _native(num_envs, **kwargs):
    return gym.make_vec(nesyctl.ENV_ID, num_envs=num_envs, vectorization_mode="vector_entry_point", **kwargs)


def _sync(num_envs, autoreset_mode=AutoresetMode.NEXT_STEP, **kwargs):
    return gym.make_vec(nesyctl.ENV_ID, num_envs=num_envs, vectorization_mode="sync",
                        vector_kwargs={"autoreset_mode": autoreset_mode}, **kwargs)


def assert_same(native, reference, what):
    """Exact equality of type, dtype, shape and value (Gymnasium's data_equivalence), naming the first difference."""
    if isinstance(reference, dict):
        assert native.keys() == reference.keys(), f"{what}: keys {sorted(native)} != {sorted(reference)}"
        for key in reference:
            assert_same(native[key], reference[key], f"{what}[{key!r}]")
    else:
        assert data_equivalence(native, reference, exact=True), f"{what}: {native!r} != {reference!r}"


def _random_actions(num_envs, seed, steps):
    # Large moves so that episodes both terminate and truncate within the run.
    return np.random.default_rng(seed).uniform(-1.0, 1.0, size=(steps, num_envs, 2)) * 1.3


def test_make_vec_builds_the_native_env_and_leaves_the_single_env_as_it_was():
    spec = gym.spec(nesyctl.ENV_ID)
    assert spec.entry_point == "nesyctl.env:PlanarRelationEnv" and spec.kwargs == {}
    assert spec.max_episode_steps == 20 and spec.disable_env_checker
    assert isinstance(gym.make(nesyctl.ENV_ID).unwrapped, PlanarRelationEnv)
    envs = _native(5)
    assert isinstance(envs, VectorEnv) and isinstance(envs, PlanarRelationVectorEnv)
    assert envs.metadata["autoreset_mode"] is AutoresetMode.NEXT_STEP and envs.metadata["render_fps"] == 4
    single = PlanarRelationEnv()
    assert envs.single_observation_space == single.observation_space
    assert envs.single_action_space == single.action_space
    assert envs.observation_space == batch_space(single.observation_space, 5)
    assert envs.action_space == batch_space(single.action_space, 5)
    assert envs.max_episode_steps == 20 and envs.spec.kwargs["num_envs"] == 5


@pytest.mark.parametrize("num_envs", [1, 3, 16])
@pytest.mark.parametrize("horizon", [20, 4])
def test_next_step_autoreset_matches_sync_vector_env_step_for_step(num_envs, horizon):
    native, sync = _native(num_envs, max_episode_steps=horizon), _sync(num_envs, max_episode_steps=horizon)
    assert_same(native.reset(seed=11), sync.reset(seed=11), "reset")
    ended = {"terminated": 0, "truncated": 0}
    for t, actions in enumerate(_random_actions(num_envs, 0, 60)):
        got, expected = native.step(actions), sync.step(actions)
        assert_same(got, expected, f"step {t}")
        ended["terminated"] += int(expected[2].sum())
        ended["truncated"] += int(expected[3].sum())
    assert ended["terminated"] > 0 and ended["truncated"] > 0  # both kinds of autoreset were crossed
    assert native.np_random_seed == sync.np_random_seed


def test_same_step_autoreset_matches_sync_vector_env_with_final_obs_and_final_info():
    mode = AutoresetMode.SAME_STEP
    native, sync = _native(8, max_episode_steps=5, autoreset_mode=mode), _sync(8, mode, max_episode_steps=5)
    assert native.metadata["autoreset_mode"] is mode
    assert_same(native.reset(seed=3), sync.reset(seed=3), "reset")
    finals = 0
    for t, actions in enumerate(_random_actions(8, 1, 30)):
        got, expected = native.step(actions), sync.step(actions)
        assert_same(got, expected, f"step {t}")
        finals += "final_obs" in expected[4]
    assert finals > 3


def test_disabled_autoreset_resets_with_reset_mask_as_sync_vector_env_does():
    mode = AutoresetMode.DISABLED
    native, sync = _native(6, max_episode_steps=3, autoreset_mode=mode), _sync(6, mode, max_episode_steps=3)
    assert_same(native.reset(seed=0), sync.reset(seed=0), "reset")
    masked_resets = 0
    for t, actions in enumerate(_random_actions(6, 2, 12)):
        got = native.step(actions)
        assert_same(got, sync.step(actions), f"step {t}")
        ended = got[2] | got[3]
        if not ended.any():
            continue
        with pytest.raises(ConfigError, match="reset_mask"):
            native.step(actions)  # an ended env must be reset first; nothing moves
        options = {"relation": "below", "reset_mask": ended}
        assert_same(native.reset(seed=40 + t, options=dict(options)), sync.reset(seed=40 + t, options=dict(options)),
                    f"masked reset {t}")
        masked_resets += 1
    assert masked_resets >= 3


def _single_env_reference(num_envs, seed, actions, horizon, options=None, preset="paper"):
    """N single envs stepped by hand with next-step autoreset: per-env observations, rewards and infos."""
    envs = [make_env(preset, horizon=horizon) for _ in range(num_envs)]
    first = [env.reset(seed=seed + i, options=(options or [None] * num_envs)[i]) for i, env in enumerate(envs)]
    trace, ended = [first], [False] * num_envs
    for step_actions in actions:
        results = []
        for i, env in enumerate(envs):
            if ended[i]:
                observation, info = env.reset()
                results.append((observation, 0.0, False, False, info))
            else:
                results.append(env.step(step_actions[i]))
            ended[i] = bool(results[-1][2] or results[-1][3])
        trace.append(results)
    return trace


def _assert_row(native_result, single_result, i, what):
    single_observation, *rest, single_info = single_result
    observation, *batched, info = native_result
    np.testing.assert_array_equal(observation[i], single_observation, err_msg=what)
    for value, single_value in zip(batched, rest, strict=True):
        assert value[i] == single_value, what
    assert {key for key in info if not key.startswith("_")} == set(single_info), what
    for key, single_value in single_info.items():
        assert info[f"_{key}"][i], what
        assert info[key][i] == single_value or (info[key][i] is None and single_value is None), f"{what} {key}"


def test_paper_preset_matches_the_single_env_including_infeasible_starts():
    """SyncVectorEnv itself fails here (an int info array cannot take optimal_steps=None), so the reference is
    N single envs; infeasible starts make optimal_steps an object array holding None."""
    actions = _random_actions(12, 3, 25)
    trace = _single_env_reference(12, 100, actions, horizon=6)
    native = _native(12, preset="paper", max_episode_steps=6)
    results = [native.reset(seed=100)] + [native.step(a) for a in actions]
    saw_none = False
    for t, (got, expected) in enumerate(zip(results, trace, strict=True)):
        for i in range(12):
            _assert_row(got, expected[i], i, f"t={t} env={i}")
        saw_none |= got[-1]["optimal_steps"].dtype == object
    assert saw_none


def test_per_env_reset_options_give_each_env_the_single_env_episode():
    relations = ["above", None, "left_of", "right_of"]
    instructions = ["put it on top", None, None, "go right"]
    states = [None, [10.0, 20.0, 400.0, 400.0], None, [700.0, 10.0, 790.0, 5.0]]
    native = _native(4)
    observations, infos = native.reset(seed=7, options={"relation": relations, "instruction": instructions,
                                                        "state": states})
    for i in range(4):
        options = {"relation": relations[i], "instruction": instructions[i], "state": states[i]}
        observation, info = make_env().reset(seed=7 + i, options=options)
        _assert_row((observations, infos), (observation, info), i, f"env {i}")
    assert infos["optimal_steps"].dtype == object and infos["optimal_steps"][3] is None  # 790 + 50 > 800


def test_start_geometry_on_goal_lines_and_walls_equals_the_single_envs():
    """Starts exactly on a goal line, a hair either side, goal lines on the workspace's walls, and a distance
    a hair above 3 steps (rel.optimal_steps' 1e-12 slack makes it 3)."""
    states = []
    for x_b in (0.0, 50.0, 50.000001, 400.0, 749.999999, 750.0, 800.0):
        for offset in (-50.0, -1e-9, 0.0, 1e-9, 50.0, 123.4):
            red = float(np.clip(x_b + rel.MARGIN_PX + offset, 0.0, rel.WORKSPACE_SIZE))
            states.append([red, red, x_b, x_b])
    relations = [rel.RELATIONS[i % 4] for i in range(len(states))]
    states.append([149.99999999999994, 0.0, 400.0, 400.0])  # right_of: d = 300.00000000000006
    relations.append("right_of")
    native = _native(len(states), preset="paper")
    observations, infos = native.reset(seed=0, options={"relation": relations, "state": states})
    for i, (state, relation) in enumerate(zip(states, relations, strict=True)):
        observation, info = make_env("paper").reset(seed=i, options={"relation": relation, "state": state})
        _assert_row((observations, infos), (observation, info), i, f"{relation} {state}")
    assert infos["optimal_steps"][-1] == 3 and infos["distance"][-1] > 300.0


def test_seeds_lists_none_and_determinism():
    native = _native(3)
    first = native.reset(seed=[5, None, 9])
    assert native.np_random_seed[0] == 5 and native.np_random_seed[2] == 9
    np.testing.assert_array_equal(first[0][2], make_env().reset(seed=9)[0])
    again = native.reset(seed=[5, None, 9])
    np.testing.assert_array_equal(first[0][[0, 2]], again[0][[0, 2]])
    unseeded = _native(3).reset()[0]
    assert not np.array_equal(unseeded, _native(3).reset()[0])


def test_checker_style_contract_spaces_fresh_copies_and_render():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        native = _native(4, render_mode="rgb_array")
        observations, infos = native.reset(seed=2, options={"relation": "right_of"})
    assert native.observation_space.contains(observations)
    observations[:] = -1.0  # the caller's copy: the env must not see it
    actions = native.action_space.sample()
    stepped, rewards, terminated, truncated, infos = native.step(actions)
    assert native.observation_space.contains(stepped)
    assert rewards.dtype == np.float64 and terminated.dtype == truncated.dtype == np.bool_
    assert all(infos[f"_{key}"].all() for key in infos if not key.startswith("_"))
    single = make_env(render_mode="rgb_array")
    single.reset(seed=3, options={"relation": "right_of"})
    np.testing.assert_array_equal(stepped[1], single.step(actions[1])[0])
    frames = native.render()
    assert len(frames) == 4 and frames[1].shape == (400, 400, 3)
    np.testing.assert_array_equal(frames[1], single.render())


@pytest.mark.parametrize("actions", [np.zeros((4, 3)), np.zeros((5, 2)), np.zeros(2), "left", None,
                                     [[0.0, 0.0]] * 3 + [[np.nan, 0.0]], [[0.0, np.inf]] * 4])
def test_bad_actions_are_refused_with_the_single_envs_error_and_change_nothing(actions):
    native = _native(4)
    observations, _ = native.reset(seed=3)
    with pytest.raises(ConfigError, match="actions must be"):
        native.step(actions)
    with pytest.raises(ConfigError, match="action must be"):  # the single env's class for the same mistake
        make_env().unwrapped.step([np.nan, 0.0])
    np.testing.assert_array_equal(native.step(np.zeros((4, 2)))[0], observations)


def test_step_before_reset_is_a_clear_error():
    with pytest.raises(ConfigError, match="reset"):
        PlanarRelationVectorEnv(num_envs=2).step(np.zeros((2, 2)))


@pytest.mark.parametrize("seed, options", [
    (0, {"relation": "behind"}), (0, {"state": [1, 2, 3]}), (-1, None), (0, {"relaton": "above"}),
    (0, {"instruction": 5}),
])
def test_bad_reset_options_raise_the_single_envs_error_and_leave_the_env_usable(seed, options):
    with pytest.raises(ConfigError) as single_error:
        make_env().reset(seed=seed, options=options)
    native = _native(3)
    native.reset(seed=1)
    before = native.step(np.zeros((3, 2)))[0]
    with pytest.raises(type(single_error.value), match=re.escape(str(single_error.value))):
        native.reset(seed=seed, options=options)
    np.testing.assert_array_equal(native.step(np.zeros((3, 2)))[0], before)


@pytest.mark.parametrize("options, message", [
    ({"relation": ["above", "below"]}, "one per env"),
    ({"reset_mask": [True, False, True]}, "reset_mask"),
    ({"reset_mask": np.zeros(3, dtype=bool)}, "at least one"),
])
def test_bad_vector_options_are_clear_errors(options, message):
    with pytest.raises(ConfigError, match=message):
        _native(3).reset(seed=0, options=options)
    with pytest.raises(ConfigError, match="seed must be"):
        _native(3).reset(seed=[1, 2])


@pytest.mark.parametrize("kwargs, message", [
    ({"preset": "uniform"}, "unknown preset"), ({"delta_max": 0.0}, "delta_max"),
    ({"render_mode": "human"}, "render_mode"), ({"autoreset_mode": "Sometimes"}, "autoreset_mode"),
    ({"max_episode_steps": 0}, "max_episode_steps"),
])
def test_bad_configuration_is_a_clear_error(kwargs, message):
    with pytest.raises(ConfigError, match=message):
        _native(2, **kwargs)


def test_make_vector_env_passes_the_horizon_and_bound():
    native = make_vector_env(2, horizon=7, bounded=False)
    assert native.max_episode_steps == 7 and native.action_scale == rel.WORKSPACE_SIZE
    with pytest.raises(ConfigError, match="horizon"):
        make_vector_env(2, horizon=0)


def test_sync_vector_env_of_make_env_copies_is_the_reference_used_above():
    """The make_vec "sync" reference equals a hand-built SyncVectorEnv over make_env copies."""
    built = SyncVectorEnv([make_env for _ in range(3)])
    assert_same(built.reset(seed=4), _sync(3).reset(seed=4), "reset")


FLOAT_FIELDS = ("distances", "normalized_distances", "trajectory", "actions")


@pytest.fixture(scope="module")
def dl_rows():
    """~50 sequential DL-only rows: every relation on the benchmark preset, and paper starts that are already
    satisfied (0 steps) or infeasible (run to the horizon)."""
    from nesyctl.policies import make_policy
    from nesyctl.rollout import run_episode

    policy = make_policy("dl")
    cases = [("benchmark", seed, {"relation": rel.RELATIONS[seed % 4]}) for seed in range(40)]
    cases += [("paper", seed, {"relation": "right_of", "instruction": f"phrasing {seed}"}) for seed in range(12)]
    envs = {preset: make_env(preset) for preset in ("benchmark", "paper")}
    rows = [run_episode(envs[preset], policy, seed=seed, options=options).as_dict()
            for preset, seed, options in cases]
    return policy.controller, cases, rows


def _batched_rows(controller, cases, exact):
    from nesyctl.vector_rollout import run_dl_episodes

    rows = []
    for preset in ("benchmark", "paper"):
        mine = [(seed, options) for p, seed, options in cases if p == preset]
        records = run_dl_episodes(controller, [seed for seed, _ in mine], [options for _, options in mine],
                                  preset=preset, num_envs=8, exact=exact)
        rows += [record.as_dict() for record in records]
    return rows


def test_batched_dl_evaluation_with_exact_forward_gives_the_sequential_rows_bit_for_bit(dl_rows):
    controller, cases, expected = dl_rows
    got = _batched_rows(controller, cases, exact=True)
    assert len(got) == len(expected) == 52
    assert any(row["steps"] == 0 for row in expected) and any(not row["feasible"] for row in expected)
    for row, reference in zip(got, expected, strict=True):
        assert {k: v for k, v in row.items() if k != "wall_ms"} == {k: v for k, v in reference.items()
                                                                    if k != "wall_ms"}
        assert type(row["optimal_steps"]) is type(reference["optimal_steps"])


def test_batched_dl_evaluation_matches_the_sequential_rows_up_to_float32_rounding(dl_rows):
    """One batched forward sums in another order than the one-row forward: every discrete field is the same and
    every float within 1e-3 px (measured: at most 1.4e-4 px over 4,000 episodes)."""
    controller, cases, expected = dl_rows
    got = _batched_rows(controller, cases, exact=False)
    for row, reference in zip(got, expected, strict=True):
        same = {k for k in reference if k not in (*FLOAT_FIELDS, "wall_ms")}
        assert {k: row[k] for k in same} == {k: reference[k] for k in same}
        for key in FLOAT_FIELDS:
            np.testing.assert_allclose(np.array(row[key]), np.array(reference[key]), rtol=0, atol=1e-3, err_msg=key)


def test_batched_dl_evaluation_refuses_mismatched_options():
    from nesyctl.controller import load_controller
    from nesyctl.vector_rollout import run_dl_episodes

    with pytest.raises(ConfigError, match="one per seed"):
        run_dl_episodes(load_controller(), [1, 2, 3], [{"relation": "above"}] * 2)
    assert run_dl_episodes(load_controller(), []) == []
