"""Run a GGUF model once in a child process before this process trusts llama.cpp with it.

A native crash in llama.cpp (the AMX matmul of llama.cpp issue 20824 dies with SIGSEGV at the first decode on
CPUs with AMX) would kill the whole process with a bare ``Segmentation fault``. So, before a model is loaded
in-process for the first time, :func:`ensure_runs` starts ``python -m nesyctl.llm.probe`` on it: the child
loads the model through the same backend, scores the five relation labels once and generates once under a
grammar. If the child dies by a signal, the parent raises :class:`NativeCrashError`, one line naming the
model, the signal and the fix.

The verdict is cached on disk, keyed by the llama.cpp build (a digest of its native libraries), the model
file's sha256, the adapter's sha256 and the thread count, so the check costs nothing after the first time and
runs again whenever the build or the model changes. ``NESYCTL_PREFLIGHT=0`` turns it off.
"""

from __future__ import annotations

import hashlib
import json
import os
import signal
import subprocess
import sys
import time
from dataclasses import asdict, dataclass
from pathlib import Path

from nesyctl.errors import NativeCrashError
from nesyctl.llm.base import file_sha256
from nesyctl.paths import cache_dir

PREFLIGHT_ENV = "NESYCTL_PREFLIGHT"  # "0" turns the check off; the probe child sets it
PROBE_TIMEOUT_S = 120.0  # a probe loads a model and evaluates two short prompts: seconds, not minutes
VERDICT_FORMAT = 1
# CPU features that decide which ggml kernels run (x86 and ARM), shown in crash reports and `nesyctl doctor`
RELEVANT_CPU_FLAGS = ("sse4_2", "avx", "avx2", "fma", "f16c", "avx512f", "avx512bw", "avx512_vnni", "avx_vnni",
                      "avx512_bf16", "amx_tile", "amx_int8", "amx_bf16", "asimd", "sve", "i8mm")
PORTABLE_FIX = ("bash scripts/install.sh (it rebuilds llama-cpp-python without the AMX kernels), or outside a "
                "clone: CMAKE_ARGS='-DCMAKE_C_FLAGS=-mno-amx-int8 -DCMAKE_CXX_FLAGS=-mno-amx-int8' "
                "pip install --no-cache-dir --force-reinstall llama-cpp-python==0.3.36")


@dataclass(frozen=True)
class ProbeResult:
    """What a probe child did: its timings, or how it died."""

    model: str
    ok: bool
    returncode: int
    signal: str | None = None  # "SIGSEGV" when the child died by a signal
    error: str | None = None  # the child's last line of stderr otherwise
    load_ms: float | None = None
    score_ms: float | None = None
    generate_ms: float | None = None

    @property
    def crashed(self) -> bool:
        return self.signal is not None

    def line(self) -> str:
        """One line for an error message."""
        if self.ok:
            return f"{self.model}: ok (scored decision {self.score_ms:.0f} ms, generation {self.generate_ms:.0f} ms)"
        if self.crashed:
            amx = " with its AMX kernels (llama.cpp issue 20824)" if "AMX_INT8 = 1" in system_info() else ""
            return (f"llama.cpp crashed with {self.signal} running {self.model} on this CPU{amx}, in a test child "
                    f"process; fix: {PORTABLE_FIX}")
        return f"{self.model} failed in a test child process: {self.error or f'exit code {self.returncode}'}"

    def paragraph(self) -> str:
        """Several lines for the install log: what failed, the CPU features, the fix."""
        flags = ", ".join(cpu_flags()) or "unknown"
        what = (f"died by {self.signal}" if self.crashed else f"failed ({self.error or self.returncode})")
        return (f"install check FAILED: a child process that loads {self.model} with llama.cpp, scores one "
                f"decision and generates once {what}.\n"
                f"  CPU features: {flags}\n  llama.cpp build: {system_info() or 'unknown'}\n"
                f"  fix: {PORTABLE_FIX}")


def cpu_flags() -> list[str]:
    """The CPU flags of :data:`RELEVANT_CPU_FLAGS` this machine has (from /proc/cpuinfo)."""
    try:
        text = Path("/proc/cpuinfo").read_text()
    except OSError:
        return []
    for line in text.splitlines():
        if line.startswith(("flags", "Features")):
            present = set(line.split(":", 1)[1].split())
            return [flag for flag in RELEVANT_CPU_FLAGS if flag in present]
    return []


def system_info() -> str:
    """llama.cpp's own line of compiled CPU paths (``AVX2 = 1 | AMX_INT8 = 0 | ...``), or '' without it."""
    try:
        import llama_cpp
    except ImportError:
        return ""
    return llama_cpp.llama_print_system_info().decode("utf-8", "replace").strip()


