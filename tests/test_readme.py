"""The README's commands work as printed, and the example scripts check themselves."""

from __future__ import annotations

import re
import runpy
import shlex

import pytest
from conftest import ROOT

from closedchain.cli import main

README = (ROOT / "README.md").read_text()


def console_blocks() -> list[tuple[str, list[str]]]:
    """(command, expected lines) for each ``$ closedchain ...`` line of a console block."""
    out = []
    for block in re.findall(r"```console\n(.*?)```", README, re.S):
        cmd, expect = None, []
        for line in block.splitlines():
            if line.startswith("$ "):
                if cmd:
                    out.append((cmd, expect))
                cmd, expect = line[2:], []
            elif line.strip() and line.strip() != "...":
                expect.append(line)
        if cmd:
            out.append((cmd, expect))
    return out


@pytest.mark.parametrize("cmd,expect", console_blocks(), ids=lambda x: x if isinstance(x, str)
                         else "")
def test_readme_console_commands(monkeypatch, capsys, tmp_path, cmd, expect):
    monkeypatch.chdir(ROOT)
    argv = shlex.split(cmd)
    if "--out" in argv:  # keep the work tree clean
        argv[argv.index("--out") + 1] = str(tmp_path / "out")
    assert argv[0] == "closedchain"
    assert main(argv[1:]) == 0
    got = capsys.readouterr().out.splitlines()
    for line in expect:  # every line the README shows is printed verbatim
        assert line in got, f"README shows {line!r}; closedchain printed:\n" + "\n".join(got)


def test_readme_setup_commands_match_ci():
    ci = (ROOT / ".ci" / "run").read_text()
    assert '.venv/bin/pip install ".[test]" && .venv/bin/python -m pytest' in README
    assert '.venv/bin/pip install --quiet ".[test]"' in ci and ".venv/bin/python -m pytest" in ci
    assert ".venv/bin/closedchain scan models/five_bar/five_bar.toml" in README


def test_readme_python_snippet_runs(monkeypatch):
    monkeypatch.chdir(ROOT)
    code = re.search(r"```python\n(.*?)```", README, re.S).group(1)
    exec(compile(code.replace("print(", "(lambda *a: None)("), "README", "exec"), {})


@pytest.mark.parametrize("script", sorted((ROOT / "scripts").glob("example_*.py")),
                         ids=lambda p: p.name)
def test_example_scripts(script):
    runpy.run_path(str(script), run_name="__main__")
