"""The cross-check along the level in the report (--full: its section, verdicts and
page, on synthetic results), the budget inside a refinement round (a study stops starting
points at its deadline; a refined cross-check whose round is stopped keeps the rows it
could not decide unresolved with their need), and the refinement of a forced
configuration's cross-check at small resolutions."""

from __future__ import annotations

import functools
import json
import math
import shutil
import time
from pathlib import Path

import pytest

from physics.case import Case
from verification import crosscheck, verdicts
from verification.crosscheck import refine
from verification.crosscheck.levels import level_summary, parse_levels
from verification.quantities import QUANTITIES, Quantity
from verification.study import NOT_STARTED, Study, run_study

from .test_crosscheck_refine import Synthetic

#: A forced configuration resolved coarsely (modal N = 6 to 12; FE 1 and 2 elements of
#: order 4) with the FE branches at H = 4 checked at H = 6: the FE H-correction of the
#: branch rows (0.0014 of the tip rotation) dominates their error bars, and one raise of
#: the FE harmonics decides them.
COARSE = {
    "modal_N": (6, 8, 10, 12),
    "fem_n_el": (1, 2),
    "fem_n_harmonics": 4,
    "fem_n_harmonics_check": 6,
}
TRANSVERSE = Case.paper().with_excitation(level=0.06, direction=0.5 * math.pi)


def _sleeper(spec, case, marker_dir, until):
    """A quantity that sleeps past the monotonic time ``until`` (the clock is the
    machine's, shared by the worker processes) and leaves a marker."""
    time.sleep(max(until - time.monotonic(), 0.0) + 0.05)
    (Path(marker_dir) / f"N{spec.N}.done").write_text("")
    return float(spec.N)


def test_a_study_starts_no_point_after_its_deadline(tmp_path):
    """One worker, four points, a quantity that outlasts the deadline: the first point is
    computed and cached, the other three are not started (NOT_STARTED, not failed), and
    running again computes exactly those three."""
    deadline = time.monotonic() + 2.0
    quantity = Quantity(
        "sleeper",
        functools.partial(_sleeper, marker_dir=str(tmp_path), until=deadline),
        {"modal": ("N",)},
    )
    registry = {**QUANTITIES, "sleeper": quantity}
    study = Study.from_dict(
        {
            "name": "sleepy",
            "quantities": ["sleeper"],
            "models": ["modal"],
            "resolution": {"N": "1:4"},
        },
        registry,
    )
    cache = tmp_path / "cache"
    from verification.study import run_studies

    (first,) = run_studies(
        [study], registry, max_workers=1, cache=cache, progress=False, deadline=deadline
    )
    assert first.n_computed == 1 and len(list(cache.glob("*.json"))) == 1
    assert [r["error"] for r in first.rows if r["value"] is None] == [NOT_STARTED] * 3
    assert "not started" in first.message
    again = run_study(study, registry, max_workers=1, cache=cache, progress=False)
    assert again.success and again.n_cached == 1 and again.n_computed == 3


@pytest.fixture(scope="module")
def refined_run(tmp_path_factory):
    """The refined cross-check of COARSE in local processes, and its cache."""
    cache = tmp_path_factory.mktemp("refined") / "cache"
    return refine.run_refined(TRANSVERSE, cache=cache, progress=False, **COARSE), cache


@pytest.fixture
def refined(refined_run):
    return refined_run[0]


@pytest.mark.parametrize("case", [TRANSVERSE, Case.paper(level=0.2)])
def test_a_mesh_raise_finds_every_fe_point_of_the_coarser_meshes_in_the_cache(case):
    """Raising the FE mesh keeps the H-check on the finest mesh it raises from: every FE
    point of the meshes before the raise is a point after it (the same key, so cached),
    but those of the stiffness check where it moves to the new finest mesh."""

    def keys(**overrides):
        studies = crosscheck.crosscheck_studies(case, **overrides)
        return {p.key for s in studies if "fem" in s.name for p in s.points(crosscheck.REGISTRY)}

    res = crosscheck.configuration(case)
    raise_ = refine.next_resolution("fem_mesh", res)
    before, after = keys(), keys(**{field: to for field, (_, to) in raise_.items()})
    stiff = {
        p.key
        for s in crosscheck.crosscheck_studies(case)
        if s.name == "crosscheck-fem-stiff"
        for p in s.points(crosscheck.REGISTRY)
    }
    moved = stiff if res.fem_stiffness_n_el == res.fem_n_el[-1] else set()
    assert before - moved <= after and len(after) > len(before)


