"""Perception from the camera image: sub-px error on clean renders, graceful on noisy ones, exact on discs cut
by the image edge or partly hidden, a clear error (or the documented fallback) for a hidden marker, and the
closed loop from pixels."""

from __future__ import annotations

import numpy as np
import pytest

from nesyctl import relations as rel
from nesyctl.env import make_env
from nesyctl.perception import MarkerNotVisibleError, MarkerPerception, PerceptionConfig
from nesyctl.policies import make_policy
from nesyctl.policies.sensing import SensingPolicy
from nesyctl.rollout import run_episode
from nesyctl.wrappers import SensorConfig, camera_image


def _errors(states: np.ndarray, blur: float = 0.0, pixel_noise: float = 0.0) -> np.ndarray:
    """Euclidean error (workspace px) of each marker in each state's camera image."""
    rng = np.random.default_rng(0)
    perception = MarkerPerception()
    errors = []
    for state in states:
        found = perception.detect(camera_image(state, rel.WORKSPACE_SIZE, blur, pixel_noise, rng)).state
        errors += [np.hypot(*(found[:2] - state[:2])), np.hypot(*(found[2:] - state[2:]))]
    return np.array(errors)


@pytest.fixture(scope="module")
def states() -> np.ndarray:
    return np.random.default_rng(1).uniform(0.0, rel.WORKSPACE_SIZE, size=(150, 4))


def test_clean_renders_give_sub_pixel_positions(states):
    errors = _errors(states)
    assert np.median(errors) <= 1.0 and np.percentile(errors, 95) < 1.0 and errors.max() < 3.0


def test_noisy_blurred_renders_stay_within_a_few_px(states):
    errors = _errors(states, blur=1.0, pixel_noise=20.0)
    assert not np.isnan(errors).any()
    assert np.median(errors) < 1.0 and np.percentile(errors, 95) < 3.0


def test_discs_cut_by_the_edge_or_partly_hidden_are_located_by_a_circle_fit():
    perception = MarkerPerception()
    cut = np.array([0.0, 400.0, 790.0, 5.0])  # red on the left edge, blue in the bottom-right corner region
    detection = perception.detect(camera_image(cut, rel.WORKSPACE_SIZE))
    assert detection.fitted == (True, True)
    np.testing.assert_allclose(detection.state, cut, atol=1.5)  # a centroid would be ~6 px inside the frame
    overlap = np.array([400.0, 400.0, 415.0, 400.0])  # red drawn over half of blue
    detection = perception.detect(camera_image(overlap, rel.WORKSPACE_SIZE))
    assert detection.fitted[1]
    np.testing.assert_allclose(detection.state, overlap, atol=1.5)


def test_a_hidden_marker_raises_a_clear_error_or_falls_back_to_its_last_sighting():
    perception = MarkerPerception()
    hidden = np.array([300.0, 300.0, 300.0, 300.0])  # blue exactly under red
    image = camera_image(hidden, rel.WORKSPACE_SIZE)
    assert perception.detect(image).visible == (True, False)
    with pytest.raises(MarkerNotVisibleError, match="blue marker is not visible .* not seen earlier"):
        perception.locate(image)
    perception.locate(camera_image(np.array([200.0, 300.0, 300.0, 300.0]), rel.WORKSPACE_SIZE))
    located = perception.locate(image)  # blue was seen before: its last position stands in (blue never moves)
    np.testing.assert_allclose(located, hidden, atol=1.0)
    strict = MarkerPerception(PerceptionConfig(fallback="error"))
    strict.locate(camera_image(np.array([200.0, 300.0, 300.0, 300.0]), rel.WORKSPACE_SIZE))
    with pytest.raises(MarkerNotVisibleError):
        strict.locate(image)


def test_the_closed_loop_holds_still_until_it_has_seen_both_markers():
    env = SensorConfig(obs="pixels").apply(make_env())
    agent = SensingPolicy(make_policy("dl"), perception=MarkerPerception())
    record = run_episode(env, agent, seed=0, options={"relation": "right_of", "state": [300, 300, 300, 300]})
    assert agent.perception_failures == record.steps == 20 and not record.success  # blue is never visible
    assert record.actions == [[0.0, 0.0]] * 20


@pytest.mark.slow
@pytest.mark.parametrize("filter_name", ["none", "kalman"])
def test_dl_from_pixels_solves_every_episode_near_the_optimal_bound(filter_name):
    from nesyctl.estimation import make_estimator
    from nesyctl.metrics import summarize

    sensor = SensorConfig(obs="pixels")
    env = sensor.apply(make_env())
    agent = SensingPolicy(make_policy("dl"), MarkerPerception(), make_estimator(filter_name, sensor.measurement_std()))
    records = [run_episode(env, agent, seed=seed, options={"relation": rel.RELATIONS[seed % 4]}).as_dict()
               for seed in range(40)]
    summary = summarize(records)
    assert summary["success_rate"] == 1.0
    assert summary["mean_steps"] <= 1.05 * summary["mean_optimal_steps"]
