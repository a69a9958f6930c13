"""What the report computes: every level, frequency, resolution and harmonic count of its
sections in one frozen record, the default and the ``--quick`` / ``--full`` variants.

A saved section is keyed by these settings (and the git commit), so changing any of them
recomputes the sections it affects.
"""

from __future__ import annotations

from dataclasses import dataclass

from verification.crosscheck.levels import parse_levels
from verification.crosscheck.refine import DEFAULT_BUDGET

#: The paper's published values (its N = 6 model; the measured frequency of its beam).
PAPER = {
    "omega_1_gravity": 1.8250,
    "omega_1_no_gravity": 1.9288,
    "threshold_g_rms": 0.1233,
    "measured_f1_Hz": 6.0,
}


@dataclass(frozen=True)
class ReportSettings:
    """The report's settings.

    quick : the two-minute variant (fewer resolutions, no FE branch, no studies);
    full : also the sections marked ``full_only`` (the FE branches at 0.15 and 0.25 g,
        the FE refinement tables, the FE curves, three more cross-checks).
    levels : RMS levels (g) of the frequency-response curves (paper Figs. 4, 7, 10).
    fig13_levels : further levels of the paper's Fig. 13 family.
    steady_level, steady_Omegas : time integration at this level and these frequencies (the
        first, inside the tongue, is the transient's).
    modal_n_harmonics, modal_n_harmonics_check : H of the modal harmonic-balance branches (within
        1e-7 of shooting at 0.20 g) and of the check of their H-error in the cross-checks.
    fe_n_harmonics : H of the FE branches (fold values within 1.2e-5 of H = 40).
    fe_refinement_n_harmonics, fe_refinement_meshes : the FE refinement tables (--full): H on
        the default mesh, and (elements, order) at ``fe_n_harmonics``.
    hb_modal_n_harmonics : H of the modal harmonic balance against shooting.
    curve_levels : the level range of the two-parameter curves (the threshold and the fold
        curve's cusp inside).
    fe_curve_n_harmonics : H of the FE fold curve (--full), which passes through its cusp
        near the threshold at H = 20; at H = 30 the round-off of the bordered FE system
        there exceeds the test of the curve's minimum in a_x.
    tongue_n_harmonics : H of the tongues (the straight solution converges in H at once).
    response_Omegas : frequencies of the response against the level (inside the hysteresis
        of 0.20 g).
    frc_max_angle, frc_ds_max : tangent turn and step of the modal harmonic-balance curves
        (41-65 points: no visible polygons).
    crosscheck_levels, crosscheck_levels_budget : the levels (g RMS) of the cross-check
        along the level (--full; ``beamcheck crosscheck --levels 0.13:0.30:8``) and its
        refinement budget per level (s).
    """

    quick: bool = False
    full: bool = False
    levels: tuple = (0.15, 0.20, 0.25)
    fig13_levels: tuple = (0.13, 0.175, 0.30)
    steady_level: float = 0.20
    steady_Omegas: tuple = (3.65, 3.70, 3.76)
    modal_n_harmonics: int = 30
    modal_n_harmonics_check: int = 40
    fe_n_harmonics: int = 30
    fe_refinement_n_harmonics: tuple = (10, 15, 20, 25, 40)
    fe_refinement_meshes: tuple = ((2, 4), (6, 4), (4, 6))
    hb_modal_n_harmonics: tuple = (10, 20, 30, 40)
    curve_levels: tuple = (0.12, 0.30)
    fe_curve_n_harmonics: int = 20
    tongue_n_harmonics: int = 6
    response_Omegas: tuple = (3.75, 3.80)
    frc_max_angle: float = 0.2
    frc_ds_max: float = 0.1
    crosscheck_levels: tuple = parse_levels("0.13:0.30:8")
    crosscheck_levels_budget: float = DEFAULT_BUDGET

    def __post_init__(self):
        if self.quick and self.full:
            from physics.errors import BadInput

            raise BadInput("--quick and --full exclude each other")

    @property
    def modal_N(self) -> tuple:
        """N of the frequency table."""
        return (2, 4, 6, 8, 12) if self.quick else (1, 2, 3, 4, 6, 8, 10, 12, 16, 20)

    @property
    def threshold_N(self) -> tuple:
        return (6,) if self.quick else (2, 4, 6, 8)

    @property
    def fe_meshes(self) -> tuple:
        """Linear-element meshes of the FE frequency table."""
        return (4, 8, 16) if self.quick else (4, 8, 16, 32, 64)

    @property
    def auto_N(self) -> tuple:
        """N of the AUTO-07p comparison (N = 6, the paper's; with --full also N = 10)."""
        return (6, 10) if self.full else (6,)

    @property
    def tongue_factors(self) -> tuple:
        """a_x over the threshold at which the tongue's edges are drawn."""
        return (1.05, 1.5, 2.2, 3.0) if self.quick else (1.02, 1.1, 1.3, 1.6, 2.0, 2.5, 3.0)

    @property
    def results_dir(self) -> str:
        """The default directory of the saved sections."""
        return (
            "results/report-quick"
            if self.quick
            else "results/report-full"
            if self.full
            else "results/report"
        )


__all__ = ["PAPER", "ReportSettings"]
