"""The pyvista renders of the report's peak orbits (snapshots and animation), drawn in a
process of their own while the page's matplotlib figures are drawn."""

from __future__ import annotations

from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from markupsafe import Markup, escape

from verification.report import figures


class Renders:
    """:meth:`submit` queues a render and returns a placeholder that :meth:`fill` replaces
    by the images; a render that fails is replaced by a red note and listed in
    ``failures`` (the report command then exits 1)."""

    def __init__(self, images_dir: Path):
        self.images_dir, self.jobs, self.failures = images_dir, {}, []
        self.pool = ProcessPoolExecutor(max_workers=1)

    def submit(self, x, z, label: str) -> Markup:
        stem = f"snapshots_{label.replace(' ', '_').replace('.', 'p')}"
        token = f"<!--render {stem}-->"
        self.jobs[token] = (label, self.pool.submit(_rendered, x, z, self.images_dir / stem))
        return Markup(token)

    def fill(self, page: str) -> str:
        """``page`` with every placeholder replaced by its renders (or why they failed)."""
        for token, (label, job) in self.jobs.items():
            try:
                png, gif = job.result()
                html = (
                    f"<figure><img alt='pyvista snapshots {label}' class='render' "
                    f"src='{png}'><img alt='animation {label}' class='render' "
                    f"src='{gif}'><figcaption>Peak response {label}: shapes over one "
                    f"period (blue to red) and the animation (pyvista)</figcaption>"
                    f"</figure>"
                )
            except Exception as err:  # noqa: BLE001 - shown on the page and in failures
                reason = f"pyvista rendering of {label} failed: {type(err).__name__}: {err}"
                self.failures.append(reason)
                html = f"<p class='fail'>{escape(reason)}</p>"
            page = page.replace(token, html)
        return page

    def close(self) -> None:
        self.pool.shutdown(cancel_futures=True)


def _rendered(x, z, stem: Path) -> tuple:
    """(PNG, GIF) data URIs of the snapshots and the animation, cropped to the beam."""
    from fem.io import render_animation, render_snapshots

    png = figures.crop_to_content(render_snapshots(x, z, stem.with_suffix(".png")))
    gif = figures.crop_to_content(render_animation(x, z, stem.with_suffix(".gif"), fps=12))
    return figures.file_to_data_uri(png), figures.file_to_data_uri(gif)
