"""A convergence study: omega_1 and the fold of the modal frequency-response branch as
the number of Galerkin modes N grows.

``verification.converge`` runs the refinement as a cached study (local processes), then
fits the observed order of every sequence and, where three successive values are in the
asymptotic range, extrapolates by Richardson with an error estimate. omega_1 converges
like N^-3 (every basis function has Phi_k''(1) = 0 while the tip mass makes psi''(1)
nonzero).

Run: python examples/convergence_study.py
"""

from physics import Case
from verification import converge


def main(
    Ns=(2, 3, 4, 5, 6, 8),
    quantities=("omega1", "fold_Omega"),
    level: float = 0.20,
    cache: str = "results/cache",
    max_workers: int = 2,
) -> dict:
    """Run and print the refinement; returns the summary of ``verification.converge``.

    Parameters
    ----------
    Ns : the sequence of modal Galerkin modes.
    quantities : names from ``verification.quantities.QUANTITIES``.
    level : RMS base acceleration in g (for the branch quantities).
    cache : the result store of the study points (finished points are not recomputed).
    max_workers : local processes.
    """
    summary = converge(
        "modal",
        "N",
        {"N": tuple(Ns)},
        quantities,
        Case.paper(level=level),
        cache=cache,
        max_workers=max_workers,
        progress=False,
    )
    for row in summary["rows"]:
        print(
            "  ".join(
                f"{k} = {v:.8g}" if isinstance(v, float) else f"{k} = {v}" for k, v in row.items()
            )
        )
    for name, ex in summary["extrapolated"].items():
        result = (
            f"Richardson {ex['value']:.10g} +- {ex['error_estimate']:.2g}"
            if ex["value"] is not None
            else ex["message"]
        )
        print(f"{name}: observed order {summary['observed_order'][name]:.2f}; {result}")
    return summary


if __name__ == "__main__":
    main()
