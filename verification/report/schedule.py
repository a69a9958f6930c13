"""Computing the report: which sections a setting computes, in what order, on which
workers, and what is still fresh in the result store.

Each section is saved as soon as it finishes (verification.store), keyed by the settings
and the git commit, so an interrupted report resumes. A section that raises is saved as
failed, with its reason, and the others go on. The study sections (convergence,
cross-checks) have their points computed in the same pool, task by task, then assembled in
this process from the study cache. A cross-check task that reads the FE branch of a
frequency-response section (verification.branches) waits for that section, so the branch
is computed once. Last, the verdicts (verification.verdicts) are computed from the saved
sections and saved beside them.
"""

from __future__ import annotations

import json
import logging
import time
import traceback
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, ThreadPoolExecutor, wait
from dataclasses import asdict, dataclass

from analysis.models import ModelSpec
from physics.case import Case
from solvers.provenance import provenance
from verification import verdicts
from verification.branches import response_key
from verification.crosscheck import REGISTRY, stored_response_key
from verification.crosscheck import expected_cost as point_cost
from verification.report.progress import SectionProgress
from verification.report.sections import auto, backbone, linear, primary, response, studies
from verification.report.sections import time as time_sections
from verification.report.settings import ReportSettings
from verification.store import ResultStore
from verification.study import evaluate_task, pending_tasks, store_outcome

log = logging.getLogger(__name__)

#: The record of the verdicts, saved after the sections.
VERDICTS = "verdicts"
#: Seconds the progress bar expects for a study section whose points the pool computed,
#: a study point never timed before, a cross-check (or the refinement rounds of the
#: cross-check along the level, after the pool) and the convergence section.
STUDY_ASSEMBLY_COST = 2.0
STUDY_TASK_COST = 10.0
CROSSCHECK_COST = 300.0
CONVERGENCE_COST = 30.0


@dataclass(frozen=True)
class Section:
    """A report section: ``fn(settings, **kwargs)`` (also ``cache_dir`` when
    ``uses_cache``), its rough cost in seconds (longest first keeps both workers busy),
    whether --quick computes it, whether only --full does and whether only --quick does."""

    fn: object
    kwargs: tuple = ()
    cost: float = 10.0
    quick: bool = True
    full_only: bool = False
    quick_only: bool = False
    uses_cache: bool = False

    def __call__(self, settings: ReportSettings, cache_dir: str):
        extra = {"cache_dir": cache_dir} if self.uses_cache else {}
        return self.fn(settings, **dict(self.kwargs), **extra)


def section_registry(settings: ReportSettings) -> dict:
    """Every computed (non-study) section by name."""
    frc, fe = response.section_frc, (("model", "fem"),)
    out = {
        "case": Section(linear.section_case, cost=0.0),
        "frequencies": Section(linear.section_frequencies, cost=20.0),
        "threshold": Section(linear.section_threshold, cost=55.0),
        "steady_modal": Section(time_sections.section_steady, (("model", "modal"),), cost=30.0),
        # without --quick the FE time integration is that of the frc_fem section
        "steady_fem_reissner": Section(
            time_sections.section_steady, (("model", "fem"),), cost=60.0, quick_only=True
        ),
        "hb_modal": Section(response.section_hb_modal, cost=60.0, quick=False),
        "fe_hb_harmonics": Section(
            response.section_fe_hb_refinement,
            (("axis", "harmonics"),),
            cost=900.0,
            quick=False,
            full_only=True,
        ),
        "fe_hb_elements": Section(
            response.section_fe_hb_refinement,
            (("axis", "elements"),),
            cost=600.0,
            quick=False,
            full_only=True,
        ),
        "fe_order": Section(linear.section_fe_order, cost=50.0, quick=False),
        "curves": Section(response.section_curves, cost=60.0, quick=False),
        "curves_fem": Section(response.section_curves_fem, cost=300.0, quick=False, full_only=True),
        "frc_modal_0.20_no_gravity": Section(
            frc, (("model", "modal"), ("level", 0.20), ("gravity", False)), cost=8.0
        ),
        "auto07p": Section(auto.section_auto07p, cost=150.0, quick=False),
        "backbone": Section(
            backbone.section_backbone, cost=900.0, quick=False, full_only=True, uses_cache=True
        ),
    }
    for lv in settings.levels:
        out[f"frc_fem_{lv:.2f}"] = Section(
            frc,
            fe + (("level", lv),),
            cost=180.0 if lv == settings.steady_level else 80.0,
            quick=False,
            uses_cache=True,
            full_only=lv != settings.steady_level,
        )
        method = (("method", "shooting"),) if lv == settings.steady_level else ()
        out[f"frc_modal_{lv:.2f}"] = Section(
            frc, (("model", "modal"), ("level", lv)) + method, cost=8.0
        )
    for lv in settings.fig13_levels:
        out[f"frc13_modal_{lv:.3f}"] = Section(
            frc, (("model", "modal"), ("level", lv)), cost=8.0, quick=False
        )
    for name in primary.CONFIGURATIONS:  # the forced configurations, with --full
        out[f"primary_{name}"] = Section(
            primary.section_primary,
            (("configuration", name),),
            cost=400.0,
            quick=False,
            full_only=True,
        )
    return out


