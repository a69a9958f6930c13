"""The body acceleration in any direction (physics.case Eq. B1): the case's fields, the
modal model's transverse terms (Eq. B3) against finite differences (their literal twin:
tests/test_modal_model.py), the mirror symmetry, and both models' static sag against the
linear closed form."""

import math

import numpy as np
import pytest

from fem.model import FEBeam
from modal_model.model import ModalBeam
from physics.case import Case, quarter_turn_cos_sin
from physics.errors import BadInput
from tests.reference.finite_differences import residual_jacobians_fd

#: An inclined beam (37 degrees) shaken at 40 degrees from its axis: every term of Eq. B1.
INCLINED = Case.paper(
    level=0.3, direction=math.radians(40.0), Omega=1.9, gravity_angle=math.radians(37.0)
)
HORIZONTAL = math.pi / 2


def _large_state(n_modes, seed, tip_rotation=2.5):
    rng = np.random.default_rng(seed)
    q = rng.normal(size=n_modes) / np.arange(1, n_modes + 1) ** 2
    q[0] = tip_rotation
    return q, 3 * rng.normal(size=n_modes), 10 * rng.normal(size=n_modes)


# --- the case ---------------------------------------------------------------------------


@pytest.mark.parametrize(
    "field,value",
    [("a_z", -0.1), ("a_z", float("inf")), ("gravity_angle", 3.2), ("gravity_angle", "x")],
)
def test_case_rejects_bad_direction_fields_naming_them_and_their_range(field, value):
    with pytest.raises(BadInput, match=rf"{field} must .*\[.*\]"):
        Case(**{field: value})


def test_case_level_splits_along_the_direction_and_keeps_its_rms():
    """A transverse level L g is a_z = sqrt(2) L Gamma exactly (a_x = 0); at 40 degrees
    the amplitude splits by cos and sin and the RMS level is kept to round-off; a level
    without a direction keeps the case's own direction."""
    transverse = Case.paper(level=0.06, direction=math.pi / 2)
    assert transverse.a_x == 0.0 and transverse.a_z == math.sqrt(2.0) * 0.06 * 0.298
    assert INCLINED.a_z / INCLINED.a_x == pytest.approx(math.tan(math.radians(40.0)), rel=1e-14)
    assert INCLINED.level_g_rms == pytest.approx(0.3, rel=1e-15)
    again = transverse.with_excitation(level=0.1)
    assert again.a_x == 0.0 and again.level_g_rms == pytest.approx(0.1, rel=1e-15)
    with pytest.raises(BadInput, match="direction"):
        Case.paper(level=0.1, direction=2.0)


def test_case_body_acceleration_components_and_exact_quarter_turns():
    """G_x = Gamma_g cos(theta) - a_x sin, G_z = Gamma_g sin(theta) - a_z sin (Eq. B1);
    at quarter turns the direction cosines are exact (no 6e-17 axial weight)."""
    tau = 0.3
    phase = math.sin(INCLINED.Omega * tau)
    theta = math.radians(37.0)
    assert INCLINED.Gamma_eff(tau) == pytest.approx(
        0.298 * math.cos(theta) - INCLINED.a_x * phase, rel=1e-15
    )
    assert INCLINED.Gamma_eff_z(tau) == pytest.approx(
        0.298 * math.sin(theta) - INCLINED.a_z * phase, rel=1e-15
    )
    assert [quarter_turn_cos_sin(k * math.pi / 2) for k in (-2, -1, 0, 1, 2)] == [
        (-1.0, 0.0),
        (0.0, -1.0),
        (1.0, 0.0),
        (0.0, 1.0),
        (-1.0, 0.0),
    ]
    assert Case.paper(gravity_angle=HORIZONTAL).static_gravity == (0.0, 0.298)


def test_case_excitation_kind_and_dict_of_the_paper_case():
    """The paper's beam is parametric and its dict holds no direction field (its stored
    results keep their keys); a transverse body acceleration makes it forced."""
    paper = Case.paper(level=0.2)
    assert paper.straight and paper.excitation == "parametric"
    assert "a_z" not in paper.to_dict() and "gravity_angle" not in paper.to_dict()
    assert Case.paper(gravity_angle=math.pi).excitation == "parametric"  # hanging
    assert Case.paper(gravity_angle=HORIZONTAL).excitation == "forced"
    assert Case.paper(gravity_angle=HORIZONTAL, gravity=False).excitation == "parametric"
    assert INCLINED.to_dict()["a_z"] == INCLINED.a_z


