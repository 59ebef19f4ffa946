"""The README's commands work as printed, and the example scripts check themselves."""

from __future__ import annotations

import re
import runpy
import shlex
import textwrap

import pytest
from conftest import ROOT

from closedchain.cli import main

README = (ROOT / "README.md").read_text()


def console_blocks(text: str = README) -> list[tuple[str, list[str]]]:
    """(command, expected lines) for each ``$ closedchain ...`` line of a console block."""
    out = []
    for block in re.findall(r"```console\n(.*?)```", text, re.S):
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
    printed = capsys.readouterr().out.splitlines()
    got = [_roundoff(line) for line in printed]
    for line in expect:  # every line the README shows is printed verbatim
        assert _roundoff(line) in got, (f"README shows {line!r}; closedchain printed:\n"
                                        + "\n".join(printed))


def model_console_blocks() -> list[tuple[str, list[str]]]:
    """The ``info`` and ``modes`` lines of the model READMEs (their ``scan`` lines of slices
    and stacks take minutes; tests/test_slices.py and test_stewart_slice.py check those
    results)."""
    out = []
    for readme in sorted((ROOT / "models").glob("*/README.md")):
        out += [(c, e) for c, e in console_blocks(readme.read_text())
                if c.split()[1] in ("info", "modes")]
    return out


@pytest.mark.parametrize("cmd,expect", model_console_blocks(),
                         ids=lambda x: x if isinstance(x, str) else "")
def test_model_readme_console_commands(monkeypatch, capsys, tmp_path, cmd, expect):
    test_readme_console_commands(monkeypatch, capsys, tmp_path, cmd, expect)


def _roundoff(line: str) -> str:
    """The line with values at round-off level (below 1e-12, e.g. a lost σ printed as
    2.3e-16, whose digits depend on the BLAS) written as ``≈0``, and angles of ±π written
    as ``±π`` (a point refined onto an angle of π lands on either side of the wrap)."""
    line = re.sub(r"\b\d\.\d+e-(1[3-9]|[2-9]\d|\d{3})\b", "≈0", line)
    return re.sub(r"[+-]3\.1416\b", "±π", line)


def test_readme_setup_commands_match_ci():
    ci = (ROOT / ".ci" / "run").read_text()
    assert '.venv/bin/pip install ".[test]" && .venv/bin/python -m pytest' in README
    assert '.venv/bin/pip install --quiet ".[test]"' in ci and ".venv/bin/python -m pytest" in ci
    assert ".venv/bin/closedchain scan models/five_bar/five_bar.toml" in README


def python_blocks() -> list[str]:
    """Every ``python`` block of the README."""
    return [textwrap.dedent(c) for c in re.findall(r"```python\n(.*?)```", README, re.S)]


@pytest.mark.parametrize("code", python_blocks(), ids=lambda c: c.splitlines()[0][:40])
def test_readme_python_snippets_run(monkeypatch, tmp_path, code):
    """Every Python snippet of the README runs as shown (outputs into a temporary folder)."""
    monkeypatch.chdir(ROOT)
    code = code.replace("print(", "(lambda *a: None)(").replace('"sweep-out"', repr(
        str(tmp_path / "sweep-out")))
    exec(compile(code, "README", "exec"), {})


def test_readme_has_python_snippets():
    assert len(python_blocks()) >= 2


@pytest.mark.parametrize("script", sorted((ROOT / "scripts").glob("example_*.py")),
                         ids=lambda p: p.name)
def test_example_scripts(script):
    runpy.run_path(str(script), run_name="__main__")
