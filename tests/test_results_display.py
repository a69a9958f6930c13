"""Results that draw and tabulate themselves: each ``plot`` returns its axes and draws the
lines the report's figure draws from the same saved data; ``to_dataframe`` holds the
numbers of the JSON; every result type a command saves loads back in Python; the
notebook display and the one-line repr; the CLI's JSON is the result's dict."""

import json
import subprocess
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from analysis import load_response, plotting  # noqa: E402
from analysis.frc import FrequencyResponse  # noqa: E402
from analysis.frc_hb import HBFrequencyResponse  # noqa: E402
from physics.errors import BadInput  # noqa: E402
from solvers.bifurcation_curves import BifurcationCurve  # noqa: E402
from solvers.results import Branch, BranchPoint, SpecialPoint  # noqa: E402
from verification import crosscheck  # noqa: E402
from verification.cli import main  # noqa: E402
from verification.convergence import ConvergenceResult  # noqa: E402
from verification.crosscheck import CrosscheckResult  # noqa: E402
from verification.plotting import crosscheck_figure  # noqa: E402
from verification.study import StudyResult  # noqa: E402
from verification.verdicts import crosscheck_row  # noqa: E402

TIPS = list(plotting.TIP_KEYS)


def line_data(ax) -> list:
    """(x, y) of every line of ``ax``, NaN kept (the masked stable / unstable parts)."""
    return [
        (np.asarray(line.get_xdata(), float), np.asarray(line.get_ydata(), float))
        for line in ax.get_lines()
    ]


def assert_same_lines(a, b):
    la, lb = line_data(a), line_data(b)
    assert len(la) == len(lb) > 0
    for (xa, ya), (xb, yb) in zip(la, lb):
        np.testing.assert_array_equal(xa, xb)
        np.testing.assert_array_equal(ya, yb)


@pytest.fixture(autouse=True)
def close_figures():
    yield
    plt.close("all")


@pytest.fixture(scope="module")
def saved_frc(tmp_path_factory):
    """``beamcheck frc --out DIR --json`` of the modal N = 2 beam at 0.20 g by harmonic
    balance (H = 6: a closed branch in a few seconds): (directory, its JSON)."""
    out = tmp_path_factory.mktemp("frc") / "modal"
    capture = tmp_path_factory.mktemp("frc_json") / "frc.json"
    with open(capture, "w") as handle, pytest.MonkeyPatch.context() as patch:
        patch.setattr(sys, "stdout", handle)
        status = main(
            [
                "frc",
                "--model",
                "modal",
                "--N",
                "2",
                "--level",
                "0.20",
                "--method",
                "hb",
                "--harmonics",
                "6",
                "--out",
                str(out),
                "--json",
            ]
        )
    assert status == 0
    return out, json.loads(capture.read_text())


# --- frequency responses and branches -------------------------------------------------


def test_saved_frequency_response_loads_and_tabulates_as_the_cli_printed(saved_frc):
    """load_response reads the harmonic-balance response of ``frc --out`` (without the
    model: data only); its table has one row per point of the JSON's branch with the same
    Omega, tip maxima and stability, and its special points are the JSON's."""
    directory, printed = saved_frc
    frc = load_response(directory)
    assert isinstance(frc, HBFrequencyResponse) and frc.problem is None
    assert frc.success and frc.tongue_edges() == (
        printed["tongue_edges"]["low"],
        printed["tongue_edges"]["high"],
    )
    table = frc.to_dataframe()
    assert list(table.columns[:6]) == ["Omega", *TIPS, "stable", "special"][:6]
    assert len(table) == len(printed["branch"])
    for key in ["Omega", *TIPS]:
        np.testing.assert_array_equal(table[key], [p[key] for p in printed["branch"]])
    assert [
        None if v is None or v is np.nan or str(v) == "<NA>" else bool(v) for v in table["stable"]
    ] == [p.get("stable") for p in printed["branch"]]
    specials = frc.special_points_dataframe()
    assert list(specials["kind"]) == [sp["kind"] for sp in printed["special_points"]]
    np.testing.assert_array_equal(
        specials["Omega"], [sp["Omega"] for sp in printed["special_points"]]
    )