def test_an_axial_excitation_given_with_its_directions_is_the_paper_case_to_the_bit():
    """A zero transverse forcing and an upright beam given explicitly (direction 0,
    a_z = 0, gravity angle 0; SI construction alike) is the paper's case: equal fields and
    dict (the keys of its stored results, which it finds again), and both models'
    residuals and tangents identical to the bit at a large state."""
    paper = Case.paper(level=0.2, Omega=3.7)
    explicit = Case.paper(level=0.2, Omega=3.7, direction=0.0, a_z=0.0, gravity_angle=0.0)
    assert explicit == paper and explicit.to_dict() == paper.to_dict()
    si = Case.from_si(level=0.2, Omega=3.7)
    assert Case.from_si(level=0.2, Omega=3.7, direction=0.0).to_dict() == si.to_dict()
    q, v, a = _large_state(6, 5)
    fast, given = ModalBeam(paper, 6), ModalBeam(explicit, 6)
    assert np.array_equal(fast.residual(q, v, a, 0.3), given.residual(q, v, a, 0.3))
    assert all(
        np.array_equal(x, y)
        for x, y in zip(fast.jacobians(q, v, a, 0.3), given.jacobians(q, v, a, 0.3))
    )
    fe, fe_given = FEBeam(paper, 2, order=3), FEBeam(explicit, 2, order=3)
    rng = np.random.default_rng(8)
    y = [0.3 * rng.normal(size=fe.n_dof) for _ in range(3)]
    assert np.array_equal(fe.residual(*y, 0.3), fe_given.residual(*y, 0.3))


# --- the modal model's transverse terms -------------------------------------------------


@pytest.mark.parametrize("n_modes", [1, 6])
def test_modal_jacobians_with_transverse_body_force_match_finite_differences(n_modes):
    """Central differences (step 1e-6) agree with the exact Jacobians (Eq. K3 with the
    G_z term) to 1e-7 relative, the weight's and the base motion's transverse parts
    large (G_z = 0.18 - 0.16 sin)."""
    model = ModalBeam(INCLINED.replace(a_z=0.5), n_modes)
    q, v, a = _large_state(n_modes, 3)
    exact = model.jacobians(q, v, a, 0.21)
    for fd, ex in zip(residual_jacobians_fd(model.residual, q, v, a, 0.21), exact):
        assert np.max(np.abs(fd - ex)) <= 1e-7 * np.max(np.abs(ex))


def test_modal_batch_kernels_carry_the_transverse_body_force():
    """residual_batch and jacobians_batch equal the per-sample calls under a
    time-varying G_z, to round-off (their products run over all samples at once)."""
    model = ModalBeam(INCLINED, 4)
    rng = np.random.default_rng(7)
    Q, V, A = (rng.normal(size=(4, 5)) for _ in range(3))
    tau = rng.uniform(0.0, 3.0, size=5)
    R = model.residual_batch(Q, V, A, tau)
    batch = model.jacobians_batch(Q, V, A, tau)
    for j in range(tau.size):
        args = Q[:, j], V[:, j], A[:, j], tau[j]
        r, dq = model.residual(*args), model.jacobians(*args)[0]
        assert R[:, j] == pytest.approx(r, rel=0, abs=1e-13 * np.abs(r).max())
        assert batch.matrix("dq", j).toarray() == pytest.approx(
            dq, rel=0, abs=1e-13 * np.abs(dq).max()
        )


# --- symmetries -------------------------------------------------------------------------


def _mirror_shift(model, case, q, v, a, tau, flip):
    """r at the mirrored state half a forcing period later, and -r mirrored (Eq. B1:
    sin(Omega (tau + T/2)) = -sin(Omega tau) flips the transverse forcing, the mirror
    w -> -w flips it back)."""
    half = math.pi / case.Omega
    sign = np.where(flip, -1.0, 1.0)
    shifted = model.residual(sign * q, sign * v, sign * a, tau + half)
    return shifted, sign * model.residual(q, v, a, tau)


