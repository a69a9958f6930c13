"""Observed orders and Richardson extrapolation: synthetic sequences of known order, the
Newmark time step (order 2) and the modal omega_1 in N (algebraic, ~ N^-3)."""

import json

import numpy as np
import pytest

from analysis.extrapolation import analyse, richardson, three_point_order
from physics.case import Case
from verification.cli import main
from verification.convergence import converge
from verification.exact import heavy_column_frequencies, tip_mass_frequencies


def test_three_point_order_exact_for_power_laws():
    """f = f* + C h^p is reproduced to round-off (1e-9 in p) for a geometric and a
    non-geometric (h = 1/N) sequence."""
    for h in (np.array([0.4, 0.2, 0.1]), 1.0 / np.array([7.0, 8.0, 10.0])):
        for p in (1.0, 2.0, 3.5):
            assert three_point_order(h, 1.5 + 0.7 * h**p) == pytest.approx(p, abs=1e-9)
    assert three_point_order([0.4, 0.2, 0.1], [1.0, 1.1, 1.05]) is None  # oscillating


def test_richardson_recovers_order_2_and_the_limit():
    """f = 1 + 0.5 h^2 + 0.2 h^3, h = 0.1 / 2^k: the order tends to 2 (error O(h), here
    < 0.02), the limit is recovered to O(h^3) and the stated error bounds the true one."""
    h = 0.1 / 2.0 ** np.arange(5)
    ext = richardson(h, 1.0 + 0.5 * h**2 + 0.2 * h**3)
    assert ext.asymptotic and ext.order == pytest.approx(2.0, abs=0.02)
    assert abs(ext.value - 1.0) <= ext.error_estimate
    assert abs(ext.value - 1.0) < 1e-6


def test_richardson_algebraic_in_N():
    """f = 2 + 3 N^-3 + N^-4 over N = 6..12: order 3 within 0.1, limit within the
    stated error."""
    N = np.arange(6, 13, dtype=float)
    ext = richardson(1.0 / N, 2.0 + 3.0 * N**-3 + N**-4)
    assert ext.asymptotic and ext.order == pytest.approx(3.0, abs=0.1)
    assert abs(ext.value - 2.0) <= ext.error_estimate


@pytest.mark.parametrize(
    "f, why",
    [
        ([1.0, 1.2, 1.1, 1.15, 1.12], "change sign"),
        ([1.0, 1.5, 1.75, 1.875, 1.99], "successive observed orders"),
        ([1.0, 1.25, 1.3125], "need at least 4"),
    ],
)
def test_richardson_says_not_asymptotic(f, why):
    """Oscillating differences, disagreeing orders (1, 1, 0.14) and too few points give
    no extrapolated value and a message that starts with 'not asymptotic'."""
    ext = richardson(0.1 / 2.0 ** np.arange(len(f)), f)
    assert not ext.asymptotic and ext.value is None
    assert ext.message.startswith("not asymptotic") and why in ext.message


def test_analyse_fits_algebraic_and_exponential_laws():
    """For N and harmonics both laws are fitted and the better one is listed first:
    exponential for f = exp(-0.8 n), algebraic (p = 2) for f = n^-2."""
    n = np.arange(4, 12, dtype=float)
    spectral = analyse("n_harmonics", n, 1 / n, np.exp(-0.8 * n), exact=0.0)
    assert spectral["fits"][0]["kind"] == "exponential"
    assert spectral["fits"][0]["c"] == pytest.approx(0.8, rel=1e-9)
    algebraic = analyse("N", n, 1 / n, n**-2.0, exact=0.0)
    assert algebraic["fits"][0]["kind"] == "algebraic"
    assert algebraic["fits"][0]["p"] == pytest.approx(2.0, rel=1e-9)


