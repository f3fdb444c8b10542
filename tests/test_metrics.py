"""Metrics on cases small enough to check by hand (paper Sec. 4.1.5, Table 2)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from nesyctl import metrics


def episode(success: bool, steps: int, optimal: int | None = 2, curve: list[float] | None = None,
            **extra) -> dict:
    return {"success": success, "steps": steps, "optimal_steps": optimal,
            "normalized_distances": curve if curve is not None else [1.0, 0.0], **extra}


@pytest.mark.parametrize(("successes", "trials", "low", "high"), [
    (7, 10, 0.3968, 0.8922),   # standard textbook value for 7/10
    (0, 10, 0.0, 0.2775),      # no collapse at 0 successes, unlike the normal approximation
    (10, 10, 0.7225, 1.0),
    (14, 20, 0.4810, 0.8545),  # the paper's Table 1 SR 0.70 at N = 20
])
def test_wilson_interval_known_values(successes, trials, low, high):
    lo, hi = metrics.wilson_interval(successes, trials)
    assert lo == pytest.approx(low, abs=1e-4)
    assert hi == pytest.approx(high, abs=1e-4)


def test_wilson_interval_without_trials_is_nan_and_rejects_impossible_counts():
    assert all(math.isnan(v) for v in metrics.wilson_interval(0, 0))
    with pytest.raises(ValueError):
        metrics.wilson_interval(3, 2)


def test_average_steps_counts_successes_only_while_mean_steps_counts_all():
    records = [episode(True, 2), episode(True, 4), episode(False, 20)]
    assert metrics.success_rate(records) == pytest.approx(2 / 3)
    assert metrics.average_steps(records) == pytest.approx(3.0)
    assert metrics.mean_steps(records) == pytest.approx(26 / 3)


def test_average_steps_without_success_is_nan():
    assert math.isnan(metrics.average_steps([episode(False, 20)]))


def test_optimal_bound_and_ratio_skip_infeasible_and_zero_step_episodes():
    records = [episode(True, 4, optimal=2), episode(True, 3, optimal=3), episode(True, 0, optimal=0),
               episode(False, 20, optimal=None)]
    assert metrics.mean_optimal_steps(records) == pytest.approx((2 + 3 + 0) / 3)
    assert metrics.steps_over_optimal(records) == pytest.approx((2.0 + 1.0) / 2)


def test_curves_are_padded_with_the_final_value_up_to_the_horizon():
    records = [episode(True, 2, curve=[1.0, 0.5, 0.0]), episode(False, 4, curve=[1.0, 0.9, 0.8, 0.7, 0.6])]
    curves = metrics.padded_curves(records, horizon=5)
    np.testing.assert_allclose(curves, [[1.0, 0.5, 0.0, 0.0, 0.0, 0.0], [1.0, 0.9, 0.8, 0.7, 0.6, 0.6]])
    mean, std = metrics.curve_mean_std(records, horizon=5)
    np.testing.assert_allclose(mean, [1.0, 0.7, 0.4, 0.35, 0.3, 0.3])
    np.testing.assert_allclose(std, [0.0, 0.2, 0.4, 0.35, 0.3, 0.3])


def test_curve_horizon_defaults_to_the_longest_episode():
    records = [episode(True, 1, curve=[1.0, 0.0]), episode(True, 3, curve=[1.0, 0.6, 0.3, 0.0])]
    assert metrics.padded_curves(records).shape == (2, 4)


def test_relative_improvement_reproduces_the_papers_right_of_row():
    """Table 1's right_of rows give Table 2's first row, 0.10 ± 0.13, 70.4 ± 11.4, 3.82 ± 1.76 (ddof=1)."""
    table1 = {"mistral": (0.70, 3.60, 0.70, 1.15), "phi": (0.60, 4.95, 0.85, 0.85),
              "llama": (0.70, 3.40, 0.75, 1.35)}
    delta, rho, sigma = [], [], []
    for sr_only, as_only, sr_dl, as_dl in table1.values():
        delta.append(metrics.delta_success(sr_dl, sr_only))
        rho.append(metrics.step_reduction(as_only, as_dl))
        sigma.append(metrics.speedup(as_only, as_dl))
    # the paper prints 2 decimals (1 for rho): agree to half a unit of the last printed digit
    for values, mean, std, half_unit in ((delta, 0.10, 0.13, 0.005), (rho, 70.4, 11.4, 0.05),
                                         (sigma, 3.82, 1.76, 0.005)):
        got_mean, got_std = metrics.mean_std(values)
        assert got_mean == pytest.approx(mean, abs=half_unit)
        assert got_std == pytest.approx(std, abs=half_unit)


def test_relative_improvement_from_records():
    llm_dl = [episode(True, 2), episode(True, 2), episode(False, 20)]
    llm_only = [episode(True, 8), episode(False, 20), episode(False, 20)]
    result = metrics.relative_improvement(llm_dl, llm_only)
    assert result["delta_success"] == pytest.approx(1 / 3)
    assert result["step_reduction"] == pytest.approx(75.0)
    assert result["speedup"] == pytest.approx(4.0)


def test_speedup_and_step_reduction_are_nan_when_undefined():
    assert math.isnan(metrics.speedup(4.0, 0.0))
    assert math.isnan(metrics.speedup(math.nan, 2.0))
    assert math.isnan(metrics.step_reduction(0.0, 2.0))


def test_ablation_deltas():
    result = metrics.ablation(sr_llm_dl=0.85, sr_dl_only=0.70, sr_llm_only=0.60)
    assert result["delta_symbolic"] == pytest.approx(0.15)
    assert result["delta_neural"] == pytest.approx(0.25)


def test_mean_std_ignores_nan_and_gives_zero_spread_for_one_value():
    assert metrics.mean_std([2.0, math.nan, 4.0]) == pytest.approx((3.0, math.sqrt(2.0)))
    assert metrics.mean_std([5.0]) == (5.0, 0.0)
    assert all(math.isnan(v) for v in metrics.mean_std([]))


def test_summarize_has_the_fields_the_run_command_prints():
    records = [episode(True, 2, llm_calls=2, invalid_llm_outputs=1, decision_ms=[10.0, 30.0], wall_ms=50.0),
               episode(False, 20, llm_calls=20, invalid_llm_outputs=0, decision_ms=[20.0], wall_ms=150.0)]
    summary = metrics.summarize(records)
    assert summary["episodes"] == 2
    assert summary["success_rate"] == 0.5
    assert summary["success_ci95"] == pytest.approx(list(metrics.wilson_interval(1, 2)))
    assert summary["avg_steps"] == 2.0
    assert summary["mean_steps"] == 11.0
    assert summary["mean_optimal_steps"] == 2.0
    assert summary["steps_over_optimal"] == 1.0
    assert summary["llm_calls_per_episode"] == 11.0
    assert summary["invalid_llm_outputs"] == 1
    assert summary["mean_decision_ms"] == pytest.approx(20.0)
    assert summary["mean_wall_ms"] == 100.0


def test_wilson_interval_ends_are_exact_for_zero_and_all_successes():
    from nesyctl.metrics import wilson_interval

    assert wilson_interval(0, 3)[0] == 0.0 and wilson_interval(3, 3)[1] == 1.0
    lo, hi = wilson_interval(1, 3)
    assert lo <= 1 / 3 <= hi
