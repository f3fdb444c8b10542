"""Every sub-command over a table of bad inputs: exit status 2 (or 1), one line on stderr, never a traceback.

Each case runs the real ``nesyctl`` in a child process, as a user would. None of them may start real work:
the cases that would train or sweep must fail in their first seconds (the test would time out otherwise).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.slow  # ~30 child processes of about a second each

CASE_TIMEOUT_S = 120.0
BAD_UTF8 = b"\xff\xfe bad"


def _files(folder: Path) -> dict[str, str]:
    """Files the cases refer to as {name}."""
    afile = folder / "afile"
    afile.write_text("x")
    latin = folder / "latin1.jsonl"
    latin.write_bytes(b'{"instruction": "move red above blue", "relation": "above"}\n'
                      b'{"instruction": "caf\xe9 au lait", "relation": "none"}\n')
    sweep = folder / "sweep"
    sweep.mkdir()
    (sweep / "manifest.json").write_text(json.dumps({"config": {}}))
    (sweep / "results.jsonl").write_text(json.dumps({"method": "dl", "success": True}) + "\n")
    return {"afile": str(afile), "latin": str(latin), "sweep": str(sweep), "folder": str(folder)}


CASES = [
    ("parse-bad-utf8", ["parse", BAD_UTF8], {}),
    ("run-instruction-bad-utf8", ["run", "--method", "dl", "--episodes", "1", "--instruction", BAD_UTF8], {}),
    ("parse-input-bad-utf8", ["parse", "--input", "{latin}"], {}),
    ("eval-parse-input-bad-utf8", ["eval-parse", "--input", "{latin}", "--model", "keyword"], {}),
    ("parse-empty", ["parse", "   "], {}),
    ("run-negative-seed", ["run", "--seed", "-1"], {}),
    ("reproduce-negative-seed", ["reproduce", "--seed", "-1"], {}),
    ("train-inf-delta", ["train", "--delta-max", "inf"], {}),
    ("train-nan-rate", ["train", "--learning-rate", "nan"], {}),
    ("train-huge-delta", ["train", "--delta-max", "5000"], {}),
    ("train-fraction-2", ["train", "--near-goal-fraction", "2"], {}),
    ("train-out-proc", ["train", "--out", "/proc/x.npz"], {}),
    ("train-out-folder", ["train", "--out", "{folder}"], {}),
    ("reproduce-out-under-file", ["reproduce", "--quick", "--methods", "dl", "--out", "{afile}/sub"], {}),
    ("reproduce-out-proc", ["reproduce", "--quick", "--methods", "dl", "--out", "/proc/nesy"], {}),
    ("reproduce-unknown-model", ["reproduce", "--models", "nosuch"], {}),
    ("reproduce-no-model", ["reproduce", "--models", ","], {}),
    ("reproduce-lockstep-zero", ["reproduce", "--lockstep", "0"], {}),
    ("reproduce-address-without-ray", ["reproduce", "--quick", "--methods", "dl", "--address", "127.0.0.1:9"], {}),
    ("reproduce-ray-address-not-host-port", ["reproduce", "--quick", "--methods", "dl", "--executor", "ray",
                                             "--address", "nohost"], {}),
    ("specialize-base-not-gguf", ["specialize", "--base", "/etc/passwd"], {}),
    ("specialize-out-proc", ["specialize", "--out", "/proc/x.gguf"], {}),
    ("report-row-lacks-fields", ["report", "{sweep}"], {}),
    ("report-not-a-folder", ["report", "{afile}"], {}),
    ("ollama-host-bad-port", ["parse", "--model", "ollama:mistral", "move red above blue"],
     {"OLLAMA_HOST": "notaurl:abc"}),
    ("openai-bad-port", ["parse", "--model", "openai:http://127.0.0.1:abc/v1#x", "move red above blue"], {}),
    ("run-delta-zero", ["run", "--method", "dl", "--delta-max", "0"], {}),
    ("gguf-folder", ["parse", "--model", "gguf:{folder}", "hi"], {}),
    ("gguf-not-gguf", ["parse", "--model", "gguf:/etc/passwd", "hi"], {}),
    ("run-unknown-model", ["run", "--method", "llm+dl", "--model", "nosuch", "--episodes", "1"], {}),
    ("model-option-unknown", ["parse", "--model-option", "bogus=1", "move red above blue"], {}),
    ("model-option-bad-value", ["parse", "--model-option", "n_ctx=lots", "move red above blue"], {}),
    ("model-option-no-equals", ["parse", "--model-option", "n_ctx", "move red above blue"], {}),
    ("unknown-subcommand", ["fly"], {}),
    ("checkpoint-missing", ["run", "--method", "dl", "--checkpoint", "{folder}/none.npz"], {}),
]


@pytest.mark.parametrize(("name", "argv", "env"), CASES, ids=[case[0] for case in CASES])
def test_bad_input_ends_in_one_line(name, argv, env, tmp_path):
    files = _files(tmp_path)
    command = [sys.executable, "-m", "nesyctl"]
    command += [arg if isinstance(arg, bytes) else arg.format(**files) for arg in argv]
    done = subprocess.run(command, capture_output=True, timeout=CASE_TIMEOUT_S, cwd=tmp_path,
                          env={**os.environ, **env})
    stderr = done.stderr.decode("utf-8", "replace")
    lines = [line for line in stderr.splitlines() if line.strip()]
    assert done.returncode in (1, 2), (name, done.returncode, stderr[-2000:])
    assert "Traceback" not in stderr, stderr[-3000:]
    assert len(lines) == 1 and lines[0].startswith("nesyctl: error:"), stderr
