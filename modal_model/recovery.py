"""The tip rotation recovered from the moment balance: a point value at the rate of the
integrals.

The series value psi_N(1) = sum_k Phi_k(1) q_k converges slowly (observed order 1.7-2 in
N at 0.20 g) because every Phi_k has Phi_k''(1) = 0 while the tip mass makes psi''(1)
nonzero: the series misses a boundary layer at the tip, and the tip value lies inside it.
The positions, velocities and accelerations of Eq. (1) are integrals of psi and converge
like N^-3, as do the frequencies and the tip displacements. So does, then, the bending
moment computed from them by the moment balance of the part (S, 1] of the beam about the
section at S (loads per unit length in the clamp frame, Eq. 10):

    m(S) = int_S^1 (r(xi) - r(S)) x f(xi) dxi + (r(1) - r(S)) x F_tip
           - J_d int_S^1 psi_tt dxi,                                                  (R1)
    f = -r_tt - c_d r_t - G,   F_tip = -gamma (r_tt(1) + G),   G = (G_x, G_z),

with a x b = a_x b_z - a_z b_x, r = (x, z) of Eq. (1) and G the body acceleration of
Eq. (B1) (G_x = Gamma_eff). The constitutive law
psi_S + eta_d psi_St = m (Eq. 6, Kelvin-Voigt), integrated over S with psi(0) = 0, gives

    psi(1) + eta_d d psi(1)/dtau = int_0^1 m dS,                                       (R2)

a linear ODE in tau whose periodic solution is one division per harmonic. For every
state (q, v, a) the Galerkin residual of Eq. (11) is r_k = int Phi_k' (psi_S + eta_d
psi_St - m) dS (tests/test_recovery.py: to round-off), so (R1) is the moment of exactly
the loads of the Lagrangian model, and (R2) is exact on the exact solution; on the
Galerkin solution its error comes from the integrals only. On a harmonic-balance orbit,
whose equations hold only in the retained harmonics, the recovered signal is to be
projected on them (solvers.hb does so with every orbit observable): its higher harmonics
are the truncation's residual, not the solution's (at N = 20, 0.20 g, the H = 40 value is
then 4e-8 from H = 50 instead of 4e-6).

The model offers it as its orbit observable ``psi_tip_balance`` (solvers.observables), a
magnitude like the series value ``psi_tip``.
"""

from __future__ import annotations

import numpy as np

from solvers.observables import Observable

#: The orbit observables of the modal model (modal_model.ModalBeam.orbit_observables).
ORBIT_OBSERVABLES = (Observable("psi_tip_balance", magnitude=True),)


def _tail(C: np.ndarray, g: np.ndarray) -> np.ndarray:
    """int_S^1 g at every node (C the cumulative integration matrix from S = 0)."""
    G = C @ g
    return G[-1] - G


def bending_moment(beam, q, v, a, tau) -> np.ndarray:
    """Bending moment m(S, tau) of the loads on the beam beyond each node, Eq. (R1).

    Parameters
    ----------
    beam : modal_model.ModalBeam.
    q, v, a : ndarray (N,) or (N, n_t), modal coordinates and their tau-derivatives.
    tau : float or ndarray (n_t,), the times (they set the body acceleration G).

    Returns
    -------
    m : ndarray (n_quad,) or (n_quad, n_t), at the quadrature nodes beam.S.
    """
    p, C = beam.params, beam.C
    psi, psi_t, psi_tt = (beam.P @ np.asarray(y, dtype=float) for y in (q, v, a))
    s, c = np.sin(psi), np.cos(psi)
    x, z = C @ c, C @ s
    x_t, z_t = -(C @ (s * psi_t)), C @ (c * psi_t)
    x_tt = -(C @ (s * psi_tt + c * psi_t**2))
    z_tt = C @ (c * psi_tt - s * psi_t**2)
    phase = np.sin(p.Omega * np.asarray(tau, dtype=float))
    G_x, G_z = p.static_gravity[0] - p.a_x * phase, p.static_gravity[1] - p.a_z * phase
    fx = -x_tt - p.c_d * x_t - G_x
    fz = -z_tt - p.c_d * z_t - G_z
    Fx, Fz = -p.tip_mass_ratio * (x_tt[-1] + G_x), -p.tip_mass_ratio * (z_tt[-1] + G_z)
    return (
        _tail(C, x * fz - z * fx)
        - (x * _tail(C, fz) - z * _tail(C, fx))
        + (x[-1] - x) * Fz
        - (z[-1] - z) * Fx
        - p.J_d * _tail(C, psi_tt)
    )


def tip_rotation_from_moments(beam, q, v, a, tau, omega: float) -> np.ndarray:
    """psi(1, tau) on a periodic orbit from the moment balance, Eq. (R2).

    Parameters
    ----------
    beam : modal_model.ModalBeam.
    q, v, a : ndarray (N, n_t) at n_t equispaced phases of one period of a periodic orbit.
    tau : ndarray (n_t,), their times.
    omega : the orbit's fundamental frequency (2 pi / its period).

    Returns
    -------
    psi_tip : ndarray (n_t,), the tip rotation [rad] at the same times.
    """
    rhs = beam.w @ bending_moment(beam, q, v, a, tau)  # int_0^1 m dS
    return kelvin_voigt_periodic(rhs, omega, beam.params.eta_d)


def tip_rotation_at_rest(beam, q) -> float:
    """psi(1) of a static state q (N,) from the moment balance, Eq. (R2) at rest:
    int_0^1 m dS with v = a = 0 (the body acceleration at tau = 0, where the base motion's
    sin(Omega tau) vanishes)."""
    zero = np.zeros(beam.n_dof)
    return float(beam.w @ bending_moment(beam, q, zero, zero, 0.0))


def observe_orbit(beam, q, v, a, tau, omega: float) -> np.ndarray:
    """The :data:`ORBIT_OBSERVABLES` on a periodic orbit, (1, n_t): the recovered tip
    rotation of :func:`tip_rotation_from_moments`."""
    return tip_rotation_from_moments(beam, q, v, a, tau, omega)[None, :]


def kelvin_voigt_periodic(rhs: np.ndarray, omega: float, eta_d: float) -> np.ndarray:
    """The periodic solution p of p + eta_d dp/dtau = rhs (Eq. R2), from samples of rhs
    at equispaced phases of one period of fundamental frequency omega: harmonic k is
    divided by 1 + i k omega eta_d."""
    spectrum = np.fft.rfft(rhs)
    k = np.arange(spectrum.size)
    return np.fft.irfft(spectrum / (1.0 + 1j * k * omega * eta_d), n=rhs.size)
