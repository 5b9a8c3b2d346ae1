"""The README's Python examples run as written; its Quick start has exactly two commands."""

import re

import pytest

from conftest import ROOT

README = (ROOT / "README.md").read_text()


def python_blocks(text):
    return re.findall(r"```python\n(.*?)```", text, re.S)


@pytest.mark.parametrize("code", python_blocks(README))
def test_readme_python_examples_run(code):
    if "build123d" in code or "cadquery" in code:
        pytest.importorskip("OCP")
    exec(compile(code, "README.md", "exec"), {"__name__": "readme_example"})


def test_quick_start_has_two_commands():
    section = README.split("## Quick start", 1)[1].split("\n## ", 1)[0]
    block = re.search(r"```sh\n(.*?)```", section, re.S).group(1)
    commands = [line for line in block.splitlines() if line.strip() and not line.startswith("#")]
    assert len(commands) == 2
    for cmd in commands:
        script = cmd.split()[1]
        assert (ROOT / script).is_file()
