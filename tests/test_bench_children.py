"""The whole-process figures of the benchmarks (benchmarks/children.py): a command's peak
memory is its own, not that of the benchmark that started it."""

import importlib.util
import subprocess
import sys
from pathlib import Path

import numpy as np

_PATH = Path(__file__).parents[1] / "benchmarks" / "children.py"


def _children():
    spec = importlib.util.spec_from_file_location("bench_children", _PATH)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # its dataclass looks its module up there
    spec.loader.exec_module(module)
    return module


def test_a_command_reports_its_own_peak_memory_and_exit_status():
    """From a parent holding 400 MB more, a bare interpreter reads well under 100 MB, one
    that fills 160 MB reads at least that, and the exit status passes through."""
    children = _children()
    held = np.ones(50_000_000)  # 400 MB resident in this process
    held += 1.0
    bare = children.start([sys.executable, "-c", "pass"]).wait()
    filled = children.start(
        [sys.executable, "-c", "import numpy; a = numpy.ones(20_000_000); a += 1"]
    ).wait()
    failed = children.start(
        [sys.executable, "-c", "raise SystemExit(3)"], stderr=subprocess.DEVNULL
    ).wait()
    assert held[0] == 2.0
    assert bare["exit"] == 0 and bare["max_rss_mb"] < 100.0
    assert filled["exit"] == 0 and filled["max_rss_mb"] > 160.0
    assert failed["exit"] == 3
    assert 0.0 < bare["cpu"] and 0.0 < bare["wall"] < 60.0
