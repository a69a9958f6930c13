"""The backbone section (--full): the first mode's backbone of both models, their
converged frequencies at the compared tip rotations with verdicts
(verification.backbone_check), and the two backbones at the default resolutions for the
figure (analysis.backbone; kept on disk by their inputs, verification.backbone_check
stored_backbone)."""

from __future__ import annotations

from analysis.models import ModelSpec
from physics.case import Case
from verification import backbone_check
from verification.report.settings import ReportSettings

#: The drawn backbones: the default resolutions, to the last compared amplitude.
DRAWN = {"modal N=6": ModelSpec("modal", N=6), "FE 4 el. p=4": ModelSpec("fem", n_el=4, order=4)}


def section_backbone(settings: ReportSettings, cache_dir: str) -> dict:
    """backbone_check.run at the paper's beam (its rows and their verdicts, the layout of
    verification.crosscheck.run) with ``curves``: per drawn model, the points (amplitude,
    Omega / omega_1) of its backbone and omega_1."""
    case = Case.paper()
    result = backbone_check.run(case, cache=cache_dir, progress=False, max_workers=1)
    end = max(backbone_check.BACKBONE_AMPLITUDES)
    curves = {}
    for label, spec in DRAWN.items():
        res = backbone_check.stored_backbone(
            spec, case, cache_dir, amplitude_range=(0.0, end), stability=False
        )
        curves[label] = {"omega_k": res.omega_k, "wall_time": res.wall_time, **res.curve()}
    return {**result, "curves": curves}
