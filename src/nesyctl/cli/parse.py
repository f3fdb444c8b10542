"""nesyctl parse [--model M] "INSTRUCTION"   or   nesyctl parse [--model M] --input FILE.jsonl

Prints what the symbolic layer reads from each instruction, one JSON line per instruction.

Relation instructions (the paper's task) are read against a state, --state X_R Y_R X_B Y_B (default: red at
(370, 430), blue at (400, 400)). Each line has instruction, relation (with reason when a check in code refused
the model's label), valid, confidence, latency_ms and model.

Scene instructions are read over a scene: --scene SCENE.json, a file {"objects": [{"id", "color", "shape",
"x", "y"}, ...]}, or a "scene" field on the lines of FILE (--scene applies to every line of FILE that has
none). Each line then has program (the goal program, or null when nothing may move, with reason), parse (what
the model wrote), valid, confidence, latency_ms and model.

Lines of FILE are JSON objects with an "instruction" field (other fields are ignored); a file holds one kind
of line. A line the model cannot read (one longer than its context, say) gets an "error" field and the run
goes on; the command then exits with status 1.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from nesyctl.cli import checks, output
from nesyctl.errors import ConfigError
from nesyctl.language.evaluation import PARSE_STATE
from nesyctl.relations import WORKSPACE_SIZE

KEYWORD_MODEL = "keyword"  # --model value for the keyword baseline (no language model), as in eval-parse
LATENCY_DIGITS = 1
CONFIDENCE_DIGITS = 4
EXIT_SOME_LINES_FAILED = 1


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser("parse", help="print the relation (or scene program) the LLM reads",
                                   description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("instruction", nargs="?", help="one instruction (or use --input)")
    parser.add_argument("--input", metavar="FILE.jsonl", type=Path,
                        help="JSON lines with an 'instruction' field, one decision per line")
    parser.add_argument("--model", type=checks.model_spec, default=None, metavar="M",
                        help="model spec (see `nesyctl models`; default: the embedded default model), or "
                             f"{KEYWORD_MODEL!r} for the keyword baseline (relations only)")
    parser.add_argument("--model-option", type=checks.model_option, action="append", metavar="KEY=VALUE",
                        help="a model option, e.g. n_ctx=8192 or timeout_s=120 (repeatable; see `nesyctl models`)")
    parser.add_argument("--scene", type=Path, default=None, metavar="SCENE.json",
                        help="read the instruction(s) as scene instructions over this scene (default: none)")
    parser.add_argument("--state", nargs=4, type=checks.finite_float, metavar=("X_R", "Y_R", "X_B", "Y_B"),
                        default=None,
                        help="relation instructions: the state s = (x_r, y_r, x_b, y_b) in pixels (default: "
                             f"{' '.join(f'{value:g}' for value in PARSE_STATE)})")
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


def read_lines(path: Path, scene=None) -> list[dict]:
    """Every non-empty JSON line of ``path`` as {"instruction", "scene" (a Scene or None)}; a line is a scene
    line when it is an object with a "scene" field (decided by parsing it), and ``scene``, if given, is the
    scene of every line. ConfigError names a bad line by its number."""
    from nesyctl.scenes.scene import parse_scene

    try:
        raw = path.read_bytes().splitlines()
    except OSError as error:
        raise ConfigError(f"cannot read instructions file {path}: {error.strerror or error}") from None
    rows = []
    for number, line in enumerate(raw, start=1):
        if line.strip():
            rows.append((f"{path}:{number}", _json_line(line, f"{path}:{number}")))
    if not rows:
        raise ConfigError(f"{path}: no instructions found; expected one JSON object per line")
    kinds = {"scene" in row for _, row in rows}
    if len(kinds) > 1:
        first_has = "scene" in rows[0][1]
        where = next(where for where, row in rows if ("scene" in row) != first_has)
        raise ConfigError(f"{where}: this line {'lacks' if first_has else 'has'} a 'scene' and the first line "
                          f"{'has one' if first_has else 'does not'}; pass one kind of line per file")
    if scene is not None and kinds == {True}:
        raise ConfigError(f"{rows[0][0]}: the lines carry their own 'scene'; drop --scene (or their scenes)")
    return [{"instruction": row["instruction"],
             "scene": parse_scene(row["scene"], f"scene at {where}") if "scene" in row else scene}
            for where, row in rows]


def _json_line(line: bytes, where: str) -> dict:
    try:
        row = json.loads(line.decode("utf-8"))
    except UnicodeDecodeError as error:
        raise ConfigError(f"{where}: not valid UTF-8 text (byte 0x{line[error.start]:02x} at column "
                          f"{error.start + 1}); save the file as UTF-8") from None
    except json.JSONDecodeError as error:
        raise ConfigError(f"{where}: not valid JSON ({error.msg} at column {error.colno}); expected one "
                          "object per line, e.g. {\"instruction\": \"move red above blue\"}") from None
    except RecursionError:
        raise ConfigError(f"{where}: nested too deeply to be an instruction line") from None
    if not isinstance(row, dict):
        raise ConfigError(f"{where}: expected a JSON object, got {type(row).__name__}")
    if not isinstance(row.get("instruction"), str):
        raise ConfigError(f"{where}: expected an 'instruction' field with text")
    return row


def check_keyword_options(args: argparse.Namespace) -> None:
    """The keyword baseline is no language model: a --model-option for it would do nothing, so it is refused."""
    if args.model == KEYWORD_MODEL and args.model_option:
        raise ConfigError(f"--model-option sets a language model's options; --model {KEYWORD_MODEL} has none: drop it")


def handler(args: argparse.Namespace) -> int:
    if (args.instruction is None) == (args.input is None):
        raise ConfigError("give one instruction or --input FILE.jsonl (not both, not neither)")
    check_keyword_options(args)
    if args.instruction is not None:
        checks.instruction_text(args.instruction)
    scene = _read_scene(args.scene) if args.scene else None
    single = args.input is None
    lines = [{"instruction": args.instruction, "scene": scene}] if single else read_lines(args.input, scene)
    scenes = lines[0]["scene"] is not None
    if args.state is not None:
        if scenes:
            raise ConfigError("--state is the relation task's (x_r, y_r, x_b, y_b); a scene instruction is read "
                              "over its scene: drop --state")
        if any(not 0.0 <= value <= WORKSPACE_SIZE for value in args.state):
            raise ConfigError(f"--state values must lie in [0, {WORKSPACE_SIZE:g}] (pixels), got {args.state}")
    state = args.state if args.state is not None else [float(value) for value in PARSE_STATE]
    from nesyctl.llm.registry import DEFAULT_MODEL, for_one_by_one

    spec = args.model or DEFAULT_MODEL
    options = for_one_by_one(spec, checks.model_options(args.model_option))
    if scenes:
        return _parse_scenes(lines, spec, options, single)
    if spec == KEYWORD_MODEL:
        decide = _keyword_decider()
    else:
        from nesyctl.llm import get_backend  # loading a model is slow: only after checking input
        from nesyctl.symbolic import RelationReasoner

        decide = RelationReasoner(get_backend(spec, **options)).decide

    def line_of(line: dict) -> dict:
        decision = decide(line["instruction"], state)
        reason = {"reason": decision.reason} if decision.reason else {}
        return {"instruction": line["instruction"], "relation": decision.relation, **reason, "valid": decision.valid,
                "confidence": _rounded(decision.confidence),
                "latency_ms": round(decision.latency_ms, LATENCY_DIGITS), "model": spec}

    return _print_lines(lines, line_of, {"relation": None}, spec, single)


def _print_lines(lines: list[dict], line_of, failed_fields: dict, spec: str, single: bool) -> int:
    """One JSON line per instruction; a line whose instruction the model cannot take (a ConfigError, e.g. one
    longer than its context) gets "error" and the others go on. Exit status 1 if any failed."""
    failures = []
    for number, line in enumerate(lines, start=1):
        try:
            result = line_of(line)
        except ConfigError as error:
            if single:
                raise
            failures.append((number, str(error)))
            result = {"instruction": line["instruction"], **failed_fields, "valid": False, "error": str(error),
                      "model": spec}
        print(output.dumps(result), flush=True)
    if failures:
        number, message = failures[0]
        print(f"nesyctl: error: {len(failures)} of {len(lines)} instructions could not be read (the first, "
              f"instruction {number}: {message[:200]}); their lines carry an 'error' field", file=sys.stderr)
        return EXIT_SOME_LINES_FAILED
    return 0


def _rounded(confidence: float | None) -> float | None:
    return None if confidence is None else round(confidence, CONFIDENCE_DIGITS)


def _read_scene(path: Path):
    from nesyctl.scenes.scene import parse_scene

    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except OSError as error:
        raise ConfigError(f"cannot read --scene {path}: {error.strerror or error}") from None
    except (UnicodeDecodeError, json.JSONDecodeError) as error:
        raise ConfigError(f"--scene {path} is not JSON ({error}); expected {{\"objects\": [...]}}") from None
    except RecursionError:
        raise ConfigError(f"--scene {path} is nested too deeply; expected {{\"objects\": [{{\"id\", \"color\", "
                          "\"shape\", \"x\", \"y\"}, ...]}") from None
    return parse_scene(data, f"scene in {path}")


def _parse_scenes(lines: list[dict], spec: str, options: dict, single: bool) -> int:
    if spec == KEYWORD_MODEL:
        raise ConfigError("the keyword baseline reads the paper's four relations only; pass --model for scenes")
    from nesyctl.llm import get_task_backend
    from nesyctl.scenes.reasoner import ProgramReasoner

    reasoner = ProgramReasoner(get_task_backend(spec, "program", **options))

    def line_of(line: dict) -> dict:
        decision = reasoner.decide(line["instruction"], line["scene"])
        program = None if decision.program is None else decision.program.model_dump(mode="json")
        return {"instruction": line["instruction"], "program": program, "reason": decision.reason,
                "parse": decision.parse, "valid": decision.valid, "confidence": _rounded(decision.confidence),
                "latency_ms": round(decision.latency_ms, LATENCY_DIGITS), "model": spec}

    return _print_lines(lines, line_of, {"program": None}, spec, single)