def test_upright_transverse_forcing_is_mirror_symmetric_over_half_a_period():
    """Upright and shaken sideways only, both models' residuals satisfy
    r(M y, tau + T/2) = M r(y, tau) (M the mirror: every modal q_k, the FE w and theta)
    to round-off: the symmetry that keeps the period-1 response's lateral DOFs odd in
    the harmonics of Omega. The weight across the axis breaks it."""
    case = Case.paper(level=0.06, direction=math.pi / 2, Omega=1.86)
    modal = ModalBeam(case, 5)
    q, v, a = _large_state(5, 1, tip_rotation=1.2)
    shifted, mirrored = _mirror_shift(modal, case, q, v, a, 0.4, np.ones(5, dtype=bool))
    assert np.max(np.abs(shifted - mirrored)) < 1e-12 * np.max(np.abs(mirrored))
    fe = FEBeam(case, n_el=3, order=2)
    rng = np.random.default_rng(2)
    y = [0.3 * rng.normal(size=fe.n_dof) for _ in range(3)]
    shifted, mirrored = _mirror_shift(fe, case, *y, 0.4, fe.lateral_dofs)
    assert np.max(np.abs(shifted - mirrored)) < 1e-12 * np.max(np.abs(mirrored))
    sagged = case.replace(gravity_angle=HORIZONTAL)
    shifted, mirrored = _mirror_shift(
        ModalBeam(sagged, 5), sagged, q, v, a, 0.4, np.ones(5, dtype=bool)
    )
    assert np.max(np.abs(shifted - mirrored)) > 1e-2


@pytest.mark.parametrize("build", [lambda c: ModalBeam(c, 5), lambda c: FEBeam(c, 3, order=3)])
def test_horizontal_beam_without_gravity_equals_the_upright_one(build):
    """Without gravity the beam's direction does not matter: residuals (under a
    transverse base motion) and natural frequencies are the same to the bit."""
    upright = Case.paper(level=0.06, direction=math.pi / 2, gravity=False)
    models = [build(upright), build(upright.replace(gravity_angle=HORIZONTAL))]
    rng = np.random.default_rng(4)
    y = [0.3 * rng.normal(size=models[0].n_dof) for _ in range(3)]
    assert np.array_equal(models[0].residual(*y, 0.7), models[1].residual(*y, 0.7))
    assert np.array_equal(models[0].static_equilibrium(), models[1].static_equilibrium())


# --- the sagged equilibrium -------------------------------------------------------------


@pytest.mark.parametrize("model", ["modal", "fem"])
def test_horizontal_cantilever_sag_tends_to_the_linear_closed_form(model):
    """Under a weight Gamma across its axis the tip sags by w = -Gamma (1/8 + gamma/3)
    (uniform load and tip load of linear beam theory) to first order. The relative
    difference w / w_lin - 1 = a + c Gamma^2 (the geometric nonlinearity is odd in the
    load; a: the discretisation, and the FE model's extension and shear, ~1e-6): over
    Gamma = 1e-2, 5e-3, 1e-3 its successive differences stand in the ratio
    (1e-4 - 2.5e-5) / (2.5e-5 - 1e-6) = 3.125, to 2 %, and at 1e-3 it is below 1e-5
    (modal N = 20: its N^-3 error, 4e-6)."""
    gaps = []
    for Gamma in (1e-2, 5e-3, 1e-3):
        case = Case.paper(Gamma=Gamma, gravity_angle=HORIZONTAL)
        beam = ModalBeam(case, 20) if model == "modal" else FEBeam(case, 4, order=4)
        w_tip = beam.tip(beam.static_equilibrium())[1]
        gaps.append(w_tip / (-Gamma * (1 / 8 + case.tip_mass_ratio / 3)) - 1.0)
    assert (gaps[0] - gaps[1]) / (gaps[1] - gaps[2]) == pytest.approx(3.125, rel=2e-2)
    assert abs(gaps[2]) < 1e-5


def test_modal_and_fem_sag_of_the_paper_beam_agree_in_their_limits():
    """The paper's beam held horizontally sags by 0.0931 L. The modal value converges like
    N^-3 (the integrals of Eq. 1) and the FE value's extension and shear (1e-6 of it) is
    linear in 1/EA: the modal limit extrapolated from N = 16, 20 and the FE one from EA
    and 10 EA (8 elements of order 4, converged to 1e-12) agree to 2e-7 relative."""
    case = Case.paper(gravity_angle=HORIZONTAL)

    def sag(beam):
        return beam.tip(beam.static_equilibrium())[1]

    w16, w20 = sag(ModalBeam(case, 16)), sag(ModalBeam(case, 20))
    modal = w20 + (w20 - w16) * 16**3 / (20**3 - 16**3)
    w1 = sag(FEBeam(case, 8, order=4))
    w10 = sag(FEBeam(case.replace(slenderness=case.slenderness * math.sqrt(10)), 8, order=4))
    fe = w1 + (w10 - w1) * 10 / 9
    assert modal == pytest.approx(-0.0931, abs=5e-5)
    assert fe == pytest.approx(modal, rel=2e-7)
