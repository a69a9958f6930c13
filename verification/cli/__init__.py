"""``beamcheck`` command line: ``main(argv=None)``, one module per subcommand; the console
script is :func:`command`.

Results go to stdout (JSON with ``--json``); progress and logs go to stderr. Exit
status: 0 success (every verdict passes), 1 a verdict that did not pass or a computation
that failed, 2 bad input; each failure is one line on stderr (``--debug``: the traceback).
"""

from __future__ import annotations

import os

# The solvers make many tiny LAPACK calls: BLAS threads only add overhead (set before numpy).
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import argparse  # noqa: E402
import ast  # noqa: E402
import atexit  # noqa: E402
import gc  # noqa: E402
import importlib  # noqa: E402
import logging  # noqa: E402
import sys  # noqa: E402
from pathlib import Path  # noqa: E402

SUBCOMMANDS = (
    "case",
    "modes",
    "threshold",
    "simulate",
    "frc",
    "curve",
    "converge",
    "study",
    "crosscheck",
    "report",
    "auto",
    "backbone",
)


class _Parser(argparse.ArgumentParser):
    """argparse that reports errors in one line (exit code 2) and prints descriptions as
    written, so that the examples of a subcommand's docstring stay one per line."""

    def __init__(self, *args, **kwargs):
        kwargs.setdefault("formatter_class", argparse.RawDescriptionHelpFormatter)
        super().__init__(*args, **kwargs)

    def error(self, message):
        sys.stderr.write(f"{self.prog}: error: {message}\n")
        raise SystemExit(2)


class _Version(argparse.Action):
    """``--version``: the package version and the git commit of the code (read only when
    asked: it runs git)."""

    def __init__(self, option_strings, dest=argparse.SUPPRESS, **kwargs):
        super().__init__(option_strings, dest, nargs=0, **kwargs)

    def __call__(self, parser, namespace, values, option_string=None):
        from solvers.provenance import provenance

        info = provenance()
        dirty = ", modified" if info["git_dirty"] else ""
        sys.stdout.write(
            f"beamcheck {info['beamcheck_version']} (git {info['git_commit']}{dirty})\n"
        )
        parser.exit()


def build_parser(command: str | None = None, summaries: bool = True) -> argparse.ArgumentParser:
    """The parser with every subcommand listed, but only ``command``'s module imported
    and its options added: the others are listed with the first line of their module's
    docstring, read from the source (importing every module would load scipy, numba,
    matplotlib and dask on every call, ``--help`` included). ``summaries`` False leaves
    those lines out, for a call that will not print the list (parsing the sources takes
    longer than many a command)."""
    parser = _Parser(prog="beamcheck", description=__doc__.splitlines()[0])
    parser.add_argument("-v", "--verbose", action="store_true", help="debug logging on stderr")
    parser.add_argument(
        "--version", action=_Version, help="print the version and the git commit, then exit"
    )
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    for name in SUBCOMMANDS:
        if name != command:
            sub.add_parser(name, help=_summary(name) if summaries else None)
            continue
        module = importlib.import_module(f"verification.cli.{name}")
        p = sub.add_parser(name, help=module.__doc__.splitlines()[0], description=module.__doc__)
        module.add_args(p)
        p.set_defaults(_run=module.run)
    return parser


def _summary(name: str) -> str:
    """The first line of subcommand ``name``'s module docstring, without importing it."""
    source = (Path(__file__).parent / f"{name}.py").read_text(encoding="utf-8")
    return ast.get_docstring(ast.parse(source)).splitlines()[0]


def _command(argv: list) -> str | None:
    """The subcommand named in ``argv`` (the first word that is no option: the global
    options take no value), or None."""
    return next((a for a in argv if not a.startswith("-")), None)


