"""Adaptive refinement of the cross-check (verification.crosscheck.refine) on synthetic
results, whose error bars follow laws chosen here, and the --levels and --no-refine paths
of the command; nothing is computed."""

from __future__ import annotations

import pytest

from physics.case import Case
from physics.errors import BadInput
from verification import crosscheck
from verification.cli import main
from verification.crosscheck import refine
from verification.crosscheck.levels import level_summary, parse_levels
from verification.verdicts import crosscheck_row

NAMES = ("omega1", "fold_w", "peak_psi")


def _entry(value, limit_error, H_error=None, extensibility=None, status="formal"):
    """A side entry as limits.modal_side / fem_side write it: the error bar the sum of its
    parts (the stiffness part a tenth of the extensibility correction)."""
    parts = [limit_error, H_error or 0.0, abs(extensibility or 0.0) / 10.0]
    entry = {
        "value": value,
        "error": sum(parts),
        "status": status,
        "resolution": "synthetic",
        "sequence": {},
        "limit": {"error": limit_error, "status": status},
    }
    if H_error is not None:
        entry["H_error"] = H_error
    if extensibility is not None:
        entry["extensibility"] = extensibility
    return entry


class Synthetic:
    """A runner whose FE H-error of peak_psi falls four-fold per 10 harmonics from 4e-4
    at H = 30 (tolerance 1e-4 of the value 1: decided from H = 50), and whose fold_w, decided
    at H = 30, moves with H (a refinement must not carry that change into it)."""

    def __init__(self):
        self.calls = []

    def __call__(self, case, **kwargs):
        self.calls.append(kwargs)
        H = kwargs.get("fem_n_harmonics", crosscheck.FE_HARMONICS)
        h_error = 4e-4 * 0.25 ** ((H - 30) / 10)
        modal = {
            "omega1": _entry(1.8, 1e-8),
            "fold_w": _entry(0.5, 1e-8, H_error=1e-9),
            "peak_psi": _entry(1.0, 1e-7, H_error=1e-8),
        }
        fem = {
            "omega1": _entry(1.8, 1e-8, extensibility=1e-7),
            "fold_w": _entry(0.5 + 1e-6 * (H - 30), 1e-8, H_error=1e-9, extensibility=1e-7),
            "peak_psi": _entry(1.0, 1e-7, H_error=h_error, extensibility=1e-6),
        }
        rows = [crosscheck_row(n, modal[n], fem[n], crosscheck.TOLERANCE[n]) for n in NAMES]
        return {
            "rows": rows,
            "modal": modal,
            "fem": fem,
            "failures": [],
            "success": True,
            "settings": {"fem_stiffness_check": 10.0, "fem_n_harmonics": H},
            "timing": dict.fromkeys(
                ("wall_time", "computed_worker_time", "modal_worker_time", "fem_worker_time"), 1.0
            ),
        }


def test_the_dominant_part_is_the_largest_or_the_one_whose_size_is_unknown():
    """peak_psi's bar is 4e-4 of FE H-correction against parts below 1e-6: that part;
    with the FE mesh limit unresolved the mesh (it blocks the verdict whatever the sizes)
    and the H-correction too, which alone exceeds the tolerance 1e-4 (but not one of
    1e-5, within it); a side without a value: nothing to refine."""
    result = Synthetic()(Case())
    row = result["rows"][2]
    modal, fem = result["modal"]["peak_psi"], result["fem"]["peak_psi"]
    parts = refine.error_parts("peak_psi", modal, fem, result["settings"])
    assert parts["fem_stiffness"] == pytest.approx(1e-7) and parts["fem_mesh"] == 1e-7
    asks = refine.dominant_parts(row, modal, fem, result["settings"])
    assert [(p, s) for p, s, _ in asks] == [("fem_harmonics", pytest.approx(4e-4))]
    assert "tolerance 0.0001" in asks[0][2]
    blocked = dict(fem, limit={"error": 1e-9, "status": "unresolved"})
    asks = refine.dominant_parts(row, modal, blocked, result["settings"])
    assert [p for p, *_ in asks] == ["fem_mesh", "fem_harmonics"]  # 4e-4 > 1e-4 besides
    small = dict(blocked, H_error=1e-5)
    asks = refine.dominant_parts(row, modal, small, result["settings"])
    assert [p for p, *_ in asks] == ["fem_mesh"]  # 1e-5 within the tolerance: the mesh only
    assert refine.dominant_parts(row, modal, dict(fem, value=None), result["settings"]) == []
    assert "fem_harmonics" not in refine.error_parts("omega1", modal, fem, {})


