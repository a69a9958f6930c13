"""Export and pictures of deformed centrelines (any model: arrays in, files out).

Inputs are generic: x, z of shape (n_points, n_t), the positions of the centreline
points relative to the clamp over L (x along the undeformed, vertical axis, z
transverse), at the times tau (n_t,). meshio and pyvista are imported lazily.

* :func:`export_centreline_series` writes one VTU polyline per time sample plus a
  ParaView collection (``.pvd``) that opens as a time series (XDMF would need h5py,
  which is not a dependency); :func:`read_centreline_series` reads it back.
* :func:`render_snapshots` draws the shapes over one period into one PNG,
  :func:`render_animation` writes an animated GIF (frames from pyvista, assembled by
  Pillow), both off-screen.

The beam stands vertically in the pictures: the horizontal axis is z, the vertical x.
"""

from __future__ import annotations

import logging
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from physics.errors import BadInput

logger = logging.getLogger(__name__)


def _check_xz(x, z):
    x = np.asarray(x, dtype=float)
    z = np.asarray(z, dtype=float)
    if x.ndim == 1:
        x, z = x[:, None], z[:, None]
    if x.ndim != 2 or x.shape != z.shape or x.shape[0] < 2:
        raise BadInput(
            f"x and z must have the same shape (n_points >= 2, n_t), got {x.shape} and {z.shape}"
        )
    return x, z


def _points(x: np.ndarray, z: np.ndarray, k: int) -> np.ndarray:
    """(n_points, 3) drawing coordinates of sample k: (z, x, 0), the beam upright."""
    return np.column_stack([z[:, k], x[:, k], np.zeros(x.shape[0])])


def export_centreline_series(x, z, tau, path) -> Path:
    """Write the centreline over time as VTU files and a ``.pvd`` collection.

    Parameters
    ----------
    x, z : (n_points, n_t) positions over L. tau : (n_t,) times.
    path : the ``.pvd`` file; the VTU files go next to it as ``<stem>_<k>.vtu``.

    Point data: ``S`` (undeformed arc length, uniform in [0, 1]) and ``u``, ``w``
    displacements. Returns the path of the collection.
    """
    import meshio

    x, z = _check_xz(x, z)
    tau = np.atleast_1d(np.asarray(tau, dtype=float))
    if tau.shape != (x.shape[1],):
        raise BadInput(f"tau must have shape ({x.shape[1]},), got {tau.shape}")
    path = Path(path).with_suffix(".pvd")
    path.parent.mkdir(parents=True, exist_ok=True)
    n_points = x.shape[0]
    S = np.linspace(0.0, 1.0, n_points)
    cells = [("line", np.column_stack([np.arange(n_points - 1), np.arange(1, n_points)]))]
    root = ET.Element("VTKFile", type="Collection", version="0.1")
    collection = ET.SubElement(root, "Collection")
    for k, t in enumerate(tau):
        points = np.column_stack([x[:, k], z[:, k], np.zeros(n_points)])
        name = f"{path.stem}_{k:05d}.vtu"
        meshio.write(
            path.parent / name,
            meshio.Mesh(points, cells, point_data={"S": S, "u": x[:, k] - S, "w": z[:, k]}),
        )
        ET.SubElement(collection, "DataSet", timestep=repr(float(t)), part="0", file=name)
    ET.ElementTree(root).write(path, xml_declaration=True)
    logger.info("wrote %d centreline samples to %s", tau.size, path)
    return path


def read_centreline_series(path):
    """(x, z, tau) from a collection written by :func:`export_centreline_series`."""
    import meshio

    path = Path(path)
    entries = ET.parse(path).getroot().find("Collection")
    tau, xs, zs = [], [], []
    for entry in entries:
        mesh = meshio.read(path.parent / entry.get("file"))
        tau.append(float(entry.get("timestep")))
        xs.append(mesh.points[:, 0])
        zs.append(mesh.points[:, 1])
    return np.array(xs).T, np.array(zs).T, np.array(tau)


def _plotter(window_size):
    import pyvista as pv

    pv.OFF_SCREEN = True
    return pv, pv.Plotter(off_screen=True, window_size=window_size)


def _frame_camera(plotter, x, z) -> None:
    """Fixed 2-D view on the (z, x) plane framing every sample."""
    plotter.view_xy()
    plotter.camera.parallel_projection = True
    span = max(float(np.ptp(z)), float(np.ptp(x)), 1e-3)
    centre = (0.5 * (z.min() + z.max()), 0.5 * (x.min() + x.max()))
    plotter.camera.focal_point = centre + (0.0,)
    plotter.camera.position = centre + (10.0,)
    plotter.camera.parallel_scale = 0.6 * span


def render_snapshots(x, z, path, title: str = "", window_size=(800, 800)) -> Path:
    """One PNG with the centrelines of all n_t samples (for example one period),
    coloured by sample index, the clamp marked. x, z : (n_points, n_t)."""
    x, z = _check_xz(x, z)
    pv, plotter = _plotter(window_size)
    plotter.set_background("white")
    n_t = x.shape[1]
    for k in range(n_t):
        line = pv.lines_from_points(_points(x, z, k))
        plotter.add_mesh(line, color=_colour(k, n_t), line_width=3)
    plotter.add_mesh(pv.Sphere(radius=0.01, center=(0.0, 0.0, 0.0)), color="black")
    if title:
        plotter.add_text(title, font_size=12, color="black")
    _frame_camera(plotter, x, z)
    path = Path(path).with_suffix(".png")
    path.parent.mkdir(parents=True, exist_ok=True)
    plotter.screenshot(str(path))
    plotter.close()
    return path


def _colour(k: int, n_t: int):
    """RGB of sample k in a blue-to-red ramp."""
    s = k / max(n_t - 1, 1)
    return (s, 0.2, 1.0 - s)


def render_animation(x, z, path, fps: int = 20, window_size=(480, 480)) -> Path:
    """Animated GIF, one frame per sample (x, z : (n_points, n_t)); the frames are
    rendered off-screen by pyvista and assembled with Pillow."""
    from PIL import Image

    x, z = _check_xz(x, z)
    if isinstance(fps, bool) or not isinstance(fps, int) or fps < 1:
        raise BadInput(f"fps must be an integer >= 1, got {fps!r}")
    pv, plotter = _plotter(window_size)
    plotter.set_background("white")
    _frame_camera(plotter, x, z)
    actor = None
    frames = []
    for k in range(x.shape[1]):
        if actor is not None:
            plotter.remove_actor(actor)
        actor = plotter.add_mesh(pv.lines_from_points(_points(x, z, k)), color="navy", line_width=4)
        frames.append(Image.fromarray(plotter.screenshot(return_img=True)))
    plotter.close()
    path = Path(path).with_suffix(".gif")
    path.parent.mkdir(parents=True, exist_ok=True)
    frames[0].save(path, save_all=True, append_images=frames[1:], duration=int(1000 / fps), loop=0)
    return path
