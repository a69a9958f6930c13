"""The documentation: the package docstrings' examples run (doctests), the generated
pages follow the code and the saved results they are made from, the JSON layouts of
docs/reference/json.md hold, and the site's own tools (link checker, history lister,
docstring transforms) find what they are meant to find."""

import doctest
import importlib
import json
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "docs" / "_ext"))
sys.path.insert(0, str(ROOT / "docs" / "tools"))
from beamcheck_docs import (  # noqa: E402
    api_reference,
    cli_reference,
    docstrings,
    figures,
    gallery,
    jsonkeys,
    results,
    study_reference,
)

PACKAGES = ("physics", "solvers", "fem", "modal_model", "analysis", "verification")
SNAPSHOT = results.load_snapshot(ROOT / "docs" / "_data" / "report.json")


def _modules_with_examples() -> list[str]:
    names = []
    for package in PACKAGES:
        for path in sorted((ROOT / package).rglob("*.py")):
            if ">>>" in path.read_text(encoding="utf-8"):
                parts = path.relative_to(ROOT).with_suffix("").parts
                names.append(".".join(parts[:-1] if parts[-1] == "__init__" else parts))
    return names


@pytest.mark.parametrize("module", _modules_with_examples())
def test_docstring_examples_run(module, capsys):
    """Every ``>>>`` example of the package docstrings gives the output it shows."""
    finder = doctest.DocTestFinder()
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    for test in finder.find(importlib.import_module(module)):
        runner.run(test)
    outcome = runner.summarize(verbose=False)
    assert outcome.attempted > 0
    assert outcome.failed == 0, capsys.readouterr().out


# --- generated pages ---------------------------------------------------------------------


def test_cli_reference_lists_every_subcommand_and_option():
    text = cli_reference.markdown()
    for name, parser in cli_reference.subcommand_parsers():
        assert f"## `beamcheck {name}`" in text
        for action in parser._actions:
            for option in action.option_strings:
                if option not in ("-h", "--help"):
                    assert f"`{option}`" in text, (name, option)
    assert "`--version`" in text


def test_cli_reference_keeps_the_examples_as_console_blocks():
    text = cli_reference.description("First line.\n\n    beamcheck a --x 1\n    beamcheck b\n")
    assert "```console\nbeamcheck a --x 1\nbeamcheck b\n```" in text


def test_api_reference_lists_every_public_entry_point():
    text = api_reference.rst()
    for package in api_reference.PACKAGES:
        module = importlib.import_module(package)
        for name in getattr(module, "__all__", ()):
            if not name.isupper():
                assert f"   {name}\n" in text, (package, name)
    assert "   continuation\n" in text  # solvers: its public modules


def test_study_reference_lists_every_key_and_quantity():
    from verification.quantities import QUANTITIES
    from verification.study import declaration

    text = study_reference.markdown()
    for key in declaration.TOP_KEYS + declaration.RESOLUTION_KEYS + declaration.CASE_LISTS:
        assert f"`{key}`" in text
    assert all(f"`{name}`" in text for name in QUANTITIES)


def test_crosscheck_page_shows_every_saved_row_with_its_verdict():
    data = SNAPSHOT["sections"]["crosscheck_0.20"]
    text = results.crosscheck_page(SNAPSHOT)
    for row in data["rows"]:
        line = next(l for l in text.splitlines() if l.startswith(f"| `{row['quantity']}` |"))
        assert f"**{row['verdict']}**" in line
        assert results.number(row["modal"]["value"]) in line
    assert SNAPSHOT["git_commit"][:12] in text


def test_results_pages_render_every_saved_study():
    convergence = results.convergence_page(SNAPSHOT)
    for name, study in SNAPSHOT["sections"]["convergence"].items():
        assert results.STUDY_TITLES.get(name, name) in convergence
        for _q, order in study["observed_order"].items():
            assert results.number(order, 3) in convergence
    accuracy = results.fe_accuracy_page(SNAPSHOT)
    for study in SNAPSHOT["sections"]["fe_order"]["studies"]:
        assert f"`{study['benchmark']}`" in accuracy


