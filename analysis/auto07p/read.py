"""AUTO-07p's output files read back: the bifurcation diagram (``b.``), the Floquet
multipliers in the diagnostics (``d.``) and the stored orbits (``s.``).

Layouts (AUTO-07p manual, "Output files"; written by its io.f90):

- ``b.xxx``: header lines start with the branch number 0; the last of them names the
  columns (PT, TY, LAB, then the printed parameters and norms, 19 characters each). A
  data line is BR, PT, TY, LAB and the values; PT < 0 marks a stable orbit.
- ``d.xxx``: for every step, lines ``BR PT Multiplier k re im Abs. Val. |mu|`` (6 digits);
  a located special point repeats them, the last block is the located point's.
- ``s.xxx``: per stored solution a header of 12 or 16 integers (BR, PT, TY, LAB, NFPR, ISW,
  NTPL, NAR, NROWPR, NTST, NCOL, NPAR, ...) and NROWPR lines: NTPL rows of t and U (NAR =
  NDIM + 1 values), the active parameter indices, their direction, NTPL rows of the
  direction of U, and the NPAR parameters.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from physics.errors import NumericalFailure

#: AUTO's point types (TY) of the special points beamcheck's branches know.
SPECIAL_TYPES = {5: "fold", 6: "BP", 7: "PD", 8: "NS"}
#: End points: 9 a normal end (EP), -9 an abnormal one (MX); -4 a user point (UZ).
END_TYPES = {9: "EP", -9: "MX", -4: "UZ"}


@dataclass(frozen=True)
class DiagramPoint:
    """One line of a ``b.`` file: branch, point (|PT|), type, label, stability (PT < 0)
    and the printed columns by name."""

    branch: int
    point: int
    type: int
    label: int
    stable: bool
    values: dict


@dataclass(frozen=True)
class StoredSolution:
    """One orbit of an ``s.`` file: t (NTPL,) in [0, 1], U (NDIM, NTPL), PAR (NPAR,) with
    PAR[10] the period, and NTST, NCOL of its mesh."""

    branch: int
    point: int
    type: int
    label: int
    t: np.ndarray
    U: np.ndarray
    PAR: np.ndarray
    ntst: int
    ncol: int


def read_diagram(path: str | Path) -> list:
    """The points of a ``b.`` file, in continuation order (a list of DiagramPoint)."""
    names, points = None, []
    for line in Path(path).read_text().splitlines():
        fields = line.split()
        if not fields:
            continue
        if fields[0] == "0":
            if len(fields) > 4 and fields[1:4] == ["PT", "TY", "LAB"]:
                names = re.split(r"\s{2,}", line.split("LAB", 1)[1].strip())
            continue
        if names is None:
            raise NumericalFailure(f"{path}: a data line before the column names")
        values = [float(v) for v in fields[4:]]
        if len(values) != len(names):
            raise NumericalFailure(
                f"{path}: {len(values)} values for the {len(names)} columns {names}"
            )
        pt = int(fields[1])
        points.append(
            DiagramPoint(
                abs(int(fields[0])),
                abs(pt),
                int(fields[2]),
                int(fields[3]),
                pt < 0,
                dict(zip(names, values)),
            )
        )
    return points


_MULTIPLIER = re.compile(r"^\s*(\d+)\s+(\d+)\s+Multiplier\s+(\d+)\s+(\S+)\s+(\S+)\s+Abs")


def read_multipliers(path: str | Path) -> dict:
    """{(branch, point): complex ndarray} of the Floquet multipliers in a ``d.`` file,
    the last block printed for each point."""
    out = {}
    for line in Path(path).read_text().splitlines():
        match = _MULTIPLIER.match(line)
        if not match:
            continue
        key, k = (int(match[1]), int(match[2])), int(match[3])
        if k == 1:
            out[key] = []
        out.setdefault(key, []).append(complex(float(match[4]), float(match[5])))
    return {key: np.array(values) for key, values in out.items()}


def read_solutions(path: str | Path) -> list:
    """The orbits of an ``s.`` file (a list of StoredSolution)."""
    lines = Path(path).read_text().splitlines()
    out, i = [], 0
    while i < len(lines):
        header = [int(v) for v in lines[i].split()]
        if len(header) < 12:
            raise NumericalFailure(f"{path}: line {i + 1} is no solution header")
        ntpl, nar, nrows, ntst, ncol, npar = header[6:12]
        numbers = np.array(" ".join(lines[i + 1 : i + 1 + nrows]).split(), dtype=float)
        i += 1 + nrows
        if ntpl == 0:  # AUTO's empty record of the largest labels
            continue
        ups = numbers[: ntpl * nar].reshape(ntpl, nar)
        out.append(
            StoredSolution(
                header[0],
                header[1],
                header[2],
                header[3],
                ups[:, 0],
                ups[:, 1:].T.copy(),
                numbers[-npar:].copy(),
                ntst,
                ncol,
            )
        )
    return out


def collocation_states(solution: StoredSolution, t: np.ndarray) -> np.ndarray:
    """U at the scaled times ``t`` (in [0, 1]) from the collocation polynomials: on each
    mesh interval the Lagrange polynomial of degree NCOL through its NCOL + 1 stored,
    equally spaced points. Returns (NDIM, len(t))."""
    ncol = solution.ncol
    mesh = solution.t[::ncol]
    t = np.asarray(t, dtype=float)
    j = np.clip(np.searchsorted(mesh, t, side="right") - 1, 0, solution.ntst - 1)
    theta = (t - mesh[j]) / (mesh[j + 1] - mesh[j]) * ncol
    out = np.zeros((solution.U.shape[0], t.size))
    for i in range(ncol + 1):
        basis = np.ones_like(theta)
        for m in range(ncol + 1):
            if m != i:
                basis *= (theta - m) / (i - m)
        out += basis * solution.U[:, j * ncol + i]
    return out
