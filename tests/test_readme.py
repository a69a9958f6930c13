"""The README's quick starts run as written: every block marked ``<!-- under a minute -->``
is executed, the Python one in-process and each ``beamcheck`` line through
``verification.cli.main``; each must succeed (exit code 0) and, with ``--json``, write
the keys docs/reference/json.md documents for its subcommand. No timing is asserted."""

import contextlib
import io
import json
import re
import shlex
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "docs" / "_ext"))
from beamcheck_docs.jsonkeys import documented_keys, missing_keys  # noqa: E402

MARKER = "<!-- under a minute -->"
_BLOCK = re.compile(re.escape(MARKER) + r"\s*\n```(\w*)\n(.*?)\n```", re.S)


def quick_start_blocks() -> list[tuple[str, str]]:
    """(language, code) of every marked block of the README."""
    return _BLOCK.findall((ROOT / "README.md").read_text(encoding="utf-8"))


def quick_start_commands() -> list[list[str]]:
    """The argv (after ``beamcheck``) of every command line of the marked plain blocks."""
    commands = []
    for language, code in quick_start_blocks():
        if language == "python":
            continue
        for line in code.splitlines():
            words = shlex.split(line, comments=True)
            if words and Path(words[0]).name == "beamcheck":
                commands.append(words[1:])
    return commands


def test_readme_marks_a_python_and_a_command_line_quick_start():
    languages = [language for language, _ in quick_start_blocks()]
    assert "python" in languages and len(quick_start_commands()) >= 3


def test_readme_python_quick_start_runs():
    (code,) = [code for language, code in quick_start_blocks() if language == "python"]
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        exec(compile(code, "README.md", "exec"), {"__name__": "readme"})
    assert out.getvalue().strip()


@pytest.mark.parametrize("argv", quick_start_commands(), ids=" ".join)
def test_readme_command_runs(argv, capsys):
    from verification.cli import main

    assert main(argv) == 0
    if "--json" in argv:
        output = json.loads(capsys.readouterr().out)
        documented = documented_keys((ROOT / "docs/reference/json.md").read_text())
        assert not missing_keys(output, documented[argv[0]])
