"""The report: sections computed and saved, their verdicts computed from the saved data and
saved (verification.verdicts), the page rendered from saved results only, failures shown
first and reflected in the exit status, every figure loading in a real browser."""

import json
import re
import shutil
import subprocess

import numpy as np
import pytest

from verification import verdicts
from verification.cli import main
from verification.report import schedule
from verification.report.render import build_report
from verification.report.schedule import VERDICTS, compute_all
from verification.report.settings import ReportSettings
from verification.store import ResultStore

SMALL = ("case", "frequencies")


@pytest.fixture(scope="module")
def small_report(tmp_path_factory):
    """A report from the case and frequency sections (quick settings, a few seconds)."""
    root = tmp_path_factory.mktemp("report")
    store = ResultStore(root / "results")
    records = compute_all(store, ReportSettings(quick=True), sections=SMALL)
    path, failures = build_report(records, root / "out")
    assert failures == []
    return path, store, records


def test_report_reads_saved_results_and_resumes(small_report):
    """A second compute over the same store recomputes no section (the saved records are
    returned unchanged, wall times included); the page shows the saved agreement rows."""
    path, store, before = small_report
    again = compute_all(store, ReportSettings(quick=True), sections=SMALL)
    assert {k: v for k, v in again.items() if k != VERDICTS} == {
        k: v for k, v in before.items() if k != VERDICTS
    }
    text = path.read_text()
    assert "Agreement" in text and "ω1 no gravity" in text
    assert text.count("<img") >= 1


def test_small_report_verdicts_are_saved_and_all_pass(small_report):
    """The frequency section's agreement rows (modal against the exact roots and the
    paper, FE on 32 or more linear elements: none with --quick's meshes) are computed at
    compute time, saved as the verdicts record, and all pass."""
    _, store, _ = small_report
    saved = store.load(VERDICTS)["data"]
    assert [r["quantity"] for r in saved["agreement"]] == [
        "ω1 no gravity",
        "ω1 gravity",
        "ω1 gravity",
    ]
    assert all(r["verdict"] == "pass" for r in saved["agreement"])
    assert saved["passed"] and saved["problems"] == []


def test_a_broken_tolerance_fails_the_report_and_shows_its_row_first(tmp_path, monkeypatch, capsys):
    """With the modal frequency tolerance broken (1e-12) `beamcheck report --quick` writes
    the page, lists the failing rows in the box at its top and exits 1; --allow-failures
    exits 0 with the same page."""
    monkeypatch.setattr(schedule, "default_sections", lambda settings: SMALL)
    monkeypatch.setattr(verdicts, "MODAL_FREQUENCY_TOL", 1e-12)
    args = [
        "report",
        "--quick",
        "--out",
        str(tmp_path / "out"),
        "--results",
        str(tmp_path / "results"),
        "--json",
    ]
    assert main(args) == 1
    summary = json.loads(capsys.readouterr().out)
    assert not summary["passed"] and summary["agreement"]["fail"] == 2
    text = (tmp_path / "out" / "index.html").read_text()
    box = text[text.index("<div class='failures'>") : text.index("</div>")]
    assert text.index("<div class='failures'>") < text.index("<nav>")
    assert "ω1 no gravity (modal N=12 vs exact root): fail" in box
    assert main(args + ["--allow-failures", "--no-compute"]) == 0


def test_a_failing_section_is_recorded_shown_first_and_exits_1(tmp_path, monkeypatch, capsys):
    """A section that raises is saved as failed with its reason, shown at the top of the
    page, the other sections are intact, and the command exits 1; the failed section is
    not fresh, so the next run computes it again."""
    from verification.report.sections import linear

    def broken(settings):
        raise RuntimeError("injected failure")

    monkeypatch.setattr(schedule, "default_sections", lambda settings: SMALL)
    monkeypatch.setattr(linear, "section_frequencies", broken)
    args = [
        "report",
        "--quick",
        "--out",
        str(tmp_path / "out"),
        "--results",
        str(tmp_path / "results"),
        "--json",
    ]
    assert main(args) == 1
    summary = json.loads(capsys.readouterr().out)
    assert summary["problems"] == ["section frequencies failed: RuntimeError: injected failure"]
    store = ResultStore(tmp_path / "results")
    assert store.load("frequencies")["status"] == "failed"
    assert store.load("case")["data"]["levels"]  # intact
    text = (tmp_path / "out" / "index.html").read_text()
    assert "section frequencies failed: RuntimeError: injected failure" in text
    assert "1. Case" in text
    assert not schedule.fresh(store, "frequencies", store.load("frequencies")["inputs"])


