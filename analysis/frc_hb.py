"""Frequency-response curves of the parametric resonance by harmonic balance (any model).

The response is sought with H harmonics of Omega / 2 (p = 2, solvers.hb), so that one
problem holds both the trivial solution and the subharmonic (period-2) branch:

1. the trivial solution (the straight beam vibrating axially: only even harmonics of
   Omega / 2, lateral DOFs zero; q = 0 for the modal model) is continued in Omega across
   the tongue window with few harmonics (``trivial_harmonics``: it is nearly linear, and
   its branch points converge in H at once), detecting the symmetry-breaking branch
   points (BP) where a lateral Floquet multiplier over the response period reaches +1 (the
   edges of the principal tongue; the period-1 view calls them period doublings);
2. the lower branch point is located again with the full H on a short piece of the
   trivial branch around it;
3. the lateral branch is started there along the null vector (solvers.continuation
   switch_at_branch_point) and followed through its fold (hardening) back to the trivial
   solution, where it stops at the upper branch point; Hill's stability is computed
   at every STABILITY_STRIDE-th point and wherever it changes (solvers.hb fill_stability),
   on the trivial scan as on the lateral branch.

Hill's method, the maxima of the observables and the relocation of the branch points
run in a second worker (solvers.workers: a forked process, or a thread), on
harmonic-balance problems of their own, while the lateral branch is continued: the
maxima at every point and Hill at every STABILITY_STRIDE-th and every special point as
soon as it is appended, and halfway between two evaluated neighbours as soon as they are
found to differ; once the branch ends, this one evaluates the last point and bisects what
remains while the second finishes its queue. The maxima and the stability of the trivial
scan's points are computed there too, once it is done. The results are those of the
sequential order: every evaluation is a function of its point alone; the records leave
the critical path (benchmarks/bench_hb.py measures the branch).

Every point carries Omega, max |w_tip|, max u_tip, max |psi_tip|, Hill's multipliers, the
stability flag and the harmonic-tail convergence indicator (solvers.hb record); the
result has the JSON layout of the modal shooting ``frc`` (analysis.frc).

The module is long because the parametric branch is one algorithm in three stages that share
its run state (the trivial scan, the relocated branch point, the lateral branch with Hill's
method alongside), with the windows the cross-check reuses; its result type is the shooting
one's (analysis.frc).
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from analysis.frc import BRANCH_OMEGA_MAX, TONGUE_SEARCH, FrequencyResponse, outcome_message
from analysis.models import ModelSpec
from physics.errors import BadInput, NoSolution
from solvers.continuation import continuation, correct_along, switch_at_branch_point, unknown_scale
from solvers.hb import (
    HarmonicBalanceProblem,
    fill_maxima,
    fill_stability,
    needs_bisection,
    special_point_stability,
)
from solvers.hill import HillOptions
from solvers.linalg import linear_solve
from solvers.options import ContinuationOptions
from solvers.results import Branch, BranchPoint
from solvers.workers import SideWorker

log = logging.getLogger(__name__)

#: Omega step of the trivial branch in units of 2 omega_1: the tongue is 0.047 wide at
#: 0.20 g (three steps inside) and 0.005 wide at 0.15 g (pass a smaller ``trivial_step``).
TRIVIAL_STEP = 2e-3
#: Harmonics of the trivial branch scan (the full H locates the branch point again).
TRIVIAL_HARMONICS = 6
#: Continuation of the lateral branch: arclength steps and corrector tolerances. The
#: residual is in force units; its round-off floor is ~1e-8 for a 16-element FE beam at
#: large rotation (EA ~ 1e7) and grows with the elements, hence residual_tol = 1e-6 (an
#: axial force error of 1e-6 against loads ~0.3); the accuracy of the unknowns comes from
#: the Newton update test (newton_tol, quadratic convergence behind it). A converged
#: 0.20 g branch takes ~110 points; max_steps = 300 bounds the runs whose H is too small
#: to close it (H = 20 at 16 elements wanders through spurious folds).
#: Hill's method at every STABILITY_STRIDE-th point of the lateral branch, and wherever the
#: stability changes between two of them (solvers.hb fill_stability).
STABILITY_STRIDE = 8
LATERAL_OPTIONS = ContinuationOptions(
    ds=0.05,
    ds_min=1e-6,
    ds_max=0.4,
    max_steps=300,
    newton_tol=1e-9,
    residual_tol=1e-6,
    max_newton=10,
    fast_newton=4,
    locate_tol=1e-8,
    detect=("fold", "BP"),
)


@dataclass(repr=False)  # FrequencyResponse's one-line repr
class HBFrequencyResponse(FrequencyResponse):
    """:class:`analysis.frc.FrequencyResponse` of the harmonic-balance driver.

    trivial : the trivial branch scanned with ``trivial_harmonics``; edge, edge_high : the
    short full-H pieces of it that locate the lower and the upper branch point again;
    branch : the lateral branch. The tongue edges are branch points (kind "BP") of the
    p = 2 problem.
    """

    edge: object = None
    edge_high: object = None

    @property
    def pd_points(self) -> list:
        """Tongue edges on the trivial solution: each at the full H where located again,
        else from the scan."""
        scan = [sp for sp in self.trivial.special_points if sp.kind == "BP"]
        full = [
            [sp for sp in e.special_points if sp.kind == "BP"] if e is not None else []
            for e in (self.edge, self.edge_high)
        ]
        return [f[0] if f else s for f, s in zip(full, scan)] + scan[2:]

    def to_json(self) -> dict:
        """The frc JSON plus ``tongue_edges`` (:meth:`tongue_edges`)."""
        out = super().to_json()
        low, high = self.tongue_edges()
        out["tongue_edges"] = {"low": low, "high": high}
        return out

    def tongue_edges(self) -> tuple:
        """(Omega_low, Omega_high) at the full H, both located on the trivial solution
        (None where not found, the upper also unless the lateral branch closed). The
        lateral branch ends at the same point (:func:`_end_at_vertex`): located on the
        lateral branch, where the corrector is ill-conditioned at the pitchfork vertex,
        it had been off by 1e-4 to 2e-3 (modal N = 4 at H = 20 and 40) unless it merged
        with the fold of the path."""
        edges = [
            [sp.lam for sp in e.special_points if sp.kind == "BP" and sp.located]
            if e is not None
            else []
            for e in (self.edge, self.edge_high)
        ]
        return (
            edges[0][0] if edges[0] else None,
            edges[1][0] if edges[1] and self.success else None,
        )

    def save(self, directory: str | Path) -> Path:
        directory = super().save(directory)
        for name in ("edge", "edge_high"):
            if getattr(self, name) is not None:
                getattr(self, name).save(Path(directory) / name)
        return directory

    @classmethod
    def load(cls, directory: str | Path, system=None) -> "HBFrequencyResponse":
        """The response :meth:`save` wrote for ``system`` (the model it was computed for),
        with its problem and continuation options rebuilt from the saved meta; without
        ``system`` its data only (the problem None: enough to plot and tabulate it, not
        to locate points between its stored ones)."""
        directory = Path(directory)
        parts = cls.saved_parts(directory)
        edges = {
            name: Branch.load(directory / name) if (directory / f"{name}.json").exists() else None
            for name in ("edge", "edge_high")
        }
        meta = parts["meta"]
        problem = (
            branch_problem(system, meta["n_harmonics"], meta["symmetric"])
            if system is not None
            else None
        )
        options = (
            ContinuationOptions(
                **{
                    k: tuple(v) if isinstance(v, list) else v
                    for k, v in meta["continuation"].items()
                }
            )
            if "continuation" in meta
            else None
        )
        return cls(
            parts["trivial"],
            parts["branch"],
            parts["success"],
            parts["message"],
            parts["wall_time"],
            meta,
            problem,
            options,
            **edges,
        )


def frequency_response_hb(
    system,
    n_harmonics: int = 30,
    Omega_range: tuple | None = None,
    trivial_harmonics: int = TRIVIAL_HARMONICS,
    trivial_step: float | None = None,
    options: ContinuationOptions | None = None,
    hill: HillOptions | None = None,
    amplitude: float = 0.05,
    symmetric: bool = True,
    stability: bool = True,
    progress=None,
) -> HBFrequencyResponse:
    """The p = 2 frequency-response branch of ``system`` by harmonic balance.

    Parameters
    ----------
    system : MechanicalSystem with ``params.Omega``; its trivial solution starts from
        the static equilibrium when it is an FEBeam (fem.statics.static_equilibrium), else from q =
        0.
    n_harmonics : H of the lateral branch and of the located branch points.
    Omega_range : window of the tongue search; default TONGUE_SEARCH times 2 omega_1.
    trivial_harmonics : H of the trivial-branch scan (at most n_harmonics).
    trivial_step : Omega step of the scan; default TRIVIAL_STEP times 2 omega_1.
    options : ContinuationOptions of the lateral branch (default LATERAL_OPTIONS; its
        stop_on and Omega bounds are set here).
    hill : HillOptions of the stability of every point.
    amplitude : scaled distance from the branch point of the first lateral point.
    symmetric : continue in the half-period symmetric subspace (solvers.hb Eq. HB5,
        ``system.lateral_dofs``): half the unknowns, and no spurious symmetry-breaking
        branch points of the truncation; stability is still judged in the full basis.
    stability : Hill's stability of the trivial scan and the lateral branch (False: left
        out, the records' ``stable`` None; for a caller that needs only their geometry, as
        the start of a fold curve or the cross-check's values).
    progress : optional callable(BranchPoint) after every point of every branch.

    Returns
    -------
    HBFrequencyResponse : the trivial scan with its branch points and the lateral branch
        (records: Omega, tip maxima, Hill multipliers, stable, hb_tail); ``success`` when
        the lateral branch returned to the trivial solution.
    """
    start = time.perf_counter()
    omega_1 = _omega_1(system)
    lo, hi = Omega_range or tuple(2.0 * omega_1 * f for f in TONGUE_SEARCH)
    if not 0.0 < lo < hi:
        raise BadInput(f"Omega_range must satisfy 0 < Omega_min < Omega_max, got {(lo, hi)!r}")
    step = trivial_step or TRIVIAL_STEP * 2.0 * omega_1
    scan = branch_problem(system, min(trivial_harmonics, n_harmonics), symmetric, hill)
    # its branch points come from the BP test alone; Hill and the maxima after
    scan.stability = scan.maxima = False
    fine = branch_problem(system, n_harmonics, symmetric, hill)
    ahead = branch_problem(system, n_harmonics, symmetric, hill)  # the second worker's
    trivial_options = replace(
        LATERAL_OPTIONS,
        ds=step,
        ds_max=step,
        lam_min=lo,
        lam_max=hi,
        detect=("BP",),
        max_steps=100000,
    )
    meta = {
        "case": system.params.to_dict(),
        "n_harmonics": n_harmonics,
        "p": 2,
        "trivial_harmonics": scan.n_harmonics,
        "Omega_range": [lo, hi],
        "omega_1": omega_1,
        "basis_harmonics": fine.n_harmonics,
        "n_samples": fine.basis.N,
        "symmetric": fine.symmetric,
        "n_unknowns": fine.n_unknowns,
    }
    # A second worker relocates the tongue edges at the full H (the lower one while the
    # scan goes on) and runs Hill's method, on problems of their own, while this one
    # continues; work not yet started is dropped when this one fails or is interrupted
    run = _Run(
        system,
        scan,
        fine,
        ahead,
        SideWorker({"scan": scan, "fine": fine, "ahead": ahead}),
        step,
        trivial_options,
        options,
        hill,
        amplitude,
        symmetric,
        stability,
        progress,
        meta,
        start,
    )
    try:
        edges: dict = {}
        trivial = continuation(
            scan,
            trivial_guess(system, scan),
            lo,
            trivial_options,
            progress=_relocate_first_edge(run, edges),
        )
        trivial_records = run.side.submit(_trivial_records, trivial, stability)
        result = _lateral_branch(run, trivial, edges)
        meta["trivial_hill_evaluations"] = _update_records(trivial, trivial_records.result())
    finally:
        run.side.shutdown()
    result.wall_time = time.perf_counter() - start  # the second worker's work included
    return result


@dataclass
class _Run:
    """The settings of one :func:`frequency_response_hb` call, its problems (``scan`` of
    the trivial scan, ``fine`` of the lateral branch, ``ahead`` of the second worker's
    evaluations on it) and its second worker ``side``."""

    system: object
    scan: HarmonicBalanceProblem
    fine: HarmonicBalanceProblem
    ahead: HarmonicBalanceProblem
    side: SideWorker
    step: float
    trivial_options: ContinuationOptions
    options: ContinuationOptions | None
    hill: HillOptions | None
    amplitude: float
    symmetric: bool
    stability: bool
    progress: object
    meta: dict
    start: float

    def relocated(self, problem, bp, progress=None):
        """:func:`_relocate` of the branch point ``bp`` on ``problem``."""
        return _relocate(problem, self.scan, bp, self.step, self.trivial_options, progress)

    def relocation_ahead(self, name: str, bp):
        """A Future of :meth:`relocated` of ``bp`` on the second worker's problem
        ``name``."""
        return self.side.submit(_relocation, name, bp, self.step, self.trivial_options)


def _relocation(problems: dict, name: str, bp, step, trivial_options):
    """The second worker's task of :meth:`_Run.relocation_ahead`."""
    return _relocate(problems[name], problems["scan"], bp, step, trivial_options, None)


