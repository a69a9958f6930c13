"""The cross-check: the FE frequency-response curve by harmonic balance against the modal
one by shooting.

The FE beam (Simo-Reissner elements, extensible and shearable) is continued by harmonic
balance in the half-period symmetric subspace (w, theta odd harmonics of Omega/2, u even
ones), with Hill's stability at every point; the modal model (inextensible) by shooting.
Printed: the fold of both branches and the tip maxima there; plotted: both curves and
their difference FE minus modal at equal Omega on the stable branch (interpolated), which
the overlaid curves hide. The FE branch needs about 30 harmonics at 0.20 g; its cost grows
with the elements.

Run: python examples/fe_vs_modal.py   (writes fe_vs_modal.png)
"""

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from analysis import frequency_response, frequency_response_hb  # noqa: E402
from analysis.compare import stable_difference  # noqa: E402
from fem import FEBeam  # noqa: E402
from modal_model import ModalBeam  # noqa: E402
from physics import Case  # noqa: E402


def main(
    level: float = 0.20,
    elements: int = 16,
    harmonics: int = 30,
    N: int = 6,
    plot: str | None = "fe_vs_modal.png",
) -> dict:
    """Both curves, their folds and the difference plot; returns {"fe", "modal"}.

    Parameters
    ----------
    level : RMS base acceleration in g.
    elements, harmonics : FE mesh and harmonic-balance harmonics H of Omega/2.
    N : modal Galerkin modes.
    plot : PNG path, or None.
    """
    case = Case.paper(level=level)
    fe = frequency_response_hb(
        FEBeam(case, n_el=elements, element="reissner"), n_harmonics=harmonics
    )
    modal = frequency_response(ModalBeam(case, n_modes=N))
    for name, frc in (("FE", fe), ("modal", modal)):
        print(f"{name}: {frc.message}")
        for sp in frc.branch.special_points if frc.branch else []:
            if sp.kind == "fold":
                print(
                    f"  fold Omega = {sp.lam:.6f}, w_tip = {sp.record['w_tip_max']:.6f}, "
                    f"psi_tip = {sp.record['psi_tip_max']:.6f}, "
                    f"u_tip = {sp.record['u_tip_max']:.6f}"
                )
    if plot and fe.branch is not None and modal.branch is not None:
        fig, (top, bottom) = plt.subplots(2, 1, figsize=(6, 6), sharex=True)
        for name, frc, style in (("FE", fe, "r-"), ("modal", modal, "b--")):
            top.plot(frc.branch.lam, frc.branch.column("w_tip_max"), style, label=name)
        lam, diff = stable_difference(
            fe.to_json()["branch"], modal.to_json()["branch"], "w_tip_max"
        )
        bottom.plot(lam, diff, "k.-")
        top.set(ylabel="max |w_tip| / L")
        bottom.set(xlabel="Omega", ylabel="FE - modal (stable branch)")
        top.legend()
        fig.savefig(plot, dpi=100, bbox_inches="tight")
        plt.close(fig)
    return {"fe": fe, "modal": modal}


if __name__ == "__main__":
    main()