def test_results_pages_without_a_snapshot_say_so():
    empty = {"git_commit": None, "sections": {}}
    assert "No cross-check is saved" in results.crosscheck_page(empty)
    assert "|" not in results.fe_accuracy_page(empty).split("\n", 3)[-1]


def test_performance_page_renders_a_benchmark_record(tmp_path):
    """A benchmark's JSON: its command, machine and commit above a table of its figures,
    and its PNG when it has one; without any file the page says how to make them."""
    (tmp_path / "docs").mkdir()
    assert "make bench" in results.performance_page(tmp_path, tmp_path / "docs")
    folder = tmp_path / "benchmarks" / "results"
    folder.mkdir(parents=True)
    record = {
        "benchmark": "modal kernels",
        "command": "python benchmarks/bench_modal.py",
        "machine": {"cpu": "x86_64", "cores": 2},
        "git_commit": "abc123",
        "figures": {"jacobian_us": 154.2, "ratio": [0.5, 0.25]},
        "figure": "modal.png",
    }
    (folder / "bench_modal.json").write_text(json.dumps(record))
    (folder / "modal.png").write_bytes(b"\x89PNG\r\n\x1a\n")
    text = results.performance_page(tmp_path, tmp_path / "docs")
    for piece in (
        "## modal kernels",
        "`python benchmarks/bench_modal.py`",
        "cores: 2",
        "`abc123`",
        "`figures.jacobian_us`",
        "154.2",
        "0.5, 0.25",
        "](bench/modal.png)",
    ):
        assert piece in text, piece
    assert (tmp_path / "docs" / "_generated" / "bench" / "modal.png").exists()


def test_every_quoted_number_has_a_value():
    """Every ``{{ name }}`` of the prose pages is computed from the snapshot."""
    import re

    values = figures.substitutions(SNAPSHOT)
    for page in (ROOT / "docs").rglob("*.md"):
        for name in re.findall(r"\{\{\s*(\w+)\s*\}\}", page.read_text(encoding="utf-8")):
            assert values.get(name, "-") != "-", (page.name, name)


def test_gallery_runs_every_example_at_its_small_settings():
    """Every example has gallery settings; its gallery copy keeps its code, gains a title,
    and ends by calling main with them instead of the full-size __main__ block."""
    import ast

    assert set(gallery.SMALL) == {p.stem for p in (ROOT / "examples").glob("*.py")}
    for stem, arguments in gallery.SMALL.items():
        source = gallery.gallery_source(ROOT / "examples" / f"{stem}.py", arguments)
        tree = ast.parse(source)
        title = ast.get_docstring(tree).splitlines()
        assert set(title[1]) == {"="} and len(title[1]) == len(title[0])
        assert source.rstrip().endswith(f"main({arguments})")
        assert 'if __name__ == "__main__"' not in source
        assert "def main(" in source


# --- docstring transforms ----------------------------------------------------------------


def test_docstrings_entries_become_descriptions():
    """``name : text`` entries of a field section: the text is the description (the
    project writes no types there); other sections and prose stay as they are."""
    lines = [
        "Text : not an entry.",
        "",
        "Parameters",
        "----------",
        "n_el : elements, 1 to",
        "    4096.",
        "",
        "Returns",
        "-------",
        "dict : the rows.",
        "",
        "Notes",
        "-----",
        "a : b",
    ]
    assert docstrings.field_descriptions(lines) == [
        "Text : not an entry.",
        "",
        "Parameters",
        "----------",
        "n_el",
        "    elements, 1 to",
        "    4096.",
        "",
        "Returns",
        "-------",
        "dict",
        "    the rows.",
        "",
        "Notes",
        "-----",
        "a : b",
    ]


def test_docstrings_keep_formulas_literal_and_escape_bars():
    lines = [
        "Text about |x| and ``a | b``.",
        "",
        "    y = |z| + 1,     # Eq. (1)",
        "        continued",
        "",
        "Parameters",
        "----------",
        "a : float",
        "    |a| at most 1.",
        "",
        "- item",
        "",
        "  more of the item",
    ]
    out = docstrings.escape_bars(docstrings.literal_formulas(lines))
    assert out[0] == r"Text about \|x\| and ``a | b``."
    assert out[2:5] == ["::", "", "    y = |z| + 1,     # Eq. (1)"]
    assert r"    \|a\| at most 1." in out
    assert out[-1] == "  more of the item" and out.count("::") == 1


