"""An FE animation for ParaView: the steady flapping of the finite-element beam.

The FE beam (Simo-Reissner) at 0.20 g, Omega = 3.65 (inside the instability tongue) is
integrated by generalized-alpha from a small first-mode perturbation until it settles on
the period-2 orbit; the deformed centreline over the last response period (two forcing
periods) is written as a VTU series with a ``.pvd`` collection (point data: arc length S
and the displacements u, w), which ParaView opens as one time-dependent dataset. With
pyvista installed (the ``report`` extra) a PNG of the overlaid shapes is rendered too.

Run: python examples/fe_animation.py   (writes fe_animation/flapping.pvd)
"""

from pathlib import Path

from analysis import SimulationOptions, steady_response
from fem import FEBeam
from fem.io import export_centreline_series
from physics import Case


def main(
    elements: int = 16,
    periods: int = 600,
    steps_per_period: int = 100,
    out: str = "fe_animation",
    render: bool = True,
) -> Path:
    """Simulate, export the last response period and return the ``.pvd`` path.

    Parameters
    ----------
    elements : FE elements.
    periods : forcing periods to integrate (about 600 reach the orbit from w_tip = 0.3).
    steps_per_period : fixed steps per forcing period.
    out : output directory.
    render : also write a PNG of the shapes (needs pyvista).
    """
    beam = FEBeam(Case.paper(level=0.20, Omega=3.65), n_el=elements, element="reissner")
    res = steady_response(
        beam,
        SimulationOptions(
            periods=periods,
            steps_per_period=steps_per_period,
            integrator="generalized-alpha",
            rho_inf=0.95,
            w_tip0=0.3,
        ),
    )
    if not res["success"]:
        raise RuntimeError(f"the simulation failed: {res['message']}")
    print(
        f"max |w_tip| = {res['w_tip_max']:.4f}, max |psi_tip| = {res['psi_tip_max']:.4f}, "
        f"periodicity defect {res['periodicity_defect']:.1e}"
    )
    x, z = beam.centreline(res["q_last_period"], 41)
    path = export_centreline_series(x, z, res["tau"], Path(out) / "flapping")
    print(f"ParaView series: {path}")
    if render:
        from fem.io import render_snapshots

        print(f"snapshot: {render_snapshots(x[:, ::8], z[:, ::8], Path(out) / 'flapping')}")
    return path


if __name__ == "__main__":
    main()
