"""Linear analysis of the paper's cantilever: natural frequencies and the instability
threshold.

Shows the first natural frequencies of both models about the gravity-loaded straight
state (modal N modes, FE Simo-Reissner elements) next to the exact values (the tip-mass
frequency equation without gravity, a shooting solution of the heavy column with it), and
the parametric-instability threshold of the modal model by linear Floquet analysis of the
straight solution: the smallest base acceleration a_x (and RMS level in g) over Omega at
which the principal tongue opens, near Omega = 2 omega_1 (paper: 0.1233 g RMS).

Run: python examples/modes_and_threshold.py
"""

from analysis import ModelSpec, natural_frequencies, threshold
from physics import Case
from verification.exact import heavy_column_frequencies, tip_mass_frequencies


def main(N: int = 6, elements: int = 16, n_steps: int = 128) -> dict:
    """Print and return omega_1..3 of both models and the modal threshold.

    Parameters
    ----------
    N : modal Galerkin modes (1 to 20).
    elements : FE elements (Simo-Reissner).
    n_steps : Magnus steps per forcing period of the Floquet analysis (128 reproduce the
        512-step threshold to 1e-9).
    """
    case = Case.paper()
    out = {
        "exact_gravity": heavy_column_frequencies(case.Gamma, case.tip_mass_ratio, 3),
        "exact_no_gravity": tip_mass_frequencies(case.tip_mass_ratio, 3),
    }
    for spec in (ModelSpec("modal", N=N), ModelSpec("fem", n_el=elements)):
        out[spec.label()] = natural_frequencies(spec, case, 3)
    for name, omega in out.items():
        print(f"{name:>22s}: omega_1..3 = " + "  ".join(f"{w:.6f}" for w in omega))
    modal = ModelSpec("modal", N=N)
    out["threshold"] = threshold(modal.build(case), case, n_steps)
    th = out["threshold"]
    print(
        f"threshold (modal N={N}): a_x = {th['a_x']:.6f}, {th['level_g_rms']:.5f} g RMS "
        f"(paper 0.1233) at Omega = {th['Omega']:.5f} = {th['Omega_over_omega_1']:.4f} omega_1"
    )
    return out


if __name__ == "__main__":
    main()