def _trivial_records(problems: dict, trivial, stability: bool):
    """The second worker's task on the trivial scan: the maxima of its points, and
    Hill's stability (solvers.hb fill_stability) when ``stability``; returns their records
    (points, then special points) and the number of Hill evaluations."""
    fill_maxima(problems["scan"], trivial)
    evaluations = fill_stability(problems["scan"], trivial, STABILITY_STRIDE) if stability else 0
    points, specials = trivial.points, trivial.special_points
    return [p.record for p in points], [sp.record for sp in specials], evaluations


def _update_records(branch, records) -> int:
    """The records :func:`_trivial_records` returned (copies from a forked worker) into
    ``branch``; the number of Hill evaluations."""
    points, specials, evaluations = records
    for point, record in zip([*branch.points, *branch.special_points], [*points, *specials]):
        point.record.update(record)
    return evaluations


def _observable_maxima(problems: dict, x, lam: float) -> dict:
    """The second worker's maxima of the observables at a point of the lateral branch."""
    return problems["ahead"].observable_maxima(x, lam)


def _stability_record(problems: dict, x, lam: float) -> dict:
    """The second worker's Hill stability at a point of the lateral branch."""
    return problems["ahead"].stability_record(x, lam)


def _relocate_first_edge(run: _Run, edges: dict):
    """A progress hook for the trivial scan that submits the relocation of its first
    located branch point with the full H (on the second worker's ``fine``, which nothing
    else uses until it is done) to the second worker as soon as it is appended
    (``edges``: its Omega -> Future), then calls the run's progress."""

    def hook(point):
        if point.special == "BP" and not edges:
            edges[point.lam] = run.relocation_ahead("fine", point)
        if run.progress is not None:
            run.progress(point)

    return hook


