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
    exec(compile(_python_blocks()[index], f"README.md[python {index}]", "exec"), {})
    printed = capsys.readouterr().out.split()
    assert printed, "the example prints its result"
    if index == 0:
        assert printed[0] == "True"  # the instruction was understood and the goal reached
    else:
        assert printed[0] == "right_of"