# --- the site's tools --------------------------------------------------------------------


def test_link_checker_finds_missing_pages_and_fragments(tmp_path):
    from check_links import broken_links

    (tmp_path / "index.html").write_text(
        '<a href="a.html#sec">ok</a><a href="b.html">gone</a><a href="a.html#nope">bad</a>'
        '<a href="https://example.org/x">external</a><img src="_images/i.png">'
    )
    (tmp_path / "a.html").write_text('<h2 id="sec">S</h2><a href="index.html">back</a>')
    found = broken_links(tmp_path)
    assert len(found) == 3
    assert any("b.html (no such file)" in f for f in found)
    assert any("a.html#nope (no element" in f for f in found)
    assert any("_images/i.png (no such file)" in f for f in found)


def test_history_lister_flags_narration_and_not_descriptions(tmp_path):
    from check_history import findings

    text = "\n".join(
        [
            "The FE branch took 20.8 s instead of 33.3 s.",  # before/after timing
            "Measured in the second " + "ses" + "sion of the day.",  # a history word
            "as measured on 2026-" + "12-16 (see README, 'Cost').",  # date
            "the tolerance of the agreement (iss" + "ue 12 acceptance)",
            "groups of Eq. (9) (SPEC sec" + "tion 2)",
            "The corrector converges quadratically (tests/test_newton.py).",
            "a run with that resolution reads them from the cache",
        ]
    )
    kinds = [kind for _, kind, _ in findings(tmp_path / "x.py", text)]
    assert kinds == ["before/after timing", "history word", "date", "issue pointer", "spec section"]


# --- the JSON layouts ----------------------------------------------------------------------


def _json_of(argv, capsys):
    from verification.cli import main

    assert main(argv) == 0
    return json.loads(capsys.readouterr().out)


DOCUMENTED = jsonkeys.documented_keys((ROOT / "docs/reference/json.md").read_text())


def test_json_reference_documents_every_subcommand():
    from verification.cli import SUBCOMMANDS

    assert set(DOCUMENTED) == set(SUBCOMMANDS)


@pytest.mark.parametrize(
    "argv",
    [
        ["simulate", "--periods", "2", "--steps-per-period", "20", "--json"],
        [
            "converge",
            "--model",
            "modal",
            "--N",
            "2:4",
            "--quantity",
            "omega1",
            "--json",
            "--no-progress",
            "--workers",
            "1",
        ],
        [
            "backbone",
            "--N",
            "2",
            "--amplitude-range",
            "0:0.3",
            "--targets",
            "0.2",
            "--cache",
            "none",
            "--json",
        ],
    ],
    ids=lambda argv: argv[0],
)
def test_json_reference_matches_the_output(argv, capsys, tmp_path):
    if argv[0] == "converge":
        argv = argv + ["--cache", str(tmp_path)]
    assert not jsonkeys.missing_keys(_json_of(argv, capsys), DOCUMENTED[argv[0]])


def test_json_reference_of_crosscheck_rows_matches_the_saved_result():
    rows = [k for k in DOCUMENTED["crosscheck"] if k.startswith("rows[]")]
    saved = SNAPSHOT["sections"]["crosscheck_0.20"]
    assert not jsonkeys.missing_keys(saved, rows)


# --- the command line's help and version ---------------------------------------------------


def test_version_names_the_version_and_the_commit(capsys):
    from solvers.provenance import provenance
    from verification.cli import main

    assert main(["--version"]) == 0
    out = capsys.readouterr().out
    info = provenance()
    assert out.startswith(f"beamcheck {info['beamcheck_version']} (git {info['git_commit']}")


def test_subcommand_help_keeps_its_examples_one_per_line(capsys):
    from verification.cli import main

    assert main(["converge", "--help"]) == 0
    out = capsys.readouterr().out
    assert (
        "\n    beamcheck converge --model modal --N 1:10 --quantity omega1,threshold --json\n"
        in out
    )
