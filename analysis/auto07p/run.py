"""Running AUTO-07p on exported files: finding the installation, building the equations,
running the driver, timing each part.

An installation is a directory AUTO_DIR (the environment variable, else the Debian
package's /usr/lib/auto-07p) holding AUTO's compiled library (``lib/*.o``), its build
settings (``cmds/cmds.make``) and its Python CLUI (``python/auto``), together with the
Fortran compiler those settings name (gfortran) on PATH. The equations are compiled and
linked as AUTO's CLUI does it (the compiler and flags of cmds.make), and the driver is
run by the current Python interpreter, in the exported directory.
"""

from __future__ import annotations

import os
import re
import resource
import shutil
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

from physics.errors import NumericalFailure

#: Where the Debian package (apt-get install auto-07p) puts AUTO_DIR.
DEBIAN_AUTO_DIR = Path("/usr/lib/auto-07p")
#: The one line that says how to get AUTO-07p.
INSTALL_HINT = "install it with `apt-get install auto-07p gfortran` (Debian, Ubuntu)"


class AutoNotFound(RuntimeError):
    """AUTO-07p or its Fortran compiler cannot be found; the message says which."""


@dataclass(frozen=True)
class Installation:
    """A usable AUTO-07p: its directory and its build settings (the Fortran compiler on
    PATH, the compile flags FFLAGS and OPT of cmds.make)."""

    auto_dir: Path
    fortran: str
    flags: tuple

    def environment(self) -> dict:
        """The environment of AUTO's build and of the driver: AUTO_DIR set (the driver
        imports the CLUI from there), one OpenMP thread unless the caller set
        OMP_NUM_THREADS (AUTO is built with OpenMP; beamcheck's solvers use one thread)."""
        env = dict(os.environ, AUTO_DIR=str(self.auto_dir))
        env.setdefault("OMP_NUM_THREADS", "1")
        return env


def find_auto() -> Installation:
    """The AUTO-07p installation (module docstring); AutoNotFound naming what is missing."""
    auto_dir = Path(os.environ.get("AUTO_DIR") or DEBIAN_AUTO_DIR)
    missing = [
        part
        for part in ("cmds/cmds.make", "python/auto/__init__.py")
        if not (auto_dir / part).is_file()
    ]
    if missing or not list((auto_dir / "lib").glob("*.o")):
        where = "AUTO_DIR" if os.environ.get("AUTO_DIR") else "the Debian package's"
        raise AutoNotFound(
            f"AUTO-07p not found ({where} directory {auto_dir} lacks "
            f"{', '.join(missing) or 'lib/*.o'}); {INSTALL_HINT}"
        )
    settings = _make_variables(auto_dir / "cmds" / "cmds.make", auto_dir)
    compiler = (settings.get("FC") or ["gfortran"])[0]
    fortran = shutil.which(compiler)
    if fortran is None:
        raise AutoNotFound(
            f"AUTO-07p needs the Fortran compiler {compiler} on PATH to build "
            f"its equations; {INSTALL_HINT}"
        )
    flags = tuple(settings.get("FFLAGS", []) + settings.get("OPT", []))
    return Installation(auto_dir, fortran, flags)


def auto_missing() -> str | None:
    """Why AUTO-07p cannot run here, or None when it can."""
    try:
        find_auto()
    except AutoNotFound as err:
        return str(err)
    return None


def _make_variables(makefile: Path, auto_dir: Path) -> dict:
    """{name: words} of the ``NAME = value`` lines of a makefile, $(AUTO_DIR) replaced."""
    out = {}
    for line in makefile.read_text().splitlines():
        key, sep, value = line.partition("=")
        if sep and key.strip().isidentifier():
            out[key.strip()] = value.replace("$(AUTO_DIR)", str(auto_dir)).split()
    return out


@dataclass(frozen=True)
class AutoRun:
    """What one run of the driver produced: the directory of AUTO's files, the wall and
    CPU times (seconds) of the build and of the driver (with AUTO's executable), AUTO's
    own "Total Time" of each of its runs, the driver's exit status and its log."""

    directory: Path
    build_time: float
    build_cpu: float
    run_time: float
    run_cpu: float
    auto_times: tuple
    returncode: int
    log: str

    def times(self) -> dict:
        return {
            "build": self.build_time,
            "build_cpu": self.build_cpu,
            "driver": self.run_time,
            "driver_cpu": self.run_cpu,
            "auto_runs": list(self.auto_times),
            "auto_total": sum(self.auto_times),
        }


class _Stopwatch:
    """Wall time and the CPU time of the finished child processes between start and
    stop (what AUTO's compiler, driver and executable spend, whatever the load)."""

    def __enter__(self):
        self._wall, self._cpu = time.perf_counter(), _children_cpu()
        return self

    def __exit__(self, *exc):
        self.wall = time.perf_counter() - self._wall
        self.cpu = _children_cpu() - self._cpu


def _children_cpu() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def build(files, installation: Installation) -> tuple:
    """Compile ``files.equations`` and link it with AUTO's library, as AUTO's CLUI does
    (which then finds the executable up to date); (wall, CPU) time. NumericalFailure
    with the compiler's output when a step fails."""
    name = files.name
    library = sorted(str(p) for p in (installation.auto_dir / "lib").glob("*.o"))
    commands = (
        [installation.fortran, *installation.flags, "-c", f"{name}.f90", "-o", f"{name}.o"],
        [installation.fortran, *installation.flags, f"{name}.o", "-o", f"{name}.exe", *library],
    )
    with _Stopwatch() as watch:
        for command in commands:
            done = subprocess.run(command, cwd=files.directory, capture_output=True, text=True)
            if done.returncode != 0:
                raise NumericalFailure(
                    f"building {files.equations} failed: "
                    f"{' '.join(command)}\n{done.stdout}{done.stderr}"
                )
    return watch.wall, watch.cpu


_TOTAL_TIME = re.compile(r"Total Time\s+(\S+)")


def run_driver(files, installation: Installation, timeout: float | None = None) -> AutoRun:
    """Build the equations and run the driver in ``files.directory``; the log goes to
    ``auto.log`` there too."""
    build_time, build_cpu = build(files, installation)
    with _Stopwatch() as watch:
        try:
            done = subprocess.run(
                [sys.executable, files.driver.name],
                cwd=files.directory,
                env=installation.environment(),
                capture_output=True,
                text=True,
                timeout=timeout,
            )
        except subprocess.TimeoutExpired as err:
            raise NumericalFailure(
                f"AUTO-07p did not finish within {timeout} s in {files.directory}"
            ) from err
    log = done.stdout + done.stderr
    (files.directory / "auto.log").write_text(log)
    auto_times = tuple(float(t.replace("D", "E")) for t in _TOTAL_TIME.findall(log))
    return AutoRun(
        files.directory,
        build_time,
        build_cpu,
        watch.wall,
        watch.cpu,
        auto_times,
        done.returncode,
        log,
    )