def test_branch_with_points_missing_a_record_entry_saves_and_loads(saved_frc, tmp_path):
    """The closing vertex of a harmonic-balance branch has no stability (Hill's method
    is not run there): the branch saves, and loads with the same records, the entry
    still absent at that point."""
    branch = load_response(saved_frc[0]).branch
    assert "stable" not in branch.points[-1].record and "stable" in branch.points[0].record
    again = Branch.load(branch.save(tmp_path / "b"))
    assert [sorted(p.record) for p in again.points] == [sorted(p.record) for p in branch.points]
    assert again.to_dataframe().equals(branch.to_dataframe())


def test_shooting_response_saves_and_loads_without_its_system(saved_frc, tmp_path):
    """A response without harmonics in its meta (the shooting driver's) loads as a
    FrequencyResponse; the base class refuses a harmonic-balance directory, naming the
    loader."""
    hb = load_response(saved_frc[0])
    meta = {k: v for k, v in hb.meta.items() if k not in ("n_harmonics", "omega_1")}
    shooting = FrequencyResponse(hb.trivial, hb.branch, True, "done", 1.0, meta)
    loaded = load_response(shooting.save(tmp_path / "s"))
    assert type(loaded) is FrequencyResponse and loaded.omega_1 is None
    assert loaded.to_dataframe().equals(shooting.to_dataframe())
    with pytest.raises(BadInput, match="HBFrequencyResponse.load"):
        FrequencyResponse.load(saved_frc[0])
    with pytest.raises(BadInput, match="omega_1"):
        loaded.plot(x="Omega/omega_1")


def test_frequency_response_plot_draws_the_reports_lines(saved_frc):
    """``plot`` of every tip maximum draws, line for line, what the report's figure
    (analysis.plotting.frequency_response_figure, fed the saved JSON branch) draws;
    against Omega/omega_1 the abscissae are divided by the response's omega_1."""
    frc = load_response(saved_frc[0])
    report = plotting.frequency_response_figure({"m": saved_frc[1]["branch"]}, "0.20 g")
    axes = frc.plot(key=TIPS, label="m", special_points=False)
    assert len(axes) == 3
    for ours, theirs in zip(axes, report.axes):
        assert_same_lines(ours, theirs)
        assert ours.get_ylabel() == theirs.get_ylabel()
    scaled = frc.plot(x="Omega/omega_1", special_points=False)
    np.testing.assert_allclose(line_data(scaled)[0][0], frc.branch.lam / frc.meta["omega_1"])


def test_frequency_response_plot_marks_special_points_and_overlays_another(saved_frc):
    """With its special points each tongue edge and the fold is a marker at its Omega
    and tip deflection, labelled by its kind; ``others`` draws a second response on the
    same axes in the next colour."""
    frc = load_response(saved_frc[0])
    ax = frc.plot(others={"copy": saved_frc[1]})
    marks = [line for line in ax.get_lines() if len(line.get_xdata()) == 1]
    fold = next(sp for sp in saved_frc[1]["special_points"] if sp["kind"] == "fold")
    assert any(
        line.get_xdata()[0] == fold["Omega"] and line.get_ydata()[0] == fold["w_tip_max"]
        for line in marks
    )
    assert {t.get_text() for t in ax.texts} == {"BP", "fold"}
    curves = [line for line in ax.get_lines() if len(line.get_xdata()) > 1]
    assert len(curves) == 4 and curves[0].get_color() != curves[2].get_color()


