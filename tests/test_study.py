"""Studies: local processes and a dask LocalCluster agree exactly; an interrupted study
resumes without recomputing finished points; bad study files are rejected before
anything runs, naming the file, the line and the reason."""

import functools
import json
import textwrap
from pathlib import Path

import pytest

from physics.case import Case
from verification.cli import main
from verification.quantities import QUANTITIES, Quantity
from verification.study import Study, run_study

SMALL = """
name = "tiny"
quantities = ["omega1", "omega2", "pd_low", "pd_high"]
models = ["modal"]
[resolution]
N = "2:3"
steps_per_period = 16
[cases]
levels = [0.20]
gravity = [true]
"""


def _write(tmp_path, text, name="study.toml"):
    path = tmp_path / name
    path.write_text(textwrap.dedent(text).lstrip())
    return path


def _counted(spec, case, marker_dir, limit=None):
    """A cheap quantity that leaves one marker file per finished call and raises
    KeyboardInterrupt (as Ctrl-C would) once ``limit`` calls have finished."""
    markers = Path(marker_dir)
    if limit is not None and len(list(markers.glob("*.done"))) >= limit:
        raise KeyboardInterrupt
    name = f"N{spec.N}-g{int(case.gravity)}-a{case.a_x:.8f}"
    (markers / f"{name}.done").write_text("")
    return float(spec.N) + case.a_x + float(case.gravity)


def _failing(spec, case):
    raise ValueError(f"no convergence at N = {spec.N}")


def _registry(marker_dir, limit=None):
    counted = Quantity(
        "counted",
        functools.partial(_counted, marker_dir=str(marker_dir), limit=limit),
        {"modal": ("N",)},
    )
    failing = Quantity("failing", _failing, {"modal": ("N",)})
    return {**QUANTITIES, "counted": counted, "failing": failing}


COUNTED = {
    "name": "counted",
    "quantities": ["counted"],
    "models": ["modal"],
    "resolution": {"N": "1:4"},
    "cases": {"levels": [0.15, 0.20], "gravity": [True, False]},
}


def test_study_same_rows_locally_and_on_dask_localcluster(tmp_path):
    """Exactly equal values (==, no tolerance): the same deterministic code on the same
    machine, once in spawned local processes and once on a real dask LocalCluster with
    two worker processes."""
    distributed = pytest.importorskip("distributed")
    study = Study.from_toml(_write(tmp_path, SMALL))
    local = run_study(study, cache=tmp_path / "local", progress=False)
    with distributed.LocalCluster(
        n_workers=2, processes=True, threads_per_worker=1, dashboard_address=None
    ) as cluster:
        remote = run_study(
            study, scheduler=cluster.scheduler_address, cache=tmp_path / "dask", progress=False
        )
    assert local.success and remote.success, (local.message, remote.message)
    assert local.n_points == remote.n_points == 8
    assert [r["key"] for r in local.rows] == [r["key"] for r in remote.rows]
    assert [r["value"] for r in local.rows] == [r["value"] for r in remote.rows]
    omega1 = [r["value"] for r in local.rows if r["quantity"] == "omega1"]
    assert omega1 == pytest.approx([1.8256279, 1.8241985], abs=1e-7)  # modal N = 2, 3


def test_interrupted_study_resumes_without_recomputing_finished_points(tmp_path):
    """16 points; the quantity raises KeyboardInterrupt after 5 finished calls. Every call
    that finished is in the cache (markers == cache files), and the rerun computes
    exactly the other points: no marker of the first run reappears."""
    first, second = tmp_path / "run1", tmp_path / "run2"
    first.mkdir()
    second.mkdir()
    cache = tmp_path / "cache"
    study = Study.from_dict(COUNTED, _registry(first))
    with pytest.raises(KeyboardInterrupt):
        run_study(study, _registry(first, limit=5), cache=cache, progress=False)
    done_first = {p.stem for p in first.glob("*.done")}
    cached = list(cache.glob("*.json"))
    assert 5 <= len(done_first) < 16
    assert len(cached) == len(done_first)
    result = run_study(study, _registry(second), cache=cache, progress=False)
    done_second = {p.stem for p in second.glob("*.done")}
    assert result.success and result.n_points == 16
    assert done_first.isdisjoint(done_second)
    assert len(done_second) == 16 - len(done_first) == result.n_computed
    assert result.n_cached == len(done_first)
    assert sorted(r["value"] for r in result.rows) == sorted(
        n + Case.paper(level=lv).a_x + g for n in (1, 2, 3, 4) for lv in (0.15, 0.2) for g in (0, 1)
    )


