"""The README's Python examples run as written (with the real embedded model)."""

import re
from pathlib import Path

import pytest

README = Path(__file__).resolve().parents[1] / "README.md"


def _python_blocks() -> list[str]:
    return re.findall(r"```python\n(.*?)```", README.read_text(), flags=re.S)


def test_readme_has_the_two_command_quick_start():
    text = README.read_text()
    quick = text.split("## Quick start", 1)[1].split("```bash\n", 1)[1].split("```", 1)[0]
    commands = [line for line in quick.splitlines() if line.strip()]
    assert len(commands) == 2
    assert "nesyctl reproduce" in commands[0] and "pytest" in commands[1]
    ci = (README.parent / ".ci" / "run").read_text()
    assert "python3 -m pytest -q" in ci and "scripts/install.sh" in ci


@pytest.mark.slow
@pytest.mark.parametrize("index", range(len(_python_blocks())))
def test_readme_python_example_runs(index, capsys):
    block = _python_blocks()[index]
    expected = re.search(r"# prints: (\S+)", block)
    assert expected, "each README example says what it prints first (# prints: ...)"
    exec(compile(block, f"README.md[python {index}]", "exec"), {})
    printed = capsys.readouterr().out.split()
    assert printed and printed[0] == expected.group(1)  # e.g. True: the instruction understood, the goal reached
