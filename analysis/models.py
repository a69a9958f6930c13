"""Build either model from one description, so every command treats them alike."""

from __future__ import annotations

from dataclasses import dataclass

from physics.case import Case
from physics.errors import BadInput

MODELS = ("modal", "fem")
ELEMENTS = ("reissner", "corotational")
#: Order of the Simo-Reissner element when none is given.
DEFAULT_ORDER = 4


@dataclass(frozen=True)
class ModelSpec:
    """Which model and at what resolution.

    Parameters
    ----------
    model : "modal" or "fem".
    N : modal Galerkin modes (1 to 20).
    n_quad : quadrature nodes of the modal model (None: default).
    n_el, element, grading, order : finite-element mesh size, formulation, grading
        and polynomial order (fem.elements.reissner; None: DEFAULT_ORDER for
        Simo-Reissner, 1 for the two-node corotational element, resolved on
        construction). The default FE model, 4 elements of order 4 (48 unknowns), has the
        fold values of the 0.20 g branch within 5e-7 of the mesh limit at the same H
        (the FE refinement tables of the report).
    mixed : harmonic balance of the FE model in the mixed form (resultants of the stiff
        strains as unknowns, fem.model.FEBeam ``mixed``); time integration and shooting
        always use the displacement form (same solutions, fewer unknowns).
    centreline_harmonics : FE harmonic balance: harmonics of the centreline and the
        resultants over those of the rotation (fem.model.FEBeam; None: its default,
        CENTRELINE_HARMONICS = 1.5).

    Examples
    --------
    >>> from physics import Case
    >>> ModelSpec("fem", n_el=8, order=1).build(Case.paper()).n_dof
    24
    """

    model: str = "modal"
    N: int = 6
    n_quad: int | None = None
    n_el: int = 4
    element: str = "reissner"
    grading: float = 1.0
    order: int = None  # type: ignore[assignment]  # None: the element's default
    mixed: bool = True
    centreline_harmonics: float | None = None

    def __post_init__(self):
        if self.model not in MODELS:
            raise BadInput(f"model must be one of {MODELS}, got {self.model!r}")
        if self.model == "fem" and self.element not in ELEMENTS:
            raise BadInput(f"element must be one of {ELEMENTS}, got {self.element!r}")
        if self.order is None:
            object.__setattr__(self, "order", DEFAULT_ORDER if self.element == "reissner" else 1)

    def build(self, case: Case, harmonic_balance: bool = False):
        """The model at ``case``; for ``harmonic_balance`` the FE model in its
        harmonic-balance form (mixed unless ``mixed`` is False)."""
        if self.model == "modal":
            from modal_model.model import ModalBeam

            return ModalBeam(case, self.N, self.n_quad)
        from fem.model import FEBeam

        layout: dict = (
            {}
            if self.centreline_harmonics is None
            else {"centreline_harmonics": self.centreline_harmonics}
        )
        return FEBeam(
            case,
            n_el=self.n_el,
            element=self.element,
            grading=self.grading,
            order=self.order,
            mixed=harmonic_balance and self.mixed,
            **layout,
        )

    @property
    def methods(self) -> tuple[str, ...]:
        """The frequency-response methods of this model (analysis.response): shooting and
        harmonic balance for the modal model, harmonic balance for the FE model (its stiff
        axial and shear modes make shooting's implicit steps costly). The first is the
        convergence studies' default (verification.quantities), whose modal axis is
        shooting's time step."""
        return ("shooting", "hb") if self.model == "modal" else ("hb",)

    @property
    def default_method(self) -> str:
        """The method of :func:`analysis.response.model_response`, ``beamcheck frc`` and
        ``beamcheck curve`` when none is given: harmonic balance, for both models. For the
        modal model at its default harmonics (analysis.response.MODAL_HARMONICS) it is
        closer to the exact orbit than shooting at its default step (the 0.20 g fold
        within 1e-11 in Omega and 2e-9 in the tip values of shooting's converged limit,
        where shooting's default is 1.4e-7 and 1e-6 off) and several times faster."""
        return "hb"

    @property
    def default_integrator(self) -> tuple[str, float]:
        """(method, rho_inf): Newmark for the modal model; generalized-alpha with slight
        dissipation for the FE model, whose nearly massless, shear-stiff rotations make the
        undamped trapezoidal rule need 7-21 Newton iterations per step (3 with rho_inf = 0.95)."""
        return ("newmark", 1.0) if self.model == "modal" else ("generalized-alpha", 0.95)

    def to_dict(self) -> dict:
        if self.model == "modal":
            return {"model": "modal", "N": self.N, "n_quad": self.n_quad}
        return {
            "model": "fem",
            "n_el": self.n_el,
            "element": self.element,
            "grading": self.grading,
            "order": self.order,
            "mixed": self.mixed,
            "centreline_harmonics": self.centreline_harmonics,
            "n_unknowns": 3 * self.n_el * self.order,
        }

    def label(self) -> str:
        if self.model == "modal":
            return f"modal N={self.N}"
        order = f" p={self.order}" if self.order != 1 else ""
        return f"FE {self.element} {self.n_el} el.{order}"


def initial_state(system, w_tip: float):
    """The static equilibrium plus a first-mode lateral perturbation, at rest, for either
    model.

    The modal model builds it itself (``ModalBeam.initial_state``); the FE beam's needs
    its static and modal analyses (:func:`fem.states.initial_state`).

    Parameters
    ----------
    system : ModalBeam or FEBeam.
    w_tip : the tip deflection of the perturbation, over L.

    Returns
    -------
    q0, v0 : ndarray (n_dof,) each; v0 = 0.
    """
    if hasattr(system, "initial_state"):
        return system.initial_state(w_tip)
    from fem.model import FEBeam
    from fem.states import initial_state as fe_initial_state

    if not isinstance(system, FEBeam):
        raise BadInput(f"no initial state for {type(system).__name__}: give q0 and v0")
    return fe_initial_state(system, w_tip)
