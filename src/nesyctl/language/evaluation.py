"""How well a parser maps instructions to relation labels: accuracy, confusion, none handling, latency.

``evaluate_parser(items, decide)`` runs ``decide(instruction) -> (label, valid, latency_ms)`` on each
labelled item (``{"instruction", "relation", "category"}``, as ``load_instructions`` reads them from a
JSONL file) and returns a ``ParseEvaluation``. A predicted label outside LABELS (an unparsable model
output, say) is counted as ``none``, the label under which the controller is given no goal; such outputs
are also counted in ``invalid`` when ``decide`` reports them as invalid.

Parsing needs a state to serialize; ``PARSE_STATE`` is the fixed one used for every instruction: red at
(370, 430), blue at (400, 400). The markers are 30 px apart on each axis, inside the 50 px margin, so none
of the four relations already holds and the state hints at no answer.
"""

from __future__ import annotations

import json
import math
import statistics
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from pathlib import Path

from nesyctl.errors import ConfigError
from nesyctl.relations import LABELS, NO_RELATION, as_state

PARSE_STATE = as_state(red=(370.0, 430.0), blue=(400.0, 400.0))  # (x_r, y_r, x_b, y_b), image coordinates
REQUIRED_FIELDS = ("instruction", "relation")
P95 = 0.95

Decide = Callable[[str], tuple[str | None, bool, float]]


def _percent(share: float) -> str:
    return "n/a" if math.isnan(share) else f"{share:.1%}"


def _number(value: float) -> float | None:
    """NaN (a rate over zero items) as None, so that the JSON report stays valid JSON."""
    return None if math.isnan(value) else value


def load_instructions(path: str | Path, labelled: bool = True) -> list[dict]:
    """Read a JSONL file of ``{"instruction": str, "relation": label, "category": str (optional)}``.

    With ``labelled=False`` only ``instruction`` is required (what ``nesyctl parse --input`` reads).

    Blank lines are skipped. A bad line raises ``ConfigError`` naming the file, the line and the problem.
    """
    path = Path(path)
    try:
        lines = path.read_bytes().splitlines()
    except OSError as error:
        raise ConfigError(f"cannot read instructions file {path}: {error.strerror or error}") from None
    items = []
    for number, raw in enumerate(lines, start=1):
        try:
            line = raw.decode("utf-8")
        except UnicodeDecodeError as error:
            raise ConfigError(f"{path}:{number}: not valid UTF-8 text (byte 0x{raw[error.start]:02x} at column "
                              f"{error.start + 1}); save the file as UTF-8") from None
        if line.strip():
            items.append(_parse_line(line, f"{path}:{number}", labelled))
    if not items:
        raise ConfigError(f"{path}: no instructions found; expected one JSON object per line")
    return items


def _parse_line(line: str, where: str, labelled: bool = True) -> dict:
    try:
        item = json.loads(line)
    except json.JSONDecodeError as error:
        raise ConfigError(f"{where}: not valid JSON ({error.msg} at column {error.colno})") from error
    if not isinstance(item, dict):
        raise ConfigError(f"{where}: expected a JSON object, got {type(item).__name__}")
    missing = [name for name in REQUIRED_FIELDS[: None if labelled else 1] if name not in item]
    if missing:
        raise ConfigError(f"{where}: missing field {', '.join(map(repr, missing))}")
    if not isinstance(item["instruction"], str):
        raise ConfigError(f"{where}: 'instruction' must be a string")
    if not labelled:
        return {"instruction": item["instruction"]}
    if item["relation"] not in LABELS:
        raise ConfigError(f"{where}: relation {item['relation']!r} is not one of {', '.join(LABELS)}")
    category = item.get("category", "uncategorized")
    if not isinstance(category, str):
        raise ConfigError(f"{where}: 'category' must be a string")
    return {"instruction": item["instruction"], "relation": item["relation"], "category": category}