def default_sections(settings: ReportSettings) -> tuple:
    """Every section --quick, the default or --full settings compute, the studies
    (convergence, cross-checks; not with --quick) last."""
    checks = (
        ()
        if settings.quick
        else tuple(
            name
            for name, (*_, full_only) in studies.CROSSCHECKS.items()
            if settings.full or not full_only
        )
    )
    return (
        tuple(
            k
            for k, sec in section_registry(settings).items()
            if (sec.quick or not settings.quick)
            and (settings.full or not sec.full_only)
            and (settings.quick or not sec.quick_only)
        )
        + (studies.CONVERGENCE,)
        + checks
        + ((studies.CROSSCHECK_LEVELS,) if settings.full else ())
    )


def section_inputs(settings: ReportSettings, name: str, commit) -> dict:
    """What a saved section is keyed by: the settings, its name and the git commit."""
    return {"settings": asdict(settings), "section": name, "git_commit": commit}


def fresh(store: ResultStore, name: str, inputs: dict) -> bool:
    """Saved for exactly these inputs, and not as failed."""
    return store.holds(name, inputs) and store.load(name).get("status", "done") != "failed"


def failures(records: dict) -> list:
    """(name, reason) of the saved sections that failed."""
    return [
        (name, rec.get("error", "failed"))
        for name, rec in records.items()
        if rec is not None and rec.get("status") == "failed"
    ]


def compute_verdicts(store: ResultStore, names) -> dict:
    """The verdicts of the saved sections ``names`` (verification.verdicts), saved as the
    record VERDICTS: the agreement rows, the cross-check rows and the outcome."""
    records = {name: store.load(name) for name in names}
    saved = {name: rec for name, rec in records.items() if rec is not None}
    missing = [(name, "not computed") for name, rec in records.items() if rec is None]
    failed = [(f"section {name}", why) for name, why in failures(saved) + missing]
    rows = verdicts.agreement(saved)
    done = {n for n in names if saved.get(n, {}).get("status", "done") == "done" and n in saved}
    checks = [
        {"section": name, **row}
        for name in names
        if (name in studies.CROSSCHECKS or name == "backbone") and name in done
        for row in saved[name]["data"]["rows"]
    ] + [
        {"section": studies.CROSSCHECK_LEVELS, **row}
        for row in (
            verdicts.level_rows(saved[studies.CROSSCHECK_LEVELS]["data"]["levels"])
            if studies.CROSSCHECK_LEVELS in done
            else []
        )
    ]
    result = {
        "agreement": rows,
        "crosscheck": checks,
        "failures": [list(f) for f in failed],
        **verdicts.outcome(rows, checks, failed),
    }
    store.save(VERDICTS, {"sections": sorted(names)}, 0.0, data=result)
    return result


def _run_section(name: str, settings: ReportSettings, cache_dir: str):
    """(name, payload, wall time) of one section: {"data": ...} or, when it raised,
    {"status": "failed", "error": reason} (its traceback in the log)."""
    start = time.perf_counter()
    try:
        if name == studies.CONVERGENCE:
            payload = {"data": studies.section_convergence(settings, cache_dir)}
        elif name in studies.CROSSCHECKS:
            payload = {"data": studies.section_crosscheck(settings, cache_dir, name)}
        elif name == studies.CROSSCHECK_LEVELS:
            payload = {"data": studies.section_crosscheck_levels(settings, cache_dir)}
        else:
            payload = {"data": section_registry(settings)[name](settings, cache_dir)}
    except Exception as err:  # noqa: BLE001 - recorded as failed; the report shows it
        log.error("section %s failed:\n%s", name, traceback.format_exc())
        payload = {"status": "failed", "error": f"{type(err).__name__}: {err}", "data": None}
    return name, payload, time.perf_counter() - start


def study_tasks(names, settings: ReportSettings, cache_dir: str) -> dict:
    """label -> Task: the uncomputed tasks of the study sections ``names``, planned over
    all of them at once so that a computation two sections share (the convergence
    section's branch values against N are the cross-check's modal points) runs once, to
    run in the report's pool beside the other sections; the sections then read them
    from the cache."""
    all_studies = [study for name in names for study in studies.section_studies(name, settings)]
    tasks = pending_tasks(all_studies, ResultStore(cache_dir), REGISTRY, point_cost)
    out = {}
    for task in tasks:
        point = task.first
        H = point.parameters.get("n_harmonics", point.parameters.get("fem_n_harmonics"))
        out[f"study point #{len(out) + 1} {point.spec.label()}" + (f" H={H}" if H else "")] = task
    return out


def _response_sections(names, settings: ReportSettings) -> dict:
    """Stored-response key -> the FE frequency-response section among ``names`` that
    computes it (verification.branches)."""
    out = {}
    for name in names:
        section = section_registry(settings).get(name)
        if section is None or not section.uses_cache:
            continue
        level = dict(section.kwargs)["level"]
        out[response_key(ModelSpec("fem"), Case.paper(level=level), settings.fe_n_harmonics)] = name
    return out


