"""Perception error from the camera image, in workspace px, on clean and noisy renders.

    python benchmarks/bench_perception.py [--episodes 2000]

The states are the start states of the first N benchmark episodes (relation i mod 4, seed i), the same starts
every DL benchmark uses, plus, as a hard case, each start with red moved to overlap blue. For each image
condition (clean; blur; pixel noise with 1 px blur) it prints the median, p95 and max Euclidean error of each
marker's estimated centre (1 image px = 2 workspace px), how many markers went unseen, and the time per image.
Prints figures, asserts nothing.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from nesyctl.env import make_env
from nesyctl.perception import MarkerPerception
from nesyctl.relations import RELATIONS, WORKSPACE_SIZE
from nesyctl.wrappers import camera_image

CONDITIONS = ((0.0, 0.0), (1.0, 0.0), (1.0, 10.0), (1.0, 20.0), (1.0, 40.0), (1.0, 80.0), (1.0, 120.0))
OVERLAP_PX = 20.0  # red this far from blue: the discs (radius 14 px) overlap


def start_states(episodes: int) -> np.ndarray:
    env = make_env()
    return np.array([env.reset(seed=i, options={"relation": RELATIONS[i % 4]})[0] for i in range(episodes)])


def measure(states: np.ndarray, blur: float, pixel_noise: float, seed: int = 0) -> dict[str, float]:
    rng = np.random.default_rng(seed)
    perception = MarkerPerception()
    errors, started = [], time.perf_counter()
    for state in states:
        found = perception.detect(camera_image(state, WORKSPACE_SIZE, blur, pixel_noise, rng)).state
        errors += [np.hypot(*(found[:2] - state[:2])), np.hypot(*(found[2:] - state[2:]))]
    errors = np.array(errors)
    seen = errors[~np.isnan(errors)]
    return {"median": float(np.median(seen)), "p95": float(np.percentile(seen, 95)), "max": float(seen.max()),
            "unseen": int(np.isnan(errors).sum()), "markers": errors.size,
            "ms": 1000 * (time.perf_counter() - started) / len(states)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--episodes", type=int, default=2000)
    args = parser.parse_args()
    states = start_states(args.episodes)
    angle = np.random.default_rng(1).uniform(0, 2 * np.pi, len(states))
    overlapping = states.copy()
    overlapping[:, 0] = np.clip(states[:, 2] + OVERLAP_PX * np.cos(angle), 0, WORKSPACE_SIZE)
    overlapping[:, 1] = np.clip(states[:, 3] + OVERLAP_PX * np.sin(angle), 0, WORKSPACE_SIZE)
    print(f"machine: {os.cpu_count()} cores; {len(states)} benchmark start states, errors in workspace px")
    for name, group in (("starts", states), (f"red {OVERLAP_PX:g} px from blue", overlapping)):
        print(f"\n{name}:")
        print(f"{'blur':>5s} {'pixel noise':>11s} {'median':>7s} {'p95':>6s} {'max':>6s} {'unseen':>9s} {'ms/img':>7s}")
        for blur, noise in CONDITIONS:
            m = measure(group, blur, noise)
            print(f"{blur:5.1f} {noise:11.0f} {m['median']:7.3f} {m['p95']:6.3f} {m['max']:6.2f} "
                  f"{m['unseen']:4d}/{m['markers']:<4d} {m['ms']:7.1f}")


if __name__ == "__main__":
    main()
