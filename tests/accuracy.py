"""A pytest plugin that follows accuracy as pytest-benchmark follows time.

An ``accuracy``-marked test takes the ``accuracy`` fixture and checks each benchmark
number through it::

    def test_modal_threshold_within_half_percent_of_paper(accuracy):
        accuracy.check("threshold [g RMS], modal N=6 vs paper", value, 0.1233, 5e-3)

Each check records (name, value, reference, error, tolerance) and asserts
error <= tolerance (relative by default). The rows travel with the test reports (also
from pytest-xdist workers); the run ends with their table (``pytest -m accuracy``), and
``--accuracy-json PATH`` writes them with the git commit, so that accuracy can be
compared from commit to commit.
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass
from pathlib import Path

import pytest

_KEY = "accuracy"


@dataclass(frozen=True)
class Row:
    """One checked benchmark number; ``error`` is relative to |reference| when
    ``relative``, else absolute."""

    test: str
    name: str
    value: float
    reference: float
    error: float
    tolerance: float
    relative: bool

    @property
    def passed(self) -> bool:
        return self.error <= self.tolerance


class Accuracy:
    """The fixture object: :meth:`check` records a row and asserts it."""

    def __init__(self, node):
        self._node = node

    def check(self, name: str, value, reference, tolerance: float, relative: bool = True) -> float:
        """Record ``value`` against ``reference`` and assert error <= tolerance.

        Parameters
        ----------
        name : what is compared, e.g. "omega_1 no gravity, modal N=12 vs exact root".
        value, reference : the computed and the reference number (finite).
        tolerance : largest accepted error (> 0), relative to |reference| when
            ``relative``, else absolute.

        Returns
        -------
        error : float, the recorded error.
        """
        value, reference = float(value), float(reference)
        if not tolerance > 0:
            raise ValueError(f"tolerance must be > 0, got {tolerance!r}")
        error = abs(value - reference)
        if relative:
            error /= abs(reference)
        row = Row(self._node.nodeid, name, value, reference, error, float(tolerance), relative)
        self._node.user_properties.append((_KEY, asdict(row)))
        assert math.isfinite(error) and row.passed, (
            f"{name}: {value!r} vs {reference!r}, {'relative ' if relative else ''}error "
            f"{error:.3g} > tolerance {tolerance:.3g}"
        )
        return error


@pytest.fixture
def accuracy(request) -> Accuracy:
    """Record and assert benchmark numbers (see :class:`Accuracy`)."""
    return Accuracy(request.node)


def pytest_addoption(parser):
    parser.addoption(
        "--accuracy-json",
        metavar="PATH",
        default=None,
        help="write the accuracy table (rows of the accuracy fixture) as JSON",
    )


def pytest_configure(config):
    if not hasattr(config, "workerinput"):  # the controller (or a run without xdist)
        config.pluginmanager.register(_Table(config), "accuracy-table")


class _Table:
    """Collects the rows of every test report (xdist ships ``user_properties`` from the
    workers) and prints and writes them at the end of the run."""

    def __init__(self, config):
        self.config = config
        self.rows = []

    def pytest_runtest_logreport(self, report):
        if report.when == "call":
            self.rows += [Row(**row) for key, row in report.user_properties if key == _KEY]

    def pytest_terminal_summary(self, terminalreporter):
        if not self.rows:
            return
        rows = sorted(self.rows, key=lambda r: (r.test, r.name))
        width = min(72, max(len(r.name) for r in rows))
        terminalreporter.section("accuracy")
        terminalreporter.write_line(
            f"{'benchmark':<{width}}  {'value':>14}  {'reference':>14}  "
            f"{'error':>9}  {'tolerance':>13}"
        )
        for r in rows:
            terminalreporter.write_line(
                f"{r.name[:width]:<{width}}  {r.value:14.8g}  {r.reference:14.8g}  "
                f"{r.error:9.2e}  {r.tolerance:9.1e} {'rel' if r.relative else 'abs'}"
                f"  {'ok' if r.passed else 'FAIL'}"
            )
        path = self.config.getoption("--accuracy-json")
        if path:
            _write_json(rows, Path(path))
            terminalreporter.write_line(f"accuracy table ({len(rows)} rows) written to {path}")


def _write_json(rows: list, path: Path) -> None:
    from solvers.provenance import provenance

    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(
        json.dumps(
            {"provenance": provenance(), "rows": [asdict(r) | {"passed": r.passed} for r in rows]},
            indent=1,
        )
    )
