"""The child process of the pre-flight check: ``python -m nesyctl.llm.probe MODEL.gguf [--lora A] [--threads N]``.

It loads the model through the in-process backend, scores a few labels once (the path every control step
takes) and generates once under a GBNF grammar (the LLM-only path), then prints one JSON line of timings.
If llama.cpp cannot run here, this process is the one that dies (see :mod:`nesyctl.llm.preflight`).
"""

from __future__ import annotations

import argparse
import json
import os
import time

PROMPT = 'Instruction: "move red to the right of blue"\nState: blue 400 400 red 370 430\n{"relation": "'
CHOICES = ("right_of", "left_of", "above", "below", "none")
GRAMMAR = 'root ::= "{\\"x\\": " [1-7] [0-9] [0-9] ", \\"y\\": " [1-7] [0-9] [0-9] "}"'


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("model")
    parser.add_argument("--lora", default=None)
    parser.add_argument("--threads", type=int, default=None)
    args = parser.parse_args()
    os.environ["NESYCTL_PREFLIGHT"] = "0"  # this process is the check

    from nesyctl.llm.base import Request
    from nesyctl.llm.llamacpp import LlamaCppBackend, LlamaCppOptions

    threads = {} if args.threads is None else {"n_threads": args.threads, "n_threads_batch": args.threads}
    start = time.perf_counter()
    options = LlamaCppOptions(lora_path=args.lora, n_ctx=512, **threads)
    backend = LlamaCppBackend("probe", args.model, options)
    loaded = time.perf_counter()
    backend.execute(Request(prompt=PROMPT, choices=CHOICES))
    scored = time.perf_counter()
    backend.execute(Request(prompt=PROMPT[: PROMPT.index("{")], grammar=GRAMMAR, max_tokens=16))
    generated = time.perf_counter()
    print(json.dumps({"load_ms": (loaded - start) * 1e3, "score_ms": (scored - loaded) * 1e3,
                      "generate_ms": (generated - scored) * 1e3}), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
