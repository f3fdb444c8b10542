"""``nesyctl parse [--model M] "INSTRUCTION"`` or ``nesyctl parse [--model M] --input FILE.jsonl``: the
relation the symbolic layer reads from each instruction, one JSON line per instruction.

Each line has ``instruction``, ``relation``, ``valid``, ``confidence``, ``latency_ms`` and ``model``. The
instruction is read against a state (``--state X_R Y_R X_B Y_B``, default: red at (370, 430), blue at
(400, 400)); lines of FILE are JSON objects with an ``instruction`` field (other fields are ignored).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from nesyctl.errors import ConfigError
from nesyctl.language.evaluation import PARSE_STATE
from nesyctl.relations import WORKSPACE_SIZE

LATENCY_DIGITS = 1
CONFIDENCE_DIGITS = 4


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser("parse", help="print the relation the LLM reads from instructions",
                                   description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("instruction", nargs="?", help="one instruction (or use --input)")
    parser.add_argument("--input", metavar="FILE.jsonl", type=Path,
                        help="JSON lines with an 'instruction' field, one decision per line")
    parser.add_argument("--model", default=None, metavar="M",
                        help="model spec (see `nesyctl models`; default: the default embedded model)")
    parser.add_argument("--state", nargs=4, type=float, metavar=("X_R", "Y_R", "X_B", "Y_B"),
                        default=[float(value) for value in PARSE_STATE],
                        help="the state s = (x_r, y_r, x_b, y_b) in pixels (default: %(default)s)")
    parser.set_defaults(func=handler)


def read_instructions(path: Path) -> list[str]:
    """The ``instruction`` of every non-empty JSON line of ``path``; a bad line is a ConfigError."""
    from nesyctl.language import load_instructions

    return [item["instruction"] for item in load_instructions(path, labelled=False)]


def handler(args: argparse.Namespace) -> int:
    if (args.instruction is None) == (args.input is None):
        raise ConfigError("give one instruction or --input FILE.jsonl (not both, not neither)")
    if any(not 0.0 <= value <= WORKSPACE_SIZE for value in args.state):
        raise ConfigError(f"--state values must lie in [0, {WORKSPACE_SIZE:g}] (pixels), got {args.state}")
    instructions = [args.instruction] if args.input is None else read_instructions(args.input)

    from nesyctl.llm import DEFAULT_MODEL, get_backend  # loading a model is slow: only after checking input
    from nesyctl.symbolic import RelationReasoner

    spec = args.model or DEFAULT_MODEL
    reasoner = RelationReasoner(get_backend(spec))
    for instruction in instructions:
        decision = reasoner.decide(instruction, args.state)
        confidence = None if decision.confidence is None else round(decision.confidence, CONFIDENCE_DIGITS)
        print(json.dumps({"instruction": instruction, "relation": decision.relation, "valid": decision.valid,
                          "confidence": confidence, "latency_ms": round(decision.latency_ms, LATENCY_DIGITS),
                          "model": spec}), flush=True)
    return 0
