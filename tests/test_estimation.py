"""The Kalman estimator: it reduces the error of noisy readings along a trajectory with known moves, skips
stale frames, updates with the visible marker alone, and the termination bit keeps the loop from stalling."""

from __future__ import annotations

import numpy as np
import pytest

from nesyctl import relations as rel
from nesyctl.env import make_env
from nesyctl.errors import ConfigError
from nesyctl.estimation import KalmanConfig, KalmanEstimator, make_estimator
from nesyctl.metrics import summarize
from nesyctl.policies import make_policy
from nesyctl.policies.sensing import SensingPolicy, estimation_errors
from nesyctl.rollout import run_episode
from nesyctl.wrappers import SensorConfig

SIGMA = 10.0


def _noisy_trajectory(seed: int, steps: int = 12):
    """A red marker moved by known commands (hitting the wall once), a static blue one, readings with noise."""
    rng = np.random.default_rng(seed)
    state = np.array([300.0, 760.0, 500.0, 420.0])
    moves = [np.array([60.0, 40.0])] * steps  # y runs into the 800 px wall after one step and is clipped
    truths, readings = [], []
    for move in moves:
        truths.append(state.copy())
        readings.append(state + rng.normal(0.0, SIGMA, size=4))
        state[:2] = np.clip(state[:2] + move, 0.0, rel.WORKSPACE_SIZE)
    return np.array(truths), np.array(readings), moves


def test_the_filter_reduces_the_error_of_a_noisy_trajectory():
    raw_errors, filtered_errors = [], []
    for seed in range(30):
        truths, readings, moves = _noisy_trajectory(seed)
        estimator = KalmanEstimator(KalmanConfig(measurement_std=SIGMA))
        for truth, reading, move in zip(truths, readings, moves, strict=True):
            estimate = estimator.update(reading)
            raw_errors.append(np.abs(reading - truth))
            filtered_errors.append(np.abs(estimate - truth))
            estimator.predict(move)
    raw, filtered = np.mean(raw_errors), np.mean(filtered_errors)
    assert filtered < 0.6 * raw  # 12 readings of a static blue marker average to sigma / sqrt(12)
    late = np.mean(np.array(filtered_errors).reshape(30, 12, 4)[:, -4:], axis=(0, 1))
    assert np.all(late < 0.45 * SIGMA * np.sqrt(2 / np.pi))  # the last steps are far below one reading's error


def test_a_repeated_reading_is_skipped_as_a_dropped_frame():
    estimator = KalmanEstimator(KalmanConfig(measurement_std=SIGMA))
    estimator.update(np.array([100.0, 100.0, 400.0, 400.0]))
    estimator.predict(np.array([50.0, 0.0]))
    stale = estimator.update(np.array([100.0, 100.0, 400.0, 400.0]))  # the camera sent the old frame again
    assert estimator.skipped == 1
    assert stale[0] == pytest.approx(150.0)  # the commanded move is kept, not pulled back by the stale frame


def test_a_hidden_marker_is_left_out_of_the_update():
    estimator = KalmanEstimator(KalmanConfig(measurement_std=SIGMA))
    estimator.update(np.array([100.0, 100.0, 400.0, 400.0]))
    estimate = estimator.update(np.array([130.0, 100.0, np.nan, np.nan]))
    assert estimate[0] > 100.0 and estimate[2:].tolist() == pytest.approx([400.0, 400.0])
    with pytest.raises(ConfigError, match="both markers"):
        KalmanEstimator().update(np.array([1.0, 2.0, np.nan, np.nan]))


def test_the_termination_bit_moves_a_satisfied_estimate_to_the_unsatisfied_side_unless_it_is_implausible():
    estimator = KalmanEstimator(KalmanConfig(measurement_std=SIGMA))
    estimator.update(np.array([452.0, 300.0, 400.0, 300.0]))  # right_of seems to hold by 2 px
    estimate = estimator.not_satisfied("right_of")
    assert estimate[0] - estimate[2] < rel.MARGIN_PX and estimator.constrained == 1
    far = KalmanEstimator(KalmanConfig(measurement_std=SIGMA))
    far.update(np.array([700.0, 300.0, 400.0, 300.0]))  # holds by 250 px: that cannot have been the goal
    assert far.not_satisfied("right_of")[0] == pytest.approx(700.0) and far.constrained == 0


def _closed_loop(filter_name: str, episodes: int = 120) -> tuple[dict, dict]:
    sensor = SensorConfig(noise=SIGMA)
    env = sensor.apply(make_env())
    agent = SensingPolicy(make_policy("dl"), estimator=make_estimator(filter_name, sensor.measurement_std()))
    records, errors = [], []
    for seed in range(episodes):
        record = run_episode(env, agent, seed=seed, options={"relation": rel.RELATIONS[seed % 4]}).as_dict()
        records.append(record)
        errors.append(estimation_errors(agent, record["start_state"], record["trajectory"]))
    mean_errors = {key: float(np.mean([e[key] for e in errors])) for key in errors[0]}
    return summarize(records), mean_errors


@pytest.mark.slow
def test_in_the_closed_loop_the_filter_acts_on_better_estimates_and_never_stalls():
    none, raw = _closed_loop("none")
    kalman, filtered = _closed_loop("kalman")
    assert kalman["success_rate"] == 1.0 and none["success_rate"] == 1.0
    assert filtered["estimate_error_px"] < 0.8 * filtered["reading_error_px"]
    assert raw["estimate_error_px"] == raw["reading_error_px"]
    assert kalman["mean_steps"] < none["mean_steps"]


@pytest.mark.slow
def test_without_the_termination_bit_the_filtered_loop_stalls_short_of_the_goal():
    plain, _ = _closed_loop("kalman-plain")
    kalman, _ = _closed_loop("kalman")
    assert plain["mean_steps"] > kalman["mean_steps"] + 1.0  # the certainty-equivalence trap
