"""The cross-check of the forced configurations (a transverse body acceleration): its
rows and resolutions per configuration, the paper's configuration left as it was, the
command line's direction options, study files, and the report's sections."""

from __future__ import annotations

import json
import math

import pytest

from analysis.models import ModelSpec
from physics.case import Case
from physics.errors import BadInput
from verification import crosscheck
from verification.cli import main
from verification.quantities import QUANTITIES, point_inputs
from verification.study import Study

UPRIGHT = Case.paper(level=0.06, direction=math.pi / 2)
HORIZONTAL = UPRIGHT.replace(gravity_angle=math.pi / 2)


def test_rows_of_each_configuration():
    """Parametric: the twelve rows as before; forced: omega_1 with and without gravity, the
    static tip values only where the beam sags, and the branch rows; every row has its
    tolerance."""
    assert crosscheck.quantity_names(Case.paper(level=0.2)) == crosscheck.QUANTITY_NAMES
    branch = crosscheck.BRANCH_NAMES
    assert crosscheck.quantity_names(UPRIGHT) == ("omega1", "omega1_no_gravity") + branch
    assert (
        crosscheck.quantity_names(HORIZONTAL)
        == ("omega1", "omega1_no_gravity") + crosscheck.STATIC_NAMES + branch
    )
    assert set(crosscheck.quantity_names(HORIZONTAL)) <= set(crosscheck.TOLERANCE)


def test_configuration_defaults_overrides_and_validation():
    """The forced defaults (0.06 g, H = 10 checked at 14, FE 2 and 3 elements, the
    stiffness check on 2), overrides by name, the stiffness mesh falling back to the finest
    when not in the sequence, and BadInput for a bad value or an unknown name."""
    res = crosscheck.configuration(UPRIGHT)
    assert (res.level, res.modal_n_harmonics, res.modal_n_harmonics_check) == (0.06, 10, 14)
    assert res.fem_n_el == (2, 3) and res.fem_stiffness_n_el == 2
    assert crosscheck.configuration(UPRIGHT, fem_n_el=(3, 4)).fem_stiffness_n_el == 4
    assert crosscheck.configuration(Case.paper(level=0.2)).fem_stiffness_n_el == 4
    assert crosscheck.configuration(UPRIGHT, fem_n_harmonics_check=0).fem_n_harmonics_check is None
    with pytest.raises(BadInput, match="modal_n_harmonics_check"):
        crosscheck.configuration(UPRIGHT, modal_n_harmonics_check=8)
    with pytest.raises(BadInput, match="unknown"):
        crosscheck.configuration(UPRIGHT, harmonics=3)


def test_paper_configuration_studies_and_keys_are_unchanged():
    """The paper's cross-check asks for the same studies and quantities as before the
    forced configurations (so its cached points are found again): its points' inputs
    carry no direction field, and the FE study lists its twelve rows and their H-checks."""
    case = Case.paper(level=0.2)
    studies = crosscheck.crosscheck_studies(case)
    assert [s.name for s in studies] == [
        "crosscheck-modal",
        "crosscheck-modal-H",
        "crosscheck-fem",
        "crosscheck-fem-hcheck",
        "crosscheck-fem-stiff",
    ]
    fem = [f"fem_{n}" for n in crosscheck.QUANTITY_NAMES] + [
        f"fem_{n}_hcheck" for n in crosscheck.BRANCH_NAMES
    ]
    assert list(studies[3].quantities) == fem
    inputs = point_inputs(QUANTITIES["omega1"], ModelSpec("modal", N=6), case, {})
    assert not {"a_z", "gravity_angle"} & set(inputs["case"])


def test_forced_studies_ask_for_the_static_rows_and_no_threshold():
    studies = crosscheck.crosscheck_studies(HORIZONTAL)
    modal = set(studies[0].quantities)
    assert {"static_w", "static_psi_balance", "static_u", "fold_psi_balance"} <= modal
    assert "threshold" not in modal and "pd_low" not in modal
    assert studies[-1].name == "crosscheck-fem-stiff"
    assert [s.name for s in crosscheck.crosscheck_studies(UPRIGHT, fem_stiffness_check=0)][
        -1
    ] == "crosscheck-fem-hcheck"


def test_static_quantities_of_both_models():
    """The static rows: the modal recovered tip rotation is within 1e-6 of the FE one at
    N = 12 (the series value, converging like N^-2, is 6e-4 off), the deflections within
    3e-5; an upright beam has none."""
    modal = QUANTITIES["static_psi_balance"](ModelSpec("modal", N=12), HORIZONTAL)
    fem = QUANTITIES["static_psi"](ModelSpec("fem", n_el=2), HORIZONTAL)
    series = QUANTITIES["static_psi"](ModelSpec("modal", N=12), HORIZONTAL)
    assert modal == pytest.approx(fem, rel=1e-6) and series == pytest.approx(fem, rel=1e-3)
    w = [
        QUANTITIES["static_w"](spec, HORIZONTAL)
        for spec in (ModelSpec("modal", N=12), ModelSpec("fem", n_el=2))
    ]
    assert w[0] == pytest.approx(w[1], rel=3e-5)
    assert QUANTITIES["static_w"](ModelSpec("modal", N=4), UPRIGHT) == 0.0


