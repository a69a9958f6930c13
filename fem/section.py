"""Section and material of the beam in the dimensionless form of Eq. (9).

With EI = 1, m = 1 and L = 1: EA = 12 (L/h)^2, GA_s = k EA / (2 (1 + nu)) (the
rectangular section; nu = 0.3 and k = 5/6 are not in the paper), rho I = J_d, Kelvin-Voigt
coefficient eta_d on every strain rate (Eq. 6).
"""

from __future__ import annotations

from dataclasses import dataclass

from physics.case import Case


@dataclass(frozen=True)
class Section:
    EA: float
    GA_s: float
    EI: float
    rho_I: float
    eta_d: float

    @classmethod
    def from_case(cls, case: Case) -> "Section":
        return cls(
            EA=case.axial_stiffness,
            GA_s=case.shear_stiffness,
            EI=1.0,
            rho_I=case.J_d,
            eta_d=case.eta_d,
        )
