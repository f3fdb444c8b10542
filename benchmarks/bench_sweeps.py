"""Sweeps at scale, side by side in one run: decisions per second one by one against one batch, the reproduce
grid one episode at a time against lockstep, and the Ray executor's overhead against the local one.

    python benchmarks/bench_sweeps.py [--episodes 20] [--models gemma3-270m-nesy,smollm2,gemma3-270m]
                                      [--lockstep 32] [--skip-decisions] [--skip-sequential] [--skip-ray]
                                      [--out runs/bench-sweeps]

Each grid runs in a fresh subprocess (`nesyctl reproduce ... --no-report`), so every wall time includes the
model loads, as a user sees them. The two grids are then compared row by row: identical episodes, and of the
decisions made in the same state (steps before the two runs' trajectories part), the share that is identical;
and the success rate of each (method, model). Ray: the quick grid (3 episodes) with --executor ray against the
local executor, both in lockstep. The native vector env against SyncVectorEnv: benchmarks/bench_vector_env.py.
Prints figures, asserts nothing.
"""

from __future__ import annotations

import argparse
import json
import shutil
import subprocess
import sys
import time
from collections import defaultdict
from pathlib import Path

DEFAULT_MODELS = "gemma3-270m-nesy,smollm2,gemma3-270m"


def reproduce(out: Path, models: str, episodes: int, *extra: str) -> float:
    shutil.rmtree(out, ignore_errors=True)
    started = time.perf_counter()
    subprocess.run([sys.executable, "-m", "nesyctl", "reproduce", "--models", models, "--episodes",
                    str(episodes), "--out", str(out), "--no-report", *extra],
                   check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return time.perf_counter() - started


def rows(folder: Path) -> dict[tuple, dict]:
    found = {}
    for line in (folder / "results.jsonl").read_text().splitlines():
        row = json.loads(line)
        found[row["method"], row["model"], row["relation"], row["episode"]] = row
    return found


def compare(first: Path, second: Path) -> None:
    a, b = rows(first), rows(second)
    same_episodes = sum(a[k]["trajectory"] == b[k]["trajectory"] and a[k]["actions"] == b[k]["actions"]
                        for k in a if k in b)
    decisions = defaultdict(lambda: [0, 0])
    success = defaultdict(lambda: [0, 0, 0])
    for key, x in a.items():
        y = b[key]
        method = key[0]
        for t, (ax, ay) in enumerate(zip(x["actions"], y["actions"], strict=False)):
            if x["trajectory"][: t + 1] != y["trajectory"][: t + 1]:
                break
            decisions[method][0] += ax == ay
            decisions[method][1] += 1
        cell = success[method, key[1]]
        cell[0] += x["success"]
        cell[1] += y["success"]
        cell[2] += 1
    print(f"  identical episodes: {same_episodes} of {len(a)}")
    total_same = sum(v[0] for v in decisions.values())
    total = sum(v[1] for v in decisions.values())
    print(f"  identical decisions in the same state: {total_same} of {total} ({total_same / max(total, 1):.1%}); "
          + ", ".join(f"{m} {v[0]}/{v[1]}" for m, v in sorted(decisions.items())))
    for (method, model), (sa, sb, n) in sorted(success.items()):
        print(f"  SR {method:7s} {model:18s} {sa / n:.3f} vs {sb / n:.3f}  (N={n})")


def decisions_per_second(folder: Path, elapsed: float) -> None:
    calls = defaultdict(int)
    for row in rows(folder).values():
        calls[row["method"]] += row.get("llm_calls") or 0
    print("  model calls: " + ", ".join(f"{m} {c}" for m, c in sorted(calls.items()) if c)
          + f"; {sum(calls.values()) / elapsed:.1f} calls/s over the whole run (loads included)")


def decision_rates(models: str, count: int = 20) -> None:
    """Decisions per second, ``count`` at once: one by one against one lockstep batch, for LLM-only (coordinates
    under the grammar) and LLM+DL (label scoring; batched scoring is off by default, measured here)."""
    import random

    from nesyctl.llm import Request, get_backend
    from nesyctl.relations import LABELS
    from nesyctl.symbolic import CoordinateReasoner, RelationReasoner
    from nesyctl.symbolic.prompt import coordinate_prompt, relation_prompt, specialized_relation_prompt
    from nesyctl.symbolic.schema import coordinate_grammar

    rng = random.Random(0)
    states = [[rng.randint(0, 800) for _ in range(4)] for _ in range(count)]
    instruction = "Move the red object to the right of the blue one"
    for spec in models.split(","):
        backend = get_backend(spec)
        examples = CoordinateReasoner(backend)._examples
        generate = [Request(prompt=coordinate_prompt(instruction, s, examples), max_tokens=24, temperature=0.0,
                            stop=("\n",), grammar=coordinate_grammar()) for s in states]
        reasoner = RelationReasoner(backend)
        text, shots = reasoner.prepare(instruction)
        score = [Request(prompt=specialized_relation_prompt(text, s, with_answer_prefix=True, fmt=reasoner.format)
                         if reasoner.specialized else relation_prompt(text, s, shots, with_answer_prefix=True),
                         choices=LABELS) for s in states]
        for label, requests in (("LLM-only", generate), ("LLM+DL", score)):
            backend.execute(requests[0])  # warm the shared prefix
            started = time.perf_counter()
            alone = [backend.execute(request) for request in requests]
            one_by_one = time.perf_counter() - started
            default, backend.batch_scoring = backend.batch_scoring, True
            started = time.perf_counter()
            batched = backend.execute_batch(requests)
            batch = time.perf_counter() - started
            backend.batch_scoring = default
            same = sum((a.text == b.text) for a, b in zip(alone, batched, strict=True))
            print(f"  {spec:18s} {label:8s} one by one {count / one_by_one:6.1f}/s, one batch of {count} "
                  f"{count / batch:6.1f}/s ({one_by_one / batch:.2f}x), same answer {same}/{count}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--episodes", type=int, default=20)
    parser.add_argument("--models", default=DEFAULT_MODELS)
    parser.add_argument("--lockstep", type=int, default=32)
    parser.add_argument("--skip-sequential", action="store_true")
    parser.add_argument("--skip-ray", action="store_true")
    parser.add_argument("--out", type=Path, default=Path("runs/bench-sweeps"))
    parser.add_argument("--skip-decisions", action="store_true")
    args = parser.parse_args()

    if not args.skip_decisions:
        print("decisions per second, 20 at once (in-process llama.cpp):")
        decision_rates(args.models)

    lockstep_dir, sequential_dir = args.out / "lockstep", args.out / "sequential"
    print(f"reproduce grid: models {args.models}, N={args.episodes}")
    fast = reproduce(lockstep_dir, args.models, args.episodes, "--lockstep", str(args.lockstep))
    print(f"  lockstep {args.lockstep}: {fast:7.1f} s")
    decisions_per_second(lockstep_dir, fast)
    if not args.skip_sequential:
        slow = reproduce(sequential_dir, args.models, args.episodes, "--lockstep", "1")
        print(f"  one by one:  {slow:7.1f} s   -> lockstep is {slow / fast:.2f}x faster")
        decisions_per_second(sequential_dir, slow)
        compare(sequential_dir, lockstep_dir)
    if not args.skip_ray:
        local = reproduce(args.out / "quick-local", args.models, 3)
        remote = reproduce(args.out / "quick-ray", args.models, 3, "--executor", "ray")
        print(f"quick grid (N=3): local {local:.1f} s, ray {remote:.1f} s -> Ray costs {remote - local:+.1f} s "
              f"({remote / local:.2f}x) on this machine")
        compare(args.out / "quick-local", args.out / "quick-ray")


if __name__ == "__main__":
    main()
