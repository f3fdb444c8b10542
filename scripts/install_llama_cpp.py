"""Build llama-cpp-python once per build recipe, install it, and check that it runs on this CPU.

    python3 scripts/install_llama_cpp.py            # build (or reuse) the native wheel and install it
    python3 scripts/install_llama_cpp.py --check    # after nesyctl is installed: run the default model in a
                                                    # child process; on a native crash, rebuild once portably

Why a script and not a plain ``pip install``:

* PyPI ships llama-cpp-python as source only; the build compiles llama.cpp with ``-march=native``. On Intel CPUs
  with AMX (Sapphire Rapids and later) ggml then compiles its AMX matmul, which dies with SIGSEGV in
  ``ggml_backend_amx_mul_mat`` at the first decode (upstream llama.cpp issue 20824, open). Until upstream fixes
  it, every recipe here turns the AMX kernels off (``-mno-amx-int8``, when the compiler knows the flag), keeping
  AVX2 / AVX-512 / VNNI where the CPU has them.
* pip's wheel cache ignores CMAKE_ARGS, so a changed recipe would silently reuse an old (crashing) wheel. Wheels
  are built with ``--no-cache-dir`` into a folder named after a digest of the whole recipe (version, CMake
  arguments, compiler, Python, CPU flags), so a second install on the same machine reuses the right wheel in
  seconds and a different recipe never does.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import zipfile
from importlib import metadata
from pathlib import Path

VERSION = "0.3.36"  # keep equal to the pin in pyproject.toml
PACKAGE = "llama-cpp-python"
BASE_ARGS = ["-DLLAVA_BUILD=OFF"]  # text-only use never loads the multimodal library; halves the build time
NO_AMX_FLAGS = "-mno-amx-int8"  # GCC and clang honour it whatever its order relative to -march=native
# The fallback when a native build crashes anyway: no -march=native, only long-standing x86-64 extensions.
PORTABLE_X86 = ["-DGGML_NATIVE=OFF", "-DGGML_AVX=ON", "-DGGML_AVX2=ON", "-DGGML_FMA=ON", "-DGGML_F16C=ON"]
PORTABLE_OTHER = ["-DGGML_NATIVE=OFF"]
CRASHED_MARKER = "crashed-on-this-machine"


def cache_root() -> Path:
    base = os.environ.get("NESYCTL_CACHE") or os.path.join(
        os.environ.get("XDG_CACHE_HOME") or os.path.expanduser("~/.cache"), "nesyctl")
    return Path(base) / "wheels"


def compiler() -> str:
    return os.environ.get("CC") or shutil.which("cc") or shutil.which("gcc") or "cc"


def compiler_accepts(flag: str) -> bool:
    """Whether the C compiler accepts ``flag`` together with -march=native (checked, not assumed)."""
    with tempfile.TemporaryDirectory() as folder:
        source = Path(folder) / "probe.c"
        source.write_text("int main(void) { return 0; }\n")
        try:
            result = subprocess.run([compiler(), "-march=native", flag, str(source), "-o", str(Path(folder) / "a")],
                                    capture_output=True, timeout=60)
        except (OSError, subprocess.TimeoutExpired):
            return False
        return result.returncode == 0


def cpu_flags() -> list[str]:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith(("flags", "Features")):
                return sorted(set(line.split(":", 1)[1].split()))
    except OSError:
        pass
    return [platform.processor()]


def cmake_args(portable: bool) -> list[str]:
    if os.environ.get("CMAKE_ARGS"):  # the user's own recipe, taken as it is
        return os.environ["CMAKE_ARGS"].split()
    args = list(BASE_ARGS)
    if portable:
        x86 = platform.machine().lower() in ("x86_64", "amd64")
        args += PORTABLE_X86 if x86 and "avx2" in cpu_flags() else PORTABLE_OTHER
    elif compiler_accepts(NO_AMX_FLAGS):  # llama.cpp issue 20824: AMX kernels crash at the first decode
        args += [f"-DCMAKE_C_FLAGS={NO_AMX_FLAGS}", f"-DCMAKE_CXX_FLAGS={NO_AMX_FLAGS}"]
    return args


def recipe(portable: bool) -> dict:
    first_line = subprocess.run([compiler(), "--version"], capture_output=True, text=True).stdout.split("\n")[0]
    return {"package": PACKAGE, "version": VERSION, "cmake_args": cmake_args(portable), "compiler": first_line,
            "python": sys.implementation.cache_tag, "machine": platform.machine(),
            # -march=native bakes this CPU's instruction set into the wheel
            "cpu_flags": hashlib.sha256(" ".join(cpu_flags()).encode()).hexdigest()[:16]}


def recipe_dir(spec: dict) -> Path:
    digest = hashlib.sha256(json.dumps(spec, sort_keys=True).encode()).hexdigest()[:16]
    return cache_root() / f"{PACKAGE}-{VERSION}-{digest}"


def built_wheel(folder: Path) -> Path | None:
    wheels = sorted(folder.glob("llama_cpp_python-*.whl"))
    return wheels[-1] if wheels else None


def build(spec: dict) -> Path:
    folder = recipe_dir(spec)
    wheel = built_wheel(folder)
    if wheel is not None:
        print(f"llama-cpp-python: reusing {wheel}", flush=True)
        return wheel
    folder.mkdir(parents=True, exist_ok=True)
    env = dict(os.environ, CMAKE_ARGS=" ".join(spec["cmake_args"]),
               CMAKE_BUILD_PARALLEL_LEVEL=os.environ.get("CMAKE_BUILD_PARALLEL_LEVEL", str(os.cpu_count() or 2)))
    print(f"llama-cpp-python: compiling llama.cpp ({' '.join(spec['cmake_args'])}); about 4 minutes on 2 cores",
          flush=True)
    staging = Path(tempfile.mkdtemp(dir=folder.parent))
    subprocess.run([sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", "--no-cache-dir",
                    f"{PACKAGE}=={VERSION}", "-w", str(staging)], env=env, check=True)
    for item in staging.glob("*.whl"):
        item.rename(folder / item.name)
    shutil.rmtree(staging, ignore_errors=True)
    (folder / "recipe.json").write_text(json.dumps(spec, indent=2) + "\n")
    wheel = built_wheel(folder)
    if wheel is None:
        raise SystemExit(f"install: pip built no llama-cpp-python wheel into {folder}")
    return wheel


def installed_matches(wheel: Path) -> bool:
    """Whether the installed llama-cpp-python holds exactly this wheel's native libraries."""
    try:
        dist = metadata.distribution(PACKAGE)
    except metadata.PackageNotFoundError:
        return False
    if dist.version != VERSION:
        return False
    with zipfile.ZipFile(wheel) as archive:
        libraries = [name for name in archive.namelist()
                     if name.startswith("llama_cpp/lib/") and (".so" in name or name.endswith((".dylib", ".dll")))]
        for name in libraries:
            installed = Path(str(dist.locate_file(name)))
            if not installed.is_file():
                return False
            if hashlib.sha256(installed.read_bytes()).digest() != hashlib.sha256(archive.read(name)).digest():
                return False
    return bool(libraries)


