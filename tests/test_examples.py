"""Every script of the examples gallery runs at small settings (so that none rots) and
returns what its docstring promises."""

import importlib.util
import re
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def _load(name: str):
    spec = importlib.util.spec_from_file_location(f"example_{name}", EXAMPLES / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_examples_have_a_docstring_and_a_main_and_do_not_import_tests():
    for path in EXAMPLES.glob("*.py"):
        text = path.read_text()
        assert text.startswith('"""'), path.name
        assert "def main(" in text, path.name
        assert "from tests" not in text and "import tests" not in text, path.name


def test_modes_and_threshold(capsys):
    out = _load("modes_and_threshold").main(N=4, elements=4, n_steps=32)
    assert out["modal N=4"][0] == pytest.approx(out["exact_gravity"][0], rel=1e-3)
    assert out["threshold"]["level_g_rms"] == pytest.approx(0.1233, rel=5e-3)
    assert "threshold" in capsys.readouterr().out


def test_modal_frc(tmp_path):
    frc = _load("modal_frc").main(level=0.20, N=6, plot=str(tmp_path / "frc.png"))
    assert frc.success, frc.message
    assert (tmp_path / "frc.png").stat().st_size > 0


@pytest.mark.slow
def test_fe_vs_modal(tmp_path):
    """Slow even at 2 elements and H = 6 (about 30 s: the FE harmonic-balance branch)."""
    out = _load("fe_vs_modal").main(
        level=0.20, elements=2, harmonics=6, N=2, plot=str(tmp_path / "cmp.png")
    )
    assert out["modal"].success and out["fe"].branch is not None
    assert (tmp_path / "cmp.png").stat().st_size > 0


def test_convergence_study(tmp_path):
    summary = _load("convergence_study").main(
        Ns=(2, 3, 4), quantities=("omega1",), cache=str(tmp_path), max_workers=1
    )
    assert [row["N"] for row in summary["rows"]] == [2, 3, 4]
    assert summary["observed_order"]["omega1"] > 1.5


def test_dask_study(tmp_path):
    pytest.importorskip("distributed")
    result = _load("dask_study").main(Ns="2:3", levels=(0.20,), n_workers=1, cache=str(tmp_path))
    assert result.success and result.n_points == 8  # (omega1, threshold) x N x gravity


def test_fe_animation(tmp_path):
    path = _load("fe_animation").main(
        elements=2, periods=4, steps_per_period=20, out=str(tmp_path), render=False
    )
    assert path.suffix == ".pvd" and len(list(tmp_path.glob("*.vtu"))) == 41


def test_fem_benchmarks(capsys):
    """The roll-up under M = 2 pi closes the circle to round-off with both elements (the
    elements represent constant curvature exactly), and Gamma_cr is printed for both."""
    _load("fem_benchmarks").main(elements=4, meshes=(2, 4))
    out = capsys.readouterr().out
    gaps = [float(g) for g in re.findall(r"\|tip - clamp\| = (\S+),", out)]
    assert len(gaps) == 2 and max(gaps) < 1e-12
    assert out.count("Gamma_cr") == 2