def test_next_resolution_raises_one_step_and_stops_at_the_cap():
    res = crosscheck.configuration(Case())
    assert refine.next_resolution("fem_harmonics", res) == {
        "fem_n_harmonics": (30, 40),
        "fem_n_harmonics_check": (40, 50),
    }
    assert refine.next_resolution("fem_mesh", res) == {
        "fem_n_el": ((3, 4), (3, 4, 5)),
        "fem_checked_n_el": ((), (4,)),
    }
    assert refine.over_cap(refine.next_resolution("modal_N", res)) == "modal_N"  # N <= 20
    assert refine.over_cap(refine.next_resolution("fem_mesh", res)) is None
    capped = dict(refine.CAPS, fem_n_harmonics=30)
    assert (
        refine.over_cap(refine.next_resolution("fem_harmonics", res), capped) == "fem_n_harmonics"
    )
    unchecked = crosscheck.configuration(Case(), fem_n_harmonics_check=0)
    assert refine.next_resolution("fem_harmonics", unchecked) == {
        "fem_n_harmonics_check": (None, 40)
    }


def test_refinement_raises_the_fe_harmonics_until_the_row_is_decided():
    """Two rounds (H 30 -> 40 -> 50); the rows decided at H = 30 keep their values."""
    runner = Synthetic()
    result = refine.run_refined(Case(), runner=runner)
    assert [r["verdict"] for r in result["rows"]] == ["agree"] * 3
    assert [c.get("fem_n_harmonics") for c in runner.calls] == [None, 40, 50]
    refinements = result["refinement"]["refinements"]
    assert [r["raised"]["fem_n_harmonics"] for r in refinements] == [
        {"from": 30, "to": 40},
        {"from": 40, "to": 50},
    ]
    assert all(r["rows"] == ["peak_psi"] and r["part"] == "fem_harmonics" for r in refinements)
    assert result["refinement"]["row_rounds"] == {"omega1": 0, "fold_w": 0, "peak_psi": 2}
    assert result["fem"]["fold_w"]["value"] == result["rows"][1]["fem"]["value"] == 0.5
    assert result["refinement"]["needs"] == []
    assert len(result["refinement"]["round_wall_times"]) == 3


def test_refinement_stops_at_the_budget_and_at_a_cap_saying_what_is_needed():
    runner = Synthetic()
    spent = refine.run_refined(Case(), budget=0.0, runner=runner)
    assert len(runner.calls) == 1 and spent["rows"][2]["verdict"] == "unresolved"
    (need,) = spent["refinement"]["needs"]
    assert need["quantity"] == "peak_psi" and need["raise"]["fem_n_harmonics"]["to"] == 40
    assert "budget" in need["why"]
    runner = Synthetic()
    capped = refine.run_refined(Case(), runner=runner, caps=dict(refine.CAPS, fem_n_harmonics=40))
    assert len(runner.calls) == 2 and capped["refinement"]["rounds"] == 1
    (need,) = capped["refinement"]["needs"]
    assert need["raise"]["fem_n_harmonics"] == {"from": 40, "to": 50}
    assert "cap fem_n_harmonics 40" in need["why"]


def test_a_decided_cross_check_is_run_once_and_returned_unchanged():
    """Every row agrees at the defaults: one run, no refinement, the same rows and sides."""
    runner = Synthetic()
    caps = dict(refine.CAPS)
    fine = {"fem_n_harmonics": 50, "fem_n_harmonics_check": 60}
    first = runner(Case(), **fine)
    result = refine.run_refined(Case(), runner=runner, caps=caps, **fine)
    assert len(runner.calls) == 2  # the call above and the refined run's only one
    for key in ("rows", "modal", "fem", "settings", "failures"):
        assert result[key] == first[key]
    assert result["refinement"]["refinements"] == []


def test_no_refine_runs_the_cross_check_once_without_refinement(monkeypatch, capsys):
    calls = []
    runner = Synthetic()

    def once(case, **kwargs):
        calls.append(kwargs)
        return dict(runner(case), case=case.to_dict())

    monkeypatch.setattr(crosscheck, "run", once)
    monkeypatch.setattr(refine, "run_refined", lambda *a, **k: pytest.fail("refined"))
    assert main(["crosscheck", "--no-refine", "--no-progress", "--json"]) == 1
    assert len(calls) == 1 and "refinement" not in capsys.readouterr().out


def test_levels_parse_ranges_and_lists():
    assert parse_levels("0.13:0.30:8") == pytest.approx(
        [0.13 + 0.17 * i / 7 for i in range(8)], abs=1e-12
    )
    assert parse_levels("0.15, 0.2") == (0.15, 0.2)
    for bad in ("0.3:0.1:x", "0.3:0.1:3", "0.1:0.3:1", "0.1,,0.2", "0.1,0.1", "0:0.2:3", "inf"):
        with pytest.raises(BadInput):
            parse_levels(bad)


def test_levels_run_each_level_and_summarise_each_quantity(monkeypatch, capsys):
    import json

    runner, seen, run_refined = Synthetic(), [], refine.run_refined

    def refined(case, **kwargs):
        seen.append(case.level_g_rms)
        return dict(run_refined(case, runner=runner), case=case.to_dict())

    monkeypatch.setattr(refine, "run_refined", refined)
    assert main(["crosscheck", "--levels", "0.15,0.2", "--no-progress", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert seen == pytest.approx([0.15, 0.2]) and len(out["levels"]) == 2
    assert [e["level"] for e in out["summary"]["peak_psi"]] == [0.15, 0.2]
    assert out["passed"] and out["summary"] == level_summary((0.15, 0.2), out["levels"])
