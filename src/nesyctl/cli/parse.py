"""``nesyctl parse [--model M] "INSTRUCTION"`` or ``nesyctl parse [--model M] --input FILE.jsonl``: the
relation the symbolic layer reads from each instruction, one JSON line per instruction.

With ``--scene SCENE.json`` (``{"objects": [{"id", "color", "shape", "x", "y"}, ...]}``), or for lines of
FILE that carry a ``scene``, the line is a scene instruction: the output has ``program`` (the goal program,
or ``null`` when nothing may move, with ``reason``), ``parse`` (what the model wrote), ``valid`` and
``latency_ms``. Lines without a scene behave as before.

Each line has ``instruction``, ``relation``, ``valid``, ``confidence``, ``latency_ms`` and ``model``. The
instruction is read against a state (``--state X_R Y_R X_B Y_B``, default: red at (370, 430), blue at
(400, 400)); lines of FILE are JSON objects with an ``instruction`` field (other fields are ignored).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from nesyctl.cli import checks, output
from nesyctl.errors import ConfigError
from nesyctl.language.evaluation import PARSE_STATE
from nesyctl.relations import WORKSPACE_SIZE

KEYWORD_MODEL = "keyword"  # --model value for the keyword baseline (no language model), as in eval-parse
LATENCY_DIGITS = 1
CONFIDENCE_DIGITS = 4


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser("parse", help="print the relation the LLM reads from instructions",
                                   description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("instruction", nargs="?", help="one instruction (or use --input)")
    parser.add_argument("--input", metavar="FILE.jsonl", type=Path,
                        help="JSON lines with an 'instruction' field, one decision per line")
    parser.add_argument("--model", default=None, metavar="M",
                        help="model spec (see `nesyctl models`; default: the default embedded model), or "
                             f"{KEYWORD_MODEL!r} for the keyword baseline")
    parser.add_argument("--model-option", type=checks.model_option, action="append", metavar="KEY=VALUE",
                        help="a model option, e.g. n_ctx=8192 or timeout_s=120 (repeatable; see `nesyctl models`)")
    parser.add_argument("--scene", type=Path, default=None, metavar="SCENE.json",
                        help="read the instruction as a scene instruction over this scene")
    parser.add_argument("--state", nargs=4, type=checks.finite_float, metavar=("X_R", "Y_R", "X_B", "Y_B"),
                        default=[float(value) for value in PARSE_STATE],
                        help="the state s = (x_r, y_r, x_b, y_b) in pixels (default: %(default)s)")
    parser.set_defaults(func=handler)


def _keyword_decider():
    """The keyword baseline (no language model) behind the same decide(instruction, state) call."""
    from nesyctl.language import KeywordRelationParser
    from nesyctl.relations import NO_RELATION
    from nesyctl.symbolic.reasoner import RelationDecision
    from nesyctl.symbolic.schema import relation_json

    parser = KeywordRelationParser()

    def decide(instruction: str, _state) -> RelationDecision:
        start = time.perf_counter()
        relation = parser.parse(instruction) or NO_RELATION
        return RelationDecision(relation, None, True, (time.perf_counter() - start) * 1e3, 0,
                                relation_json(relation))

    return decide


def read_lines(path: Path) -> list[dict]:
    """Every non-empty JSON line of ``path`` as {"instruction", "scene" (a Scene or None)}; ConfigError names
    a bad line."""
    from nesyctl.language import load_instructions
    from nesyctl.scenes.evaluation import load_scene_items

    try:
        raw = [line for line in path.read_bytes().splitlines() if line.strip()]
        has_scene = [b'"scene"' in line for line in raw]
    except OSError as error:
        raise ConfigError(f"cannot read instructions file {path}: {error.strerror or error}") from None
    if not any(has_scene):
        return [{"instruction": item["instruction"], "scene": None}
                for item in load_instructions(path, labelled=False)]
    if not all(has_scene):
        raise ConfigError(f"{path}: some lines have a 'scene' and some do not; pass one kind per file")
    return [{"instruction": item["instruction"], "scene": item["scene"]}
            for item in load_scene_items(path, labelled=False)]


def handler(args: argparse.Namespace) -> int:
    if (args.instruction is None) == (args.input is None):
        raise ConfigError("give one instruction or --input FILE.jsonl (not both, not neither)")
    if args.instruction is not None:
        checks.instruction_text(args.instruction)
    if any(not 0.0 <= value <= WORKSPACE_SIZE for value in args.state):
        raise ConfigError(f"--state values must lie in [0, {WORKSPACE_SIZE:g}] (pixels), got {args.state}")
    if args.input is None:
        lines = [{"instruction": args.instruction, "scene": _read_scene(args.scene) if args.scene else None}]
    else:
        lines = read_lines(args.input)
    from nesyctl.llm.registry import DEFAULT_MODEL, for_one_by_one

    spec = args.model or DEFAULT_MODEL
    options = for_one_by_one(spec, checks.model_options(args.model_option))
    if lines[0]["scene"] is not None:
        return _parse_scenes(lines, spec, options)
    if spec == KEYWORD_MODEL:
        decide = _keyword_decider()
    else:
        from nesyctl.llm import get_backend  # loading a model is slow: only after checking input
        from nesyctl.symbolic import RelationReasoner

        decide = RelationReasoner(get_backend(spec, **options)).decide
    for line in lines:
        decision = decide(line["instruction"], args.state)
        confidence = None if decision.confidence is None else round(decision.confidence, CONFIDENCE_DIGITS)
        print(output.dumps({"instruction": line["instruction"], "relation": decision.relation,
                            "valid": decision.valid, "confidence": confidence,
                            "latency_ms": round(decision.latency_ms, LATENCY_DIGITS), "model": spec}), flush=True)
    return 0


def _read_scene(path: Path):
    import json

    from nesyctl.scenes.scene import parse_scene

    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except OSError as error:
        raise ConfigError(f"cannot read --scene {path}: {error.strerror or error}") from None
    except (UnicodeDecodeError, json.JSONDecodeError) as error:
        raise ConfigError(f"--scene {path} is not JSON ({error}); expected {{\"objects\": [...]}}") from None
    return parse_scene(data, f"scene in {path}")


def _parse_scenes(lines: list[dict], spec: str, options: dict) -> int:
    if spec == KEYWORD_MODEL:
        raise ConfigError("the keyword baseline reads the paper's four relations only; pass --model for scenes")
    from nesyctl.llm import get_task_backend
    from nesyctl.scenes.reasoner import ProgramReasoner

    reasoner = ProgramReasoner(get_task_backend(spec, "program", **options))
    for line in lines:
        decision = reasoner.decide(line["instruction"], line["scene"])
        confidence = None if decision.confidence is None else round(decision.confidence, CONFIDENCE_DIGITS)
        program = None if decision.program is None else decision.program.model_dump(mode="json")
        print(output.dumps({"instruction": line["instruction"], "program": program, "reason": decision.reason,
                            "parse": decision.parse, "valid": decision.valid, "confidence": confidence,
                            "latency_ms": round(decision.latency_ms, LATENCY_DIGITS), "model": spec}), flush=True)
    return 0
