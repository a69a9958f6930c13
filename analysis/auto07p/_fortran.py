"""The Fortran 90 text of the AUTO-07p equations file of the modal model.

The module ``modal_beam`` holds the basis and quadrature of one :class:`ModalBeam` as data
(written with 17 significant digits, so the numbers are the model's to the last bit) and
evaluates the residual of Eq. (11) in its Lagrangian form exactly as modal_model._kernels
does (same notation: P = Phi at the nodes, C the cumulative integration matrix, W the
Clenshaw-Curtis weights, G = C^T W C, W_mu = W + gamma e_tip e_tip^T):

  r(q, v, a) = P^T [cos psi C^T y_z - sin psi C^T y_x + J_d W psi_tt
                    - Gamma_eff W ((1 - S) + gamma) sin psi] + K (q + eta_d v)       (Eq. 11)
  y_x = W_mu x_tt + c_d W x_t,  y_z = W_mu z_tt + c_d W z_t                        (Eqs. 6, 7)

The ODE that AUTO continues is first order in U = (q, v, x, y): q' = v, v' = a with
a = -M(q)^-1 r(q, v, 0) (r is affine in a, M(q) = dr/da is symmetric positive definite,
Eq. K1 of modal_model._kernels, factorised by Cholesky), and the oscillator
x' = x + Omega y - x (x^2 + y^2), y' = -Omega x + y - y (x^2 + y^2), whose stable limit
cycle x = sin(Omega tau), y = cos(Omega tau) makes Gamma_eff = Gamma_g - a_x x autonomous.
Its derivatives are exact: da/dU = -M^-1 dr/dU at fixed a (Eqs. K2, K3), da/dp = -M^-1
dr/dp for the seven physical parameters.

The module is long because it writes one Fortran source: the model's right-hand side and its
exact derivatives, generated together so that they cannot drift apart.
"""

from __future__ import annotations

import string

import numpy as np

from physics.errors import BadInput

#: Values per line of a DATA statement (25 characters each: the lines stay under the
#: 132 characters of free-form Fortran).
_PER_LINE = 4

