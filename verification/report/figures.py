"""Matplotlib figures of the report, each returned as an embeddable PNG data URI."""
from __future__ import annotations

import base64
import io

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.ticker import NullFormatter  # noqa: E402
import numpy as np  # noqa: E402

from analysis.compare import stable_difference  # noqa: E402

TIP_KEYS = (("w_tip_max", r"max $|w_{tip}|/L$"), ("psi_tip_max", r"max $|\psi_{tip}|$"),
            ("u_tip_max", r"max $u_{tip}/L$"))


def frc_plot_file(curves: dict, title: str, path) -> None:
    """:func:`frc_plot` written to a PNG file."""
    fig = _frc_figure(curves, title)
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
    """series: label -> (resolutions, errors); log-log."""
    fig, ax = plt.subplots(figsize=(5.5, 3.8))
    for label, (x, err) in series.items():
        x, err = np.asarray(x, float), np.abs(np.asarray(err, float))
        keep = err > 0
        ax.loglog(x[keep], err[keep], "o-", label=label)
    ax.set_xlabel(xlabel)
    ax.set_ylabel("relative error")
    ax.set_title(title)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    return to_data_uri(fig)


def tongue_plot(tongue: list, threshold: dict, level_a_x: dict) -> str:
    fig, ax = plt.subplots(figsize=(5.5, 3.8))
    a = [t["a_x"] for t in tongue]
    ax.plot([t["Omega_low"] for t in tongue], a, "k-")
    ax.plot([t["Omega_high"] for t in tongue], a, "k-", label="PD boundary (N = 6)")
    ax.plot(threshold["Omega"], threshold["a_x"], "r*", ms=10,
            label=f"threshold {threshold['level_g_rms']:.4f} g RMS")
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
        for ax, key, name in zip(axes, ("w_tip", "psi_tip", "u_tip"),
                                 (r"$w_{tip}/L$", r"$\psi_{tip}$ [rad]", r"$u_{tip}/L$")):
            ax.plot(tn, r[key], label=label)
            ax.set_xlabel(r"$t_n$")
            ax.set_ylabel(name)
    axes[0].legend(fontsize=7)
    fig.suptitle(title)
    fig.tight_layout()
    return to_data_uri(fig)


def frc_plot(curves: dict, title: str, x_scale: dict | None = None) -> str:
    """curves: label -> list of branch points (Omega, w/psi/u maxima, stable)."""
    return to_data_uri(_frc_figure(curves, title, x_scale))


def _frc_figure(curves: dict, title: str, x_scale: dict | None = None):
    fig, axes = plt.subplots(1, 3, figsize=(12, 3.4))
    keys = TIP_KEYS
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for i, (label, pts) in enumerate(curves.items()):
        Om = np.array([p["Omega"] for p in pts]) / (x_scale or {}).get(label, 1.0)
        stable = np.array([bool(p.get("stable", False)) for p in pts])
        for ax, (key, name) in zip(axes, keys):
            y = np.array([p[key] for p in pts])
            ys = np.where(stable, y, np.nan)
            yu = np.where(~stable, y, np.nan)
            ax.plot(Om, ys, "-", color=colors[i % len(colors)], label=f"{label} stable")
            ax.plot(Om, yu, "--", color=colors[i % len(colors)], label=f"{label} unstable")
            ax.set_ylabel(name)
            ax.set_xlabel(r"$\Omega$" if not x_scale else r"$\Omega/\omega_1$")
            ax.grid(alpha=0.3)
    axes[0].legend(fontsize=6)
    fig.suptitle(title)
    fig.tight_layout()
    return fig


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
    for label, pts in sorted(curves.items()):
        Om = np.array([p["Omega"] for p in pts])
        stable = np.array([bool(p.get("stable", False)) for p in pts])
        for ax, key in zip(axes, ("w_tip_max", "psi_tip_max")):
            y = np.array([p[key] for p in pts])
            line, = ax.plot(Om, np.where(stable, y, np.nan), "-", lw=1)
            ax.plot(Om, np.where(~stable, y, np.nan), ":", lw=1, color=line.get_color())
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
    ``fe`` (the FE section's tongue and fold) its curves dashed over them."""
    fig, ax = plt.subplots(figsize=(5.5, 3.8))
    _curve_lines(ax, tongue, fold, "-", "")
    if fe is not None:
        _curve_lines(ax, fe["tongue"], fe["fold"], "--", f" {fe['model']}")
    if folds:
        ax.plot(list(folds.values()), [float(k) for k in folds], "bo", mfc="none",
                label="folds of the frequency-response curves")
    ax.set_xlabel(r"$\Omega$")
    ax.set_ylabel("level [g RMS]")
    ax.set_title("Tongue and fold curve" + (" (FE dashed)" if fe else " (modal N = 6)"))
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    return to_data_uri(fig)


def _curve_lines(ax, tongue: dict, fold: dict, style: str, label: str) -> None:
    """One model's tongue, fold curve (both in path order: the tongue's two edges meet at
    its minimum, the fold curve's two sides at its cusp) and tongue minimum."""
    for pts, color, name in ((tongue["points"], "k", "tongue"),
                             (fold["points"], "b", "fold curve (jump-down)")):
        ax.plot([p["Omega"] for p in pts], [p["level_g_rms"] for p in pts], color + style,
                lw=1, label=name + label)
    for sp in tongue["special_points"]:
        if sp["kind"] == "minimum":
            ax.plot(sp["Omega"], sp["level_g_rms"], "r*" if not label else "rx", ms=9,
                    label=f"minimum {sp['level_g_rms']:.5f} g RMS{label}")


def level_response_plot(responses: list) -> str:
    """max |w_tip| and max |psi_tip| against the level at fixed Omega (stable solid)."""
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.6))
    for r in responses:
        pts = r["branch"]
        level = np.array([p["level_g_rms"] for p in pts])
        stable = np.array([bool(p.get("stable", False)) for p in pts])
        for ax, key in zip(axes, ("w_tip_max", "psi_tip_max")):
            y = np.array([p[key] for p in pts])
            line, = ax.plot(level, np.where(stable, y, np.nan), "-", lw=1,
                            label=f"Ω = {r['Omega']:g}")
            ax.plot(level, np.where(~stable, y, np.nan), ":", lw=1, color=line.get_color())
    for ax, name in zip(axes, (r"max $|w_{tip}|/L$", r"max $|\psi_{tip}|$")):
        ax.set_xlabel("level [g RMS]")
        ax.set_ylabel(name)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    fig.tight_layout()
    return to_data_uri(fig)


