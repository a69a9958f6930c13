"""Finite-element beam: the exact static and linear benchmarks in one script.

1. End moment M = 2 pi EI/L rolls the cantilever into a circle: the tip returns to the
   clamp (both elements represent constant curvature as a closed regular polygon).
2. Dead tip force P L^2/EI = 10 against the elastica in elliptic integrals.
3. Greenhill: the heavy column buckles at m g L^3/EI = 7.837; with the default tip mass
   gamma = 0.570 the critical weight is lower.
4. omega_1..3 about the gravity-loaded state, and the mesh-convergence table without
   gravity against the exact roots of
   1 + cos b cosh b + gamma b (cos b sinh b - sin b cosh b) = 0, omega = b^2.

Run: .venv/bin/python examples/fem_benchmarks.py [--out DIR]  (with --out, also writes
the roll-up sequence as a VTU series and a PNG of it).
"""
import argparse
import math

import numpy as np

from fem import FEBeam, natural_frequencies
from fem.modes import frequency_convergence
from fem.statics import critical_gravity, end_moment, tip_force
from physics.case import Case
from tests.reference.elastica import end_loaded_cantilever


def main(argv=None):
    parser = argparse.ArgumentParser()
    parser.add_argument("--out", default=None)
    args = parser.parse_args(argv)
    no_gravity = Case.paper(gravity=False, gamma=0.0)
    for element in ("reissner", "corotational"):
        beam = FEBeam(no_gravity, 16, element)
        rollup = end_moment(beam, 2 * math.pi, n_steps=16)
        u, w, psi = beam.tip(rollup.q)
        print(f"[{element}] roll-up M = 2 pi: |tip - clamp| = {math.hypot(1 - u, w):.2e}, "
              f"psi_tip / pi = {psi / math.pi:.12f}")
        beam64 = FEBeam(no_gravity, 64, element)
        u, w, psi = beam64.tip(tip_force(beam64, 10.0).q)
        exact = end_loaded_cantilever(10.0)
        print(f"[{element}] elastica P = 10, 64 el.: x {1 - u:.6f} ({exact.x_tip:.6f}), "
              f"z {w:.6f} ({exact.z_tip:.6f}), psi {psi:.6f} ({exact.theta_tip:.6f})")
        g0 = critical_gravity(FEBeam(no_gravity.replace(gravity=True), 32, element)).Gamma_cr
        g1 = critical_gravity(FEBeam(Case.paper(), 32, element)).Gamma_cr
        print(f"[{element}] Gamma_cr, 32 el.: {g0:.6f} without tip mass (7.837347), "
              f"{g1:.6f} with gamma = 0.570")
        omega = natural_frequencies(FEBeam(Case.paper(), 32, element), 3)
        print(f"[{element}] omega_1..3 with gravity, 32 el.: {np.round(omega, 6)}")
        print(frequency_convergence(Case.paper(gravity=False), element).format())
        if args.out:
            from fem.io import export_centreline_series, render_snapshots

            shapes = [beam.centreline(q, 81) for q in rollup.path_q.T]
            x = np.column_stack([s[0] for s in shapes])
            z = np.column_stack([s[1] for s in shapes])
            export_centreline_series(x, z, rollup.path_lam, f"{args.out}/rollup_{element}")
            render_snapshots(x, z, f"{args.out}/rollup_{element}", title=f"roll-up, {element}")


if __name__ == "__main__":
    main()
