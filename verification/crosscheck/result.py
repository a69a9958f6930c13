"""The result of the cross-check (:func:`verification.crosscheck.run`): its JSON dict,
unchanged, drawn and tabulated."""

from __future__ import annotations

from collections import Counter

from verification.crosscheck.limits import extensibility_effect
from verification.results import JSONResult

#: The columns of :meth:`CrosscheckResult.to_dataframe`.
COLUMNS = (
    "quantity",
    "modal_value",
    "modal_error",
    "fem_value",
    "fem_error",
    "difference",
    "relative_difference",
    "combined_error",
    "tolerance",
    "verdict",
    "extensibility_effect",
)


class CrosscheckResult(JSONResult):
    """``{"case", "rows", "modal", "fem", "success", "failures", "settings", "study",
    "timing", "provenance"}`` (verification.crosscheck.run), with :meth:`plot` (the
    report's convergence histories), :meth:`to_dataframe` and a notebook display."""

    title = "cross-check of the modal and FE models"
    required = ("case", "rows", "modal", "settings")

    def table(self) -> list:
        """One dict per compared quantity (:data:`COLUMNS`)."""
        return [
            {
                "quantity": r["quantity"],
                "modal_value": r["modal"]["value"],
                "modal_error": r["modal"]["error"],
                "fem_value": r["fem"]["value"],
                "fem_error": r["fem"]["error"],
                "difference": r.get("difference"),
                "relative_difference": r["relative_difference"],
                "combined_error": r["combined_error"],
                "tolerance": r["tolerance"],
                "verdict": r["verdict"],
                "extensibility_effect": extensibility_effect(r),
            }
            for r in self["rows"]
        ]

    def histories(self) -> list:
        """One dict per computed point of each side's sequence: quantity, model,
        resolution (N or elements), value."""
        return [
            {"quantity": name, "model": side, "resolution": int(n), "value": value}
            for side in ("modal", "fem")
            for name, entry in self.get(side, {}).items()
            for n, value in sorted(
                (entry.get("sequence") or {}).items(), key=lambda item: int(item[0])
            )
        ]

    def to_dataframe(self, histories: bool = False):
        """One row per quantity (:data:`COLUMNS`: both limits with their error bars, the
        difference, the combined error, the tolerance, the verdict and the FE effect of
        extension and shear), or with ``histories`` one row per computed point of each
        side's sequence (:meth:`histories`). Needs pandas (the ``table`` extra)."""
        from solvers.tables import dataframe

        if histories:
            return dataframe(self.histories(), ["quantity", "model", "resolution", "value"])
        return dataframe(self.table(), list(COLUMNS))

    def plot(self, quantity: str | None = None, ax=None):
        """Both convergence histories of ``quantity`` approaching the common limit, with
        the combined error bar dashed, into ``ax``; without ``quantity`` every quantity
        with a modal limit in a grid, the report's figure (verification.plotting).
        Returns the axes (a list for the grid)."""
        from verification.plotting import crosscheck_figure, plot_crosscheck_quantity

        if quantity is not None:
            return plot_crosscheck_quantity(self, quantity, ax)
        fig = crosscheck_figure(self)
        return [] if fig is None else [a for a in fig.axes if a.get_visible()]

    def summary_items(self) -> list:
        verdicts = Counter(r["verdict"] for r in self["rows"])
        case = self["case"]
        settings = self["settings"]
        return [
            ("level [g RMS]", case.get("level_g_rms")),
            ("success", self.get("success")),
            ("verdicts", ", ".join(f"{n} {v}" for v, n in sorted(verdicts.items()))),
            ("failures", len(self.get("failures", []))),
            ("modal N", settings.get("modal_N")),
            ("FE elements", f"{settings.get('fem_n_el')} of order {settings.get('fem_order')}"),
            (
                "H (modal, FE)",
                f"{settings.get('modal_n_harmonics')}, {settings.get('fem_n_harmonics')}",
            ),
        ]

    def summary_table(self) -> tuple:
        return self.table(), [
            "quantity",
            "modal_value",
            "modal_error",
            "fem_value",
            "fem_error",
            "relative_difference",
            "verdict",
        ]


__all__ = ["COLUMNS", "CrosscheckResult"]
