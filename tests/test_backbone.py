"""Backbone curves of the beam models (analysis.backbone): the small-amplitude limit is
the linear frequency about the static equilibrium (gravity on), harmonic balance and
shooting give the same family, the orbits are conservative, and bad input is refused."""

from __future__ import annotations

import json

import numpy as np
import pytest

from analysis.backbone import Backbone, backbone, free_case
from analysis.models import ModelSpec
from fem.modes import natural_modes
from fem.statics import static_equilibrium
from physics.case import Case
from physics.errors import BadInput
from verification.backbone_check import BACKBONE_NAMES
from verification.cli import main

CASE = Case.paper()  # upright, tip mass, gravity on


def linear_limit(res: Backbone) -> float:
    """Omega at zero amplitude from the family's small-amplitude points: the fit of
    Omega = Omega_0 + kappa A^2 + kappa_2 A^4 (the backbone's expansion is even in A)."""
    A = np.array([pt["amplitude"] for pt in res.points()])
    Omega = np.array([pt["Omega"] for pt in res.points()])
    coeffs = np.polyfit(A**2, Omega, 2)
    return float(coeffs[-1])


@pytest.mark.parametrize(
    "spec", [ModelSpec("modal", N=4), ModelSpec("fem", n_el=2, order=4)], ids=["modal", "fem"]
)
def test_small_amplitude_limit_is_the_linear_frequency(spec):
    """Omega(A) -> omega_1 as A -> 0, omega_1 from the linear eigenproblem about the
    equilibrium under gravity, computed independently of the family (the modal model's
    natural_frequencies, fem.modes.natural_modes about fem.statics.static_equilibrium):
    to 1e-10 relative (the fit's truncation, kappa_3 A^6 at A = 0.02, is ~1e-12; the
    points' Newton error 1e-11)."""
    res = backbone(spec, CASE, amplitude_range=(0.0, 0.02), amplitude_step=0.004, stability=False)
    assert res.success, res.message
    system = spec.build(free_case(CASE))
    if spec.model == "modal":
        omega_1 = system.natural_frequencies()[0]
    else:
        omega_1 = natural_modes(system, 1, q_static=static_equilibrium(system))[0][0]
    assert len(res.points()) >= 4
    assert linear_limit(res) == pytest.approx(omega_1, rel=1e-10)
    assert res.omega_k == pytest.approx(omega_1, rel=1e-12)


def test_modal_backbone_by_hb_and_shooting_agree_and_are_conservative():
    """The modal backbone (N = 4) to psi_tip = 0.9: harmonic balance (H = 20) and shooting
    (Gauss-Legendre s = 3, 64 steps) locate the orbit at psi_tip = 0.5 at the same
    frequency to 1e-8 (the shooting's order-6 error); every orbit has eps = 0 to 1e-12
    and its energy constant to 1e-9; the first mode's family hardens and stays stable
    (its other multipliers on the unit circle), the trivial pair within 1e-4 of 1 (a
    Jordan block: the square root of the monodromy's error). The unfolded problem is
    regular along the family: no fold or branch point is detected below 0.9 rad."""
    spec = ModelSpec("modal", N=4)
    hb = backbone(spec, CASE, amplitude_range=(0.0, 0.9), targets=(0.5,))
    shot = backbone(
        spec,
        CASE,
        amplitude_range=(0.0, 0.9),
        targets=(0.5,),
        method="shooting",
        amplitude_step=0.05,
    )
    assert hb.success and shot.success, (hb.message, shot.message)
    at = [{row["amplitude"]: row["Omega"] for row in res.at_amplitudes()} for res in (hb, shot)]
    assert at[0][0.5] == pytest.approx(at[1][0.5], rel=1e-8)
    for res in (hb, shot):
        points = res.points()
        assert max(abs(pt["eps"]) for pt in points) < 1e-12
        assert max(pt["energy_drift"] for pt in points) < 1e-9
        ratios = [pt["Omega_ratio"] for pt in points]
        assert np.all(np.diff(ratios) > 0) and ratios[-1] > 1.01
        checked = [pt for pt in points if pt.get("trivial_multiplier_error") is not None]
        assert checked and all(pt["stable"] for pt in checked)
        assert max(pt["trivial_multiplier_error"] for pt in checked) < 1e-4
        assert {sp["kind"] for sp in res.special_points()} == {"amplitude=0.5", "amplitude=0.9"}