def test_branch_plot_and_tables():
    """A branch drawn against its parameter: the stable part solid, the unstable part
    dashed (NaN elsewhere), its special point marked; its table and special-point table
    hold the records."""
    points = [
        BranchPoint(np.zeros(1), lam, {"y_max": lam**2, "stable": lam < 1.5}, np.zeros(2))
        for lam in (1.0, 1.5, 2.0)
    ]
    fold = SpecialPoint(
        "fold", 1.25, np.zeros(1), {}, (1.0, 1.5), (0, 0.1), 1, np.zeros(2), {"y_max": 1.5625}
    )
    branch = Branch("mu", points, [fold])
    ax = branch.plot("y_max")
    (x, solid), (_, dashed), (mx, my) = line_data(ax)
    np.testing.assert_array_equal(x, [1.0, 1.5, 2.0])
    np.testing.assert_array_equal(solid, [1.0, np.nan, np.nan])
    np.testing.assert_array_equal(dashed, [np.nan, 2.25, 4.0])
    assert (mx[0], my[0]) == (1.25, 1.5625)
    table = branch.to_dataframe()
    assert list(table.columns[:2]) == ["mu", "special"] and list(table["y_max"]) == [1, 2.25, 4]
    assert branch.special_points_dataframe().loc[0, "kind"] == "fold"
    assert "\n" not in repr(branch) and "fold" in repr(branch)
    assert "<table>" in branch._repr_html_()


# --- two-parameter curves -----------------------------------------------------------


def _curves():
    tongue = BifurcationCurve(
        "PD",
        "Omega",
        "a_x",
        [],
        True,
        "done",
        0.0,
        [{"Omega": 3.6, "a_x": 0.08}, {"Omega": 3.65, "a_x": 0.05}, {"Omega": 3.7, "a_x": 0.08}],
        [{"kind": "minimum", "Omega": 3.65, "a_x": 0.05, "located": True, "message": ""}],
    )
    fold = BifurcationCurve(
        "fold",
        "Omega",
        "a_x",
        [],
        True,
        "done",
        0.0,
        [{"Omega": 3.9, "a_x": 0.09}, {"Omega": 3.7, "a_x": 0.06}, {"Omega": 3.8, "a_x": 0.07}],
        [{"kind": "cusp", "Omega": 3.7, "a_x": 0.06, "located": True, "message": ""}],
    )
    return tongue, fold


def test_curves_plot_draws_the_reports_lines_and_marks_the_cusp():
    """plot_curves of two curve results at a case draws the report's figure (fed their
    curve_json) line for line, the levels a_x / (sqrt(2) Gamma), plus the fold curve's
    cusp; BifurcationCurve.plot draws (lam, mu) with its minimum marked."""
    from analysis.curves import curve_json
    from physics import Case

    case = Case.paper()
    tongue, fold = _curves()
    report = plotting.curves_figure(curve_json(tongue, case), curve_json(fold, case), {})
    ax = plotting.plot_curves(tongue, fold, case=case)
    ours, theirs = line_data(ax), line_data(report.axes[0])
    assert len(ours) == len(theirs) + 1  # the cusp
    for (xa, ya), (xb, yb) in zip(ours, theirs):
        np.testing.assert_array_equal(xa, xb)
        np.testing.assert_allclose(ya, yb, rtol=1e-15)
    np.testing.assert_allclose(
        ours[0][1], np.array([0.08, 0.05, 0.08]) / (np.sqrt(2) * case.Gamma), rtol=1e-14
    )
    assert ours[-1][0][0] == 3.7  # the cusp at its Omega
    own = tongue.plot()
    np.testing.assert_array_equal(line_data(own)[0][1], [0.08, 0.05, 0.08])
    assert [t.get_text() for t in own.texts] == ["minimum"]
    assert list(fold.to_dataframe()["Omega"]) == [3.9, 3.7, 3.8]
    assert fold.special_points_dataframe().loc[0, "kind"] == "cusp"
    assert "\n" not in repr(fold)


# --- cross-check and convergence results --------------------------------------------


