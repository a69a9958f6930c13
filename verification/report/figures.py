"""Matplotlib figures of the report, each returned as an embeddable PNG data URI. The
figures of the results a user also draws in Python (frequency responses, two-parameter
curves, convergence and cross-check histories) are those of analysis.plotting and
verification.plotting; the others (time histories, shapes, the linear tongue, the
families and differences of branches) are the report's own."""

from __future__ import annotations

import base64
import io

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from analysis import plotting  # noqa: E402
from analysis.compare import stable_difference  # noqa: E402
from solvers.plotting import stability_lines  # noqa: E402
from verification.plotting import (  # noqa: E402
    crosscheck_figure,
    levels_figure,
    plot_convergence,
    plot_error_series,
)

TIP_KEYS = tuple(plotting.TIP_KEYS.items())


def frc_plot_file(curves: dict, title: str, path) -> None:
    """:func:`frc_plot` written to a PNG file."""
    fig = plotting.frequency_response_figure(curves, title)
    fig.savefig(path, dpi=120, bbox_inches="tight")
    plt.close(fig)


def to_data_uri(fig) -> str:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110, bbox_inches="tight")
    plt.close(fig)
    return "data:image/png;base64," + base64.b64encode(buf.getvalue()).decode()


def file_to_data_uri(path) -> str:
    """A PNG or GIF file as an embeddable data URI."""
    kind = "gif" if str(path).lower().endswith(".gif") else "png"
    with open(path, "rb") as fh:
        return f"data:image/{kind};base64," + base64.b64encode(fh.read()).decode()


def convergence_plot(series: dict, xlabel: str, title: str) -> str:
    """series: label -> (resolutions, errors); log-log
    (verification.plotting.plot_error_series)."""
    fig, ax = plt.subplots(figsize=(5.5, 3.8))
    plot_error_series(series, xlabel, title, ax)
    return to_data_uri(fig)


def convergence_study_plot(summary: dict) -> str:
    """A convergence study's differences from its finest resolution, log-log
    (verification.plotting.plot_convergence with reference "finest")."""
    fig, ax = plt.subplots(figsize=(5.5, 3.8))
    plot_convergence(summary, ax, reference="finest")
    return to_data_uri(fig)


def tongue_plot(tongue: list, threshold: dict, level_a_x: dict) -> str:
    fig, ax = plt.subplots(figsize=(5.5, 3.8))
    a = [t["a_x"] for t in tongue]
    ax.plot([t["Omega_low"] for t in tongue], a, "k-")
    ax.plot([t["Omega_high"] for t in tongue], a, "k-", label="PD boundary (N = 6)")
    ax.plot(
        threshold["Omega"],
        threshold["a_x"],
        "r*",
        ms=10,
        label=f"threshold {threshold['level_g_rms']:.4f} g RMS",
    )
    for lv, a_x in level_a_x.items():
        ax.axhline(a_x, color="0.6", lw=0.8, ls=":")
        ax.annotate(f"{lv} g", (ax.get_xlim()[0], a_x), fontsize=7, va="bottom")
    ax.set_xlabel(r"$\Omega$")
    ax.set_ylabel(r"$a_x$")
    ax.set_title("Principal parametric instability tongue of psi = 0")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    return to_data_uri(fig)


def time_history_plot(runs: dict, title: str) -> str:
    fig, axes = plt.subplots(1, 3, figsize=(11, 3.2))
    for label, r in runs.items():
        if "tau" not in r:
            continue
        tau = np.asarray(r["tau"])
        tn = (tau - tau[0]) / (tau[-1] - tau[0])
        for ax, key, name in zip(
            axes,
            ("w_tip", "psi_tip", "u_tip"),
            (r"$w_{tip}/L$", r"$\psi_{tip}$ [rad]", r"$u_{tip}/L$"),
        ):
            ax.plot(tn, r[key], label=label)
            ax.set_xlabel(r"$t_n$")
            ax.set_ylabel(name)
    axes[0].legend(fontsize=7)
    fig.suptitle(title)
    fig.tight_layout()
    return to_data_uri(fig)


def frc_plot(curves: dict, title: str, x_scale: dict | None = None) -> str:
    """curves: label -> list of branch points (Omega, w/psi/u maxima, stable)
    (analysis.plotting.frequency_response_figure)."""
    return to_data_uri(plotting.frequency_response_figure(curves, title, x_scale))


def snapshots_plot(x: np.ndarray, z: np.ndarray, title: str) -> str:
    """Deformed centreline at n_t instants (x, z of shape (n_points, n_t))."""
    fig, ax = plt.subplots(figsize=(4.5, 4.5))
    n_t = x.shape[1]
    for k in range(n_t):
        ax.plot(z[:, k], x[:, k], color=plt.cm.viridis(k / max(1, n_t - 1)), lw=1)
    ax.set_aspect("equal")
    ax.set_xlabel("z/L")
    ax.set_ylabel("x/L")
    ax.set_title(title)
    ax.grid(alpha=0.3)
    return to_data_uri(fig)