def install(wheel: Path) -> None:
    if installed_matches(wheel):
        print("llama-cpp-python: already installed from this recipe", flush=True)
        return
    subprocess.run([sys.executable, "-m", "pip", "install", "-q", "--no-deps", "--force-reinstall", str(wheel)],
                   check=True)


def native_or_portable() -> dict:
    """The native recipe, unless a native build already crashed on this machine."""
    native = recipe(portable=False)
    return recipe(portable=True) if (recipe_dir(native) / CRASHED_MARKER).exists() else native


def check() -> int:
    """Run the default model in a child process; on a native crash, rebuild once portably and check again."""
    from nesyctl.llm.preflight import install_check  # nesyctl is installed by now

    problem = install_check()
    if problem.ok:
        print(f"install check: {problem.line()}", flush=True)
        return 0
    print(problem.paragraph(), file=sys.stderr, flush=True)
    spec = native_or_portable()
    if not problem.crashed or "-DGGML_NATIVE=OFF" in spec["cmake_args"] or os.environ.get("CMAKE_ARGS"):
        return 1
    print("install: rebuilding llama-cpp-python once with a portable recipe (no -march=native) and checking "
          "again", file=sys.stderr, flush=True)
    (recipe_dir(spec) / CRASHED_MARKER).write_text(problem.line() + "\n")
    install(build(recipe(portable=True)))
    second = install_check()  # a fresh child on the new library
    if not second.ok:
        print(second.paragraph(), file=sys.stderr, flush=True)
        return 1
    print("install: the portable build works on this CPU", flush=True)
    return 0


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--check", action="store_true", help="check the installed build with the default model")
    parser.add_argument("--portable", action="store_true", help="build and install the portable recipe")
    args = parser.parse_args()
    if args.check:
        return check()
    install(build(recipe(portable=True) if args.portable else native_or_portable()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