def test_refinement_of_a_forced_cross_check_raises_the_fe_harmonics_and_decides_it(refined):
    """Round 1 raises the FE harmonics (4 -> 14, check 6 -> 16) for the branch rows the FE
    H-correction leaves unresolved; it recomputes the FE branches only (the modal points
    and the FE linear rows come from the cache) and every row agrees."""
    ref = refined["refinement"]
    (first,) = ref["refinements"]
    assert first["part"] == "fem_harmonics" and first["round"] == 1
    assert first["raised"] == {
        "fem_n_harmonics": {"from": 4, "to": 14},
        "fem_n_harmonics_check": {"from": 6, "to": 16},
    }
    assert set(first["rows"]) == set(crosscheck.BRANCH_NAMES)
    assert ref["needs"] == [] and ref["interrupted"] is None
    assert all(r["verdict"] == "agree" for r in refined["rows"]), refined["rows"]
    assert ref["row_rounds"] == {
        name: int(name in crosscheck.BRANCH_NAMES) for name in crosscheck.quantity_names(TRANSVERSE)
    }
    by_study = {s["name"]: s for s in refined["study"]}
    assert by_study["crosscheck-modal"]["n_computed"] == 0  # round 1: cached
    assert by_study["crosscheck-modal-H"]["n_computed"] == 0
    fem = [s for name, s in by_study.items() if name.startswith("crosscheck-fem")]
    assert sum(s["n_cached"] for s in fem) == 2 * len(fem)  # omega1 with and without gravity
    assert ref["round_points"][1]["computed"] == sum(s["n_computed"] for s in fem)


def test_a_refined_cross_check_on_a_dask_cluster_equals_the_local_one(refined, tmp_path):
    """The same rows (to round-off: the same code on other processes) and the same
    refinement record on a dask LocalCluster of two workers."""
    pytest.importorskip("distributed")
    remote = refine.run_refined(
        TRANSVERSE, scheduler="local", cache=tmp_path / "dask", progress=False, **COARSE
    )
    for local_row, remote_row in zip(refined["rows"], remote["rows"], strict=True):
        for key in ("difference", "combined_error"):
            assert remote_row[key] == pytest.approx(local_row[key], rel=1e-12, abs=1e-15)
        assert remote_row["verdict"] == local_row["verdict"]
    for key in ("refinements", "needs", "row_rounds", "rounds"):
        assert remote["refinement"][key] == refined["refinement"][key]
    assert remote["settings"] == refined["settings"]


def test_a_round_stopped_by_the_budget_keeps_its_undecided_rows_with_their_need(
    refined_run, tmp_path
):
    """The budget is spent as round 1 starts (its deadline now; the cache holds the first
    run's points, those of the refined run without its round-1 points): no point of it
    starts, nothing fails, and the rows it was to refine keep their round-0 entries,
    unresolved, each with the raise it needs and the budget named."""
    _, source = refined_run
    cache = tmp_path / "cache"
    cache.mkdir()
    for path in source.glob("*.json"):
        parameters = json.loads(path.read_text())["inputs"].get("parameters", {})
        if parameters.get("fem_n_harmonics") != 14:
            shutil.copy(path, cache)

    def no_time_left(case, deadline=None, **kwargs):
        return crosscheck.run(
            case, deadline=None if deadline is None else time.monotonic(), **kwargs
        )

    result = refine.run_refined(
        TRANSVERSE, budget=60.0, runner=no_time_left, cache=cache, progress=False, **COARSE
    )
    once = crosscheck.run(TRANSVERSE, cache=cache, progress=False, **COARSE)
    ref = result["refinement"]
    assert ref["round_points"][0]["computed"] == 0  # the first run: cached
    assert ref["interrupted"] == 1 and ref["rounds"] == 1
    assert ref["round_points"][1]["computed"] == 0 and ref["round_points"][1]["not_started"] > 0
    assert result["failures"] == [] and result["settings"] == once["settings"]
    assert result["rows"] == once["rows"]
    unresolved = [r["quantity"] for r in once["rows"] if r["verdict"] == "unresolved"]
    assert sorted(n["quantity"] for n in ref["needs"]) == sorted(unresolved)
    for need in ref["needs"]:
        assert need["raise"]["fem_n_harmonics"] == {"from": 4, "to": 14}
        assert "the budget of 60 s was spent" in need["why"]


