"""List the lines of the tracked files that narrate the project's history instead of
describing it: runs and their timings, before/after comparisons, dates, pointers to
issues, to numbered sections of the specification or to paragraphs of the README.

The project speaks of itself only: a docstring may state a cost law or a ratio that
explains a design choice, with the benchmark that measures it, but not what a run on some
day measured. This lists candidates for a reader to rewrite; a few may be fine (a ratio
with its benchmark).

Run: ``python docs/tools/check_history.py [PATH ...] [--strict]`` (default: every tracked
text file); prints ``path:line: [kind] text`` and a count per kind; with ``--strict`` exits
with 1 when it found any.
"""

from __future__ import annotations

import argparse
import re
import subprocess
from collections import Counter
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
_TIME = r"\d+(?:\.\d+)?\s?(?:s|ms|us|min|minutes?|seconds?|hours?|h)\b"
#: kind -> pattern of a line that narrates history
PATTERNS = {
    # (the word is split so that this file does not name it)
    "history word": re.compile(r"\bsess" r"ions?\b", re.I),
    "date": re.compile(r"\b20\d\d-[01]\d-[0-3]\d\b"),
    "before/after timing": re.compile(
        rf"{_TIME}[^.;]{{0,60}}?\b(?:instead of|against)\b[^.;]{{0,40}}?{_TIME}|"
        rf"\b(?:instead of|was|were)\s+{_TIME}",
        re.I,
    ),
    "run narration": re.compile(
        r"\bon this machine\b|\btoday\b|"
        r"\bmeasured (?:cold|idle|warm)\b|\bfresh clone\b",
        re.I,
    ),
    "issue pointer": re.compile(r"\bissues?\b\s*(?:#?\d+|:)|\(issue\b", re.I),
    "spec section": re.compile(r"\bSPEC\s+sections?\s+\d", re.I),
    "README pointer": re.compile(r"\(README\b|\bREADME[,:)]|\bREADME\s+\"|see README", re.I),
}
#: files that hold the patterns themselves
SKIP = {"docs/tools/check_history.py", "tests/test_docs.py"}
TEXT_SUFFIXES = {
    ".py",
    ".md",
    ".rst",
    ".txt",
    ".toml",
    ".cfg",
    ".ini",
    ".yml",
    ".yaml",
    ".html",
    ".css",
    ".js",
    "",
}


def tracked_files(root: Path = ROOT) -> list[Path]:
    names = subprocess.run(
        ["git", "ls-files"], cwd=root, capture_output=True, text=True, check=True
    ).stdout.split()
    return [root / n for n in names if n not in SKIP and Path(n).suffix in TEXT_SUFFIXES]


def findings(path: Path, text: str | None = None) -> list[tuple[int, str, str]]:
    """(line number, kind, line) of every narrating line of one file."""
    text = path.read_text(encoding="utf-8", errors="replace") if text is None else text
    lines, out = text.splitlines(), []
    for number, line in enumerate(lines, start=1):
        # with the next line, for a phrase broken across two; reported where it starts
        joined = line + " " + (lines[number].strip() if number < len(lines) else "")
        for kind, pattern in PATTERNS.items():
            match = pattern.search(joined)
            if match and match.start() < len(line):
                out.append((number, kind, line.strip()))
                break
    return out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("paths", nargs="*", type=Path)
    parser.add_argument("--strict", action="store_true", help="exit 1 when a line is found")
    args = parser.parse_args(argv)
    files = [p.resolve() for p in args.paths] or tracked_files()
    kinds = Counter()
    for path in files:
        for number, kind, line in findings(path):
            kinds[kind] += 1
            shown = path.relative_to(ROOT) if path.is_relative_to(ROOT) else path
            print(f"{shown}:{number}: [{kind}] {line[:160]}")
    total = sum(kinds.values())
    print(
        f"{total} lines"
        + (": " + ", ".join(f"{k} {v}" for k, v in kinds.most_common()) if total else "")
    )
    return 1 if args.strict and total else 0


if __name__ == "__main__":
    raise SystemExit(main())
