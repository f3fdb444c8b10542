"""The trained parts nesyctl ships beside its code, each with the sha256 it was shipped with, and a check that
the installed file is that file and reads as nesyctl reads it.

| part | file | read by |
| --- | --- | --- |
| relation adapter | ``llm/adapters/gemma3-270m-nesy.gguf`` | the default model's relation prompt |
| program adapter | ``llm/adapters/gemma3-270m-nesy-program.gguf`` | the default model's scene programs |
| relation controller | ``controller/default.npz`` | every DL method in the paper's world |
| scene controller | ``scenes/controller.npz`` | every DL method in the scene world |
| arm controller | ``arm/controller.npz`` | DL-only and LLM+DL in the arm world |
| relation normalizer | ``symbolic/data/normalizer.json`` | the relation prompt's spelling repair |
| scene normalizer | ``scenes/language/data/normalizer.json`` | the scene prompt's spelling repair |

Re-shipping a part (``nesyctl specialize``, ``nesyctl train``) changes its digest here in the same commit;
``tests/test_doctor.py`` fails until it does. ``nesyctl doctor`` runs :func:`check_parts`.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from nesyctl.llm.base import file_sha256

PACKAGE_ROOT = Path(__file__).resolve().parent


def _adapter(specialization: str) -> Callable[[Path], str]:
    def read(path: Path) -> str:
        from nesyctl.llm.gguf_check import SPECIALIZATION_KEY, check_lora_adapter

        metadata = check_lora_adapter(path)  # the structure llama.cpp would trust, checked first
        found = metadata.get(SPECIALIZATION_KEY)
        if found != specialization:
            raise ValueError(f"it was trained for prompt format {found!r}, not {specialization!r}")
        return f"LoRA adapter for {found}, rank {_rank(metadata)}"
    return read


def _rank(metadata: dict[str, Any]) -> Any:
    summary = metadata.get("nesyctl.summary")
    try:
        return json.loads(summary)["config"]["rank"] if isinstance(summary, str) else "?"
    except (ValueError, KeyError, TypeError):
        return "?"


def _relation_controller(path: Path) -> str:
    from nesyctl.controller.checkpoint import load_controller

    model = load_controller(path)
    return f"controller for delta_max {model.config.delta_max:g} px"


def _scene_controller(path: Path) -> str:
    from nesyctl.scenes.controller import load_scene_controller

    controller = load_scene_controller(path)
    return f"scene controller for delta_max {controller.model.config.delta_max:g} px"


def _arm_controller(path: Path) -> str:
    from nesyctl.arm.controller import load_arm_controller

    controller = load_arm_controller(path)
    return f"arm controller, hidden {','.join(str(n) for n in controller.config.hidden_sizes)}"


def _normalizer(path: Path) -> str:
    from nesyctl.symbolic.normalize import Normalizer

    normalizer = Normalizer.from_dict(json.loads(path.read_text(encoding="utf-8")))
    return f"normalizer of {len(normalizer.vocabulary):,} words"


@dataclass(frozen=True)
class ShippedPart:
    """One shipped file: where it lies in the package, the digest it was shipped with, how nesyctl reads it."""

    name: str
    relative_path: str
    sha256: str
    read: Callable[[Path], str]  # reads the file as nesyctl does; returns a short description, raises if bad

    @property
    def path(self) -> Path:
        return PACKAGE_ROOT / self.relative_path


def parts() -> tuple[ShippedPart, ...]:
    """Every shipped part, as the table above lists them."""
    from nesyctl.llm.embedded import ADAPTER_SHA256
    from nesyctl.scenes.reasoner import PROGRAM_FORMAT
    from nesyctl.symbolic.prompt import SPECIALIZED_RELATION_FORMAT

    return (
        ShippedPart("relation adapter", "llm/adapters/gemma3-270m-nesy.gguf",
                    ADAPTER_SHA256["gemma3-270m-nesy.gguf"], _adapter(SPECIALIZED_RELATION_FORMAT)),
        ShippedPart("program adapter", "llm/adapters/gemma3-270m-nesy-program.gguf",
                    ADAPTER_SHA256["gemma3-270m-nesy-program.gguf"], _adapter(PROGRAM_FORMAT)),
        ShippedPart("relation controller", "controller/default.npz",
                    "960dad815b97e282af3c69d75d97e3e7a66db913bd718a2323475d656f429b66", _relation_controller),
        ShippedPart("scene controller", "scenes/controller.npz",
                    "c766ba1d477fe613419b4034ab9c67319c2e51475cd4ed7fece221630932e375", _scene_controller),
        ShippedPart("arm controller", "arm/controller.npz",
                    "9fde4e3cb5d48b94b52c6bd0526cc48b786f768fa82c23397e975c88855ab170", _arm_controller),
        ShippedPart("relation normalizer", "symbolic/data/normalizer.json",
                    "06831488cc1e5cc25c3bd1a27ea51e4cbdff24b33f1a9489bd13bd077568b250", _normalizer),
        ShippedPart("scene normalizer", "scenes/language/data/normalizer.json",
                    "dda6719f47e4757996a7971407e1b65706c428da662405810de772478a8aa98b", _normalizer),
    )


FIX = "reinstall nesyctl (bash scripts/install.sh, or pip install --force-reinstall nesyctl)"


def check_part(part: ShippedPart) -> tuple[dict[str, Any], str | None]:
    """The part's report (file, size, sha256, whether it matches, what reading it gave) and its problem, if any."""
    path = part.path
    report: dict[str, Any] = {"file": str(path), "size_bytes": None, "sha256": None, "expected_sha256": part.sha256,
                              "sha256_ok": False, "reads": False, "description": None, "error": None}
    if not path.is_file():
        report["error"] = "missing"
        return report, f"{part.name} {path} is missing; {FIX}"
    report.update(size_bytes=path.stat().st_size, sha256=file_sha256(path))
    report["sha256_ok"] = report["sha256"] == part.sha256
    try:
        report["description"] = part.read(path)
        report["reads"] = True
    except Exception as error:  # whatever reading it raised is what the report must show, in one line
        report["error"] = " ".join(f"{type(error).__name__}: {error}".split())[:300]
    if not report["reads"]:
        return report, f"{part.name} {path} does not read ({report['error']}); {FIX}"
    if not report["sha256_ok"]:
        return report, (f"{part.name} {path} has sha256 {report['sha256'][:12]}..., but nesyctl shipped "
                        f"{part.sha256[:12]}...; {FIX}")
    return report, None


def check_parts() -> tuple[dict[str, dict[str, Any]], list[str]]:
    """Every shipped part's report, and one line per problem."""
    reports, problems = {}, []
    for part in parts():
        reports[part.name], problem = check_part(part)
        if problem:
            problems.append(problem)
    return reports, problems
