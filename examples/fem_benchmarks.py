"""Finite-element beam: the exact static and linear benchmarks in one script.

1. End moment M = 2 pi EI/L rolls the cantilever into a circle: the tip returns to the
   clamp (both elements represent constant curvature as a closed regular polygon).
2. Greenhill: the heavy column buckles at m g L^3/EI = 7.837; with the default tip mass
   gamma = 0.570 the critical weight is lower.
3. omega_1..3 about the gravity-loaded state, and the mesh-convergence table without
   gravity against the exact roots of
   1 + cos b cosh b + gamma b (cos b sinh b - sin b cosh b) = 0, omega = b^2.

(The end-loaded elastica against elliptic integrals is tests/test_fem_statics.py.)

Run: python examples/fem_benchmarks.py [--out DIR]  (with --out, also writes the roll-up
sequence as a VTU series and a PNG of it).
"""

import argparse
import math

import numpy as np

from fem import FEBeam, natural_frequencies
from fem.modes import frequency_convergence
from fem.statics import critical_gravity, end_moment
from physics.case import Case


def main(elements: int = 32, meshes=(4, 8, 16, 32, 64), out: str | None = None) -> None:
    """Print the benchmarks of both elements.

    Parameters
    ----------
    elements : mesh of the buckling and frequency benchmarks (the roll-up uses half).
    meshes : the mesh sequence of the frequency-convergence table.
    out : directory for the roll-up VTU series and PNG, or None.
    """
    no_gravity = Case.paper(gravity=False, tip_mass_ratio=0.0)
    for element in ("reissner", "corotational"):
        beam = FEBeam(no_gravity, max(elements // 2, 2), element)
        rollup = end_moment(beam, 2 * math.pi, n_steps=16)
        u, w, psi = beam.tip(rollup.q)
        print(
            f"[{element}] roll-up M = 2 pi: |tip - clamp| = {math.hypot(1 - u, w):.2e}, "
            f"psi_tip / pi = {psi / math.pi:.12f}"
        )
        g0 = critical_gravity(FEBeam(no_gravity.replace(gravity=True), elements, element)).Gamma_cr
        g1 = critical_gravity(FEBeam(Case.paper(), elements, element)).Gamma_cr
        print(
            f"[{element}] Gamma_cr, {elements} el.: {g0:.6f} without tip mass (7.837347), "
            f"{g1:.6f} with gamma = 0.570"
        )
        omega = natural_frequencies(FEBeam(Case.paper(), elements, element), 3)
        print(f"[{element}] omega_1..3 with gravity, {elements} el.: {np.round(omega, 6)}")
        print(frequency_convergence(Case.paper(gravity=False), element, meshes).format())
        if out:
            from fem.io import export_centreline_series, render_snapshots

            shapes = [beam.centreline(q, 81) for q in rollup.path_q.T]
            x = np.column_stack([s[0] for s in shapes])
            z = np.column_stack([s[1] for s in shapes])
            export_centreline_series(x, z, rollup.path_lam, f"{out}/rollup_{element}")
            render_snapshots(x, z, f"{out}/rollup_{element}", title=f"roll-up, {element}")


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default=None, help="directory of the roll-up VTU and PNG")
    main(out=parser.parse_args().out)