def difference_plot(points_a: list, points_b: list, label: str, title: str) -> str | None:
    """Branch a minus branch b (w, psi, u maxima) at equal Omega on their stable parts
    (:func:`analysis.compare.stable_difference`), where the overlaid curves cover each
    other; None when the stable parts do not overlap."""
    fig, axes = plt.subplots(1, 3, figsize=(12, 3.0))
    drawn = False
    for ax, (key, name) in zip(axes, TIP_KEYS):
        Omega, diff = stable_difference(points_a, points_b, key)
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
    convergence histories approaching the common limit, |f - L| / |L| against h (1/N for
    the modal model, 1/elements for the FE model), L the modal limit. Each sequence is
    shifted by its side's corrections (the H-correction; for the FE side also the
    extensibility correction to the inextensible limit), so that both approach the same
    physics at the same H; the dashed line is the combined error bar. None without
    sequences."""
    rows = [r for r in result["rows"] if r["modal"]["value"] is not None]
    if not rows or "fem" not in result:
        return None
    n_col = 4
    n_row = -(-len(rows) // n_col)
    fig, axes = plt.subplots(n_row, n_col, figsize=(12, 2.4 * n_row), squeeze=False)
    for ax, row in zip(axes.flat, rows):
        target = row["modal"]["value"]
        for side, marker, label in (("modal", "o-", "modal, h = 1/N"),
                                    ("fem", "s-", "FE, h = 1/elements")):
            entry = result[side].get(row["quantity"], {})
            limit = entry.get("limit", {}).get("value")
            if not entry.get("sequence") or limit is None or entry["value"] is None:
                continue
            shift = entry["value"] - limit
            n = np.array(sorted(int(k) for k in entry["sequence"]), dtype=float)
            f = np.array([entry["sequence"][str(int(k))] for k in n]) + shift
            err = np.abs(f - target) / abs(target)
            keep = err > 0
            ax.loglog(1.0 / n[keep], err[keep], marker, ms=3, lw=1, label=label)
        if row["combined_error"]:
            ax.axhline(row["combined_error"] / abs(target), color="k", ls="--", lw=0.8)
        ax.set_title(row["quantity"], fontsize=9)
        ax.grid(True, which="both", alpha=0.3)
        ax.xaxis.set_minor_formatter(NullFormatter())
        ax.tick_params(labelsize=7)
    for ax in axes.flat[len(rows):]:
        ax.set_visible(False)
    axes.flat[0].legend(fontsize=7)
    fig.supxlabel("h", fontsize=9)
    fig.supylabel("relative distance from the modal limit", fontsize=9)
    fig.tight_layout()
    return to_data_uri(fig)


def backbone_plot(curves: dict, responses: dict | None = None) -> str:
    """Omega / omega_1 against the tip rotation amplitude of each backbone of ``curves``
    (label -> {"amplitude", "Omega_ratio"}), and of each forced response of ``responses``
    (label -> the same, its response frequency Omega / 2 over omega_1) dotted over them."""
    fig, ax = plt.subplots(figsize=(6, 4))
    for label, curve in curves.items():
        ax.plot(curve["Omega_ratio"], curve["amplitude"], label=label)
    for label, curve in (responses or {}).items():
        ax.plot(curve["Omega_ratio"], curve["amplitude"], ":", lw=1, label=label)
    ax.set_xlabel(r"$\Omega/\omega_1$ (forced: $\Omega/2\omega_1$)")
    ax.set_ylabel(r"max $|\psi_{tip}|$ [rad]")
    ax.set_title("backbone of mode 1 (free, undamped orbits)")
    ax.legend(fontsize=8)
    return to_data_uri(fig)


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
    box = (max(min(b[0] for b in boxes) - margin, 0), max(min(b[1] for b in boxes) - margin, 0),
           min(max(b[2] for b in boxes) + margin, w), min(max(b[3] for b in boxes) + margin, h))
    cropped = [f.crop(box) for f in frames]
    if len(cropped) > 1:
        cropped[0].save(path, save_all=True, append_images=cropped[1:], duration=duration,
                        loop=0)
    else:
        cropped[0].save(path)
    return path
