"""The notebook tutorial (docs/tutorials/notebook.md, a MyST notebook the docs build
executes): its code cells run top to bottom in one namespace, as a kernel runs them, and
what they compute is what the tutorial says."""

import re
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
TUTORIAL = ROOT / "docs" / "tutorials" / "notebook.md"


def code_cells(path: Path) -> list:
    """The sources of the ``{code-cell}`` blocks of a MyST notebook, in order."""
    return re.findall(r"^```\{code-cell\}[^\n]*\n(.*?)^```$", path.read_text(), re.M | re.S)


@pytest.fixture(scope="module")
def namespace(tmp_path_factory, monkeypatch_module):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    monkeypatch_module.chdir(tmp_path_factory.mktemp("tutorial"))
    ns = {"__name__": "__tutorial__"}
    for number, source in enumerate(code_cells(TUTORIAL), 1):
        exec(compile(source, f"{TUTORIAL.name}, cell {number}", "exec"), ns)
        plt.close("all")
    return ns


@pytest.fixture(scope="module")
def monkeypatch_module():
    with pytest.MonkeyPatch.context() as patch:
        yield patch


def test_tutorial_has_code_cells():
    """The extraction finds the notebook's cells (a changed cell syntax would run none)."""
    assert len(code_cells(TUTORIAL)) >= 12


@pytest.mark.slow
def test_tutorial_runs_and_its_results_hold(namespace):
    """Both branches close on the upper tongue edge; the two models' folds agree to 1e-3
    in Omega (the modal N = 4 and 2 FE elements of order 4 differ there by 1.1e-4 at
    H = 10 and 3.4e-4 at H = 20, while H = 10 itself is 2.3e-3 off H = 20: the bound
    holds the discretisations' difference, not the H-error they share); the loaded
    response equals the computed one; the cross-check has its 12 rows; the modal
    omega_1 converges at the observed order 3 (the Galerkin series of a tip-mass beam,
    verification.convergence) within 0.3."""
    modal, fe = namespace["modal"], namespace["fe"]
    assert modal.success and fe.success
    folds = [
        next(sp.lam for sp in r.branch.special_points if sp.kind == "fold") for r in (modal, fe)
    ]
    assert folds[1] == pytest.approx(folds[0], rel=1e-3)
    assert namespace["again"].to_dataframe().equals(namespace["points"])
    assert len(namespace["check"].to_dataframe()) == 12
    order = namespace["study"].to_dataframe(summary=True)["observed_order"].iloc[0]
    assert order == pytest.approx(3.0, abs=0.3)
    lines = namespace["axes"][0].get_lines()
    assert lines and all(np.isfinite(line.get_ydata()).any() for line in lines[:2])
