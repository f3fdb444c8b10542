"""What a bug report needs: versions, llama.cpp's build, the CPU, the embedded models and the servers.

:func:`diagnose` returns one plain dict (``nesyctl doctor --json`` prints it); ``problems`` lists one line per
thing that is wrong, each with its fix. Every model is run in a child process (:mod:`nesyctl.llm.preflight`),
so a crashing build is reported, not suffered.
"""

from __future__ import annotations

import os
import platform
import sys
from importlib import metadata
from pathlib import Path
from typing import Any

from nesyctl.errors import NesyctlError
from nesyctl.llm import embedded, preflight
from nesyctl.llm.presets import PRESETS, normalize_base_url
from nesyctl.llm.registry import DEFAULT_MODEL, server_answers

PACKAGES = ("nesyctl", "llama-cpp-python", "torch", "gymnasium", "numpy", "pydantic", "openai")
AMX_BUILT = "AMX_INT8 = 1"


def _version(package: str) -> str | None:
    try:
        return metadata.version(package)
    except metadata.PackageNotFoundError:
        return None


def _cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def _model_report(name: str, probe: bool) -> tuple[dict[str, Any], list[str]]:
    model = embedded.EMBEDDED_MODELS[name]
    report: dict[str, Any] = {"installed": embedded.is_installed(model), "file": None, "size_bytes": None,
                              "sha256_ok": None, "adapter": model.adapter, "probe": None}
    if not report["installed"]:
        return report, [f"model {name}: not installed; {model.install}"]
    try:
        path = embedded.model_path(name)  # checks the sha256
        adapter = embedded.adapter_path(name)
    except NesyctlError as error:
        report["sha256_ok"] = False
        return report, [f"model {name}: {error}"]
    report.update(file=str(path), size_bytes=path.stat().st_size, sha256_ok=True)
    if not probe:
        return report, []
    result = preflight.probe_in_child(path, adapter, label=name)
    report["probe"] = {key: getattr(result, key) for key in
                       ("ok", "signal", "error", "load_ms", "score_ms", "generate_ms")}
    return report, [] if result.ok else [f"model {name}: {result.line()}"]


def _servers() -> dict[str, dict[str, Any]]:
    servers = {}
    for preset in PRESETS.values():
        address = preset.default_base_url
        if preset.env_var and os.environ.get(preset.env_var):
            try:
                address = normalize_base_url(os.environ[preset.env_var], default_port=11434)
            except ValueError:
                address = None
        if address:
            servers[preset.name] = {"url": address, "answers": server_answers(address)}
    return servers


def diagnose(probe: bool = True) -> dict[str, Any]:
    """The whole report; ``probe=False`` skips running the models (seconds instead of tens of seconds)."""
    problems: list[str] = []
    packages = {package: _version(package) for package in PACKAGES}
    for package in ("llama-cpp-python", "torch", "gymnasium"):
        if packages[package] is None:
            problems.append(f"{package} is not installed; run `bash scripts/install.sh`")
    info = preflight.system_info()
    if AMX_BUILT in info:
        problems.append("llama.cpp was built with its AMX kernels, which crash at the first decode (llama.cpp "
                        f"issue 20824); rebuild: {preflight.PORTABLE_FIX}")
    models, model_problems = {}, []
    if packages["llama-cpp-python"] is not None:
        for name in embedded.EMBEDDED_MODELS:
            models[name], found = _model_report(name, probe)
            model_problems += found
    flags = preflight.cpu_flags()
    return {
        "nesyctl": packages["nesyctl"], "python": sys.version.split()[0],
        "platform": platform.platform(), "packages": packages,
        "cpu": {"model": _cpu_model(), "cores": os.cpu_count(), "flags": flags,
                "amx": any(flag.startswith("amx") for flag in flags)},
        "llama_cpp": {"system_info": info, "amx_kernels_built": AMX_BUILT in info,
                      "build_id": preflight.build_id() if packages["llama-cpp-python"] else None},
        "default_model": DEFAULT_MODEL, "models": models, "servers": _servers(),
        "problems": problems + model_problems,
    }
