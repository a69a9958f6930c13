"""Every subcommand's ``--json`` output is strict JSON: it parses with a parser that refuses
NaN and Infinity (a missing value is null), at small settings."""

import json

import pytest

from verification.cli import main


def _strict(text: str):
    def refuse(token):
        raise ValueError(f"non-finite number {token} in the JSON output")

    return json.loads(text, parse_constant=refuse)


def _study_file(tmp_path):
    path = tmp_path / "small.toml"
    path.write_text(
        'name = "small"\nquantities = ["omega1"]\nmodels = ["modal"]\n[resolution]\nN = "2:3"\n'
    )
    return str(path)


COMMANDS = {
    "case": ["case", "--level", "0.2"],
    "modes modal": ["modes", "--N", "4"],
    "modes fem": ["modes", "--model", "fem", "--elements", "2", "--order", "2"],
    "threshold": ["threshold", "--N", "2"],
    "simulate": ["simulate", "--N", "2", "--periods", "2", "--steps-per-period", "20"],
    "frc modal": ["frc", "--N", "2", "--level", "0.2"],
    "frc fem": [
        "frc",
        "--model",
        "fem",
        "--elements",
        "1",
        "--order",
        "3",
        "--harmonics",
        "8",
        "--level",
        "0.2",
    ],
    "frc parameter": [
        "frc",
        "--N",
        "2",
        "--parameter",
        "level",
        "--Omega",
        "3.75",
        "--range",
        "0.15:0.25",
        "--method",
        "hb",
        "--harmonics",
        "8",
    ],
    "curve": [
        "curve",
        "--kind",
        "tongue",
        "--N",
        "2",
        "--level-range",
        "0.15:0.2",
        "--method",
        "hb",
        "--harmonics",
        "6",
    ],
    "converge": [
        "converge",
        "--model",
        "modal",
        "--N",
        "2:4",
        "--quantity",
        "omega1",
        "--no-progress",
    ],
    "backbone": [
        "backbone",
        "--N",
        "2",
        "--amplitude-range",
        "0:0.3",
        "--targets",
        "0.2",
        "--cache",
        "none",
    ],
}


@pytest.mark.parametrize("name", COMMANDS)
def test_json_output_is_strict(name, capsys, tmp_path):
    argv = COMMANDS[name] + ["--json"]
    if name == "converge":
        argv += ["--cache", str(tmp_path)]
    assert main(argv) in (0, 1)  # an unclosed coarse FE branch exits 1
    out = _strict(capsys.readouterr().out)
    assert isinstance(out, dict) and out


def test_study_and_report_json_are_strict(capsys, tmp_path):
    """study, and the report's summary."""
    assert (
        main(
            [
                "study",
                _study_file(tmp_path),
                "--cache",
                str(tmp_path / "c"),
                "--out",
                str(tmp_path / "s"),
                "--no-progress",
                "--json",
            ]
        )
        == 0
    )
    assert _strict(capsys.readouterr().out)["n_points"] == 2
    assert (
        main(
            [
                "report",
                "--no-compute",
                "--quick",
                "--results",
                str(tmp_path / "r"),
                "--out",
                str(tmp_path / "out"),
                "--json",
            ]
        )
        == 1
    )  # nothing computed
    assert _strict(capsys.readouterr().out)["problems"]


@pytest.mark.slow
def test_crosscheck_json_is_strict(capsys, tmp_path):
    """A modal-only cross-check at tiny settings: no row can agree without an FE side."""
    status = main(
        [
            "crosscheck",
            "--modal-N",
            "2,3,4",
            "--modal-harmonics",
            "6",
            "--modal-harmonics-check",
            "8",
            "--fem-elements",
            "none",
            "--cache",
            str(tmp_path / "x"),
            "--no-progress",
            "--json",
        ]
    )
    assert status == 1  # without an FE side no row can agree
    out = _strict(capsys.readouterr().out)
    assert not out["passed"] and len(out["rows"]) == 12
