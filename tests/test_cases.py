"""Case construction and validation (Eq. 9)."""

import math

import pytest

from physics.case import Case, SIData


def test_case_level_to_a_x_matches_spec():
    """SPEC 2: a_x = sqrt(2) level Gamma gives 0.0632, 0.0843, 0.1054 (to the 4 digits quoted)."""
    for level, a_x in ((0.15, 0.0632), (0.20, 0.0843), (0.25, 0.1054)):
        assert Case.paper(level=level).a_x == pytest.approx(a_x, abs=5e-5)
        assert Case.paper(level=level).level_g_rms == pytest.approx(level, rel=1e-14)


def test_case_from_si_reproduces_table1_groups():
    """Table 1 data give Gamma = 0.29815 (the paper rounds it to 0.2982) and gamma = 0.5701;
    J_d = h^2/(12 L^2) exactly."""
    case = Case.from_si()
    assert case.Gamma == pytest.approx(0.29815, abs=5e-6)
    assert case.tip_mass_ratio == pytest.approx(0.5701, abs=5e-5)
    si = SIData()
    assert case.J_d == pytest.approx(si.h_si**2 / (12 * si.L_si**2), rel=1e-13)
    assert case.si.T0_si == pytest.approx(si.L_si**2 * math.sqrt(si.m_si / si.EI_si), rel=1e-15)


def test_case_gamma_eff_combines_gravity_and_base_acceleration():
    case = Case.paper(a_x=0.1, Omega=2.0)
    tau = 0.3
    assert case.Gamma_eff(tau) == pytest.approx(0.298 - 0.1 * math.sin(0.6), rel=1e-15)
    assert case.replace(gravity=False).Gamma_eff(tau) == pytest.approx(-0.1 * math.sin(0.6))


@pytest.mark.parametrize(
    "field,value",
    [
        ("c_d", -0.1),
        ("eta_d", -1e-3),
        ("Omega", 0.0),
        ("a_x", float("nan")),
        ("tip_mass_ratio", "x"),
        ("nu", 0.5),
    ],
)
def test_case_rejects_bad_fields_with_named_message(field, value):
    with pytest.raises(ValueError, match=field):
        Case(**{field: value})


def test_case_rejects_negative_level_and_both_excitations():
    with pytest.raises(ValueError, match="level"):
        Case.paper(level=-0.1)
    with pytest.raises(ValueError, match="either"):
        Case.paper(level=0.1, a_x=0.1)


@pytest.mark.parametrize("model", ["modal", "fem"])
def test_with_params_of_the_forcing_shares_the_model_and_equals_a_rebuilt_one(model):
    """Changing only Omega and a_x gives a shallow copy (physics.case.with_forcing) whose
    residual equals that of a model built for the new case, bit for bit; any other field
    (gamma) rebuilds the model."""
    import numpy as np

    from fem.model import FEBeam
    from modal_model.model import ModalBeam

    case = Case.paper(level=0.20, Omega=3.7)
    build = (
        (lambda c: ModalBeam(c, 4))
        if model == "modal"
        else (lambda c: FEBeam(c, n_el=2, order=2, mixed=True))
    )
    base = build(case)
    moved = base.with_params(Omega=3.6, a_x=0.1)
    assert moved.params == case.replace(Omega=3.6, a_x=0.1) and base.params == case
    rng = np.random.default_rng(0)
    q, v, a = (0.1 * rng.normal(size=base.n_dof) for _ in range(3))
    fresh = build(case.replace(Omega=3.6, a_x=0.1))
    assert np.array_equal(moved.residual(q, v, a, 0.7), fresh.residual(q, v, a, 0.7))
    assert not np.array_equal(base.residual(q, v, a, 0.7), moved.residual(q, v, a, 0.7))
    heavier = base.with_params(tip_mass_ratio=0.8)
    assert np.array_equal(
        heavier.residual(q, v, a, 0.7),
        build(case.replace(tip_mass_ratio=0.8)).residual(q, v, a, 0.7),
    )
