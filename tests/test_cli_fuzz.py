"""Malformed, out-of-range, non-finite and contradictory input to every subcommand, and
study files with wrong types and binary junk: each is refused before anything is
computed, with one line on stderr that names the command and the parameter, and exit
status 2 (never a traceback)."""

import pytest

from verification.cli import main

CASE_COMMANDS = ("case", "modes", "threshold", "frc", "curve", "converge", "crosscheck")
BAD_CASE = (
    ["--level", "-1"],
    ["--level", "nan"],
    ["--level", "inf"],
    ["--level", "abc"],
    ["--a-x", "-0.1"],
    ["--a-x", "nan"],
    ["--Gamma", "-1"],
    ["--gamma", "nan"],
    ["--c-d", "-1"],
    ["--eta-d", "inf"],
    ["--J-d", "-1"],
    ["--level", "0.2", "--a-x", "0.1"],
    ["--a-z", "-0.1"],
    ["--a-z", "nan"],
    ["--excitation", "sideways", "--level", "0.1"],
    ["--excitation", "120", "--level", "0.1"],
    ["--gravity-angle", "200"],
    ["--gravity-angle", "nan"],
    ["--level", "0.1", "--a-z", "0.01"],
    ["--excitation", "transverse", "--a-x", "0.1"],
)
#: what each command needs besides the bad option to reach its validation
NEEDS = {
    "curve": ["--kind", "fold", "--level-range", "0.15:0.25"],
    "converge": ["--N", "4:6", "--quantity", "omega1"],
}
BAD_MODEL = (
    ["--model", "xyz"],
    ["--N", "0"],
    ["--N", "21"],
    ["--N", "2.5"],
    ["--elements", "0", "--model", "fem"],
    ["--elements", "-3", "--model", "fem"],
    ["--element", "foo", "--model", "fem"],
    ["--order", "0", "--model", "fem"],
    ["--order", "11", "--model", "fem"],
    ["--grading", "0", "--model", "fem"],
    ["--grading", "nan", "--model", "fem"],
    ["--n-quad", "2"],
)
BAD_COMMAND = {
    "frc": (
        ["--method", "foo"],
        ["--method", "shooting", "--model", "fem"],
        ["--harmonics", "0", "--method", "hb"],
        ["--harmonics", "61", "--method", "hb"],
        ["--parameter", "foo"],
        ["--parameter", "level"],
        ["--Omega", "3.7"],
        ["--parameter", "level", "--Omega", "3.7", "--range", "0.3:0.1"],
        ["--parameter", "level", "--Omega", "nan", "--range", "0.1:0.3"],
        ["--parameter", "level", "--Omega", "3.7", "--range", "-1:0.3"],
        ["--Omega-min", "4", "--Omega-max", "3"],
        ["--Omega-min", "-1"],
        ["--ds", "0"],
        ["--ds", "-1"],
        ["--ds-max", "nan"],
        ["--max-steps", "0"],
        ["--steps-per-period", "2"],
        ["--harmonics", "ten"],
        [
            "--parameter",
            "level",
            "--Omega",
            "1.8",
            "--range",
            "0.01:0.1",
            "--excitation",
            "transverse",
            "--level",
            "0.05",
        ],
        ["--period-multiple", "1"],
        ["--period-multiple", "0", "--excitation", "transverse", "--level", "0.05"],
    ),
    "curve": (
        ["--kind", "foo", "--level-range", "0.1:0.2"],
        ["--kind", "tongue"],
        ["--kind", "tongue", "--level-range", "0.3:0.1"],
        ["--kind", "tongue", "--level-range", "abc"],
        ["--kind", "tongue", "--level-range", "-1:0.2"],
        ["--kind", "fold", "--level-range", "0.15:0.25", "--Omega-range", "0:3"],
        ["--kind", "fold", "--level-range", "0.15:0.25", "--harmonics", "0", "--method", "hb"],
        ["--kind", "fold", "--level-range", "0.15:inf"],
    ),
    "threshold": (
        ["--model", "fem"],
        ["--steps", "8"],
        ["--excitation", "transverse", "--level", "0.06"],
        ["--gravity-angle", "90"],
    ),
    "converge": (
        ["--N", "6", "--quantity", "omega1"],
        ["--N", "4:6", "--quantity", "foo"],
        ["--N", "4:6", "--elements", "2:4", "--quantity", "omega1"],
        ["--N", "4:6", "--quantity", "omega1", "--exact", "foo"],
        ["--N", "6:4", "--quantity", "omega1"],
        ["--N", "a,b", "--quantity", "omega1"],
    ),
    "crosscheck": (
        ["--modal-N", "6"],
        ["--modal-N", "a,b"],
        ["--fem-elements", "4.5"],
        ["--fem-order", "0"],
        ["--fem-harmonics", "0"],
        ["--fem-harmonics-check", "20"],
        ["--fem-stiffness-check", "1.5"],
        ["--workers", "0"],
        ["--modal-harmonics-check", "5"],
        ["--fem-elements", "0,2"],
        ["--budget", "-1"],
        ["--budget", "nan"],
        ["--budget", "x"],
        ["--levels", "0.3:0.1:x"],
        ["--levels", "0.3:0.1:3"],
        ["--levels", "0.1:0.3:1"],
        ["--levels", "0.1,x"],
        ["--levels", "0.1,0.1"],
        ["--levels", "-0.1,0.2"],
        ["--levels", ""],
        ["--levels", "0.1:0.3:3", "--level", "0.2"],
        ["--levels", "0.1:0.3:3", "--modal-N", "6"],
    ),
    "report": (["--quick", "--full"],),
    "backbone": (
        ["--mode", "0"],
        ["--mode", "5", "--N", "4"],
        ["--amplitude-range", "0.5:0.1"],
        ["--amplitude-range", "abc"],
        ["--amplitude-range", "0:inf"],
        ["--method", "foo"],
        ["--method", "shooting", "--model", "fem"],
        ["--harmonics", "0"],
        ["--amplitude", "foo"],
        ["--amplitude-step", "0"],
        ["--amplitude-step", "nan"],
        ["--targets", "a"],
        ["--targets", "5"],
        ["--N", "0"],
        ["--level", "-1"],
        ["--crosscheck", "--modal-N", "6"],
        ["--crosscheck", "--modal-N", "a,b"],
        ["--crosscheck", "--fem-order", "0"],
        ["--crosscheck", "--fem-harmonics", "0"],
        ["--crosscheck", "--workers", "0"],
        ["--crosscheck", "--fem-elements", "4.5"],
        ["--crosscheck", "--cache", "none"],
        ["--crosscheck", "--fem-stiffness-check", "1.5"],
        ["--crosscheck", "--modal-harmonics-check", "5"],
    ),
    "simulate": (
        ["--periods", "1"],
        ["--steps-per-period", "1"],
        ["--integrator", "foo"],
        ["--Omega", "0"],
        ["--Omega", "-1"],
        ["--Omega", "nan"],
        ["--model", "fem", "--elements", "0"],
        ["--rtol", "0"],
        ["--rtol", "2"],
        ["--rtol", "nan"],
        ["--rtol", "x"],
        ["--check-periods", "1"],
        ["--check-periods", "x"],
        ["--rtol", "1e-3", "--integrator", "dop853"],
    ),
    "study": (["does/not/exist.toml"],),
}


