"""The delta controller: targets (Eq. 21-23 with the two corrections), bounded output, training, checkpoints."""

import numpy as np
import pytest
import torch

from nesyctl.controller import DEFAULT_CHECKPOINT, load_controller, save_controller
from nesyctl.controller import checkpoint as ckpt
from nesyctl.controller.data import OVERSHOOT_PX, make_dataset, target_displacement
from nesyctl.controller.model import ControllerConfig, DeltaController, encode
from nesyctl.controller.train import TrainConfig, train_controller
from nesyctl.errors import CheckpointError, ConfigError
from nesyctl.relations import RELATIONS


def test_targets_follow_the_worked_example_of_the_data_docstring():
    states = np.array([[300.0, 0, 420.0, 0], [400.0, 0, 420.0, 0], [480.0, 0, 420.0, 0]])
    targets = target_displacement(states, np.zeros(3, dtype=int), alpha=1.0, delta_max=100.0)
    np.testing.assert_allclose(targets, [[100.0, 0], [70.0 + OVERSHOOT_PX, 0], [0, 0]])


@pytest.mark.parametrize("relation", RELATIONS)
def test_targets_point_towards_the_goal_and_respect_the_bound(relation):
    data = make_dataset(2000, seed=1, alpha=1.0, delta_max=100.0)
    rows = data.relation_index == RELATIONS.index(relation)
    axis = 0 if relation in ("right_of", "left_of") else 1
    sign = 1.0 if relation in ("right_of", "below") else -1.0
    assert np.all(np.abs(data.targets) <= 100.0)
    assert np.all(data.targets[rows, 1 - axis] == 0.0)
    assert np.all(sign * data.targets[rows, axis] >= 0.0) and np.any(data.targets[rows, axis] != 0.0)


def test_near_goal_samples_land_near_the_goal_line():
    data = make_dataset(4000, seed=2, alpha=1.0, delta_max=100.0, near_goal_fraction=1.0)
    unsaturated = (np.abs(data.targets).max(axis=1) < 100.0).mean()
    assert unsaturated > 0.5  # uniform data has about 0.1 of its samples in this region


def test_encodings_have_the_paper_dimensions():
    state = np.array([[400.0, 200.0, 800.0, 0.0]])
    onehot = encode(state, ["above"], ControllerConfig(encoding="onehot"))
    scalar = encode(state, ["above"], ControllerConfig(encoding="scalar"))
    np.testing.assert_allclose(onehot, [[0.5, 0.25, 1.0, 0.0, 0, 0, 1, 0]])
    np.testing.assert_allclose(scalar, [[0.5, 0.25, 1.0, 0.0, 2 / 3]], rtol=1e-6)


def test_output_is_bounded_by_delta_max_even_for_extreme_inputs():
    model = DeltaController(ControllerConfig(hidden_sizes=(8,), delta_max=30.0))
    with torch.no_grad():
        out = model(torch.full((5, 8), 1e4))
    assert torch.all(out.abs() <= 30.0)


def test_training_is_deterministic_and_learns():
    config = ControllerConfig(hidden_sizes=(32,))
    small = TrainConfig(samples=4096, epochs=3, batch_size=512)
    first, second = train_controller(config, small), train_controller(config, small)
    for a, b in zip(first.model.state_dict().values(), second.model.state_dict().values(), strict=True):
        torch.testing.assert_close(a, b, rtol=0, atol=0)
    untrained = DeltaController(config)
    from nesyctl.controller.train import validation_error

    assert first.validation_mae_px < validation_error(untrained, seed=1)


def test_bad_training_config_is_refused():
    with pytest.raises(ConfigError, match="alpha"):
        TrainConfig(alpha=1.5)
    with pytest.raises(ConfigError, match="encoding"):
        ControllerConfig(encoding="binary")


def test_checkpoint_round_trip_is_byte_stable(tmp_path):
    model = DeltaController(ControllerConfig(hidden_sizes=(16, 16), delta_max=40.0))
    a = save_controller(model, tmp_path / "a.npz")
    b = save_controller(model, tmp_path / "b.ckpt")
    assert a.read_bytes() == b.read_bytes()
    loaded = load_controller(b)
    assert loaded.config.hidden_sizes == (16, 16) and loaded.config.delta_max == 40.0
    state = np.array([100.0, 100.0, 500.0, 500.0])
    np.testing.assert_allclose(loaded.predict(state, "below"), model.predict(state, "below"))


def test_missing_corrupt_and_mismatched_checkpoints_are_clear_errors(tmp_path):
    with pytest.raises(CheckpointError, match="not found: .*nesyctl train"):
        load_controller(tmp_path / "nope.npz")
    corrupt = tmp_path / "corrupt.npz"
    corrupt.write_bytes(b"\x00garbage" * 10)
    with pytest.raises(CheckpointError, match="corrupt"):
        load_controller(corrupt)
    truncated = tmp_path / "truncated.npz"
    truncated.write_bytes(DEFAULT_CHECKPOINT.read_bytes()[:3000])
    with pytest.raises(CheckpointError, match="corrupt"):
        load_controller(truncated)
    with pytest.raises(CheckpointError, match="delta_max"):
        load_controller(None, expect_delta_max=55.0)
    tampered = tmp_path / "tampered.npz"
    model = DeltaController(ControllerConfig(hidden_sizes=(16,)))
    save_controller(model, tampered)
    header, arrays = ckpt._read(tampered)
    header["config"]["hidden_sizes"] = [32]
    np.savez(tampered.with_suffix(".x.npz"), header=np.array(__import__("json").dumps(header)), **arrays)
    with pytest.raises(CheckpointError, match="does not match"):
        load_controller(tampered.with_suffix(".x.npz"))


def test_pickled_payloads_are_never_executed(tmp_path):
    path = tmp_path / "pickled.npz"
    np.savez(path, header=np.array([{"format": ckpt.FORMAT}], dtype=object))
    with pytest.raises(CheckpointError, match="corrupt"):
        load_controller(path)


def test_shipped_checkpoint_loads_with_its_training_metadata():
    header = ckpt.read_header(DEFAULT_CHECKPOINT)
    assert header["config"]["delta_max"] == 100.0
    assert header["metadata"]["train_config"]["seed"] == 0