def test_backbone_saves_and_loads_its_json(tmp_path):
    """A saved backbone reads back with the same points and located amplitudes."""
    res = backbone(ModelSpec("modal", N=2), CASE, amplitude_range=(0.0, 0.3), targets=(0.2,))
    loaded = Backbone.load(res.save(tmp_path / "b"))
    assert loaded.to_json()["points"] == res.to_json()["points"]
    assert loaded.at_amplitudes() == res.at_amplitudes()
    line = res.plot(others={"loaded": loaded}).get_lines()[1]  # draws itself, as saved
    assert list(line.get_xdata()) == loaded.curve()["Omega_ratio"]
    assert [row["amplitude"] for row in res.at_amplitudes()] == [0.2, 0.3]


@pytest.mark.parametrize(
    "kw, name",
    [
        ({"mode": 0}, "mode"),
        ({"mode": 5}, "mode"),
        ({"amplitude_range": (0.5, 0.1)}, "amplitude_range"),
        ({"amplitude_range": (0.0, float("nan"))}, "amplitude_range"),
        ({"method": "foo"}, "method"),
        ({"amplitude": "w_tip"}, "amplitude"),
        ({"targets": (2.0,)}, "targets"),
        ({"amplitude_step": 0.0}, "amplitude_step"),
    ],
)
def test_bad_input_names_the_parameter(kw, name):
    with pytest.raises(BadInput, match=name):
        backbone(ModelSpec("modal", N=4), CASE, **kw)


def test_a_sagging_beam_is_refused_a_hanging_one_is_straight():
    """Gravity across the beam sags its equilibrium: refused, naming gravity_angle. The
    hanging beam (gravity_angle = pi) is straight, its weight a tension: its backbone
    starts at its own omega_1, above the upright one's."""
    with pytest.raises(BadInput, match="gravity_angle"):
        backbone(ModelSpec("modal", N=2), CASE.replace(gravity_angle=np.pi / 2))
    hanging = backbone(
        ModelSpec("modal", N=2),
        CASE.replace(gravity_angle=np.pi),
        amplitude_range=(0.0, 0.1),
        stability=False,
    )
    upright = ModelSpec("modal", N=2).build(free_case(CASE)).natural_frequencies()[0]
    assert hanging.success and hanging.omega_k > upright


def test_fem_shooting_is_refused():
    with pytest.raises(BadInput, match="shooting"):
        backbone(ModelSpec("fem", n_el=1, order=3), CASE, method="shooting")


def test_cli_backbone_crosscheck_rows_and_exit_status(capsys, tmp_path):
    """``beamcheck backbone --crosscheck`` at small resolutions (modal N = 2, 3 at H = 6,
    no FE side): strict JSON with one row per compared amplitude, each with the modal
    limit, no FE value and the verdict of a one-sided row; exit 1 (unresolved rows)
    unless --allow-failures."""
    argv = [
        "backbone",
        "--crosscheck",
        "--modal-N",
        "2,3",
        "--modal-harmonics",
        "6",
        "--modal-harmonics-check",
        "8",
        "--fem-elements",
        "none",
        "--no-progress",
        "--cache",
        str(tmp_path / "c"),
        "--out",
        str(tmp_path / "x.json"),
        "--json",
    ]
    assert main(argv) == 1
    out = json.loads(
        capsys.readouterr().out, parse_constant=lambda token: pytest.fail(f"non-finite {token}")
    )
    assert [row["quantity"] for row in out["rows"]] == list(BACKBONE_NAMES)
    for row in out["rows"]:
        assert row["modal"]["value"] > 1.8 and row["fem"]["value"] is None
        assert row["verdict"] == "unresolved"
    assert json.loads((tmp_path / "x.json").read_text())["rows"] == out["rows"]
    assert main(argv + ["--allow-failures"]) == 0  # now from the cache