_TEMPLATE = string.Template(r"""! ${name}.f90: beamcheck's rotation-based modal model for AUTO-07p.
! Written by analysis.auto07p for N = ${n_modes} modes and ${n_quad} quadrature nodes.
!
! State U(1:N) = q, U(N+1:2N) = v = dq/dtau, U(2N+1:2N+2) = (x, y), the forcing oscillator
! (x = sin(Omega tau), y = cos(Omega tau) on its limit cycle); AUTO scales time by the
! period PAR(11). Parameters: PAR(1) Omega, PAR(2) a_x, PAR(3) Gamma_g (the static part
! of Gamma_eff), PAR(4) gamma, PAR(5) J_d, PAR(6) c_d, PAR(7) eta_d. Solution measures
! (PVLS): PAR(12) max |w_tip|, PAR(13) max u_tip, PAR(14) max |psi_tip| over the orbit.
! FUNC gives the exact DFDU and DFDP (JAC = 1).

MODULE modal_beam
  IMPLICIT NONE
  INTEGER, PARAMETER :: NM = ${n_modes}, NQ = ${n_quad}
  ! P(i, k) = Phi_k(S_i); CQ cumulative integration; GQ = CQ^T W CQ; WQ weights; SQ nodes;
  ! KD = beta_k^2 = int Phi_k'^2
  DOUBLE PRECISION, SAVE :: P(NQ, NM), CQ(NQ, NQ), GQ(NQ, NQ), WQ(NQ), SQ(NQ), KD(NM)
${data}
CONTAINS

  SUBROUTINE kinematics(q, v, a, s, c, psi_t, psi_tt, xz, tx, tz, gam, c_d)
    ! sin and cos of psi, psi_t, psi_tt at the nodes; xz = C (x_t, z_t, x_tt, z_tt
    ! integrands), Eq. (1) differentiated; tx, tz = C^T y_x, C^T y_z
    DOUBLE PRECISION, INTENT(IN) :: q(NM), v(NM), a(NM), gam, c_d
    DOUBLE PRECISION, INTENT(OUT) :: s(NQ), c(NQ), psi_t(NQ), psi_tt(NQ), xz(NQ, 4), &
         tx(NQ), tz(NQ)
    DOUBLE PRECISION :: psi(NQ), rates(NQ, 4), y(NQ, 2), wmu(NQ)
    psi = MATMUL(P, q)
    psi_t = MATMUL(P, v)
    psi_tt = MATMUL(P, a)
    s = SIN(psi)
    c = COS(psi)
    rates(:, 1) = -s * psi_t
    rates(:, 2) = c * psi_t
    rates(:, 3) = -s * psi_tt - c * psi_t**2
    rates(:, 4) = c * psi_tt - s * psi_t**2
    xz = MATMUL(CQ, rates)
    wmu = WQ
    wmu(NQ) = wmu(NQ) + gam
    y(:, 1) = wmu * xz(:, 3) + c_d * WQ * xz(:, 1)
    y(:, 2) = wmu * xz(:, 4) + c_d * WQ * xz(:, 2)
    tx = MATMUL(y(:, 1), CQ)
    tz = MATMUL(y(:, 2), CQ)
  END SUBROUTINE kinematics

  SUBROUTINE residual(q, v, a, par, geff, r, s, c, psi_t, psi_tt, xz, tx, tz)
    ! r(q, v, a) of Eq. (11) and the nodal quantities of kinematics
    DOUBLE PRECISION, INTENT(IN) :: q(NM), v(NM), a(NM), par(*), geff
    DOUBLE PRECISION, INTENT(OUT) :: r(NM), s(NQ), c(NQ), psi_t(NQ), psi_tt(NQ), &
         xz(NQ, 4), tx(NQ), tz(NQ)
    CALL kinematics(q, v, a, s, c, psi_t, psi_tt, xz, tx, tz, par(4), par(6))
    r = MATMUL(c * tz - s * tx + par(5) * WQ * psi_tt &
         - geff * WQ * (1.0D0 - SQ + par(4)) * s, P) + KD * (q + par(7) * v)
  END SUBROUTINE residual

  SUBROUTINE mass_matrix(s, c, par, m)
    ! M(q) = P^T [G_mu o cos(psi_i - psi_j) + diag(J_d W)] P                        (Eq. K1)
    DOUBLE PRECISION, INTENT(IN) :: s(NQ), c(NQ), par(*)
    DOUBLE PRECISION, INTENT(OUT) :: m(NM, NM)
    DOUBLE PRECISION :: mid(NQ, NQ)
    INTEGER :: i, j
    DO j = 1, NQ
       DO i = 1, NQ
          mid(i, j) = (GQ(i, j) + par(4) * CQ(NQ, i) * CQ(NQ, j)) * (c(i) * c(j) + s(i) * s(j))
       END DO
       mid(j, j) = mid(j, j) + par(5) * WQ(j)
    END DO
    m = MATMUL(TRANSPOSE(P), MATMUL(mid, P))
  END SUBROUTINE mass_matrix

  SUBROUTINE stiffness_damping(s, c, psi_t, psi_tt, tx, tz, par, geff, kq, cv)
    ! dr/dq and dr/dv at fixed a                                                   (Eqs. K2, K3)
    DOUBLE PRECISION, INTENT(IN) :: s(NQ), c(NQ), psi_t(NQ), psi_tt(NQ), tx(NQ), tz(NQ), &
         par(*), geff
    DOUBLE PRECISION, INTENT(OUT) :: kq(NM, NM), cv(NM, NM)
    DOUBLE PRECISION :: midk(NQ, NQ), midc(NQ, NQ), cij, sij, gm, g
    INTEGER :: i, j, k
    DO j = 1, NQ
       DO i = 1, NQ
          cij = c(i) * c(j) + s(i) * s(j)
          sij = s(i) * c(j) - c(i) * s(j)
          gm = GQ(i, j) + par(4) * CQ(NQ, i) * CQ(NQ, j)
          g = par(6) * GQ(i, j)
          midc(i, j) = 2.0D0 * gm * sij * psi_t(j) + g * cij
          midk(i, j) = gm * (sij * psi_tt(j) - cij * psi_t(j)**2) + g * sij * psi_t(j)
       END DO
       midk(j, j) = midk(j, j) - c(j) * tx(j) - s(j) * tz(j) &
            - geff * WQ(j) * (1.0D0 - SQ(j) + par(4)) * c(j)
    END DO
    kq = MATMUL(TRANSPOSE(P), MATMUL(midk, P))
    cv = MATMUL(TRANSPOSE(P), MATMUL(midc, P))
    DO k = 1, NM
       kq(k, k) = kq(k, k) + KD(k)
       cv(k, k) = cv(k, k) + par(7) * KD(k)
    END DO
  END SUBROUTINE stiffness_damping

  SUBROUTINE cholesky(m)
    ! In place: the lower triangle of m becomes L with L L^T = m
    DOUBLE PRECISION, INTENT(INOUT) :: m(NM, NM)
    INTEGER :: j
    DO j = 1, NM
       m(j, j) = SQRT(m(j, j) - DOT_PRODUCT(m(j, 1:j - 1), m(j, 1:j - 1)))
       m(j + 1:NM, j) = (m(j + 1:NM, j) - MATMUL(m(j + 1:NM, 1:j - 1), m(j, 1:j - 1))) / m(j, j)
    END DO
  END SUBROUTINE cholesky

  SUBROUTINE cholesky_solve(l, b, nrhs)
    ! b := (L L^T)^-1 b for the nrhs columns of b
    INTEGER, INTENT(IN) :: nrhs
    DOUBLE PRECISION, INTENT(IN) :: l(NM, NM)
    DOUBLE PRECISION, INTENT(INOUT) :: b(NM, nrhs)
    INTEGER :: i, k
    DO k = 1, nrhs
       DO i = 1, NM
          b(i, k) = (b(i, k) - DOT_PRODUCT(l(i, 1:i - 1), b(1:i - 1, k))) / l(i, i)
       END DO
       DO i = NM, 1, -1
          b(i, k) = (b(i, k) - DOT_PRODUCT(l(i + 1:NM, i), b(i + 1:NM, k))) / l(i, i)
       END DO
    END DO
  END SUBROUTINE cholesky_solve

  SUBROUTINE vector_field(u, par, ijac, f, dfdu, dfdp)
    ! f(U) and, for ijac >= 1, DFDU; for ijac = 2 also DFDP(:, 1:7)
    DOUBLE PRECISION, INTENT(IN) :: u(2 * NM + 2), par(*)
    INTEGER, INTENT(IN) :: ijac
    DOUBLE PRECISION, INTENT(OUT) :: f(2 * NM + 2)
    DOUBLE PRECISION, INTENT(INOUT) :: dfdu(2 * NM + 2, 2 * NM + 2), dfdp(2 * NM + 2, *)
    DOUBLE PRECISION :: a(NM), r(NM), l(NM, NM), kq(NM, NM), cv(NM, NM), rhs(NM, 2 * NM + 8)
    DOUBLE PRECISION :: s(NQ), c(NQ), psi_t(NQ), psi_tt(NQ), xz(NQ, 4), tx(NQ), tz(NQ)
    DOUBLE PRECISION :: g(NM), geff, x, y, ss
    INTEGER :: k, n1, n2
    x = u(2 * NM + 1)
    y = u(2 * NM + 2)
    ss = x * x + y * y
    geff = par(3) - par(2) * x                       ! Gamma_eff(tau), Eq. (10)
    a = 0.0D0
    CALL residual(u(1:NM), u(NM + 1:2 * NM), a, par, geff, r, s, c, psi_t, psi_tt, xz, tx, tz)
    CALL mass_matrix(s, c, par, l)
    CALL cholesky(l)
    a = -r
    CALL cholesky_solve(l, a, 1)
    f(1:NM) = u(NM + 1:2 * NM)
    f(NM + 1:2 * NM) = a
    f(2 * NM + 1) = x + par(1) * y - x * ss
    f(2 * NM + 2) = -par(1) * x + y - y * ss
    IF (ijac == 0) RETURN
    n1 = NM + 1
    n2 = 2 * NM
    ! the loads at the acceleration a itself (psi_tt = P a)
    CALL residual(u(1:NM), u(n1:n2), a, par, geff, r, s, c, psi_t, psi_tt, xz, tx, tz)
    CALL stiffness_damping(s, c, psi_t, psi_tt, tx, tz, par, geff, kq, cv)
    g = MATMUL(WQ * (1.0D0 - SQ + par(4)) * s, P)    ! -dr/dGamma_eff
    rhs(:, 1:NM) = kq
    rhs(:, n1:n2) = cv
    rhs(:, n2 + 1) = par(2) * g                      ! dr/dx = dr/dGamma_eff * (-a_x)
    rhs(:, n2 + 2) = 0.0D0                           ! d/dOmega
    rhs(:, n2 + 3) = g * x                           ! d/da_x
    rhs(:, n2 + 4) = -g                              ! d/dGamma_g
    rhs(:, n2 + 5) = MATMUL(CQ(NQ, :) * (c * xz(NQ, 4) - s * xz(NQ, 3)) &
         - WQ * s * geff, P)                         ! d/dgamma: tip mass and weight
    rhs(:, n2 + 6) = MATMUL(WQ * psi_tt, P)          ! d/dJ_d
    rhs(:, n2 + 7) = MATMUL(c * MATMUL(WQ * xz(:, 2), CQ) &
         - s * MATMUL(WQ * xz(:, 1), CQ), P)         ! d/dc_d
    rhs(:, n2 + 8) = KD * u(n1:n2)                   ! d/deta_d
    CALL cholesky_solve(l, rhs, 2 * NM + 8)
    dfdu = 0.0D0
    DO k = 1, NM
       dfdu(k, NM + k) = 1.0D0
    END DO
    dfdu(n1:n2, 1:n2 + 1) = -rhs(:, 1:n2 + 1)
    dfdu(n2 + 1, n2 + 1) = 1.0D0 - ss - 2.0D0 * x * x
    dfdu(n2 + 1, n2 + 2) = par(1) - 2.0D0 * x * y
    dfdu(n2 + 2, n2 + 1) = -par(1) - 2.0D0 * x * y
    dfdu(n2 + 2, n2 + 2) = 1.0D0 - ss - 2.0D0 * y * y
    IF (ijac == 1) RETURN
    dfdp(:, 1:7) = 0.0D0
    dfdp(n1:n2, 1:7) = -rhs(:, n2 + 2:n2 + 8)
    dfdp(n2 + 1, 1) = y
    dfdp(n2 + 2, 1) = -x
  END SUBROUTINE vector_field

  SUBROUTINE tip_values(q, vals)
    ! |w_tip|, u_tip, |psi_tip| of q (Eq. 1 at S = 1)
    DOUBLE PRECISION, INTENT(IN) :: q(NM)
    DOUBLE PRECISION, INTENT(OUT) :: vals(3)
    DOUBLE PRECISION :: psi(NQ)
    psi = MATMUL(P, q)
    vals(1) = ABS(DOT_PRODUCT(WQ, SIN(psi)))
    vals(2) = 1.0D0 - DOT_PRODUCT(WQ, COS(psi))
    vals(3) = ABS(psi(NQ))
  END SUBROUTINE tip_values

  DOUBLE PRECISION FUNCTION on_interval(ups, ncol, theta, m)
    ! tip value m of the collocation polynomial through ups(:, 0:ncol) (equally spaced
    ! in the interval) at the fraction theta of the interval
    INTEGER, INTENT(IN) :: ncol, m
    DOUBLE PRECISION, INTENT(IN) :: ups(NM, 0:ncol), theta
    DOUBLE PRECISION :: q(NM), basis, vals(3)
    INTEGER :: i, j
    q = 0.0D0
    DO i = 0, ncol
       basis = 1.0D0
       DO j = 0, ncol
          IF (j /= i) basis = basis * (theta * ncol - j) / (i - j)
       END DO
       q = q + basis * ups(:, i)
    END DO
    CALL tip_values(q, vals)
    on_interval = vals(m)
  END FUNCTION on_interval

  DOUBLE PRECISION FUNCTION interval_maximum(ups, ncol, m)
    ! the maximum of tip value m over one mesh interval: the best of 4 ncol + 1 samples,
    ! refined by golden-section search in the sample spacing either side of it
    INTEGER, INTENT(IN) :: ncol, m
    DOUBLE PRECISION, INTENT(IN) :: ups(NM, 0:ncol)
    DOUBLE PRECISION, PARAMETER :: ratio = 0.6180339887498949D0
    DOUBLE PRECISION :: h, lo, hi, t1, t2, f1, f2, best, value
    INTEGER :: i, it, ibest, nsample
    nsample = 4 * ncol
    h = 1.0D0 / nsample
    best = -HUGE(1.0D0)
    ibest = 0
    DO i = 0, nsample
       value = on_interval(ups, ncol, i * h, m)
       IF (value > best) THEN
          best = value
          ibest = i
       END IF
    END DO
    lo = MAX(0.0D0, (ibest - 1) * h)
    hi = MIN(1.0D0, (ibest + 1) * h)
    t1 = hi - ratio * (hi - lo)
    t2 = lo + ratio * (hi - lo)
    f1 = on_interval(ups, ncol, t1, m)
    f2 = on_interval(ups, ncol, t2, m)
    DO it = 1, 60
       IF (f1 > f2) THEN
          hi = t2
          t2 = t1
          f2 = f1
          t1 = hi - ratio * (hi - lo)
          f1 = on_interval(ups, ncol, t1, m)
       ELSE
          lo = t1
          t1 = t2
          f1 = f2
          t2 = lo + ratio * (hi - lo)
          f2 = on_interval(ups, ncol, t2, m)
       END IF
    END DO
    interval_maximum = MAX(best, f1, f2)
  END FUNCTION interval_maximum

  SUBROUTINE orbit_maxima(ups, ndx, ntst, ncol, maxima)
    ! max |w_tip|, max u_tip, max |psi_tip| over the periodic collocation solution
    ! ups(1:ndx, 0:ntst ncol): the largest stored sample locates the peak, the polynomial
    ! of each mesh interval touching it gives its value
    INTEGER, INTENT(IN) :: ndx, ntst, ncol
    DOUBLE PRECISION, INTENT(IN) :: ups(ndx, 0:ntst * ncol)
    DOUBLE PRECISION, INTENT(OUT) :: maxima(3)
    DOUBLE PRECISION :: samples(3, 0:ntst * ncol - 1)
    INTEGER :: k, m, kbest, j
    DO k = 0, ntst * ncol - 1
       CALL tip_values(ups(1:NM, k), samples(:, k))
    END DO
    DO m = 1, 3
       kbest = MAXLOC(samples(m, :), 1) - 1
       j = kbest / ncol
       maxima(m) = interval_maximum(ups(1:NM, j * ncol:(j + 1) * ncol), ncol, m)
       IF (MOD(kbest, ncol) == 0) THEN             ! a mesh point: the interval before it too
          j = MODULO(j - 1, ntst)
          maxima(m) = MAX(maxima(m), &
               interval_maximum(ups(1:NM, j * ncol:(j + 1) * ncol), ncol, m))
       END IF
    END DO
  END SUBROUTINE orbit_maxima

END MODULE modal_beam

SUBROUTINE FUNC(NDIM, U, ICP, PAR, IJAC, F, DFDU, DFDP)
  USE modal_beam, ONLY: vector_field
  IMPLICIT NONE
  INTEGER, INTENT(IN) :: NDIM, ICP(*), IJAC
  DOUBLE PRECISION, INTENT(IN) :: U(NDIM), PAR(*)
  DOUBLE PRECISION, INTENT(OUT) :: F(NDIM)
  DOUBLE PRECISION, INTENT(INOUT) :: DFDU(NDIM, NDIM), DFDP(NDIM, *)
  CALL vector_field(U, PAR, IJAC, F, DFDU, DFDP)
END SUBROUTINE FUNC

SUBROUTINE STPNT(NDIM, U, PAR, T)
  ! the straight beam, q = v = 0, on the oscillator's limit cycle at Omega = PAR(1)
  USE modal_beam, ONLY: NM
  IMPLICIT NONE
  INTEGER, INTENT(IN) :: NDIM
  DOUBLE PRECISION, INTENT(INOUT) :: U(NDIM), PAR(*)
  DOUBLE PRECISION, INTENT(IN) :: T
  DOUBLE PRECISION, PARAMETER :: TWO_PI = 6.283185307179586D0
  PAR(1:7) = (/ ${parameters} /)
  PAR(11) = TWO_PI / PAR(1)
  PAR(12:14) = 0.0D0
  U = 0.0D0
  U(2 * NM + 1) = SIN(TWO_PI * T)
  U(2 * NM + 2) = COS(TWO_PI * T)
END SUBROUTINE STPNT

SUBROUTINE PVLS(NDIM, U, PAR)
  USE modal_beam, ONLY: orbit_maxima
  IMPLICIT NONE
  INTEGER, INTENT(IN) :: NDIM
  DOUBLE PRECISION, INTENT(IN) :: U(NDIM)
  DOUBLE PRECISION, INTENT(INOUT) :: PAR(*)
  DOUBLE PRECISION, EXTERNAL :: GETP
  CALL orbit_maxima(U, NINT(GETP('NDX', 0, U)), NINT(GETP('NTST', 0, U)), &
       NINT(GETP('NCOL', 0, U)), PAR(12:14))
END SUBROUTINE PVLS

SUBROUTINE BCND
END SUBROUTINE BCND

SUBROUTINE ICND
END SUBROUTINE ICND

SUBROUTINE FOPT
END SUBROUTINE FOPT
""")


