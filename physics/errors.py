"""The exceptions every floor of beamcheck raises, so that a caller can tell bad input from
a computation that did not succeed, and both from a programming error.

* :class:`BadInput` (a ``ValueError``): a parameter outside its allowed range, a malformed
  file or option. The message names the parameter, the allowed range and the value.
  The command line exits with code 2.
* :class:`NumericalFailure` (an ``ArithmeticError``): a well-posed computation that did
  not succeed, with where and why in its message; :class:`ConvergenceFailure` when an
  iteration (Newton, a corrector, a continuation) did not converge, :class:`NoSolution`
  when the sought object does not exist for these inputs (no instability tongue below
  the threshold, no fold on a branch). The command line exits with code 1.

Anything else that escapes is a bug: the command line reports it in one line as an
internal error (its traceback with ``--debug``).
"""

from __future__ import annotations


class BeamcheckError(Exception):
    """Base class of the exceptions beamcheck raises on purpose."""


class BadInput(BeamcheckError, ValueError):
    """A parameter, option or file outside what is allowed."""


class NumericalFailure(BeamcheckError, ArithmeticError):
    """A computation on valid input that did not succeed."""


class ConvergenceFailure(NumericalFailure):
    """An iteration (Newton, a corrector, a continuation) did not converge."""


class NoSolution(NumericalFailure):
    """The sought solution or special point does not exist for these inputs."""


__all__ = ["BadInput", "BeamcheckError", "ConvergenceFailure", "NoSolution", "NumericalFailure"]
