"""The cross-check's compared quantities, tolerances and default resolutions, per
configuration: the paper's parametric one (the upright beam shaken along its axis: the
tongue and its period-2 branch) and the forced ones (a transverse body acceleration: the
period-1 primary resonance near omega_1, and the static sag of a beam held across the
vertical)."""

from __future__ import annotations

from dataclasses import dataclass

from verification.verdicts import CROSSCHECK_TOLERANCE

#: The compared quantities (row names, as in the studies).
QUANTITY_NAMES = (
    "omega1",
    "omega1_no_gravity",
    "threshold",
    "pd_low",
    "pd_high",
    "fold_Omega",
    "fold_w",
    "fold_psi",
    "fold_u",
    "peak_w",
    "peak_psi",
    "peak_u",
)
#: Quantities of the branch (they carry the harmonic-balance H-error).
BRANCH_NAMES = QUANTITY_NAMES[5:]
#: Rows that depend neither on H nor on the level (a_x): their own task per mesh, beside
#: the branch's (so the mesh's two tasks run in parallel), shared by every level and H.
LINEAR_NAMES = QUANTITY_NAMES[:3]
#: The static tip values of a sagged beam (forced configurations with the weight across
#: the axis), and the linear rows of every forced configuration.
STATIC_NAMES = ("static_w", "static_psi", "static_u")
FORCED_LINEAR_NAMES = ("omega1", "omega1_no_gravity")
#: Relative tolerance of each row (verification.verdicts).
TOLERANCE = {name: CROSSCHECK_TOLERANCE[name] for name in QUANTITY_NAMES + STATIC_NAMES}


def quantity_names(case) -> tuple:
    """The rows of ``case``'s configuration: QUANTITY_NAMES for a parametric case; for a
    forced one omega_1 (about the equilibrium) with and without gravity, the static tip
    values where the beam sags, and the branch rows (the fold of the peak and the
    peaks; no tongue)."""
    if case.excitation == "parametric":
        return QUANTITY_NAMES
    sag = STATIC_NAMES if case.static_gravity[1] != 0.0 else ()
    return FORCED_LINEAR_NAMES + sag + BRANCH_NAMES


#: Modal N-sequence: even N only (with gravity the error of omega_1 alternates between
#: odd and even N, verification.convergence), up to the basis limit 20.
MODAL_N = (6, 8, 10, 12, 14, 16, 18, 20)


#: Harmonics of the modal branch, and of the check of its H-error at the finest N.
MODAL_HARMONICS = 40


MODAL_HARMONICS_CHECK = 50


#: Default FE sequence: 3 and 4 elements of order 4 (the default FE model is the finer),
#: H = 30 in the rotation with the centreline at 1.5 H (fem.model harmonics_per_dof): the
#: fold values of 3 and 4 elements differ by at most 5e-6, those of H = 30 and 40 by at
#: most 1.2e-5 (the report's FE refinement tables).
FE_ELEMENTS = (3, 4)
FE_ORDER = 4
FE_HARMONICS = 30


#: H of the FE H-error check (0 or None: not run, and the branch rows of the FE side stay
#: unresolved): the fold and the peaks of every FE branch again with this H
#: (:func:`h_check_values`: a fraction of the whole H = 40 branch, which takes ~6 CPU
#: minutes at 4 elements of order 4).
FE_HARMONICS_CHECK = 40


#: Stiffness factor k of the FE extensibility check (0 or None: not run, and the FE side
#: keeps its finite axial and shear stiffness): every quantity again on the finest mesh
#: with EA and GA_s times k (slenderness times sqrt(k)), which the FE side's values are
#: extrapolated from, linearly in 1/EA, to the inextensible limit (:func:`add_extensibility`;
#: at 0.20 g the FE-minus-modal differences shrink ten- to fifteen-fold from EA to 10 EA,
#: the docs' cross-check page).
FE_STIFFNESS_CHECK = 10.0