def _lateral_branch(run: _Run, trivial, edges: dict):
    """Steps 2 and 3 of :func:`frequency_response_hb` after the trivial scan: the tongue
    edges located again with the full H (the lower one started by the scan, in
    ``edges``), the lateral branch between them and its stability, with the edges and
    Hill's method on the second worker."""
    meta, fine = run.meta, run.fine
    lo, hi = meta["Omega_range"]
    n_harmonics = meta["n_harmonics"]
    bps = [sp for sp in trivial.special_points if sp.kind == "BP" and sp.located]
    if len(bps) < 2:
        return _failed(
            trivial,
            f"found {len(bps)} branch points of the trivial solution in "
            f"Omega in [{lo:.6g}, {hi:.6g}]: no parametric resonance "
            f"tongue at this level (or widen Omega_range, or refine "
            f"trivial_step)",
            run.start,
            meta,
        )
    ahead = run.ahead
    edge_high = run.relocation_ahead("ahead", bps[1])
    edge = (
        edges[bps[0].lam].result()
        if bps[0].lam in edges
        else run.relocated(fine, bps[0], run.progress)
    )
    lower = [sp for sp in edge.special_points if sp.kind == "BP" and sp.located]
    if not lower:
        return _failed(
            trivial,
            f"the branch point at Omega={bps[0].lam:.10g} (H="
            f"{run.scan.n_harmonics}) was not found again with H="
            f"{n_harmonics}: {edge.message}",
            run.start,
            meta,
            edge,
        )
    options = replace(
        run.options or LATERAL_OPTIONS,
        stop_on=("BP",),
        bracket_stops=True,
        lam_min=lo,
        lam_max=max(hi, 2.0 * meta["omega_1"] * BRANCH_OMEGA_MAX),
    )
    # Hill afterwards, where the stability can change, unless a test function needs the
    # multipliers at every point
    deferred = not {"PD", "NS"} & set(options.detect)
    hill_later = deferred and run.stability
    fine.stability, fine.maxima = not deferred, False
    hill_ahead: dict = {}
    maxima_ahead: dict = {}
    hook = _hill_ahead(run.side, hill_ahead, run.progress) if hill_later else run.progress
    hook = _maxima_ahead(run.side, maxima_ahead, hook)
    branch = switch_at_branch_point(fine, lower[0], run.amplitude, options, progress=hook)
    fine.stability = fine.maxima = True
    fill_maxima(fine, branch, maxima_ahead, wait=False)  # the queued ones here, at once
    if hill_later:  # the last point here, while the second worker finishes its queue
        meta["hill_evaluations"] = fill_stability(fine, branch, STABILITY_STRIDE, hill_ahead, False)
    ends = bool(branch.special_points) and branch.special_points[-1].kind == "BP"
    edge_high = edge_high.result() if ends else None
    closed = edge_high is not None and _end_at_vertex(branch, edge_high, options, fine)
    fill_maxima(fine, branch, maxima_ahead)  # the second worker's, once they are done
    if hill_later:  # after the end is replaced by the vertex
        special_point_stability(ahead, branch)
    end = [sp for sp in branch.special_points if sp.kind == "BP"]
    message = outcome_message(
        branch,
        closed,
        f"lateral branch (H={n_harmonics})",
        ("BP", lower[0].lam),
        ("BP", bps[1].lam),
        end[-1].lam if end else None,
    )
    if not closed:
        message += (
            f" ({sum(sp.kind == 'fold' for sp in branch.special_points)} folds "
            f"located): with harmonic balance this usually means too few harmonics; "
            f"rerun with a larger H (the FE branch at 0.20 g needs ~30)"
        )
    log.info(message)
    meta["continuation"] = {k: v for k, v in options.__dict__.items()}
    return HBFrequencyResponse(
        trivial,
        branch,
        branch.success and closed,
        message,
        time.perf_counter() - run.start,
        meta,
        fine,
        options,
        edge=edge,
        edge_high=edge_high,
    )