#: further invocations (each refused the same way)
MORE = [
    ["modes", "--N", "0"],
    ["modes", "--N", "21"],
    ["modes", "--N", "x"],
    ["simulate", "--level", "-0.1"],
    ["simulate", "--model", "beam"],
    ["case", "--c-d", "-1"],
    ["case", "--eta-d", "-0.1"],
    ["simulate", "--periods", "1"],
    ["simulate", "--Omega", "nan"],
    ["modes", "--model", "fem", "--element", "bogus"],
    ["modes", "--model", "fem", "--elements", "0"],
    ["simulate", "--steps-per-period", "0"],
    ["frc", "--model", "fem", "--harmonics", "0"],
    ["frc", "--model", "fem", "--method", "shooting"],
    ["frc", "--method", "collocation"],
    ["threshold", "--N", "0"],
    ["curve", "--kind", "hopf", "--level-range", "0.13:0.3"],
    ["curve", "--kind", "tongue", "--level-range", "0.3:0.13"],
    ["curve", "--kind", "tongue", "--level-range", ""],
    ["curve", "--kind", "tongue", "--level-range", "0.2"],
    ["curve", "--kind", "tongue", "--level-range", "-0.1:0.2"],
    ["curve", "--kind", "fold", "--level-range", "0.13:0.3", "--Omega-range", "4:3"],
    ["curve", "--kind", "fold", "--level-range", "0.13:0.3", "--method", "collocation"],
    ["curve", "--kind", "fold", "--level-range", "0.13:0.3", "--ds", "-1"],
    ["curve", "--kind", "fold", "--level-range", "0.13:0.3", "--max-steps", "0"],
    ["curve", "--kind", "fold", "--level-range", "0.13:0.3", "--steps-per-period", "2"],
    [
        "curve",
        "--kind",
        "tongue",
        "--level-range",
        "0.13:0.3",
        "--model",
        "fem",
        "--method",
        "shooting",
    ],
    ["frc", "--parameter", "zeta", "--Omega", "3.75", "--range", "0.12:0.3"],
    ["frc", "--parameter", "level", "--range", "0.12:0.3"],
    ["frc", "--parameter", "level", "--Omega", "3.75"],
    ["frc", "--parameter", "level", "--Omega", "3.75", "--range", "0.3:0.12"],
    ["frc", "--parameter", "level", "--Omega", "3.75", "--range", ":"],
    ["frc", "--parameter", "level", "--Omega", "-1", "--range", "0.12:0.3"],
    ["frc", "--parameter", "c_d", "--Omega", "3.75", "--range", "-0.1:0.3"],
    ["frc", "--Omega", "3.75"],
    ["frc", "--range", "0.1:0.2"],
    ["frc", "--Omega-min", "3.7", "--Omega-max", "3.6"],
    ["frc", "--ds", "0"],
    ["frc", "--ds-max", "-1"],
    ["frc", "--max-steps", "0"],
    ["frc", "--steps-per-period", "3"],
]


