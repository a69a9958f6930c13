"""The science of each report section: a function ``settings -> dict`` of JSON-ready data
(``linear``: the case, frequencies, threshold and FE accuracy; ``response``: the
frequency-response curves, harmonic balance against shooting, the FE refinement tables and
the two-parameter curves; ``time``: time integration; ``studies``: the convergence studies
and the cross-checks, run as cached studies). Nothing here renders or judges: the
verdicts are verification.verdicts', the page is verification.report.render's.
"""
