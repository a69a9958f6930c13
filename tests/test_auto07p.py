"""AUTO-07p as an independent solver of the modal model (analysis.auto07p): the exported
equations against the model's residual, their derivatives against differences, AUTO's
branch against beamcheck's shooting, the readers, and the command without AUTO.

The equations are compiled with gfortran into a shared library (a stub stands in for
AUTO's GETP) and called through ctypes; the AUTO runs need the auto-07p package."""

import ctypes
import json
import shutil
import subprocess

import numpy as np
import pytest

from analysis.auto07p.export import AutoOptions, export
from analysis.auto07p.read import StoredSolution, collocation_states, read_solutions
from analysis.auto07p.response import beam_multipliers, frequency_response_auto, stored_orbit
from analysis.auto07p.run import auto_missing
from analysis.response import frequency_response
from modal_model import ModalBeam
from physics import Case
from physics.errors import BadInput
from verification.cli import main
from verification.evaluations import last_fold

GFORTRAN = shutil.which("gfortran")
needs_gfortran = pytest.mark.skipif(
    GFORTRAN is None, reason="gfortran is not installed (apt-get install gfortran)"
)
needs_auto = pytest.mark.skipif(auto_missing() is not None, reason=str(auto_missing()))

_GETP_STUB = """DOUBLE PRECISION FUNCTION GETP(CODE, IC, U)
  CHARACTER(3), INTENT(IN) :: CODE
  INTEGER, INTENT(IN) :: IC
  DOUBLE PRECISION, INTENT(IN) :: U(*)
  GETP = 0.0D0
END FUNCTION GETP
"""


class CompiledEquations:
    """FUNC of an exported equations file, called through ctypes: f(U, PAR, ijac) ->
    (F, DFDU, DFDP) with PAR the 14 AUTO parameters."""

    def __init__(self, beam, directory):
        files = export(beam, directory)
        (directory / "getp.f90").write_text(_GETP_STUB)
        library = directory / "libbeam.so"
        subprocess.run(
            [
                GFORTRAN,
                "-O2",
                "-fPIC",
                "-shared",
                files.equations.name,
                "getp.f90",
                "-o",
                library.name,
            ],
            cwd=directory,
            check=True,
            capture_output=True,
        )
        self._func = ctypes.CDLL(str(library)).func_
        self.ndim = 2 * beam.n_dof + 2

    def __call__(self, U, par, ijac=0):
        n = self.ndim
        F, dfdu, dfdp = np.zeros(n), np.zeros((n, n), order="F"), np.zeros((n, 14), order="F")
        U, par = np.ascontiguousarray(U, dtype=float), np.ascontiguousarray(par, dtype=float)
        icp = np.array([1, 11], dtype=np.int32)
        self._func(
            ctypes.byref(ctypes.c_int(n)),
            U.ctypes,
            icp.ctypes,
            par.ctypes,
            ctypes.byref(ctypes.c_int(ijac)),
            F.ctypes,
            dfdu.ctypes,
            dfdp.ctypes,
        )
        return F, dfdu, dfdp


def _parameters(case, Omega):
    par = np.zeros(14)
    par[:7] = [Omega, case.a_x, case.Gamma_g, case.tip_mass_ratio, case.J_d, case.c_d, case.eta_d]
    par[10] = 2 * np.pi / Omega
    return par


def _random_states(beam, rng, Omega, n=6):
    """Large-rotation states (psi_tip up to ~3 rad) at random times, the oscillator on its
    limit cycle there: U and tau."""
    scale = 1.5 / np.arange(1, beam.n_dof + 1) ** 2
    for _ in range(n):
        q, v = rng.normal(size=beam.n_dof) * scale, rng.normal(size=beam.n_dof) * 4 * scale
        tau = rng.uniform(0.0, 2 * np.pi / Omega)
        yield np.concatenate([q, v, [np.sin(Omega * tau), np.cos(Omega * tau)]]), tau


@pytest.fixture(scope="module", params=[4, 6])
def compiled(request, tmp_path_factory):
    if GFORTRAN is None:
        pytest.skip("gfortran is not installed (apt-get install gfortran)")
    case = Case.paper(level=0.20, J_d=9.3e-8)  # J_d of the SI data: its terms count
    beam = ModalBeam(case, n_modes=request.param)
    return beam, CompiledEquations(beam, tmp_path_factory.mktemp(f"auto{request.param}"))


