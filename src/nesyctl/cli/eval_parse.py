"""``nesyctl eval-parse --input FILE.jsonl [--model M] [--json] [--limit N]``: how well a language model
(or the keyword baseline, ``--model keyword``) maps instructions to relation labels.

Each line of FILE is ``{"instruction": ..., "relation": ..., "category": ...}``. Every instruction is
parsed against the same fixed state (``nesyctl.language.PARSE_STATE``: red at (370, 430), blue at
(400, 400), where no relation holds yet), so only the wording decides the answer. Prints accuracy overall
and per category, the confusion matrix, none recall, invalid outputs and latency; progress goes to stderr.
"""

from __future__ import annotations

import argparse
import json
import sys

from nesyctl.language.evaluation import PARSE_STATE, Decide, evaluate_parser, load_instructions, timed
from nesyctl.language.keyword_baseline import KeywordRelationParser

KEYWORD_MODEL = "keyword"  # --model value that selects the keyword baseline instead of a language model
PROGRESS_EVERY = 25  # items between progress lines on stderr
MISTAKES_SHOWN = 10


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser("eval-parse", help="measure instruction -> relation accuracy",
                                   description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--input", required=True, metavar="FILE.jsonl",
                        help="labelled instructions, one JSON object per line (e.g. data/eval_varied.jsonl)")
    parser.add_argument("--model", default=None, metavar="M",
                        help=f"model spec (see `nesyctl models`; default: the default model), "
                             f"or {KEYWORD_MODEL!r} for the keyword baseline")
    parser.add_argument("--json", action="store_true",
                        help="print one JSON object instead of the text report")
    parser.add_argument("--limit", type=_positive, default=None, metavar="N",
                        help="evaluate only the first N instructions")
    parser.set_defaults(func=handler)


def _positive(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {value}")
    return value


def llm_decider(spec: str | None) -> tuple[str, Decide]:
    """The model's spec and a ``decide`` that asks the symbolic layer (``RelationReasoner``) for a label."""
    from nesyctl.llm import DEFAULT_MODEL, get_backend  # loading a model is slow: only when asked
    from nesyctl.symbolic import RelationReasoner

    spec = spec or DEFAULT_MODEL
    reasoner = RelationReasoner(get_backend(spec))

    def decide(instruction: str) -> tuple[str | None, bool, float]:
        decision = reasoner.decide(instruction, PARSE_STATE)
        return decision.relation, decision.valid, decision.latency_ms

    return spec, decide


def handler(args: argparse.Namespace) -> int:
    items = load_instructions(args.input)[: args.limit]
    if args.model == KEYWORD_MODEL:
        model, decide = KEYWORD_MODEL, timed(KeywordRelationParser().parse)
    else:
        model, decide = llm_decider(args.model)

    def progress(done: int) -> None:
        if done % PROGRESS_EVERY == 0 or done == len(items):
            print(f"eval-parse: {done}/{len(items)}", file=sys.stderr, flush=True)

    evaluation = evaluate_parser(items, decide, progress=progress)
    if args.json:
        print(json.dumps({"input": str(args.input), "model": model, **evaluation.as_dict()}))
    else:
        print(f"model {model}, input {args.input}")
        print(evaluation.to_text(max_mistakes=MISTAKES_SHOWN))
    return 0