def build_id() -> str:
    """A digest of the installed llama.cpp: its version and the contents of its native libraries."""
    import llama_cpp

    digest = hashlib.sha256(llama_cpp.__version__.encode())
    folder = Path(llama_cpp.__file__).parent / "lib"
    for library in sorted(folder.glob("*")) if folder.is_dir() else []:
        digest.update(library.name.encode())
        digest.update(file_sha256(library).encode())
    return digest.hexdigest()[:24]


def probe_in_child(model_path: Path, lora_path: Path | None = None, n_threads: int | None = None,
                   label: str | None = None, timeout_s: float = PROBE_TIMEOUT_S) -> ProbeResult:
    """Run ``python -m nesyctl.llm.probe`` on the model and report what happened (never raises for a crash)."""
    command = [sys.executable, "-m", "nesyctl.llm.probe", str(model_path)]
    if lora_path is not None:
        command += ["--lora", str(lora_path)]
    if n_threads is not None:
        command += ["--threads", str(n_threads)]
    return run_probe_command(command, label or model_path.name, timeout_s)


def run_probe_command(command: list[str], label: str, timeout_s: float = PROBE_TIMEOUT_S) -> ProbeResult:
    """Run a probe command in a child process; a death by signal is reported with the signal's name."""
    env = dict(os.environ, **{PREFLIGHT_ENV: "0"})
    try:
        done = subprocess.run(command, capture_output=True, text=True, timeout=timeout_s, env=env)
    except subprocess.TimeoutExpired:
        return ProbeResult(label, False, -1, error=f"no answer within {timeout_s:g} s")
    if done.returncode < 0:
        return ProbeResult(label, False, done.returncode, signal=_signal_name(-done.returncode))
    if done.returncode != 0:
        lines = [line for line in done.stderr.splitlines() if line.strip()]
        return ProbeResult(label, False, done.returncode, error=lines[-1] if lines else None)
    try:
        timings = json.loads(done.stdout.strip().splitlines()[-1])
    except (IndexError, json.JSONDecodeError):
        return ProbeResult(label, False, 0, error=f"unreadable probe output {done.stdout[-200:]!r}")
    return ProbeResult(label, True, 0, **{key: timings.get(key) for key in ("load_ms", "score_ms", "generate_ms")})


def _signal_name(number: int) -> str:
    try:
        return signal.Signals(number).name
    except ValueError:
        return f"signal {number}"


def verdict_path(model_path: Path, lora_path: Path | None, n_threads: int | None) -> Path:
    parts = [f"v{VERDICT_FORMAT}", build_id(), file_sha256(model_path),
             file_sha256(lora_path) if lora_path else "-", str(n_threads or "-")]
    key = hashlib.sha256("|".join(parts).encode()).hexdigest()[:32]
    return cache_dir("preflight") / f"{key}.json"


def ensure_runs(model_path: Path, lora_path: Path | None = None, n_threads: int | None = None,
                label: str | None = None) -> ProbeResult | None:
    """Check once per build and model that llama.cpp runs this model here; raise NativeCrashError if not.

    Returns the probe's result when a probe ran, None when the cached verdict (or NESYCTL_PREFLIGHT=0) spared it.
    """
    if os.environ.get(PREFLIGHT_ENV, "1") == "0":
        return None
    path = verdict_path(model_path, lora_path, n_threads)
    if path.is_file():
        try:
            cached = ProbeResult(**json.loads(path.read_text()))
        except (OSError, TypeError, json.JSONDecodeError):
            cached = None
        if cached is not None:
            if cached.crashed:
                raise NativeCrashError(cached.line())
            return None
    result = probe_in_child(model_path, lora_path, n_threads, label)
    if result.ok or result.crashed:  # a timeout or an ordinary error is not a verdict on the build
        _write_atomic(path, json.dumps(asdict(result)) + "\n")
    if result.crashed:
        raise NativeCrashError(result.line())
    return result  # an ordinary failure: the in-process load will report it with its own message


def _write_atomic(path: Path, text: str) -> None:
    temporary = path.with_suffix(f".{os.getpid()}.{time.monotonic_ns()}.tmp")
    temporary.write_text(text)
    os.replace(temporary, path)


def install_check() -> ProbeResult:
    """The install's self-check: the default model probed afresh in a child process."""
    from nesyctl.llm.embedded import DEFAULT_MODEL, adapter_path, model_path

    return probe_in_child(model_path(DEFAULT_MODEL), adapter_path(DEFAULT_MODEL), label=DEFAULT_MODEL)
