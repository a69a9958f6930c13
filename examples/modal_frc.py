"""A frequency-response curve of the modal model with its stability.

The paper's case at one RMS level (0.20 g by default): continuation of the trivial
solution q = 0 in Omega locates its two period-doubling points (the edges of the
principal instability tongue); the period-2 branch is switched onto at the lower one and
followed by pseudo-arclength continuation of shooting solutions through the hardening
fold, back to the branch point at the upper PD point. Every point carries its Floquet
multipliers: stable (|mu| < 1) before the fold, unstable after it. The plot shows the tip
deflection, rotation and shortening maxima against Omega / omega_1.

Run: python examples/modal_frc.py   (writes modal_frc.png)
"""

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from analysis import frequency_response  # noqa: E402
from modal_model import ModalBeam  # noqa: E402
from physics import Case  # noqa: E402


def main(level: float = 0.20, N: int = 6, plot: str | None = "modal_frc.png"):
    """Compute, print the special points of, and plot the curve; returns the
    :class:`analysis.frc.FrequencyResponse`.

    Parameters
    ----------
    level : RMS base acceleration in g (the tongue exists above about 0.123 g).
    N : modal Galerkin modes.
    plot : PNG path, or None for no plot.
    """
    beam = ModalBeam(Case.paper(level=level), n_modes=N)
    frc = frequency_response(beam)
    print(frc.message)
    for sp in frc.pd_points + (frc.branch.special_points if frc.branch else []):
        print(f"  {sp.kind:4s} Omega = {sp.lam:.6f}  w_tip/L = {sp.record['w_tip_max']:.4f}")
    if plot and frc.branch is not None:
        omega_1 = beam.natural_frequencies()[0]
        b = frc.branch
        x, stable = b.lam / omega_1, b.column("stable").astype(bool)
        fig, axes = plt.subplots(1, 3, figsize=(12, 3.5))
        for ax, key, label in zip(
            axes,
            ("w_tip_max", "psi_tip_max", "u_tip_max"),
            ("max |w_tip| / L", "max |psi_tip| [rad]", "max u_tip / L"),
        ):
            y = b.column(key)
            ax.plot(x, np.where(stable, y, np.nan), "b-", label="stable")
            ax.plot(x, np.where(stable, np.nan, y), "r--", label="unstable")
            ax.set(xlabel="Omega / omega_1", ylabel=label)
        axes[0].legend()
        fig.suptitle(f"modal N = {N}, {level:.2f} g RMS")
        fig.savefig(plot, dpi=100, bbox_inches="tight")
        plt.close(fig)
    return frc


if __name__ == "__main__":
    main()