def test_converge_newmark_tip_at_end_is_order_2(tmp_path, capsys):
    """`beamcheck converge` in dt: the tip deflection of the one-mode modal model after 4
    forcing periods (0.20 g, w_tip0 = 0.3, a nonlinear transient) with Newmark's average
    acceleration. Theory: order 2; observed 1.99-2.00 for 32..512 steps per period
    (tolerance 0.05: the pre-asymptotic drift of the last orders is ~0.01)."""
    argv = [
        "converge",
        "--model",
        "modal",
        "--N",
        "1",
        "--steps-per-period",
        "32,64,128,256,512",
        "--quantity",
        "end_w,end_psi",
        "--periods",
        "4",
        "--w-tip0",
        "0.3",
        "--level",
        "0.2",
        "--cache",
        str(tmp_path / "cache"),
        "--csv",
        str(tmp_path / "dt.csv"),
        "--plot",
        str(tmp_path / "dt.png"),
        "--json",
        "--no-progress",
    ]
    assert main(argv) == 0
    out = json.loads(capsys.readouterr().out)
    for name in ("end_w", "end_psi"):
        assert out["observed_order"][name] == pytest.approx(2.0, abs=0.05)
        assert out["extrapolated"][name]["asymptotic"]
        assert out["fits"][name][0]["p"] == pytest.approx(2.0, abs=0.05)
    assert len(out["rows"]) == 5 and out["rows"][0]["steps_per_period"] == 32
    assert (tmp_path / "dt.png").stat().st_size > 1000
    assert (tmp_path / "dt.csv").read_text().splitlines()[0] == "steps_per_period,h,end_w,end_psi"


def test_modal_omega1_converges_like_N_cubed(tmp_path):
    """omega_1 of the modal model without gravity against the exact tip-mass frequency
    equation, N = 4..12: least-squares rate 2.9-3.0 (every Phi_k''(1) = 0, zero tip shear,
    while the tip mass makes psi''(1) != 0), last-triple order 2.99 (within 0.05 of 3), the
    Richardson value within its stated error of the exact root. With gravity the error
    alternates between odd and even N (local rates 2.8 / 3.1), so successive orders over
    N = 4..16 disagree and the sequence is rightly "not asymptotic"; over even N = 4..16
    it is, and the extrapolated value lies within its stated error (4e-8) of the
    independent heavy-column shooting (verification.exact)."""
    case = Case.paper(gravity=False)
    exact = float(tip_mass_frequencies(case.tip_mass_ratio, 1)[0])
    out = converge(
        "modal",
        "N",
        {"N": tuple(range(4, 13))},
        ["omega1"],
        case,
        exact={"omega1": exact},
        cache=tmp_path / "cache",
        progress=False,
    )
    a = out["analysis"]["omega1"]
    fit = a["fits"][0]
    assert fit["kind"] == "algebraic" and fit["reference"] == "exact"
    assert fit["p"] == pytest.approx(2.95, abs=0.05)
    assert a["observed_order"] == pytest.approx(3.0, abs=0.05)
    assert abs(a["extrapolated"]["value"] - exact) <= a["extrapolated"]["error_estimate"]
    gravity = converge(
        "modal",
        "N",
        {"N": tuple(range(4, 17))},
        ["omega1"],
        Case.paper(),
        cache=tmp_path / "cache",
        progress=False,
    )
    assert gravity["messages"]["omega1"].startswith("not asymptotic: successive observed orders")
    N = np.arange(4, 17, 2)
    values = [row["omega1"] for row in gravity["rows"] if row["N"] % 2 == 0]
    even = analyse("N", N, 1.0 / N, values)["extrapolated"]
    reference = float(heavy_column_frequencies(0.298, 0.570, 1)[0])
    assert even["asymptotic"] and abs(even["value"] - reference) <= even["error_estimate"]


def test_converge_rejects_an_axis_the_quantity_ignores(tmp_path, capsys):
    """omega1 does not depend on the time step: exit 2 with one line."""
    code = main(
        [
            "converge",
            "--N",
            "2",
            "--steps-per-period",
            "16,32,64",
            "--quantity",
            "omega1",
            "--cache",
            str(tmp_path),
        ]
    )
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "used by none" in err[0]