def _previous_wall(cache_root, key: str, default: float) -> float:
    """The wall time of point ``key`` in any saved study cache (other commits), else
    ``default``: the progress bar's estimate."""
    for path in sorted(cache_root.glob(f"*/{key}.json")):
        try:
            return float(json.loads(path.read_text())["wall_time"])
        except (OSError, ValueError, KeyError):
            continue
    return default


def expected_cost(store: ResultStore, settings: ReportSettings, name: str) -> float:
    """Seconds a section is expected to take: its last saved wall time (of any commit or
    settings), else its rough cost."""
    saved = store.load(name)
    if saved is not None and saved.get("wall_time"):
        return float(saved["wall_time"])
    registry = section_registry(settings)
    if name in registry:
        return registry[name].cost
    checks = (*studies.CROSSCHECKS, studies.CROSSCHECK_LEVELS)
    return CROSSCHECK_COST if name in checks else CONVERGENCE_COST


def compute_all(
    store: ResultStore,
    settings: ReportSettings,
    sections=None,
    progress: bool = False,
    max_workers: int = 2,
) -> dict:
    """Compute the ``sections`` (names; default: :func:`default_sections`) that the store
    does not hold for these settings and this commit, ``max_workers`` at a time, longest
    first, then their verdicts. Returns name -> saved record (and VERDICTS)."""
    names = list(sections or default_sections(settings))
    commit = provenance()["git_commit"]
    inputs = {name: section_inputs(settings, name, commit) for name in names}
    todo = [n for n in names if not fresh(store, n, inputs[n])]
    # the study cache is keyed by a point's inputs only: one per commit, so that the
    # convergence tables of other code are recomputed too (an interruption still resumes)
    cache_root = store.root / "cache"
    cache_dir = str(cache_root / str(commit)[:12])
    study_names = [n for n in todo if n in studies.STUDY_SECTIONS]
    tasks = study_tasks(study_names, settings, cache_dir)
    producers = _response_sections(names, settings)
    after = {
        label: {producers[key]} & set(todo)
        for label, task in tasks.items()
        if (key := stored_response_key(task.first)) in producers
    }
    expected = {
        n: STUDY_ASSEMBLY_COST
        if n in study_names and n != studies.CROSSCHECK_LEVELS  # it refines after the pool
        else expected_cost(store, settings, n)
        for n in todo
    }
    expected.update(
        {
            label: _previous_wall(cache_root, task.first.key, STUDY_TASK_COST)
            for label, task in tasks.items()
        }
    )
    bar = SectionProgress(expected, disable=not progress)
    study_store = ResultStore(cache_dir)

    def save(name, result, wall):
        if name in tasks:  # a study point, to the cache its section reads (or retries)
            store_outcome(tasks[name], result, study_store, {})
            bar.finished(name, wall, failed="error" in result)
            return
        store.save(name, inputs[name], wall, **result)
        bar.finished(name, wall, failed=result.get("status") == "failed")

    jobs = [(n, _run_section, (n, settings, cache_dir)) for n in todo if n not in study_names]
    jobs += [(label, _run_task, (label, task)) for label, task in tasks.items()]
    jobs.sort(key=lambda job: -expected[job[0]])
    try:
        with ProcessPoolExecutor(max_workers=max_workers) as pool:
            _drain(pool, jobs, max_workers, bar, save, after)
        with ThreadPoolExecutor(max_workers=1) as thread:
            _drain(
                thread,
                [(n, _run_section, (n, settings, cache_dir)) for n in study_names],
                1,
                bar,
                save,
            )
    finally:
        bar.close()
    compute_verdicts(store, names)
    return {n: store.load(n) for n in (*names, VERDICTS)}


def _run_task(label: str, task):
    """(label, outcome of verification.study.evaluate_task, its wall time) in a worker."""
    outcome = evaluate_task(task)
    return label, outcome, outcome["wall_time"]


def _drain(executor, jobs: list, slots: int, bar, save, after: dict | None = None) -> None:
    """Run ``jobs`` ((name, fn, args): fn(*args) returns (name, result, wall time)) on
    ``executor``, ``slots`` at a time (so the bar knows which run), a job only once the
    jobs it waits for (``after``: name -> names) have finished, saving each as it finishes
    and refreshing the bar every second."""
    after = after or {}
    pending, running = list(jobs), {}
    waiting = {name for name, *_ in jobs}
    while pending or running:
        ready = [job for job in pending if not (after.get(job[0], set()) & waiting)]
        while ready and len(running) < slots:
            job = ready.pop(0)
            pending.remove(job)
            name, fn, args = job
            running[executor.submit(fn, *args)] = name
            bar.started(name)
        done, _ = wait(running, timeout=1.0, return_when=FIRST_COMPLETED)
        for future in done:
            name = running.pop(future)
            waiting.discard(name)
            save(*future.result())
        bar.refresh()
