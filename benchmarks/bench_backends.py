"""Latency of the LLM backends on the symbolic layer's hot path: scoring the five labels after a long, fixed
few-shot prefix and a short suffix that changes at every control step.

    PYTHONPATH=src python3 benchmarks/bench_backends.py [--model smollm2] [--threads 1] [--steps 20]
    PYTHONPATH=src python3 benchmarks/bench_backends.py --model llama-cpp-python:smollm2 --base-url URL

Prints, per configuration, the median and 90th percentile of milliseconds per decision, and the share of
prompt tokens reused from the KV cache. ``cold`` drops the cache before every step (what a backend without
prefix reuse pays); ``sequential`` evaluates the choices one after another instead of in one batch.
"""

from __future__ import annotations

import argparse
import statistics
import time

from nesyctl.llm import Request, get_backend
from nesyctl.relations import LABELS

FEW_SHOT = [
    ("Move the red marker to the left of the blue one.", "left_of"),
    ("Put the red block above the blue block.", "above"),
    ("Slide red to the right side of blue.", "right_of"),
    ("Bring the red marker below the blue marker.", "below"),
    ("Push the red dot so it sits to the top of the blue dot.", "above"),
    ("Keep the red one left of the blue one.", "left_of"),
    ("Red should end up under blue.", "below"),
    ("Wave at the camera.", "none"),
]
INSTRUCTIONS = ["Place red just right of blue.", "Move red to the top side of blue.",
                "Put red to the left of blue.", "Bring red to the bottom of blue."]
HEADER = ("Decide where the red marker must go relative to the blue marker. Answer with one of: "
          + ", ".join(LABELS) + ".\n\n")


def prompt_at(step: int) -> str:
    """The prompt at control step ``step``: fixed few-shot prefix, then instruction and serialized state."""
    shots = "".join(f"Instruction: {text}\nState: red=(400, 400) blue=(300, 300)\nRelation: {label}\n\n"
                    for text, label in FEW_SHOT)
    instruction = INSTRUCTIONS[step % len(INSTRUCTIONS)]
    state = f"red=({100 + 7 * step}, {620 - 5 * step}) blue=(410, 380)"
    return f"{HEADER}{shots}Instruction: {instruction}\nState: {state}\nRelation:"


def measure(backend, steps: int, cold: bool = False) -> tuple[list[float], float]:
    latencies, reused, total = [], 0, 0
    for step in range(steps):
        if cold:  # a different first token empties the reusable prefix
            backend.execute(Request(prompt="#", choices=("a", "b")))
        response = backend.execute(Request(prompt=prompt_at(step), choices=LABELS))
        latencies.append(response.latency_ms)
        reused += response.cached_tokens or 0
        total += response.prompt_tokens or 0
    return latencies, reused / max(total, 1)


def report(name: str, latencies: list[float], reuse: float) -> None:
    ordered = sorted(latencies)
    p90 = ordered[min(len(ordered) - 1, int(0.9 * len(ordered)))]
    print(f"{name:<34} median {statistics.median(ordered):7.1f} ms   p90 {p90:7.1f} ms   "
          f"prompt tokens from cache {100 * reuse:5.1f} %")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--model", default="smollm2")
    parser.add_argument("--threads", type=int, default=None, help="llama.cpp threads (in-process models)")
    parser.add_argument("--base-url", default=None, help="server address (HTTP models)")
    parser.add_argument("--steps", type=int, default=20)
    args = parser.parse_args()
    options = {}
    if args.threads:
        options.update(n_threads=args.threads, n_threads_batch=args.threads)
    if args.base_url:
        options.update(base_url=args.base_url, timeout_s=120.0)
    started = time.perf_counter()
    backend = get_backend(args.model, **options)
    print(f"{args.model}: ready in {1000 * (time.perf_counter() - started):.0f} ms; prompt of "
          f"{len(prompt_at(0))} characters, {len(LABELS)} labels, {args.steps} steps")
    backend.execute(Request(prompt=prompt_at(0), choices=LABELS))  # warm the prefix
    report("warm prefix (default)", *measure(backend, args.steps))
    if hasattr(backend, "loaded"):
        scorer = backend.loaded.scorer
        batched_sequences, scorer.n_sequences = scorer.n_sequences, 1
        report("warm prefix, sequential choices", *measure(backend, args.steps))
        scorer.n_sequences = batched_sequences
        first = get_backend(args.model, score_mode="first_token", **options)
        report("warm prefix, first token only", *measure(first, args.steps))
        report("cold (no prefix reuse)", *measure(backend, max(3, args.steps // 4), cold=True))
        schema = {"type": "object", "properties": {"relation": {"enum": list(LABELS)}},
                  "required": ["relation"]}
        generated = [backend.execute(Request(prompt=prompt_at(step) + " ", json_schema=schema, max_tokens=24))
                     for step in range(max(3, args.steps // 4))]
        report("JSON-schema generation, warm", [r.latency_ms for r in generated],
               sum(r.cached_tokens or 0 for r in generated) / max(sum(r.prompt_tokens for r in generated), 1))


if __name__ == "__main__":
    main()
