"""A program adapter on every scene instruction set kept here, with one model load: the ship check for a new one.

    python benchmarks/bench_program_adapter.py [--lora FILE.gguf] [--json OUT.json] [--limit N] [--threads T]
                                               [--only NAME ...]

Without ``--lora`` the embedded default's shipped program adapter is measured. Prints, per set: exact match,
``none`` recall, wrong moves (a program where another one, or none, was wanted), refusals of a stated goal, and
latency; ``--json`` also writes every mistake. The sets of :data:`ARM_SETS` are read a second time as the arm
world reads them (``on`` executes there), against the arm program each item's parse grounds to. Asserts nothing.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

from nesyctl.arm.program import ArmProgram, parse_arm_program
from nesyctl.llm import DEFAULT_MODEL, get_task_backend
from nesyctl.llm.registry import for_one_by_one
from nesyctl.scenes.constants import MAX_PROGRAM_STEPS
from nesyctl.scenes.evaluation import evaluate_programs, load_scene_items
from nesyctl.scenes.grounding import ground
from nesyctl.scenes.parse import parse_text
from nesyctl.scenes.reasoner import ProgramReasoner
from nesyctl.scenes.scene import parse_scene

ROOT = Path(__file__).resolve().parents[1]
SETS = tuple(ROOT / "data" / name for name in (
    "scene_instructions_dev.jsonl", "scene_adversarial_dev.jsonl", "scene_languagetable_dev.jsonl",
    "scene_handwritten_dev_kinds.jsonl", "scene_handwritten_every_kind.jsonl", "scene_handwritten_corrections.jsonl",
    "scene_handwritten_guards.jsonl", "scene_handwritten_do_or_nothing.jsonl", "scene_eval.jsonl",
    "scene_goals_eval.jsonl", "scene_references_eval.jsonl", "scene_guards_eval.jsonl", "scene_refusals_eval.jsonl",
    "scene_languagetable_eval.jsonl", "scene_stacking_eval.jsonl"))
ARM_SETS = ("scene_goals_eval.jsonl", "scene_stacking_eval.jsonl", "arm_handwritten_stacking.jsonl")


def arm_items(path: Path) -> list[dict]:
    """The items of ``path`` labelled with arm programs (stacks included): a hand-written file's own, or the one
    a generated item's parse grounds to (the board refuses stacks, so its label there is null)."""
    items = []
    for line in path.read_text(encoding="utf-8").splitlines():
        item = json.loads(line)
        item["scene"] = parse_scene(item["scene"])
        item["program"] = (ground(parse_text(item["parse"], MAX_PROGRAM_STEPS), item["scene"], ArmProgram)[0]
                           if "parse" in item else parse_arm_program(item["program"]))
        items.append(item)
    return items


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--lora", default=None, help="program adapter to measure (default: the shipped one)")
    parser.add_argument("--model", default=DEFAULT_MODEL)
    parser.add_argument("--json", default=None, metavar="OUT.json", help="write the full reports here")
    parser.add_argument("--limit", type=int, default=None, help="first N items of each set")
    parser.add_argument("--threads", type=int, default=None, help="llama.cpp threads (default: the backend's)")
    parser.add_argument("--only", nargs="+", default=None, metavar="NAME", help="only the sets of these file names")
    args = parser.parse_args()
    options = {"lora_path": args.lora} if args.lora else {}
    if args.threads:
        options.update(n_threads=args.threads, n_threads_batch=args.threads)
    backend = get_task_backend(args.model, "program", **for_one_by_one(args.model, options))
    reasoners = {"board": ProgramReasoner(backend), "arm": ProgramReasoner(backend, program_type=ArmProgram)}

    def deciding(world: str):
        def decide(instruction, scene):
            decision = reasoners[world].decide(instruction, scene)
            return decision.program, decision.reason, decision.valid, decision.latency_ms
        return decide

    reports = {}
    print(f"{'set':38} {'items':>5} {'exact':>6} {'none rec':>8} {'wrong':>5} {'refused':>7} {'dropped':>7} "
          f"{'guarded':>7} {'median ms':>9}")
    runs = [(path, "board") for path in SETS] + [(ROOT / "data" / name, "arm") for name in ARM_SETS]
    for path, world in runs:
        if args.only and path.name not in args.only:
            continue
        if not path.exists():
            print(f"{path.name:38} missing, skipped")
            continue
        started = time.perf_counter()
        items = load_scene_items(path) if world == "board" else arm_items(path)
        report = evaluate_programs(items[: args.limit], deciding(world)).as_dict()
        label = path.name if world == "board" else f"{path.name} (arm)"
        wrong = sum(mistake["predicted"] is not None for mistake in report["mistakes"])
        none_recall = "-" if report["none_recall"] is None else f"{report['none_recall']:.2f}"
        print(f"{label:38} {report['items']:5d} {report['exact_match']:6.3f} {none_recall:>8} {wrong:5d} "
              f"{report['wrongly_refused']:7d} {report['errors'].get('dropped_clause', 0):7d} "
              f"{report['guarded_moved']:7d} {report['latency_ms']['median']:9.0f}"
              f"   ({time.perf_counter() - started:.0f} s)", flush=True)
        reports[label] = report
        if args.json:  # after every set, so a run cut short keeps what it measured
            Path(args.json).write_text(json.dumps({"lora": args.lora, "sets": reports}, indent=1))


if __name__ == "__main__":
    main()
