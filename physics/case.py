"""The physical case: the dimensionless groups of the paper's Eq. (9), frozen and validated.

SI quantities appear only in :meth:`Case.from_si` and in :class:`SIData`; everything a
model or solver sees is dimensionless (tau = t / T0, lengths over L).

The body acceleration. In the frame of the clamp every material point (beam and tip mass)
feels one uniform acceleration field, gravity plus minus the base acceleration. With the
beam's axis e_x at the angle ``gravity_angle`` (theta) from the upward vertical, which is
cos(theta) e_x + sin(theta) e_z in the beam's frame (theta = pi/2: z points up and a
horizontal beam sags towards w < 0), and the base displacement along
(a_x e_x + a_z e_z) sin(Omega tau) / Omega^2, the load per unit mass is -(G_x, G_z) with

    G_x(tau) = Gamma_g cos(theta) - a_x sin(Omega tau) = Gamma_eff(tau),           (B1)
    G_z(tau) = Gamma_g sin(theta) - a_z sin(Omega tau),

G_x being the paper's effective gravity of Eq. (10) (theta = 0, a_z = 0).
"""

from __future__ import annotations

import copy
import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

from physics.errors import BadInput

SQRT2 = math.sqrt(2.0)


@dataclass(frozen=True)
class SIData:
    """Table 1 of the paper plus the tip mass and g, in SI units (suffix ``_si``).

    Parameters
    ----------
    E_si, rho_si : Young's modulus [Pa] and density [kg/m^3].
    h_si, b_si, L_si : thickness, width and length [m].
    M_tip_si : tip mass [kg]; g_si : gravity [m/s^2].

    The section (A, I), the mass per length m, EI and the time unit T0 = L^2 sqrt(m / EI)
    of Eq. (9) are properties.
    """

    E_si: float = 200e9
    rho_si: float = 7880.0
    h_si: float = 0.0762e-3
    b_si: float = 4.95e-3
    L_si: float = 72e-3
    M_tip_si: float = 0.122e-3
    g_si: float = 9.81

    @property
    def A_si(self) -> float:
        return self.b_si * self.h_si

    @property
    def I_si(self) -> float:
        return self.b_si * self.h_si**3 / 12.0

    @property
    def m_si(self) -> float:
        return self.rho_si * self.A_si

    @property
    def EI_si(self) -> float:
        return self.E_si * self.I_si

    @property
    def T0_si(self) -> float:
        """T0 = L^2 sqrt(m / EI) (Eq. 9)."""
        return self.L_si**2 * math.sqrt(self.m_si / self.EI_si)


def _check(
    name: str,
    value,
    low: float | None = None,
    high: float | None = None,
    low_open: bool = False,
    high_open: bool = False,
) -> None:
    """Raise BadInput naming ``name`` and its allowed range unless ``value`` fits."""
    lo = "(" if low_open else "["
    hi = ")" if high_open else "]"
    allowed = f"{lo}{'-inf' if low is None else low}, {'inf' if high is None else high}{hi}"
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise BadInput(f"{name} must be a finite number in {allowed}, got {value!r}")
    if low is not None and (value < low or (low_open and value == low)):
        raise BadInput(f"{name} must lie in {allowed}, got {value!r}")
    if high is not None and (value > high or (high_open and value == high)):
        raise BadInput(f"{name} must lie in {allowed}, got {value!r}")


