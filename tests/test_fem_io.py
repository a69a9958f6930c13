"""Export of deformed centrelines (VTU series + ParaView collection) and off-screen
pictures (PNG snapshots, GIF animation)."""

import numpy as np
import pytest

from fem import FEBeam
from fem.io import (
    export_centreline_series,
    read_centreline_series,
    render_animation,
    render_snapshots,
)
from fem.states import initial_state
from physics.case import Case


def _shapes(n_t=6):
    beam = FEBeam(Case.paper(), 8, "corotational")
    q0, _ = initial_state(beam, 0.5)
    Q = np.outer(q0, np.ones(n_t)) * np.linspace(0.2, 1.0, n_t)
    return beam.centreline(Q, 33)


def test_fem_centreline_series_reads_back_exactly(tmp_path):
    """Every sample written through meshio reads back bit for bit (VTU stores float64),
    with its time, and the collection lists one dataset per sample."""
    x, z = _shapes()
    tau = np.linspace(0.0, 1.7, x.shape[1])
    path = export_centreline_series(x, z, tau, tmp_path / "series")
    assert path.suffix == ".pvd" and len(list(tmp_path.glob("series_*.vtu"))) == x.shape[1]
    x2, z2, tau2 = read_centreline_series(path)
    assert np.array_equal(x2, x) and np.array_equal(z2, z) and np.array_equal(tau2, tau)


def test_fem_export_rejects_mismatched_shapes(tmp_path):
    x, z = _shapes()
    with pytest.raises(ValueError, match="same shape"):
        export_centreline_series(x, z[:, :-1], np.zeros(x.shape[1]), tmp_path / "bad")
    with pytest.raises(ValueError, match="tau"):
        export_centreline_series(x, z, np.zeros(2), tmp_path / "bad")


def test_fem_renders_snapshots_png_and_animation_gif(tmp_path):
    """Off-screen rendering produces a PNG with drawn (non-white) pixels and a GIF with
    one frame per sample."""
    pytest.importorskip("pyvista", reason="the report extra (pyvista) renders the snapshots")
    from PIL import Image

    x, z = _shapes(4)
    png = render_snapshots(x, z, tmp_path / "snap", title="FE, one period", window_size=(300, 300))
    image = np.asarray(Image.open(png).convert("RGB"))
    assert image.shape == (300, 300, 3) and np.count_nonzero(image.min(axis=2) < 200) > 100
    gif = render_animation(x, z, tmp_path / "anim", window_size=(200, 200))
    assert Image.open(gif).n_frames == 4