def _levels_result(levels=(0.15, 0.2)):
    """The cross-check along the level of the report's section, on the synthetic runner
    (its peak_psi decided at FE H = 50), one level left unresolved by a cap."""
    from verification.crosscheck.levels import crosscheck_levels

    out = crosscheck_levels(Case.paper(), levels, runner=_with_case(Synthetic()))
    capped = refine.run_refined(
        Case.paper(level=levels[-1]),
        runner=_with_case(Synthetic()),
        caps=dict(refine.CAPS, fem_n_harmonics=40),
    )
    out["levels"][-1] = capped
    out["summary"] = level_summary(levels, out["levels"])
    return out


def _with_case(runner):
    def run(case, **kwargs):
        return dict(runner(case, **kwargs), case=case.to_dict())

    return run


def test_report_schedules_the_levels_section_with_full_only():
    """With --full only; the default levels are those of --levels 0.13:0.30:8, and the
    pool plans the first round of every level."""
    from verification.report import schedule
    from verification.report.sections import studies
    from verification.report.settings import ReportSettings

    assert studies.CROSSCHECK_LEVELS in schedule.default_sections(ReportSettings(full=True))
    assert studies.CROSSCHECK_LEVELS not in schedule.default_sections(ReportSettings())
    assert studies.CROSSCHECK_LEVELS not in schedule.default_sections(ReportSettings(quick=True))
    assert ReportSettings().crosscheck_levels == parse_levels("0.13:0.30:8")
    small = ReportSettings(full=True, crosscheck_levels=(0.15, 0.2))
    planned = studies.section_studies(studies.CROSSCHECK_LEVELS, small)
    per_level = crosscheck.crosscheck_studies(Case.paper(level=0.2), fem_n_harmonics=30)
    assert len(planned) == 2 * len(per_level)


def test_levels_verdicts_name_each_level_and_the_need_of_an_unresolved_row():
    data = _levels_result()
    rows = verdicts.level_rows(data["levels"])
    assert len(rows) == 2 * len(data["levels"][0]["rows"])
    assert rows[0]["quantity"] == "omega1 at 0.15 g"
    assert rows[0]["level"] == pytest.approx(0.15, abs=1e-12)
    (open_row,) = [r for r in rows if r["verdict"] != "agree"]
    assert open_row["quantity"] == "peak_psi at 0.2 g"
    assert "fem_n_harmonics -> 50" in open_row["need"] and "cap" in open_row["need"]
    outcome = verdicts.outcome((), rows)
    assert not outcome["passed"]
    assert outcome["problems"] == [f"cross-check peak_psi at 0.2 g: unresolved, {open_row['need']}"]


def test_report_computes_saves_and_renders_the_levels_section(tmp_path, monkeypatch):
    """The section runs through crosscheck_levels (the command's path), is saved as strict
    JSON with its inputs, counts in the verdicts, and renders its figure, its table (one
    row per quantity, a cell per level) and the need of its unresolved row; the
    two-parameter section points to it instead of comparing the fold curves."""
    from verification.report import schedule
    from verification.report.render import build_report
    from verification.report.sections import studies
    from verification.report.settings import ReportSettings
    from verification.store import ResultStore

    data = _levels_result()
    monkeypatch.setattr(studies, "crosscheck_levels", lambda *a, **k: data)
    settings = ReportSettings(full=True, crosscheck_levels=(0.15, 0.2))
    store = ResultStore(tmp_path / "results")
    name, payload, wall = schedule._run_section(studies.CROSSCHECK_LEVELS, settings, "c")
    store.save(name, schedule.section_inputs(settings, name, "abc"), wall, **payload)
    text = (store.root / f"{name}.json").read_text()
    assert "NaN" not in text and '"git_commit": "abc"' in text
    result = schedule.compute_verdicts(store, [name])
    levels_checks = [r for r in result["crosscheck"] if r["section"] == name]
    assert len(levels_checks) == 6 and not result["passed"]
    records = {name: store.load(name), schedule.VERDICTS: store.load(schedule.VERDICTS)}
    page = build_report(records, tmp_path / "page")[0].read_text()
    assert "Cross-check along the level" in page
    assert "<img alt='cross-check along the level' src='data:image/png" in page
    assert page.count("<span class='pass'>agree</span>") == 5
    assert "fem_n_harmonics -&gt; 50" in page and "0.15 g" in page