@needs_gfortran
def test_exported_rhs_equals_modal_residual(compiled):
    """At random states, the acceleration of the exported FUNC makes the model's residual
    vanish, r(q, v, a, tau) <= 1e-12 |r(q, v, 0, tau)|, and equals -M(q)^-1 r(q, v, 0)
    to 1e-12 relative (both round-off: M is well conditioned, cond < 1e3); q' = v, and the
    oscillator's field vanishes on its limit cycle but for the rotation Omega."""
    beam, func = compiled
    Omega, n = 3.7, beam.n_dof
    system = beam.with_params(Omega=Omega)
    for U, tau in _random_states(beam, np.random.default_rng(0), Omega):
        F, _, _ = func(U, _parameters(beam.params, Omega))
        q, v, a = U[:n], U[n : 2 * n], F[n : 2 * n]
        r0 = system.residual(q, v, np.zeros(n), tau)
        assert np.linalg.norm(system.residual(q, v, a, tau)) <= 1e-12 * np.linalg.norm(r0)
        expected = np.linalg.solve(system.mass_matrix(q), -r0)
        assert np.max(np.abs(a - expected)) <= 1e-12 * np.max(np.abs(expected))
        assert np.array_equal(F[:n], v)
        x, y = U[2 * n :]
        assert F[2 * n :] == pytest.approx([Omega * y, -Omega * x], abs=1e-14)


def _derivative(f, h):
    """df/dh at 0: central differences at h, h / 2 and h / 4, extrapolated twice (Richardson,
    error O(h^6))."""
    d = [(f(s) - f(-s)) / (2 * s) for s in (h, h / 2, h / 4)]
    once = [(4 * fine - coarse) / 3 for coarse, fine in zip(d, d[1:])]
    return (16 * once[1] - once[0]) / 15


@needs_gfortran
def test_exported_derivatives_match_central_differences(compiled):
    """DFDU and the DFDP of the seven physical parameters against central differences
    extrapolated twice (error O(h^6): J_d and gamma enter nonlinearly, and da/dJ_d is
    ~200 |a|) with step 3e-4 (1 + |p|). The round-off of the differences, about
    10 eps |F| / h, sets that step: a column such as dF/da_x (~0.3) is ~1e3 times smaller
    than F, and at a step of 1e-5 the round-off is 1e-7 of it. At 3e-4 both errors stay
    below 3e-9 of each column's largest entry; the tolerance is 1e-7 of it."""
    beam, func = compiled
    Omega = 3.7
    par = _parameters(beam.params, Omega)
    for U, _ in _random_states(beam, np.random.default_rng(1), Omega, n=3):
        _, dfdu, dfdp = func(U, par, ijac=2)
        for k in range(func.ndim):
            column = _derivative(
                lambda h: func(U + h * np.eye(func.ndim)[k], par)[0], 3e-4 * (1 + abs(U[k]))
            )
            assert np.max(np.abs(dfdu[:, k] - column)) <= 1e-7 * max(np.max(np.abs(column)), 1)
        for k in range(7):
            column = _derivative(
                lambda h: func(U, par + h * np.eye(14)[k])[0], 3e-4 * (1 + abs(par[k]))
            )
            assert np.max(np.abs(dfdp[:, k] - column)) <= 1e-7 * np.max(np.abs(column))
        _, dfdu_only, _ = func(U, par, ijac=1)
        assert np.array_equal(dfdu_only, dfdu)


def test_beam_multipliers_drop_the_autonomous_and_oscillator_multipliers():
    """Of the autonomous system's multipliers, 1 and exp(-2 T) go, the beam's stay, by
    decreasing modulus."""
    T = 3.4
    beam_mu = np.array([-0.9 + 0.1j, -0.9 - 0.1j, 0.5, 1e-12])
    got = beam_multipliers(np.concatenate([[1.0, np.exp(-2 * T)], beam_mu[::-1]]), T)
    assert np.allclose(got, beam_mu)


def test_collocation_states_reproduce_polynomials_of_degree_ncol():
    """On a nonuniform mesh of NTST intervals with NCOL + 1 equally spaced points each,
    the interpolant is exact (to round-off) for a polynomial of degree NCOL, at the mesh
    points and between them."""
    ntst, ncol = 7, 4
    mesh = np.sort(np.concatenate([[0.0, 1.0], np.random.default_rng(2).uniform(0, 1, 6)]))
    t = np.concatenate([np.linspace(a, b, ncol + 1)[:-1] for a, b in zip(mesh, mesh[1:])] + [[1.0]])
    poly = np.polynomial.Polynomial([0.3, -1.0, 2.0, 0.5, -0.7])
    solution = StoredSolution(
        1, 1, 0, 1, t, np.stack([poly(t), 2 * poly(t)]), np.zeros(14), ntst, ncol
    )
    t_fine = np.linspace(0.0, 1.0, 1001)
    assert np.allclose(
        collocation_states(solution, t_fine), [poly(t_fine), 2 * poly(t_fine)], atol=1e-12, rtol=0
    )