def test_failed_points_are_reported_not_cached(tmp_path):
    """A quantity that raises ValueError gives rows with value None and the reason; the
    study reports failure, caches nothing for them and goes on with the other points."""
    data = dict(
        COUNTED,
        quantities=["counted", "failing"],
        resolution={"N": [1, 2]},
        cases={"levels": [0.2]},
    )
    registry = _registry(tmp_path)
    result = run_study(
        Study.from_dict(data, registry),
        registry,
        cache=tmp_path / "c",
        progress=False,
        max_workers=1,
    )
    assert not result.success and result.n_failed == 2
    failed = [r for r in result.rows if r["quantity"] == "failing"]
    assert all(r["value"] is None and "no convergence at N" in r["error"] for r in failed)
    assert len(list((tmp_path / "c").glob("*.json"))) == 2


def test_quantity_shared_by_cases_is_computed_once(tmp_path):
    """omega1 does not depend on the excitation: two levels give two rows, one point."""
    data = {
        "quantities": ["counted"],
        "models": ["modal"],
        "resolution": {"N": 2},
        "cases": {"levels": [0.1, 0.2]},
    }
    counted = Quantity(
        "counted",
        functools.partial(_counted, marker_dir=str(tmp_path)),
        {"modal": ("N",)},
        ignores=("a_x", "Omega"),
    )
    registry = {"counted": counted}
    result = run_study(
        Study.from_dict(data, registry),
        registry,
        cache=tmp_path / "c",
        progress=False,
        max_workers=1,
    )
    assert len(result.rows) == 2 and result.n_points == 1
    assert len(list(tmp_path.glob("*.done"))) == 1


BAD = [
    (
        'quantities = ["omega1", "omega9"]\nmodels = ["modal"]\n[resolution]\nN = 2\n',
        1,
        "unknown quantity 'omega9'",
    ),
    ('quantities = ["omega1"]\n[resolution]\nN = 2\n', None, "missing field 'models'"),
    (
        'quantities = ["omega1"]\nmodels = ["modal"]\n\n[resolution]\nN = [2, 50]\n',
        5,
        "N must be an integer in [1, 20], got 50",
    ),
    ('quantities = ["omega1"]\nmodels = ["fem"]\n[resolution]\nN = 2\n', 3, "missing field 'n_el'"),
    (
        'quantities = ["omega1"]\nmodels = ["modal"]\n[resolution]\nN = 2\nstep = 3\n',
        5,
        "unknown key 'step' in [resolution]",
    ),
    (
        'quantities = ["omega1"]\nmodels = ["modal"]\ncolour = 1\n[resolution]\nN = 2\n',
        3,
        "unknown key 'colour'",
    ),
    (
        'quantities = ["omega1"]\nmodels = ["modal"]\n[resolution]\nN = "4:2"\n',
        4,
        "must have A <= B",
    ),
    ('quantities = ["omega3"]\nmodels = ["modal"]\n[resolution]\nN = "2:4"\n', 4, "needs N >= 3"),
    (
        'quantities = ["omega1"]\nmodels = ["modal"]\n[resolution]\nN = 2\n'
        "steps_per_period = [16]\n",
        5,
        "used by none of the quantities",
    ),
    (
        'quantities = ["steady_w"]\nmodels = ["modal"]\n[resolution]\nN = 2\n'
        "[parameters]\nperiods = 1\n",
        6,
        "periods must be an integer >= 2",
    ),
    (
        'quantities = ["fold_Omega"]\nmodels = ["modal"]\n[resolution]\nN = 2\n'
        "[parameters]\nds_max = 0\n",
        6,
        "ds_max must be a finite number > 0",
    ),
    (
        'quantities = ["fold_Omega"]\nmodels = ["modal"]\n[resolution]\nN = 2\n'
        "[parameters]\nmax_steps = 2.5\n",
        6,
        "max_steps must be an integer >= 1",
    ),
    (
        'quantities = ["threshold"]\nmodels = ["fem"]\n[resolution]\nn_el = 4\n',
        1,
        "not available for the model(s) fem",
    ),
    (
        'quantities = ["omega1"]\nmodels = ["modal"]\n[resolution]\nN = 2\n[cases]\n'
        "levels = [0.2]\nc_d = -1.0\n",
        7,
        "c_d must lie in",
    ),
    (
        'quantities = ["omega1"]\nmodels = ["modal"]\n[resolution]\nN = 2\n[dask]\n'
        'scheduler = "localhost"\n',
        6,
        "tcp://HOST:PORT",
    ),
    ('quantities = ["omega1"\nmodels = ["modal"]\n', None, "not valid TOML"),
]