def test_study_sections_have_their_points_computed_in_the_report_pool(tmp_path, monkeypatch):
    """A study section's points run as tasks of the report's pool, written to the study
    cache; the section itself then finds every point there and computes none."""
    from physics.case import Case
    from verification.report.sections import studies

    omega1 = [
        (
            "omega",
            {
                "model": "modal",
                "axis": "N",
                "resolution": {"N": (2, 3, 4)},
                "quantities": ("omega1",),
                "case": Case.paper(),
            },
        )
    ]
    monkeypatch.setattr(studies, "convergence_runs", lambda settings: omega1)
    store = ResultStore(tmp_path / "results")
    tasks = schedule.study_tasks(
        ("convergence",), ReportSettings(quick=True), str(tmp_path / "cache")
    )
    assert len(tasks) == 3
    out = compute_all(store, ReportSettings(quick=True), sections=("convergence",))
    study = out["convergence"]["data"]["omega"]["study"]
    assert study["n_points"] == study["n_cached"] == 3 and study["n_computed"] == 0


def test_report_study_tasks_plan_each_point_once(tmp_path):
    """The convergence section's branch values against N are the cross-check's modal
    points (fold_Omega and the three peaks at N = 6 to 20): the plan holds each point of
    both sections once, in one task per shared computation."""
    from verification.crosscheck import MODAL_N, REGISTRY
    from verification.report.sections import studies

    settings = ReportSettings()
    names = ("convergence", "crosscheck_0.20")
    tasks = schedule.study_tasks(names, settings, str(tmp_path))
    keys = [p.key for task in tasks.values() for p in task.points]
    conv, cross = (
        {p.key for study in studies.section_studies(name, settings) for p in study.points(REGISTRY)}
        for name in names
    )
    assert len(keys) == len(set(keys)) and set(keys) == conv | cross
    assert len(conv & cross) == 4 * len(MODAL_N)


def test_the_crosscheck_fe_branch_task_waits_for_the_report_fe_section(tmp_path):
    """The finest FE mesh of the 0.20 g cross-check is the report's FE model at its H: the
    task of its branch rows reads the stored response (verification.branches) the
    frc_fem_0.20 section writes, so the schedule runs it after that section."""
    from verification.crosscheck import stored_response_key

    settings = ReportSettings()
    tasks = schedule.study_tasks(("crosscheck_0.20",), settings, str(tmp_path))
    producers = schedule._response_sections(("frc_fem_0.20",), settings)
    readers = [
        label for label, task in tasks.items() if stored_response_key(task.first) in producers
    ]
    assert len(readers) == 1 and "4 el." in readers[0]