@dataclass(frozen=True)
class Case:
    """Dimensionless description of one excited cantilever (paper Eq. 9 and Eq. 10).

    Parameters
    ----------
    Gamma : m g L^3 / EI, the dimensionless weight; also the dimensionless 1 g used to
        convert RMS levels, whether or not gravity acts.
    tip_mass_ratio : M / (m L), tip mass over beam mass (the paper's gamma; the command
        line and study files also take it as ``gamma``, :data:`PAPER_SYMBOLS`).
    J_d : rho I / (m L^2), rotary inertia of the section.
    c_d : c L^4 / (EI T0), linear viscous damping (beam only).
    eta_d : eta / (E T0), Kelvin-Voigt material damping.
    a_x : x0 w^2 T0^2 / L, peak axial base acceleration.
    Omega : w T0, excitation frequency.
    gravity : when False, the static weight is removed (Gamma_eff = -a_x sin(Omega tau)).
    a_z : z0 w^2 T0^2 / L, peak transverse base acceleration (in the units of a_x; an RMS
        level of L g is a_z = sqrt(2) L Gamma).
    gravity_angle : theta [rad] in [-pi, pi], the beam's axis from the upward vertical: 0
        upright (the paper), pi/2 horizontal, pi hanging (Eq. B1).
    slenderness : L / h, sets the axial and shear stiffness of the finite-element model.
    nu, k_shear : Poisson's ratio and shear correction factor (not in the paper: 0.3, 5/6).
    """

    Gamma: float = 0.298
    tip_mass_ratio: float = 0.570
    J_d: float = 2.5e-12
    c_d: float = 0.034
    eta_d: float = 0.0023
    a_x: float = 0.0
    Omega: float = 3.65
    gravity: bool = True
    slenderness: float = 72e-3 / 0.0762e-3
    nu: float = 0.3
    k_shear: float = 5.0 / 6.0
    a_z: float = 0.0
    gravity_angle: float = 0.0
    si: SIData | None = field(default=None, compare=False)

    def __post_init__(self) -> None:
        _check("Gamma", self.Gamma, 0.0)
        _check("tip_mass_ratio", self.tip_mass_ratio, 0.0)
        _check("J_d", self.J_d, 0.0)
        _check("c_d", self.c_d, 0.0)
        _check("eta_d", self.eta_d, 0.0)
        _check("a_x", self.a_x, 0.0)
        _check("Omega", self.Omega, 0.0, low_open=True)
        _check("slenderness", self.slenderness, 1.0, low_open=True)
        _check("nu", self.nu, -1.0, 0.5, low_open=True, high_open=True)
        _check("k_shear", self.k_shear, 0.0, 1.0, low_open=True)
        _check("a_z", self.a_z, 0.0)
        _check("gravity_angle", self.gravity_angle, -math.pi, math.pi)
        if not isinstance(self.gravity, bool):
            raise BadInput(f"gravity must be True or False, got {self.gravity!r}")

    # --- construction -------------------------------------------------------------
    @classmethod
    def paper(cls, level: float | None = None, a_x: float | None = None, **changes) -> "Case":
        """The paper's simulation values (its Table 1, rounded).

        Parameters
        ----------
        level : RMS base acceleration in g (a_x = sqrt(2) level Gamma), or
        a_x : the peak base acceleration itself (not both; neither: a_x = 0).
        **changes : other fields (for example ``gravity=False``, ``Omega=3.7``,
            ``a_z=0.01``, ``gravity_angle=math.pi / 2``) and ``direction`` of
            :meth:`with_excitation`.

        Examples
        --------
        >>> round(Case.paper(level=0.20).a_x, 6)
        0.084287
        """
        direction = changes.pop("direction", None)
        case = cls(**changes)
        return case.with_excitation(level=level, a_x=a_x, direction=direction)

    @classmethod
    def from_si(
        cls,
        si: SIData | None = None,
        *,
        c_d: float = 0.034,
        eta_d: float = 0.0023,
        level: float | None = None,
        a_x: float | None = None,
        **changes,
    ) -> "Case":
        """Groups computed from SI data (Table 1, tip mass, g) by Eq. (9).

        The paper gives its damping only in dimensionless form, so ``c_d`` and ``eta_d``
        are taken as given. J_d = rho I / (m L^2) = h^2 / (12 L^2) here is about 9.3e-8,
        not the paper's 2.5e-12 (both negligible).
        """
        si = si or SIData()
        direction = changes.pop("direction", None)
        groups: dict = dict(
            Gamma=si.m_si * si.g_si * si.L_si**3 / si.EI_si,
            tip_mass_ratio=si.M_tip_si / (si.m_si * si.L_si),
            J_d=si.rho_si * si.I_si / (si.m_si * si.L_si**2),
            c_d=c_d,
            eta_d=eta_d,
            slenderness=si.L_si / si.h_si,
            si=si,
        )
        groups.update(changes)
        return cls(**groups).with_excitation(level=level, a_x=a_x, direction=direction)

    def with_excitation(
        self, level: float | None = None, a_x: float | None = None, direction: float | None = None
    ) -> "Case":
        """A copy excited at RMS ``level`` in g or at the axial amplitude ``a_x`` (not
        both; neither: unchanged).

        Parameters
        ----------
        level : RMS base acceleration in g along ``direction``: its peak sqrt(2) level
            Gamma splits into a_x = A cos(direction), a_z = A sin(direction).
        a_x : the axial amplitude itself (a_z unchanged).
        direction : angle [rad] in [0, pi/2] of the base motion from the beam's axis (0
            axial, pi/2 transverse); default the case's own (:attr:`excitation_angle`).

        Examples
        --------
        >>> round(Case.paper().with_excitation(level=0.05, direction=math.pi / 2).a_z, 6)
        0.021072
        """
        if level is not None and a_x is not None:
            raise BadInput("give either level or a_x, not both")
        if direction is not None:
            _check("direction", direction, 0.0, 0.5 * math.pi)
        if level is not None:
            _check("level", level, 0.0)
            cos, sin = quarter_turn_cos_sin(
                self.excitation_angle if direction is None else direction
            )
            amplitude = SQRT2 * level * self.Gamma
            return self.replace(a_x=amplitude * cos, a_z=amplitude * sin)
        if a_x is not None:
            return self.replace(a_x=a_x)
        return self

    def replace(self, **changes) -> "Case":
        """A validated copy with the named fields changed (ValueError for unknown ones)."""
        unknown = set(changes) - {f.name for f in dataclasses.fields(self)}
        if unknown:
            raise BadInput(
                f"unknown case field(s) {sorted(unknown)}; known: "
                f"{[f.name for f in dataclasses.fields(self)]}"
            )
        return dataclasses.replace(self, **changes)

    # --- derived quantities -------------------------------------------------------
    @property
    def Gamma_g(self) -> float:
        """The weight, Gamma, whatever its direction (0 without gravity)."""
        return self.Gamma if self.gravity else 0.0

    @property
    def static_gravity(self) -> tuple[float, float]:
        """(G_x, G_z) of Eq. (B1) without the base motion: Gamma_g (cos theta, sin theta)."""
        cos, sin = quarter_turn_cos_sin(self.gravity_angle)
        return self.Gamma_g * cos, self.Gamma_g * sin

    def Gamma_eff(self, tau: float) -> float:
        """Gamma_eff(tau) = Gamma_g cos(theta) - a_x sin(Omega tau), the axial component
        G_x of the body acceleration (Eq. B1; Eq. 10 upright): gravity plus base
        acceleration in the clamp frame, acting on beam and tip mass."""
        return self.static_gravity[0] - self.a_x * math.sin(self.Omega * tau)

    def Gamma_eff_z(self, tau: float) -> float:
        """G_z(tau) = Gamma_g sin(theta) - a_z sin(Omega tau), the transverse component of
        the body acceleration (Eq. B1)."""
        return self.static_gravity[1] - self.a_z * math.sin(self.Omega * tau)

    def body_acceleration(self, tau) -> tuple:
        """(G_x, G_z)(tau) of Eq. (B1) at an array of times ``tau`` (units of T0): the
        vectorised :meth:`Gamma_eff` and :meth:`Gamma_eff_z`, for the sample loops of
        harmonic balance."""
        sin = np.sin(self.Omega * np.asarray(tau, dtype=float))
        G_x, G_z = self.static_gravity
        return G_x - self.a_x * sin, G_z - self.a_z * sin

    @property
    def straight(self) -> bool:
        """Whether the straight beam q = 0 is a solution at every tau: no transverse body
        acceleration (a_z = 0, the weight along the axis or none). Its excitation is then
        purely parametric; otherwise the beam is forced (:attr:`excitation`)."""
        return self.a_z == 0.0 and self.static_gravity[1] == 0.0

    @property
    def excitation(self) -> str:
        """ "parametric" (:attr:`straight`: the period-2 response of a tongue near 2 omega_1)
        or "forced" (a transverse body acceleration: the period-1 primary resonance near
        omega_1)."""
        return "parametric" if self.straight else "forced"

    @property
    def excitation_angle(self) -> float:
        """The base motion's angle from the beam's axis, atan2(a_z, a_x) (0 without one)."""
        return math.atan2(self.a_z, self.a_x)

    @property
    def level_g_rms(self) -> float:
        """RMS base acceleration in g, hypot(a_x, a_z) / (sqrt(2) Gamma)."""
        return math.hypot(self.a_x, self.a_z) / (SQRT2 * self.Gamma) if self.Gamma > 0 else math.nan

    @property
    def forcing_period(self) -> float:
        return 2.0 * math.pi / self.Omega

    @property
    def axial_stiffness(self) -> float:
        """EA L^2 / EI = 12 (L/h)^2 for a rectangular section."""
        return 12.0 * self.slenderness**2

    @property
    def shear_stiffness(self) -> float:
        """k G A L^2 / EI with G = E / (2 (1 + nu))."""
        return self.k_shear * self.axial_stiffness / (2.0 * (1.0 + self.nu))

    def to_dict(self) -> dict:
        """The fields, the RMS level and the SI data (with T0) as a JSON-ready dict; the
        fields of :data:`DIRECTION_FIELDS` only where they differ from the paper's upright,
        axially shaken beam (so that its records read as before they existed)."""
        out = {
            f.name: getattr(self, f.name)
            for f in dataclasses.fields(self)
            if f.name != "si" and not (f.name in DIRECTION_FIELDS and getattr(self, f.name) == 0.0)
        }
        out["level_g_rms"] = self.level_g_rms
        if self.si is not None:
            out["si"] = dataclasses.asdict(self.si)
            out["si"]["T0_si"] = self.si.T0_si
        return out