def test_cli_case_takes_the_directions(capsys):
    """--excitation transverse puts the level on a_z; --excitation 30 splits it;
    --gravity-angle is in degrees; --a-z sets the amplitude itself."""

    def case(*argv):
        assert main(["case", *argv, "--json"]) == 0
        return json.loads(capsys.readouterr().out)["case"]

    out = case("--level", "0.06", "--excitation", "transverse", "--gravity-angle", "90")
    assert out["a_x"] == 0.0 and out["a_z"] == pytest.approx(UPRIGHT.a_z, rel=1e-15)
    assert out["gravity_angle"] == pytest.approx(math.pi / 2, rel=1e-15)
    out = case("--level", "0.1", "--excitation", "30")
    assert out["a_z"] / out["a_x"] == pytest.approx(math.tan(math.radians(30)), rel=1e-14)
    assert case("--a-x", "0.05", "--a-z", "0.01")["a_z"] == 0.01
    assert "a_z" not in case("--level", "0.2")


def test_cli_frc_of_a_forced_case_is_the_period_1_branch(capsys):
    """beamcheck frc --excitation transverse: the period-1 branch (p = 1) through its
    folds, the frc JSON layout without tongue edges."""
    assert (
        main(
            [
                "frc",
                "--excitation",
                "transverse",
                "--level",
                "0.05",
                "--N",
                "2",
                "--method",
                "hb",
                "--harmonics",
                "6",
                "--json",
            ]
        )
        == 0
    )
    out = json.loads(capsys.readouterr().out)
    assert out["p"] == 1 and out["excitation"] == "forced" and out["method"] == "hb"
    assert [sp["kind"] for sp in out["special_points"]].count("fold") == 2
    assert "tongue_edges" not in out and out["branch"][-1]["Omega"] == pytest.approx(
        out["Omega_range"][1], rel=1e-12
    )


def test_study_file_directions():
    """A study's cases take excitation and gravity_angle_deg as on the command line, and
    amplitudes a_x and a_z without levels."""
    base = {"name": "s", "quantities": ["omega1"], "models": ["modal"], "resolution": {"N": [2]}}
    study = Study.from_dict(
        {**base, "cases": {"levels": [0.06], "excitation": "transverse", "gravity_angle_deg": 90}}
    )
    assert study.cases == (HORIZONTAL.replace(Omega=3.65),)
    study = Study.from_dict({**base, "cases": {"a_x": [0.05], "a_z": [0.0, 0.01]}})
    assert [(c.a_x, c.a_z) for c in study.cases] == [(0.05, 0.0), (0.05, 0.01)]
    for bad in (
        {"levels": [0.1], "excitation": "up"},
        {"levels": [0.1], "a_z": [0.1]},
        {"gravity_angle_deg": 400},
        {"a_x": [0.1], "excitation": "axial"},
    ):
        with pytest.raises(BadInput):
            Study.from_dict({**base, "cases": bad})


def test_report_schedules_the_forced_sections_with_full_only():
    """The primary-resonance sections and the forced cross-checks are --full sections;
    the default report computes what it did."""
    from verification.report import schedule
    from verification.report.settings import ReportSettings

    default = schedule.default_sections(ReportSettings())
    full = schedule.default_sections(ReportSettings(full=True))
    forced = {
        "primary_transverse",
        "primary_horizontal",
        "crosscheck_transverse_0.06",
        "crosscheck_horizontal_0.06",
    }
    assert forced <= set(full) and not forced & set(default)


def test_report_renders_a_saved_primary_section(tmp_path):
    """The view draws both models' curves, FE minus modal on each stable stretch, and the
    configuration's cross-check table inside its own section (not among the paper's)."""
    from verification.report.render import build_report
    from verification.verdicts import crosscheck_row

    def branch(shift):
        return [
            {
                "Omega": 1.8 + 0.01 * k,
                "w_tip_max": 0.1 + shift + k * 0.01,
                "psi_tip_max": 0.2 + k * 0.01,
                "u_tip_max": 0.01,
                "stable": k < 6 or k > 8,
            }
            for k in range(12)
        ]

    side = {
        "branch": branch(0.0),
        "special_points": [{"kind": "fold", "Omega": 1.85}],
        "label": "modal N=20",
        "omega_1": 1.8234,
        "static_tip": {"w_tip": 0.0},
        "wall_time": 1.0,
    }
    stretch = {
        "Omega": [1.80, 1.81],
        "w_tip_max": [1e-6, 2e-6],
        "psi_tip_max": [0.0, 1e-6],
        "u_tip_max": [0.0, 0.0],
    }
    data = {
        "title": "the upright beam shaken sideways",
        "case": UPRIGHT.to_dict(),
        "modal": side,
        "fem": {**side, "branch": branch(1e-6), "label": "FE 3 el."},
        "differences": [stretch, stretch],
    }
    entry = {
        "value": 1.0,
        "error": 1e-7,
        "status": "extrapolated",
        "resolution": "r",
        "sequence": {"6": 1.0},
    }
    names = crosscheck.quantity_names(UPRIGHT)
    check = {
        "case": UPRIGHT.to_dict(),
        "modal": {n: entry for n in names},
        "fem": {n: entry for n in names},
        "rows": [crosscheck_row(n, entry, entry, crosscheck.TOLERANCE[n]) for n in names],
        "settings": {
            "modal_N": [6, 8],
            "modal_n_harmonics": 10,
            "modal_n_harmonics_check": 14,
            "fem_n_el": [2, 3],
            "fem_order": 4,
            "fem_n_harmonics": 10,
            "fem_n_harmonics_check": 14,
            "fem_stiffness_check": 10.0,
            "fem_stiffness_n_el": 2,
        },
    }
    text = build_report(
        {"primary_transverse": {"data": data}, "crosscheck_transverse_0.06": {"data": check}},
        tmp_path,
    )[0].read_text()
    assert "Primary resonance: the upright beam shaken sideways" in text
    assert text.count("alt='FE minus modal transverse'") == 2
    assert text.count("<span class='pass'>agree</span>") == len(names)
    assert "alt='primary resonance transverse'" in text