@pytest.mark.parametrize("text, line, reason", BAD)
def test_bad_study_file_rejected_with_line_and_reason(tmp_path, text, line, reason):
    """The message starts with FILE:LINE (the line of the offending key) and gives the
    reason."""
    path = _write(tmp_path, text)
    with pytest.raises(ValueError) as err:
        Study.from_toml(path)
    message = str(err.value)
    prefix = f"{path}:{line}: " if line else f"{path}"
    assert message.startswith(prefix), message
    assert reason in message


def test_cli_bad_study_exits_2_before_running(tmp_path, capsys):
    """One error line, exit code 2, and no cache or result written."""
    path = _write(tmp_path, BAD[2][0])
    code = main(
        ["study", str(path), "--cache", str(tmp_path / "cache"), "--out", str(tmp_path / "out")]
    )
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and f"{path}:5:" in err[0]
    assert not (tmp_path / "cache").exists() and not (tmp_path / "out").exists()


def test_cli_study_saves_rows_and_resumes_from_cache(tmp_path, capsys):
    """`beamcheck study FILE --json` saves DIR/<name>.json with every row; a second run
    takes every point from the cache."""
    path = _write(
        tmp_path,
        'name = "cli"\nquantities = ["omega1"]\nmodels = ["modal"]\n'
        "[resolution]\nN = [2, 3]\n[cases]\ngravity = [true, false]\n",
    )
    argv = [
        "study",
        str(path),
        "--cache",
        str(tmp_path / "cache"),
        "--out",
        str(tmp_path / "out"),
        "--json",
        "--no-progress",
    ]
    assert main(argv) == 0
    out = json.loads(capsys.readouterr().out)
    saved = json.loads((tmp_path / "out" / "cli.json").read_text())
    assert out["n_computed"] == 4 and len(saved["rows"]) == 4
    assert saved["provenance"]["git_commit"]
    assert main(argv) == 0
    again = json.loads(capsys.readouterr().out)
    assert again["n_cached"] == 4 and again["n_computed"] == 0
    assert [r["value"] for r in again["rows"]] == [r["value"] for r in out["rows"]]


def test_example_study_file_validates():
    """examples/study_small.toml: 2 levels x 2 gravity x 3 N x 4 quantities = 48 rows."""
    study = Study.from_toml(Path(__file__).parent.parent / "examples" / "study_small.toml")
    assert len(study.points()) == 48 and len(study.cases) == 4


def test_study_continuation_controls_reach_the_branch(tmp_path):
    """[parameters] ds, ds_max, max_steps, Omega_min, Omega_max are the frc command's
    continuation controls: a tongue window that misses the tongue, or too few steps for
    the branch to close, makes the point fail with the driver's reason; the defaults
    compute it (modal N = 2, harmonic balance H = 6)."""
    base = {
        "quantities": ["fold_Omega"],
        "models": ["modal"],
        "resolution": {"N": [2], "n_harmonics": [6]},
    }
    for parameters, reason in (
        ({"max_steps": 3}, "continuation failed"),
        ({"Omega_min": 1.0, "Omega_max": 2.0}, "tongue"),
    ):
        study = Study.from_dict(
            {**base, "parameters": {"method": "hb", **parameters}}, cases=(Case.paper(level=0.2),)
        )
        (row,) = run_study(study, cache=tmp_path, progress=False).rows
        assert row["value"] is None and reason in row["error"], row["error"]
    study = Study.from_dict(
        {**base, "parameters": {"method": "hb", "ds_max": 0.3}}, cases=(Case.paper(level=0.2),)
    )
    (row,) = run_study(study, cache=tmp_path, progress=False).rows
    assert 3.7 < row["value"] < 4.0