def _crosscheck_dict() -> dict:
    """A cross-check result with both sides and a sequence for every quantity."""
    side = {
        "value": 1.0,
        "error": 1e-6,
        "status": "extrapolated",
        "resolution": "r",
        "sequence": {"6": 1.1, "8": 1.05, "10": 1.02},
        "limit": {"value": 1.0, "order": 3.0},
    }
    fem = {**side, "sequence": {"2": 1.2, "4": 1.01}}
    rows = [
        crosscheck_row(name, side, fem, crosscheck.TOLERANCE[name])
        for name in crosscheck.QUANTITY_NAMES
    ]
    return {
        "case": {"level_g_rms": 0.2, "gravity": True},
        "rows": rows,
        "modal": {name: side for name in crosscheck.QUANTITY_NAMES},
        "fem": {name: fem for name in crosscheck.QUANTITY_NAMES},
        "success": True,
        "failures": [],
        "settings": {
            "modal_N": [6, 8, 10],
            "modal_n_harmonics": 40,
            "fem_n_el": [2, 4],
            "fem_order": 4,
            "fem_n_harmonics": 30,
        },
        "timing": {
            "wall_time": 1.0,
            "computed_worker_time": 0.0,
            "modal_worker_time": 0.0,
            "fem_worker_time": 0.0,
        },
    }


def test_crosscheck_result_is_its_json_and_draws_the_reports_histories(
    tmp_path, capsys, monkeypatch
):
    """``beamcheck crosscheck --out FILE`` writes the result's dict (to_json, unchanged)
    and --json prints it with the verdict summary; CrosscheckResult.load reads the file;
    its plot draws every history of the report's figure, and one quantity alone the same
    lines; the table has one row per quantity with both limits and the verdict."""
    result = CrosscheckResult(_crosscheck_dict())
    monkeypatch.setattr(crosscheck, "run", lambda *a, **k: CrosscheckResult(result))
    out = tmp_path / "cc.json"
    main(["crosscheck", "--out", str(out), "--json", "--no-progress", "--no-refine"])
    printed = json.loads(capsys.readouterr().out)
    assert json.loads(out.read_text()) == result.to_json() == dict(result)
    assert {k: v for k, v in printed.items() if k not in ("passed", "problems")} == dict(result)
    loaded = CrosscheckResult.load(out)
    assert loaded == result
    grid, report = loaded.plot(), crosscheck_figure(_crosscheck_dict())
    assert len(grid) == len(crosscheck.QUANTITY_NAMES)
    for ours, theirs in zip(grid, report.axes):
        assert_same_lines(ours, theirs)
    assert_same_lines(loaded.plot("fold_w"), report.axes[6])
    modal, fe, bar = line_data(grid[0])
    # |f - L| / |L| of the modal sequence 1.1, 1.05, 1.02 against h = 1/N, the bar 1e-6
    np.testing.assert_allclose(modal[0], [1 / 6, 1 / 8, 1 / 10], rtol=1e-12)
    np.testing.assert_allclose(modal[1], [0.1, 0.05, 0.02], rtol=1e-12)
    assert bar[1][0] == pytest.approx(result["rows"][0]["combined_error"])
    table = loaded.to_dataframe()
    assert list(table["quantity"]) == list(crosscheck.QUANTITY_NAMES)
    assert (table["modal_value"] == 1.0).all() and set(table["verdict"]) == {"agree"}
    histories = loaded.to_dataframe(histories=True)
    assert len(histories) == 5 * len(crosscheck.QUANTITY_NAMES)
    assert "\n" not in repr(loaded) and "12 agree" in repr(loaded)
    with pytest.raises(BadInput, match="quantity"):
        loaded.plot("nonsense")