def test_options_are_validated_naming_the_constant():
    for kwargs, name in (
        (dict(ntst=5), "ntst"),
        (dict(ncol=8), "ncol"),
        (dict(epss=0.0), "epss"),
        (dict(jac=2), "jac"),
        (dict(ds=0.5, ds_max=0.1), "ds"),
    ):
        with pytest.raises(BadInput, match=name):
            AutoOptions(**kwargs)


def test_export_writes_the_constants_of_both_runs(tmp_path):
    """The trivial run starts at the window's lower end and stops at its upper one; the
    period-2 run switches at the PD point (ISW=-1) with twice the trivial run's NTST
    and stops at the branch point."""
    beam = ModalBeam(Case.paper(level=0.20), n_modes=2)
    files = export(beam, tmp_path, AutoOptions(ntst=80))
    trivial, period2 = (
        dict(line.split(" = ", 1) for line in p.read_text().splitlines()) for p in files.constants
    )
    assert (trivial["NTST"], period2["NTST"], period2["ISW"]) == ("40", "80", "-1")
    assert float(trivial["UZSTOP"].split(":")[1].strip(" }")) == files.windows.Omega_max
    assert period2["STOP"] == "['BP1']" and trivial["JAC"] == "1"
    assert f"{files.windows.Omega_min:.16e}".replace("e", "D") in files.equations.read_text()