def family_plot(curves: dict) -> str:
    """Peak-amplitude family (paper Fig. 13): max |w_tip| and max |psi_tip| against Omega for
    several a_x, with the locus of the peaks."""
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.6))
    peaks = []
    for _label, pts in sorted(curves.items()):
        Om = np.array([p["Omega"] for p in pts])
        stable = np.array([bool(p.get("stable", False)) for p in pts])
        for ax, key in zip(axes, ("w_tip_max", "psi_tip_max")):
            stability_lines(ax, Om, [p[key] for p in pts], stable, styles=("-", ":"), lw=1)
        k = int(np.argmax([p["w_tip_max"] for p in pts]))
        peaks.append((Om[k], pts[k]["w_tip_max"], pts[k]["psi_tip_max"]))
    peaks.sort()
    for ax, j, name in zip(axes, (1, 2), (r"max $|w_{tip}|/L$", r"max $|\psi_{tip}|$")):
        ax.plot([p[0] for p in peaks], [p[j] for p in peaks], "r-", lw=1.5, label="peak locus")
        ax.set_xlabel(r"$\Omega$")
        ax.set_ylabel(name)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    fig.tight_layout()
    return to_data_uri(fig)


def curves_plot(tongue: dict, fold: dict, folds: dict, fe: dict | None = None) -> str:
    """The (Omega, level) plane: the tongue edges with their minimum (the threshold), the
    fold curve of the period-2 branch and the folds of one-parameter branches on it; with
    ``fe`` (the FE section's tongue and fold) its curves dashed over them
    (analysis.plotting.curves_figure)."""
    return to_data_uri(plotting.curves_figure(tongue, fold, folds, fe))


def level_response_plot(responses: list) -> str:
    """max |w_tip| and max |psi_tip| against the level at fixed Omega (stable solid;
    analysis.plotting.parameter_response_figure)."""
    return to_data_uri(plotting.parameter_response_figure(responses))


def difference_plot(points_a: list, points_b: list, label: str, title: str) -> str | None:
    """Branch a minus branch b (w, psi, u maxima) at equal Omega on their stable parts
    (:func:`analysis.compare.stable_difference`), where the overlaid curves cover each
    other; None when the stable parts do not overlap."""
    return differences_plot(
        {key: stable_difference(points_a, points_b, key) for key, _ in TIP_KEYS}, label, title
    )


def differences_plot(differences: dict, label: str, title: str) -> str | None:
    """Differences against Omega: ``differences`` maps each key of TIP_KEYS to (Omega,
    difference) arrays; None when all are empty."""
    fig, axes = plt.subplots(1, 3, figsize=(12, 3.0))
    drawn = False
    for ax, (key, name) in zip(axes, TIP_KEYS):
        Omega, diff = (np.asarray(v, dtype=float) for v in differences[key])
        drawn |= Omega.size > 0
        ax.plot(Omega, diff, ".-", lw=1, ms=3)
        ax.axhline(0.0, color="k", lw=0.5)
        ax.set(xlabel=r"$\Omega$", ylabel=f"{label}: " + name.replace("max ", r"$\Delta$ "))
        ax.grid(alpha=0.3)
    fig.suptitle(title)
    fig.tight_layout()
    if not drawn:
        plt.close(fig)
        return None
    return to_data_uri(fig)


def crosscheck_history_plot(result: dict) -> str | None:
    """Per quantity of a converged cross-check (verification.crosscheck run): both
    convergence histories approaching the common limit with the combined error bar
    (verification.plotting.crosscheck_figure). None without sequences."""
    fig = crosscheck_figure(result)
    return None if fig is None else to_data_uri(fig)


def crosscheck_levels_plot(summary: dict) -> str | None:
    """The fold Omega and fold values of both models against the level, and below each
    their difference with the combined error bar and the tolerance band
    (verification.plotting.levels_figure). None without fold rows."""
    fig = levels_figure(summary)
    return None if fig is None else to_data_uri(fig)


def backbone_plot(curves: dict, responses: dict | None = None) -> str:
    """The backbones of ``curves`` with the forced ``responses`` at their response frequency
    Omega / 2 dotted over them (analysis.backbone_result.plot_backbones)."""
    from analysis.backbone_result import plot_backbones

    ax = plot_backbones(curves, dotted=responses)
    ax.set_xlabel(r"$\Omega/\omega_1$ (forced: $\Omega/2\omega_1$)")
    ax.set_title("backbone of mode 1 (free, undamped orbits)")
    return to_data_uri(ax.figure)


def crop_to_content(path, margin: int = 12):
    """Crop a rendered PNG or animated GIF to the bounding box of everything that differs
    from its corner (background) colour, plus ``margin`` pixels; one box for all frames of
    an animation. Returns the path."""
    from PIL import Image, ImageChops, ImageSequence

    with Image.open(path) as image:
        frames = [frame.convert("RGB") for frame in ImageSequence.Iterator(image)]
        duration = image.info.get("duration")
    background = Image.new("RGB", frames[0].size, frames[0].getpixel((0, 0)))
    boxes = [ImageChops.difference(f, background).getbbox() for f in frames]
    boxes = [b for b in boxes if b]
    if not boxes:
        return path
    w, h = frames[0].size
    box = (
        max(min(b[0] for b in boxes) - margin, 0),
        max(min(b[1] for b in boxes) - margin, 0),
        min(max(b[2] for b in boxes) + margin, w),
        min(max(b[3] for b in boxes) + margin, h),
    )
    cropped = [f.crop(box) for f in frames]
    if len(cropped) > 1:
        cropped[0].save(path, save_all=True, append_images=cropped[1:], duration=duration, loop=0)
    else:
        cropped[0].save(path)
    return path
