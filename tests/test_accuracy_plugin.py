"""The accuracy plugin (tests/accuracy.py): a check records its row and asserts; the run
ends with the table; --accuracy-json writes the rows; a row over tolerance fails."""

import json
import re

pytest_plugins = ["pytester"]

INNER = """
import pytest

@pytest.mark.accuracy
def test_good(accuracy):
    accuracy.check("pi, 355/113", 355 / 113, 3.141592653589793, 1e-6)

@pytest.mark.accuracy
def test_bad(accuracy):
    accuracy.check("e, 2.7", 2.7, 2.718281828459045, 1e-3, relative=False)
"""


def test_accuracy_table_json_and_failure(pytester):
    pytester.makeconftest(
        "pytest_plugins = ['tests.accuracy']\n"
        "def pytest_configure(config):\n"
        "    config.addinivalue_line('markers', 'accuracy: benchmark')\n"
    )
    pytester.makepyfile(INNER)
    out = pytester.path / "acc.json"
    result = pytester.runpytest_inprocess("-p", "no:cacheprovider", "--accuracy-json", str(out))
    result.assert_outcomes(passed=1, failed=1)
    text = result.stdout.str()
    assert re.search(r"=+ accuracy =+", text)
    assert re.search(r"pi, 355/113 .* 8\.49e-08 +1\.0e-06 rel +ok", text)
    assert re.search(r"e, 2\.7 .* 1\.83e-02 +1\.0e-03 abs +FAIL", text)
    rows = {r["name"]: r for r in json.loads(out.read_text())["rows"]}
    assert rows["pi, 355/113"]["passed"] and not rows["e, 2.7"]["passed"]
    assert abs(rows["e, 2.7"]["error"] - (2.718281828459045 - 2.7)) < 1e-15
