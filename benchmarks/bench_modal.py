"""Modal model benchmark: cost of one residual + Jacobian evaluation, per call and per sample
of the batched kernels that harmonic balance calls (225 samples: H = 40), and the simulated
time per wall second of `simulate` (Newmark, 100 steps per forcing period). Prints numbers
only."""

from __future__ import annotations

import time

import numpy as np

from analysis.simulate import SimulationOptions, steady_response
from modal_model.model import ModalBeam
from physics.case import Case


def per_call(fn, repeat=2000) -> float:
    fn()
    start = time.perf_counter()
    for _ in range(repeat):
        fn()
    return (time.perf_counter() - start) / repeat


def main():
    case = Case.paper(level=0.20, Omega=3.65)
    for N in (2, 6, 10, 20):
        model = ModalBeam(case, N)
        q = np.full(N, 0.3) / np.arange(1, N + 1)
        t_r = per_call(lambda: model.residual(q, q, q, 0.1))
        t_rj = per_call(lambda: model.residual_and_jacobians(q, q, q, 0.1))
        Q = np.tile(q[:, None], (1, 225))
        tau = np.linspace(0.0, 1.0, 225)
        t_rb = per_call(lambda: model.residual_batch(Q, Q, Q, tau), repeat=20) / 225
        t_jb = per_call(lambda: model.jacobians_batch(Q, Q, Q, tau), repeat=20) / 225
        print(
            f"N={N:2d} n_quad={model.n_quad:3d}: residual {t_r * 1e6:7.1f} us, "
            f"residual+jacobians {t_rj * 1e6:7.1f} us; batched, per sample: residual "
            f"{t_rb * 1e6:6.1f} us, jacobians {t_jb * 1e6:6.1f} us"
        )
    model = ModalBeam(case, 6)
    periods = 200
    res = steady_response(model, SimulationOptions(periods=periods, steps_per_period=100))
    simulated = periods * case.forcing_period
    print(
        f"simulate N=6, {periods} periods, 100 steps/period: {res['wall_time']:.2f} s wall, "
        f"{simulated / res['wall_time']:.0f} tau per wall second, "
        f"{res['n_newton'] / res['n_steps']:.2f} Newton iterations per step; "
        f"1500 periods would take {res['wall_time'] * 1500 / periods:.1f} s"
    )


if __name__ == "__main__":
    main()
