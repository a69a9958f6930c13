"""The CLI in-process: JSON shapes and one-line errors with exit code 2."""

import json
import subprocess
import sys

import pytest

from tests.reference.interpreter import fresh_interpreter
from verification.cli import SUBCOMMANDS, main


def _json(capsys, argv):
    assert main(argv) == 0
    return json.loads(capsys.readouterr().out)


def test_cli_modes_modal_json(capsys):
    out = _json(capsys, ["modes", "--model", "modal", "--N", "6", "--json"])
    assert out["omega"][0] == pytest.approx(1.8235, abs=1e-4)
    assert out["provenance"]["git_commit"]
    no_g = _json(capsys, ["modes", "--model", "modal", "--N", "6", "--no-gravity", "--json"])
    assert no_g["omega"][0] > out["omega"][0]


def test_cli_case_json_records_inputs(capsys):
    out = _json(capsys, ["case", "--level", "0.2", "--json"])
    assert out["case"]["a_x"] == pytest.approx(0.0843, abs=5e-5)


def test_cli_simulate_json_and_vtu_export(capsys, tmp_path):
    """simulate writes the documented keys and a VTU series that reads back with one frame
    per stored sample of the last response period (two forcing periods)."""
    from fem.io import read_centreline_series

    out = _json(
        capsys,
        [
            "simulate",
            "--periods",
            "2",
            "--steps-per-period",
            "20",
            "--json",
            "--vtu",
            str(tmp_path / "run"),
        ],
    )
    for key in ("w_tip_max", "u_tip_max", "psi_tip_max", "provenance", "case", "options"):
        assert key in out
    assert out["u_tip_max"] >= 0
    series = read_centreline_series(out["vtu"])
    tau = series[-1] if isinstance(series, tuple) else series["tau"]
    assert len(tau) == 41


@pytest.mark.slow
def test_cli_curve_tongue_minimum_is_the_linear_floquet_threshold(capsys):
    """The modal (N = 2) tongue by PD-curve continuation has one special point, its
    minimum, equal to `beamcheck threshold` (Magnus, minimize_scalar to 1e-8 in Omega)
    within 1e-8 in a_x and 1e-6 in Omega; the points are on the straight solution."""
    out = _json(
        capsys, ["curve", "--kind", "tongue", "--N", "2", "--level-range", "0.12:0.2", "--json"]
    )
    thr = _json(capsys, ["threshold", "--N", "2", "--json"])
    (minimum,) = out["special_points"]
    assert minimum["kind"] == "minimum"
    assert abs(minimum["a_x"] - thr["a_x"]) < 1e-8 and abs(minimum["Omega"] - thr["Omega"]) < 1e-6
    assert minimum["level_g_rms"] == pytest.approx(thr["level_g_rms"], abs=1e-8)
    assert {"Omega", "a_x", "level_g_rms", "w_tip", "psi_tip", "u_tip"} <= set(out["points"][0])
    assert max(p["w_tip"] for p in out["points"]) < 1e-12


def test_cli_help_lists_every_subcommand_without_importing_them():
    """``beamcheck --help`` lists every subcommand with the first line of its module
    docstrings and imports none of their modules, nor scipy or numba (in a fresh
    interpreter, so that the other tests' imports do not count)."""
    code = (
        "import sys\nfrom verification.cli import main\ntry:\n    main(['--help'])\n"
        "except SystemExit as exit:\n    assert exit.code == 0\n"
        "print(sorted(m for m in sys.modules if m.startswith('verification.cli.')),"
        " 'scipy' in sys.modules, 'numba' in sys.modules)"
    )
    out = fresh_interpreter(code)
    assert out.splitlines()[-1] == "[] False False"
    for name in SUBCOMMANDS:
        assert f"    {name} " in out
    assert "Show a case: the dimensionless groups of Eq. (9)" in out


def test_cli_reads_the_other_summaries_only_to_list_them(monkeypatch, capsys):
    """A command reads no other subcommand's source for its summary line (only the
    top-level help prints them); a help option before the command still lists them all."""
    import verification.cli as cli

    read = []
    monkeypatch.setattr(cli, "_summary", lambda name: read.append(name) or f"<{name}>")
    assert cli.main(["case", "--json"]) == 0
    assert read == []
    capsys.readouterr()
    assert cli.main(["-v", "--help", "case"]) == 0
    assert sorted(read) == sorted(set(SUBCOMMANDS) - {"case"})
    out = capsys.readouterr().out
    assert all(f"<{name}>" in out for name in read)


def test_cli_freezes_the_collector_only_as_the_process_command():
    """Run as the process's command (no argv), main freezes the objects it leaves for the
    exit out of the garbage collector, and collects again after the imports; called with
    argv (by a test or a script) it leaves the caller's collector as it was. A bad option
    (exit 2) turns the collector back on as well."""
    code = (
        "import gc, sys\nfrom verification.cli import main\n"
        "assert main(['case', '--json']) == 0\nkept = gc.get_freeze_count()\n"
        "sys.argv = ['beamcheck', 'case', '--json']\nassert main() == 0\n"
        "enabled = gc.isenabled()\n"
        "sys.argv = ['beamcheck', 'case', '--no-such-option']\nassert main() == 2\n"
        "print(kept, gc.get_freeze_count(), enabled, gc.isenabled())"
    )
    out = fresh_interpreter(code)
    kept, frozen, enabled, after_error = out.splitlines()[-1].split()
    assert int(kept) == 0
    assert int(frozen) > 10000  # the modules of numpy and the project at least
    assert enabled == after_error == "True"


def test_console_script_ends_the_process_with_its_output_and_exit_handlers():
    """``command`` (the console script) leaves without the interpreter's teardown, but
    with the exit handlers run and stdout complete: the JSON of a command parses and an
    atexit handler registered before it has printed; a bad option still exits 2 with one
    line on stderr."""
    code = (
        "import atexit, sys\n"
        "atexit.register(lambda: print('handler ran', file=sys.stderr))\n"
        "from verification.cli import command\n"
        "sys.argv = ['beamcheck'] + sys.argv[1:]\n"
        "command()\n"
        "print('never reached')\n"
    )
    run = [sys.executable, "-c", code]
    ok = subprocess.run([*run, "case", "--json"], capture_output=True, text=True)
    assert ok.returncode == 0 and "never reached" not in ok.stdout
    assert json.loads(ok.stdout)["case"]["Gamma"] > 0
    assert ok.stderr.strip().splitlines()[-1] == "handler ran"
    bad = subprocess.run([*run, "case", "--no-such-option"], capture_output=True, text=True)
    assert bad.returncode == 2 and bad.stdout == ""
    assert bad.stderr.splitlines()[0].startswith("beamcheck: error: unrecognized arguments")
