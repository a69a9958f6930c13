"""Model-agnostic nonlinear dynamics: Newton, time integration, periodic orbits,
harmonic balance, Floquet stability and continuation.

Everything here sees a model only through :class:`solvers.protocol.MechanicalSystem`
(or, for continuation, :class:`solvers.protocol.AlgebraicProblem`), and what to record,
maximise or locate only through the observables the model names
(:mod:`solvers.observables`).
"""