def _number(value: float) -> str:
    """A double-precision literal that reads back as the same float (17 digits)."""
    return f"{value:.16e}".replace("e", "D")


def _data(name: str, array: np.ndarray) -> str:
    """DATA statements of a 1-D or 2-D array, one per column (a statement stays well
    under the 255 continuation lines of the standard)."""
    array = np.asarray(array, dtype=float)
    columns = (
        [(name, array)]
        if array.ndim == 1
        else [(f"{name}(:, {j + 1})", array[:, j]) for j in range(array.shape[1])]
    )
    out = []
    for target, values in columns:
        numbers = [_number(v) for v in values]
        lines = [", ".join(numbers[i : i + _PER_LINE]) for i in range(0, len(numbers), _PER_LINE)]
        out.append(f"  DATA {target} / &\n       " + ", &\n       ".join(lines) + " /")
    return "\n".join(out)


def fortran_source(beam, name: str, Omega: float) -> str:
    """The equations file of ``beam`` (a ModalBeam); STPNT starts at ``Omega``."""
    case = beam.params
    if not case.straight:
        raise BadInput(
            "the AUTO-07p equations are those of the axially excited beam (a_z = 0, "
            "the weight along the axis): this case has a transverse body acceleration"
        )
    data = "\n".join(
        [
            _data("P", beam.P),
            _data("CQ", beam.C),
            _data("GQ", beam._G),
            _data("WQ", beam.w),
            _data("SQ", beam.S),
            _data("KD", beam.K_diag),
        ]
    )
    parameters = [
        Omega,
        case.a_x,
        case.static_gravity[0],
        case.tip_mass_ratio,
        case.J_d,
        case.c_d,
        case.eta_d,
    ]
    return _TEMPLATE.substitute(
        name=name,
        n_modes=beam.n_dof,
        n_quad=beam.n_quad,
        data=data,
        parameters=", &\n       ".join(_number(v) for v in parameters),
    )
