"""``beamcheck`` command line: ``main(argv=None)``, one module per subcommand.

Results go to stdout (JSON with ``--json``); progress and logs go to stderr. Bad input
exits with code 2 and one readable line on stderr.
"""
from __future__ import annotations

import os

# The solvers make many tiny LAPACK calls: BLAS threads only add overhead (set before numpy).
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import argparse  # noqa: E402
import importlib  # noqa: E402
import json  # noqa: E402
import logging  # noqa: E402
import sys  # noqa: E402

from solvers.results import to_jsonable  # noqa: E402

SUBCOMMANDS = ("case", "modes", "threshold", "simulate", "frc", "curve", "converge", "study",
               "crosscheck", "report")


class _Parser(argparse.ArgumentParser):
    """argparse that reports errors in one line (exit code 2)."""

    def error(self, message):
        sys.stderr.write(f"beamcheck: error: {message}\n")
        raise SystemExit(2)


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="beamcheck", description=__doc__.splitlines()[0])
    parser.add_argument("-v", "--verbose", action="store_true", help="debug logging on stderr")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    for name in SUBCOMMANDS:
        module = importlib.import_module(f"verification.commands.{name}")
        p = sub.add_parser(name, help=module.__doc__.splitlines()[0],
                           description=module.__doc__)
        module.add_args(p)
        p.set_defaults(_run=module.run)
    return parser


def emit(result: dict, as_json: bool, text: str) -> None:
    """Write a command's result: JSON on stdout with --json, else the human summary."""
    if as_json:
        sys.stdout.write(json.dumps(to_jsonable(result), indent=2) + "\n")
    else:
        sys.stdout.write(text.rstrip() + "\n")


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.DEBUG if args.verbose else logging.INFO,
                        format="%(levelname)s %(name)s: %(message)s", stream=sys.stderr)
    try:
        return int(args._run(args) or 0)
    except ValueError as err:
        sys.stderr.write(f"beamcheck: error: {err}\n")
        return 2
    except KeyboardInterrupt:
        sys.stderr.write("beamcheck: interrupted; finished points are kept in the cache\n")
        return 130


if __name__ == "__main__":
    raise SystemExit(main())