def test_cli_without_auto_fails_with_one_line(capsys, monkeypatch, tmp_path):
    """With AUTO_DIR pointing at an empty directory AUTO is undiscoverable: exit 2 and one
    line that says how to install it; --export-only still writes the files, exit 0."""
    monkeypatch.setenv("AUTO_DIR", str(tmp_path))
    assert main(["auto", "--N", "2"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "apt-get install auto-07p gfortran" in err[0]
    out_dir = tmp_path / "files"
    assert main(["auto", "--N", "2", "--export-only", "--out", str(out_dir), "--json"]) == 0
    files = json.loads(capsys.readouterr().out)["files"]
    assert all(
        (out_dir / name).is_file() for name in ("beam.f90", "c.beam", "c.beam.2", "run_beam.py")
    )
    assert files["options"]["ntst"] == 100


@needs_auto
def test_cli_without_gfortran_fails_with_one_line(capsys, monkeypatch, tmp_path):
    monkeypatch.setenv("PATH", str(tmp_path))
    assert main(["auto", "--N", "2"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "gfortran" in err[0]


@pytest.mark.parametrize(
    "argv",
    [
        ["--ntst", "5"],
        ["--ncol", "9"],
        ["--eps", "0"],
        ["--epss", "1"],
        ["--ds", "-1"],
        ["--timeout", "0"],
        ["--export-only"],
        ["--N", "0"],
    ],
)
def test_cli_bad_options_exit_2(capsys, argv):
    assert main(["auto", *argv]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("beamcheck auto: error:")


@pytest.fixture(scope="module")
def branches_n4(tmp_path_factory):
    """AUTO's and beamcheck's shooting branch of the modal model, N = 4, 0.20 g."""
    if auto_missing():
        pytest.skip(auto_missing())
    beam = ModalBeam(Case.paper(level=0.20), n_modes=4)
    directory = tmp_path_factory.mktemp("auto_n4")
    auto = frequency_response_auto(beam, directory=directory)
    assert auto.success, auto.message
    shooting = frequency_response(beam, "shooting")
    assert shooting.success, shooting.message
    return auto, shooting, directory


@needs_auto
@pytest.mark.accuracy
def test_auto_branch_matches_shooting_n4(branches_n4, accuracy):
    """AUTO-07p (NTST 100, NCOL 4) and beamcheck's shooting (Gauss-Legendre, 48 steps per
    period) of the same modal model: the PD points within 1e-8 (both locate them on the
    exact trivial orbit to ~1e-9), the fold within 1e-6 in Omega (the shooting's
    discretisation error there is ~1.4e-7 at N = 6, halving its step cuts it 64-fold,
    order 6) and its tip maxima within 2e-6."""
    auto, shooting, _ = branches_n4
    for (ours, theirs), name in zip(
        zip(auto.tongue_edges(), shooting.tongue_edges()), ("lower", "upper")
    ):
        accuracy.check(
            f"{name} PD point, AUTO-07p vs shooting (modal N=4, 0.20 g)",
            ours,
            theirs,
            1e-8,
            relative=False,
        )
    fold, reference = last_fold(auto.branch), last_fold(shooting.branch)
    accuracy.check(
        "fold Omega, AUTO-07p vs shooting (modal N=4, 0.20 g)",
        fold.lam,
        reference.lam,
        1e-6,
        relative=False,
    )
    maxima = shooting.problem.observable_maxima(reference.x, reference.lam)
    for key, short in (("w_tip_max", "w"), ("psi_tip_max", "psi"), ("u_tip_max", "u")):
        accuracy.check(
            f"fold {short}, AUTO-07p vs shooting (modal N=4, 0.20 g)",
            fold.record[key],
            maxima[key],
            2e-6,
            relative=False,
        )


@needs_auto
def test_auto_stability_matches_its_multipliers(branches_n4):
    """AUTO's verdict (PT < 0) is that of the beam's multipliers it printed: inside the
    unit circle, but within their 6 digits of it; the branch is stable up to the fold
    and unstable after it (the fold is a saddle-node)."""
    auto, _, _ = branches_n4
    points = [pt.record for pt in auto.branch.points]
    for rec in points:
        if abs(rec["max_abs_multiplier"] - 1) > 1e-5:
            assert rec["stable"] == (rec["max_abs_multiplier"] < 1)
    fold = next(i for i, pt in enumerate(auto.branch.points) if pt.special == "fold")
    assert all(rec["stable"] for rec in points[1:fold])
    assert not any(rec["stable"] for rec in points[fold + 1 : -1])


@needs_auto
def test_auto_solution_measures_are_the_maxima_of_its_stored_orbit(branches_n4):
    """The tip maxima AUTO reports (PVLS: the collocation polynomials maximised) equal
    those of the orbit stored in s.period2 mapped back to the beam and sampled at 500
    points per stored one through the same polynomials: to 1e-9, the 11 digits the files
    carry. The orbit's tau follows the forcing phase: the oscillator's x is
    sin(Omega tau)."""
    auto, _, directory = branches_n4
    beam = ModalBeam(Case.paper(level=0.20), n_modes=4)
    stored = {sol.label: sol for sol in read_solutions(directory / "s.period2")}
    for sp in auto.branch.special_points:
        solution = stored[sp.record["auto_label"]]
        orbit = stored_orbit(beam, solution, sp.record, refine=500)
        assert sp.record["w_tip_max"] == pytest.approx(
            np.max(np.abs(orbit.histories["w_tip"])), abs=1e-9
        )
        assert sp.record["u_tip_max"] == pytest.approx(np.max(orbit.histories["u_tip"]), abs=1e-9)
        assert sp.record["psi_tip_max"] == pytest.approx(
            np.max(np.abs(orbit.histories["psi_tip"])), abs=1e-9
        )
        assert np.allclose(solution.U[8], np.sin(sp.lam * orbit.tau), atol=1e-9)
        assert orbit.tau[-1] - orbit.tau[0] == pytest.approx(4 * np.pi / sp.lam, rel=1e-10)


def test_auto_crosscheck_is_skipped_without_auto(monkeypatch, tmp_path):
    """No AUTO-07p: no rows and the reason, not an error."""
    from verification.auto_check import auto_crosscheck

    monkeypatch.setenv("AUTO_DIR", str(tmp_path))
    out = auto_crosscheck(n_modes=(2,))
    assert out["skipped"] and "apt-get install auto-07p" in out["reason"]
    assert out["rows"] == [] and out["runs"] == []


@needs_auto
@pytest.mark.slow
def test_auto_crosscheck_rows_n2():
    """One row per quantity with AUTO's value, shooting's and their difference (JSON
    ready); the PD points within 1e-8, as at N = 4."""
    from verification.auto_check import QUANTITIES, auto_crosscheck, default_cases

    out = auto_crosscheck(default_cases((0.20,)), n_modes=(2,), methods=("shooting",))
    json.dumps(out, allow_nan=False)
    assert [row["quantity"] for row in out["rows"]] == list(QUANTITIES)
    assert all(run["success"] for run in out["runs"])
    for row in out["rows"][:2]:
        assert abs(row["shooting_minus_auto07p"]) < 1e-8
        assert row["shooting"] - row["auto07p"] == pytest.approx(row["shooting_minus_auto07p"])