@dataclass
class ParseEvaluation:
    """Results of one parse evaluation; ``confusion[i][j]``: true ``LABELS[i]`` predicted as ``LABELS[j]``."""

    total: int
    correct: int
    per_category: dict[str, tuple[int, int]]  # category -> (correct, total)
    confusion: list[list[int]]
    invalid: int
    latencies_ms: list[float] = field(repr=False)
    mistakes: list[dict] = field(repr=False)  # {"instruction", "relation", "predicted", "category"}

    @property
    def accuracy(self) -> float:
        return self.correct / self.total if self.total else math.nan

    def category_accuracy(self, category: str) -> float:
        correct, total = self.per_category[category]
        return correct / total

    @property
    def none_recall(self) -> float:
        """Share of ``none`` instructions recognised as ``none``."""
        row = self.confusion[LABELS.index(NO_RELATION)]
        return row[-1] / sum(row) if sum(row) else math.nan

    @property
    def false_none_rate(self) -> float:
        """Share of instructions that state a relation but were answered ``none``."""
        rows = [row for label, row in zip(LABELS, self.confusion, strict=True) if label != NO_RELATION]
        stated = sum(sum(row) for row in rows)
        return sum(row[-1] for row in rows) / stated if stated else math.nan

    @property
    def latency_median_ms(self) -> float:
        return statistics.median(self.latencies_ms) if self.latencies_ms else math.nan

    @property
    def latency_p95_ms(self) -> float:
        """Nearest-rank 95th percentile."""
        if not self.latencies_ms:
            return math.nan
        ordered = sorted(self.latencies_ms)
        return ordered[max(0, math.ceil(P95 * len(ordered)) - 1)]

    def as_dict(self) -> dict:
        return {
            "total": self.total, "correct": self.correct, "accuracy": _number(self.accuracy),
            "per_category": {c: {"correct": k, "total": n, "accuracy": k / n}
                             for c, (k, n) in self.per_category.items()},
            "labels": list(LABELS), "confusion": self.confusion,
            "none_recall": _number(self.none_recall), "false_none_rate": _number(self.false_none_rate),
            "invalid": self.invalid,
            "latency_ms": {"median": _number(self.latency_median_ms), "p95": _number(self.latency_p95_ms)},
            "mistakes": self.mistakes,
        }

    def to_text(self, max_mistakes: int = 10) -> str:
        lines = [f"accuracy {_percent(self.accuracy)} ({self.correct}/{self.total}), invalid {self.invalid}",
                 f"none recall {_percent(self.none_recall)}, false none {_percent(self.false_none_rate)}",
                 f"latency median {self.latency_median_ms:.1f} ms, p95 {self.latency_p95_ms:.1f} ms",
                 "", "per category:"]
        width = max(map(len, self.per_category), default=0)
        for category, (correct, total) in self.per_category.items():
            lines.append(f"  {category:<{width}}  {correct / total:6.1%}  ({correct}/{total})")
        lines += ["", "confusion (rows: true, columns: predicted):",
                  " " * 10 + "".join(f"{label:>10}" for label in LABELS)]
        for label, row in zip(LABELS, self.confusion, strict=True):
            lines.append(f"{label:>10}" + "".join(f"{count:>10}" for count in row))
        if self.mistakes and max_mistakes:
            lines += ["", f"first {min(max_mistakes, len(self.mistakes))} of {len(self.mistakes)} mistakes:"]
            lines += [f"  [{m['category']}] {m['instruction']!r}: {m['relation']} -> {m['predicted']}"
                      for m in self.mistakes[:max_mistakes]]
        return "\n".join(lines)


def evaluate_parser(items: Iterable[dict], decide: Decide,
                    progress: Callable[[int], None] | None = None) -> ParseEvaluation:
    """Score ``decide`` on labelled ``items``; ``progress(done)`` is called after each item if given."""
    confusion = [[0] * len(LABELS) for _ in LABELS]
    per_category: dict[str, list[int]] = {}
    latencies, mistakes = [], []
    total = correct = invalid = 0
    for item in items:
        label, valid, latency_ms = decide(item["instruction"])
        predicted = label if label in LABELS else NO_RELATION
        confusion[LABELS.index(item["relation"])][LABELS.index(predicted)] += 1
        tally = per_category.setdefault(item.get("category", "uncategorized"), [0, 0])
        hit = predicted == item["relation"]
        tally[0] += hit
        tally[1] += 1
        total, correct, invalid = total + 1, correct + hit, invalid + (not valid)
        latencies.append(float(latency_ms))
        if not hit:
            mistakes.append({**item, "predicted": predicted})
        if progress is not None:
            progress(total)
    return ParseEvaluation(total, correct, {c: (k, n) for c, (k, n) in per_category.items()}, confusion,
                           invalid, latencies, mistakes)


def timed(parse: Callable[[str], str]) -> Decide:
    """Wrap a plain ``parse(instruction) -> label`` as a ``decide`` that always reports a valid output."""
    def decide(instruction: str) -> tuple[str, bool, float]:
        start = time.perf_counter()
        label = parse(instruction)
        return label, True, (time.perf_counter() - start) * 1000.0
    return decide