@pytest.mark.skipif(shutil.which("chromium") is None, reason="chromium is not installed")
def test_report_figures_load_in_headless_chromium(small_report, tmp_path):
    path, _, _ = small_report
    proc = subprocess.run(
        [
            "chromium",
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            f"--user-data-dir={tmp_path}",
            "--virtual-time-budget=5000",
            "--dump-dom",
            path.resolve().as_uri(),
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    total = re.search(r'data-images-total="(\d+)"', proc.stdout)
    ok = re.search(r'data-images-ok="(\d+)"', proc.stdout)
    assert total and ok, proc.stderr[-500:]
    assert int(total.group(1)) >= 1
    assert int(ok.group(1)) == int(total.group(1))


@pytest.mark.slow
def test_quick_report_end_to_end(tmp_path, capsys):
    """`beamcheck report --quick` computes every quick section, renders them, and every
    verdict passes: the agreement rows of every quick section are present (modal
    frequencies, threshold, the FE transients against the modal ones, the PD points at
    the three levels) and pass, nothing failed, exit 0."""
    assert (
        main(
            [
                "report",
                "--quick",
                "--out",
                str(tmp_path / "out"),
                "--results",
                str(tmp_path / "results"),
                "--json",
            ]
        )
        == 0
    )
    summary = json.loads(capsys.readouterr().out)
    assert summary["passed"] and summary["problems"] == []
    saved = ResultStore(tmp_path / "results").load(VERDICTS)["data"]
    quantities = [r["quantity"] for r in saved["agreement"]]
    expected = (
        ["ω1 no gravity", "ω1 gravity", "ω1 gravity", "threshold [g RMS]"]
        + [f"steady {k} (0.20 g, Ω=3.65), transient" for k in ("w_tip_max", "psi_tip_max")]
        + [f"PD Ω {side} {lv} g" for lv in verdicts.LEVELS for side in ("low", "high")]
    )
    assert quantities == expected
    assert all(r["verdict"] == "pass" for r in saved["agreement"])
    text = (tmp_path / "out" / "index.html").read_text()
    for heading in (
        "Agreement",
        "1. Case",
        "2. Linear",
        "3. Parametric",
        "4. Steady",
        "5. Frequency-response",
        "6. Convergence",
        "Provenance",
    ):
        assert heading in text


def _frc_record(fold_Omega, w, closed=True, elements=4):
    """A minimal saved FE frc section: one branch point, the fold, the tongue edges."""
    fold = {
        "kind": "fold",
        "Omega": fold_Omega,
        "w_tip_max": w,
        "psi_tip_max": 2.0 * w,
        "u_tip_max": w,
    }
    return {
        "success": closed,
        "message": "closed" if closed else "did not return",
        "wall_time": 1.0,
        "branch": [
            {"Omega": 3.7, "w_tip_max": w, "psi_tip_max": 2 * w, "u_tip_max": w, "hb_tail": 1e-5}
        ],
        "special_points": [fold],
        "counters": {"n_newton": 7},
        "tongue_edges": {"low": 3.623, "high": 3.6706 if closed else None},
        "mesh": {"n_el": elements, "order": 4},
        "n_harmonics": 30,
    }


def test_fe_refinement_rows_merge_the_frc_branch_and_pick_the_finest_closed_mesh(tmp_path):
    """The mesh table holds the frc_fem_0.20 branch (default mesh) with the refinement
    rows, in order; the FE side of the FE-vs-modal agreement is the finest mesh whose
    branch closed; a row keeps the fold, the tongue edges and the failure message."""
    rows = [
        verdicts.refinement_row(_frc_record(3.8352, 0.8345), 8, 4, 30),
        verdicts.refinement_row(_frc_record(3.9, 0.7, closed=False), 16, 4, 30),
    ]
    results = {
        "fe_hb_elements": {"data": {"axis": "elements", "rows": rows}},
        "frc_fem_0.20": {"data": _frc_record(3.8384, 0.8352)},
        "frc_modal_0.20": {"data": _frc_record(3.8346, 0.8342)},
    }
    merged = verdicts.fe_rows(results, "fe_hb_elements")
    assert [r["n_el"] for r in merged] == [4, 8, 16]
    assert merged[0]["fold_Omega"] == 3.8384 and merged[2]["bp_high"] is None
    finest = verdicts.finest_fe_row(results)
    assert finest["n_el"] == 8 and finest["w_tip_max"] == 0.8345
    text = build_report(results, tmp_path)[0].read_text()
    assert f"{100 * (3.8352 / 3.8346 - 1):+.3f} %" in text  # Δ fold Ω of 8 el.
    assert "did not return" in text


def test_stable_difference_interpolates_at_equal_omega_on_the_stable_parts():
    """Branch a: y = Omega (stable up to 3.8); branch b: y = 2 Omega - 3 on a coarser grid
    (stable up to 3.75, last stable point 3.74): a - b = 3 - Omega exactly (b is linear,
    so interpolation is exact) at a's 13 stable Omegas 3.62, 3.63, ..., 3.74 inside b's
    stable range; unstable points take no part."""
    from analysis.compare import stable_difference

    a = [{"Omega": om, "w": om, "stable": om <= 3.8} for om in np.linspace(3.6, 3.9, 31)]
    b = [{"Omega": om, "w": 2 * om - 3, "stable": om <= 3.75} for om in np.linspace(3.62, 3.9, 8)]
    Omega, diff = stable_difference(a, b, "w")
    assert np.allclose(Omega, np.linspace(3.62, 3.74, 13))
    assert np.allclose(diff, 3.0 - Omega, atol=1e-12)


def test_report_has_contents_and_fe_minus_modal_plots(tmp_path):
    """Every h2/h3 heading has an anchor listed in the contents; with an FE and a modal
    curve at one level the page shows both curves and their difference plot."""

    def curve(shift):
        pts = [
            {
                "Omega": om,
                "w_tip_max": om - 3.6 + shift,
                "psi_tip_max": 2 * (om - 3.6),
                "u_tip_max": om - 3.6,
                "stable": om < 3.8,
            }
            for om in np.linspace(3.62, 3.85, 24)
        ]
        return {
            "branch": pts,
            "special_points": [],
            "success": True,
            "wall_time": 1.0,
            "mesh": {"n_el": 4, "order": 4},
            "n_harmonics": 30,
        }

    results = {"frc_modal_0.15": {"data": curve(0.0)}, "frc_fem_0.15": {"data": curve(1e-3)}}
    text = build_report(results, tmp_path)[0].read_text()
    assert "<nav>" in text and "alt='FE minus modal 0.15 g'" in text
    ids = re.findall(r"<h[23] id='(sec\d+)'>", text)
    assert ids and all(f"href='#{i}'" in text for i in ids)


def test_fe_order_section_renders_and_its_row_is_an_agreement_row(tmp_path):
    """A small order study (semicircle: 2 reference elements, p = 2..4) renders as a table
    and a plot, and its best error within 60 unknowns becomes an agreement row."""
    from verification.fe_order import order_study

    study = order_study("semicircle", reference_mesh=2, h_meshes=(1, 2), p_orders=(2, 3, 4))
    assert study["p_refinement"][-1]["error"] < study["p_refinement"][0]["error"] / 100
    results = {"fe_order": {"data": {"studies": [study], "slenderness": 945.0}}}
    rows = verdicts.agreement(results)
    assert len(rows) == 1 and rows[0]["value"] == study["p_refinement"][-1]["error"]
    text = build_report(results, tmp_path)[0].read_text()
    assert "semicircle" in text and "<img" in text and "L/h = 945" in text


def _curves(minimum):
    def point(Omega, level):
        return {
            "Omega": Omega,
            "a_x": level * 0.42,
            "level_g_rms": level,
            "w_tip": 0.0,
            "psi_tip": 0.0,
            "u_tip": 0.0,
        }

    return point, {
        "levels": [0.12, 0.30],
        "tongue": {
            "points": [point(3.61, 0.3), point(3.645, 0.1233), point(3.69, 0.3)],
            "special_points": [minimum],
            "wall_time": 1.0,
        },
        "fold": {
            "points": [point(3.70, 0.13), point(3.85, 0.3)],
            "special_points": [],
            "wall_time": 1.0,
        },
        "response": [
            {
                "Omega": 3.75,
                "special_points": [{"kind": "fold", "level_g_rms": 0.14}],
                "branch": [
                    {"level_g_rms": lv, "w_tip_max": 0.7 + lv, "psi_tip_max": 1.4, "stable": True}
                    for lv in (0.14, 0.2, 0.3)
                ],
            }
        ],
    }


def test_curves_rows_check_the_tongue_minimum_against_the_threshold(tmp_path):
    """The two-parameter section renders both plots and its agreement row compares the
    tongue's located minimum with the linear Floquet threshold at 1e-8: equal passes,
    a 1e-6 relative offset fails."""
    minimum = {
        "kind": "minimum",
        "Omega": 3.645,
        "a_x": 0.0518741,
        "level_g_rms": 0.1233,
        "located": True,
    }
    point, curves = _curves(minimum)
    for a_x, verdict in ((minimum["a_x"], "pass"), (minimum["a_x"] * (1 + 1e-6), "fail")):
        results = {
            "curves": {"data": curves},
            "threshold": {
                "data": {"rows": [{"N": 6, "a_x": a_x, "level_g_rms": 0.1231}], "paper": 0.1233}
            },
        }
        rows = [r for r in verdicts.agreement(results) if r["quantity"].startswith("tongue")]
        assert len(rows) == 1 and rows[0]["verdict"] == verdict
    html = build_report({"curves": {"data": curves}}, tmp_path)[0].read_text()
    assert (
        "Two-parameter curves" in html
        and html.count("alt='curves'") == 1
        and html.count("alt='response against the level'") == 1
    )
    # with the FE curves (report --full) drawn over them; FE minus modal fold Omega
    # against the level is the cross-check along the level's, which the section points to
    curves["fold"]["points"] = [point(3.85, 0.3), point(3.70, 0.13), point(3.60, 0.3)]
    fe = {
        "model": "FE reissner 4 el. p=4",
        "tongue": curves["tongue"],
        "fold": {
            "points": [
                point(Omega * (1 + rel), level)
                for Omega, level, rel in (
                    (3.70, 0.13, 1e-4),
                    (3.775, 0.215, 1e-4),
                    (3.85, 0.3, 1e-4),
                    (3.65, 0.215, 2e-4),
                )
            ],
            "special_points": [],
            "wall_time": 2.0,
        },
    }
    html = build_report({"curves": {"data": curves}, "curves_fem": {"data": fe}}, tmp_path)[
        0
    ].read_text()
    assert "FE reissner 4 el. p=4" in html
    assert "“Cross-check along the level”" in html and "FE points" not in html


def test_steady_rows_check_time_integration_extrapolated_against_the_branch(tmp_path):
    """The steady section renders the integrators' dt-extrapolated steady states of both
    models (modal from its own section, FE from the frc_fem_0.20 section), and there is
    one agreement row per model, frequency and amplitude at TIME_INTEGRATION_TOL: a
    difference of 1e-6 passes, 1e-3 fails."""

    def block(label, offset):
        keys = ("w_tip_max", "psi_tip_max", "u_tip_max")
        row = {
            "Omega": 3.70,
            "steps_per_period": [100, 200, 400],
            "method": "newmark",
            "rho_inf": 1.0,
            "branch": {k: 1.0 for k in keys},
            "newton_iterations": [4, 5, 5],
            "period_maps": 30,
            "wall_time": 2.0,
        }
        row.update(
            {
                k: {
                    "sequence": [1.004, 1.001, 1.00025],
                    "limit": {"value": 1.0 + offset, "error": 2.5e-4},
                    "relative_difference": offset,
                    "finest_relative_difference": 2.5e-4,
                }
                for k in keys
            }
        )
        return {"label": label, "n_harmonics": 30, "rows": [row]}

    results = {
        "steady_modal": {
            "data": {"label": "modal N=6", "runs": [], "time_integration": block("modal N=6", 1e-6)}
        },
        "frc_fem_0.20": {"data": {"time_integration": block("FE", 1e-3)}},
    }
    rows = [r for r in verdicts.agreement(results) if "time integration" in r["quantity"]]
    assert len(rows) == 6 and all(r["tolerance"] == verdicts.TIME_INTEGRATION_TOL for r in rows)
    assert [r["verdict"] for r in rows] == ["pass"] * 3 + ["fail"] * 3
    html = build_report(results, tmp_path)[0].read_text()
    assert "extrapolated in the time step" in html


def test_saved_records_are_strict_json(small_report):
    """Every saved record parses with a parser that refuses NaN and Infinity."""

    def refuse(token):
        raise ValueError(f"non-finite number {token} in strict JSON")

    _, store, _ = small_report
    for path in store.root.glob("*.json"):
        json.loads(path.read_text(), parse_constant=refuse)