def test_convergence_json_loads_tabulates_and_draws_its_order(tmp_path, capsys):
    """``beamcheck converge --json`` redirected to a file loads as a ConvergenceResult
    whose table is its rows; its plot draws |f - L| against N (L the extrapolated limit)
    with the fitted law and the observed order in the legend, and with reference
    "finest" the report's differences |f / f_finest - 1|. The modal omega_1 over even N
    converges at the order 3 (verification.convergence) within 0.3."""
    assert (
        main(
            [
                "converge",
                "--model",
                "modal",
                "--N",
                "4,6,8,10",
                "--quantity",
                "omega1",
                "--cache",
                str(tmp_path / "cache"),
                "--workers",
                "1",
                "--no-progress",
                "--json",
            ]
        )
        == 0
    )
    path = tmp_path / "converge.json"
    path.write_text(capsys.readouterr().out)
    result = ConvergenceResult.load(path)
    rows = result["rows"]
    table = result.to_dataframe()
    assert list(table["N"]) == [4, 6, 8, 10]
    np.testing.assert_array_equal(table["omega1"], [r["omega1"] for r in rows])
    summary = result.to_dataframe(summary=True)
    assert summary.loc[0, "observed_order"] == pytest.approx(3.0, abs=0.3)
    ax = result.plot()
    (x, e), (_, law) = line_data(ax)
    limit = result["analysis"]["omega1"]["reference"]["value"]
    np.testing.assert_allclose(e, [abs(r["omega1"] - limit) for r in rows], rtol=1e-12)
    assert (
        f"observed {result['observed_order']['omega1']:.2f}"
        in ax.get_legend().get_texts()[0].get_text()
    )
    ((xf, ef),) = line_data(result.plot(reference="finest"))
    np.testing.assert_allclose(
        ef, [abs(r["omega1"] / rows[-1]["omega1"] - 1) for r in rows[:-1]], rtol=1e-12
    )
    assert "\n" not in repr(result) and "<table>" in result._repr_html_()


def test_study_saved_by_the_cli_loads_and_tabulates(tmp_path, capsys):
    """``beamcheck study`` writes DIR/<name>.json; StudyResult.load reads it with its
    rows, and the table has one row per point and value (a dict-valued quantity's
    entries as "threshold.a_x")."""
    toml = tmp_path / "s.toml"
    toml.write_text(
        'name = "tiny"\nquantities = ["omega1", "threshold"]\n'
        'models = ["modal"]\n[resolution]\nN = [2]\n'
        "steps_per_period = [32]\n[cases]\nlevels = [0.2]\n"
    )
    assert (
        main(
            [
                "study",
                str(toml),
                "--out",
                str(tmp_path / "out"),
                "--cache",
                str(tmp_path / "cache"),
                "--workers",
                "1",
                "--no-progress",
                "--json",
            ]
        )
        == 0
    )
    printed = json.loads(capsys.readouterr().out)
    study = StudyResult.load(tmp_path / "out" / "tiny.json")
    assert study.rows == printed["rows"] and study.success
    table = study.to_dataframe()
    names = sorted(set(table["quantity"]))
    assert "omega1" in names and "threshold.a_x" in names
    omega = table[table["quantity"] == "omega1"]
    assert list(omega["N"]) == [2]
    assert (omega["value"] > 1.8).all()
    assert "\n" not in repr(study)


# --- packaging ----------------------------------------------------------------------


def test_to_dataframe_without_pandas_names_the_extra(monkeypatch):
    """Without pandas, to_dataframe raises ImportError naming the ``table`` extra."""
    monkeypatch.setitem(sys.modules, "pandas", None)
    with pytest.raises(ImportError, match=r"beamcheck\[table\]"):
        CrosscheckResult(_crosscheck_dict()).to_dataframe()


def test_commands_that_do_not_plot_import_no_matplotlib():
    """The command line, the results and the analyses import matplotlib only when they
    draw (a fresh interpreter)."""
    code = (
        "import sys, verification.cli, verification.convergence, verification.crosscheck, "
        "analysis.frc, analysis.frc_hb, analysis.frc_parameter, solvers.results, "
        "solvers.bifurcation_curves; print('matplotlib' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