def add_stability(res: HBFrequencyResponse) -> int:
    """Hill's stability on the lateral branch of a response computed without it
    (``stability=False``), as :func:`frequency_response_hb` gives it: at every
    STABILITY_STRIDE-th point and wherever it changes (solvers.hb fill_stability), before
    the pitchfork vertex that closes the branch (neutrally stable, left without), then at
    the special points. Returns the number of Hill evaluations."""
    branch = res.branch
    vertex = branch.points.pop() if res.success else None  # _end_at_vertex's point
    try:
        evaluations = fill_stability(res.problem, branch, STABILITY_STRIDE, specials=False)
    finally:
        if vertex is not None:
            branch.points.append(vertex)
    special_point_stability(res.problem, branch)
    res.meta["hill_evaluations"] = evaluations
    return evaluations


def _maxima_ahead(side, futures: dict, progress):
    """A progress hook for the lateral branch, continued without the maxima of the
    observables (``maxima`` False), that calls ``progress`` and then submits them
    (:func:`_observable_maxima`) to the second worker ``side`` at every point as it is
    appended (``futures``: id of its record -> (the record, Future), for solvers.hb
    fill_maxima)."""

    def hook(point):
        if progress is not None:
            progress(point)
        future = side.submit(_observable_maxima, point.x, point.lam)
        futures[id(point.record)] = (point.record, future)

    return hook