def test_report_backbone_section_is_full_only_and_renders(tmp_path):
    """The backbone section runs with --full only; saved, it renders its rows with their
    verdicts, the drawn backbones with a forced response over them and the convergence
    histories (the rows of a small modal-only cross-check, N = 2, 3 at H = 6)."""
    from verification import backbone_check
    from verification.report import render, schedule
    from verification.report.render import build_report
    from verification.report.settings import ReportSettings

    assert "backbone" in schedule.default_sections(ReportSettings(full=True))
    assert "backbone" not in schedule.default_sections(ReportSettings())
    data = backbone_check.run(
        CASE,
        modal_N=(2, 3),
        fem_n_el=(),
        modal_n_harmonics=6,
        modal_n_harmonics_check=8,
        cache=tmp_path / "c",
        progress=False,
        max_workers=1,
    )
    res = backbone(ModelSpec("modal", N=2), CASE, amplitude_range=(0.0, 0.3))
    data["curves"] = {
        "modal N=2": {"omega_k": res.omega_k, "wall_time": res.wall_time, **res.curve()}
    }
    results = {"backbone": {"data": data, "wall_time": 12.0}}
    text = build_report(results, tmp_path / "out")[0].read_text()
    assert "Backbone of mode 1" in text and "backbone_Omega_1.5" in text
    assert text.count("<img") >= 1 and "modal N=2" in text
    forced = {
        "omega_1": 2.0,
        "branch": [{"Omega": 4.004, "psi_tip_max": 0.1}, {"Omega": 4.008, "psi_tip_max": 0.2}],
    }
    results["frc_modal_0.20"] = {"data": forced, "wall_time": 1.0}
    drawn = render._period_two_responses(results)
    assert drawn["forced 0.20 g"]["Omega_ratio"] == pytest.approx([1.001, 1.002])
    assert render.view_backbone(results)["backbones"].startswith("data:image/png")


def quadrature_period(system, A: float, n: int = 60) -> float:
    """The exact period of the 1-DOF conservative orbit with turning points +-A from its
    energy E = m(q) v^2 / 2 + V(q) (system.energy; V even: the mirror symmetry):
    T = 4 int_0^A sqrt(m(q) / (2 (V(A) - V(q)))) dq, with q = A sin(theta) a smooth
    integrand, by n-point Gauss-Legendre."""

    def energy(q, v):
        return system.energy(np.array([q]), np.array([v]))

    theta, weights = np.polynomial.legendre.leggauss(n)
    theta, weights = (theta + 1.0) * np.pi / 4.0, weights * np.pi / 4.0
    VA = energy(A, 0.0)
    total = 0.0
    for t, w in zip(theta, weights):
        q = A * np.sin(t)
        mass = 2.0 * (energy(q, 1.0) - energy(q, 0.0))
        total += w * np.sqrt(mass / (2.0 * (VA - energy(q, 0.0)))) * A * np.cos(t)
    return 4.0 * total


@pytest.mark.parametrize("method", ["hb", "shooting"])
def test_single_mode_backbone_matches_the_period_from_its_energy(method):
    """The modal model with N = 1 (gravity and tip mass on) is a 1-DOF conservative
    oscillator whose exact period follows from its energy by quadrature
    (:func:`quadrature_period`, independent of both solvers). Its backbone to
    psi_tip = 1.5 (the modal coordinate to 1.02) agrees with it within 1e-10 at every
    point of amplitude >= 0.05 (the measured 9e-12 by harmonic balance, 1.3e-11 by
    shooting; below, the quadrature loses digits to V(A) - V(q) cancelling: 7e-9 at
    A = 7e-4)."""
    res = backbone(
        ModelSpec("modal", N=1),
        CASE,
        amplitude_range=(0.0, 1.5),
        method=method,
        stability=False,
        amplitude_step=0.1,
    )
    assert res.success, res.message
    system = ModelSpec("modal", N=1).build(free_case(CASE))
    errors = []
    for pt in res.branch.points:
        A = abs(pt.x[0]) if method == "shooting" else abs(res.problem.states(pt.x, pt.lam)[1][0, 0])
        if A >= 0.05:
            errors.append(abs(pt.lam * quadrature_period(system, A) / (2 * np.pi) - 1.0))
    assert len(errors) >= 10 and max(errors) < 1e-10
