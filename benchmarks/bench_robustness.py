"""The robustness targets: DL-only from pixels, and DL-only and LLM+DL under sigma = 10 px with the filter.

    python benchmarks/bench_robustness.py [--episodes 2000] [--llm-episodes 200] [--skip-llm]

Episode i has seed i and relation i mod 4 (the benchmark preset, the same starts as bench_dl.py). For each
setting it prints the success rate with its Wilson 95 % interval, mean steps against the mean optimal bound,
the mean marker error of the readings and of the estimates the policy acted on, and the time per episode.
The filter rows compare no filter, the plain Kalman filter (kalman-plain) and the default estimator (kalman:
the same filter told that the episode has not ended). Prints figures, asserts nothing.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from nesyctl.env import make_env
from nesyctl.metrics import summarize
from nesyctl.policies.robust import make_robust_policy
from nesyctl.policies.sensing import estimation_errors
from nesyctl.relations import RELATIONS
from nesyctl.rollout import run_episode
from nesyctl.wrappers import SensorConfig


def measure(method: str, sensor: SensorConfig, filter_name: str, episodes: int) -> str:
    agent, _ = make_robust_policy(method, sensor=sensor, filter=filter_name)
    env = sensor.apply(make_env(bounded=agent.bounded))
    records, errors, started = [], [], time.perf_counter()
    for seed in range(episodes):
        record = run_episode(env, agent, seed=seed, options={"relation": RELATIONS[seed % 4]}).as_dict()
        records.append(record)
        errors.append(estimation_errors(agent, record["start_state"], record["trajectory"]))
    seconds = time.perf_counter() - started
    s = summarize(records)
    reading = np.nanmean([e["reading_error_px"] for e in errors])
    estimate = np.nanmean([e["estimate_error_px"] for e in errors])
    lo, hi = s["success_ci95"]
    return (f"{method:7s} {sensor.obs:6s} noise {sensor.noise:4.0f} {filter_name:12s} n={len(records):5d}  "
            f"SR {s['success_rate']:.4f} [{lo:.4f}, {hi:.4f}]  steps {s['mean_steps']:.3f} / bound "
            f"{s['mean_optimal_steps']:.3f} = {s['mean_steps'] / s['mean_optimal_steps']:.3f}x  "
            f"error reading {reading:5.2f} estimate {estimate:5.2f} px  {1000 * seconds / len(records):6.1f} ms/ep")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--episodes", type=int, default=2000)
    parser.add_argument("--llm-episodes", type=int, default=200)
    parser.add_argument("--skip-llm", action="store_true")
    args = parser.parse_args()
    print(f"machine: {os.cpu_count()} cores")
    print("DL-only from pixels (clean renders):")
    for filter_name in ("none", "kalman"):
        print(measure("dl", SensorConfig(obs="pixels"), filter_name, args.episodes), flush=True)
    print("DL-only, Gaussian noise sigma = 10 px on the state:")
    for filter_name in ("none", "kalman-plain", "kalman"):
        print(measure("dl", SensorConfig(noise=10.0), filter_name, args.episodes), flush=True)
    if not args.skip_llm:
        print("LLM+DL (embedded default model), sigma = 10 px:")
        for filter_name in ("none", "kalman"):
            print(measure("llm+dl", SensorConfig(noise=10.0), filter_name, args.llm_episodes), flush=True)


if __name__ == "__main__":
    main()
