"""The paper's evaluation metrics (Sec. 4.1.5) over episode records, plus the uncertainty it leaves out.

An episode record is the dict of ``EpisodeRecord.as_dict()`` (``success``, ``steps``, ``optimal_steps``,
``normalized_distances``, ``llm_calls``, ...). Everything here is numpy and pure: no files, no printing.

- success rate SR (Eq. 31) with a Wilson 95 % score interval, which stays inside [0, 1] and is honest at
  N = 20 where the normal approximation is not;
- average steps AS (Eq. 32): the mean termination step over *successful* episodes only, so a method that
  fails often can still have a small AS - read it beside SR;
- the normalized distance-to-goal curve d_bar_t (Eq. 30) padded to the horizon, with mean and spread;
- relative improvement of LLM+DL over LLM-only: delta SR, step reduction rho, speedup sigma (Sec. 4.1.5);
- the ablation deltas delta_symbolic and delta_neural (Sec. 4.2.1).

Undefined quantities (AS with no success, a speedup against an AS of 0) are ``nan``, never a made-up number.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

import numpy as np

Z_95 = 1.959963984540054  # two-sided 95 % standard-normal quantile, for the Wilson interval
PERCENT = 100.0

Record = Mapping[str, Any]


def wilson_interval(successes: int, trials: int, z: float = Z_95) -> tuple[float, float]:
    """Wilson score interval for a binomial proportion; (nan, nan) when there are no trials."""
    if trials <= 0:
        return (math.nan, math.nan)
    if not 0 <= successes <= trials:
        raise ValueError(f"successes={successes} must lie in [0, trials={trials}]")
    proportion = successes / trials
    z2 = z * z
    denominator = 1.0 + z2 / trials
    centre = (proportion + z2 / (2 * trials)) / denominator
    spread = proportion * (1 - proportion) / trials + z2 / (4 * trials * trials)
    half_width = z * math.sqrt(spread) / denominator
    low = 0.0 if successes == 0 else max(0.0, centre - half_width)  # exact ends: float error leaves ~1e-17
    high = 1.0 if successes == trials else min(1.0, centre + half_width)
    return (low, high)


def mean_std(values: Iterable[float]) -> tuple[float, float]:
    """Mean and sample std (ddof=1, as the paper's Table 2), ignoring nan; the std of one value is 0."""
    array = np.asarray([v for v in values if v is not None], dtype=float)
    array = array[~np.isnan(array)]
    if array.size == 0:
        return (math.nan, math.nan)
    std = float(np.std(array, ddof=1)) if array.size > 1 else 0.0
    return (float(np.mean(array)), std)


def _mean(values: Sequence[float]) -> float:
    return float(np.mean(values)) if len(values) else math.nan


def success_rate(records: Sequence[Record]) -> float:
    """SR, paper Eq. 31: the fraction of episodes whose goal held at some t <= T."""
    return _mean([1.0 if r["success"] else 0.0 for r in records])


def success_ci95(records: Sequence[Record]) -> tuple[float, float]:
    return wilson_interval(sum(1 for r in records if r["success"]), len(records))


def average_steps(records: Sequence[Record]) -> float:
    """AS, paper Eq. 32: mean termination step t* over successful episodes only (nan if none succeeded)."""
    return _mean([float(r["steps"]) for r in records if r["success"]])


def mean_steps(records: Sequence[Record]) -> float:
    """Mean steps over all episodes (a failure counts its full horizon): the cost a user actually pays."""
    return _mean([float(r["steps"]) for r in records])


def mean_optimal_steps(records: Sequence[Record]) -> float:
    """Mean of the optimal bound ceil(d(s_0) / delta_max) over feasible episodes."""
    return _mean([float(r["optimal_steps"]) for r in records if r.get("optimal_steps") is not None])


def steps_over_optimal(records: Sequence[Record]) -> float:
    """Mean of steps / optimal_steps over successful episodes that needed a step (1.0 = optimal)."""
    ratios = [r["steps"] / r["optimal_steps"] for r in records
              if r["success"] and r.get("optimal_steps")]
    return _mean(ratios)


def padded_curves(records: Sequence[Record], horizon: int | None = None,
                  key: str = "normalized_distances") -> np.ndarray:
    """(N, horizon + 1) array of per-step curves; an episode that ended early keeps its final value.

    ``horizon`` defaults to the longest curve's length minus one.
    """
    curves = [list(r[key]) for r in records if len(r[key])]
    if not curves:
        return np.zeros((0, (horizon or 0) + 1))
    length = (horizon if horizon is not None else max(len(c) - 1 for c in curves)) + 1
    padded = np.empty((len(curves), length))
    for row, curve in zip(padded, curves, strict=True):
        values = np.asarray(curve[:length], dtype=float)
        row[: values.size] = values
        row[values.size:] = values[-1]
    return padded


def curve_mean_std(records: Sequence[Record], horizon: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Mean and (population) std of the padded normalized distance-to-goal curves over t = 0..T."""
    curves = padded_curves(records, horizon)
    if curves.shape[0] == 0:
        return np.full(curves.shape[1], np.nan), np.full(curves.shape[1], np.nan)
    return curves.mean(axis=0), curves.std(axis=0)


def delta_success(sr_llm_dl: float, sr_llm_only: float) -> float:
    """Delta SR = SR_LLM+DL - SR_LLM-only, paper Sec. 4.1.5."""
    return sr_llm_dl - sr_llm_only


def step_reduction(as_llm_only: float, as_llm_dl: float) -> float:
    """rho = (AS_LLM-only - AS_LLM+DL) / AS_LLM-only x 100 %, paper Sec. 4.1.5 (nan if AS_LLM-only is 0)."""
    if not as_llm_only or math.isnan(as_llm_only) or math.isnan(as_llm_dl):
        return math.nan
    return (as_llm_only - as_llm_dl) / as_llm_only * PERCENT


def speedup(as_llm_only: float, as_llm_dl: float) -> float:
    """sigma = AS_LLM-only / AS_LLM+DL, paper Sec. 4.1.5 (nan if AS_LLM+DL is 0 or either is nan)."""
    if not as_llm_dl or math.isnan(as_llm_dl) or math.isnan(as_llm_only):
        return math.nan
    return as_llm_only / as_llm_dl


def relative_improvement(llm_dl: Sequence[Record], llm_only: Sequence[Record]) -> dict[str, float]:
    """Delta SR, rho (%) and sigma of one LLM+DL cell over the LLM-only cell of the same model and task.

    ``speedup_all_episodes`` is sigma from the mean steps over *all* episodes (failures count T): the paper's
    sigma uses AS, which counts successful episodes only.
    """
    as_dl, as_only = average_steps(llm_dl), average_steps(llm_only)
    return {
        "delta_success": delta_success(success_rate(llm_dl), success_rate(llm_only)),
        "step_reduction": step_reduction(as_only, as_dl),
        "speedup": speedup(as_only, as_dl),
        "speedup_all_episodes": speedup(mean_steps(llm_only), mean_steps(llm_dl)),
    }


def ablation(sr_llm_dl: float, sr_dl_only: float, sr_llm_only: float) -> dict[str, float]:
    """Delta_symbolic = SR_LLM+DL - SR_DL-only, Delta_neural = SR_LLM+DL - SR_LLM-only (paper Sec. 4.2.1)."""
    return {"delta_symbolic": sr_llm_dl - sr_dl_only, "delta_neural": sr_llm_dl - sr_llm_only}


def summarize(records: Sequence[Record]) -> dict[str, Any]:
    """Every scalar metric of a group of episodes (one cell, or whatever the caller pools)."""
    decision_ms = [ms for r in records for ms in r.get("decision_ms", [])]
    lo, hi = success_ci95(records)
    return {
        "episodes": len(records),
        "successes": sum(1 for r in records if r["success"]),
        "success_rate": success_rate(records),
        "success_ci95": [lo, hi],
        "avg_steps": average_steps(records),
        "avg_steps_std": mean_std(float(r["steps"]) for r in records if r["success"])[1],
        "mean_steps": mean_steps(records),
        "mean_optimal_steps": mean_optimal_steps(records),
        "steps_over_optimal": steps_over_optimal(records),
        "feasible_episodes": sum(1 for r in records if r.get("feasible", True)),
        "llm_calls_per_episode": _mean([float(r.get("llm_calls", 0)) for r in records]),
        "invalid_llm_outputs": int(sum(int(r.get("invalid_llm_outputs", 0)) for r in records)),
        "mean_decision_ms": _mean(decision_ms),
        "mean_wall_ms": _mean([float(r.get("wall_ms", 0.0)) for r in records]),
    }