#: The paper's symbol (Eq. 9) of each field whose name spells it out: the command line and
#: study files take either (:func:`field_name`).
PAPER_SYMBOLS = {"gamma": "tip_mass_ratio"}


def field_name(name: str) -> str:
    """The Case field a command-line or study-file name stands for."""
    return PAPER_SYMBOLS.get(name, name)


#: The Case fields that set only the base excitation (Eq. B1): no model precomputes
#: anything from them.
FORCING_FIELDS = frozenset({"Omega", "a_x", "a_z"})
#: The fields of the body acceleration's direction (Eq. B1), zero for the paper's beam.
DIRECTION_FIELDS = ("a_z", "gravity_angle")


def quarter_turn_cos_sin(angle: float) -> tuple[float, float]:
    """(cos, sin) of ``angle`` [rad], exact at the multiples of pi/2 (math.cos(pi/2) is
    6e-17: a horizontal beam's weight then has no axial component at all)."""
    quarter = angle / (0.5 * math.pi)
    if abs(quarter - round(quarter)) < 1e-15:
        return ((1.0, 0.0), (0.0, 1.0), (-1.0, 0.0), (0.0, -1.0))[round(quarter) % 4]
    return math.cos(angle), math.sin(angle)


def with_forcing(model, changes: dict, rebuild):
    """``model`` for its case with the fields ``changes`` replaced: when they are all
    FORCING_FIELDS a shallow copy sharing every precomputed array (a continuation in Omega
    builds a model per trial point: 10 ms each for the FE model of 3 elements of order 4,
    29 % of its threshold's tongue), else ``rebuild(case)``."""
    case = model.params.replace(**changes)
    if changes.keys() <= FORCING_FIELDS:
        new = copy.copy(model)
        new.params = case
        return new
    return rebuild(case)