def _hill_ahead(side, futures: dict, progress):
    """A progress hook for the lateral branch that submits Hill's method
    (:func:`_stability_record`) to the second worker ``side`` at every
    STABILITY_STRIDE-th point and every special point as it is appended, and at the point
    halfway between two such evaluated neighbours wherever solvers.hb fill_stability will
    bisect between them (``futures``: point index -> Future, for fill_stability), then
    calls ``progress``."""
    points: list = []
    bisected: set = set()

    def submit(index):
        point = points[index]
        futures[index] = side.submit(_stability_record, point.x, point.lam)

    def hook(point):
        points.append(point)
        index = len(points) - 1
        if index % STABILITY_STRIDE == 0 or point.special:
            submit(index)
        marks = sorted(futures)
        for a, b in zip(marks, marks[1:]):
            ends = futures[a], futures[b]
            if b - a > 1 and (a, b) not in bisected and all(f.done() for f in ends):
                bisected.add((a, b))
                if not any(f.exception() for f in ends) and needs_bisection(
                    *(f.result() for f in ends)
                ):
                    submit((a + b) // 2)
        if progress is not None:
            progress(point)

    return hook


def branch_problem(
    system, n_harmonics: int, symmetric: bool = True, hill: HillOptions | None = None
) -> HarmonicBalanceProblem:
    """The p = 2 harmonic-balance problem whose unknowns the branches of
    :func:`frequency_response_hb` hold (in the symmetric subspace HB5 by default), its
    arclength measured by :func:`arclength_weights`."""
    return HarmonicBalanceProblem.of(
        system,
        n_harmonics,
        p=2,
        hill=hill,
        odd_dofs=system.lateral_dofs if symmetric else None,
        arclength_weights=arclength_weights(system),
    )


#: The arclength of the FE branches (:func:`arclength_weights`) counts the unknowns as
#: the default mesh (ModelSpec's n_el elements, uniform) counts them: with unit weights.
ARCLENGTH_ELEMENTS = ModelSpec.n_el


def arclength_weights(system) -> np.ndarray | None:
    """The weights of an FEBeam's DOFs in the arclength of its branches (solvers.hb
    ``arclength_weights``), None for another model (unit weights): ARCLENGTH_ELEMENTS
    times the share of the beam's length of the element each DOF belongs to (the mean of
    the two at a node shared by two elements), for u, w, theta and the resultants alike.
    Every element then weighs in the squared norm of a change as one of the default mesh
    does, whatever the number of elements: the norm samples the same fields, so a branch
    takes the same steps at any mesh (benchmarks/bench_hb_scaling.py), where unit
    weights made its arclength grow like the square root of the number of elements. On
    the default mesh every weight is exactly 1 (its steps are those of unit weights)."""
    if not _is_fe_beam(system):
        return None
    mesh = system.mesh
    share, count = np.zeros(mesh.n_nodes), np.zeros(mesh.n_nodes)
    np.add.at(
        share, mesh.element_nodes, np.broadcast_to(mesh.Le[:, None], mesh.element_nodes.shape)
    )
    np.add.at(count, mesh.element_nodes, 1.0)
    nodal = np.repeat((share / count)[1:], 3)  # node 0 is clamped
    resultants = np.repeat(mesh.Le, system.n_sigma // mesh.n_el)
    length = mesh.vertices[-1] - mesh.vertices[0]
    return ARCLENGTH_ELEMENTS / length * np.concatenate([nodal, resultants])


#: Stored points before the fold from which :func:`fold_window` continues.
WINDOW_MARGIN = 2


def fold_window(
    res: HBFrequencyResponse, fold, n_harmonics: int, margin: int = WINDOW_MARGIN
) -> tuple:
    """The fold ``fold`` of ``res``'s branch (lateral, or forced: analysis.frc_primary)
    located again with ``n_harmonics`` (the same period and subspace), for the H-error
    of the fold values at a fraction of the cost of the whole branch:
    the stored point ``margin`` points before it, its harmonics padded with zeros
    (:func:`lifted`), is corrected at the new H and continued along the secant of the
    stored branch, with the branch's own options, without Hill's stability, until the
    fold is located.

    Returns
    -------
    (problem, fold): the problem at the new H and its located fold (SpecialPoint).
    Raises NoSolution when the continuation does not reach the fold.
    """
    coarse, points = res.problem, res.branch.points
    fine = HarmonicBalanceProblem.of(
        coarse.system, n_harmonics, p=coarse.p, hill=coarse.hill_options, odd_dofs=coarse.odd_dofs
    )
    fine.stability = False
    first = max(fold.index - margin, 0)
    a, b = points[first], points[first + 1]
    secant = np.append(lifted(coarse, fine, b.x) - lifted(coarse, fine, a.x), b.lam - a.lam)
    options = replace(
        res.options,
        detect=("fold",),
        stop_on=("fold",),
        bracket_stops=False,
        max_steps=4 * margin + 4,
        ds=max(b.ds, res.options.ds_min),
    )
    branch = continuation(fine, lifted(coarse, fine, a.x), a.lam, options, tangent=secant)
    found = [sp for sp in branch.special_points if sp.kind == "fold" and sp.located]
    if not found:
        raise NoSolution(
            f"the fold at Omega={fold.lam:.10g} was not located again with "
            f"H={n_harmonics}: {branch.message}"
        )
    return fine, found[0]


def solve_at_harmonics(
    res: HBFrequencyResponse, fine: HarmonicBalanceProblem, x: np.ndarray, lam: float
) -> tuple:
    """(x, lam) on ``fine``'s branch next to the point (x, lam) of ``res``'s problem: its
    lifted harmonics corrected on the hyperplane normal to the coarse branch's tangent
    there (solvers.continuation.correct_along; ArithmeticError when it fails). A
    quantity stationary along the branch at (x, lam), such as an amplitude at its
    peak, takes there its value at the fine H to second order in the shift of its
    stationary point."""
    coarse = res.problem
    J, dR_dlam = coarse.jacobian(x, lam)
    direction = np.append(lifted(coarse, fine, linear_solve(J, -dR_dlam, coarse.eliminable)), 1.0)
    x_fine, lam_fine, _ = correct_along(fine, lifted(coarse, fine, x), lam, direction, res.options)
    return x_fine, lam_fine


def lifted(
    coarse: HarmonicBalanceProblem, fine: HarmonicBalanceProblem, x: np.ndarray
) -> np.ndarray:
    """The unknowns x of ``coarse`` as unknowns of ``fine`` (more harmonics, zero)."""
    X = np.zeros((fine.basis.m, fine.n_dof))
    X[: coarse.basis.m] = coarse.coefficients(x)
    return fine.unknowns(X)


#: The bracketed end of the lateral branch is the pitchfork vertex when it lies within
#: this many times its step's arclength of the vertex located on the trivial solution (the
#: step passed through the vertex: the chord from either end to it is at most the step's
#: arclength, itself at most 1 / cos(max_angle) = 1.2 times the projected step).
VERTEX_REACH = 2.0


def _end_at_vertex(branch, edge_high, options: ContinuationOptions, problem) -> bool:
    """Whether the lateral branch returned to the trivial solution at the branch point
    of ``edge_high``; if so its end, bracketed (``bracket_stops``), is replaced by that
    branch point: the same pitchfork vertex, located on the trivial solution, where it is
    a simple branch point, instead of on the lateral branch, where it is a fold and a
    branch point at once and its location cost 25-70 s of the 4-element FE branch (two
    thirds of it in trial points that fell onto the trivial solution, rejected as
    test-function jumps). The vertex is appended as the last point, so that the branch
    closes on the trivial solution (its record, of the relocation, carries no
    stability: the vertex is neutrally stable)."""
    located = [sp for sp in edge_high.special_points if sp.kind == "BP" and sp.located]
    if not located:
        return False
    vertex, end = located[0], branch.special_points[-1]
    distance = float(
        np.linalg.norm(
            (np.append(end.x, end.lam) - np.append(vertex.x, vertex.lam))
            / unknown_scale(options, end.x.size, problem)
        )
    )
    if distance > VERTEX_REACH * abs(end.interval[1]):
        return False
    branch.points.append(
        BranchPoint(vertex.x, vertex.lam, vertex.record, vertex.tangent, special="BP")
    )
    branch.special_points[-1] = replace(
        vertex,
        index=len(branch.points) - 1,
        bracket=end.bracket,
        interval=end.interval,
        message="the pitchfork vertex, located on the trivial solution",
    )
    return True


def _relocate(fine, scan, bp, step, trivial_options, progress):
    """The branch point ``bp`` of the scan located again with the full H: continue the
    trivial solution from bp - step until its first branch point. Without Hill's
    stability (the straight solution's is the scan's; at the full H it cost 40 % of this
    relocation's time)."""
    opts = replace(
        trivial_options,
        ds=0.5 * step,
        ds_max=0.5 * step,
        lam_min=bp.lam - step,
        lam_max=bp.lam + step,
        stop_on=("BP",),
    )
    stability, fine.stability = fine.stability, False
    try:
        return continuation(fine, lifted(scan, fine, bp.x), bp.lam - step, opts, progress=progress)
    finally:
        fine.stability = stability


def trivial_guess(system, problem) -> np.ndarray:
    """Unknowns of ``problem`` at the static equilibrium of ``system`` (zero for the
    modal model): the start of Newton on the trivial p = 2 solution."""
    X = np.zeros((problem.basis.m, problem.n_dof))
    if _is_fe_beam(system):
        from fem.statics import static_equilibrium

        X[0] = static_equilibrium(system)
    return problem.unknowns(X)


def _is_fe_beam(system) -> bool:
    """Whether ``system`` is an FEBeam, without importing fem for another model (only an
    FEBeam has a mesh among the models)."""
    if not hasattr(system, "mesh"):
        return False
    from fem.model import FEBeam

    return isinstance(system, FEBeam)


def _omega_1(system) -> float:
    """The first natural frequency about the straight equilibrium (a_x = 0)."""
    if hasattr(system, "natural_frequencies"):
        return float(system.natural_frequencies()[0])
    from fem.modes import natural_frequencies

    return float(natural_frequencies(system.with_params(a_x=0.0), n_modes=1)[0])


def _failed(trivial, message, start, meta, edge=None) -> HBFrequencyResponse:
    log.info(message)  # the result carries it
    return HBFrequencyResponse(
        trivial, None, False, message, time.perf_counter() - start, meta, edge=edge
    )