def _lists_commands(argv: list, command: str | None) -> bool:
    """Whether parsing ``argv`` may print the list of subcommands: no known subcommand,
    or a help option before it."""
    if command not in SUBCOMMANDS:
        return True
    return any(a in ("-h", "--help") for a in argv[: argv.index(command)])


def main(argv=None) -> int:
    """Run ``beamcheck`` with ``argv`` (default: the process's arguments) and return its
    exit status: 0 success, 1 a verdict that did not pass or a computation that failed
    (numerical failure, or an internal error), 2 bad input, 130 interrupted. Every
    failure is one line on stderr naming the command; ``--debug`` raises it instead (the
    traceback).

    Called without ``argv`` it runs as the process's own command (the ``beamcheck``
    script), and the process ends when it returns. The objects it creates (the
    libraries' modules first) then live until that exit, so they are frozen out of the
    garbage collector (``gc.freeze``): its full passes, the last one at the interpreter's
    exit, would otherwise traverse them all. Until then, while the command's module and
    the libraries are imported, the collector is off: the objects of those imports live on,
    and its passes over them would free next to nothing. A caller that passes ``argv`` (a test,
    a script) keeps its collector as it was."""
    own_process = argv is None
    argv = sys.argv[1:] if argv is None else list(argv)
    debug = "--debug" in argv
    argv = [a for a in argv if a != "--debug"]
    if own_process:
        gc.disable()
    try:
        command = _command(argv)
        args = build_parser(command, _lists_commands(argv, command)).parse_args(argv)
    except SystemExit as stop:  # --help, --version, or a bad option
        return int(stop.code or 0)
    finally:
        if own_process:
            gc.freeze()
            gc.enable()
    _configure_logging(args.verbose)
    try:
        return _run(args, debug)
    finally:
        if own_process:
            gc.freeze()


def command() -> None:
    """The ``beamcheck`` console script: :func:`main` as the process's own command, then
    the end of the process without the interpreter's teardown. That teardown frees every
    module's objects one by one (after a frequency response, thousands of arrays and
    compiled kernels, in pages a forked worker has left copy-on-write) and gives the
    system back nothing it would not take back at the exit itself. What an exit owes
    still happens: the exit handlers run (logging's flush, weakref finalizers, those of
    the libraries), then the standard streams are flushed. Every command shuts down the
    worker pools it started before it returns."""
    status = main()
    atexit._run_exitfuncs()
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (BrokenPipeError, ValueError):  # a reader that has gone, a closed stream
            pass
    os._exit(status)


def _run(args: argparse.Namespace, debug: bool) -> int:
    """Run the parsed command; its exit status (see ``main``)."""
    where = f"beamcheck {args.command}"
    try:
        return int(args._run(args) or 0)
    except KeyboardInterrupt:
        sys.stderr.write(f"{where}: interrupted; finished points are kept in the cache\n")
        return 130
    except Exception as err:
        if debug:
            raise
        status, what = _classify(err)
        sys.stderr.write(f"{where}: {what}: {_one_line(err)}\n")
        return status


def _configure_logging(verbose: bool) -> None:
    """Warnings on stderr, and the progress lines (verification.progress) when stderr is
    no terminal; everything with ``-v``."""
    logging.basicConfig(
        level=logging.DEBUG if verbose else logging.WARNING,
        format="%(levelname)s %(name)s: %(message)s",
        stream=sys.stderr,
    )
    logging.getLogger("beamcheck.progress").setLevel(logging.INFO)


def _classify(err: Exception) -> tuple[int, str]:
    """(exit status, kind) of an exception that ends a command."""
    from physics.errors import BadInput, NumericalFailure

    if isinstance(err, BadInput):
        return 2, "error"
    if isinstance(err, NumericalFailure):
        return 1, "failed"
    return 1, (f"internal error ({type(err).__name__}; rerun with --debug for the traceback)")


def _one_line(err: Exception) -> str:
    return " ".join(str(err).split()) or type(err).__name__


if __name__ == "__main__":
    command()