def _cases():
    for command in CASE_COMMANDS:
        for bad in BAD_CASE:
            yield [command, *NEEDS.get(command, []), *bad]
    for command in ("modes", "frc", "simulate"):
        for bad in BAD_MODEL:
            yield [command, *bad]
    for command, invocations in BAD_COMMAND.items():
        for bad in invocations:
            yield [command, *bad]
    yield from MORE


INVOCATIONS = list({tuple(argv): argv for argv in _cases()}.values())

STUDY_FILES = {
    "binary junk": b"\xf5\x00\x13\x8a\xff junk \x00\x01",
    "not toml": b"quantities = [omega1",
    "quantities a number": b'quantities = 3\nmodels = ["modal"]\n[resolution]\nN = [2, 3]\n',
    "unknown model": b'quantities = ["omega1"]\nmodels = ["x"]\n[resolution]\nN = [2]\n',
    "N text": b'quantities = ["omega1"]\nmodels = ["modal"]\n[resolution]\nN = "a"\n',
    "N zero": b'quantities = ["omega1"]\nmodels = ["modal"]\n[resolution]\nN = [0, 2]\n',
    "N float": b'quantities = ["omega1"]\nmodels = ["modal"]\n[resolution]\nN = [2.5]\n',
    "levels text": b'quantities = ["omega1"]\nmodels = ["modal"]\n[resolution]\nN = [2]\n'
    b'[cases]\nlevels = ["x"]\n',
    "gravity number": b'quantities = ["omega1"]\nmodels = ["modal"]\n[resolution]\nN = [2]\n'
    b"[cases]\ngravity = [2]\n",
    "unknown key": b'quantities = ["omega1"]\nmodels = ["modal"]\ncolour = "red"\n'
    b"[resolution]\nN = [2]\n",
    "workers zero": b'quantities = ["omega1"]\nmodels = ["modal"]\n[resolution]\nN = [2]\n'
    b"[run]\nmax_workers = 0\n",
    "bad scheduler": b'quantities = ["omega1"]\nmodels = ["modal"]\n[resolution]\nN = [2]\n'
    b'[dask]\nscheduler = "nowhere"\n',
    "unknown parameter": b'quantities = ["omega1"]\nmodels = ["modal"]\n[resolution]\n'
    b"N = [2]\n[parameters]\nspeed = 3\n",
    "missing N": b'quantities = ["omega1"]\nmodels = ["modal"]\n',
    "Gamma text": b'quantities = ["omega1"]\nmodels = ["modal"]\n[resolution]\nN = [2]\n'
    b'[cases]\nGamma = "heavy"\n',
    "resolution a list": b'quantities = ["omega1"]\nmodels = ["modal"]\nresolution = [1]\n',
}


def _assert_one_line_exit_2(argv, capsys):
    status = main(argv)
    err = capsys.readouterr().err
    lines = [line for line in err.splitlines() if line.strip()]
    assert status == 2, (argv, err)
    assert len(lines) == 1 and lines[0].startswith("beamcheck"), (argv, err)
    assert "Traceback" not in err


def test_there_are_at_least_a_hundred_malformed_invocations():
    assert len(INVOCATIONS) + len(STUDY_FILES) >= 100


@pytest.mark.parametrize("argv", INVOCATIONS, ids=" ".join)
def test_malformed_invocation_is_one_line_and_exit_2(argv, capsys):
    _assert_one_line_exit_2(argv, capsys)


@pytest.mark.parametrize("name", STUDY_FILES)
def test_malformed_study_file_is_one_line_naming_the_file_and_exit_2(name, tmp_path, capsys):
    path = tmp_path / "study.toml"
    path.write_bytes(STUDY_FILES[name])
    status = main(["study", str(path)])
    err = capsys.readouterr().err
    lines = [line for line in err.splitlines() if line.strip()]
    assert status == 2 and len(lines) == 1 and "Traceback" not in err, err
    assert str(path) in lines[0]
