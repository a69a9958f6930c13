"""The study file reference's tables, generated from the declaration's own key lists
(``verification.study.declaration``) and the quantity registry
(``verification.quantities.QUANTITIES``): a key or a quantity added there appears here."""

from __future__ import annotations

from beamcheck_docs.markdown import code, escape, fragment, table


def keys_table() -> str:
    from verification.quantities import LIMITS
    from verification.study import declaration as d

    limits = {k: f"integer in [{lo}, {hi}]" for k, (lo, hi) in LIMITS.items()}
    limits |= {
        "n_quad": "integer in [8, 4096]",
        "grading": "number in (0, 10]",
        "element": "one of " + ", ".join(_elements()),
    }
    rows = [("top level", code(k), "") for k in d.TOP_KEYS]
    rows += [(code("[resolution]"), code(k), escape(limits.get(k, ""))) for k in d.RESOLUTION_KEYS]
    rows += [(code("[cases]"), code(k), "list (the cases are their product)") for k in d.CASE_LISTS]
    rows += [(code("[cases]"), code(k), "one value for every case") for k in d.CASE_SCALARS]
    rows += [(code("[run]"), code(k), "") for k in d.RUN_KEYS]
    rows += [(code("[dask]"), code(k), "") for k in d.DASK_KEYS]
    return table(("table", "key", "values"), rows)


def _elements():
    from analysis.models import ELEMENTS

    return ELEMENTS


def _parameters(quantity) -> str:
    return escape(", ".join(f"{k} = {v}" for k, v in quantity.defaults.items()))


def quantities_table() -> str:
    from verification.quantities import QUANTITIES

    rows = []
    for name, q in QUANTITIES.items():
        axes = "; ".join(f"{model}: {', '.join(axes)}" for model, axes in q.axes.items())
        methods = "; ".join(f"{m}: {', '.join(v)}" for m, v in q.methods.items())
        rows.append(
            (code(name), escape(q.description), escape(axes), escape(methods), _parameters(q))
        )
    return table(
        (
            "quantity",
            "what",
            "resolution axes by model",
            "methods by model",
            "parameters (defaults)",
        ),
        rows,
    )


def markdown() -> str:
    return fragment("## Keys\n", keys_table(), "## Quantities\n", quantities_table())