#: Suffix of the H-check values of the branch rows (``fold_Omega_hcheck``, ...).
HCHECK = "_hcheck"


#: The FE threshold (:func:`fem_threshold`): the tongue over these levels (g RMS), with
#: H = 6 (the straight solution converges in H at once: H = 6, 10, 14 give the same
#: minimum to 1e-12). The minimum lies at 0.123 g with gravity and 0.130 g without (modal
#: N = 6); 0.12-0.15 g gives the 0.12-0.20 g minimum to 6e-14 at 3 elements, on a
#: shorter curve.
FE_THRESHOLD_LEVELS = (0.12, 0.15)


FE_THRESHOLD_HARMONICS = 6


#: Modal registry quantity (and dict key) of each row: the tip-rotation rows take the tip
#: rotation recovered from the moment balance (modal_model.recovery), which converges in N
#: like the integrals (order 3) where the series value at the tip converges at order 1.7-2.
_MODAL_SOURCE = {name: (name, None) for name in QUANTITY_NAMES + STATIC_NAMES} | {
    "threshold": ("threshold", "a_x"),
    "fold_psi": ("fold_psi_balance", None),
    "peak_psi": ("peak_psi_balance", None),
    "static_psi": ("static_psi_balance", None),
}


@dataclass(frozen=True)
class Resolutions:
    """The default level and resolutions of a configuration's cross-check (the defaults of
    ``beamcheck crosscheck`` and of :func:`verification.crosscheck.run`).

    level : RMS base acceleration (g) along the case's excitation direction.
    modal_N, modal_n_harmonics, modal_n_harmonics_check : the modal N-sequence, its H and
        the H of its H-error check at the finest N.
    fem_n_el, fem_order, fem_n_harmonics, fem_n_harmonics_check : the FE mesh sequence of
        order-p elements, its H and the H of the check on the finest mesh.
    fem_stiffness_check : the factor k of the extensibility check, on the mesh
        ``fem_stiffness_n_el`` (None: the finest).
    fem_checked_n_el : coarser meshes that carry the H-check too (its value is read on
        the finest): refinement keeps it on the finest mesh it raises from, so that the
        points computed there are found in the cache again.
    """

    level: float
    modal_N: tuple
    modal_n_harmonics: int
    modal_n_harmonics_check: int | None
    fem_n_el: tuple
    fem_order: int
    fem_n_harmonics: int
    fem_n_harmonics_check: int | None
    fem_stiffness_check: float | None
    fem_stiffness_n_el: int | None = None
    fem_checked_n_el: tuple = ()


#: The paper's configuration at 0.20 g, resolved as the module constants above say.
PARAMETRIC = Resolutions(
    0.20,
    MODAL_N,
    MODAL_HARMONICS,
    MODAL_HARMONICS_CHECK,
    FE_ELEMENTS,
    FE_ORDER,
    FE_HARMONICS,
    FE_HARMONICS_CHECK,
    FE_STIFFNESS_CHECK,
)
#: The forced configurations at 0.06 g transverse (upright and horizontal: the tip rotation
#: at the peak's fold 1.14 and 1.17 rad). The period-1 orbit carries harmonics of Omega,
#: not of Omega / 2: H = 10 leaves the fold's tip values 5e-6 from H = 14 (whose own error,
#: from H = 16-24, is below 3e-7), the fold Omega 1e-9. FE meshes of 2 and 3 elements of
#: order 4 are within 3e-7 and 1e-8 of 4 elements; the extensibility correction, a
#: physical effect of 1e-6, is taken on the 2-element mesh (its mesh error there is 1e-7
#: of itself), at a third of the cost of the finest.
FORCED = Resolutions(0.06, MODAL_N, 10, 14, (2, 3), FE_ORDER, 10, 14, FE_STIFFNESS_CHECK, 2)


def resolutions(case) -> Resolutions:
    """PARAMETRIC or FORCED, by ``case.excitation``."""
    return PARAMETRIC if case.excitation == "parametric" else FORCED
