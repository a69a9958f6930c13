"""The report renders from saved results only, and every figure loads in a real browser."""
import re
import shutil
import subprocess

import pytest

from verification.report.build import build_report
from verification.report.compute import ReportSettings, compute_all
from verification.report.store import ResultStore


@pytest.fixture(scope="module")
def small_report(tmp_path_factory):
    """A report from the case and frequency sections (quick settings, a few seconds)."""
    root = tmp_path_factory.mktemp("report")
    store = ResultStore(root / "results")
    compute_all(store, ReportSettings(quick=True), sections=("case", "frequencies"))
    return build_report(store.all(), root / "out"), store


def test_report_reads_saved_results_and_resumes(small_report):
    """A second compute over the same store recomputes nothing (the saved records are
    returned unchanged, wall times included)."""
    path, store = small_report
    before = store.all()
    assert set(before) == {"case", "frequencies"}
    again = compute_all(store, ReportSettings(quick=True), sections=("case", "frequencies"))
    assert again == before
    text = path.read_text()
    assert "Agreement" in text and "ω1 no gravity" in text
    assert text.count("<img") >= 1


@pytest.mark.skipif(shutil.which("chromium") is None, reason="chromium is not installed")
def test_report_figures_load_in_headless_chromium(small_report, tmp_path):
    path, _ = small_report
    proc = subprocess.run(
        ["chromium", "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
         "--no-first-run", "--disable-background-networking", "--disable-component-update",
         "--disable-sync", f"--user-data-dir={tmp_path}", "--virtual-time-budget=5000",
         "--dump-dom", path.resolve().as_uri()],
        capture_output=True, text=True, timeout=120)
    total = re.search(r'data-images-total="(\d+)"', proc.stdout)
    ok = re.search(r'data-images-ok="(\d+)"', proc.stdout)
    assert total and ok, proc.stderr[-500:]
    assert int(total.group(1)) >= 1
    assert int(ok.group(1)) == int(total.group(1))


@pytest.mark.slow
def test_quick_report_end_to_end(tmp_path, capsys):
    """`beamcheck report --quick` computes every quick section, renders them with no
    section missing, and says which (if any) were unavailable."""
    import json

    from verification.cli import main
    assert main(["report", "--quick", "--out", str(tmp_path / "out"),
                 "--results", str(tmp_path / "results"), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["unavailable"] == []
    text = (tmp_path / "out" / "index.html").read_text()
    for heading in ("Agreement", "1. Case", "2. Linear", "3. Parametric", "4. Steady",
                    "5. Frequency-response", "6. Convergence", "Provenance"):
        assert heading in text
